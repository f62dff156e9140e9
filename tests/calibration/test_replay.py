"""A log's replay (hydrasim/calibration/replay.py): set back to as built for
other parameters it is a new build, bit for bit, and a change of a sensor's
lag, offset or gain alone is read from the last run, not simulated again."""
import numpy as np
import pytest

import hydrasim
from hydrasim.calibration import Replay
from hydrasim.calibration.replay import ParamRef
from hydrasim.fielddata import read_log
from tests.calibration.synthetic import CIRCUIT, make_log


@pytest.fixture(scope="module")
def log(tmp_path_factory):
    d = tmp_path_factory.mktemp("replay_logs")
    return read_log(make_log(d / "lift.csv", {"cyl.coulomb_friction": 800.0}, noise=0.01))


def _same(a: dict, b: dict) -> bool:
    return set(a) == set(b) and all(np.array_equal(a[k], b[k]) for k in a)


#: parameter sets of every kind a run changes: a component's value, the fluid,
#: one that sets an initial state (a new assembly), the drive's delay and gain,
#: a sensor's lag, offset and gain
SETS = [
    ({"cyl.coulomb_friction": 1500.0, "fluid.bulk_modulus": 1.1e9}),
    ({"cyl.x_init": 0.2, "cyl.viscous_friction": 9000.0}),
    ({"drive:cmd.delay": 0.02, "drive:cmd.gain": 1.1, "channel:cyl.p_cap.lag": 0.01}),
    ({"channel:cyl.x.offset": 0.003, "channel:cyl.p_rod.gain": 1.05,
      "valve.natural_frequency": 60.0}),
]


def test_a_retargeted_replay_is_a_new_build(log):
    """One replay run with each parameter set in turn, set back (retarget)
    between them, gives each set's channels as a replay built for it, to the
    last bit; its nominal values are the circuit's; the circuit it was built
    from is untouched."""
    c = hydrasim.load_circuit(CIRCUIT)
    before = {n: dict(c.component(n).values) for n in c.graph}, c.fluid.bulk_modulus
    rp = None
    for spec in SETS + SETS[:1]:
        refs = [ParamRef.parse(k, c) for k in spec]
        if rp is None:
            rp = Replay(c, log, refs, rtol=1e-6)
        else:
            rp.retarget(refs)
        fresh = Replay(c, log, refs, rtol=1e-6)
        assert np.array_equal(rp.nominal, fresh.nominal, equal_nan=True)
        assert _same(rp.run(list(spec.values()), memo=False),
                     fresh.run(list(spec.values()), memo=False)), spec
    assert ({n: dict(c.component(n).values) for n in c.graph}, c.fluid.bulk_modulus) == before


def test_a_sensor_change_alone_is_not_simulated_again(log):
    """Values that differ only in a sensor's lag, offset or gain are read from
    the last run (one simulation), and read as a replay built for them reads
    them; a change of the circuit's parameter is simulated."""
    c = hydrasim.load_circuit(CIRCUIT)
    keys = ["cyl.coulomb_friction", "channel:cyl.p_cap.lag", "channel:cyl.x.gain"]
    refs = [ParamRef.parse(k, c) for k in keys]
    rp = Replay(c, log, refs, rtol=1e-6)
    xs = [[1200.0, 0.0, 1.0], [1200.0, 0.02, 1.0], [1200.0, 0.05, 0.9]]
    got = [rp.run(x) for x in xs]
    assert rp.runs == 1
    for x, sim in zip(xs, got):
        assert _same(sim, Replay(c, log, refs, rtol=1e-6).run(x))
    assert not np.array_equal(got[0]["cyl.p_cap"], got[1]["cyl.p_cap"])
    rp.run([1300.0, 0.05, 0.9])
    assert rp.runs == 2

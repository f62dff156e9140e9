"""The friction map (hydrasim.diagnose.friction_map): the cylinders' friction
in motion read back through the linkage's inverse dynamics from replays of
the excavator whose friction is known, and from the field logs."""
import dataclasses

import numpy as np
import pytest

import hydrasim
from hydrasim.calibration.fit import ReplaySet
from hydrasim.diagnose import friction_map as FM
from hydrasim.diagnose import oil_column as OC
from hydrasim.fielddata import read_log
from tests.conftest import ROOT

FIELD = ROOT / "data" / "excavator-field"
LOGS = ("boom_updown", "arm_inout", "bucket_curldump")
#: the truth per cylinder: (coulomb [N], viscous [N s/m])
TRUTH = {"boom_cyl": (4000.0, 20000.0), "arm_cyl": (3000.0, 10000.0),
         "bucket_cyl": (2000.0, 15000.0)}


def _replayed(circuit, names):
    """The field logs' commands replayed through ``circuit``, its compared
    channels standing in for the measured ones (with 20 kPa of noise on the
    pressures)."""
    rng = np.random.default_rng(3)
    out = []
    for n in names:
        log = read_log(FIELD / f"{n}.csv")
        rp, sim = ReplaySet(circuit, [log], [], None, None, 1e-7).runs(np.array([]))[0]
        cols = dict(log.columns)
        for col, y in sim.items():
            y = np.interp(log.t, rp.t, y)
            cols[col] = y + (2e4 * rng.standard_normal(len(y)) if ".p" in col else 0.0)
        out.append(dataclasses.replace(log, columns=cols))
    return out


def test_the_models_own_friction_is_read_back_from_its_replays():
    """Coulomb and viscous friction on each cylinder, no Stribeck term: the map
    of the replays finds each within 15 % (most within a few), the load
    offset near nought."""
    c = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t.yaml")
    for name, (f_c, b) in TRUTH.items():
        for cyl in ([name, "boom_cyl_2"] if name == "boom_cyl" else [name]):
            c.component(cyl).values.update(coulomb_friction=f_c, viscous_friction=b,
                                           friction_smoothing=2e-3)
    logs = _replayed(c, LOGS)
    acts, _ = OC.actuators(c)
    fm = FM.measure(c, logs, acts)
    assert set(fm.motions) == set(TRUTH), fm.text()
    for name, (f_c, b) in TRUTH.items():
        m = fm.motions[name]
        assert not m.pinned and m.smoothing == 2e-3 and m.told
        assert m.joint == name.split("_")[0]
        assert m.coulomb == pytest.approx(f_c, rel=0.15), (name, fm.text())
        assert m.viscous == pytest.approx(b, rel=0.15), (name, fm.text())
        assert abs(m.offset) < 0.1 * f_c, (name, fm.text())
        assert m.law() == {"viscous_friction": m.viscous, "coulomb_friction": m.coulomb,
                           "static_friction": m.coulomb, "friction_smoothing": 2e-3}


def test_a_ring_down_pins_the_friction_near_rest_and_the_map_fits_the_sliding():
    """A Stribeck law (17 kN near rest falling to 4 kN sliding over 40 mm/s)
    on the boom: with its near-rest level and width pinned, as the ring-down
    gives them, the map finds the sliding level and the Stribeck velocity."""
    c = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t.yaml")
    for cyl in ("boom_cyl", "boom_cyl_2"):
        c.component(cyl).values.update(coulomb_friction=4000.0, static_friction=17000.0,
                                       stribeck_velocity=0.04, friction_smoothing=0.02)
    logs = _replayed(c, LOGS[:1])
    acts, _ = OC.actuators(c)
    fm = FM.measure(c, logs, acts, pins={"boom_cyl": (17000.0, 0.02)})
    m = fm.motions["boom_cyl"]
    assert m.pinned and m.static == 17000.0
    # the map's law is the cylinder's own (its kernel's function, point by point)
    from hydrasim.components.cylinders import friction_force
    speeds = [-0.3, -0.04, -0.005, 0.001, 0.02, 0.1, 0.25]
    assert np.allclose(m.force(speeds), [friction_force(
        v, m.viscous, m.coulomb, m.static, m.stribeck_velocity, m.smoothing) for v in speeds],
        rtol=1e-12, atol=1e-9)
    assert m.coulomb == pytest.approx(4000.0, rel=0.15), fm.text()
    assert m.stribeck_velocity == pytest.approx(0.04, rel=0.15), fm.text()
    assert m.viscous < 2000.0, fm.text()         # none declared: a few hundred N s/m at most
    assert m.told
    # the arm and the bucket barely slide in this log (shaken by the boom): their
    # maps say little and are not used
    for name in ("arm_cyl", "bucket_cyl"):
        assert name not in fm.motions or not fm.motions[name].told, fm.text()


def test_the_field_logs_slide_below_their_ring_down_friction():
    """The bundled free-air logs through the oil column: the boom's ring-downs
    (17.6 kN tanh(v / 50 mm/s) per cylinder) pin its friction near rest; in
    motion it slides at a few kN, and the arm and the bucket lose more with
    speed. Written into the circuit with the rest of the oil column."""
    c = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t.yaml")
    logs = [read_log(FIELD / f"{n}.csv") for n in LOGS]
    oc = OC.measure(c, logs)
    fm = oc.motion
    assert set(fm.motions) == {"boom_cyl", "arm_cyl", "bucket_cyl"}
    boom = fm.motions["boom_cyl"]
    assert boom.pinned and boom.static == pytest.approx(17627.0, rel=1e-3)
    assert 2e3 < boom.force(0.1)[()] < 9e3            # against the ring-down law's 17 kN
    for name in ("arm_cyl", "bucket_cyl"):
        assert fm.motions[name].viscous > 5e3, fm.text()
    got = {k: v for k, v, _ in oc.changes(c)}
    assert got["boom_cyl_2.coulomb_friction"] == boom.coulomb
    assert got["boom_cyl.stribeck_velocity"] == boom.stribeck_velocity
    assert got["bucket_cyl.viscous_friction"] == fm.motions["bucket_cyl"].viscous
    assert "friction in motion" in oc.text()


def test_a_circuit_without_a_linkage_has_no_map():
    c = hydrasim.load_circuit(ROOT / "tests" / "diagnose" / "held_lift.yaml")
    acts, _ = OC.actuators(c)
    fm = FM.measure(c, [], acts)
    assert not fm.motions and "no excavator linkage" in fm.text()

"""Solver behaviour: failures are explained, results are kept, CSV has units."""
import csv

import numpy as np
import pytest

import hydrasim
from hydrasim import SolverError
from tests.conftest import circuit, run

DEAD_END = """
    simulation: {t_end: 1 s}
    components:
      tank: {type: tank}
      src: {type: flow_source}
      q: {type: step, initial: -1e-4, final: 1e-4, time: 0.5 s}
      cv: {type: check_valve, area: 10 mm^2}
    connections:
      - [src.port, cv.B]
      - [cv.A, tank.port]
      - [q.out, src.q_set]
"""


def test_failure_names_time_states_and_keeps_partial_result():
    """Until 0.5 s the source draws oil from the tank through the check valve;
    then it pumps into a node without volume whose only exit is that closed
    check valve: no solution exists, and the error says where and when."""
    with pytest.raises(SolverError) as e:
        run(DEAD_END)
    err = e.value
    assert "IDA could not start at t = 0.5 s" in str(err)
    assert err.t_fail == pytest.approx(0.5)
    assert any("src.port.p" in s for s in err.states)
    part = err.partial
    assert part is not None and 0.498 <= part.t[-1] < 0.5
    assert np.all(part["cv.q"][part.t < 0.49] > 0)      # it was feeding the source


def test_inputs_step_exactly_at_their_time():
    r = run("""
        simulation: {t_end: 0.3 s, output_step: 0.1 s}
        components:
          s: {type: step, initial: 1, final: 2, time: 0.1 s}
          i: {type: integrator}
        connections:
          - [s.out, i.in]
    """)
    # the output grid point at the step shows the new value; the integral has no
    # error from smearing the jump across a step
    assert list(r["s.out"]) == [1, 2, 2, 2]
    assert list(r.t) == pytest.approx([0, 0.1, 0.2, 0.3])
    assert r["i.out"][-1] == pytest.approx(0.1 + 2 * 0.2, rel=1e-9)


def test_csv_has_units_in_header_and_provenance(tmp_path):
    c = circuit("""
        simulation: {t_end: 0.05 s, output_step: 1 ms}
        components:
          tank: {type: tank}
          pump: {type: fixed_pump, displacement: 10 cm^3/rev, speed: 1500 rpm}
          vol: {type: volume, volume: 0.1 L}
        connections:
          - [tank.port, pump.inlet]
          - [pump.outlet, vol.port]
    """)
    r = hydrasim.simulate(c)
    out = tmp_path / "r.csv"
    r.to_csv(out, ["vol.p", "pump.q"])
    lines = out.read_text().splitlines()
    assert lines[0].startswith("# hydrasim:")
    header = next(csv.reader([ln for ln in lines if not ln.startswith("#")][:1]))
    assert header == ["time [s]", "vol.p [Pa]", "pump.q [m^3/s]"]
    n_comments = sum(ln.startswith("#") for ln in lines)
    data = np.loadtxt(out, delimiter=",", skiprows=n_comments + 1)
    np.testing.assert_allclose(data[:, 1], r["vol.p"], rtol=1e-9)
    with pytest.raises(KeyError, match="did you mean"):
        r["vol.pp"]


def test_both_solver_paths_agree():
    """IDA through its C API and through sksundae.ida.IDA take the same steps."""
    from hydrasim import ida_c
    from tests.conftest import ROOT
    if not ida_c.AVAILABLE:
        pytest.skip("SUNDIALS C libraries of scikit-sundae not found")
    c = hydrasim.load_circuit(ROOT / "circuits" / "servo_position.yaml")
    a = hydrasim.simulate(c, solver="sundials")
    b = hydrasim.simulate(c, solver="sksundae")
    assert a.stats["solver"] == "sundials" and b.stats["solver"] == "sksundae"
    assert a.stats["steps"] == b.stats["steps"]
    np.testing.assert_allclose(a["cyl.x"], b["cyl.x"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(a["cyl.p_cap"], b["cyl.p_cap"], rtol=1e-7, atol=10)
    with pytest.raises(SolverError, match="unknown solver"):
        hydrasim.simulate(c, solver="euler")


STOP_CIRCUIT = """
    simulation: {t_end: 2 s, output_step: 1 ms}
    components:
      one: {type: constant, value: 1.0}
      clock: {type: integrator}
    connections:
      - [one.out, clock.in]
"""


@pytest.mark.parametrize("solver", ["sundials", "sksundae"])
def test_stop_condition_ends_the_run_where_the_state_reaches_its_value(solver):
    # the integral of 1 reaches 0.7 at t = 0.7 s exactly
    r = hydrasim.simulate(circuit(STOP_CIRCUIT), stop=("clock.value", 0.7), solver=solver)
    stopped_at = float(r.provenance["status"].split("t = ")[1].split(" s")[0])
    assert stopped_at == pytest.approx(0.7, abs=1e-6)   # found on the output grid
    assert r.t[-1] < stopped_at and stopped_at - r.t[-1] <= 1e-3 + 1e-9
    assert r["clock.value"] == pytest.approx(r.t, abs=1e-6)


def test_stop_condition_on_an_unknown_state_is_explained():
    with pytest.raises(hydrasim.HydrasimError, match="did you mean 'clock.value'"):
        hydrasim.simulate(circuit(STOP_CIRCUIT), stop=("clock.valu", 0.7))


def test_algebraic_states_out_of_the_error_test_cost_fewer_steps_not_accuracy():
    """Two open-centre sections in series: the passage between them has no
    volume (an algebraic pressure). Left out of IDA's error test (the
    default) the run takes fewer steps and stays within 1e-3 of each
    trace's range of an rtol 1e-9 run, as the run that tests every state
    does; with the error test on every state the C path takes sksundae's
    steps exactly.

    Fewer steps at each of five tolerances and at least 5 % fewer over all
    five: the share at one tolerance is not a stable figure (a change of
    the Jacobian at the level of rounding moved it at rtol 1e-5 from 0.84
    to 0.91; over 1e-4 .. 1e-6 it spreads over 0.84-0.99 either way, the
    sums 0.93 and 0.91)."""
    from hydrasim import ida_c
    from hydrasim.assembly import assemble
    from tests.conftest import ROOT
    c = hydrasim.load_circuit(ROOT / "circuits" / "open_centre_two_sections.yaml")
    assert len(assemble(c).algebraic_idx) > 0
    names = ["lift.p_cap", "push.p_cap", "pump.p", "node:centre.p", "lift.x", "push.x"]
    ref = hydrasim.simulate(c, rtol=1e-9)

    def error(r):
        return max(float(np.max(np.abs(r[n] - ref[n])) / np.ptp(ref[n])) for n in names)

    fast = hydrasim.simulate(c)
    c.settings.algebraic_error_test = True
    every = hydrasim.simulate(c)
    assert fast.stats["error_test"] == "differential states"
    assert every.stats["error_test"] == "all states"
    assert error(fast) < 1e-3 and error(every) < 1e-3
    steps = []
    for rtol in (1e-4, 3e-5, 1e-5, 3e-6, 1e-6):
        c.settings.algebraic_error_test = False
        n_fast = hydrasim.simulate(c, rtol=rtol).stats["steps"]
        c.settings.algebraic_error_test = True
        steps.append((n_fast, hydrasim.simulate(c, rtol=rtol).stats["steps"]))
    assert all(a < b for a, b in steps), steps
    assert sum(a for a, _ in steps) < 0.95 * sum(b for _, b in steps), steps
    if ida_c.AVAILABLE:
        b = hydrasim.simulate(c, solver="sksundae")
        assert b.stats["error_test"] == "all states"
        assert every.stats["solver"] == "sundials" and b.stats["steps"] == every.stats["steps"]


def test_a_step_failure_without_the_algebraic_error_test_is_run_again_with_it(monkeypatch):
    """The retry of :func:`hydrasim.simulate`: a run whose steps fail with
    the algebraic states out of the error test (here made to fail at the
    start) is run again testing every state; the answer is that
    run's, and the stats say why."""
    from hydrasim import ida_c, solve
    from tests.conftest import ROOT
    if not ida_c.AVAILABLE:
        pytest.skip("SUNDIALS C libraries of scikit-sundae not found")
    c = hydrasim.load_circuit(ROOT / "circuits" / "open_centre_two_sections.yaml")
    every = hydrasim.simulate(c, algebraic_error_test=True)
    real = solve._CBackend.segment

    def failing(self, a, b, y, yp, *args):
        if self.error_test == "differential states":
            return (np.array([a]), y[None, :], yp[None, :],
                    solve._Failure("step", a, "IDA_CONV_FAIL (made up)", ["pump.p"]))
        return real(self, a, b, y, yp, *args)

    monkeypatch.setattr(solve._CBackend, "segment", failing)
    r = hydrasim.simulate(c)
    assert r.stats["error_test"].startswith("all states (the run with the differential "
                                            "states only failed at t = ")
    assert r.stats["steps"] == every.stats["steps"]
    np.testing.assert_array_equal(r["lift.p_cap"], every["lift.p_cap"])

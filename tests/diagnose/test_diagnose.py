"""Undeclared-effect tests of ``diagnose`` (issue 6): measurements made with
one effect of the library switched on, in a circuit that does not declare it
(tests/diagnose/pump_lift.yaml), with 1 % noise on every channel; fit on one
manoeuvre, hold out another. diagnose must name the effect first, recover its
parameter within 15 % and cut the holdout NRMSE at least in half; on clean
data it must add nothing."""
import re

import numpy as np
import pytest

import hydrasim
from hydrasim.calibration.fit import ReplaySet
from hydrasim.diagnose import diagnose
from hydrasim.errors import HydrasimError
from hydrasim.fielddata import read_log
from tests.calibration.synthetic import command, command_b, make_log
from tests.conftest import ROOT

CIRCUIT = ROOT / "tests" / "diagnose" / "pump_lift.yaml"
OVERLAP = {f"valve.overlap_{e}": 1e-4 for e in ("PA", "PB", "AT", "BT")}
CASES = {   # effect: (truth, the candidate that must win, its true value)
    "coulomb_friction": ({"cyl.coulomb_friction": 1500.0}, "coulomb_friction(cyl)", 1500.0),
    "pressure_friction": ({"cyl.friction_pressure": 1.5e-4}, "pressure_friction(cyl)", 1.5e-4),
    "internal_leakage": ({"cyl.leakage": 2e-11}, "internal_leakage(cyl)", 2e-11),
    "pump_leakage": ({"pump.leakage": 8e-12}, "pump_leakage(pump)", 8e-12),
    "entrained_air": ({"fluid.air_fraction": 0.01}, "entrained_air(fluid)", 0.01),
    "valve_dead_band": (OVERLAP, "valve_dead_band(valve)", 1e-4),
    "valve_null_bias": ({"valve.null_bias": 0.02}, "valve_null_bias(valve)", 0.02),
    "command_delay": ({"drive:cmd.delay": 0.05}, "command_delay(cmd)", 0.05),
    "sensor_lag": ({"channel:cyl.p_cap.lag": 0.03}, "sensor_lag(cyl.p_cap)", 0.03),
    "command_gain": ({"drive:cmd.gain": 0.8}, "command_gain(cmd)", 0.8),
}


# the lift with hoses for working lines and a supply gauge: line loss and relief override
LINES = ROOT / "tests" / "diagnose" / "pump_lift_lines.yaml"
LINE_CASES = {
    "line_pressure_loss": ({"line_A.loss_coefficient": 20.0, "line_B.loss_coefficient": 20.0},
                           "line_pressure_loss(hoses)", 20.0),
    "relief_override": ({"relief.flow_gradient": 1.5e-10}, "relief_override(relief)", 1.5e-10),
}
LINE_TRACES = ("cyl.x [m]", "cyl.p_cap [Pa]", "cyl.p_rod [Pa]", "supply.p [Pa]")
# the lift with rubber hoses (volumes) on the cylinder's and the pump's lines:
# their walls creep
HOSES = ROOT / "tests" / "diagnose" / "pump_lift_hoses.yaml"
HOSE_CASES = {
    "hose_viscoelasticity": ({f"{v}.viscoelastic_bulk_modulus": 5e8
                              for v in ("hose_A", "hose_B", "supply")},
                             "hose_viscoelasticity(lines)", 5e8),
}


# the lift with a lagging relief and a supply gauge, damped: relief hysteresis.
# A relief's hysteresis is measured on a slow sweep of its flow, up and down
# (the valve opened and shut on ramps, the relief taking what the valve does
# not); on the steps and sine of the other cases the relief's flow jumps and
# the lift rings, and it ends 20 % low with an override added (docs/diagnose.md)
RELIEF = ROOT / "tests" / "diagnose" / "pump_lift_relief.yaml"
RELIEF_CASES = {
    "relief_hysteresis": ({"relief.hysteresis": 1.5e6}, "relief_hysteresis(relief)", 1.5e6),
}


def ramps(points):
    """A command through ``points`` [(t [s], value)], linear between them."""
    ts, vs = zip(*points)
    return lambda t: np.interp(t, ts, vs)


SWEEPS = (ramps([(0, 0), (0.2, 0), (1.0, 0.6), (1.8, 0), (2.4, -0.4), (3.0, 0)]),
          ramps([(0, 0), (0.3, 0), (0.9, 0.4), (1.3, 0.4), (2.0, 0), (2.5, -0.3), (3.0, 0)]))


def logs_with(tmp_path, truth, circuit=CIRCUIT, traces=LINE_TRACES[:3],
              commands=(command, command_b)):
    fit = make_log(tmp_path / "fit.csv", truth, circuit=circuit, cmd=commands[0], t_end=3.0,
                   seed=1, traces=traces)
    hold = make_log(tmp_path / "hold.csv", truth, circuit=circuit, cmd=commands[1], t_end=3.0,
                    seed=2, traces=traces)
    return read_log(fit), read_log(hold)


def nrmse(rows):
    return float(np.mean([m.nrmse for m in rows]))


@pytest.mark.parametrize("effect", sorted(CASES) + sorted(LINE_CASES) + sorted(HOSE_CASES)
                         + sorted(RELIEF_CASES))
def test_diagnose_finds_the_undeclared_effect(tmp_path, effect):
    if effect in CASES:
        truth, winner, value = CASES[effect]
        circuit, fit, hold = CIRCUIT, *logs_with(tmp_path, truth)
    elif effect in HOSE_CASES:
        truth, winner, value = HOSE_CASES[effect]
        circuit, fit, hold = HOSES, *logs_with(tmp_path, truth, HOSES)
    elif effect in RELIEF_CASES:
        truth, winner, value = RELIEF_CASES[effect]
        circuit, fit, hold = RELIEF, *logs_with(tmp_path, truth, RELIEF, LINE_TRACES, SWEEPS)
    else:
        truth, winner, value = LINE_CASES[effect]
        circuit, fit, hold = LINES, *logs_with(tmp_path, truth, LINES, LINE_TRACES)
    d = diagnose(hydrasim.load_circuit(circuit), [fit], [hold], workers=2)
    assert d.accepted and d.accepted[0] == winner, [r.evidence[:3] for r in d.rounds]
    assert d.rounds[0].evidence[0][0] == winner               # ranked first by the evidence
    k = len(d.params) - len(d.effects[0].params)
    assert d.values[k] == pytest.approx(value, rel=0.15)
    assert nrmse(d.after_holdout) <= 0.5 * nrmse(d.before_holdout)
    assert nrmse(d.after_holdout) < 0.0105                    # down to the 1 % noise


@pytest.mark.parametrize("circuit", [CIRCUIT, LINES, RELIEF],
                         ids=["lift", "lift_with_lines", "lift_with_lagging_relief"])
def test_diagnose_adds_nothing_to_a_clean_model(tmp_path, circuit):
    if circuit == RELIEF:
        fit, hold = logs_with(tmp_path, {}, circuit, LINE_TRACES, SWEEPS)
    else:
        fit, hold = logs_with(tmp_path, {}, circuit, LINE_TRACES if circuit == LINES else
                              LINE_TRACES[:3])
    d = diagnose(hydrasim.load_circuit(circuit), [fit], [hold], workers=2)
    assert d.accepted == []
    assert len(d.rounds) == 1 and d.rounds[0].accepted is None
    assert nrmse(d.after_holdout) == pytest.approx(nrmse(d.before_holdout))


def declaring(friction: float):
    c = hydrasim.load_circuit(CIRCUIT)
    c.component("cyl").values["coulomb_friction"] = friction
    return c


def test_diagnose_refits_a_declared_friction_that_is_wrong(tmp_path):
    """The circuit declares 300 N of seal friction, the machine has 1500 N: the
    declared value is offered as a refit and corrected."""
    fit, hold = logs_with(tmp_path, {"cyl.coulomb_friction": 1500.0})
    d = diagnose(declaring(300.0), [fit], [hold], workers=2)
    assert d.accepted and d.accepted[0] == "coulomb_friction(cyl)", \
        [r.evidence[:3] for r in d.rounds]
    assert d.effects[0].off == [300.0]
    k = len(d.params) - len(d.effects[0].params)
    assert d.values[k] == pytest.approx(1500.0, rel=0.15)
    assert nrmse(d.after_holdout) <= 0.5 * nrmse(d.before_holdout)


def test_diagnose_keeps_a_declared_friction_that_is_right(tmp_path):
    fit, hold = logs_with(tmp_path, {"cyl.coulomb_friction": 1500.0})
    d = diagnose(declaring(1500.0), [fit], [hold], workers=2)
    assert d.accepted == [], [r.fitted for r in d.rounds]


def test_diagnose_lowers_a_back_pressure_declared_too_high(tmp_path):
    """The circuit's tank sits at 0.9 MPa abs (say a back pressure fitted on
    other logs), the machine's at 0.4 MPa: the declared value is offered as
    a refit either way (down to atmosphere) and lowered."""
    fit, hold = logs_with(tmp_path, {"tank.pressure": 4e5})
    c = hydrasim.load_circuit(CIRCUIT)
    c.component("tank").values["pressure"] = 9e5
    d = diagnose(c, [fit], [hold], workers=2)
    assert d.accepted and d.accepted[0] == "back_pressure(tank)", \
        [r.evidence[:3] for r in d.rounds]
    assert d.effects[0].off == [9e5] and d.effects[0].params[0].lo == 101325.0
    k = len(d.params) - len(d.effects[0].params)
    assert d.values[k] == pytest.approx(4e5, rel=0.15)
    assert nrmse(d.after_holdout) <= 0.5 * nrmse(d.before_holdout)


def test_diagnose_refits_a_declared_sensor_lag_that_is_wrong(tmp_path):
    """The circuit reads the cap pressure through a declared 10 ms lag, the
    sensor has 30 ms: the declared lag is refitted."""
    fit, hold = logs_with(tmp_path, {"channel:cyl.p_cap.lag": 0.03})
    c = hydrasim.load_circuit(CIRCUIT)
    c.channels["compare"]["cyl.p_cap"] = {"trace": "cyl.p_cap", "lag": "10 ms"}
    d = diagnose(c, [fit], [hold], workers=2)
    assert d.accepted and d.accepted[0] == "sensor_lag(cyl.p_cap)", \
        [r.evidence[:3] for r in d.rounds]
    assert d.effects[0].off == [0.01]
    k = len(d.params) - len(d.effects[0].params)
    assert d.values[k] == pytest.approx(0.03, rel=0.15)
    # the declared 10 ms was part of the way (holdout 1.75 %): down to the 1 % noise
    assert nrmse(d.after_holdout) < 0.0105 < nrmse(d.before_holdout)


def test_diagnose_on_the_command_line_writes_report_plots_and_circuit(tmp_path):
    import shutil
    import subprocess
    import sys
    circuit = tmp_path / "lift.yaml"
    shutil.copy(CIRCUIT, circuit)
    before = circuit.read_bytes()
    fit, hold = logs_with(tmp_path, CASES["coulomb_friction"][0])
    out = tmp_path / "rep"
    p = subprocess.run([sys.executable, "-m", "hydrasim.cli", "diagnose", str(circuit), fit.path,
                        "--holdout", hold.path, "--effects", "coulomb_friction,viscous_friction",
                        "-o", str(out)], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    assert "effects added: coulomb_friction(cyl)" in p.stdout and "ACCEPTED" in p.stdout
    # progress on stderr while it runs: the start, the round's evidence and fits
    assert "diagnose: 2 candidate effects, 1 fit and 1 holdout logs" in p.stderr
    assert "round 1: evidence from" in p.stderr and "fitting coulomb_friction(cyl)" in p.stderr
    assert "coulomb_friction(cyl): holdout gain +" in p.stderr
    assert "round 2 (after coulomb_friction(cyl)): evidence from" in p.stderr
    assert circuit.read_bytes() == before
    improved = tmp_path / "lift.diagnosed.yaml"
    c = hydrasim.load_circuit(improved)
    assert c.component("cyl")["coulomb_friction"] == pytest.approx(1500, rel=0.15)
    assert (out / "report.md").read_text().count("coulomb_friction") >= 2
    png = (out / "residual_hold.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20000


def test_a_fit_pressed_against_its_bound_is_flagged():
    """A fitted value on the edge of its effect's physical range is reported
    as such (the excavator's arm viscous friction ended on its upper bound)."""
    from hydrasim.diagnose.loop import _at_bound
    from hydrasim.diagnose.effects import candidates
    c = hydrasim.load_circuit(CIRCUIT)
    visc = next(x for x in candidates(c) if x.name == "viscous_friction(cyl)").params[0]
    gain = next(x for x in candidates(c) if x.name == "sensor_gain(cyl.x)").params[0]
    assert _at_bound(visc, visc.hi) == "upper" and _at_bound(visc, 0.999 * visc.hi) == "upper"
    assert _at_bound(visc, visc.lo) == "lower" and _at_bound(visc, 0.0) == "lower"
    assert _at_bound(visc, (visc.lo * visc.hi) ** 0.5) == ""            # mid-range (log scale)
    assert _at_bound(gain, 1.0) == "" and _at_bound(gain, 2.0) == "upper"


def test_a_reading_the_loop_closes_on_is_calibrated_inside_the_loop():
    """The MTS rig's position reading is the sensor's output that its
    controller reads: a calibration error of it is inside the loop. Closed
    loop, 1 mm more sensor offset leaves the reading where the command holds
    it and moves the piston 1 mm (the loop's own steady state); so the
    library's offset and gain of that reading are the sensor's own, not a
    difference of the logged copy (which would shift the reading instead).
    A node's trace (the lift's cyl.x) keeps the logged copy's."""
    from hydrasim.diagnose.effects import candidates
    runs = {}
    for off in (-0.050, -0.049):
        c = hydrasim.load_circuit(ROOT / "circuits" / "mts_actuator.yaml")
        c.component("sensor").values["offset"] = off
        r = hydrasim.simulate(c, t_end=1.0, output_step=0.01)
        runs[off] = (r["sensor.out"][-1], r["cyl.x"][-1])
    (read0, x0), (read1, x1) = runs[-0.050], runs[-0.049]
    assert abs(read1 - read0) < 1e-3 * 1e-3                 # the reading: within 1 um
    assert x1 - x0 == pytest.approx(-1e-3, rel=1e-3)        # the piston: 1 mm back
    lib = {x.name: x for x in candidates(hydrasim.load_circuit(
        ROOT / "circuits" / "mts_actuator.yaml"))}
    off, gain = lib["sensor_offset(x_meas)"], lib["sensor_gain(x_meas)"]
    assert off.params[0].key == "sensor.offset" and off.off == [-0.05]
    assert gain.params[0].key == "sensor.gain" and gain.off == [1.0]
    assert lib["sensor_lag(x_meas)"].params[0].key == "channel:x_meas.lag"
    lift = {x.name: x for x in candidates(hydrasim.load_circuit(CIRCUIT))}
    assert lift["sensor_offset(cyl.x)"].params[0].key == "channel:cyl.x.offset"


def test_an_end_cushion_is_fitted_and_probed_below_half_the_stroke():
    """A cushion at each end must be shorter than half the stroke (the
    cylinder refuses a longer one): the effect's bound and probe stay below
    it on a short cylinder (the MTS actuator's 100 mm) and keep the library's
    80 mm, or ten times a declared cushion, on the excavator's."""
    from hydrasim.diagnose.effects import candidates
    for name, stroke_hi in (("mts_actuator.yaml", 0.045), ("excavator_20t.yaml", 0.3)):
        c = hydrasim.load_circuit(ROOT / "circuits" / name)
        for x in candidates(c):
            if x.effect == "end_cushion":
                stroke = c.component(x.target.split("+")[0])["stroke"]
                p = x.params[0]
                assert p.hi == pytest.approx(stroke_hi) and p.hi < 0.5 * stroke
                assert all(v <= p.hi for v in x.probe) and x.off[0] < p.hi


def command_to_the_stop(t):
    """Retract into the cap end, extend, retract a little: the fit manoeuvre
    of the blind-holdout test (command_b never leaves mid-stroke)."""
    return (np.where((t > 0.2) & (t < 1.2), -0.6, 0.0) + np.where((t > 1.5) & (t < 2.3), 0.6, 0.0)
            + np.where((t > 2.5) & (t < 2.9), -0.3, 0.0))


def cushioned_logs(tmp_path):
    """(fit, holdout) logs of the lift with 30 mm end cushions throttled
    through 2 mm^2: the fit manoeuvre runs into the cap end, the holdout's
    stays mid-stroke."""
    truth = {"cyl.cushion_area": 2e-6, "cyl.cushion_length": 0.03}
    fit = make_log(tmp_path / "fit.csv", truth, circuit=CIRCUIT, cmd=command_to_the_stop,
                   t_end=3.0, seed=1, traces=LINE_TRACES[:3])
    hold = make_log(tmp_path / "hold.csv", truth, circuit=CIRCUIT, cmd=command_b, t_end=3.0,
                    seed=2, traces=LINE_TRACES[:3])
    return read_log(fit), read_log(hold)


def test_an_effect_the_holdout_cannot_see_is_judged_on_the_fit_logs(tmp_path):
    """End cushions (30 mm, their 2 mm^2 throttle declared) on a lift whose fit
    manoeuvre retracts into the cap end and whose holdout manoeuvre stays
    mid-stroke (115-226 mm of 500): switched off at the fitted values the
    cushion changes nothing there, so its holdout gain (nought) is no
    verdict. diagnose judges it by AIC on the fit log instead, adds it and
    recovers its length; the holdout replay is unchanged by it."""
    fit, hold = cushioned_logs(tmp_path)
    c = hydrasim.load_circuit(CIRCUIT)
    c.component("cyl").values["cushion_area"] = 2e-6
    d = diagnose(c, [fit], [hold], workers=2)
    assert d.accepted and d.accepted[0] == "end_cushion(cyl)", [r.fitted for r in d.rounds]
    won = next(f for f in d.rounds[0].fitted if f["name"] == "end_cushion(cyl)")
    assert won["blind"] and won["gain"] >= 0.03
    k = len(d.params) - len(d.effects[0].params)
    assert d.values[k] == pytest.approx(0.03, rel=0.15)
    assert nrmse(d.after_fit) <= 0.5 * nrmse(d.before_fit)
    assert nrmse(d.after_holdout) == pytest.approx(nrmse(d.before_holdout), rel=0.02)


def test_an_effect_judged_on_the_fit_logs_must_not_cost_the_holdout():
    """An effect the holdout is blind to is judged by AIC, but its joint refit
    moves the parameters it shares with the holdout: one whose refit raises
    the holdout cost by more than min_gain does not qualify, is not kept
    for a second look and is struck off; at 1 % it qualifies."""
    from hydrasim.diagnose.loop import _qualifies, _verdicts
    entry = {"name": "end_stop_stiffness(cyl)", "significant": True, "gain": 0.54,
             "blind": True, "holdout_rise": 0.086}
    assert not _qualifies(entry, 0.03)
    rejected, retried = set(), set()
    assert _verdicts([entry], None, 0.03, rejected, retried) == set()
    assert rejected == {"end_stop_stiffness(cyl)"} and not entry["pending"]
    entry.update(significant=False, holdout_rise=0.086)      # not even kept once
    assert _verdicts([entry], None, 0.03, set(), set()) == set() and not entry["pending"]
    entry.update(significant=True, holdout_rise=0.01)
    assert _qualifies(entry, 0.03)


def test_a_declared_cushion_has_its_throttle_refitted(tmp_path):
    """The circuit declares the cushions' length (30 mm, as a datasheet would)
    with a guessed throttle of 6 mm^2; the machine's is 2 mm^2: the throttle is
    refitted, the length kept (judged on the fit log: the holdout stays
    mid-stroke). The holdout's piston never comes within the declared cushion's
    30 mm, so the throttle cannot change its replay: it is fitted last in its
    round, after the candidates the holdout sees have all failed."""
    fit, hold = cushioned_logs(tmp_path)
    c = hydrasim.load_circuit(CIRCUIT)
    c.component("cyl").values.update(cushion_area=6e-6, cushion_length=0.03)
    d = diagnose(c, [fit], [hold], workers=2)
    assert d.accepted and d.accepted[0] == "cushion_throttle(cyl)", [r.fitted for r in d.rounds]
    first = d.rounds[0].fitted
    won = next(f for f in first if f["name"] == "cushion_throttle(cyl)")
    assert won["deferred"] and won["blind"]
    assert all(f["batch"] < won["batch"] for f in first if not f.get("deferred"))
    assert all(f["batch"] == won["batch"] for f in first if f.get("deferred"))
    assert any(f["batch"] == 1 for f in first)
    assert d.effects[0].off == [6e-6]
    k = len(d.params) - len(d.effects[0].params)
    assert d.values[k] == pytest.approx(2e-6, rel=0.15)
    assert nrmse(d.after_fit) <= 0.5 * nrmse(d.before_fit)


def test_an_effect_whose_interval_comes_to_include_off_is_reported():
    """An effect accepted in an early round whose final interval (after the
    later effects' joint refit) includes its "off" value is listed as no
    longer significant; one that stays clear of it is not."""
    from hydrasim.diagnose.effects import candidates
    from hydrasim.diagnose.loop import Diagnosis
    from hydrasim.diagnose.report import text
    lib = {x.name: x for x in candidates(hydrasim.load_circuit(CIRCUIT))}
    visc, coul = lib["viscous_friction(cyl)"], lib["coulomb_friction(cyl)"]
    params = visc.params + coul.params
    d = Diagnosis(params, np.array([2.0, 1500.0]), np.array([[-1.0, 4600.0], [1400.0, 1600.0]]),
                  [visc, coul], [], start_params=[], start_values=np.array([]))
    assert d.faded == ["viscous_friction(cyl)"]
    assert "no longer significant" in text(d) and "viscous_friction(cyl)" in text(d)
    d.ci95[0] = [1.0, 4.0]
    assert d.faded == []


def test_the_backward_step_tries_every_faded_effect():
    """Two accepted effects whose final intervals include "off": the first is
    still needed by the holdout (refitted out, its cost rises 10 %), so it
    stays and the second is tried; that one costs 1 % and goes, with its
    parameter, and the refit's values become the answer."""
    from types import SimpleNamespace
    from hydrasim.diagnose.effects import candidates
    from hydrasim.diagnose.loop import _backward
    lib = {x.name: x for x in candidates(hydrasim.load_circuit(CIRCUIT))}
    visc, coul = lib["viscous_friction(cyl)"], lib["coulomb_friction(cyl)"]
    params = visc.params + coul.params
    ci = np.array([[-1.0, 4600.0], [-5.0, 1600.0]])            # both include off (0)
    asked = []

    def refit(ps):
        asked.append([p.key for p in ps])
        if ps[0].key == coul.params[0].key:                     # viscous left out
            return SimpleNamespace(holdout_cost_after=1.10, values=np.array([1500.0]),
                                   ci95=np.array([[1400.0, 1600.0]]), cost=5.0)
        return SimpleNamespace(holdout_cost_after=1.01, values=np.array([2.0]),
                               ci95=np.array([[-1.0, 4600.0]]), cost=5.0)
    acc, ps, values, ci_out, cost, dropped = _backward(
        [visc, coul], params, np.array([2.0, 800.0]), ci, 1.0, 0, refit, 0.03)
    assert asked == [[coul.params[0].key], [visc.params[0].key]]
    assert [a.name for a in acc] == ["viscous_friction(cyl)"]
    assert [p.key for p in ps] == [visc.params[0].key] and values.tolist() == [2.0]
    assert dropped == [("coulomb_friction(cyl)", pytest.approx(0.01))] and cost == 1.01


def test_the_backward_step_judges_an_effect_the_holdout_is_blind_to_by_the_fit_logs():
    """An effect accepted on the fit logs' AIC (the holdout blind to it) whose
    final interval includes "off": refitted out, the holdout cost does not
    move (+0.1 %: blind) but the fit cost doubles, so it stays; the same
    numbers for an effect the holdout sees let it go, and a blind one whose
    refit costs the fit logs 1 % goes too."""
    from types import SimpleNamespace
    from hydrasim.diagnose.effects import candidates
    from hydrasim.diagnose.loop import _backward
    visc = {x.name: x for x in candidates(hydrasim.load_circuit(CIRCUIT))}[
        "viscous_friction(cyl)"]
    ci = np.array([[-1.0, 4600.0]])

    def refit(fit_cost):
        return lambda ps: SimpleNamespace(holdout_cost_after=1.001, values=np.array([]),
                                          ci95=np.zeros((0, 2)), cost=fit_cost,
                                          n_effective=400.0)
    args = ([visc], visc.params, np.array([2.0]), ci, 1.0, 0)
    acc, *_, dropped = _backward(*args, refit(2.0), 0.03, {visc.name}, 1.0)
    assert [a.name for a in acc] == [visc.name] and dropped == []
    acc, *_, dropped = _backward(*args, refit(2.0), 0.03, set(), 1.0)
    assert acc == [] and [d[0] for d in dropped] == [visc.name]
    acc, *_, dropped = _backward(*args, refit(1.01), 0.03, {visc.name}, 1.0)
    assert acc == [] and [d[0] for d in dropped] == [visc.name]


def test_a_large_gain_not_yet_significant_is_fitted_again_once():
    """The round's verdicts: the winner stays; a runner-up that qualified
    stays; one gaining 33 % whose interval includes "off" is kept once (the
    MTS rig's null bias before the valve's lag is in) and struck if it is
    still not significant the next time; one not significant at +6 %, and
    one that loses, are struck at once."""
    from types import SimpleNamespace
    from hydrasim.diagnose.loop import LARGE_GAIN, _verdicts

    def entry(name, gain, significant):
        return {"name": name, "gain": gain, "significant": significant}
    best = (SimpleNamespace(name="spool_lag"), None)
    rejected, retried = set(), set()
    tried = [entry("spool_lag", 0.105, True), entry("force_scale", 0.08, True),
             entry("null_bias", 0.332, False), entry("cushion", 0.062, False),
             entry("friction", -0.1, True)]
    assert 0.062 < LARGE_GAIN <= 0.332
    runners = _verdicts(tried, best, 0.03, rejected, retried)
    assert runners == {"force_scale", "null_bias"} and rejected == {"cushion", "friction"}
    assert [t["pending"] for t in tried] == [False, False, True, False, False]
    again = [entry("null_bias", 0.35, False)]
    assert _verdicts(again, None, 0.03, rejected, retried) == set()
    assert "null_bias" in rejected and not again[0]["pending"]


# the open-centre lift (one section with the 20 t excavator's boom curves, a supply gauge)
OC = ROOT / "tests" / "diagnose" / "oc_lift.yaml"
OC_CASES = {   # effect: (truth, winner, true value, ranked first by the evidence)
    "valve_bypass": ({"section.bypass_gain": 0.6}, "valve_bypass(section)", 0.6, True),
    # a smaller metering area slows the cap pressure's rise like a sensor lag: the
    # evidence ranks sensor_lag(cyl.p_cap) first (0.75 against 0.46), the fits decide
    "valve_metering": ({"section.metering_gain": 0.7}, "valve_metering(section)", 0.7, False),
    # spool clearance leakage A/B -> T: 3e-12 m^3/(s Pa) is 1.8 L/min at 10 MPa
    "valve_leakage": ({"section.leakage": 3e-12}, "valve_leakage(section)", 3e-12, True),
}


@pytest.mark.parametrize("effect", sorted(OC_CASES))
def test_diagnose_finds_an_open_centre_valve_cut_other_than_its_curves(tmp_path, effect):
    truth, winner, value, first = OC_CASES[effect]
    fit, hold = logs_with(tmp_path, truth, OC, LINE_TRACES)
    d = diagnose(hydrasim.load_circuit(OC), [fit], [hold], workers=2)
    assert d.accepted and d.accepted[0] == winner, [r.evidence[:3] for r in d.rounds]
    assert (d.rounds[0].evidence[0][0] == winner) == first
    k = len(d.params) - len(d.effects[0].params)
    assert d.values[k] == pytest.approx(value, rel=0.15)
    assert nrmse(d.after_holdout) <= 0.5 * nrmse(d.before_holdout)
    assert nrmse(d.after_holdout) < 0.0105


def test_diagnose_adds_nothing_to_a_clean_open_centre_lift(tmp_path):
    fit, hold = logs_with(tmp_path, {}, OC, LINE_TRACES)
    d = diagnose(hydrasim.load_circuit(OC), [fit], [hold], workers=2)
    assert d.accepted == []


def test_a_command_effect_is_not_simulated_where_its_command_does_not_act():
    """The evidence skips a command's delay (gain) on a log where the command
    is constant (zero): the replay there is the base run's, exactly. Checked
    by simulating it anyway: the excavator's arm log with the boom command's
    delay and gain, against the base run."""
    from hydrasim.calibration.fit import ReplaySet
    from hydrasim.diagnose.effects import candidates
    from hydrasim.diagnose.loop import _acts_on
    c = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t.yaml")
    arm = read_log(ROOT / "data" / "excavator-field" / "arm_inout.csv")
    boom = read_log(ROOT / "data" / "excavator-field" / "boom_updown.csv")
    lib = {x.name: x for x in candidates(c, None)}
    base = ReplaySet(c, [arm], [], None, None, 1e-5).runs([])[0][1]
    for name, value in (("command_delay(boom.cmd)", 0.1), ("command_gain(boom.cmd)", 1.3)):
        cand = lib[name]
        assert not _acts_on(cand, arm) and _acts_on(cand, boom)
        sim = ReplaySet(c, [arm], [p.refs for p in cand.params], None, None,
                        1e-5).runs([value])[0][1]
        for col, y in base.items():
            np.testing.assert_array_equal(sim[col], y)
    assert _acts_on(lib["command_delay(arm.cmd)"], arm)


def test_reliefs_and_spool_lags_are_not_simulated_where_they_cannot_act():
    """A relief whose pressure difference stays below 93 % of its setting in a
    log's base run (relief1 reaches 74 % on boom_updown), and the spool lag of
    a valve whose logged command is zero throughout, are not simulated on that
    log: their run there is the base run's, bit for bit (checked by
    simulating them anyway on boom_updown, at their probe values and further
    out: relief1 set to 80 %, its hysteresis to 30 % of its setting), and
    they are simulated where they act."""
    from hydrasim.calibration.fit import ReplaySet
    from hydrasim.diagnose.effects import candidates
    from hydrasim.diagnose.loop import _acts_on
    c = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t.yaml")
    data = ROOT / "data" / "excavator-field"
    boom, arm = (read_log(data / f"{n}.csv") for n in ("boom_updown", "arm_inout"))
    lib = {x.name: x for x in candidates(c, None)}
    rs = ReplaySet(c, [boom, arm], [], None, None, 1e-5)
    (rp_boom, base), (rp_arm, _) = rs.runs([])
    cases = (("relief_setting(relief1)", 0.8), ("relief_override(arm_cyl_relief_B)", 0.05),
             ("relief_hysteresis(relief1)", 10.0), ("spool_lag(arm_valve)", 10.0),
             ("spool_lag(bucket_valve)", 0.5))
    for name, scale in cases:
        cand = lib[name]
        assert not _acts_on(cand, boom, rp_boom, c), name
        value = cand.probe[0] * scale / (0.95 if "setting" in name else 1.0)
        sim = ReplaySet(c, [boom], [p.refs for p in cand.params], None, None,
                        1e-5).runs([value])[0][1]
        for col, y in base.items():
            np.testing.assert_array_equal(sim[col], y, err_msg=f"{name}: {col}")
    assert _acts_on(lib["relief_setting(relief2)"], arm, rp_arm, c)
    assert _acts_on(lib["relief_setting(boom_cyl_relief_A)"], boom, rp_boom, c)
    assert _acts_on(lib["relief_hysteresis(relief2)"], arm, rp_arm, c)
    assert _acts_on(lib["spool_lag(boom_valve)"], boom, rp_boom, c)
    assert _acts_on(lib["spool_lag(arm_valve)"], arm, rp_arm, c)


def test_cushions_are_not_simulated_where_no_piston_reaches_them():
    """On boom_updown the arm and the bucket stand still mid-stroke: their
    end cushions (the refit's probe, 60 mm) and the declared cushions'
    throttles cannot act, and their runs there are the base run's, bit for
    bit (simulated anyway at the probe values); the boom, which runs into its
    stop, is simulated."""
    from hydrasim.calibration.fit import ReplaySet
    from hydrasim.diagnose.effects import candidates
    from hydrasim.diagnose.loop import _acts_on
    c = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t.yaml")
    boom = read_log(ROOT / "data" / "excavator-field" / "boom_updown.csv")
    lib = {x.name: x for x in candidates(c, None)}
    (rp, base), = ReplaySet(c, [boom], [], None, None, 1e-5).runs([])
    for name in ("end_cushion(arm_cyl)", "cushion_throttle(arm_cyl)",
                 "end_cushion(bucket_cyl)", "cushion_throttle(bucket_cyl)"):
        cand = lib[name]
        assert not _acts_on(cand, boom, rp, c), name
        sim = ReplaySet(c, [boom], [p.refs for p in cand.params], None, None,
                        1e-5).runs(cand.probe)[0][1]
        for col, y in base.items():
            np.testing.assert_array_equal(sim[col], y, err_msg=f"{name}: {col}")
    assert _acts_on(lib["end_cushion(boom_cyl+boom_cyl_2)"], boom, rp, c)
    assert _acts_on(lib["cushion_throttle(boom_cyl+boom_cyl_2)"], boom, rp, c)


def _scripted_rounds(script, calls):
    """A stand-in for the loop's round: ``script`` maps the names accepted so
    far to [(candidate, value, holdout cost)] fitted that round (the first
    the best); every one qualifies. Records each call's accepted names."""
    from types import SimpleNamespace
    from hydrasim.diagnose.loop import Round, _entries

    def fake(ctx, path):
        done = tuple(c.name for c in path.accepted)
        calls.append(done)
        lib = {c.name: c for c in path.lib}
        tried = []
        for name, value, cost in script.get(done, []):
            cal = SimpleNamespace(values=np.append(path.values, value), cost=1.0,
                                  ci95=np.vstack([path.ci, [[0.5 * value, 2 * value]]]),
                                  holdout_cost_after=cost)
            tried.append({"name": name, "evidence": 0.5, "values": [value],
                          "ci95": [[0.5 * value, 2 * value]], "units": [""],
                          "at_bound": [""], "fit_cost": 1.0, "holdout_cost": cost,
                          "gain": 1.0 - cost / path.cost_hold, "significant": True,
                          "wall": 0.0, "cal": cal, "cand": lib[name], "kept": True})
        best = (lib[tried[0]["name"]], tried[0]) if tried else None
        path.runners_up = {t["name"] for t in tried[1:]}
        rnd = Round(1.0, [(t["name"], 0.5) for t in tried],
                    _entries(tried),
                    best[0].name if best else None, {}, {})
        return rnd, best, tried, []           # nothing deferred to a last batch
    return fake


def test_a_close_round_is_followed_one_round_further_on_both(tmp_path, monkeypatch):
    """Round 1's winner A (Coulomb friction, holdout cost to 0.57 of the
    start) and its close second B (viscous friction, to 0.60): after A
    nothing gains, after B the internal leakage C takes the cost to 0.48. The
    loop follows both one round further and keeps B then C (the greedy loop
    would stop at A); the branch's next round is not run again; the report
    says which branch was kept and why. With a stricter ``lookahead`` the
    round is not close: A alone."""
    import hydrasim.diagnose.loop as loop
    from hydrasim.diagnose.report import text
    fit, hold = logs_with(tmp_path, {})
    c = hydrasim.load_circuit(CIRCUIT)
    start = loop._cost(ReplaySet(c, [hold], [], None, None, 1e-7).residual(np.array([])))
    A, B, C = "coulomb_friction(cyl)", "viscous_friction(cyl)", "internal_leakage(cyl)"
    script = {(): [(A, 1500.0, 0.57 * start), (B, 2000.0, 0.60 * start)],
              (B,): [(C, 1e-12, 0.48 * start)]}
    calls = []
    monkeypatch.setattr(loop, "_round", _scripted_rounds(script, calls))
    d = diagnose(c, [fit], [hold], workers=1)
    assert calls == [(), (A,), (B,), (B, C)]       # (B,) once: its round is kept, not rerun
    assert d.accepted == [B, C]
    assert [r.accepted for r in d.rounds] == [B, C, None]
    look = d.rounds[0].lookahead
    assert [b["name"] for b in look] == [A, B] and [b["next"] for b in look] == [None, C]
    assert look[0]["holdout_cost"] == pytest.approx(0.57 * start)
    assert look[1]["holdout_cost"] == pytest.approx(0.48 * start)
    report = text(d)
    assert "close round" in report and f"then {C}" in report and "kept" in report
    assert "its branch ends higher" in report
    calls.clear()
    d = diagnose(c, [fit], [hold], workers=1, lookahead=0.99)   # B gains 0.93 of A's
    assert calls == [(), (A,)] and d.accepted == [A] and not d.rounds[0].lookahead


def test_settings_out_of_range_and_unknown_effects_are_refused_on_the_command_line(capsys):
    """Refused before any simulation, saying what to give instead."""
    import hydrasim.cli as cli
    log = ROOT / "data" / "excavator-field" / "boom_updown.csv"
    assert cli.main(["diagnose", str(ROOT / "circuits" / "excavator_20t.yaml"), str(log),
                     "--lookahead", "-0.5"]) == 1
    err = capsys.readouterr().err
    assert "--lookahead -0.5" in err and ">= 0" in err and "Traceback" not in err
    for opt in ("--depth", "--max-effects", "--top-k", "--workers"):   # by the parser
        with pytest.raises(SystemExit) as exc:
            cli.main(["diagnose", str(ROOT / "circuits" / "excavator_20t.yaml"), str(log),
                      opt, "0"])
        assert exc.value.code == 2
        err = capsys.readouterr().err
        assert f"argument {opt}: give a whole number >= 1, got '0'" in err, err
    for opts, says in ((["--min-gain", "-1"], "0 <= share < 1"),
                       (["--effects", "coulomb_friction,nosuch"], "'nosuch': not offered")):
        assert cli.main(["diagnose", str(ROOT / "circuits" / "excavator_20t.yaml"), str(log)]
                        + opts) == 1, opts
        err = capsys.readouterr().err
        assert says in err and "Traceback" not in err, err
    assert "offered: back_pressure, bulk_modulus," in err     # what to give instead


def test_settings_out_of_range_are_refused_from_python():
    c = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t.yaml")
    for kw, says in (({"depth": 0}, "--depth 0 (depth=0)"), ({"top_k": 1.5}, "--top-k 1.5"),
                     ({"workers": 0}, "--workers 0"), ({"max_effects": -1}, ">= 1")):
        with pytest.raises(HydrasimError, match=re.escape(says)):
            diagnose(c, [], **kw)


def test_the_spread_is_the_evidence_without_the_log_that_shows_it_best():
    """Three logs' residuals side by side. A change that removes all of the
    third log's residual and touches nothing else scores 0 (the other logs
    do not show it); one along the first log's residual and half along the
    second's scores the second's share; a log asking for the step against
    the way the pooled residual asks counts nothing; one log: its own share."""
    from hydrasim.diagnose.loop import _spread
    rng = np.random.default_rng(3)
    e = rng.normal(size=30)
    cuts = [0, 10, 20, 30]
    only_third = np.zeros(30)
    only_third[20:] = -e[20:]
    assert _spread([(only_third, e)], cuts, 1) == 0.0
    two = np.zeros(30)
    two[:10] = -e[:10]
    half = rng.normal(size=10)
    half -= half @ e[10:20] / (e[10:20] @ e[10:20]) * e[10:20]     # orthogonal to log 2's e
    half *= np.linalg.norm(e[10:20]) / np.linalg.norm(half)
    two[10:20] = -e[10:20] + half                                   # 45 deg off: share 0.5
    assert _spread([(two, e)], cuts, 1) == pytest.approx(0.5)
    assert _spread([(two, e)], cuts, -1) == 0.0                     # the other way
    # the better of the full and the averaged pair counts, log by log
    assert _spread([(two, e), (only_third, e)], cuts, 1) == pytest.approx(1.0)
    assert _spread([(two[:10], e[:10])], [0, 10], 1) == pytest.approx(1.0)


def test_the_report_says_which_candidates_a_second_batch_fitted():
    """A candidate fitted in a round's second batch is reported with its
    pooled evidence and its evidence without the log that shows it best (what
    ranked it); a first-batch one is not."""
    from hydrasim.diagnose.loop import Diagnosis, Round
    from hydrasim.diagnose.report import text

    def fitted(name, gain, batch):
        return {"name": name, "values": [1.0], "ci95": [(0.5, 1.5)], "units": ["Pa"],
                "significant": True, "gain": gain, "evidence": 0.199, "batch": batch}
    r = Round(10.0, [("a", 0.8), ("b", 0.199)], [fitted("a", -0.02, 1), fitted("b", 0.357, 2)],
              "b", {}, {}, spread={"a": 0.0, "b": 0.478})
    d = Diagnosis([], np.array([]), np.zeros((0, 2)), [], [r], start_params=[],
                  start_values=np.array([]))
    lines = text(d).splitlines()
    b = next(line for line in lines if "fitted b" in line)
    assert "batch 2: evidence 0.199, 0.478 without the log that shows it best" in b
    assert "ACCEPTED" in b
    assert "batch" not in next(line for line in lines if "fitted a" in line)


def test_a_diagnosis_on_two_cores_is_the_diagnosis_on_one(tmp_path):
    """Every run of a diagnosis is a job of its pool (fits side by side in
    threads): which worker runs which job must not change a bit of the
    answer. The open-centre bypass case, on one process and on two."""
    truth = OC_CASES["valve_bypass"][0]
    fit, hold = logs_with(tmp_path, truth, OC, LINE_TRACES)
    one = diagnose(hydrasim.load_circuit(OC), [fit], [hold], workers=1)
    two = diagnose(hydrasim.load_circuit(OC), [fit], [hold], workers=2)
    assert one.accepted and one.accepted == two.accepted
    assert np.array_equal(one.values, two.values)
    assert [r.evidence for r in one.rounds] == [r.evidence for r in two.rounds]
    assert [m.nrmse for m in one.after_holdout] == [m.nrmse for m in two.after_holdout]
    # the work is the same too: the simulations counted (pool jobs run and the rounds'
    # reference runs) and the jobs handed back
    assert one.runs == two.runs > 0 and one.repeats == two.repeats > 0


def test_the_dig_example_carries_over_what_a_free_air_diagnosis_changed(tmp_path):
    """examples/diagnose_digs.py --hydraulics: the values a diagnosed copy of
    the datasheet circuit changed (here the fluid's bulk modulus, the tank's
    pressure and a pressure reading's lag, written as hydrasim diagnose
    writes them) are set in
    the soil circuit, and nothing else (unset parameters, NaN in both, are
    not changes)."""
    import importlib.util
    spec = importlib.util.spec_from_file_location("diagnose_digs",
                                                  ROOT / "examples" / "diagnose_digs.py")
    ex = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(ex)
    text = (ROOT / "circuits" / "excavator_20t.yaml").read_text()
    text = text.replace("file: ../linkage/", f"file: {ROOT / 'linkage'}/")
    text = text.replace("  bulk_modulus: 1.5 GPa", "  bulk_modulus: 2.13564e+09 Pa", 1)
    text = text.replace("  tank: {type: tank}", "  tank: {type: tank, pressure: 273207 Pa}", 1)
    text = text.replace("    arm_cyl.p_cap: arm_cyl.p_cap",
                        "    arm_cyl.p_cap: {trace: arm_cyl.p_cap, lag: 4.5 ms}", 1)
    diagnosed = tmp_path / "excavator_20t.diagnosed.yaml"
    diagnosed.write_text(text)
    soil = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t_soil.yaml")
    changed = ex.carry_over(soil, str(diagnosed), str(ROOT / "circuits" / "excavator_20t.yaml"))
    assert changed == ["fluid.bulk_modulus: 1.5e+09 -> 2.13564e+09",
                       "tank.pressure: 101325 -> 273207", "channel arm_cyl.p_cap.lag: 0 -> 0.0045"]
    assert soil.fluid.bulk_modulus == 2.13564e9 and soil.component("tank")["pressure"] == 273207.0
    spec = soil.channels["compare"]["arm_cyl.p_cap"]
    assert spec["trace"] == "arm_cyl.p_cap" and spec["lag"] == pytest.approx(4.5e-3, rel=1e-12)

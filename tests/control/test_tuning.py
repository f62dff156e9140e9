"""Tuning helpers: margins, bandwidth and step metrics against closed-form
results; Ziegler-Nichols against the known ultimate gain; the optimiser's
design meets its constraints and is a constrained optimum; the opened loop
closes back to the linearised closed-loop circuit."""
import math

import control
import numpy as np
import pytest
from scipy.optimize import brentq

import hydrasim
from hydrasim.control import (PIDGains, analyse, linearise, open_loop, step_metrics, tune,
                               ultimate_gain, ziegler_nichols)
from hydrasim.control.tuning import _margins, _Plant
from hydrasim.errors import HydrasimError
from tests.conftest import ROOT


def ss(num, den):
    return control.tf2ss(control.tf(num, den))


def test_margins_of_k_over_s_s1_s2():
    # L = K / (s (s+1) (s+2)): phase -180 deg at w = sqrt(2), |L| = K/6 there
    k = 2.0
    m = _margins(_Plant(ss([k], [1, 3, 2, 0])), PIDGains(1.0))
    assert m.w_phase_crossover == pytest.approx(math.sqrt(2), rel=1e-6)
    assert m.gain_margin_db == pytest.approx(20 * math.log10(6 / k), rel=1e-6)
    # |L| = 1: x (x + 1) (x + 4) = k^2 with x = w^2
    x = max(r.real for r in np.roots([1, 5, 4, -k * k]) if abs(r.imag) < 1e-12)
    wc = math.sqrt(x)
    assert m.w_gain_crossover == pytest.approx(wc, rel=1e-6)
    pm = 90 - math.degrees(math.atan(wc) + math.atan(wc / 2))
    assert m.phase_margin_deg == pytest.approx(pm, rel=1e-6)
    # python-control's stability margin (an independent implementation) is 1/Ms
    sm = control.stability_margins(control.tf([k], [1, 3, 2, 0]))[2]
    assert 1 / m.sensitivity_peak == pytest.approx(sm, rel=1e-3)


def test_integrator_loop_is_a_first_order_lag():
    # P = 1/(tau s), kp = 1: T = 1/(tau s + 1), PM 90 deg, no phase crossover
    tau = 0.05
    rep = analyse(ss([1], [tau, 0]), PIDGains(1.0), t_end=1.0)
    assert rep.stable
    assert rep.margins.phase_margin_deg == pytest.approx(90, abs=1e-6)
    assert rep.margins.gain_margin_db == math.inf
    assert rep.bandwidth == pytest.approx(1 / tau, rel=1e-3)
    assert rep.step.rise_time == pytest.approx(tau * math.log(9), rel=2e-3)
    assert rep.step.settling_time == pytest.approx(tau * math.log(50), rel=5e-3)
    assert rep.step.overshoot_pct == 0 and abs(rep.step.final_error) < 1e-6


def test_step_metrics_of_a_second_order_response():
    zeta, wn = 0.5, 10.0
    t = np.linspace(0, 3, 300001)
    wd = wn * math.sqrt(1 - zeta ** 2)
    y = 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta ** 2)
                                      * np.sin(wd * t))
    m = step_metrics(t + 0.5, 2.0 + 3.0 * y, 0.5, 2.0, 5.0)     # offset, scaled, delayed

    def f(x):
        return 1 - math.exp(-zeta * wn * x) * (math.cos(wd * x) + zeta / math.sqrt(1 - zeta ** 2)
                                               * math.sin(wd * x))
    assert m.overshoot_pct == pytest.approx(100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta ** 2)),
                                            rel=1e-6)
    t10 = brentq(lambda x: f(x) - 0.1, 0.0, math.pi / wd)
    t90 = brentq(lambda x: f(x) - 0.9, 0.0, math.pi / wd)
    assert m.rise_time == pytest.approx(t90 - t10, abs=1e-6)
    # the last exit from the 2 % band, by root finding on the closed form
    # between two extrema of the oscillation (every pi / wd)
    ext = [k * math.pi / wd for k in range(1, 20)]
    last = max(k for k in range(len(ext) - 1) if abs(f(ext[k]) - 1) > 0.02)
    ts = brentq(lambda x: abs(f(x) - 1) - 0.02, ext[last], ext[last + 1])
    assert m.settling_time == pytest.approx(ts, abs=1e-6)
    assert abs(m.final_error) < 1e-6                # exp(-zeta wn 3 s) = 3e-7 left


def test_ziegler_nichols_on_a_triple_lag():
    # 1/(s+1)^3: phase -180 at w = sqrt(3), |P| = 1/8 -> K_u = 8, T_u = 2 pi / sqrt(3)
    p = ss([1], [1, 3, 3, 1])
    ku, tu = ultimate_gain(p)
    assert ku == pytest.approx(8, rel=1e-6) and tu == pytest.approx(2 * math.pi / math.sqrt(3), rel=1e-6)
    g = ziegler_nichols(p, "PID")
    assert (g.kp, g.ki, g.kd) == pytest.approx((4.8, 4.8 / (tu / 2), 4.8 * tu / 8), rel=1e-6)
    assert ziegler_nichols(p, "P").kp == pytest.approx(4.0, rel=1e-6)


def test_tune_meets_constraints_on_every_plant_and_is_a_constrained_optimum():
    plants = [ss([1], [1, 3, 2, 0]), ss([1.5], [0.5, 2.5, 2, 0])]    # gain and lag vary
    res = tune(plants, "PI", "itae", gm_min_db=8.0, pm_min_deg=50.0, t_end=30.0)
    for rep in res.reports:
        assert rep.stable
        assert rep.margins.gain_margin_db >= 8.0 - 0.05
        assert rep.margins.phase_margin_deg >= 50.0 - 0.05
    # a larger proportional gain breaks a constraint; a smaller one costs ITAE
    def itae(g):
        total = 0
        for r in (analyse(p, g, 30.0) for p in plants):
            total += np.trapezoid(r.t * np.abs(1 - r.y), r.t)
        return total
    g = res.gains
    up = PIDGains(g.kp * 1.03, g.ki, g.kd, g.tf)
    down = PIDGains(g.kp * 0.97, g.ki, g.kd, g.tf)
    worst_up = min(min(r.margins.gain_margin_db - 8, r.margins.phase_margin_deg - 50)
                   for r in (analyse(p, up, 30.0) for p in plants))
    assert worst_up < 0 or itae(up) > itae(g)
    assert itae(down) > itae(g) * 0.999


def test_tune_reports_an_impossible_specification():
    # an integrating plant with a lag never has 95 deg of phase margin under P
    with pytest.raises(HydrasimError, match="no P gains meet"):
        tune(ss([1], [1, 3, 2, 0]), "P", gm_min_db=6, pm_min_deg=95)
    with pytest.raises(HydrasimError, match="controller structure"):
        tune(ss([1], [1, 1]), "PIDF")


@pytest.fixture(scope="module")
def servo():
    return hydrasim.simulate(hydrasim.load_circuit(ROOT / "circuits" / "servo_position.yaml"))


def test_opened_loop_closes_to_the_linearised_circuit(servo):
    """C P / (1 + C P) from the opened loop equals the linear model of the
    whole closed-loop circuit (its real pid component) from the set point."""
    lp = open_loop(servo, 0.9)
    assert lp.measurement == "sensor.out" and lp.setpoint == "setpoint.out"
    assert lp.gains == PIDGains(40.0)                  # the circuit's pid: kp 40, T_f 0.01 s
    closed = linearise(servo, 0.9, ["setpoint.final"], ["sensor.out"])
    for w in (1.0, 10.0, 60.0, 300.0, 2000.0):
        L = lp.gains.response(np.array([w]))[0] * complex(lp.plant(1j * w))
        assert complex(closed(1j * w)) == pytest.approx(L / (1 + L), rel=1e-4)


def test_open_loop_names_the_controllers(servo):
    with pytest.raises(HydrasimError, match="not a pid controller.*controllers: pid"):
        open_loop(servo, 0.9, "pidd")


def test_a_drift_mode_outside_the_loop_is_reported_not_called_a_loop_instability():
    # a loop plant 1/(s (s+1) (s+2)) beside a creeping mode (+0.01 1/s) that
    # the loop neither drives nor sees
    p = ss([1], [1, 3, 2, 0])
    a = np.block([[p.A, np.zeros((3, 1))], [np.zeros((1, 3)), np.array([[0.01]])]])
    both = control.ss(a, np.vstack([p.B, [[0.0]]]), np.hstack([p.C, [[0.0]]]), p.D)
    rep = analyse(both, PIDGains(1.0), t_end=30.0)
    assert rep.stable and rep.drift_modes == pytest.approx([0.01])
    assert "drifts outside the loop" in rep.summary()
    # beyond the ultimate gain (6) the loop itself is unstable
    assert not analyse(both, PIDGains(7.0), t_end=30.0).stable
    assert analyse(p, PIDGains(5.9), t_end=30.0).stable

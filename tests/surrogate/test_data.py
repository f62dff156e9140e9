"""Actuator records from a log: the velocity is the rate of the cylinder
length (against the analytic derivative), the load the chamber force."""
import math

import numpy as np
import pytest

import hydrasim
from hydrasim.fielddata import Log
from hydrasim.surrogate import actuator_sequence
from tests.conftest import ROOT


def test_velocity_and_load_from_a_log():
    c = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t.yaml")
    t = np.arange(0, 4, 0.01)
    w = 2 * math.pi * 0.8
    length = 2.4 + 0.2 * np.sin(w * t)
    p_cap, p_rod = 8e6 + 2e6 * np.cos(t), 1e6 + 0.5e6 * np.sin(t)
    cols = {"arm.cmd": np.sin(t), "arm_cyl.length": length, "arm_cyl.p_cap": p_cap,
            "arm_cyl.p_rod": p_rod}
    log = Log("synthetic", "", t, cols, {k: "" for k in cols}, {k: "" for k in cols})
    s = actuator_sequence(log, c, "arm")
    inner = slice(5, -5)                         # the filter's ends are one-sided
    # a 7-point quadratic Savitzky-Golay slope is sum(k y_k) / (h sum k^2): on a
    # sine it returns the exact derivative times sum(k sin(k w h)) / (w h sum k^2)
    k, x = np.arange(-3, 4), w * 0.01
    attenuation = np.sum(k * np.sin(k * x)) / (x * np.sum(k * k))     # 0.99705
    exact = 0.2 * w * np.cos(w * t)
    assert np.max(np.abs(s.velocity - attenuation * exact)[inner]) < 1e-9
    a_cap = math.pi / 4 * 0.135 ** 2             # the circuit's arm cylinder, 135/95 mm
    a_rod = a_cap - math.pi / 4 * 0.095 ** 2
    assert s.load == pytest.approx(a_cap * p_cap - a_rod * p_rod, rel=1e-12)
    assert s.dt == pytest.approx(0.01)


def test_records_from_a_model_run_are_consistent():
    from hydrasim.surrogate.data import model_sequence
    c = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t_autodig.yaml")
    r = hydrasim.simulate(c, t_end=3.0)
    s = model_sequence(r, "arm")
    assert s.dt == pytest.approx(0.01)
    assert np.array_equal(s.command, r["autodig.arm"])          # what feeds the arm valve
    # the velocity integrates to the cylinder length's change, within the
    # trapezoid rule's error bound h^2/12 int|v''| dt
    from scipy.integrate import cumulative_trapezoid
    length = r["att.arm_cyl_length"]
    travelled = cumulative_trapezoid(s.velocity, r.t, initial=0.0)
    bound = 0.01 / 12 * np.sum(np.abs(np.diff(s.velocity, 2)))
    assert np.ptp(length) > 0.3                                   # the arm really moves
    assert np.max(np.abs(travelled - (length - length[0]))) < bound
    a_cap = math.pi / 4 * 0.135 ** 2
    a_rod = a_cap - math.pi / 4 * 0.095 ** 2
    assert s.load == pytest.approx(a_cap * r["arm_cyl.p_cap"] - a_rod * r["arm_cyl.p_rod"])

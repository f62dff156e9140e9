"""The example circuits of circuits/ run and do what their comments say."""
import numpy as np
import pytest

import hydrasim
from tests.conftest import ROOT


def test_servo_position_loop_settles_at_set_point():
    r = hydrasim.simulate(hydrasim.load_circuit(ROOT / "circuits" / "servo_position.yaml"),
                          t_end=1.0)
    x = r["cyl.x"]
    assert abs(r.at("cyl.x", 0.19) - 0.1) < 1e-5          # holds before the step
    assert x.max() < 0.2 + 0.002                            # overshoot under 2 % of the move
    after = r.t > 0.7
    assert np.all(np.abs(x[after] - 0.2) < 2e-5)            # settled within 20 um
    # supply held by the relief valve, the valve back at centre
    assert r["node:supply.p"][-1] == pytest.approx(21.17e6, rel=0.01)
    assert abs(r["valve.spool"][-1]) < 1e-6


def test_open_centre_lift_raises_holds_and_lowers():
    r = hydrasim.simulate(hydrasim.load_circuit(ROOT / "circuits" / "open_centre_lift.yaml"))
    x = r["cyl.x"]
    lift = r.at("cyl.x", 3.0) - r.at("cyl.x", 1.5)
    # full stroke: the whole pump flow (60 L/min less the bypass) lifts the load
    assert lift / 1.5 == pytest.approx(1e-3 / (np.pi * 0.1 ** 2 / 4), rel=0.05)
    assert abs(r.at("cyl.x", 4.0) - r.at("cyl.x", 3.5)) < 1e-4    # holds in neutral
    assert r.at("cyl.x", 6.0) < r.at("cyl.x", 4.0) - 0.1           # lowers
    # in neutral the pump idles on the bypass; while lifting it carries the load
    assert r.at("node:supply.p", 4.0) < 0.5e6
    # Newton over the lift: the impulse of hydraulic force - friction - weight
    # equals the momentum change of the 2 t load (the oil column rings, so a
    # single instant is not steady)
    m = (r.t >= 1.5) & (r.t <= 3.0)
    net = r["cyl.force_hydraulic"] - r["cyl.force_friction"] + r["cyl.force_end_stop"] - 2000 * 9.81
    impulse = np.trapezoid(net[m], r.t[m])
    dmom = 2000 * (r.at("cyl.v", 3.0) - r.at("cyl.v", 1.5))
    assert impulse == pytest.approx(dmom, abs=1e-3 * 2000 * 9.81 * 1.5)
    assert r.at("cyl.p_cap", 2.0) > 2000 * 9.81 / (np.pi * 0.1 ** 2 / 4)
    assert x.min() > -1e-3


def test_two_sections_share_one_pump():
    r = hydrasim.simulate(hydrasim.load_circuit(ROOT / "circuits" / "open_centre_two_sections.yaml"))
    # section 1 alone lifts; section 2 alone pushes; the centre gallery carries the bypass
    assert r.at("lift.x", 2.5) > r.at("lift.x", 0.5) + 0.1
    assert abs(r.at("push.x", 2.5) - r.at("push.x", 0.5)) < 1e-3
    assert r.at("push.x", 4.5) > r.at("push.x", 3.0) + 0.1
    assert abs(r.at("lift.x", 4.5) - r.at("lift.x", 3.0)) < 1e-3
    # neutral: the pump pressure is the two bypass drops in series
    p_c = r.at("node:centre.p", 9.9) - 101325
    p_s = r.at("node:supply.p", 9.9) - 101325
    assert p_s == pytest.approx(2 * p_c, rel=0.05)

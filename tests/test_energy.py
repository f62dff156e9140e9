"""Per-component flows and power from the assembled residual
(hydrasim.energy), checked against the components' own output traces."""
import numpy as np
import pytest

import hydrasim
from hydrasim import energy
from tests.conftest import ROOT


@pytest.fixture(scope="module")
def servo():
    c = hydrasim.load_circuit(ROOT / "circuits" / "servo_position.yaml")
    r = hydrasim.simulate(c, t_end=0.6, output_step=1e-4, rtol=1e-8)
    return r, *energy.audit(r)


def test_pump_and_relief_power_match_their_outputs(servo):
    r, acc, parts = servo
    t = r.t
    pump = -np.trapezoid((r["pump.outlet.p"] - r["pump.inlet.p"]) * r["pump.q"], t)
    relief = np.trapezoid((r["relief.P.p"] - r["relief.T.p"]) * r["relief.q"], t)
    assert acc.energy["pump"] == pytest.approx(pump, rel=1e-9)
    assert acc.energy["relief"] == pytest.approx(relief, rel=1e-9)
    assert relief > 0.5 * -pump                   # most of the pump power blows off


def test_cylinder_power_is_hydraulic_minus_mechanical(servo):
    r, acc, parts = servo
    hyd = r["cyl.A.p"] * r["cyl.q_cap"] - r["cyl.B.p"] * r["cyl.q_rod"]   # in at A, out at B
    # what the cylinder does not pass on to its rod: friction, stops, ambient pressure
    mech = (r["cyl.force_hydraulic"] - r["cyl.force_friction"] + r["cyl.force_end_stop"]) \
        * r["cyl.v"]
    assert np.allclose(parts.power["cyl"], hyd - mech, rtol=1e-6,
                       atol=1e-9 * np.max(np.abs(hyd)))


def test_flows_balance_and_passive_elements_only_dissipate(servo):
    r, acc, parts = servo
    for name in ("pump", "relief", "valve", "hose_A", "hose_B"):
        net = parts.flow[name].sum(axis=1)
        assert np.max(np.abs(net)) <= 1e-12 * np.max(np.abs(parts.flow[name])) + 1e-18, name
    for name in ("relief", "valve"):
        assert np.min(parts.power[name]) >= -1e-9 * np.max(-parts.power["pump"]), name
    assert "relief" in acc.table() and "[J]" in acc.table()

"""The 20 t excavator model: static equilibrium by virtual work, and the
simulate-and-compare main job on a bundled field log."""
import numpy as np
import pytest

import hydrasim
from hydrasim import compare
from hydrasim.fielddata import read_log
from tests.conftest import ROOT

CIRCUIT = ROOT / "circuits" / "excavator_20t.yaml"
LOGS = ROOT / "data" / "excavator-field"


def test_machine_holds_its_pose_and_cylinders_carry_the_gravity_torque():
    c = hydrasim.load_circuit(CIRCUIT)
    # the datasheet machine has no friction: joint damping lets the oil-column
    # ringing after the start (chambers at atmosphere, the boom settles onto its
    # oil) die out so the static state can be checked
    c.component("att").values["joint_damping"] = np.array([3e5, 5e4, 1e4])
    r = hydrasim.simulate(c, t_end=4.0, output_step=0.01)
    lk = c.component("att").linkage
    for j in ("boom", "arm", "bucket"):
        assert np.ptp(r[f"att.{j}_angle"][r.t > 3.0]) < np.radians(0.05)   # it holds
    # what is left is a slow sub-0.05 deg sway: check the joint balance with it,
    # tau_cyl = M qdd + h - g + c qd, and the boom's cap pressure behind tau_cyl
    k = len(r.t) - 50
    q = [r[f"att.q_{j}"][k] for j in ("boom", "arm", "bucket")]
    qd = np.array([r[f"att.w_{j}"][k] for j in ("boom", "arm", "bucket")])
    qdd = np.array([np.gradient(r[f"att.w_{j}"], r.t)[k] for j in ("boom", "arm", "bucket")])
    M, h, g = lk.dynamics(q, qd)
    need = M @ qdd + h - g + np.array([3e5, 5e4, 1e4]) * qd
    tau = np.array([r[f"att.tau_{j}"][k] for j in ("boom", "arm", "bucket")])
    np.testing.assert_allclose(tau, need, rtol=2e-3, atol=50.0)
    assert abs(need[0] + g[0]) < 0.02 * abs(g[0])          # nearly static: gravity dominates
    _, J = lk.lengths(q)
    cyl = c.component("boom_cyl")
    a_a, a_b, a_face = cyl.areas()
    force = 2 * (r["boom_cyl.p_cap"][k] * a_a - r["boom_cyl.p_rod"][k] * a_b - 101325 * a_face)
    assert force * J[0] == pytest.approx(need[0], rel=2e-3)


def test_compare_boom_log_end_to_end():
    cmp = compare.compare(hydrasim.load_circuit(CIRCUIT), read_log(LOGS / "boom_updown.csv"))
    m = {x.channel: x for x in cmp.metrics if x.phase == "all"}
    assert set(m) >= {"boom.angle", "boom_cyl.p_cap", "pump1.p", "arm_cyl.p_rod"}
    assert m["boom.angle"].r > 0.99          # the datasheet model moves the boom like the log
    assert all(x.n == len(cmp.t) for x in m.values())
    # the model starts where the log starts
    assert cmp.simulated["boom.angle"][0] == pytest.approx(cmp.measured["boom.angle"][0], abs=1e-9)
    assert cmp.simulated["boom_cyl.p_cap"][0] == pytest.approx(cmp.measured["boom_cyl.p_cap"][0],
                                                               rel=1e-6)


def test_dig_log_marks_the_in_soil_phase():
    cmp = compare.compare(hydrasim.load_circuit(CIRCUIT), read_log(LOGS / "dig_1m.csv"))
    phases = {x.phase for x in cmp.metrics}
    assert {"all", "in soil", "free"} <= phases
    soil = next(x for x in cmp.metrics if x.phase == "in soil")
    assert 100 < soil.n < len(cmp.t) - 100


def test_a_log_pose_outside_the_joint_range_is_a_clear_error(tmp_path):
    from hydrasim import HydrasimError
    text = (LOGS / "boom_updown.csv").read_text().splitlines()
    head = text[0].split(",")
    k = head.index("boom.angle [rad]")
    row = text[1].split(",")
    row[k] = "1.5"                                   # 86 deg: beyond the boom's stroke
    text[1] = ",".join(row)
    bad = tmp_path / "bad_pose.csv"
    bad.write_text("\n".join(text) + "\n")
    with pytest.raises(HydrasimError) as e:
        compare.compare(hydrasim.load_circuit(CIRCUIT), read_log(bad))
    assert "boom_angle_init" in str(e.value) and "outside the joint range" in str(e.value)

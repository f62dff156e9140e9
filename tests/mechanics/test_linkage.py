"""Excavator linkage: kinematics round trip, moment arms, datasheet points,
and energy conservation of the free chain."""
import math

import numpy as np
import pytest

import hydrasim
from hydrasim.mechanics import load_linkage
from tests.conftest import ROOT, circuit, shared

LINKAGE = ROOT / "linkage" / "excavator_20t.yaml"


@pytest.fixture(scope="module")
def lk():
    return load_linkage(LINKAGE)


def grid(lk, n=25):
    lo, hi = lk.joint_limits[:, 0], lk.joint_limits[:, 1]
    s = np.linspace(0, 1, n)
    return [lo + (hi - lo) * np.array([a, b, c]) for a in s for b in s[::4] for c in s]


def test_round_trip_angles_lengths_angles(lk):
    worst = 0.0
    for q in grid(lk):
        L, _ = lk.lengths(q)
        worst = max(worst, float(np.max(np.abs(lk.angles(L) - q))))
    assert worst < 1e-9


def test_moment_arms_equal_finite_differences(lk):
    h = 1e-6
    for q in grid(lk, 9):
        L, J = lk.lengths(q)
        for j in range(3):
            dq = np.zeros(3)
            dq[j] = h
            fd = (lk.lengths(q + dq)[0][j] - lk.lengths(q - dq)[0][j]) / (2 * h)
            assert J[j] == pytest.approx(fd, rel=1e-7, abs=1e-9)


def test_joint_limits_are_the_cylinder_strokes(lk):
    """At the datasheet's joint limits each cylinder is at its end of stroke."""
    rng = np.sort(lk.length_range(), axis=1)
    np.testing.assert_allclose(rng[:, 0], [1.85, 2.00, 1.62], atol=2e-4)
    np.testing.assert_allclose(rng[:, 1], [3.15, 3.49, 2.74], atol=2e-4)


def test_reference_pose_points_match_the_datasheet(lk):
    q = np.radians([30, -90, -90])
    for name, want in [("arm_pin", (5.6839, 5.345)), ("bucket_pin", (7.2389, 2.6517)),
                       ("rocker_joint", (7.7819, 2.9173)), ("tooth_tip", (5.9832, 1.9267))]:
        np.testing.assert_allclose(lk.point_machine(name, q), want, atol=1e-4)


def test_tip_jacobian_equals_finite_differences(lk):
    q = np.radians([10, -70, -40])
    p, J = lk.tip(q)
    for j in range(3):
        dq = np.zeros(3)
        dq[j] = 1e-6
        fd = (lk.tip(q + dq)[0] - lk.tip(q - dq)[0]) / 2e-6
        np.testing.assert_allclose(J[:, j], fd, rtol=1e-6, atol=1e-9)


def test_logged_lengths_follow_from_logged_angles(lk):
    from hydrasim.fielddata import read_log
    log = read_log(shared("data/excavator-field/logs/dig_1m.csv"))
    for k in range(0, len(log.t), 50):
        q = [log.column(f"{j}.angle")[k] for j in ("boom", "arm", "bucket")]
        L = [log.column(f"{j}_cyl.length")[k] for j in ("boom", "arm", "bucket")]
        np.testing.assert_allclose(lk.lengths(q)[0], L, atol=2e-6)


def _energy(lk, q, qd):
    """Kinetic + potential energy, written out independently of the kernel."""
    G = lk.G
    phi = np.cumsum(q)
    om = np.cumsum(qd)
    R = lambda a, v: np.array([math.cos(a) * v[0] - math.sin(a) * v[1],  # noqa: E731
                               math.sin(a) * v[0] + math.cos(a) * v[1]])
    dR = lambda a, v: np.array([-math.sin(a) * v[0] - math.cos(a) * v[1],  # noqa: E731
                                math.cos(a) * v[0] - math.sin(a) * v[1]])
    links = [(G[4], 0.0), (G[9], 0.0)]
    E = 0.0
    for i in range(3):
        m, c, inertia = G[23 + 4 * i], (G[24 + 4 * i], G[25 + 4 * i]), G[26 + 4 * i]
        pos = G[0:2].copy()
        vel = np.zeros(2)
        for k in range(i):
            pos += R(phi[k], links[k])
            vel += om[k] * dR(phi[k], links[k])
        pos += R(phi[i], c)
        vel += om[i] * dR(phi[i], c)
        E += 0.5 * m * vel @ vel + 0.5 * inertia * om[i] ** 2 + m * 9.81 * pos[1]
    return E


def test_free_chain_conserves_energy(lk):
    r = hydrasim.simulate(circuit(f"""
        simulation: {{t_end: 0.8 s, output_step: 5 ms, rtol: 1e-9}}
        components:
          att: {{type: excavator_linkage, file: {LINKAGE}, boom_angle_init: 40 deg,
                arm_angle_init: -100 deg, bucket_angle_init: -60 deg}}
        connections: []
    """))
    E = [_energy(lk, [r["att.q_boom"][k], r["att.q_arm"][k], r["att.q_bucket"][k]],
                 [r["att.w_boom"][k], r["att.w_arm"][k], r["att.w_bucket"][k]])
         for k in range(len(r.t))]
    drop = abs(_energy(lk, [r["att.q_boom"][-1], r["att.q_arm"][-1], r["att.q_bucket"][-1]],
                       [0, 0, 0]) - E[0])
    assert drop > 1e4                                    # it really fell
    assert np.ptp(E) < 1e-5 * drop


def test_a_linkage_file_is_read_once_while_unchanged_and_each_user_gets_its_own(
        tmp_path, monkeypatch):
    """load_linkage keeps what it read by path, modification time and size: a
    second load parses nothing and is a copy (changing one leaves the other),
    and a changed file is read again."""
    import yaml

    from hydrasim.mechanics import linkage as module
    parsed, safe_load = [], yaml.safe_load
    monkeypatch.setattr(module.yaml, "safe_load", lambda f: parsed.append(1) or safe_load(f))
    path = tmp_path / "linkage.yaml"
    text = LINKAGE.read_text()
    path.write_text(text)
    a, b = load_linkage(path), load_linkage(path)
    assert len(parsed) == 1
    assert a is not b and np.array_equal(a.G, b.G)
    a.G[0] += 1.0
    a.joint_limits[0, 0] = -9.0
    c = load_linkage(path)
    assert np.array_equal(c.G, b.G) and c.joint_limits[0, 0] == b.joint_limits[0, 0]
    assert "[[-40.85, 61.85]" in text
    path.write_text(text.replace("[[-40.85, 61.85]", "[[-41.85, 61.85]", 1))
    d = load_linkage(path)
    assert len(parsed) == 2
    assert math.degrees(d.joint_limits[0, 0]) == pytest.approx(-41.85)

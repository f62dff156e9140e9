"""Inverse statics: body-by-body moment balance, and recovering a known tip
force from the pressures and angles of a simulated machine."""
import numpy as np
import pytest

import hydrasim
from hydrasim.mechanics import load_linkage
from hydrasim.mechanics import statics as S
from tests.conftest import ROOT

LINKAGE = ROOT / "linkage" / "excavator_20t.yaml"


def test_each_body_balances_its_moments():
    lk = load_linkage(LINKAGE)
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = lk.joint_limits[:, 0] + rng.uniform(0.05, 0.95, 3) * np.ptp(lk.joint_limits, axis=1)
        st = S.solve(lk, q, rng.uniform(-3e5, 3e5, 3), payload=rng.uniform(0, 1500))
        scale = 1e-9 * (1 + np.abs(st.wrench).max() * 10)
        for body, m in S.moment_residuals(st).items():
            assert abs(m) < 1e3 * scale, body
        # force balance of each body holds by construction; the pins carry it
        assert np.all(np.isfinite(np.concatenate(list(st.pins.values()))))


def settled(**load):
    """The datasheet machine with ``load`` (the linkage's tip_force_x/z,
    tip_moment) settled on its oil for 5 s (damped joints): its result and the
    wrench the inverse statics read from its last pressures and angles."""
    c = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t.yaml")
    att = c.component("att")
    att.values.update(load)
    att.values["joint_damping"] = np.array([3e5, 5e4, 1e4])
    r = hydrasim.simulate(c, t_end=5.0, output_step=0.01)
    q = [r[f"att.q_{j}"][-1] for j in ("boom", "arm", "bucket")]
    F = []
    for name, n in (("boom_cyl", 2), ("arm_cyl", 1), ("bucket_cyl", 1)):
        a_a, a_b, face = c.component(name).areas()
        F.append(S.cylinder_forces(r[f"{name}.p_cap"][-1], r[f"{name}.p_rod"][-1], a_a, a_b, n,
                                   101325.0, face))
    return r, S.solve(att.linkage, q, F)


def test_tip_force_recovered_from_a_simulated_machine():
    """Push on the tooth tip with a known force, let the machine settle on its
    oil, then run the inverse statics on its pressures and angles."""
    _, st = settled(tip_force_x=-30e3, tip_force_z=40e3)
    assert st.wrench[0] == pytest.approx(-30e3, rel=0.01)
    assert st.wrench[1] == pytest.approx(40e3, rel=0.01)
    assert abs(st.wrench[2]) < 0.01 * 50e3 * 1.45


def test_tip_moment_recovered_from_a_simulated_machine():
    """A pure moment on the bucket (the linkage's tip_moment, 20 kN m
    counter-clockwise) read back by the inverse statics from the settled
    machine's pressures: the moment returns, the tip force stays nought."""
    r, st = settled(tip_moment=20e3)
    assert st.wrench[2] == pytest.approx(20e3, rel=0.01)
    assert abs(st.wrench[0]) < 300 and abs(st.wrench[1]) < 300
    # the rate output is the absolute angle's derivative: the joint rates' sum
    w = sum(r[f"att.w_{j}"] for j in ("boom", "arm", "bucket"))
    assert np.max(np.abs(w)) > 0.05                  # it moved while settling
    np.testing.assert_allclose(r["att.bucket_rate"], w, rtol=0, atol=1e-12)

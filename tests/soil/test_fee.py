"""FEE factors against independent results: Rankine's passive case,
Coulomb's passive thrust with wall friction and a sloping surface, the
wedge's force balance solved directly, and factors by hand."""
import math

import numpy as np
import pytest

from hydrasim.soil import FEE, coulomb_passive_force, n_factors, passive_force, wedge_balance


@pytest.mark.parametrize("phi_deg", [0.0, 20.0, 30.0, 40.0])
def test_vertical_smooth_blade_is_rankine_passive(phi_deg):
    phi = math.radians(phi_deg)
    soil = FEE(phi=phi, delta=0.0, cohesion=0.0 if phi_deg else 20e3, gamma=1800.0)
    F, beta = soil.resistance(depth=0.6, width=1.1, rho=math.radians(90))
    assert math.degrees(beta) == pytest.approx(45 - phi_deg / 2, abs=1e-4)
    assert F == pytest.approx(passive_force(1800.0, soil.cohesion, phi, 0.6, 1.1), rel=1e-8)


@pytest.mark.parametrize("phi_deg, delta_deg, alpha_deg", [
    (30, 0, 0), (30, 15, 0), (35, 20, 10), (35, 20, -10), (25, 10, 15), (40, 25, 5)])
def test_rough_vertical_blade_in_sloping_ground_is_coulomb_passive(phi_deg, delta_deg, alpha_deg):
    phi, delta, alpha = (math.radians(a) for a in (phi_deg, delta_deg, alpha_deg))
    soil = FEE(phi=phi, delta=delta, cohesion=0.0, gamma=1700.0)
    F, _ = soil.resistance(depth=0.8, width=1.0, rho=math.radians(90), alpha=alpha)
    assert F == pytest.approx(coulomb_passive_force(1700.0, phi, delta, alpha, 0.8, 1.0),
                              rel=1e-7)


def test_closed_form_equals_the_wedge_force_balance():
    rng = np.random.default_rng(3)
    for _ in range(200):
        soil = FEE(math.radians(rng.uniform(10, 45)), math.radians(rng.uniform(0, 35)),
                   rng.uniform(0, 30e3), rng.uniform(1200, 2200), rng.uniform(0, 10e3))
        rho = math.radians(rng.uniform(15, 110))
        alpha = math.radians(rng.uniform(-20, 20))
        hi = min(math.pi - soil.phi - rho - soil.delta, math.radians(89))
        lo = max(alpha, 0.0) + 0.01
        if hi - lo < 0.02:
            continue
        beta = rng.uniform(lo, hi - 0.01)
        args = (rng.uniform(0.05, 2.0), rng.uniform(0.5, 1.5), rho, beta, rng.uniform(0, 1.0),
                alpha)
        assert soil.force(*args) == pytest.approx(wedge_balance(soil, *args), rel=1e-9)


def test_factors_by_hand_at_45_degrees():
    # vertical, no friction, beta = 45 deg: N_w = cot(45)/(2 cot 45) = 1/2, N_c = 2
    n_w, n_c, n_q, n_a = n_factors(math.radians(90), 0.0, 0.0, math.radians(45))
    assert n_w == pytest.approx(0.5)
    assert n_c == pytest.approx(2.0)
    assert n_q == pytest.approx(1.0)
    assert n_a == pytest.approx(1.0)        # (1 - cot 90 cot 45) / D, D = 1
    # with phi = 30 deg at beta = 30 deg: cot30 tan60 / 2 = 3/2
    n_w, _, _, _ = n_factors(math.radians(90), 0.0, math.radians(30), math.radians(30))
    assert n_w == pytest.approx(1.5)
    # a surface rising at 20 deg ahead of a vertical smooth blade, beta = 50 deg:
    # s = cos20/sin110 = 1, r = cos20/sin30 = 2 cos20, wedge sin(140) s r / 2
    n_w, n_c, _, _ = n_factors(math.radians(90), 0.0, 0.0, math.radians(50), math.radians(20))
    r = 2 * math.cos(math.radians(20))
    assert n_w == pytest.approx(0.5 * r * math.sin(math.radians(140)) * math.sin(math.radians(50))
                                / math.sin(math.radians(140)))
    assert n_c == pytest.approx(r / math.sin(math.radians(140)))


def test_friction_rake_and_rising_ground_raise_the_force():
    base = FEE(math.radians(30), 0.0, 5e3, 1800.0)
    rough = FEE(math.radians(30), math.radians(20), 5e3, 1800.0)
    sticky = FEE(math.radians(30), 0.0, 5e3, 1800.0, adhesion=5e3)
    f0, _ = base.resistance(0.5, 1.0, math.radians(90))
    f1, _ = rough.resistance(0.5, 1.0, math.radians(90))
    f2, _ = base.resistance(0.5, 1.0, math.radians(60))     # blade leaning back
    f3, _ = base.resistance(0.5, 1.0, math.radians(90), alpha=math.radians(10))
    f4, _ = sticky.resistance(0.5, 1.0, math.radians(90))
    assert f1 > f0 and f2 < f0 and f3 > f0 and f4 > f0
    assert base.force(0.0, 1.0, math.radians(90), 0.5) == 0.0

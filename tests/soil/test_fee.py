"""FEE factors against hand results: Rankine's passive case."""
import math

import pytest

from hydrasim.soil import FEE, n_factors, passive_force


@pytest.mark.parametrize("phi_deg", [0.0, 20.0, 30.0, 40.0])
def test_vertical_smooth_blade_is_rankine_passive(phi_deg):
    phi = math.radians(phi_deg)
    soil = FEE(phi=phi, delta=0.0, cohesion=0.0 if phi_deg else 20e3, gamma=1800.0)
    F, beta = soil.resistance(depth=0.6, width=1.1, rho=math.radians(90))
    assert math.degrees(beta) == pytest.approx(45 - phi_deg / 2, abs=1e-4)
    assert F == pytest.approx(passive_force(1800.0, soil.cohesion, phi, 0.6, 1.1), rel=1e-8)


def test_factors_by_hand_at_45_degrees():
    # vertical, no friction, beta = 45 deg: N_w = cot(45)/(2 cot 45) = 1/2, N_c = 2
    n_w, n_c, n_q = n_factors(math.radians(90), 0.0, 0.0, math.radians(45))
    assert n_w == pytest.approx(0.5)
    assert n_c == pytest.approx(2.0)
    assert n_q == pytest.approx(1.0)
    # with phi = 30 deg at beta = 30 deg: cot30 tan60 / 2 = 3/2
    n_w, _, _ = n_factors(math.radians(90), 0.0, math.radians(30), math.radians(30))
    assert n_w == pytest.approx(1.5)


def test_friction_and_rake_raise_the_force():
    base = FEE(math.radians(30), 0.0, 5e3, 1800.0)
    rough = FEE(math.radians(30), math.radians(20), 5e3, 1800.0)
    f0, _ = base.resistance(0.5, 1.0, math.radians(90))
    f1, _ = rough.resistance(0.5, 1.0, math.radians(90))
    f2, _ = base.resistance(0.5, 1.0, math.radians(60))     # blade leaning forward
    assert f1 > f0 and f2 < f0
    assert base.force(0.0, 1.0, math.radians(90), 0.5) == 0.0

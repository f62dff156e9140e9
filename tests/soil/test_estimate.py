"""Soil estimation: exact partial derivatives, parameter recovery on forces
the model generated (5 % noise), the phi-delta trade-off, the empirical
regression, and the dig geometry against the fee_soil component."""
import copy
import math

import numpy as np
import pytest

import hydrasim
from hydrasim import compare
from hydrasim.fielddata import read_log
from hydrasim.soil import estimate as E
from hydrasim.soil.dig import Machine, from_log, swept_volume
from tests.conftest import ROOT

TRUE = np.array([math.radians(35), math.radians(22), 5e3, 1700.0])


@pytest.fixture(scope="module")
def dig():
    c = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t_soil.yaml")
    return from_log(Machine.from_circuit(c), read_log(ROOT / "data" / "excavator-field" / "dig_1m.csv"))


def _synthetic(g, seed):
    """The dig's geometry with FEE forces of TRUE plus 5 % noise."""
    F = E.fee_forces(g.depth, g.width, g.rake, g.swept_volume, *TRUE)
    noise = 1 + 0.05 * np.random.default_rng(seed).standard_normal(len(F))
    ang = np.nan_to_num(np.arctan2(g.fz, g.fx))
    s = copy.copy(g)
    s.fx, s.fz = F * noise * np.cos(ang), F * noise * np.sin(ang)
    return s


def _window(g, n=300):
    m = np.zeros(len(g.t), bool)
    m[np.flatnonzero(g.in_soil())[:n]] = True
    return m


def test_partials_at_the_least_force_angle_equal_finite_differences(dig):
    m = dig.in_soil()
    d, rho, vs = dig.depth[m][::25], dig.rake[m][::25], dig.swept_volume[m][::25]
    _, J = E.fee_forces_jacobian(d, dig.width, rho, vs, *TRUE)
    for k, h in enumerate((1e-5, 1e-5, 1.0, 1e-2)):
        up, dn = TRUE.copy(), TRUE.copy()
        up[k] += h
        dn[k] -= h
        fd = (E.fee_forces(d, dig.width, rho, vs, *up) - E.fee_forces(d, dig.width, rho, vs, *dn)) / (2 * h)
        np.testing.assert_allclose(J[:, k], fd, rtol=1e-4, atol=1e-6 * np.abs(fd).max())


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_recovers_phi_cohesion_unit_mass_with_delta_given(dig, seed):
    fit = E.fit_fee(_synthetic(dig, seed), _window(dig), fixed={"delta": TRUE[1]}, seed=seed)
    err = np.abs(fit.values - TRUE) / TRUE
    assert err[[0, 2, 3]].max() < 0.10, err
    assert np.all(np.abs(fit.values - TRUE)[[0, 2, 3]] < 4 * fit.std[[0, 2, 3]])
    assert fit.values[1] == TRUE[1] and fit.std[1] == 0.0


def test_force_magnitude_alone_cannot_separate_phi_and_delta(dig):
    """The identifiability diagnostic a user sees: the fit reports the trade-off."""
    fit = E.fit_fee(_synthetic(dig, 0), _window(dig))
    assert fit.correlation[0, 1] < -0.95


def test_empirical_model_recovers_linear_coefficients(dig):
    m = dig.in_soil()
    s = copy.copy(dig)
    A = np.column_stack([dig.depth ** 2, np.cos(dig.rake), dig.alpha, dig.swept_volume,
                         np.ones(len(dig.t))])
    coef = {"fx": [-4e4, 1e4, 0, -2e4, 3e3], "fz": [2e4, -5e3, 0, 1e4, -1e3],
            "moment": [1e3, 2e3, 0, -5e2, 1e2]}
    for k, c in coef.items():
        setattr(s, k, A @ np.array(c, float))
    fit = E.fit_empirical(s, m)
    assert not fit.used[2]                       # level terrain: alpha does not vary
    for k, c in coef.items():
        np.testing.assert_allclose(fit.coef[k], c, rtol=1e-8, atol=1e-6)


def test_swept_volume_law_matches_the_soil_component():
    """The estimation's V_s law, run on the simulated tip path, gives the
    component's state (an independent integration of the same equation)."""
    c = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t_soil.yaml")
    r = compare.compare(c, read_log(ROOT / "data" / "excavator-field" / "dig_1m.csv")).result
    soil = c.component("soil")
    speed = np.sqrt(r["att.tip_vx"] ** 2 + r["att.tip_vz"] ** 2 + 0.02 ** 2) - 0.02
    vs = swept_volume(r.t, r["soil.depth"], speed, soil["width"], soil["capacity"])
    assert np.max(np.abs(vs - r["soil.swept_volume"])) < 0.02 * soil["capacity"]


def test_dig_statistics_are_physical(dig):
    st = dig.statistics()
    assert 3.0 < st["time_in_soil [s]"] < 10.0
    assert 20e3 < st["peak_force [N]"] < 160e3
    assert 0.3 < st["swept_volume [m^3]"] <= 1.0
    assert 0 < st["energy_in_soil [J]"] < st["energy [J]"]

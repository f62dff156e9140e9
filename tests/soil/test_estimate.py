"""Soil estimation: exact partial derivatives, recovery of all four soil
parameters from wrenches the model generated (5 % noise), the payload term
against the linkage's statics, the empirical regression, and the dig
geometry against the fee_soil component."""
import copy
import dataclasses
import math

import numpy as np
import pytest

import hydrasim
from hydrasim import compare
from hydrasim.fielddata import read_log
from hydrasim.mechanics import statics as S
from hydrasim.soil import estimate as E
from hydrasim.soil.dig import DigGeometry, Machine, from_log, swept_volume
from tests.conftest import ROOT
from tests.soil.synthetic import noisy

TRUE = np.array([math.radians(35), math.radians(22), 5e3, 1700.0])


@pytest.fixture(scope="module")
def machine():
    """The soil circuit's machine with the rake the tooth's own inclination
    (rake_offset 0): the recovery figures of docs/soil.md are on that dig
    geometry; the offset has its own test."""
    m = Machine.from_circuit(hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t_soil.yaml"))
    return dataclasses.replace(m, rake_offset=0.0)


@pytest.fixture(scope="module")
def dig(machine):
    return from_log(machine, read_log(ROOT / "data" / "excavator-field" / "dig_1m.csv"))


def _synthetic(g, seed, **law):
    """The dig's geometry with the model's wrench at TRUE (and the law's
    critical depth and surcharge) plus noise of 5 % of the force magnitude on
    each component (and 5 % on the moment)."""
    return noisy(g, E.model_wrench(g, TRUE, None, **law), seed)


def _window(g, n=300):
    m = np.zeros(len(g.t), bool)
    m[np.flatnonzero(E.default_mask(g))[:n]] = True
    return m


def test_partials_at_the_least_force_angle_equal_finite_differences(dig):
    m = E.default_mask(dig) & (np.arange(len(dig.t)) % 25 == 0)      # a thinned subset
    geo = E._geometry(dig, m)
    _, J = E.fee_wrench_jacobian(geo[0], dig.width, *geo[1:], *TRUE)
    for k, h in enumerate((1e-5, 1e-5, 1.0, 1e-2)):
        up, dn = TRUE.copy(), TRUE.copy()
        up[k] += h
        dn[k] -= h
        fd = (E.model_wrench(dig, up, m) - E.model_wrench(dig, dn, m)) / (2 * h)
        np.testing.assert_allclose(J[:, :, k], fd, rtol=1e-4, atol=1e-6 * np.abs(fd).max())


def test_payload_wrench_is_the_statics_of_the_carried_soil(machine):
    """What 1 kg in the bucket adds to what the payload-free inverse statics
    reads: its weight, pointing down (independent: (0, -g) N/kg; the field
    logs read -15 kN at the tip once the bucket is out with its 1.5 t), and
    linear in the payload (the linkage's own statics with 900 kg at a few
    poses). (With the inverse dynamics, the default, it adds the payload's
    inertia as well: the next test.)"""
    log = read_log(ROOT / "data" / "excavator-field" / "dig_1m.csv")
    dig = from_log(dataclasses.replace(machine, inertia=False), log)
    q = np.column_stack([log.column(f"{j}.angle") for j in ("boom", "arm", "bucket")])
    F = np.array([1e5, -4e4, 6e4])
    for k in (100, 400, 700):
        with_soil = S.solve(machine.linkage, q[k], F, 900.0).wrench
        without = S.solve(machine.linkage, q[k], F, 0.0).wrench
        np.testing.assert_allclose(without - with_soil, 900.0 * dig.payload_wrench[k],
                                   rtol=1e-9, atol=1e-6)
        np.testing.assert_allclose(dig.payload_wrench[k, :2], [0.0, -9.81], atol=1e-9)


def test_the_soil_read_from_a_simulated_dig_is_the_soil_component_s_force():
    """Inverting the forward model: dig_1m replayed through the soil circuit
    with the cylinders' friction the free-air logs gave (boom 17.6 kN
    tanh(v / 50 mm/s) per cylinder, arm 5.6 kN tanh(v / 20 mm/s), bucket
    9.1 kN Coulomb), then read back from the replay's own angles, lengths and
    pressures as if it were a field log. The soil component's force
    (independent: the simulation's output) is what the dig geometry's
    wrench less its payload's must be. The linkage's inverse dynamics with
    the cylinders' friction taken off give it to 2 % of its mean over the
    samples in the soil (measured 0.5 kN of 54 kN); the inverse statics of the
    bare pressures, which leave out the links' and the payload's inertia and
    the friction, miss it by 8 % (4.6 kN)."""
    circuit = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t_soil.yaml")
    for name, f_c, v_eps in (("boom_cyl", 17.6e3, 0.05), ("boom_cyl_2", 17.6e3, 0.05),
                             ("arm_cyl", 5.6e3, 0.02), ("bucket_cyl", 9.1e3, 1e-3)):
        circuit.component(name).values.update(coulomb_friction=f_c, friction_smoothing=v_eps)
    log = read_log(ROOT / "data" / "excavator-field" / "dig_1m.csv")
    cmp = compare.compare(copy.deepcopy(circuit), log)
    replay = compare.replay_log(cmp)
    res = cmp.result
    soil = np.column_stack([np.interp(cmp.t, res.t, res[f"soil.{k}"]) for k in ("fx", "fz")])
    payload = np.interp(cmp.t, res.t, res["soil.payload"])
    inside = np.hypot(*soil.T) > 2e3
    machine = Machine.from_circuit(circuit)
    assert set(machine.friction) == {"boom", "arm", "bucket"}

    def error(m):
        g = from_log(m, replay)
        read = np.column_stack([g.fx, g.fz]) - payload[:, None] * g.payload_wrench[:, :2]
        return np.sqrt(np.mean(np.sum((read - soil)[inside] ** 2, axis=1)))

    mean = np.mean(np.hypot(*soil[inside].T))
    assert inside.sum() > 300 and mean > 30e3
    dynamics = error(machine)
    statics = error(dataclasses.replace(machine, friction={}, inertia=False))
    assert dynamics < 0.02 * mean, (dynamics, mean)
    assert statics > 3 * dynamics, (statics, dynamics)


def test_a_gap_in_a_log_leaves_its_samples_out_of_the_fit(machine):
    """A log's gap (samples left NaN: an angle and a pressure here) is not
    read into the soil: the inverse dynamics leave the samples within the
    rates' window unread, the estimator's samples leave them out, and the
    fit on the rest is finite and close to the fit of the whole log."""
    log = read_log(ROOT / "data" / "excavator-field" / "dig_1m.csv")
    gap = copy.deepcopy(log)
    k = int(np.argmin(np.abs(log.t - 4.5)))              # in the drag
    gap.columns["arm.angle"][k] = np.nan
    gap.columns["bucket_cyl.p_cap"][k + 30] = np.nan
    whole, holed = from_log(machine, log), from_log(machine, gap)
    unread = ~np.isfinite(holed.fx)
    assert unread[k] and unread[k + 30] and 2 <= unread.sum() <= 2 * 11
    m = E.default_mask(holed)
    assert not m[unread].any() and m.sum() >= E.default_mask(whole).sum() - unread.sum()
    a = E.fit_fee(whole, surcharge=0.0, fixed={"gamma": 1700.0}, starts=4)
    b = E.fit_fee(holed, surcharge=0.0, fixed={"gamma": 1700.0}, starts=4)
    assert np.all(np.isfinite(b.values)) and b.rms == pytest.approx(a.rms, rel=0.05)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_recovers_all_four_soil_parameters(dig, seed):
    """The issue's test: phi, delta, c, gamma within 10 % from 300 samples."""
    fit = E.fit_fee(_synthetic(dig, seed), _window(dig), seed=seed)
    err = np.abs(fit.values - TRUE) / TRUE
    assert err.max() < 0.10, err
    assert np.all(np.abs(fit.values - TRUE) < 4 * fit.std)
    assert fit.n == 300


def test_wedge_depth_saturates_at_the_critical_depth():
    d = np.array([0.01, 0.5, 1.0, 3.0, 10.0])
    np.testing.assert_allclose(E.wedge_depth(d, 0.0), d)                 # none
    got = E.wedge_depth(d, 1.0)
    assert got[0] == pytest.approx(0.01, rel=1e-4)                      # d << d_c: d
    assert got[-1] == pytest.approx(1.0, rel=1e-8)                      # d >> d_c: d_c
    assert np.all(np.diff(got) > 0) and np.all(got <= d)


def test_recovers_the_critical_depth_by_its_profile(dig):
    """Wrenches made with a critical depth of 0.9 m and no surcharge (the
    deep-cut law of the field digs) on the whole 1 m dig, 5 % noise: the
    profile over d_c finds it within 10 %, and Psi within 10 %; the law
    without a critical depth fits those wrenches worse."""
    g = _synthetic(dig, 3, critical_depth=0.9, surcharge=0.0)
    fit = E.fit_fee_deep(g, surcharge=0.0, fixed={"gamma": TRUE[3]})
    assert fit.critical_depth == pytest.approx(0.9, rel=0.10)
    assert fit.surcharge == 0.0
    err = np.abs(fit.values - TRUE)[:3] / TRUE[:3]
    assert err.max() < 0.10, err
    plain = E.fit_fee(g, surcharge=0.0, fixed={"gamma": TRUE[3]})
    assert plain.rms > 1.2 * fit.rms
    # the fit predicts with its own law
    np.testing.assert_allclose(fit.predict_wrench(g), E.model_wrench(
        g, fit.values, None, fit.critical_depth, 0.0))


def test_recovers_the_rake_offset_by_its_profile(dig):
    """Wrenches made with the rake 12.5 deg steeper than the tooth's
    inclination (and the deep-cut law), 5 % noise: the profile over the
    offset (grid 0, 10, 20 deg, then +-2.5 deg around the best) lands on it,
    with Psi within 10 %; without the offset the same law fits worse."""
    true = math.radians(12.5)
    g = _synthetic(dig.with_rake_offset(true), 4, critical_depth=0.9, surcharge=0.0)
    g.rake = dig.rake                                   # the fit sees the tooth's own
    fit = E.fit_fee_rake(g, grid=(0.0, 10.0, 20.0), surcharge=0.0, fixed={"gamma": TRUE[3]},
                         workers=2)
    assert fit.rake_offset == pytest.approx(true, abs=1e-9)
    serial = E.fit_fee_rake(g, grid=(0.0, 10.0, 20.0), surcharge=0.0, fixed={"gamma": TRUE[3]},
                            workers=1)                    # the profile's processes change nothing
    assert serial.rake_offset == fit.rake_offset and np.array_equal(serial.values, fit.values)
    err = np.abs(fit.values - TRUE)[:3] / TRUE[:3]
    assert err.max() < 0.10, err
    none = E.fit_fee_deep(g.with_rake_offset(0.0), surcharge=0.0, fixed={"gamma": TRUE[3]})
    assert none.rms > 1.2 * fit.rms


def test_cross_validation_with_the_rake_offset_predicts_the_next_dig(dig):
    """Two digs made with a 12.5 deg offset (the 1 m dig's geometry, two noise
    seeds): fitted on the last 300 samples of the first, the law with the
    offset by its profile finds the offset and predicts the second to the
    noise (5 % of the force per component); the deep-cut law without it
    misses by four times as much."""
    true = math.radians(12.5)
    digs = {}
    for name, seed in (("a", 5), ("b", 6)):
        g = _synthetic(dig.with_rake_offset(true), seed, critical_depth=0.9, surcharge=0.0)
        g.rake = dig.rake
        digs[name] = g
    (p,) = E.cross_validate(digs, fixed={"gamma": TRUE[3]}, deep=True, rake=True)
    (q,) = E.cross_validate(digs, fixed={"gamma": TRUE[3]}, deep=True)
    m = E.default_mask(digs["b"])
    assert p.fit.rake_offset == pytest.approx(true, abs=1e-9)
    assert p.mae_analytical < 0.06 * np.mean(digs["b"].force[m])
    assert p.mae_analytical < 0.5 * q.mae_analytical          # 3.1 against 12.0 kN


def test_held_parameters_stay_put(dig):
    fit = E.fit_fee(_synthetic(dig, 0), _window(dig), fixed={"delta": TRUE[1]})
    assert fit.values[1] == TRUE[1] and fit.std[1] == 0.0
    free = [0, 2, 3]
    assert np.all(np.abs(fit.values - TRUE)[free] < 4 * fit.std[free])
    with pytest.raises(ValueError, match="unknown soil parameter"):
        E.fit_fee(dig, fixed={"friction": 0.3})


def test_digs_concatenate(dig):
    both = DigGeometry.concat([dig, dig])
    assert len(both.t) == 2 * len(dig.t) and np.all(np.diff(both.t) > 0)
    np.testing.assert_array_equal(both.payload_wrench[len(dig.t):], dig.payload_wrench)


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


def test_the_turning_resistance_is_read_back_from_a_simulated_dig():
    """dig_1m replayed through the soil circuit whose soil resists the
    bucket's turning (rotation_damping 8 kN m s/rad; the free-air boom and
    arm frictions), read back from the replay as if it were a field log: the
    moment the inverse dynamics read beyond the payload's is the soil
    component's own (3.2 kN m RMS in the soil, read to 0.44), and
    fit_turning on the circuit's own force law returns the coefficient to
    1 % (8.05); on the same replay without it, nought (0.04)."""
    from hydrasim.soil import soil_types as ST
    circuit = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t_soil.yaml")
    for name, f_c, v_eps in (("boom_cyl", 17.6e3, 0.05), ("boom_cyl_2", 17.6e3, 0.05),
                             ("arm_cyl", 5.6e3, 0.02)):
        circuit.component(name).values.update(coulomb_friction=f_c, friction_smoothing=v_eps)
    soil = circuit.component("soil")
    law = ST.SoilFit(np.array([soil["phi"], soil["delta"], soil["cohesion"], soil["density"]]),
                     np.zeros(4), 0.0, 0, rake_offset=soil["rake_offset"],
                     fill_relief=soil["fill_relief"], fill_exponent=soil["fill_exponent"],
                     critical_depth=soil["critical_depth"])
    log = read_log(ROOT / "data" / "excavator-field" / "dig_1m.csv")
    machine = Machine.from_circuit(circuit)
    found = []
    for c_w in (8e3, 0.0):
        soil.values["rotation_damping"] = c_w
        cmp = compare.compare(copy.deepcopy(circuit), log)
        res = cmp.result
        g = from_log(machine, compare.replay_log(cmp))
        if c_w:
            m_soil = np.interp(cmp.t, res.t, res["soil.m"])
            payload = np.interp(cmp.t, res.t, res["soil.payload"])
            inside = g.depth > 0.06
            rms = np.sqrt(np.mean(m_soil[inside] ** 2))
            err = np.sqrt(np.nanmean((g.moment - payload * g.payload_wrench[:, 2]
                                      - m_soil)[inside] ** 2))
            assert rms > 2e3 and err < 0.2 * rms, (rms, err)
        fit = ST.fit_turning(ST.SoilsFit({None: copy.deepcopy(law)}), {None: g})
        found.append(fit.soils[None].rotation_damping)
    assert found[0] == pytest.approx(8e3, rel=0.05)
    assert found[1] < 0.02 * 8e3

"""The soil component: its compiled FEE agrees with the documented model,
and on a real dig it resists the tip's motion with that force, turned by
delta towards the ground, and loads the bucket with the soil it holds."""
import math

import numpy as np
import pytest

import hydrasim
from hydrasim import compare
from hydrasim.components.soil import fee_resistance, force_direction
from hydrasim.fielddata import read_log
from hydrasim.soil import FEE
from tests.conftest import ROOT, run


def test_compiled_least_force_equals_the_reference_model():
    rng = np.random.default_rng(7)
    for _ in range(30):
        phi, delta = math.radians(rng.uniform(20, 40)), math.radians(rng.uniform(0, 25))
        c, gam = rng.uniform(0, 20e3), rng.uniform(1400, 2000)
        d, w, rho = rng.uniform(0.05, 1.2), rng.uniform(0.5, 1.5), math.radians(rng.uniform(30, 90))
        vs, alpha, ca = rng.uniform(0, 1.0), math.radians(rng.uniform(-15, 15)), rng.uniform(0, 5e3)
        ref, _ = FEE(phi, delta, c, gam, ca).resistance(d, w, rho, vs, alpha)
        got = fee_resistance(d, w, rho, phi, delta, c, gam, vs, alpha, ca)
        assert got == pytest.approx(ref, rel=1e-6)


def test_soil_resists_the_dig():
    c = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t_soil.yaml")
    cmp = compare.compare(c, read_log(ROOT / "data" / "excavator-field" / "dig_1m.csv"))
    r = cmp.result
    soil = c.component("soil")
    fx, fz = r["soil.fx"], r["soil.fz"]
    vx, vz = r["att.tip_vx"], r["att.tip_vz"]
    inside = r["soil.depth"] > 0.05
    assert inside.sum() > 100                               # the bucket does dig
    # opposes the motion, at delta from it, turned towards the ground ...
    v, f = np.hypot(vx, vz), np.hypot(fx, fz)
    moving = inside & (v > 0.2)
    cos_dev = -(fx * vx + fz * vz)[moving] / (f * v)[moving]
    np.testing.assert_allclose(cos_dev, math.cos(soil["delta"]), rtol=1e-9)
    assert np.all((vx * fz - vz * fx)[moving] > 0)          # clockwise from -v
    # ... with the FEE force at the depth and rake it reports
    # (the wedge at d_c tanh(d / d_c) below the critical depth, the swept soil's share
    # as its surcharge: the circuit's deep-cut law)
    dc, q = soil["critical_depth"], soil["surcharge"]
    assert dc > 0 and q == 0.0
    # the rake it reports is the tooth's inclination plus the circuit's offset
    from hydrasim.soil.dig import RAKE_MAX, RAKE_MIN, rake_angle
    assert soil["rake_offset"] > 0
    rake = rake_angle(r["att.bucket_abs"], soil["tooth_angle"], soil["rake_offset"])
    away = inside & (rake > RAKE_MIN + 0.1) & (rake < RAKE_MAX - 0.1)
    assert away.sum() > 50
    np.testing.assert_allclose(r["soil.rake"][away], rake[away], rtol=1e-6)
    for k in np.flatnonzero(inside)[::40]:
        d = r["soil.depth"][k]
        ref = fee_resistance(dc * math.tanh(d / dc), soil["width"], r["soil.rake"][k],
                             soil["phi"], soil["delta"], soil["cohesion"], soil["density"],
                             q * min(max(r["soil.swept_volume"][k], 0.0), soil["capacity"]))
        assert r["soil.force"][k] == pytest.approx(ref, rel=1e-9)
        sp = math.sqrt(vx[k] ** 2 + vz[k] ** 2 + 0.02 ** 2)
        assert math.hypot(fx[k], fz[k]) == pytest.approx(ref * math.hypot(vx[k], vz[k]) / sp,
                                                         rel=1e-9)
        ex, ez = force_direction(vx[k], vz[k], soil["delta"], 0.02)
        assert (fx[k], fz[k]) == pytest.approx((ref * ex, ref * ez), rel=1e-9, abs=1e-9)
    # and the swept volume grows while digging, capped by the bucket
    # (the fill factor's corner is rounded over 2 % of the capacity: smooth_clip width 0.02)
    assert 0.05 < r["soil.swept_volume"][-1] <= soil["capacity"] * 1.02
    # the bucket carries what it swept
    held = np.clip(r["soil.swept_volume"], 0.0, soil["capacity"])
    np.testing.assert_allclose(r["soil.payload"], soil["density"] * held, rtol=1e-12)
    # the arm's dig pressure now follows the log far better than without soil
    m = {x.channel: x for x in cmp.metrics if x.phase == "all"}
    assert m["arm_cyl.p_cap"].r > 0.8


@pytest.fixture(scope="module")
def simulated_digs():
    out = {}
    for name in ("dig_surface", "dig_1m", "dig_2m"):
        c = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t_soil.yaml")
        out[name] = (c, compare.compare(c, read_log(ROOT / "data" / "excavator-field"
                                                    / f"{name}.csv")).result)
    return out


@pytest.mark.parametrize("name", ["dig_surface", "dig_1m", "dig_2m"])
def test_simulated_digs_stay_in_a_physical_range(simulated_digs, name):
    """The issue: peak tip forces of tens to about 150 kN (here: 20-180 kN,
    'about' read as +20 %), cylinder pressures below the relief settings
    except where a relief valve passes oil."""
    c, r = simulated_digs[name]
    assert 20e3 < r["soil.force"].max() < 180e3
    for j in ("boom", "arm", "bucket"):
        for side, port in (("A", "p_cap"), ("B", "p_rod")):
            name = f"{j}_cyl_relief_{side}"
            relief = c.component(name)
            dp = r[f"{name}.P.p"] - r[f"{name}.T.p"]         # the relief sees p_P - p_T
            over = dp > relief["cracking_pressure"] + 1e3
            assert np.all(r[f"{name}.q"][over] > 0)
            assert r[f"{j}_cyl.{port}"].max() < relief["cracking_pressure"] + 1e6


def test_the_terrain_after_a_dig_is_cut_along_the_tip_path(simulated_digs):
    from hydrasim.soil.dig import set_terrain, terrain_after
    from hydrasim.soil.terrain import Terrain
    c, r = simulated_digs["dig_1m"]
    soil = c.component("soil")
    before = Terrain(soil["terrain_x"], soil["terrain_z"])
    after = terrain_after(r, before)
    assert before.removed_area(after) > 0.5                  # a trench of more than 0.5 m^2
    again = terrain_after(r, after)                          # the same pass cuts nothing more
    assert after.removed_area(again) < 1e-9
    assert np.all(after.height(r["att.tip_x"]) <= r["att.tip_z"] + 1e-9)
    set_terrain(c, after)
    np.testing.assert_array_equal(c.component("soil")["terrain_x"], after.x)


@pytest.mark.parametrize("x_tip, z_tip, in_box", [
    (7.0, -0.8, 0.5),        # 0.5 m of the blade inside the box (its top at -0.3 m)
    (7.0, -0.2, 0.0),        # above the box: the soil alone
    (9.0, -0.8, 0.0),        # beside the box
])
def test_hard_inclusion_adds_the_wedge_of_the_blade_inside_it(x_tip, z_tip, in_box):
    # the tip held still in level ground (v = 0: no sweep, F is the resistance
    # itself), the box x 6-8 m, z -2..-0.3 m of soil five times stronger
    r = run(f"""
        simulation: {{t_end: 2 ms, output_step: 1 ms}}
        components:
          x: {{type: constant, value: {x_tip}}}
          z: {{type: constant, value: {z_tip}}}
          v: {{type: constant, value: 0.0}}
          th: {{type: constant, value: -1.2}}
          soil: {{type: fee_soil, phi: 30 deg, delta: 20 deg, cohesion: 5 kPa, width: 1.1 m,
                  terrain_x: [-2, 14], terrain_z: [0, 0], inclusion_factor: 5,
                  inclusion_x: [6, 8], inclusion_z: [-2, -0.3]}}
        connections:
          - [x.out, soil.tip_x]
          - [z.out, soil.tip_z]
          - [v.out, soil.tip_vx]
          - [v.out, soil.tip_vz]
          - [th.out, soil.bucket_abs]
    """)
    phi, delta, rho = math.radians(30), math.radians(20), r["soil.rake"][-1]
    soil = FEE(phi, delta, 5e3, 1700.0)                    # the reference model
    ref, _ = soil.resistance(-z_tip, 1.1, rho, float(r["soil.swept_volume"][-1]))
    if in_box:
        ref += 4.0 * soil.resistance(in_box, 1.1, rho)[0]
    assert r["soil.force"][-1] == pytest.approx(ref, rel=1e-6)


def test_turning_resistance_opposes_the_buckets_rotation_in_the_soil():
    """With rotation_damping c_w the soil puts M = -c_w ramp(d / 5 cm) w on
    the bucket (w the linkage's bucket_rate), into the linkage's tip_m; in
    the air, and with c_w = 0 (the default), nothing."""
    c = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t_soil.yaml")
    log = read_log(ROOT / "data" / "excavator-field" / "dig_1m.csv")
    r0 = compare.compare(c, log).result
    assert np.all(r0["soil.m"] == 0.0)
    c.component("soil").values["rotation_damping"] = 8e3
    r = compare.compare(c, log).result
    d, w = r["soil.depth"], r["att.bucket_rate"]
    ramp = (np.clip(d / 0.05, 0.05, 1.0) - 0.05) / 0.95
    inside = d > 0.0526
    np.testing.assert_allclose(r["soil.m"][inside], -8e3 * w[inside], rtol=1e-9, atol=1e-6)
    assert np.all(r["soil.m"][d <= 0.0] == 0.0)
    assert np.max(np.abs(r["soil.m"])) > 1e3                 # the bucket turns in the soil
    mid = (d > 0.0051) & (d < 0.0474)                        # the ramp's straight part
    np.testing.assert_allclose(r["soil.m"][mid], -8e3 * ramp[mid] * w[mid], rtol=1e-6,
                               atol=1e-6)
    assert np.all(np.sign(r["soil.m"][inside & (np.abs(w) > 0.05)]) ==
                  -np.sign(w[inside & (np.abs(w) > 0.05)]))

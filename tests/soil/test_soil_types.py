"""Soils by type and the fill relief (hydrasim.soil.soil_types): the metas'
soil names, recovery of two soils' strengths with the shared rake offset
and fill relief from wrenches the model generated (5 % noise), the law
against the plain estimator, and the fee_soil component's fill relief."""
import copy
import dataclasses
import math

import numpy as np
import pytest

import hydrasim
from hydrasim import compare
from hydrasim.components.soil import fee_resistance
from hydrasim.fielddata import read_log
from hydrasim.soil import estimate as E
from hydrasim.soil import soil_types as T
from hydrasim.soil.dig import Machine, from_log
from tests.conftest import ROOT
from tests.soil.synthetic import noisy

DIGS = ROOT / "data" / "excavator-field"
SOIL_A = np.array([math.radians(35), math.radians(22), 5e3, 1700.0])
SOIL_B = np.array([math.radians(30), math.radians(18), 2e3, 1700.0])
OFFSET, RELIEF, EXPONENT = math.radians(12.5), 0.45, 8.0


@pytest.fixture(scope="module")
def machine():
    m = Machine.from_circuit(hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t_soil.yaml"))
    return dataclasses.replace(m, rake_offset=0.0)


@pytest.fixture(scope="module")
def logs():
    return {n: read_log(DIGS / f"{n}.csv") for n in ("dig_surface", "dig_1m", "dig_2m")}


def _synthetic(g, psi, seed):
    """The dig's geometry with the fill relief's wrench (soil ``psi``, the
    module's offset, relief and exponent) plus 5 % noise on each component."""
    return noisy(g, T.model_wrench(g, psi, None, OFFSET, RELIEF, EXPONENT), seed)


def test_the_metas_name_two_soils(logs):
    """The bundled digs: two in sandy loam, the 2 m dig in loose dry loamy sand."""
    groups = T.group_by_soil(logs.values())
    assert {k: [lg.name for lg in v] for k, v in groups.items()} == {
        "sandy loam": ["dig_surface", "dig_1m"], "loamy sand": ["dig_2m"]}
    assert T.soil_type(type("L", (), {"meta": {}})()) is None
    assert T.soil_type(type("L", (), {"meta": {"soil": " Clay "}})()) == "clay"


def test_fill_factor_and_the_plain_law():
    np.testing.assert_allclose(T.fill_factor([0.0, 0.5, 1.0, 1.5], 1.0, 0.4, 2.0),
                               [1.0, 0.9, 0.6, 0.6])


def test_without_fill_the_law_is_the_plain_estimators(machine, logs):
    g = from_log(machine, logs["dig_1m"])
    np.testing.assert_allclose(T.model_wrench(g, SOIL_A, None, OFFSET, 0.0),
                               E.model_wrench(g.with_rake_offset(OFFSET), SOIL_A, None, 0.0, 0.0),
                               rtol=1e-12, atol=1e-9)


def test_recovers_two_soils_and_the_shared_fill_law(machine, logs):
    """Soil A along the 1 m dig, soil B along the 2 m dig, one bucket (offset
    12.5 deg, fill relief 0.45, exponent 8), 5 % noise: the profile lands on
    the offset and the exponent, the relief within 10 %, each soil's phi,
    delta and c within 10 %; pooling the two soils as one, or leaving out
    the fill relief, fits those wrenches 1.2 times worse or more."""
    digs = {"a": _synthetic(from_log(machine, logs["dig_1m"]), SOIL_A, 1),
            "b": _synthetic(from_log(machine, logs["dig_2m"]), SOIL_B, 2)}
    fit = T.fit_fee_soils(digs, grid=(0.0, 10.0, 20.0), exponents=(4.0, 8.0, 16.0), workers=2,
                          share=True)
    assert fit.shared
    for name, true in (("a", SOIL_A), ("b", SOIL_B)):
        f = fit.soils[name]
        assert f.rake_offset == pytest.approx(OFFSET, abs=1e-9)
        assert f.fill_exponent == EXPONENT
        assert f.fill_relief == pytest.approx(RELIEF, rel=0.10)
        assert abs(f.fill_relief - RELIEF) < 4 * f.fill_relief_std + 0.01
        err = np.abs(f.values - true)[:3] / true[:3]
        assert err.max() < 0.10, (name, err)
        assert f.values[3] == 1700.0
    # the fitted values as the fee_soil component takes them
    v = fit.component_values("b")
    assert v["phi"] == fit.soils["b"].values[0] and v["fill_relief"] == fit.soils["b"].fill_relief
    assert v["critical_depth"] == 0.0 and v["surcharge"] == 0.0
    # each its own law: both digs fill their bucket, so "auto" fits each type alone, and
    # each finds the one bucket's law again
    own = T.fit_fee_soils(digs, grid=(0.0, 10.0, 20.0), exponents=(8.0,), workers=2)
    assert not own.shared and all(T.fills(g) for g in digs.values())
    for name, true in (("a", SOIL_A), ("b", SOIL_B)):
        f = own.soils[name]
        assert f.rake_offset == pytest.approx(OFFSET, abs=1e-9)
        assert f.fill_relief == pytest.approx(RELIEF, rel=0.10)
        assert (np.abs(f.values - true)[:3] / true[:3]).max() < 0.10
    pooled = T.fit_fee_soils({"ab": type(digs["a"]).concat([digs["a"], digs["b"]])},
                             grid=(0.0, 10.0, 20.0), exponents=(8.0,), workers=2)
    assert pooled.rms > 1.2 * fit.rms
    plain = [E.fit_fee(g.with_rake_offset(OFFSET), surcharge=0.0, fixed={"gamma": 1700.0})
             for g in digs.values()]
    plain_rms = math.sqrt(sum(p.rms ** 2 * p.n for p in plain) / sum(p.n for p in plain))
    assert plain_rms > 1.2 * fit.rms


def test_a_soil_whose_bucket_never_fills_borrows_only_the_fill_relief(machine, logs):
    """The shallow dig never fills its bucket (0.84 of it): it cannot tell its
    fill relief, so beside a type whose bucket fills it borrows that type's
    fill relief and exponent and fits its own strength and rake offset.
    Synthetic: soil A along the shallow dig with a rake offset of 30 deg,
    soil B along the 2 m dig with 12.5 deg, one bucket's fill law, 5 % noise:
    A finds its own offset (measured 30.0 deg), the relief it borrowed is
    B's, its phi, delta and c within 10 % (3, 1.5 and 8 %); the law shared
    with B puts both offsets at 17.5 deg, A's phi 70 % and c 290 % off, and
    fits worse (force RMS 5.18 against 4.76 kN)."""
    shallow = from_log(machine, logs["dig_surface"])
    deep = from_log(machine, logs["dig_2m"])
    assert not T.fills(shallow) and T.fills(deep)
    a_offset = math.radians(30.0)
    digs = {"a": noisy(shallow, T.model_wrench(shallow, SOIL_A, None, a_offset, RELIEF,
                                               EXPONENT), 4),
            "b": _synthetic(deep, SOIL_B, 5)}
    fit = T.fit_fee_soils(digs, grid=(10.0, 20.0, 30.0), exponents=(8.0, 16.0), workers=2)
    a, b = fit.soils["a"], fit.soils["b"]
    assert not fit.shared and fit.borrowed
    assert a.fill_from == ("b",) and b.fill_from == ()
    assert a.fill_relief == b.fill_relief and a.fill_exponent == b.fill_exponent == EXPONENT
    assert a.fill_relief_std == 0.0 and b.fill_relief == pytest.approx(RELIEF, rel=0.10)
    assert math.degrees(a.rake_offset) == pytest.approx(30.0, abs=2.5)
    assert math.degrees(b.rake_offset) == pytest.approx(12.5, abs=2.5)
    assert (np.abs(a.values - SOIL_A)[:3] / SOIL_A[:3]).max() < 0.10
    assert "borrowed from the b" in fit.law_text("a")
    shared = T.fit_fee_soils(digs, grid=(10.0, 20.0, 30.0), exponents=(8.0, 16.0), workers=2,
                             share=True)
    assert shared.soils["a"].rake_offset == shared.soils["b"].rake_offset
    assert shared.rms > fit.rms


def test_a_log_that_never_digs_is_refused(machine):
    free = read_log(DIGS / "boom_updown.csv")
    with pytest.raises(ValueError, match="soil 'sandy loam': 0 samples .* are these digs"):
        T.fit_fee_soils(T.geometries_by_soil(machine, [free]), workers=1)


def test_the_profile_in_processes_changes_nothing(machine, logs):
    g = {"a": _synthetic(from_log(machine, logs["dig_1m"]), SOIL_A, 3)}
    kw = dict(grid=(10.0, 20.0), exponents=(8.0,), refine=2.5)
    one, two = T.fit_fee_soils(g, workers=1, **kw), T.fit_fee_soils(g, workers=2, **kw)
    a1, a2 = one.soils["a"], two.soils["a"]
    assert a1.rake_offset == a2.rake_offset and a1.fill_relief == a2.fill_relief
    np.testing.assert_array_equal(one.soils["a"].values, two.soils["a"].values)


def test_an_offset_beyond_the_grid_is_walked_to(machine, logs):
    """Wrenches made with a 42.5 deg offset, fitted on a grid that ends at 20
    deg: the profile walks past its edge (30, 40, 50 deg) and refines to the
    offset; the strengths within 10 % (the sandy loam of dig_1m sat on the
    old grid's 40 deg edge)."""
    true = math.radians(42.5)
    g = noisy(from_log(machine, logs["dig_1m"]),
              T.model_wrench(from_log(machine, logs["dig_1m"]), SOIL_A, None, true, RELIEF,
                             EXPONENT), 5)
    fit = T.fit_fee_soils({"a": g}, grid=(0.0, 10.0, 20.0), exponents=(8.0,), workers=2)
    f = fit.soils["a"]
    assert f.rake_offset == pytest.approx(true, abs=1e-9)
    assert {50.0, 37.5, 42.5} <= {k[0] for k in fit.profile}
    assert (np.abs(f.values - SOIL_A)[:3] / SOIL_A[:3]).max() < 0.10


def test_the_offset_walk_stops_at_the_turn_the_flat_and_the_limit():
    """walk_offsets on made-up profiles: a minimum at 63 deg beyond a grid
    ending at 20 is walked to 60 then 70 and stops; a profile flat from 75
    deg (every rake clipped at 90 deg) stops one step into the flat; one falling all the
    way stops at the 90 deg limit; one whose best is at the grid's low end
    walks down."""
    def walk(cost, grid=(0.0, 10.0, 20.0)):
        seen = {g: cost(g) for g in grid}
        E.walk_offsets(grid, lambda: min(seen, key=lambda o: seen[o]),
                       lambda offs: seen.update({o: cost(o) for o in offs}))
        return min(seen, key=lambda o: seen[o]), max(seen), min(seen)
    assert walk(lambda o: (o - 63.0) ** 2) == (60.0, 70.0, 0.0)
    best, top, _ = walk(lambda o: max(75.0 - o, 0.0))
    assert best == 80.0 and top == 90.0
    assert walk(lambda o: -o) == (90.0, 90.0, 0.0)
    assert walk(lambda o: (o + 17.0) ** 2) == (-20.0, 20.0, -30.0)


def test_fee_soil_applies_the_fill_law():
    """The component's force on a simulated dig is the FEE at the reported
    depth and rake times 1 - k (V_held / capacity)^n."""
    c = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t_soil.yaml")
    soil = c.component("soil")
    soil.values.update(fill_relief=0.5, fill_exponent=4.0)
    r = compare.compare(c, read_log(DIGS / "dig_1m.csv")).result
    dc, cap = soil["critical_depth"], soil["capacity"]
    inside = np.flatnonzero(r["soil.depth"] > 0.05)
    held = np.clip(r["soil.swept_volume"], 0.0, cap)
    assert held[inside].max() > 0.9 * cap                  # the fill reaches its steep part
    for k in inside[::40]:
        d = r["soil.depth"][k]
        ref = fee_resistance(dc * math.tanh(d / dc), soil["width"], r["soil.rake"][k],
                             soil["phi"], soil["delta"], soil["cohesion"], soil["density"], 0.0)
        assert r["soil.force"][k] == pytest.approx(ref * (1 - 0.5 * (held[k] / cap) ** 4),
                                                   rel=1e-9)


@pytest.fixture(scope="module")
def two_soils():
    """The soil circuit with its soil for sandy loam and a second, weaker one
    for loamy sand (add_soil)."""
    c = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t_soil.yaml")
    sand = T.add_soil(c, "sand", "loamy sand", {"phi": math.radians(25), "cohesion": 0.0},
                      template_soil="sandy loam")
    return c, sand


def test_each_log_digs_in_the_soil_its_meta_names(two_soils, logs):
    """dig_1m (sandy loam) meets only the circuit's soil, dig_2m (loamy sand)
    only the added one; the linkage gets the present soil's force and payload."""
    c, sand = two_soils
    for log, here, away in ((logs["dig_1m"], "soil", "sand"), (logs["dig_2m"], "sand", "soil")):
        cmp = compare.compare(c, log)
        r = cmp.result
        assert any(f"{away}: absent" in n for n in cmp.notes)
        assert c.component(here)["present"] == 1.0 and c.component(away)["present"] == 0.0
        assert np.all(r[f"{away}.force"] == 0.0) and np.all(r[f"{away}.payload"] == 0.0)
        assert r[f"{here}.force"].max() > 20e3
        np.testing.assert_array_equal(r["sand_fx.out"], r[f"{here}.fx"])
        np.testing.assert_array_equal(r["sand_payload.out"], r[f"{here}.payload"])
        # the absent soil's law, had it been there, differs: phi 25 against 24.1 deg and no cohesion
        assert c.component("soil")["cohesion"] > 0 and sand["cohesion"] == 0.0


def test_a_log_in_a_soil_no_model_is_for_is_refused(two_soils, logs):
    c, _ = two_soils
    clay = copy.copy(logs["dig_1m"])
    clay.meta = dict(clay.meta, soil="clay, stiff")
    with pytest.raises(hydrasim.HydrasimError, match="dug in 'clay'.*'sandy loam', 'loamy sand'"):
        compare.apply_soil(c, clay)
    unnamed = copy.copy(logs["dig_1m"])
    unnamed.meta = {k: v for k, v in unnamed.meta.items() if k != "soil"}
    compare.apply_soil(c, unnamed)                       # names none: as declared
    assert c.component("soil")["present"] == 1.0 and c.component("sand")["present"] == 1.0


def test_add_soil_needs_the_templates_soil():
    c = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t_soil.yaml")
    with pytest.raises(ValueError, match="serves any soil"):
        T.add_soil(c, "sand", "loamy sand")


def test_soil_on_the_command_line(tmp_path):
    """`hydrasim soil CIRCUIT DIG... [-o NEW]`: the table per soil type; a new
    circuit with the fitted soil for the digs of one soil (the user's file
    untouched, the values the estimator's); for digs of two soils a variant
    that extends the circuit with a soil model per type, each dig replayed in
    its own; an output folder that does not exist is refused first."""
    import shutil
    import subprocess
    import sys
    (tmp_path / "circuits").mkdir()
    shutil.copytree(ROOT / "linkage", tmp_path / "linkage")
    circuit = tmp_path / "circuits" / "soil.yaml"
    shutil.copy(ROOT / "circuits" / "excavator_20t_soil.yaml", circuit)
    shutil.copy(ROOT / "circuits" / "excavator_20t.yaml", tmp_path / "circuits")  # its base
    before = circuit.read_bytes()

    def run(*args):
        return subprocess.run([sys.executable, "-m", "hydrasim.cli", "soil", str(circuit),
                               *args], capture_output=True, text=True, timeout=300)
    digs = [str(DIGS / f"{n}.csv") for n in ("dig_surface", "dig_1m", "dig_2m")]
    out = tmp_path / "circuits" / "two.yaml"
    p = run(*digs, "-o", str(out), "--plot", str(tmp_path / "plots"))
    assert p.returncode == 0 and "Traceback" not in p.stderr, p.stderr
    png = tmp_path / "plots" / "soil_fit.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20e3
    assert "| sandy loam | dig_surface, dig_1m |" in p.stdout and "| loamy sand | dig_2m |" in p.stdout
    assert circuit.read_bytes() == before
    assert "extends: soil.yaml\n" in out.read_text()
    two = hydrasim.load_circuit(out)
    assert "soil" not in two.components
    m = dataclasses.replace(Machine.from_circuit(hydrasim.load_circuit(circuit)), rake_offset=0.0)
    ref = T.fit_fee_soils(T.geometries_by_soil(m, [read_log(d) for d in digs]))
    for name, kind in (("sandy_loam", "sandy loam"), ("loamy_sand", "loamy sand")):
        got = two.component(name)
        assert got["soil_name"] == kind and got["width"] == pytest.approx(1.1)
        for key, value in ref.component_values(kind).items():
            assert got[key] == pytest.approx(value, rel=1e-5, abs=1e-6), (name, key)
    compare.apply_soil(two, read_log(digs[2]))
    assert (two.component("sandy_loam")["present"], two.component("loamy_sand")["present"]) \
        == (0.0, 1.0)
    p = run(*digs[1:2], "-o", str(tmp_path / "nowhere" / "x.yaml"))
    assert p.returncode == 1 and "does not exist" in p.stderr and "Traceback" not in p.stderr
    out = tmp_path / "circuits" / "sandy_loam.yaml"
    p = run(*digs[:2], "-o", str(out))
    assert p.returncode == 0, p.stderr
    assert circuit.read_bytes() == before
    assert out.read_text().startswith("# soil fitted by hydrasim")
    ref = T.fit_fee_soils(T.geometries_by_soil(m, [read_log(d) for d in digs[:2]]))
    got = hydrasim.load_circuit(out).component("soil")
    for key, value in ref.component_values("sandy loam").items():
        assert got[key] == pytest.approx(value, rel=1e-5, abs=1e-9), key
    assert got["fill_relief"] > 0.3 and got["critical_depth"] == 0.0
    # a dig without its meta file (no terrain): refused, naming the file and what to add
    bare = tmp_path / "bare.csv"
    shutil.copy(DIGS / "dig_1m.csv", bare)
    p = run(str(bare))
    assert p.returncode == 1 and "Traceback" not in p.stderr
    assert "bare.meta.yaml" in p.stderr and "terrain_before_m" in p.stderr


TWO_SOILS_YAML = """\
  sand:
    type: fee_soil
    soil_name: loamy sand
    phi: 25 deg
    delta: 20.7 deg
    cohesion: 0
    critical_depth: 0.980 m
    surcharge: 0
    rake_offset: 20 deg
    width: 1.1 m
    terrain_x: [-2, 14]
    terrain_z: [0, 0]
  tip_fx: {type: sum}
  tip_fz: {type: sum}
  payload: {type: sum}
"""
TWO_SOILS_WIRING = """\
  - [att.tip_x, soil.tip_x, sand.tip_x]
  - [att.tip_z, soil.tip_z, sand.tip_z]
  - [att.tip_vx, soil.tip_vx, sand.tip_vx]
  - [att.tip_vz, soil.tip_vz, sand.tip_vz]
  - [att.bucket_abs, soil.bucket_abs, sand.bucket_abs]
  - [soil.fx, tip_fx.in1]
  - [sand.fx, tip_fx.in2]
  - [tip_fx.out, att.tip_fx]
  - [soil.fz, tip_fz.in1]
  - [sand.fz, tip_fz.in2]
  - [tip_fz.out, att.tip_fz]
  - [soil.payload, payload.in1]
  - [sand.payload, payload.in2]
  - [payload.out, att.payload]
"""


def test_two_soils_declared_in_yaml_dig_as_add_soil_builds_them(two_soils, logs):
    """The soil circuit with a second fee_soil and the sums written in YAML
    (as docs/soil.md shows) replays dig_2m as the circuit add_soil built."""
    path = ROOT / "circuits" / "excavator_20t_soil.yaml"
    text = path.read_text()
    old = "".join(f"  - [att.{p}, soil.{p}]\n" for p in ("tip_x", "tip_z", "tip_vx", "tip_vz",
                                                       "bucket_abs")) + \
        "  - [soil.fx, att.tip_fx]\n  - [soil.fz, att.tip_fz]\n  - [soil.payload, att.payload]\n"
    assert old in text
    text = text.replace(old, TWO_SOILS_WIRING).replace(
        "    type: fee_soil\n", "    type: fee_soil\n    soil_name: sandy loam\n").replace(
        "\nconnections:\n", "\n" + TWO_SOILS_YAML + "connections:\n", 1)
    c = hydrasim.loads_circuit(text, str(path))
    r = compare.compare(c, logs["dig_2m"]).result
    ref = compare.compare(two_soils[0], logs["dig_2m"]).result
    assert c.component("soil")["present"] == 0.0 and c.component("sand")["present"] == 1.0
    np.testing.assert_allclose(r["sand.force"], ref["sand.force"], rtol=1e-6, atol=1e-3)
    np.testing.assert_allclose(r["tip_fx.out"], ref["sand_fx.out"], rtol=1e-6, atol=1e-3)


def test_an_unnamed_soil_serves_the_soils_no_model_is_for(logs):
    """A named sandy loam beside an unnamed model: dig_1m (sandy loam) meets
    only the named one, dig_2m (loamy sand) only the unnamed one; a log naming
    no soil runs both as declared."""
    c = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t_soil.yaml")
    T.add_soil(c, "other", "", {"cohesion": 0.0}, template_soil="sandy loam")
    compare.apply_soil(c, logs["dig_1m"])
    assert (c.component("soil")["present"], c.component("other")["present"]) == (1.0, 0.0)
    notes = compare.apply_soil(c, logs["dig_2m"])
    assert (c.component("soil")["present"], c.component("other")["present"]) == (0.0, 1.0)
    assert "other: present (loamy sand in the log's meta)" in notes
    unnamed = copy.copy(logs["dig_1m"])
    unnamed.meta = {k: v for k, v in unnamed.meta.items() if k != "soil"}
    compare.apply_soil(c, unnamed)
    assert (c.component("soil")["present"], c.component("other")["present"]) == (1.0, 1.0)


def test_the_two_soil_circuit_replays_dig_2m_in_its_sand_better_than_the_pooled_soil(logs):
    """circuits/excavator_20t_two_soils.yaml (the soil circuit extended: a
    fee_soil per soil type, fitted by type on the three digs): dig_2m runs in
    the loamy sand only, and every arm and bucket pressure replays closer
    than with the pooled soil (2026-12-18, datasheet hydraulics: NRMSE
    5.8 / 9.8 / 7.9 / 7.8 -> 3.6 / 7.7 / 5.6 / 2.8 %; with the soil read by the
    statics, before, 4.0 / 7.9 / 6.1 / 3.9 %)."""
    goal = ("arm_cyl.p_cap", "arm_cyl.p_rod", "bucket_cyl.p_cap", "bucket_cyl.p_rod")
    two = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t_two_soils.yaml")
    pooled = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t_soil.yaml")
    assert {n for n, c in two.components.items() if c.type_name == "fee_soil"} == \
        {"sandy_loam", "loamy_sand"}
    a = compare.compare(two, logs["dig_2m"])
    b = compare.compare(pooled, logs["dig_2m"])
    assert two.component("sandy_loam")["present"] == 0.0
    assert two.component("loamy_sand")["present"] == 1.0
    err = {m.channel: m.nrmse for m in a.metrics if m.phase == "all"}
    ref = {m.channel: m.nrmse for m in b.metrics if m.phase == "all"}
    for ch in goal:
        assert err[ch] < 0.85 * ref[ch], (ch, err[ch], ref[ch])

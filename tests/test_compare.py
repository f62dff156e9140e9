"""Simulate-and-compare against logs: metrics checked on cases with a known
answer, the report rendered, the command line end to end."""
import subprocess
import sys

import numpy as np
import pytest

import hydrasim
from hydrasim import HydrasimError, compare, report
from hydrasim.fielddata import read_log
from tests.conftest import ROOT, circuit, shared

CIRCUIT = """
name: driven orifice
simulation: {rtol: 1e-8}
components:
  src: {type: flow_source}
  q: {type: constant, value: 0}
  vol: {type: volume, volume: 0.1 L}
  ori: {type: orifice, area: 1 mm^2, transition_pressure: 100}
  tank: {type: tank}
connections:
  - [src.port, vol.port, ori.A]
  - [ori.B, tank.port]
  - [q.out, src.q_set]
channels:
  drive: {q_meas: q}
  compare: {vol.p: vol.p}
  pressures: gauge
"""


def make_log(tmp_path, scale=1.0, noise=0.0):
    """A 'measured' log made by the model itself: flow steps, gauge pressure."""
    t = np.arange(0, 1.0 + 1e-9, 0.01)
    q = np.where(t < 0.3, 2e-5, np.where(t < 0.6, 4e-5, 1e-5))
    c = circuit(CIRCUIT.replace("value: 0}", "value: 0}"))
    c.component("q").values["value"] = 0.0
    from hydrasim.components.sources import Table
    c.graph.nodes["q"]["component"] = Table.from_arrays("q", t, q)
    r = hydrasim.simulate(c, t_end=1.0, output_step=0.01)
    p = (r["vol.p"] - 101325) * scale + noise * np.random.default_rng(1).standard_normal(len(t))
    rows = ["time [s],q_meas [L/min],vol.p [bar]"] + [
        f"{a:.2f},{b * 6e4:.9g},{c_ / 1e5:.9g}" for a, b, c_ in zip(t, q, p)]
    path = tmp_path / "run.csv"
    path.write_text("\n".join(rows) + "\n")
    (tmp_path / "run.meta.yaml").write_text("phases:\n- {name: high, start: 0.3, end: 0.6}\n")
    return path


def test_model_against_its_own_log_is_perfect(tmp_path):
    cmp = compare.compare(circuit(CIRCUIT), read_log(make_log(tmp_path)))
    m = {x.phase: x for x in cmp.metrics}
    assert m["all"].r == pytest.approx(1.0, abs=1e-9)
    assert m["all"].nrmse < 1e-5
    assert abs(m["all"].bias) < 1e-3 * m["all"].rmse + 1.0
    assert set(m) == {"all", "high"}


def test_metrics_of_a_scaled_measurement(tmp_path):
    """Measured = 0.9 x simulated: R = 1, bias = 0.1 mean(sim), max error at the peak."""
    cmp = compare.compare(circuit(CIRCUIT), read_log(make_log(tmp_path, scale=0.9)))
    m = next(x for x in cmp.metrics if x.phase == "all")
    sim, meas = cmp.simulated["vol.p"], cmp.measured["vol.p"]
    assert m.r == pytest.approx(1.0, abs=1e-9)
    assert m.bias == pytest.approx(np.mean(sim - meas), rel=1e-9)
    assert m.bias == pytest.approx(0.1 * np.mean(sim) / 1.0, rel=1e-3)
    assert m.rmse == pytest.approx(np.sqrt(np.mean((sim - meas) ** 2)), rel=1e-12)
    assert m.nrmse == pytest.approx(m.rmse / np.ptp(meas), rel=1e-12)
    k = np.argmax(np.abs(sim - meas))
    assert m.t_max_error == pytest.approx(cmp.t[k]) and 0.3 <= m.t_max_error <= 0.6


def test_report_files_and_plot(tmp_path):
    log = make_log(tmp_path, noise=2e3)
    cmp = compare.compare(circuit(CIRCUIT), read_log(log))
    files = report.write(cmp, tmp_path / "rep", str(log), [str(log)])
    names = sorted(p.split("/")[-1] for p in files)
    assert names == ["metrics.csv", "report.md", "run_vol.png"]
    png = (tmp_path / "rep" / "run_vol.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20000
    import matplotlib.image as mpimg
    img = mpimg.imread(tmp_path / "rep" / "run_vol.png")
    assert img.shape[0] > 600 and img.shape[1] > 800
    assert img[..., :3].std() > 0.05                      # not a blank canvas
    head = (tmp_path / "rep" / "metrics.csv").read_text().splitlines()[:6]
    import hashlib
    assert f"# log_sha256: {hashlib.sha256(log.read_bytes()).hexdigest()}" in head
    assert head[0].startswith("# hydrasim: ")
    md = (tmp_path / "rep" / "report.md").read_text()
    assert "| `vol.p` | all |" in md and "![run_vol.png](run_vol.png)" in md


def test_missing_drive_and_compare_columns_are_explained(tmp_path):
    log = read_log(make_log(tmp_path))
    with pytest.raises(HydrasimError) as e:
        compare.compare(circuit(CIRCUIT.replace("drive: {q_meas: q}", "drive: {q_mea: q}")), log)
    assert "no column 'q_mea'" in str(e.value) and "columns present: q_meas, vol.p" in str(e.value)
    with pytest.raises(HydrasimError) as e:
        compare.compare(circuit(CIRCUIT.replace("compare: {vol.p: vol.p}", "compare: {vol.pp: vol.p}")), log)
    assert "no column 'vol.pp'" in str(e.value)
    with pytest.raises(HydrasimError) as e:
        compare.compare(circuit(CIRCUIT.replace("drive: {q_meas: q}", "drive: {q_meas: vol}")), log)
    assert "not a signal source" in str(e.value)


def test_cli_compare(tmp_path):
    log = make_log(tmp_path)
    cfile = tmp_path / "c.yaml"
    cfile.write_text(CIRCUIT)
    p = subprocess.run([sys.executable, "-m", "hydrasim.cli", "compare", str(cfile), str(log),
                        "-o", str(tmp_path / "out"), "--phase", "late:0.6:1.0"],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    assert "vol.p" in p.stdout and "late" in p.stdout and "NRMSE" in p.stdout
    assert (tmp_path / "out" / "report.md").exists()
    bad = subprocess.run([sys.executable, "-m", "hydrasim.cli", "compare", str(cfile),
                          str(tmp_path / "none.csv")], capture_output=True, text=True, timeout=600)
    assert bad.returncode == 1 and "Traceback" not in bad.stderr


def test_mts_chirp_compare_runs():
    """The uncalibrated servo-actuator model follows the measured chirp (the
    metrics are what they are; see docs/compare.md)."""
    log = read_log(shared("data/mts-actuator/chirp_1A.csv"))
    cmp = compare.compare(hydrasim.load_circuit(ROOT / "circuits" / "mts_actuator.yaml"), log)
    m = cmp.metrics[0]
    assert m.n == len(log.t)
    assert m.r > 0.9


def test_unit_of_a_compared_column_must_fit_its_trace(tmp_path):
    log = make_log(tmp_path)
    text = log.read_text().replace("vol.p [bar]", "vol.p [mm]")
    bad = tmp_path / "badunit.csv"
    bad.write_text(text)
    with pytest.raises(HydrasimError) as e:
        compare.compare(circuit(CIRCUIT), read_log(bad))
    assert "is in [mm]" in str(e.value) and "[Pa]" in str(e.value)


def test_a_soil_circuit_digs_in_the_terrain_of_each_log(tmp_path):
    """boom_updown was logged at a pit's edge (its meta: ground at z = 0 to
    x = 1.0 m, then 12 m down); the soil circuit's own terrain is a level
    site. Replayed with the log's terrain the tooth never touches soil (its
    lowest point is 1.6 m below z = 0, beyond the edge); the same log without
    its meta digs through the level site the circuit declares."""
    import shutil
    soil = ROOT / "circuits" / "excavator_20t_soil.yaml"
    log = ROOT / "data" / "excavator-field" / "boom_updown.csv"
    cmp = compare.compare(hydrasim.load_circuit(soil), read_log(log))
    assert any("terrain from the log's meta" in n for n in cmp.notes)
    assert np.max(np.abs(cmp.result["soil.force"])) == 0.0
    bare = tmp_path / "boom_updown.csv"                         # the CSV without its meta
    shutil.copy(log, bare)
    cmp = compare.compare(hydrasim.load_circuit(soil), read_log(bare))
    depth, force = cmp.result["soil.depth"], cmp.result["soil.force"]
    assert np.max(depth) > 1.0                       # the tooth goes deep into the site
    assert np.min(force[depth > 0.5]) > 1e4          # and the soil pushes back all along


def test_a_bad_terrain_in_the_meta_is_explained(tmp_path):
    log = tmp_path / "run.csv"
    log.write_text("time [s],cmd [1]\n0,0\n0.1,0\n")
    (tmp_path / "run.meta.yaml").write_text("terrain_before_m:\n  points_x_z: [[2, 0], [1, 0]]\n")
    with pytest.raises(HydrasimError) as e:
        compare.log_terrain(read_log(log))
    text = str(e.value)
    assert "run.meta.yaml" in text and "x increasing" in text and "points_x_z: [[" in text

"""Calibration against synthetic measurements made with known parameter
values (tests/calibration/synthetic.py): the fit recovers them within its
own confidence intervals, the calibrated file keeps the user's text, and
bad requests are explained."""
import subprocess
import sys

import numpy as np
import pytest

import hydrasim
from hydrasim import HydrasimError
from hydrasim.calibration import Replay, calibrate, fit_params, parse_bounds
from hydrasim.calibration.replay import ParamRef
from hydrasim.calibration.yaml_edit import calibrated_text
from hydrasim.fielddata import read_log
from tests.calibration.synthetic import CIRCUIT, make_log
from tests.conftest import ROOT

TRUTH = {"cyl.coulomb_friction": 800.0, "cyl.viscous_friction": 6000.0, "cyl.leakage": 3e-12}


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    d = tmp_path_factory.mktemp("logs")
    return [read_log(make_log(d / f"lift_{k}.csv", TRUTH, noise=0.01, seed=k)) for k in (1, 2)]


def test_replay_updates_the_assembled_model_in_place(logs):
    """A run with new values equals a fresh load + assembly with those values."""
    c = hydrasim.load_circuit(CIRCUIT)
    refs = [ParamRef.parse(k, c) for k in TRUTH]
    rp = Replay(c, logs[0], refs, rtol=1e-8)
    rp.run([300.0, 2000.0, 1e-13])
    got = rp.run(list(TRUTH.values()))
    c2 = hydrasim.load_circuit(CIRCUIT)
    for k, v in TRUTH.items():
        c2.component("cyl").values[k.split(".")[1]] = v
    fresh = Replay(c2, logs[0], [], rtol=1e-8).run()
    for col in got:
        assert np.max(np.abs(got[col] - fresh[col])) <= 1e-9 * np.ptp(fresh[col]), col


def test_three_parameters_recovered_within_their_intervals(logs):
    c = hydrasim.load_circuit(CIRCUIT)
    params = fit_params(c, {"cyl.coulomb_friction": None, "cyl.viscous_friction": None,
                            "cyl.leakage": (1e-14, 1e-10)})
    cal = calibrate(c, logs, params, starts=3, workers=2)
    for p, v, (a, b) in zip(params, cal.values, cal.ci95):
        true = TRUTH[p.ref.key]
        assert v == pytest.approx(true, rel=0.05), p.ref.key
        assert a < true < b, (p.ref.key, a, true, b)
        assert b - a < 0.3 * true                     # and the interval says something
    assert cal.cost < 0.5 * cal.cost_start
    # the fit reaches the noise floor: NRMSE about the 1 % noise on every channel
    for m in cal.metrics_after:
        assert 0.008 < m.nrmse < 0.013, (m.phase, m.channel, m.nrmse)
    costs = [c for _, c in cal.starts]
    assert max(costs) - min(costs) < 1e-3 * min(costs)      # every start found the same minimum
    assert np.allclose(np.diag(cal.corr), 1.0)


def test_calibrated_file_keeps_the_users_text(tmp_path):
    text = CIRCUIT.read_text()
    new = calibrated_text(text, [("cyl.coulomb_friction", 786.5, "N"),
                                 ("cyl.static_friction", 900.0, "N"),
                                 ("load.viscous_friction", 12.5, "N*s/m")], ["calibrated"])
    old_lines, new_lines = text.splitlines(), new.splitlines()
    assert new_lines[0] == "# calibrated"
    changed = [ln for ln in new_lines[1:] if ln not in old_lines]
    assert changed == ["    coulomb_friction: 786.5 N          # nominal",
                       "    static_friction: 900 N",
                       "  load: {type: mass, mass: 400 kg, gravity: -9.81, viscous_friction: 12.5 N*s/m}"]
    assert all(ln in new_lines for ln in old_lines if "coulomb_friction" not in ln
               and "load:" not in ln)                      # comments and order kept
    c = hydrasim.loads_circuit(new, "new.yaml")
    assert c.component("cyl")["coulomb_friction"] == 786.5
    assert c.component("load")["viscous_friction"] == 12.5


def test_replay_settings_written_into_the_file_reproduce_the_fitted_replay(logs):
    """A command delay and gain, a sensor lag, offset and gain (parameters of
    the replay) go into the file's channels section; the file loaded again
    replays exactly what the fit replayed with those values."""
    from hydrasim.calibration.replay import file_values
    from hydrasim.compare import channel_map
    c = hydrasim.load_circuit(CIRCUIT)
    keys = ["drive:cmd.delay", "drive:cmd.gain", "channel:cyl.p_cap.lag",
            "channel:cyl.p_cap.offset", "channel:cyl.p_cap.gain", "channel:cyl.x.offset"]
    values = [0.012, 0.9, 0.02, 1.5e5, 1.04, -2e-3]
    refs = [ParamRef.parse(k, c) for k in keys]
    fitted = Replay(c, logs[0], refs, rtol=1e-8).run(values)
    new = calibrated_text(CIRCUIT.read_text(), file_values(c, list(zip(refs, values))), [])
    assert "cmd: {source: cmd, delay: 0.012 s, gain: 0.9}" in new
    assert "cyl.p_cap: {trace: cyl.p_cap, lag: 0.02 s, gain: 1.04, offset: 150000}" in new
    c2 = hydrasim.loads_circuit(new, str(CIRCUIT))
    drive, chans, _ = channel_map(c2)
    assert (drive["cmd"].delay, drive["cmd"].gain) == (0.012, 0.9)
    assert [ch.lag for ch in chans if ch.column == "cyl.p_cap"] == [0.02]
    replayed = Replay(c2, logs[0], [], rtol=1e-8).run()
    for col in fitted:
        assert np.max(np.abs(fitted[col] - replayed[col])) <= 1e-9 * np.ptp(fitted[col]), col
    # and the fit starts from what the file declares
    assert [r.get(c2) for r in refs[:3]] == [0.012, 0.9, 0.02]


def test_bad_channel_settings_are_explained():
    text = CIRCUIT.read_text().replace("    cmd: cmd", "    cmd: {source: cmd, delai: 2 ms}")
    with pytest.raises(HydrasimError, match="delai.*delay"):
        Replay(hydrasim.loads_circuit(text, "x.yaml"), None, [])


def test_bad_requests_are_explained():
    c = hydrasim.load_circuit(CIRCUIT)
    with pytest.raises(HydrasimError, match="did you mean 'coulomb_friction'"):
        ParamRef.parse("cyl.colomb_friction", c)
    with pytest.raises(HydrasimError, match="no component 'cly'"):
        ParamRef.parse("cly.leakage", c)
    with pytest.raises(HydrasimError, match="give bounds"):
        fit_params(c, {"cyl.piston_mass": None})           # nominal 0: no default range
    # where the effect library covers the parameter, its range is the example
    hoses = hydrasim.load_circuit(ROOT / "tests" / "diagnose" / "pump_lift_hoses.yaml")
    with pytest.raises(HydrasimError, match=r"viscoelastic_bulk_modulus=5e\+07\.\.1e\+12 Pa"):
        fit_params(hoses, {"hose_A.viscoelastic_bulk_modulus": None})     # inf: none
    # a range the component would refuse: a negative leakage, a bore of 0
    with pytest.raises(HydrasimError, match="cyl.leakage must not be negative; start it at 0"):
        fit_params(c, {"cyl.leakage": (-1e-12, 1e-11)})
    with pytest.raises(HydrasimError, match=r"must be greater than zero; start it above 0, "
                                            r"e\.g\. 0\.\d+\.\.\d"):
        fit_params(c, {"cyl.bore": (0.0, 0.2)})
    with pytest.raises(HydrasimError, match="LOW < HIGH"):
        parse_bounds("10..1 N", "N")
    assert parse_bounds("0..2 kN", "N") == (0.0, 2000.0)
    assert parse_bounds("1 MPa..2 MPa", "Pa") == (1e6, 2e6)


def test_calibrate_on_the_command_line(tmp_path, logs):
    out = tmp_path / "lift.calibrated.yaml"
    before = CIRCUIT.read_bytes()
    p = subprocess.run([sys.executable, "-m", "hydrasim.cli", "calibrate", str(CIRCUIT),
                        logs[0].path, "--fit", "cyl.coulomb_friction", "--starts", "1",
                        "--workers", "1", "-o", str(out)],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    assert "95 % interval" in p.stdout and "NRMSE after" in p.stdout
    # progress on stderr while it runs
    assert "calibrate: 1 parameters on 1 log(s), 1 start(s), 1 process(es)" in p.stderr
    assert "start 1 of 1: ends at cost" in p.stderr
    assert CIRCUIT.read_bytes() == before
    c = hydrasim.load_circuit(out)
    assert c.component("cyl")["coulomb_friction"] != 300.0
    assert out.read_text().startswith("# calibrated by hydrasim")


def test_a_fitted_command_delay_is_written_into_the_channels_on_the_command_line(tmp_path):
    """calibrate --fit drive:cmd.delay from a declared 35 ms: the written file plays
    the command late by the fitted delay. (The fit is local: its cost is
    multimodal in a delay, from 0 or 20 ms it ends at 0 or 19 ms; diagnose
    starts timing effects from a grid for that reason.)"""
    from hydrasim.compare import channel_map
    log = make_log(tmp_path / "late.csv", {**TRUTH, "drive:cmd.delay": 0.04}, noise=0.01, seed=3)
    circuit = tmp_path / "lift.yaml"
    circuit.write_text(CIRCUIT.read_text()
                       .replace("coulomb_friction: 300 N", "coulomb_friction: 800 N")
                       .replace("viscous_friction: 2000 N*s/m", "viscous_friction: 6000 N*s/m")
                       .replace("leakage: 1e-13", "leakage: 3e-12")
                       .replace("    cmd: cmd", "    cmd: {source: cmd, delay: 35 ms}"))
    out = tmp_path / "lift.calibrated.yaml"
    p = subprocess.run([sys.executable, "-m", "hydrasim.cli", "calibrate", str(circuit), str(log),
                        "--fit", "drive:cmd.delay=0..0.1 s", "--workers", "1", "-o", str(out)],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    drive, _, _ = channel_map(hydrasim.load_circuit(out))
    assert drive["cmd"].source == "cmd"
    assert drive["cmd"].delay == pytest.approx(0.04, rel=0.02)      # from 35 ms to the truth

"""The command line: real files, exit codes, messages without tracebacks."""
import subprocess
import sys

from tests.conftest import ROOT


def hydrasim(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "hydrasim.cli", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=600)


def test_simulate_writes_csv(tmp_path):
    out = tmp_path / "servo.csv"
    p = hydrasim("simulate", str(ROOT / "circuits" / "servo_position.yaml"), "--t-end", "0.3",
                 "-o", str(out), "--traces", "cyl.x,cyl.p_cap")
    assert p.returncode == 0, p.stderr
    assert "0.3 s simulated" in p.stdout
    header = [ln for ln in out.read_text().splitlines() if not ln.startswith("#")][0]
    assert header == "time [s],cyl.x [m],cyl.p_cap [Pa]"


def test_validate_and_types():
    p = hydrasim("validate", str(ROOT / "circuits" / "open_centre_two_sections.yaml"))
    assert p.returncode == 0 and "OK" in p.stdout and "algebraic" in p.stdout
    p = hydrasim("validate", str(ROOT / "circuits" / "excavator_20t_autodig.yaml"))
    assert p.returncode == 0 and "(extends " in p.stdout and "excavator_20t.yaml): OK" in p.stdout
    p = hydrasim("types", "cylinder")
    assert p.returncode == 0 and "bore" in p.stdout


def test_errors_exit_nonzero_without_traceback(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("components:\n  p: {type: fixed_pmp}\n")
    p = hydrasim("validate", str(bad))
    assert p.returncode == 1
    assert "bad.yaml:2" in p.stderr and "fixed_pump" in p.stderr
    assert "Traceback" not in p.stderr
    p = hydrasim("simulate", str(tmp_path / "missing.yaml"))
    assert p.returncode == 1 and "Traceback" not in p.stderr
    p = hydrasim("simulate", str(ROOT / "circuits" / "servo_position.yaml"), "--t-end", "0.01",
                 "-o", str(tmp_path / "x.csv"), "--traces", "cyl.pcap")
    assert p.returncode == 1 and "did you mean" in p.stderr and "Traceback" not in p.stderr


def test_refuses_to_overwrite_the_circuit(tmp_path):
    src = (ROOT / "circuits" / "servo_position.yaml").read_text()
    c = tmp_path / "c.yaml"
    c.write_text(src)
    p = hydrasim("simulate", str(c), "--t-end", "0.01", "-o", str(c))
    assert p.returncode == 1
    assert c.read_text() == src


def test_energy_account_on_the_command_line():
    p = hydrasim("energy", str(ROOT / "circuits" / "open_centre_lift.yaml"), "--t-end", "1")
    assert p.returncode == 0, p.stderr
    assert "absorbed [J]" in p.stdout and "pump" in p.stdout and "delivered in total" in p.stdout


def test_an_internal_error_is_reported_as_a_bug_with_its_traceback_in_a_file(monkeypatch, capsys):
    import hydrasim.cli as cli

    def broken(args):
        raise ZeroDivisionError("float division by zero")
    monkeypatch.setattr(cli, "cmd_types", broken)
    assert cli.main(["types"]) == 3
    err = capsys.readouterr().err
    assert "internal error (ZeroDivisionError" in err and "bug in hydrasim" in err
    assert "Traceback" not in err
    path = err.split("details are in ")[1].split(". Please")[0]
    text = open(path).read()
    assert "Traceback" in text and "ZeroDivisionError" in text
    import os
    os.unlink(path)



def test_counts_out_of_range_are_refused_by_the_parser(capsys):
    """A count (processes, starts, grid points) below its least is refused
    before anything runs, naming the option (``envelope --grid 0`` was an
    internal error, ``calibrate --starts 0`` a silent single start)."""
    import pytest

    import hydrasim.cli as cli
    circuit = str(ROOT / "circuits" / "excavator_20t.yaml")
    log = str(ROOT / "data" / "excavator-field" / "boom_updown.csv")
    for argv, says in ((["calibrate", circuit, log, "--starts", "0"], "--starts: give a "
                        "whole number >= 1, got '0'"),
                       (["calibrate", circuit, log, "--workers", "-1"], "--workers: give a "
                        "whole number >= 1, got '-1'"),
                       (["envelope", str(ROOT / "linkage" / "excavator_20t.yaml"), "--grid",
                         "1"], "--grid: give a whole number >= 2, got '1'"),
                       (["calibrate", circuit, log, "--starts", "two"], "--starts: give a "
                        "whole number >= 1, got 'two'")):
        with pytest.raises(SystemExit) as exc:
            cli.main(argv)
        assert exc.value.code == 2, argv
        err = capsys.readouterr().err
        assert says in err and "Traceback" not in err, err


def test_a_parameter_fitted_twice_is_refused(capsys):
    import hydrasim.cli as cli
    circuit = str(ROOT / "circuits" / "excavator_20t.yaml")
    log = str(ROOT / "data" / "excavator-field" / "boom_updown.csv")
    assert cli.main(["calibrate", circuit, log, "--fit", "boom_cyl.coulomb_friction=0..3e4",
                     "--fit", "boom_cyl.coulomb_friction=0..2e4"]) == 1
    err = capsys.readouterr().err
    assert "--fit boom_cyl.coulomb_friction is given twice" in err and "Traceback" not in err

"""hydrasim plan on the command line: the report files, the best dig
written into a new circuit that loads and reproduces it, the user's file
untouched, bad flags explained."""
import csv
import hashlib
import math
import shutil

import pytest

import hydrasim
from hydrasim.cli import main
from hydrasim.planning import declared_action
from tests.conftest import ROOT


@pytest.fixture()
def site(tmp_path):
    (tmp_path / "circuits").mkdir()
    (tmp_path / "linkage").mkdir()          # the circuit names ../linkage/excavator_20t.yaml
    shutil.copy(ROOT / "linkage" / "excavator_20t.yaml", tmp_path / "linkage" / "excavator_20t.yaml")
    src = tmp_path / "circuits" / "dig.yaml"
    shutil.copy(ROOT / "circuits" / "excavator_20t_autodig.yaml", src)
    for base in ("excavator_20t_soil.yaml", "excavator_20t.yaml"):     # the files it extends
        shutil.copy(ROOT / "circuits" / base, tmp_path / "circuits" / base)
    return tmp_path, src


def test_plan_writes_report_and_planned_circuit(site, capsys):
    tmp, src = site
    before = hashlib.sha256(src.read_bytes()).hexdigest()
    out = tmp / "report"
    code = main(["plan", str(src), "--candidates", "6", "--workers", "1", "-o", str(out),
                 "--range", "start_x=7.5..9 m", "--range", "force_ref=150 kN"])
    text = capsys.readouterr().out
    assert code == 0, text
    assert hashlib.sha256(src.read_bytes()).hexdigest() == before
    with open(out / "candidates.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 7 and rows[-1]["candidate"] == "declared"
    assert {float(r["force_ref [kN]"]) for r in rows[:-1]} == {150.0}
    assert (out / "plan.png").stat().st_size > 10_000
    planned = hydrasim.load_circuit(tmp / "circuits" / "dig.planned.yaml")
    best = max((r for r in rows[:-1] if r["feasible"] == "True"),
               key=lambda r: float(r["utility"]))
    got = declared_action(planned)
    assert got.start_x == pytest.approx(float(best["start_x [m]"]), abs=1e-4)
    assert math.degrees(got.bucket_angle) == pytest.approx(float(best["bucket_angle [deg]"]),
                                                           abs=1e-3)
    assert got.depth == pytest.approx(float(best["depth [m]"]), abs=1e-5)
    assert f"utility {float(best['utility']):.3f}" in text


@pytest.mark.parametrize("flags, message", [
    (["--range", "start=7..9 m"], "did you mean 'start_x'"),
    (["--range", "depth=1..0.5 m"], "LOW < HIGH"),
    (["--set", "arm_ned=1 m"], "did you mean 'arm_end'"),
    (["--set", "arm_end=1 kg"], "--set arm_end=1 kg"),
    (["--max-pressure", "34 m"], "--max-pressure"),
])
def test_bad_plan_flags_are_explained(site, capsys, flags, message):
    tmp, src = site
    code = main(["plan", str(src), "--candidates", "2", "--workers", "1",
                 "-o", str(tmp / "r")] + flags)
    err = capsys.readouterr().err
    assert code == 1 and message in err and "Traceback" not in err
    assert not (tmp / "circuits" / "dig.planned.yaml").exists()


def test_plan_on_the_surrogate_from_the_command_line(site, capsys):
    tmp, src = site
    nets = tmp / "nets.json"
    assert main(["surrogate", "train", str(src), "--from-model", "8", "--max-delay", "4",
                 "--delay-step", "4", "--starts", "1", "-o", str(nets)]) == 0
    out = tmp / "splan"
    code = main(["plan", str(src), "--surrogate", str(nets), "--candidates", "30",
                 "--confirm", "2", "--workers", "1", "-o", str(out)])
    text = capsys.readouterr().out
    assert code == 0, text
    with open(out / "surrogate_candidates.csv") as f:
        assert len(list(csv.DictReader(f))) == 30
    assert "30 candidate digs screened on the surrogate" in text
    with open(out / "candidates.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 3 and rows[-1]["candidate"] == "declared"     # 2 confirmed + declared
    assert (tmp / "circuits" / "dig.planned.yaml").exists()

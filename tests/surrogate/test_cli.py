"""hydrasim surrogate on the command line: train writes networks that
evaluate reads back; bad input is explained."""
import json

from hydrasim.cli import main
from tests.conftest import ROOT

CIRCUIT = str(ROOT / "circuits" / "excavator_20t.yaml")
LOGS = ROOT / "data" / "excavator-field"


def test_train_then_evaluate(tmp_path, capsys):
    out = tmp_path / "nets.json"
    code = main(["surrogate", "train", CIRCUIT, str(LOGS / "boom_updown.csv"),
                 "--holdout", str(LOGS / "arm_inout.csv"), "--joints", "boom,arm",
                 "--max-delay", "8", "--delay-step", "4", "--starts", "1", "--workers", "1",
                 "-o", str(out)])
    text = capsys.readouterr().out
    assert code == 0, text
    nets = json.loads(out.read_text())
    assert set(nets) == {"boom", "arm"} and len(nets["boom"]["weights"]) == 26
    assert "| boom | arm_inout |" in text and "delayed static gain" in text
    assert main(["surrogate", "evaluate", str(out), CIRCUIT, str(LOGS / "arm_inout.csv")]) == 0
    again = capsys.readouterr().out
    # the same numbers from the saved networks
    row = [ln for ln in text.splitlines() if ln.startswith("| boom | arm_inout |")][0]
    assert row in again


def test_bad_input_is_explained(tmp_path, capsys):
    assert main(["surrogate", "evaluate", str(tmp_path / "none.json"), CIRCUIT,
                 str(LOGS / "arm_inout.csv")]) == 1
    assert "write them with 'hydrasim surrogate train'" in capsys.readouterr().err
    assert main(["surrogate", "train", CIRCUIT, str(LOGS / "arm_inout.csv"), "--joints",
                 "stick", "-o", str(tmp_path / "n.json")]) == 1
    assert "--joints: stick not among boom, arm, bucket" in capsys.readouterr().err

"""The bad-input corpus: every file under bad_circuits/ and bad_logs/ must
give a clean hydrasim error (never a traceback, a hang or a silent result)
whose text holds the expected phrases and names the file and line.

Circuit files carry their expectations in ``# expect:`` / ``# at:`` comment
lines (EXPECT.yaml for the files that cannot hold comments); logs in
bad_logs/EXPECT.yaml. The counts are reported in docs/robustness.md."""
import pathlib
import re

import pytest
import yaml

import hydrasim
from hydrasim import HydrasimError, compare
from hydrasim.assembly import assemble
from hydrasim.cli import main
from hydrasim.fielddata import read_log
from tests.conftest import ROOT

HERE = pathlib.Path(__file__).parent
CIRCUITS = sorted(p for p in (HERE / "bad_circuits").glob("*.yaml") if p.name != "EXPECT.yaml")
LOGS = yaml.safe_load((HERE / "bad_logs" / "EXPECT.yaml").read_text())
EXTRA = yaml.safe_load((HERE / "bad_circuits" / "EXPECT.yaml").read_text())


def expectations(path: pathlib.Path):
    if path.name in EXTRA:
        return EXTRA[path.name], None
    text = path.read_text()
    expect = re.findall(r"^# expect: (.*)$", text, re.M)
    at = re.findall(r"^# at: (\d+)$", text, re.M)
    assert expect, f"{path.name} states no '# expect:' line"
    return expect, int(at[0]) if at else None


def run_circuit(path):
    c = hydrasim.load_circuit(path)
    hydrasim.simulate(assemble(c), t_end=min(c.settings.t_end, 0.01))


def test_corpus_is_large():
    assert len(CIRCUITS) >= 50 and len(LOGS) >= 20


@pytest.mark.parametrize("path", CIRCUITS, ids=[p.stem for p in CIRCUITS])
def test_bad_circuit_gives_its_error(path):
    expect, at = expectations(path)
    with pytest.raises(HydrasimError) as e:
        run_circuit(path)
    msg = str(e.value)
    for phrase in expect:
        assert phrase in msg, f"{path.name}: {phrase!r} not in\n{msg}"
    assert path.name in msg
    if at is not None:
        assert f"{path.name}:{at}" in msg, msg


@pytest.mark.parametrize("path", CIRCUITS, ids=[p.stem for p in CIRCUITS])
def test_bad_circuit_on_the_command_line_exits_cleanly(path, capsys):
    assert main(["validate", str(path)]) == 1
    err = capsys.readouterr().err
    assert "error" in err and "Traceback" not in err


@pytest.mark.parametrize("name", sorted(LOGS))
def test_bad_log_gives_its_error(name):
    spec = LOGS[name]
    path = HERE / "bad_logs" / name
    with pytest.raises(HydrasimError) as e:
        log = read_log(path)
        assert spec["stage"] == "compare", f"{name} was read without complaint"
        compare.compare(hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t.yaml"), log)
    msg = str(e.value)
    for phrase in spec["expect"]:
        assert phrase in msg, f"{name}: {phrase!r} not in\n{msg}"
    assert name.replace(".csv", "") in msg
    if "at" in spec:
        assert f"{name}:{spec['at']}" in msg, msg


def test_huge_circuit_file_is_refused_before_parsing(tmp_path):
    big = tmp_path / "huge.yaml"
    with open(big, "w") as f:
        f.write("components:\n  tank: {type: tank}\n")
        line = "# " + "x" * 1000 + "\n"
        for _ in range(21 * 1024):
            f.write(line)
    with pytest.raises(HydrasimError, match="MiB"):
        hydrasim.load_circuit(big)


def test_huge_log_is_refused_before_parsing(tmp_path, monkeypatch):
    from hydrasim import fielddata
    monkeypatch.setattr(fielddata, "MAX_BYTES", 1024 * 1024)
    big = tmp_path / "huge.csv"
    src = (ROOT / "data" / "excavator-field" / "boom_updown.csv").read_text()
    head, rows = src.split("\n", 1)
    big.write_text(head + "\n" + rows * 6)      # about 1.3 MB
    assert big.stat().st_size > 1024 * 1024
    with pytest.raises(HydrasimError, match="MiB"):
        read_log(big)

"""Field-log reader: SI conversion, gaps, and a clear error for each bad log."""
import numpy as np
import pytest

from hydrasim import HydrasimError
from hydrasim.fielddata import read_log
from tests.conftest import shared

GOOD = "time [s],p [bar],x [mm],cmd [1]\n0,1,10,0\n0.01,2,11,0.5\n0.02,3,12,1\n"


def write(tmp_path, text, name="log.csv", binary=False):
    p = tmp_path / name
    if binary:
        p.write_bytes(text)
    else:
        p.write_text(text)
    return p


def test_reads_and_converts_to_si(tmp_path):
    log = read_log(write(tmp_path, GOOD))
    np.testing.assert_allclose(log.column("p"), [1e5, 2e5, 3e5])
    np.testing.assert_allclose(log.column("x"), [0.010, 0.011, 0.012])
    assert log.units == {"p": "Pa", "x": "m", "cmd": "1"}
    assert log.duration == pytest.approx(0.02)


def test_meta_yaml_beside_the_log(tmp_path):
    write(tmp_path, GOOD)
    (tmp_path / "log.meta.yaml").write_text("machine: test\nphases:\n- {name: a, start: 0, end: 0.01}\n")
    log = read_log(tmp_path / "log.csv")
    assert log.meta["machine"] == "test"


def test_short_nan_gaps_filled_long_ones_kept(tmp_path):
    rows = ["time [s],y [1]"] + [f"{i * 0.01:.2f},{'' if i in (3, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21) else i}"
                                 for i in range(30)]
    log = read_log(write(tmp_path, "\n".join(rows) + "\n"), max_gap=0.05)
    y = log.column("y")
    assert y[3] == pytest.approx(3.0)                  # filled (gap 0.02 s)
    assert np.isnan(y[10:22]).all()                    # 0.13 s gap kept
    assert log.filled["y"] == 1 and log.missing["y"] == 12


@pytest.mark.parametrize("text,expect", [
    ("", "empty"),
    ("time [s];p [Pa]\n0;1\n0.1;2\n", "separated by semicolons"),
    ("time [s],p\n0,1\n0.1,2\n", "has no unit"),
    ("time [s],p [blargs]\n0,1\n0.1,2\n", "unknown unit"),
    ("time [s],p [Pa]\n0,1\n", "at least two are needed"),
    ("time [s],p [Pa]\n0,1\n0.1,2\n0.1,3\n", "time repeats"),
    ("time [s],p [Pa]\n0,1\n0.2,2\n0.1,3\n", "time runs backwards"),
    ("time [s],p [Pa]\n0,1\n,2\n0.2,3\n", "time is missing"),
    ("time [s],p [Pa]\n0,1\n0.1,2,3\n", "row has 3 values"),
    ("time [s],p [Pa]\n0,1\n0.1,abc\n", "is not a number"),
    ("time [s],p [Pa]\n0,1\n0.1,\"2,5\"\n", "decimal mark"),
    ("x [m],p [Pa]\n0,1\n0.1,2\n", "first column must be 'time [s]'"),
    ("time [m],p [Pa]\n0,1\n0.1,2\n", "not a time unit"),
    ("time [s],p [Pa]\n0,\n0.1,nan\n", "holds no numbers"),
])
def test_bad_logs_give_clear_errors(tmp_path, text, expect):
    with pytest.raises(HydrasimError) as e:
        read_log(write(tmp_path, text))
    assert expect in str(e.value)
    assert "log.csv" in str(e.value)


def test_binary_and_missing_files(tmp_path):
    with pytest.raises(HydrasimError, match="binary"):
        read_log(write(tmp_path, b"\x89PNG\x00\x00", "img.csv", binary=True))
    with pytest.raises(HydrasimError, match="cannot read log"):
        read_log(tmp_path / "nothere.csv")


def test_missing_column_lists_those_present(tmp_path):
    log = read_log(write(tmp_path, GOOD))
    with pytest.raises(HydrasimError) as e:
        log.column("pp")
    assert "columns present: p, x, cmd" in str(e.value) and "'p'" in str(e.value)


def test_excavator_field_logs_read_cleanly():
    folder = shared("data/excavator-field/logs")
    for f in sorted(folder.glob("*.csv")):
        log = read_log(f)
        assert log.units["boom_cyl.p_cap"] == "Pa" and log.units["boom.angle"] == "rad"
        assert log.dt == pytest.approx(0.01)
        assert "terrain_before_m" in log.meta

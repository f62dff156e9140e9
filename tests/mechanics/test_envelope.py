"""Working envelope from the stroke limits against the published figures."""
import subprocess
import sys

import pytest

from hydrasim.mechanics import load_linkage
from hydrasim.mechanics.envelope import plot, working_envelope
from tests.conftest import ROOT

LINKAGE = ROOT / "linkage" / "excavator_20t.yaml"
# issue 4's published figures of a 20 t machine, and this machine's datasheet
PUBLISHED = {"reach_ground": 10.280, "height": 9.600, "dump_height": 6.730, "depth": 6.600}


def test_envelope_within_5_percent_of_published_and_matches_datasheet(tmp_path):
    lk = load_linkage(LINKAGE)
    env = working_envelope(lk, n=30)
    got = {"reach_ground": env.reach_ground, "height": env.height,
           "dump_height": env.dump_height, "depth": env.depth}
    for k, v in PUBLISHED.items():
        assert got[k] == pytest.approx(v, rel=0.05)
    for (name, val), pub in zip(env.table(), lk.published_envelope.values()):
        assert val == pytest.approx(pub, rel=2e-3), name
    png = tmp_path / "env.png"
    plot(env, lk, str(png), lk.published_envelope)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_envelope_command(tmp_path):
    p = subprocess.run([sys.executable, "-m", "hydrasim.cli", "envelope", str(LINKAGE), "-o",
                        str(tmp_path / "e.png"), "--grid", "25"], capture_output=True, text=True,
                       timeout=600)
    assert p.returncode == 0, p.stderr
    assert "max digging depth" in p.stdout and (tmp_path / "e.png").exists()

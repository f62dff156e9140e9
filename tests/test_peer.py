"""The peer check: Hopsan reference circuits rebuilt in circuits/peer/ must
meet every strict (and statistic) figure of merit of the reference suite,
scored by the suite's own checker."""
import numpy as np
import pytest
import yaml

import hydrasim
from hydrasim import peer
from tests.conftest import ROOT, shared

CASES = ["relief_valve", "position_servo", "open_centre", "cylinder_q_endstop_test",
         "cylinder_q_test"]

# Figures whose checker value is not the documented Hopsan value: the reference
# trace is clamped at exactly the level, so the checker's "first sample strictly
# above" finds none and returns the window start (5.0 s) although the circuit
# file documents 5.207 s. We check those against the documented value instead.
CHECKER_ARTEFACTS = {("cylinder_q_endstop_test", "t_hit1")}


@pytest.mark.parametrize("name", CASES)
def test_peer_circuit_meets_figures_of_merit(name, tmp_path):
    ref = shared(f"data/hopsan-reference/{name}")
    circuit = hydrasim.load_circuit(ROOT / "circuits" / "peer" / f"{name}.yaml")
    result = hydrasim.simulate(circuit)
    cand = tmp_path / f"{name}.csv"
    peer.export(result, circuit.channels["compare"], cand)
    figures = peer.check(ref, cand)
    failed = [f"{f.id}: {f.detail}" for f in figures
              if f.cls in ("strict", "statistic") and not f.passed
              and (name, f.id) not in CHECKER_ARTEFACTS]
    assert not failed, "\n".join(failed)
    spec = yaml.safe_load((ref / "circuit.yaml").read_text())
    for fom in spec["figures_of_merit"]:
        if (name, fom["id"]) in CHECKER_ARTEFACTS:
            a, b = fom["window_s"]
            t = result.t
            x = peer.columns(result, circuit.channels["compare"])[fom["column"]]
            m = (t >= a) & (t <= b)
            t_hit = t[m][np.argmax(x[m] >= fom["arguments"]["level"])]
            assert abs(t_hit - fom["hopsan_value"]) <= fom["tolerance"]["abs"]

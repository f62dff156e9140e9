"""Surrogate actuators trained on four excavator field logs, their delay
chosen on a fifth, and tested on the other two (the free run, Cannon &
Singh's metric): the learned dynamics must beat a delayed static gain fitted
on the same logs."""
import numpy as np

import hydrasim
from hydrasim.fielddata import read_log
from hydrasim.surrogate import excavator as E
from tests.conftest import ROOT

TRAIN = ["boom_updown", "arm_inout", "bucket_curldump", "dig_surface"]
VALIDATION = ["dig_2m"]
TEST = ["boom_bucket_combined", "dig_1m"]


def test_networks_beat_a_static_map_on_held_out_logs(tmp_path):
    folder = ROOT / "data" / "excavator-field"          # the bundled copy of the logs
    c = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t.yaml")
    logs = {n: read_log(folder / f"{n}.csv") for n in TRAIN + VALIDATION + TEST}
    # the documented procedure (docs/surrogate.md): the default search, the
    # delay chosen on the validation log; a smaller search chose worse
    nets = E.train(c, [logs[n] for n in TRAIN], validation=[logs[n] for n in VALIDATION])
    held = [logs[n] for n in TEST]
    scores = E.evaluate(nets, c, held)
    static = E.evaluate_static(E.static_maps(c, [logs[n] for n in TRAIN]), c, held)
    assert len(scores) == 6 and all(s.peak > 0.04 for s in scores)     # real motions
    assert np.mean([s.mae for s in scores]) < 0.75 * np.mean([s.mae for s in static])
    # the saved networks predict the same after loading
    E.save(nets, tmp_path / "nets.json")
    again = E.load(tmp_path / "nets.json")
    assert E.evaluate(again, c, held[:1])[0].mae == scores[0].mae

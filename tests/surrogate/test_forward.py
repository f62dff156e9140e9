"""The surrogate forward model: its kinematics against the linkage (a
network that outputs a constant velocity moves each cylinder by v t), and,
trained on full-model digs, its digs against the full model's on the same
candidates."""
import math

import numpy as np
import pytest

import hydrasim
from hydrasim.mechanics import kinematics as K
from hydrasim.planning import ActionSpace, DigAction, start_pose
from hydrasim.surrogate import ActuatorNet
from hydrasim.surrogate.forward import SurrogateExcavator
from hydrasim.surrogate.planning import compare, train_from_model
from tests.conftest import ROOT


@pytest.fixture(scope="module")
def circuit():
    return hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t_autodig.yaml")


@pytest.fixture(scope="module")
def nets(circuit):
    """Networks trained on 24 full-model digs (a small search)."""
    return train_from_model(circuit, ActionSpace().sample(24, seed=3), delays=range(0, 21, 4),
                            starts=2)


def _constant(v):
    """A network whose output is v [m/s] whatever its inputs (weights 0, bias 1)."""
    w = np.zeros(26)
    w[25] = 1.0
    return ActuatorNet(5, 0, 0.01, w, 1.0, 1.0, v)


def test_cylinders_move_as_the_networks_say(circuit):
    v = {"boom": 0.05, "arm": -0.08, "bucket": 0.03}
    sx = SurrogateExcavator(circuit, {j: _constant(s) for j, s in v.items()})
    action = DigAction(8.5, math.radians(-80), 0.5, 150e3, clearance=2.0)   # in free air
    d = sx.dig(action, t_max=0.5)
    att = circuit.component("att")
    q0 = start_pose(att.linkage, 8.5, 2.0, math.radians(-80))
    L0, _ = K.cylinder_lengths(att.linkage.G, q0)
    assert d.max_depth == 0.0 and len(d.trace["t"]) == 50
    # the joints follow qd = v / (dL/dq): the tip where a fine re-integration of
    # that puts it (10 ms Euler steps against 0.1 ms ones), whose lengths have
    # moved by v t
    x, z = d.trace["tip_x"][-1], d.trace["tip_z"][-1]
    assert np.allclose(d.trace["v"], [v["boom"], v["arm"], v["bucket"]])
    # re-integrate independently with a fine step from q0
    qq = q0.copy()
    for _ in range(5000):
        _, dLdq = K.cylinder_lengths(att.linkage.G, qq)
        qq = qq + np.array([v["boom"], v["arm"], v["bucket"]]) / dLdq * 1e-4
    (tx, tz), _ = att.linkage.tip(qq)
    assert math.hypot(x - tx, z - tz) < 0.02                 # Euler at 10 ms vs 0.1 ms
    L1, _ = K.cylinder_lengths(att.linkage.G, qq)
    assert np.allclose(L1 - L0, 0.5 * np.array([0.05, -0.08, 0.03]), atol=1e-4)


def test_surrogate_digs_like_the_full_model(circuit, nets):
    cmp = compare(circuit, nets, ActionSpace().sample(16, seed=0), workers=1)
    ag = cmp.agreement()
    assert ag["n"] >= 8                                      # digs both models dug out
    assert ag["feasibility_agrees"] >= 13
    assert ag["volume_median"] < 0.05 and ag["time_median"] < 0.5
    # the surrogate's choice, dug by the full model, is nearly as good as the full
    # model's own best
    best = cmp.full[cmp.best_full].utility
    assert cmp.full[cmp.best_surrogate].utility >= best - 0.1 * abs(best)


def test_plan_screened_on_the_surrogate_and_confirmed(circuit, nets):
    from hydrasim.surrogate.planning import plan_on_surrogate
    result, screened = plan_on_surrogate(circuit, nets, n=60, seed=0, confirm=3, workers=1)
    assert len(screened) == 60 and len(result.outcomes) == 3 and result.screened == 60
    # the confirmed ones are the surrogate's three best, dug by the full model
    best3 = sorted((s for s in screened if s[2]), key=lambda s: -s[3])[:3]
    assert [o.action for o in result.outcomes] == [s[0] for s in best3]
    assert result.best is not None and result.best.utility > result.naive.utility
    assert "screened on the surrogate" in result.summary()

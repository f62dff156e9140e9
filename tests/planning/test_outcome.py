"""A dig's outcome: the time it leaves the ground, its pump energy against
the circuit's energy audit (an independent route through the residual),
its constraints."""
import math

import numpy as np
import pytest

import hydrasim
from hydrasim.energy import audit
from hydrasim.planning import DigAction, Utility, apply, declared_action, evaluate_dig, measure
from hydrasim.planning.outcome import CLEAR_TIME
from tests.conftest import ROOT


@pytest.fixture(scope="module")
def circuit():
    return hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t_autodig.yaml")


@pytest.fixture(scope="module")
def declared(circuit):
    action = declared_action(circuit)
    c = apply(circuit, action)
    return c, action, hydrasim.simulate(c, t_end=8.0, stop=("autodig.clear", CLEAR_TIME))


def test_dig_ends_when_the_bucket_is_out_of_the_ground(circuit, declared):
    c, action, stopped = declared
    full = hydrasim.simulate(c, t_end=8.0)
    out = np.flatnonzero((full["autodig.phase"] > 0.5) & (full["soil.depth"] < 1e-3))
    t_out = full.t[out[0]]
    o = measure(c, stopped, action)
    dt = full.t[1] - full.t[0]
    assert o.feasible
    assert o.time == pytest.approx(t_out + CLEAR_TIME, abs=2 * dt)
    # the stopped run is the full run cut there
    n = len(stopped.t)
    assert np.allclose(stopped["soil.swept_volume"], full["soil.swept_volume"][:n], atol=1e-6)
    assert o.volume == pytest.approx(full["soil.swept_volume"][n - 1], abs=1e-6)


def test_pump_energy_matches_the_energy_audit(circuit, declared):
    c, action, r = declared
    o = measure(c, r, action)
    account, _ = audit(r)
    delivered = -sum(account.energy[p] for p in ("pump1", "pump2"))
    assert o.energy == pytest.approx(delivered, rel=1e-6)
    assert 0.05e6 < o.energy < 1e6                       # tens to hundreds of kW for seconds


def test_utility_weighs_volume_time_and_energy(circuit, declared):
    c, action, r = declared
    u = Utility(volume_weight=2.0, time_weight=0.3, energy_weight=1e-6)
    o = measure(c, r, action, u)
    assert o.utility == pytest.approx(2.0 * min(o.volume, 1.0) - 0.3 * o.time - 1e-6 * o.energy)


def test_constraints_make_a_dig_infeasible(circuit, declared):
    c, action, r = declared
    o = measure(c, r, action, Utility(max_pressure=10e6))
    assert not o.feasible and o.utility == -math.inf and "MPa while digging" in o.reason
    assert o.kinds == ("pressure",)
    short = evaluate_dig(circuit, action, Utility(t_max=1.0))
    assert not short.feasible and "not out of the ground within 1 s" in short.reason
    assert short.kinds == ("late",)
    far = evaluate_dig(circuit, DigAction(14.0, math.radians(-80), 0.5, 150e3))
    assert not far.feasible and far.reason.startswith("unreachable") and far.kinds == ("unreachable",)

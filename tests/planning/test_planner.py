"""The dig planner: its best candidate beats the circuit's own fixed dig on
the utility, and the same candidates give the same outcomes in this
process, on a local process pool and on a (local) Dask cluster."""
import math

import pytest

import hydrasim
from hydrasim.planning import ActionSpace, DigEvaluator, declared_action, evaluate_dig, plan
from tests.conftest import ROOT


@pytest.fixture(scope="module")
def circuit():
    return hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t_autodig.yaml")


@pytest.fixture(scope="module")
def space(circuit):
    # candidates start as high above the ground as the declared dig does, so
    # that the comparison is about how to dig, not where the bucket waits
    return ActionSpace(clearance=declared_action(circuit).clearance)


@pytest.fixture(scope="module")
def serial(circuit, space):
    return plan(circuit, n=24, space=space, seed=0, workers=1)


def _same(a, b):
    assert [o.action for o in a.outcomes] == [o.action for o in b.outcomes]
    for x, y in zip(a.outcomes + [a.naive], b.outcomes + [b.naive]):
        assert x.feasible == y.feasible and x.reason == y.reason
        if x.feasible:
            assert x.utility == pytest.approx(y.utility, rel=1e-12, abs=1e-12)


def test_planned_dig_beats_the_fixed_dig(circuit, serial):
    assert serial.naive.feasible and serial.best is not None
    assert serial.best.utility > serial.naive.utility
    # the choice is reproducible: the best action simulated again scores the same
    again = evaluate_dig(circuit, serial.best.action)
    assert again.utility == pytest.approx(serial.best.utility, rel=1e-12)
    assert serial.n_feasible >= 12                 # the box lies mostly within reach
    text = serial.summary()
    assert f"utility {serial.best.utility:.3f}" in text
    assert f"utility {serial.naive.utility:.3f}" in text


def test_process_pool_gives_the_same_outcomes(circuit, space, serial):
    _same(serial, plan(circuit, n=24, space=space, seed=0, workers=2))


def test_dask_cluster_gives_the_same_outcomes(circuit, space, serial):
    distributed = pytest.importorskip("distributed", reason="Dask's distributed is not "
                                      "installed (pip install 'hydrasim[cluster]')")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        got = plan(circuit, n=24, space=space, seed=0, scheduler=cluster.scheduler_address)
        assert got.backend == "dask (2 workers)"
        _same(serial, got)
        with DigEvaluator(circuit, scheduler=client) as ev:     # a Client works too
            first = serial.outcomes[0]
            assert ev.evaluate([first.action])[0].reason == first.reason
            assert ev.evaluate([serial.best.action])[0].utility == \
                pytest.approx(serial.best.utility, rel=1e-12)


def test_unreachable_scheduler_is_explained(circuit):
    pytest.importorskip("distributed", reason="Dask's distributed is not installed")
    with pytest.raises(hydrasim.HydrasimError, match="cannot reach the Dask scheduler"):
        DigEvaluator(circuit, scheduler="tcp://127.0.0.1:9", scheduler_timeout=1.0)


def test_bad_action_ranges_are_explained():
    with pytest.raises(hydrasim.HydrasimError, match="low <= high"):
        ActionSpace(depth=(1.0, 0.5))
    with pytest.raises(hydrasim.HydrasimError, match="below the surface"):
        ActionSpace(depth=(0.0, 0.5))
    space = ActionSpace(force_ref=(150e3, 150e3))              # held fixed
    assert {a.force_ref for a in space.sample(5)} == {150e3}
    assert all(math.radians(-100) <= a.bucket_angle <= math.radians(-55)
               for a in space.sample(5))

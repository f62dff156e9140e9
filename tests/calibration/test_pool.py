"""The replay pool (hydrasim/calibration/pool.py): a run in a worker process
is the run in this process, a job asked for again is handed back, a failed
run comes back as its message, a fit
through a shared pool is the fit without one, and starts side by side are
the starts one after another."""
import numpy as np
import pytest

import hydrasim
from hydrasim import HydrasimError
from hydrasim.calibration import Replay, calibrate, fit_params
from hydrasim.calibration.fit import ReplaySet
from hydrasim.calibration.pool import SimPool
from hydrasim.calibration.replay import ParamRef
from hydrasim.fielddata import read_log
from tests.calibration.synthetic import CIRCUIT, make_log

TRUTH = {"cyl.coulomb_friction": 800.0, "cyl.viscous_friction": 6000.0}


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    d = tmp_path_factory.mktemp("pool_logs")
    return [read_log(make_log(d / f"lift_{k}.csv", TRUTH, noise=0.01, seed=k)) for k in (1, 2)]


@pytest.mark.parametrize("workers", [1, 2])
def test_a_pooled_run_is_the_local_run(logs, workers):
    """The same channels to the last bit, for each log, at two parameter
    vectors sent at once (the worker's replay is reused for the second)."""
    c = hydrasim.load_circuit(CIRCUIT)
    refs = [ParamRef.parse(k, c) for k in TRUTH]
    xs = [[500.0, 3000.0], [900.0, 7000.0]]
    with SimPool(c, logs, workers=workers) as pool:
        rs = ReplaySet(c, logs, [[r] for r in refs], rtol=1e-6, pool=pool)
        got = rs.runs_many(xs)
        assert sum(rp.runs for rp in rs.replays) == 4
        again = rs.runs_many(xs[:1])                 # remembered: not run again
        assert sum(rp.runs for rp in rs.replays) == 4
    for x, runs, in zip(xs, got):
        for lg, (rp, sim) in zip(logs, runs):
            assert rp.log is lg
            local = Replay(c, lg, refs, rtol=1e-6).run(x)
            assert set(sim) == set(local)
            for col in local:
                assert np.array_equal(sim[col], local[col]), (lg.name, col)
    for (_, a), (_, b) in zip(got[0], again[0]):
        assert all(np.array_equal(a[k], b[k]) for k in a)


@pytest.mark.parametrize("workers", [1, 2])
def test_a_job_asked_for_again_is_not_run_again(logs, workers):
    """Two replay sets (as a diagnosis's probe and a fit's scan) asking for the
    same log, parameters, values and tolerance get the same run, counted in
    ``repeats``; another value, another tolerance or another log is run.
    The answer handed back is the run's own (equal to a local run)."""
    c = hydrasim.load_circuit(CIRCUIT)
    refs = [ParamRef.parse(k, c) for k in TRUTH]
    x = [700.0, 5000.0]
    with SimPool(c, logs, workers=workers) as pool:
        first = pool.submit(logs[0], refs, None, x, 1e-6)
        again = pool.submit(logs[0], refs, None, [np.float64(v) for v in x], 1e-6)
        assert pool.repeats == 1 and pool.runs == 1
        others = [pool.submit(logs[0], refs, None, [700.0, 5000.0000001], 1e-6),
                  pool.submit(logs[0], refs, None, x, 1e-5),
                  pool.submit(logs[1], refs, None, x, 1e-6)]
        assert pool.repeats == 1 and pool.runs == 4
        assert all(f.result()[0] == "ok" for f in others)
        rs = ReplaySet(c, logs[:1], [[r] for r in refs], rtol=1e-6, pool=pool)
        (rp, sim), = rs.runs(x)
        assert pool.repeats == 2 and rp.runs == 1      # counted as the set's run
        status, out = first.result()
        assert all(np.array_equal(out[k], again.result()[1][k])
                   for k in out)
    local = Replay(c, logs[0], refs, rtol=1e-6).run(x)
    assert status == "ok"
    for col in local:
        assert np.array_equal(out[col], local[col]) and np.array_equal(sim[col], local[col])


def test_a_failed_run_comes_back_as_its_message(logs):
    """A value the model refuses: the residual is None with the reason
    (the optimiser steps back), the runs raise it."""
    c = hydrasim.load_circuit(CIRCUIT)
    refs = [ParamRef.parse("fluid.bulk_modulus", c)]
    with SimPool(c, logs, workers=2) as pool:
        rs = ReplaySet(c, logs, [refs], rtol=1e-6, pool=pool)
        ok, bad = rs.residual_many([[1.5e9], [-1e9]])
        assert ok is not None and bad is None
        assert "fluid.bulk_modulus: must be greater than zero" in rs.last_error
        with pytest.raises(HydrasimError, match="bulk_modulus"):
            rs.runs([-1e9])
        other = read_log(logs[0].path)              # the same file, not the pool's log
        with pytest.raises(ValueError, match="not one of this pool's logs"):
            ReplaySet(c, [other], [refs], pool=pool).residual([1.5e9])
        with pytest.raises(ValueError, match="another circuit"):
            ReplaySet(hydrasim.load_circuit(CIRCUIT), logs, [refs], pool=pool)


def test_a_fit_in_a_shared_pool_is_the_fit_in_its_own(logs):
    """calibrate with a pool given (as diagnose runs its fits) and with one
    of its own (workers=2) and in this process (workers=1) ends at the same
    values: the runs are the same, only where they run differs."""
    c = hydrasim.load_circuit(CIRCUIT)
    params = fit_params(c, {k: None for k in TRUTH})
    with SimPool(c, logs, workers=2) as pool:
        shared = calibrate(c, logs, params, pool=pool, rtol=1e-6)
    own = calibrate(c, logs, params, workers=2, rtol=1e-6)
    serial = calibrate(c, logs, params, workers=1, rtol=1e-6)
    assert np.array_equal(shared.values, own.values)
    assert np.array_equal(shared.values, serial.values)
    assert shared.runs == serial.runs
    assert shared.cost < 0.5 * shared.cost_start


def test_starts_side_by_side_are_the_starts_one_after_another(logs):
    """Multistart on two cores runs the starts in threads sharing the pool:
    every start ends where it ends alone (same values, same costs)."""
    c = hydrasim.load_circuit(CIRCUIT)
    params = fit_params(c, {k: None for k in TRUTH})
    side = calibrate(c, logs, params, starts=3, workers=2, rtol=1e-6)
    one = calibrate(c, logs, params, starts=3, workers=1, rtol=1e-6)
    assert len(side.starts) == 3
    for (xa, ca), (xb, cb) in zip(side.starts, one.starts):
        assert np.array_equal(xa, xb) and ca == cb
    assert np.array_equal(side.values, one.values)


def test_a_failed_thread_cancels_the_jobs_not_started(logs):
    """One of the side-by-side fits fails: its error reaches the caller, and
    the pool has dropped the others' jobs not yet started (they end at their
    next wait instead of running on; Ctrl-C takes the same way)."""
    c = hydrasim.load_circuit(CIRCUIT)
    refs = [ParamRef.parse("fluid.bulk_modulus", c)]
    pool = SimPool(c, logs, workers=2)
    finished = []
    try:
        def fit(i):
            if i == 0:
                raise ValueError("a broken fit")
            rs = ReplaySet(c, logs, [refs], rtol=1e-6, pool=pool)
            out = rs.residual_many([[1.5e9 * (1 + k / 100)] for k in range(20)])
            finished.append(i)
            return out
        with pytest.raises(ValueError, match="a broken fit"):
            pool.threads(fit, [1, 0])          # the failure of the second, not after the first
        assert finished == []                  # its 40 runs were dropped, not run out
        with pytest.raises(RuntimeError, match="after shutdown"):
            pool.submit(logs[0], refs, None, [1.5e9], 1e-6)
    finally:
        pool.shutdown()


@pytest.mark.parametrize("workers", [1, 2])
def test_jobs_that_differ_in_a_sensor_alone_share_one_run(logs, workers):
    """A sensor's lag, offset or gain acts on the reading only: jobs that
    differ there alone are one simulation, each read through its own sensor
    as a local replay reads it."""
    c = hydrasim.load_circuit(CIRCUIT)
    keys = ["cyl.coulomb_friction", "channel:cyl.p_cap.lag", "channel:cyl.p_rod.offset"]
    refs = [ParamRef.parse(k, c) for k in keys]
    xs = [[700.0, 0.0, 0.0], [700.0, 0.03, 0.0], [700.0, 0.01, 2e5]]
    with SimPool(c, logs, workers=workers) as pool:
        got = [pool.submit(logs[0], refs, None, x, 1e-6).result() for x in xs]
        assert pool.runs == 1
        assert pool.submit(logs[0], refs, None, [900.0, 0.0, 0.0], 1e-6).result()[0] == "ok"
        assert pool.runs == 2
    for x, (status, sim) in zip(xs, got):
        assert status == "ok"
        local = Replay(c, logs[0], refs, rtol=1e-6).run(x)
        assert set(sim) == set(local)
        assert all(np.array_equal(sim[k], local[k]) for k in local), x

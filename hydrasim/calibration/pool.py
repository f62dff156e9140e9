"""Replays of field logs run in worker processes, one log per job.

Calibration and ``diagnose`` spend their time in simulations of one circuit
replaying a few logs with many parameter values. A :class:`SimPool` holds
that circuit and those logs in every worker (sent once, when the pool
starts); a job names a log, the parameters set (:class:`ParamRef` s, tied
ones repeated), their values, the compared channels and the IDA tolerance,
and returns the simulated channels on the log's time base. Each worker keeps
the :class:`Replay` it built for a log (the circuit driven by the log,
assembled once) for the next jobs on that log, whatever their parameters.

One log per job, not one parameter vector per job: a fit's residual needs
every log, its Jacobian every log at every column, and several fits run at
once in ``diagnose``; jobs this small keep every core busy until the last
fit ends (three fits on two cores, one process each, left one core idle for
a third of each round).

With ``workers=1`` the jobs run in this process, one after another (the
same code, the same results).

A job asked for again (the same log, parameters, values to the bit,
channels and tolerance) is not run again: the pool keeps the futures of its
last :data:`REMEMBER` jobs and hands back the same one, finished or not. A
run depends on its job alone (a worker's replay remembers nothing between
jobs), so the answer is the one a new run would give. In ``diagnose`` a
one-parameter candidate's scan starts at its probe, and the report's final
runs are the last fit's.
"""
from __future__ import annotations

import os
import threading
from collections import OrderedDict
from concurrent.futures import (FIRST_EXCEPTION, Future, ProcessPoolExecutor,
                                ThreadPoolExecutor, wait)

from hydrasim.calibration.replay import ParamRef, Replay, declared_sensors, read_sensors
from hydrasim.circuit import Circuit
from hydrasim.compare import channel_map
from hydrasim.errors import HydrasimError
from hydrasim.fielddata import Log

#: Replays a worker keeps, one per log and set of compared channels (a replay
#: is a copy of the circuit and its assembled model, about 30 ms to build
#: against 60-180 ms a run on the 20 t excavator): every job on that log takes
#: it, set back to as built for the job's parameters (:meth:`Replay.retarget`).
#: Kept per parameter set instead (48 of them), the free-air benchmark's
#: diagnosis built 522 replays for its 1,979 jobs (each probe names other
#: parameters), 8 % of the workers' time; now 16
KEEP = 16

#: finished (or running) jobs a pool remembers, to hand back when the same job
#: is asked for again (a result is some 180 kB: 14 channels of a 15 s log; 2048
#: of them about 370 MB). The free-air benchmark's diagnosis asks for a job
#: again up to 1,134 new jobs after it first ran (measured): its last batch
#: refits the bucket's cushions, fitted in round 1, and as the effect accepted
#: in between is a reading's gain (not simulated), their runs are round 1's.
#: Every such repeat is found, so the count of simulations does not depend on
#: how the fit threads interleave (the same on every run: 1,162 with today's
#: library; with 1024 remembered it moved between 1,150 and 1,176, before the
#: relief hysteresis joined the library, as the threads' order decided which
#: old jobs were still remembered). Peak memory of the diagnosing process:
#: 1.05 GB
REMEMBER = 2048


class _Runner:
    """Builds, keeps and runs the Replays of one process."""

    def __init__(self, circuit: Circuit, logs: list[Log], solver: str | None):
        self.circuit, self.logs, self.solver = circuit, logs, solver
        self.replays: OrderedDict = OrderedDict()
        self.lock = threading.Lock()

    def run(self, job):
        """("ok", {column: simulated, before its sensor}) or ("error",
        message) of one job (its parameters the circuit's, no sensor's)."""
        log_id, refs, channels, values, rtol = job
        key = (log_id, channels)
        with self.lock:
            try:
                rp = self.replays.get(key)
                if rp is None:
                    rp = Replay(self.circuit, self.logs[log_id], list(refs),
                                list(channels) if channels else None, self.solver, rtol)
                    self.replays[key] = rp
                    while len(self.replays) > KEEP:
                        self.replays.popitem(last=False)
                else:
                    rp.retarget(list(refs))        # as a new build would be
                self.replays.move_to_end(key)
                rp.rtol = rtol
                out = rp.simulate(list(values), keep=False)
                rp.last_result = None         # every trace of the run: not kept
                return "ok", out
            except HydrasimError as exc:
                return "error", str(exc)


_RUNNER: _Runner | None = None          # the runner of a worker process


def _read(job: Future, t, sensor: dict[str, dict]) -> Future:
    """A future of ``job``'s channels read through ``sensor`` (:func:`read_sensors`)."""
    out = Future()

    def done(f: Future):
        try:
            if f.cancelled():
                out.cancel()
                return
            status, sim = f.result()
            out.set_result((status, read_sensors(t, sim, sensor) if status == "ok" else sim))
        except BaseException as exc:        # a broken pool, or the reading: not swallowed
            if not out.done():
                out.set_exception(exc)
    job.add_done_callback(done)
    return out


def _init_worker(circuit, logs, solver):
    global _RUNNER
    _RUNNER = _Runner(circuit, logs, solver)


def _run_job(job):
    return _RUNNER.run(job)


class SimPool:
    """Worker processes replaying ``logs`` of ``circuit`` (``workers``:
    default one per core; 1 runs the jobs in this process). Use as a context
    manager, or call :meth:`shutdown`."""

    def __init__(self, circuit: Circuit, logs: list[Log], solver: str | None = None,
                 workers: int | None = None):
        self.circuit = circuit
        self.logs = list(logs)
        self.solver = solver
        self.workers = workers or os.cpu_count() or 1
        self._jobs: OrderedDict = OrderedDict()     # job -> its future (REMEMBER)
        self._jobs_lock = threading.Lock()
        self.runs = 0                               # jobs run (simulations)
        self._t = [lg.t - lg.t[0] for lg in self.logs]      # a replay's time base
        self._declared = declared_sensors(channel_map(circuit)[1])
        self.repeats = 0                            # jobs handed back, not run again
        if self.workers > 1:
            self._ex = ProcessPoolExecutor(self.workers, initializer=_init_worker,
                                           initargs=(circuit, self.logs, solver))
            self._local = None
        else:
            self._ex, self._local = None, _Runner(circuit, self.logs, solver)

    @property
    def parallel(self) -> bool:
        return self._ex is not None

    def index(self, log: Log) -> int:
        """The pool's number of ``log`` (the same object the pool was given)."""
        for i, lg in enumerate(self.logs):
            if lg is log:
                return i
        raise ValueError(f"log {log.name!r} is not one of this pool's logs")

    def submit(self, log: Log, refs: list[ParamRef], channels: list[str] | None,
               values, rtol: float | None) -> Future:
        """One replay of ``log`` with ``refs`` set to ``values`` (one value per
        ref); the future's result is ("ok", channels) or ("error", message).
        A sensor's lag, offset or gain (``channel:`` refs) acts on the
        simulated reading only: the job that runs sets the circuit's
        parameters alone, and its channels are read through the sensors here
        (:func:`read_sensors`), so jobs that differ only there share one run
        (a declared sensor lag's refit probes ten lags a log and round)."""
        k = self.index(log)
        sensed = [(r, float(v)) for r, v in zip(refs, values) if r.on_reading]
        plant = [(r, float(v)) for r, v in zip(refs, values) if not r.on_reading]
        job = (k, tuple(r for r, _ in plant), tuple(channels) if channels else None,
               tuple(v for _, v in plant), rtol)
        return _read(self._job(job), self._t[k], self._sensors(sensed))

    def _sensors(self, sensed) -> dict[str, dict]:
        """Each compared column's sensor: its declared lag, then ``sensed``."""
        out = {col: dict(sn) for col, sn in self._declared.items()}
        for r, v in sensed:
            out[r.owner.partition(":")[2]][r.name] = v
        return out

    def _job(self, job) -> Future:
        """The future of one job of the workers, the remembered one if asked
        before (looked up and sent under one lock: two fits' threads asking
        for the same job at once get one run)."""
        with self._jobs_lock:
            f = self._jobs.get(job)
            if f is not None and not f.cancelled():
                self._jobs.move_to_end(job)
                self.repeats += 1
                return f
            f = self._ex.submit(_run_job, job) if self._ex is not None else Future()
            self.runs += 1
            self._jobs[job] = f
            while len(self._jobs) > REMEMBER:
                self._jobs.popitem(last=False)
        if self._ex is None:            # this process: run now (other askers wait on f)
            try:
                f.set_result(self._local.run(job))
            except BaseException as exc:
                f.set_exception(exc)
                raise
        return f

    def threads(self, fn, items: list) -> list:
        """``[fn(item) for item in items]``, side by side in threads whose runs
        share this pool. If one fails or the wait is interrupted (Ctrl-C),
        the jobs not started are cancelled first, so the other threads end at
        their next wait instead of running their fits to the end."""
        ex = ThreadPoolExecutor(len(items))
        try:
            futs = [ex.submit(fn, item) for item in items]
            wait(futs, return_when=FIRST_EXCEPTION)     # the first failure, not in order
            for f in futs:
                if f.done() and f.exception() is not None:
                    raise f.exception()
            return [f.result() for f in futs]
        except BaseException:
            self.cancel()
            raise
        finally:
            ex.shutdown()

    def cancel(self) -> None:
        """Drop the jobs not started; the pool takes no new ones (and hands
        back none it remembers)."""
        if self._ex is not None:
            self._ex.shutdown(wait=False, cancel_futures=True)
        with self._jobs_lock:
            self._jobs.clear()

    def shutdown(self) -> None:
        if self._ex is not None:
            self._ex.shutdown()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.shutdown()

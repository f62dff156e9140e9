"""Many candidate digs at once: in this process, on a pool of local
processes (all cores by default), or on a Dask cluster.

Each worker loads the circuit once and compiles (or loads from numba's
cache) the kernels once; candidates then go to the workers in batches, so
that a task costs one dig's simulation and not a process start or a
circuit transfer. A :class:`DigEvaluator` keeps its workers between calls
(a planner that runs plan after plan pays the start once).

Dask: ``scheduler`` is the address of a running scheduler
(``tcp://host:8786``) or a ``distributed.Client``; the circuit is scattered
to every worker once and each task evaluates a batch of actions.
"""
from __future__ import annotations

import os
import time
from concurrent.futures import ProcessPoolExecutor

from hydrasim.circuit import Circuit
from hydrasim.errors import HydrasimError
from hydrasim.planning.action import DigAction, DigSite
from hydrasim.planning.outcome import DigOutcome, Utility, evaluate_dig

#: the circuit of a pool worker process (set by the pool's initializer)
_WORKER: tuple | None = None


def _warm(circuit: Circuit) -> None:
    """Compile or load the kernels and the solver: one short run."""
    from hydrasim.solve import simulate
    simulate(circuit, t_end=0.01)


def _init_worker(circuit: Circuit, utility: Utility, site: DigSite) -> None:
    global _WORKER
    _WORKER = (circuit, utility, site)
    _warm(circuit)


def _meet_every_worker(pool: ProcessPoolExecutor, n: int, rounds: int = 50) -> None:
    """Return once every worker has started (and run its initializer)."""
    seen: set[int] = set()
    for _ in range(rounds):
        seen.update(pool.map(_pid_task, range(n)))
        if len(seen) >= n:
            return


def _pid_task(_) -> int:
    time.sleep(0.02)            # long enough for the other workers to take a task too
    return os.getpid()


def _evaluate_batch(actions: list[DigAction]) -> list[DigOutcome]:
    """A pool task: the circuit is the worker's own (set by its initializer)."""
    circuit, utility, site = _WORKER
    return _evaluate_batch_on(circuit, actions, utility, site)


def _evaluate_batch_on(circuit: Circuit, actions: list[DigAction], utility: Utility,
                       site: DigSite) -> list[DigOutcome]:
    """Outcomes of a batch; also the Dask task (the circuit comes scattered,
    the kernels from the worker's numba cache)."""
    return [evaluate_dig(circuit, a, utility, site) for a in actions]


def _batches(actions: list, n_workers: int, per_worker: int = 4) -> list[list]:
    """Contiguous batches, ``per_worker`` per worker (load balance against
    the cost of a task)."""
    n = max(1, min(len(actions), n_workers * per_worker))
    size = -(-len(actions) // n)
    return [actions[i:i + size] for i in range(0, len(actions), size)]


class DigEvaluator:
    """Evaluates candidate digs of one circuit; ``workers`` local processes
    (default: all cores; 1 = in this process) or a Dask ``scheduler``.
    Use as a context manager, or call :meth:`close`."""

    def __init__(self, circuit: Circuit, utility: Utility = Utility(),
                 site: DigSite = DigSite(), workers: int | None = None, scheduler=None,
                 scheduler_timeout: float = 10.0):
        site.check(circuit)
        self.circuit, self.utility, self.site = circuit, utility, site
        self.startup = 0.0            # s to start and warm the workers
        self._pool = self._client = self._own_client = self._remote = None
        t0 = time.perf_counter()
        if scheduler is not None:
            self._client, self._own_client = _dask_client(scheduler, scheduler_timeout)
            self.workers = max(1, len(self._client.scheduler_info()["workers"]))
            self._remote = self._client.scatter(circuit, broadcast=True)
            self._client.run(_warm, circuit)
            self.backend = f"dask ({self.workers} workers)"
        else:
            self.workers = workers or os.cpu_count() or 1
            if self.workers > 1:
                self._pool = ProcessPoolExecutor(self.workers, initializer=_init_worker,
                                                 initargs=(circuit, utility, site))
                _meet_every_worker(self._pool, self.workers)
                self.backend = f"process pool ({self.workers} workers)"
            else:
                _warm(circuit)
                self.backend = "this process"
        self.startup = time.perf_counter() - t0

    def evaluate(self, actions: list[DigAction]) -> list[DigOutcome]:
        """Outcomes in the order of ``actions``."""
        actions = list(actions)
        if not actions:
            return []
        if self._client is not None:
            batches = _batches(actions, self.workers)
            futures = self._client.map(_evaluate_batch_on, [self._remote] * len(batches),
                                       batches, utility=self.utility, site=self.site,
                                       pure=False)
            return [o for part in self._client.gather(futures) for o in part]
        if self._pool is not None:
            batches = _batches(actions, self.workers)
            return [o for part in self._pool.map(_evaluate_batch, batches) for o in part]
        return _evaluate_batch_on(self.circuit, actions, self.utility, self.site)

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None
        if self._client is not None and self._own_client:
            self._client.close()
        self._client = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _dask_client(scheduler, timeout: float):
    """(client, whether we opened it) for an address or a Client."""
    try:
        from distributed import Client
    except ImportError:
        raise HydrasimError("--scheduler needs Dask's distributed scheduler: "
                            "pip install 'hydrasim[cluster]' (or dask[distributed])") from None
    if isinstance(scheduler, Client):
        return scheduler, False
    try:
        return Client(str(scheduler), timeout=f"{timeout}s"), True
    except (OSError, TimeoutError) as exc:
        raise HydrasimError(f"cannot reach the Dask scheduler at {scheduler}: {exc}; start "
                            "one with 'dask scheduler' (and workers with 'dask worker "
                            "ADDRESS'), or leave --scheduler out to use the local cores"
                            ) from None

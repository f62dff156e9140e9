"""Dig planner: sample candidate digs over a box of action parameters,
simulate each with the forward model, keep the one of highest utility.

Candidates are a Latin hypercube over the ranges of ``start_x``,
``bucket_angle``, ``depth`` and ``force_ref`` (a range whose ends are equal
holds that parameter fixed), so that 100 candidates cover the box evenly
whatever its shape; the seed makes a plan repeatable. The plan also
scores the circuit's own declared dig (the naive, fixed dig) so that the
gain of planning is measured, not assumed.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

from scipy.stats import qmc

from hydrasim.circuit import Circuit
from hydrasim.errors import HydrasimError
from hydrasim.planning.action import DigAction, DigSite, Unreachable, apply, declared_action
from hydrasim.planning.batch import DigEvaluator
from hydrasim.planning.outcome import REJECTIONS, DigOutcome, Utility

#: action parameters a plan samples, with their SI units
PARAMETERS = {"start_x": "m", "bucket_angle": "rad", "depth": "m", "force_ref": "N"}


@dataclass
class ActionSpace:
    """Ranges [lo, hi] (SI) of the sampled action parameters; ``clearance``
    and ``settings`` are the same for every candidate."""
    start_x: tuple[float, float] = (7.0, 9.5)
    bucket_angle: tuple[float, float] = (math.radians(-100.0), math.radians(-55.0))
    depth: tuple[float, float] = (0.4, 1.4)
    force_ref: tuple[float, float] = (100e3, 250e3)
    clearance: float = 0.3
    settings: tuple[tuple[str, float], ...] = ()

    def __post_init__(self):
        for name in PARAMETERS:
            lo, hi = getattr(self, name)
            if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
                raise HydrasimError(f"dig planning: the range of {name} must be two finite "
                                    f"values, low <= high (got {lo:g}..{hi:g})")
        if self.depth[0] <= 0:
            raise HydrasimError("dig planning: depth must be above 0 m (below the surface)")
        if self.force_ref[0] <= 0:
            raise HydrasimError("dig planning: force_ref must be above 0 N")

    def sample(self, n: int, seed: int = 0) -> list[DigAction]:
        """``n`` candidates, a Latin hypercube over the ranges."""
        if n < 1:
            raise HydrasimError("dig planning: at least one candidate is needed")
        u = qmc.LatinHypercube(d=len(PARAMETERS), seed=seed).random(n)
        cols = {}
        for k, name in enumerate(PARAMETERS):
            lo, hi = getattr(self, name)
            cols[name] = lo + u[:, k] * (hi - lo)
        return [DigAction(**{name: float(cols[name][i]) for name in PARAMETERS},
                          clearance=self.clearance, settings=self.settings)
                for i in range(n)]


@dataclass
class Plan:
    """A finished plan: every candidate's outcome, the best, the naive dig's
    outcome, and the time it took."""
    outcomes: list[DigOutcome]
    naive: DigOutcome
    wall: float                  # s, evaluating the candidates and the naive dig
    startup: float               # s, starting the workers
    backend: str
    seed: int
    screened: int = 0            # candidates screened on a surrogate before these
    best: DigOutcome | None = field(init=False)

    def __post_init__(self):
        feasible = [o for o in self.outcomes if o.feasible]
        self.best = max(feasible, key=lambda o: o.utility) if feasible else None

    @property
    def n_feasible(self) -> int:
        return sum(o.feasible for o in self.outcomes)

    def summary(self) -> str:
        n = len(self.outcomes) + 1
        if self.screened:
            head = (f"{self.screened} candidate digs screened on the surrogate, the best "
                    f"{n - 1} and the declared one dug on {self.backend}: {self.wall:.2f} s")
        else:
            head = (f"{n - 1} candidate digs and the declared one on {self.backend}: "
                    f"{self.wall:.2f} s ({self.wall / n * 1e3:.0f} ms per dig)")
        lines = [f"{head}, workers started in {self.startup:.2f} s; {self.n_feasible} feasible"]
        for label, o in (("best", self.best), ("naive (declared)", self.naive)):
            if o is None:
                lines.append(f"{label}: none feasible")
                continue
            a = o.action
            text = (f"{label}: start_x {a.start_x:.2f} m, bucket {math.degrees(a.bucket_angle):.1f}"
                    f" deg, depth {a.depth:.2f} m, force_ref {a.force_ref / 1e3:.0f} kN")
            if o.feasible:
                text += (f" -> utility {o.utility:.3f}: {o.volume:.2f} m^3 in {o.time:.2f} s, "
                         f"{o.energy / 1e6:.2f} MJ, peak {o.peak_pressure / 1e6:.1f} MPa")
            else:
                text += f" -> infeasible: {o.reason}"
            lines.append(text)
        counts: dict[str, int] = {}
        for o in self.outcomes:
            for kind in o.kinds:
                counts[kind] = counts.get(kind, 0) + 1
        for kind, n in sorted(counts.items(), key=lambda kv: -kv[1]):
            lines.append(f"  rejected {n}: {REJECTIONS[kind]}")
        return "\n".join(lines)


def plan(circuit: Circuit, n: int = 100, space: ActionSpace | None = None,
         utility: Utility = Utility(), site: DigSite = DigSite(), seed: int = 0,
         workers: int | None = None, scheduler=None,
         evaluator: DigEvaluator | None = None) -> Plan:
    """Sample ``n`` candidate digs, evaluate them (local processes, a Dask
    ``scheduler``, or a running ``evaluator``), and score the declared dig
    as the naive one."""
    space = space or ActionSpace()
    actions = space.sample(n, seed)
    naive = declared_action(circuit, site)
    try:                              # bad settings fail here, not in every worker
        apply(circuit, actions[0], site)
    except Unreachable:
        pass
    own = evaluator is None
    ev = evaluator or DigEvaluator(circuit, utility, site, workers, scheduler)
    try:
        t0 = time.perf_counter()
        outcomes = ev.evaluate(actions + [naive])
        wall = time.perf_counter() - t0
    finally:
        if own:
            ev.close()
    return Plan(outcomes[:-1], outcomes[-1], wall, ev.startup, ev.backend, seed)


def tip_paths(circuit: Circuit, actions: list[DigAction], utility: Utility = Utility(),
              site: DigSite = DigSite()) -> list[DigOutcome]:
    """The outcomes of a few actions with their tip paths kept (for plots)."""
    from hydrasim.planning.outcome import evaluate_dig
    return [evaluate_dig(circuit, a, utility, site, keep_trace=True) for a in actions]


def outcome_table(outcomes: list[DigOutcome]) -> tuple[list[str], list[list]]:
    """(header, rows) of the outcomes, for a CSV."""
    rows = [o.row() for o in outcomes]
    header = list(rows[0]) if rows else []
    return header, [[r.get(h, "") for h in header] for r in rows]

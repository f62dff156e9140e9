"""Dig planning on the surrogate forward model, and what it costs in
planning quality against the full DAE model on the same candidates.

- :func:`train_from_model`: the actuator networks trained on digs of the
  full model (their loads the quasi-static ones the surrogate can give);
- :func:`surrogate_outcomes`: the candidates dug by the surrogate, scored by
  the planner's utility; energy there is the cylinders' mechanical work
  (the surrogate has no pumps), so compare with ``energy_weight`` 0 or read
  the two energies as different measures; the pressure limit cannot be
  checked (no pressures);
- :func:`compare`: both models on the same candidates: agreement of swept
  volume and time, each model's best, the full model's utility of the
  surrogate's choice (the planning-quality cost), and the time per dig.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from hydrasim.circuit import Circuit
from hydrasim.planning import DigAction, DigEvaluator, DigSite, Utility, apply
from hydrasim.planning.action import Unreachable
from hydrasim.planning.outcome import CLEAR_TIME, STUCK_DEPTH, DigOutcome
from hydrasim.surrogate.data import JOINTS, model_sequence
from hydrasim.surrogate.forward import SurrogateDig, SurrogateExcavator
from hydrasim.surrogate.net import ActuatorNet, fit


def train_from_model(circuit: Circuit, actions: list[DigAction], site: DigSite = DigSite(),
                     t_max: float = 8.0, **fit_options) -> dict[str, ActuatorNet]:
    """Simulate each action with the full model (until out of the ground)
    and train one network per joint on the runs, with static loads."""
    import hydrasim
    runs = []
    for a in actions:
        try:
            c = apply(circuit, a, site)
        except Unreachable:
            continue
        try:
            runs.append(hydrasim.simulate(c, t_end=t_max,
                                          stop=(f"{site.controller}.clear", CLEAR_TIME)))
        except hydrasim.HydrasimError:
            continue
    return {j: fit([model_sequence(r, j, site.linkage, "static", site.soil) for r in runs],
                   **fit_options) for j in JOINTS}


def score(dig: SurrogateDig, capacity: float, utility: Utility) -> tuple[bool, float, str]:
    """(feasible, utility, reason) of a surrogate dig under the planner's
    constraints that the surrogate can check."""
    if not dig.feasible:
        return False, -math.inf, dig.reason
    if dig.max_depth < STUCK_DEPTH:
        return False, -math.inf, "never entered the ground"
    if dig.stuck > utility.max_stuck:
        return False, -math.inf, f"stuck in the soil for {dig.stuck:.2f} s"
    return True, utility.score(dig.volume, capacity, dig.time, dig.work), ""


@dataclass
class Comparison:
    actions: list[DigAction]
    full: list[DigOutcome]
    surrogate: list[tuple[SurrogateDig, bool, float, str]]   # dig, feasible, utility, reason
    full_wall: float                 # s, all candidates, full model (its evaluator's backend)
    surrogate_wall: float            # s, all candidates, surrogate (one process)
    backend: str
    best_full: int | None
    best_surrogate: int | None

    @property
    def per_dig(self) -> tuple[float, float]:
        """Median time per simulated dig [s]: full model (in its worker),
        surrogate."""
        full = [o.wall for o in self.full if "unreachable" not in o.kinds]
        sur = [d.wall for d, *_ in self.surrogate if d.trace]
        return float(np.median(full)), float(np.median(sur))

    def agreement(self) -> dict:
        """Median and 90th percentile |difference| of volume [m^3] and time [s],
        and of the cylinders' work (relative), over the candidates both models
        dug out."""
        both = [(o, d) for o, (d, ok, _, _) in zip(self.full, self.surrogate)
                if o.feasible and ok]
        dv = np.array([abs(o.volume - d.volume) for o, d in both])
        dt = np.array([abs(o.time - d.time) for o, d in both])
        dw = np.array([abs(d.work / o.work - 1.0) for o, d in both if o.work > 0])
        feas = sum(1 for o, (_, ok, _, _) in zip(self.full, self.surrogate)
                   if o.feasible == ok)
        return {"n": len(both), "volume_median": float(np.median(dv)),
                "volume_p90": float(np.percentile(dv, 90)), "time_median": float(np.median(dt)),
                "time_p90": float(np.percentile(dt, 90)), "feasibility_agrees": feas,
                "work_median": float(np.median(dw)), "work_p90": float(np.percentile(dw, 90))}


def compare(circuit: Circuit, nets: dict[str, ActuatorNet], actions: list[DigAction],
            utility: Utility = Utility(energy_weight=0.0), site: DigSite = DigSite(),
            workers: int | None = None, evaluator: DigEvaluator | None = None) -> Comparison:
    """Both models on the same candidates (see the module docstring)."""
    own = evaluator is None
    ev = evaluator or DigEvaluator(circuit, utility, site, workers)
    try:
        t0 = time.perf_counter()
        full = ev.evaluate(actions)
        full_wall = time.perf_counter() - t0
        backend = ev.backend
    finally:
        if own:
            ev.close()
    sx = SurrogateExcavator(circuit, nets, site)
    capacity = circuit.component(site.soil)["capacity"]
    sx.dig(actions[0], utility.t_max)                  # compile outside the timing
    t0 = time.perf_counter()
    sur = []
    for a in actions:
        d = sx.dig(a, utility.t_max)
        sur.append((d, *score(d, capacity, utility)))
    sur_wall = time.perf_counter() - t0
    ok_full = [k for k, o in enumerate(full) if o.feasible]
    ok_sur = [k for k, s in enumerate(sur) if s[1]]
    return Comparison(actions, full, sur, full_wall, sur_wall, backend,
                      max(ok_full, key=lambda k: full[k].utility) if ok_full else None,
                      max(ok_sur, key=lambda k: sur[k][2]) if ok_sur else None)


def plan_on_surrogate(circuit: Circuit, nets: dict[str, ActuatorNet], n: int = 100,
                      space=None, utility: Utility = Utility(), site: DigSite = DigSite(),
                      seed: int = 0, confirm: int = 5, workers: int | None = None,
                      scheduler=None):
    """Screen ``n`` candidates on the surrogate, then dig the ``confirm`` best
    of them (and the declared dig) with the full model, which also checks
    the pressure limit the surrogate cannot; the plan's best is the full
    model's best of those. Returns (Plan of the confirmed candidates,
    [(action, surrogate dig, feasible, utility, reason)] of all)."""
    from hydrasim.planning import ActionSpace, declared_action
    from hydrasim.planning.planner import Plan
    space = space or ActionSpace()
    actions = space.sample(n, seed)
    sx = SurrogateExcavator(circuit, nets, site)
    capacity = circuit.component(site.soil)["capacity"]
    t0 = time.perf_counter()
    screened = []
    for a in actions:
        d = sx.dig(a, utility.t_max)
        screened.append((a, d, *score(d, capacity, utility)))
    ranked = sorted((s for s in screened if s[2]), key=lambda s: -s[3])[:confirm]
    with DigEvaluator(circuit, utility, site, workers, scheduler) as ev:
        outs = ev.evaluate([s[0] for s in ranked] + [declared_action(circuit, site)])
        backend, startup = ev.backend, ev.startup
    wall = time.perf_counter() - t0 - startup
    return Plan(outs[:-1], outs[-1], wall, startup, backend, seed, n), screened


def write_screened(screened, path: str) -> None:
    """Every candidate screened on the surrogate, as a CSV."""
    import csv
    import io
    from hydrasim.result import atomic_write
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(list(screened[0][0].as_dict()) + ["feasible", "utility", "volume [m^3]",
                                                 "time [s]", "work [MJ]", "reason"])
    for a, d, ok, u, why in screened:
        w.writerow([f"{v:.6g}" for v in a.as_dict().values()] +
                   [ok, f"{u:.6g}", f"{d.volume:.6g}", f"{d.time:.6g}", f"{d.work / 1e6:.6g}",
                    why])
    atomic_write(path, buf.getvalue())

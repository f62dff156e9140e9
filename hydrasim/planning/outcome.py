"""One candidate dig simulated with the forward model (hydraulics, linkage,
soil, controller) until the bucket leaves the ground, and its score.

Utility (all weights settable; volume counts up to the bucket's capacity)::

    U = w_V min(V, V_cap) - w_T T - w_E E

- ``V`` [m^3]: soil swept into the bucket (``fee_soil``'s ``swept_volume``);
- ``T`` [s]: time from the start until the bucket is out of the ground
  (the controller's ``clear`` state passes ``CLEAR_TIME``);
- ``E`` [J]: energy the pumps draw from the engine, ``int sum(torque *
  speed) dt`` over every ``fixed_pump`` (reported beside it: the cylinders'
  mechanical work ``int sum |F_hydraulic v| dt``, what a surrogate without
  pumps can give);
- defaults ``w_V`` 1 per m^3, ``w_T`` 0.1 per s, ``w_E`` 0.2 per MJ: a
  second of cycle time is worth 0.1 m^3, a megajoule 0.2 m^3.

Constraints (a dig that breaks one is infeasible, ``U = -inf``): into the
ground (deeper than 5 cm; a start with the arm already past its end skips
the dig); out of the ground within ``t_max``; never stuck (tip slower than 2 cm/s while more
than 5 cm deep in the dig phase) for more than ``max_stuck``; no cylinder
chamber above ``max_pressure`` while digging (the exit, which lifts the
load out at the relief by design, is not held to it); the start pose within
reach; the run solvable.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from hydrasim.circuit import Circuit
from hydrasim.errors import HydrasimError
from hydrasim.planning.action import DigAction, DigSite, Unreachable, apply

CLEAR_TIME = 0.05        # s out of the ground that ends a dig
#: why a candidate is rejected (DigOutcome.kinds)
REJECTIONS = {"unreachable": "start pose out of reach", "failed": "simulation failed",
              "late": "not out of the ground in time", "stuck": "stuck in the soil",
              "no_dig": "never entered the ground",
              "pressure": "cylinder pressure above the limit while digging"}
STUCK_SPEED = 0.02       # m/s
STUCK_DEPTH = 0.05       # m


@dataclass(frozen=True)
class Utility:
    """Weights and constraints of the dig score (module docstring)."""
    volume_weight: float = 1.0          # per m^3
    time_weight: float = 0.1            # per s
    energy_weight: float = 0.2e-6       # per J (0.2 per MJ)
    max_pressure: float = 34e6          # Pa, while digging
    max_stuck: float = 0.1              # s
    t_max: float = 8.0                  # s

    def score(self, volume: float, capacity: float, t_dig: float, energy: float) -> float:
        return (self.volume_weight * min(volume, capacity) - self.time_weight * t_dig
                - self.energy_weight * energy)


@dataclass
class DigOutcome:
    """What one candidate dig did (SI units) and its utility."""
    action: DigAction
    feasible: bool
    reason: str = ""                    # why infeasible
    kinds: tuple[str, ...] = ()         # the broken constraints, by name (REJECTIONS)
    volume: float = math.nan            # m^3
    time: float = math.nan              # s, start to out of the ground
    energy: float = math.nan            # J, drawn by the pumps
    work: float = math.nan              # J, the cylinders' mechanical work int |F v| dt
    peak_pressure: float = math.nan     # Pa, while digging
    stuck: float = math.nan             # s
    max_depth: float = math.nan         # m
    utility: float = -math.inf
    wall: float = 0.0                   # s, to simulate
    trace: dict = field(default_factory=dict, repr=False)   # tip path, if kept

    def row(self) -> dict:
        out = self.action.as_dict()
        out.update({"feasible": self.feasible, "utility": self.utility,
                    "volume [m^3]": self.volume, "time [s]": self.time,
                    "energy [MJ]": self.energy / 1e6, "work [MJ]": self.work / 1e6,
                    "peak_pressure [MPa]": self.peak_pressure / 1e6, "stuck [s]": self.stuck,
                    "max_depth [m]": self.max_depth, "wall [s]": self.wall,
                    "reason": self.reason})
        return out


def evaluate_dig(circuit: Circuit, action: DigAction, utility: Utility = Utility(),
                 site: DigSite = DigSite(), keep_trace: bool = False) -> DigOutcome:
    """Simulate one dig until the bucket is out of the ground (or
    ``utility.t_max``) and score it."""
    from hydrasim.solve import simulate
    t0 = time.perf_counter()
    try:
        c = apply(circuit, action, site)
    except Unreachable as exc:
        return DigOutcome(action, False, f"unreachable: {exc}", ("unreachable",),
                          wall=time.perf_counter() - t0)
    try:
        r = simulate(c, t_end=utility.t_max, stop=(f"{site.controller}.clear", CLEAR_TIME))
    except HydrasimError as exc:
        first = str(exc).splitlines()[0]
        return DigOutcome(action, False, f"simulation failed: {first}", ("failed",),
                          wall=time.perf_counter() - t0)
    out = measure(c, r, action, utility, site)
    out.wall = time.perf_counter() - t0
    if keep_trace:
        out.trace = {"t": r.t, "tip_x": r[f"{site.linkage}.tip_x"],
                     "tip_z": r[f"{site.linkage}.tip_z"]}
    return out


def measure(circuit: Circuit, r, action: DigAction, utility: Utility = Utility(),
            site: DigSite = DigSite()) -> DigOutcome:
    """The outcome of a simulated dig ``r`` (see the module docstring)."""
    soil = circuit.component(site.soil)
    depth = r[f"{site.soil}.depth"]
    phase = r[f"{site.controller}.phase"]
    speed = np.hypot(r[f"{site.linkage}.tip_vx"], r[f"{site.linkage}.tip_vz"])
    dt = np.diff(r.t, prepend=r.t[0])
    digging = (depth > STUCK_DEPTH) & (phase < 0.5)
    stuck = float(dt[digging & (speed < STUCK_SPEED)].sum())
    chambers = [f"{n}.{side}" for n, comp in circuit.components.items()
                if comp.type_name == "cylinder" for side in ("p_cap", "p_rod")]
    peak = max((float(r[ch][digging].max()) for ch in chambers if digging.any()), default=0.0)
    energy = float(sum(np.trapezoid(r[f"{n}.torque"] * r[f"{n}.speed"], r.t)
                       for n, comp in circuit.components.items()
                       if comp.type_name == "fixed_pump"))
    work = float(sum(np.trapezoid(np.abs(r[f"{n}.force_hydraulic"] * r[f"{n}.v"]), r.t)
                     for n, comp in circuit.components.items()
                     if comp.type_name == "cylinder"))
    volume = float(r[f"{site.soil}.swept_volume"][-1])
    stopped = str(r.provenance.get("status", "")).startswith("stopped")
    t_dig = float(r.t[-1])
    out = DigOutcome(action, True, volume=volume, time=t_dig, energy=energy, work=work,
                     peak_pressure=peak, stuck=stuck, max_depth=float(depth.max()))
    reasons = {}
    if depth.max() < STUCK_DEPTH:
        reasons["no_dig"] = f"never more than {STUCK_DEPTH * 100:.0f} cm deep"
    if not stopped:
        reasons["late"] = f"not out of the ground within {utility.t_max:g} s"
    if stuck > utility.max_stuck:
        reasons["stuck"] = f"stuck in the soil for {stuck:.2f} s"
    if peak > utility.max_pressure:
        reasons["pressure"] = (f"{peak / 1e6:.1f} MPa while digging (limit "
                               f"{utility.max_pressure / 1e6:.1f} MPa)")
    if reasons:
        out.feasible = False
        out.reason = "; ".join(reasons.values())
        out.kinds = tuple(reasons)
    else:
        out.utility = utility.score(volume, soil["capacity"], t_dig, energy)
    return out

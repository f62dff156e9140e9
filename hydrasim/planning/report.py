"""What a plan leaves for the user: every candidate in a CSV, a PNG of the
candidates' utility over the action box and the tip paths of the best and
the declared dig, and the circuit with the best dig written in."""
from __future__ import annotations

import csv
import io
import math
import os

import numpy as np

from hydrasim.circuit import Circuit
from hydrasim.planning.action import POSE_KEYS, DigSite, apply
from hydrasim.planning.outcome import Utility
from hydrasim.planning.planner import Plan, outcome_table, tip_paths
from hydrasim.result import atomic_write


def write_candidates(plan: Plan, path: str) -> None:
    header, rows = outcome_table(plan.outcomes + [plan.naive])
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["candidate"] + header)
    for k, row in enumerate(rows):
        label = "declared" if k == len(rows) - 1 else str(k)
        w.writerow([label] + [f"{v:.6g}" if isinstance(v, float) else v for v in row])
    atomic_write(path, buf.getvalue())


def best_values(circuit: Circuit, plan: Plan, site: DigSite = DigSite()):
    """(key, SI value, unit) of what the best dig sets in the circuit."""
    c = apply(circuit, plan.best.action, site)
    att, ctrl = c.component(site.linkage), c.component(site.controller)
    values = [(f"{site.linkage}.{k}", float(att[k]), "rad") for k in POSE_KEYS]
    values += [(f"{site.controller}.dig_z", float(ctrl["dig_z"]), "m"),
               (f"{site.controller}.force_ref", float(ctrl["force_ref"]), "N")]
    values += [(f"{site.controller}.{k}", float(v), ctrl.param(k).unit)
               for k, v in plan.best.action.settings]
    return values


def plot(circuit: Circuit, plan: Plan, path: str, utility: Utility = Utility(),
         site: DigSite = DigSite()) -> None:
    """Utility of each candidate over start_x and depth, and the tip paths of
    the best and the declared dig over the terrain."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.8))
    ok = [o for o in plan.outcomes if o.feasible]
    bad = [o for o in plan.outcomes if not o.feasible]
    if ok:
        sc = ax1.scatter([o.action.start_x for o in ok], [o.action.depth for o in ok],
                         c=[o.utility for o in ok], cmap="viridis", s=28)
        fig.colorbar(sc, ax=ax1, label="utility")
    if bad:
        ax1.scatter([o.action.start_x for o in bad], [o.action.depth for o in bad],
                    marker="x", color="0.6", s=20, label="infeasible")
    if plan.best is not None:
        ax1.scatter([plan.best.action.start_x], [plan.best.action.depth], s=160,
                    facecolors="none", edgecolors="red", linewidths=2, label="best")
    ax1.set_xlabel("start_x [m]")
    ax1.set_ylabel("depth [m]")
    ax1.set_title(f"{len(plan.outcomes)} candidate digs")
    ax1.legend(loc="best", fontsize=8)
    chosen = [("declared", plan.naive.action, "0.4")]
    if plan.best is not None:
        chosen.insert(0, ("best", plan.best.action, "red"))
    xs = []
    for (label, _, colour), o in zip(chosen, tip_paths(circuit, [a for _, a, _ in chosen],
                                                      utility, site)):
        if o.trace:
            text = f"{label}: U {o.utility:.3f}" if o.feasible else f"{label}: infeasible"
            ax2.plot(o.trace["tip_x"], o.trace["tip_z"], color=colour, label=text)
            xs += [float(o.trace["tip_x"].min()), float(o.trace["tip_x"].max())]
    soil = circuit.component(site.soil)
    lo, hi = (min(xs) - 1.0, max(xs) + 1.0) if xs else (soil["terrain_x"][0], soil["terrain_x"][-1])
    grid = np.linspace(lo, hi, 200)
    ax2.plot(grid, np.interp(grid, soil["terrain_x"], soil["terrain_z"]), color="saddlebrown",
             lw=1, label="terrain")
    ax2.set_xlabel("tip x [m]")
    ax2.set_ylabel("tip z [m]")
    ax2.set_title("tooth tip path")
    ax2.set_aspect("equal", adjustable="box")
    ax2.legend(loc="best", fontsize=8)
    fig.tight_layout()
    tmp = path + ".tmp.png"
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    os.replace(tmp, path)


def header_lines(plan: Plan, source: str) -> list[str]:
    a, o = plan.best.action, plan.best
    return [f"dig planned by hydrasim from {source}: best of {len(plan.outcomes)} candidates "
            f"(seed {plan.seed})",
            f"  start_x {a.start_x:.3f} m, bucket {math.degrees(a.bucket_angle):.2f} deg, "
            f"depth {a.depth:.3f} m, force_ref {a.force_ref / 1e3:.1f} kN, clearance "
            f"{a.clearance:.2f} m",
            f"  utility {o.utility:.4f}: {o.volume:.3f} m^3 in {o.time:.2f} s, "
            f"{o.energy / 1e6:.3f} MJ (declared dig: "
            + (f"{plan.naive.utility:.4f})" if plan.naive.feasible else
               f"infeasible, {plan.naive.reason})")]

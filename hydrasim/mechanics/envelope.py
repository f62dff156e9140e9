"""Working envelope of the excavator attachment from its joint (stroke)
limits, as datasheets define it:

- max digging reach at ground: largest horizontal distance of the tooth tip
  from the swing axis with the tip at ground level (z = 0);
- max digging height: highest tooth-tip position;
- max dumping height: highest tooth tip with the bucket fully dumped (bucket
  cylinder retracted) and the tip not above the arm-bucket pin;
- max digging depth: lowest tooth-tip position.

Each is found on a dense grid of the joint box and refined by constrained
optimisation (SLSQP) from the best grid points.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from hydrasim.mechanics.linkage import Linkage


@dataclass
class Envelope:
    reach_ground: float
    height: float
    dump_height: float
    depth: float
    poses: dict            # name -> joint angles [rad] of the extreme
    cloud: np.ndarray      # (n, 2) tip positions sampled over the joint box

    def table(self) -> list[tuple[str, float]]:
        return [("max digging reach at ground", self.reach_ground),
                ("max digging height", self.height),
                ("max dumping height", self.dump_height),
                ("max digging depth", self.depth)]


def _tips(lk: Linkage, Q):
    G = lk.G
    p1 = Q[:, 0]
    p2 = p1 + Q[:, 1]
    p3 = p2 + Q[:, 2]
    tx, tz = G[19], G[20]
    x = G[0] + G[4] * np.cos(p1) + G[9] * np.cos(p2) + tx * np.cos(p3) - tz * np.sin(p3)
    z = G[1] + G[4] * np.sin(p1) + G[9] * np.sin(p2) + tx * np.sin(p3) + tz * np.cos(p3)
    b2z = G[1] + G[4] * np.sin(p1) + G[9] * np.sin(p2)
    return x, z, b2z


def working_envelope(lk: Linkage, n: int = 40) -> Envelope:
    lim = lk.joint_limits
    axes = [np.linspace(lo, hi, n) for lo, hi in lim]
    Q = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    x, z, b2z = _tips(lk, Q)
    bounds = [tuple(b) for b in lim]

    def tip(q):
        return _tips(lk, np.asarray(q)[None, :])

    def refine(obj, starts, cons=(), fixed3=None):
        best = None
        for q0 in starts:
            if fixed3 is not None:
                f = lambda q2: obj(np.append(q2, fixed3))                     # noqa: E731
                c = [{"type": t["type"], "fun": (lambda q2, g=t["fun"]: g(np.append(q2, fixed3)))}
                     for t in cons]
                res = minimize(f, q0[:2], method="SLSQP", bounds=bounds[:2], constraints=c,
                               options={"ftol": 1e-12, "maxiter": 300})
                q = np.append(res.x, fixed3)
            else:
                res = minimize(obj, q0, method="SLSQP", bounds=bounds, constraints=list(cons),
                               options={"ftol": 1e-12, "maxiter": 300})
                q = res.x
            ok = all(abs(cn["fun"](q)) < 1e-6 if cn["type"] == "eq" else cn["fun"](q) > -1e-6
                     for cn in cons)
            if ok and (best is None or obj(q) < obj(best)):
                best = q
        return best

    def starts(score, k=6):
        return Q[np.argsort(score)[:k]]

    ground = {"type": "eq", "fun": lambda q: tip(q)[1][0]}
    near = np.abs(z) < 0.1
    reach_q = refine(lambda q: -tip(q)[0][0], starts(np.where(near, -x, np.inf)), (ground,))
    height_q = refine(lambda q: -tip(q)[1][0], starts(-z))
    depth_q = refine(lambda q: tip(q)[1][0], starts(z))
    # dumped: bucket cylinder retracted = the bucket joint at its dumping limit
    L = lk.length_range()[2]
    q3_dump = lim[2][int(np.argmin(L))]
    below_pin = {"type": "ineq", "fun": lambda q: tip(q)[2][0] - tip(q)[1][0]}
    m = np.isclose(Q[:, 2], q3_dump) & (z <= b2z)
    dump_q = refine(lambda q: -tip(q)[1][0], starts(np.where(m, -z, np.inf)), (below_pin,),
                    fixed3=q3_dump)
    poses = {"reach_ground": reach_q, "height": height_q, "dump_height": dump_q,
             "depth": depth_q}
    return Envelope(float(tip(reach_q)[0][0]), float(tip(height_q)[1][0]),
                    float(tip(dump_q)[1][0]), float(-tip(depth_q)[1][0]), poses,
                    np.column_stack([x, z]))


def plot(env: Envelope, lk: Linkage, path: str, published: dict | None = None) -> None:
    """PNG of the reachable tooth-tip region with the four extremes."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from scipy.spatial import ConvexHull
    fig, ax = plt.subplots(figsize=(10, 7))
    ax.scatter(env.cloud[::3, 0], env.cloud[::3, 1], s=0.3, color="tab:blue", alpha=0.25,
               label="tooth tip over the stroke ranges")
    try:
        hull = ConvexHull(env.cloud)
        v = np.append(hull.vertices, hull.vertices[0])
        ax.plot(env.cloud[v, 0], env.cloud[v, 1], color="tab:blue", lw=0.8)
    except Exception:
        pass
    ax.axhline(0, color="saddlebrown", lw=1.5, label="ground")
    marks = {"reach_ground": "reach at ground", "height": "digging height",
             "dump_height": "dumping height", "depth": "digging depth"}
    for key, label in marks.items():
        q = env.poses[key]
        pts = np.array([lk.point_machine(nm, q) for nm in
                        ("boom_foot", "arm_pin", "bucket_pin", "tooth_tip")])
        ax.plot(pts[:, 0], pts[:, 1], "-o", ms=3, lw=1.2, label=f"{label} pose")
    ax.set_aspect("equal")
    ax.set_xlabel("x from swing axis [m]")
    ax.set_ylabel("z above ground [m]")
    txt = "\n".join(f"{name}: {val:.3f} m" + (f" (published {published[name]:.3f})"
                                               if published and name in published else "")
                    for name, val in env.table())
    ax.text(0.02, 0.02, txt, transform=ax.transAxes, fontsize=8, va="bottom",
            bbox=dict(facecolor="white", alpha=0.8, edgecolor="none"))
    ax.set_title(f"{lk.name}: working envelope")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)

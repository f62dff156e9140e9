"""A candidate dig as a compact set of action parameters, and how it is put
into an AutoDig excavator circuit.

An action (after Cannon & Singh's dig planner) fixes where and how the
bucket enters the ground and how the force-based controller digs:

- ``start_x`` [m]: horizontal position of the tooth tip where the dig
  starts (machine frame, x away from the machine);
- ``bucket_angle`` [rad]: the bucket's angle ``bucket_abs`` at the start
  (bucket x axis from the horizontal);
- ``depth`` [m]: target depth of the tip below the surface at ``start_x``
  (the controller's ``dig_z = z_surface(start_x) - depth``);
- ``force_ref`` [N]: the controller's soil-hardness setting;
- ``clearance`` [m]: height of the tip above the surface at the start;
- ``settings``: further controller parameters (name, SI value) pairs.

The start pose follows by inverse kinematics of the boom-arm-bucket chain:
with the bucket angle phi given, the bucket pin sits at ``tip - R(phi) t``
(``t`` the tip in the bucket frame), and the boom and arm reach it as a
two-link arm with the arm folded under the boom (``q2 < 0``)::

    cos q2 = (r^2 - L1^2 - L2^2) / (2 L1 L2),   q2 = -acos(.)
    q1 = atan2(dz, dx) - atan2(L2 sin q2, L1 + L2 cos q2),   q3 = phi - q1 - q2

(``r``, ``dx``, ``dz``: boom foot to bucket pin; ``L1``, ``L2``: boom and arm
lengths).
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field

import numpy as np

from hydrasim.circuit import Circuit
from hydrasim.errors import Diagnostic, HydrasimError, suggest

POSE_KEYS = ("boom_angle_init", "arm_angle_init", "bucket_angle_init")


class Unreachable(ValueError):
    """The start pose of an action lies outside the machine's reach or its
    joint limits."""


@dataclass(frozen=True)
class DigAction:
    """One candidate dig (see the module docstring for the parameters)."""
    start_x: float
    bucket_angle: float
    depth: float
    force_ref: float
    clearance: float = 0.3
    settings: tuple[tuple[str, float], ...] = field(default=())

    def as_dict(self) -> dict[str, float]:
        """The parameters with units in their names (for tables)."""
        out = {"start_x [m]": self.start_x,
               "bucket_angle [deg]": math.degrees(self.bucket_angle),
               "depth [m]": self.depth, "force_ref [kN]": self.force_ref / 1e3,
               "clearance [m]": self.clearance}
        out.update({f"autodig.{k}": v for k, v in self.settings})
        return out


@dataclass(frozen=True)
class DigSite:
    """Names of the parts of an AutoDig circuit that an action sets."""
    controller: str = "autodig"
    linkage: str = "att"
    soil: str = "soil"

    def check(self, circuit: Circuit) -> None:
        wanted = {"controller": (self.controller, "autodig"),
                  "linkage": (self.linkage, "excavator_linkage"),
                  "soil": (self.soil, "fee_soil")}
        for role, (name, type_name) in wanted.items():
            comp = circuit.components.get(name)
            if comp is None or comp.type_name != type_name:
                have = [n for n, c in circuit.components.items() if c.type_name == type_name]
                hint = (f"this circuit's {type_name}: {', '.join(have)}" if have else
                        f"the circuit needs a {type_name} component")
                raise HydrasimError(f"dig planning: no {type_name} component named {name!r} "
                                    f"(the {role}); {hint}")

    def surface(self, circuit: Circuit, x: float) -> float:
        """Terrain height [m] at x (the soil's profile, held flat beyond it)."""
        soil = circuit.component(self.soil)
        return float(np.interp(x, soil["terrain_x"], soil["terrain_z"]))


def start_pose(linkage, x: float, z: float, bucket_abs: float) -> np.ndarray:
    """Joint angles [rad] (boom, arm, bucket) that put the tooth tip at
    (x, z) with the bucket at ``bucket_abs``, arm folded under the boom;
    :class:`Unreachable` outside the reach or the joint limits."""
    G = linkage.G
    tx, tz = G[19], G[20]
    c, s = math.cos(bucket_abs), math.sin(bucket_abs)
    px, pz = x - (c * tx - s * tz), z - (s * tx + c * tz)      # bucket pin
    dx, dz = px - G[0], pz - G[1]
    l1, l2 = G[4], G[9]
    cos_q2 = (dx * dx + dz * dz - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    if not -1.0 <= cos_q2 <= 1.0:
        raise Unreachable(f"the bucket pin ({px:.2f}, {pz:.2f}) m is out of the boom and "
                          "arm's reach")
    q2 = -math.acos(cos_q2)
    q1 = math.atan2(dz, dx) - math.atan2(l2 * math.sin(q2), l1 + l2 * math.cos(q2))
    q = np.array([q1, q2, bucket_abs - q1 - q2])
    for i, name in enumerate(("boom", "arm", "bucket")):
        lo, hi = linkage.joint_limits[i]
        if not lo <= q[i] <= hi:
            raise Unreachable(f"the {name} angle {math.degrees(q[i]):.1f} deg is outside its "
                              f"range {math.degrees(lo):.1f}..{math.degrees(hi):.1f} deg")
    return q


def apply(circuit: Circuit, action: DigAction, site: DigSite = DigSite()) -> Circuit:
    """A copy of the circuit set up for the action: start pose, target
    depth, soil-hardness setting and further controller settings (the
    circuit itself is not changed)."""
    ctrl = circuit.component(site.controller)
    known = {p.name for p in ctrl.params} - {"dig_z", "force_ref"}
    for key, _ in action.settings:
        if key not in known:
            raise HydrasimError(Diagnostic(
                f"dig action: {key!r} is not a setting of the {ctrl.type_name} controller "
                f"{ctrl.name!r} (dig_z and force_ref come from the action's depth and force_ref)",
                suggestion=suggest(key, sorted(known))))
    surface = site.surface(circuit, action.start_x)
    att = circuit.component(site.linkage)
    q = start_pose(att.linkage, action.start_x, surface + action.clearance,
                   action.bucket_angle)
    out = copy.deepcopy(circuit)
    att = out.component(site.linkage)
    for key, value in zip(POSE_KEYS, q):
        att.values[key] = float(value)
    ctrl = out.component(site.controller)
    ctrl.values["dig_z"] = surface - action.depth
    ctrl.values["force_ref"] = action.force_ref
    for key, value in action.settings:
        ctrl.values[key] = float(value)
    return out


def declared_action(circuit: Circuit, site: DigSite = DigSite()) -> DigAction:
    """The dig the circuit declares (its start pose and controller
    settings) as an action: the naive, fixed dig."""
    site.check(circuit)
    att = circuit.component(site.linkage)
    q = att.q_init()
    (x, z), _ = att.linkage.tip(q)
    surface = site.surface(circuit, float(x))
    ctrl = circuit.component(site.controller)
    return DigAction(start_x=float(x), bucket_angle=float(q.sum()),
                     depth=surface - ctrl["dig_z"], force_ref=ctrl["force_ref"],
                     clearance=float(z) - surface)

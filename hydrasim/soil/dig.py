"""A dig seen from the soil: the bucket-terrain geometry along a log (or a
simulation) and the dig statistics of Cannon and Singh's Fig. 9.

Per sample, from the joint angles ``q`` and the terrain before the dig:

    tip (x, z) and velocity v = J(q) dq/dt        (linkage forward kinematics)
    d     = max(z_surface(x) - z, 0)              depth of the tooth tip [m]
    alpha = -atan(dz_surface/dx) at x             [rad] surface rising towards the
                                                  machine (as fee_soil)
    rho   = asin|sin(q_boom + q_arm + q_bucket + tooth_angle)| + rake_offset,
            limited to 15..90 deg                 rake: tooth from the horizontal
    dV_s/dt = w d |v| (1 - V_s / capacity)        swept volume [m^3] (as fee_soil)

and the measured tip wrench from the cylinder forces (the pressures' less the
cylinders' friction at their measured speed) by the linkage's inverse
dynamics (``hydrasim.mechanics.statics.tip_wrench``: the forward model's
equations of motion, the joint accelerations from the logged angles; its
statics with ``Machine.inertia`` false), taken without payload; the wrench
one kilogram in the bucket adds to it, ``payload_wrench``, lets an
estimator (or a user) separate the soil's weight in the bucket from the
cutting force: ``W_measured = W_soil + m_payload payload_wrench`` (its force
part is (0, -g) less the bucket's acceleration: the weight, pointing down,
and the inertia of the kilogram). Statistics: time below the
surface, energy (the integral of the cylinder forces times the cylinder
speeds, counted where positive: work the actuators do), swept volume, peak
force.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from hydrasim.components.linkages import JOINTS
from hydrasim.components.soil import terrain_slope
from hydrasim.mechanics import statics as S
from hydrasim.soil.terrain import Terrain

RAKE_MIN, RAKE_MAX = 0.26, 1.5708          # rad, as the fee_soil component


@dataclass
class Machine:
    """What the soil estimation needs of a circuit: the linkage, per joint
    (cap area, rod area, number of cylinders) [m^2], the bucket, and per joint
    the cylinders' sliding friction law ``(b, F_c, F_s, v_s, v_eps, f_p)`` (each
    cylinder's, :meth:`hydrasim.components.cylinders.Cylinder.friction_law`;
    none: frictionless), which is taken off the pressures' force so that the
    soil is read from the forces the model's cylinders would put on the
    linkage. ``inertia``: the tip wrench by the linkage's inverse dynamics
    (the joint accelerations from the logged angles) rather than its statics,
    so that the soil is read from the same equations of motion the model
    replays it with."""
    linkage: object
    cylinders: dict
    width: float
    capacity: float
    tooth_angle: float = 0.0
    rake_offset: float = 0.0
    friction: dict = field(default_factory=dict)
    inertia: bool = True

    @classmethod
    def from_circuit(cls, circuit) -> "Machine":
        """From a circuit with an ``excavator_linkage`` (and optionally a
        ``fee_soil`` for the bucket width, capacity and tooth angle)."""
        from hydrasim.components.linkages import ExcavatorLinkage
        from hydrasim.components.soil import FEESoil
        links = [c for c in circuit.components.values() if isinstance(c, ExcavatorLinkage)]
        if len(links) != 1:
            raise ValueError(f"circuit {circuit.name!r} needs exactly one excavator_linkage "
                             f"(has {len(links)})")
        att = links[0]
        cyl, fric = {}, {}
        for node in circuit.physical_nodes():
            members = dict(node.members)
            for j in JOINTS:
                if members.get(att.name) == f"{j}_cyl":
                    on = [circuit.component(c) for c, p in node.members if c != att.name]
                    on = [c for c in on if hasattr(c, "areas")]
                    if on:
                        a_cap, a_rod, _ = on[0].areas()
                        cyl[j] = (a_cap, a_rod, len(on))
                        law = on[0].friction_law() if hasattr(on[0], "friction_law") else None
                        if law is not None and any(law[:3] + law[5:]):
                            fric[j] = law
        missing = [j for j in JOINTS if j not in cyl]
        if missing:
            raise ValueError(f"no cylinder on the linkage port(s) {', '.join(missing)}")
        soils = [c for c in circuit.components.values() if isinstance(c, FEESoil)]
        if soils:
            s = soils[0]
            return cls(att.linkage, cyl, s["width"], s["capacity"], s["tooth_angle"],
                       s["rake_offset"], fric)
        raise ValueError(f"circuit {circuit.name!r} has no fee_soil component: it gives the "
                         "bucket width and capacity")


@dataclass
class DigGeometry:
    """Per-sample arrays along a dig (see module docstring). Forces [N]:
    ``fx``, ``fz`` (on the bucket at the tip, machine frame), ``moment``
    [N m]; ``force`` = |(fx, fz)|; ``payload_wrench`` (n, 3) [N/kg, N/kg,
    N m/kg]: what the inverse statics reads per kilogram carried in the
    bucket."""
    t: np.ndarray
    x: np.ndarray
    z: np.ndarray
    vx: np.ndarray
    vz: np.ndarray
    depth: np.ndarray
    alpha: np.ndarray
    rake: np.ndarray
    swept_volume: np.ndarray
    fx: np.ndarray
    fz: np.ndarray
    moment: np.ndarray
    power: np.ndarray          # sum of cylinder force x cylinder speed [W]
    width: float
    payload_wrench: np.ndarray = None
    capacity: float = 1.0
    inclination: np.ndarray = None   # the tooth's from the horizontal before the offset [rad]
    bucket_rate: np.ndarray = None   # the bucket's absolute rotation rate [rad/s]

    def with_rake_offset(self, offset: float) -> "DigGeometry":
        """The same dig with the rake of a ``fee_soil`` whose ``rake_offset`` is
        ``offset`` [rad] (needs :attr:`inclination`)."""
        return replace(self, rake=np.clip(self.inclination + offset, RAKE_MIN, RAKE_MAX))

    @property
    def speed(self) -> np.ndarray:
        return np.hypot(self.vx, self.vz)

    @property
    def force(self) -> np.ndarray:
        return np.hypot(self.fx, self.fz)

    @classmethod
    def concat(cls, digs: list["DigGeometry"]) -> "DigGeometry":
        """Several digs as one sample set (times run on; same bucket)."""
        first = digs[0]
        t, off = [], 0.0
        for g in digs:
            t.append(g.t - g.t[0] + off)
            off = t[-1][-1] + (g.t[1] - g.t[0] if len(g.t) > 1 else 0.0)
        arrays = {k: np.concatenate([getattr(g, k) for g in digs])
                  for k in ("x", "z", "vx", "vz", "depth", "alpha", "rake", "swept_volume", "fx",
                            "fz", "moment", "power")}
        pw = None
        if all(g.payload_wrench is not None for g in digs):
            pw = np.vstack([g.payload_wrench for g in digs])
        inc = rate = None
        if all(g.inclination is not None for g in digs):
            inc = np.concatenate([g.inclination for g in digs])
        if all(g.bucket_rate is not None for g in digs):
            rate = np.concatenate([g.bucket_rate for g in digs])
        return cls(np.concatenate(t), width=first.width, payload_wrench=pw,
                   capacity=first.capacity, inclination=inc, bucket_rate=rate, **arrays)

    def in_soil(self, min_depth: float = 0.02) -> np.ndarray:
        return self.depth > min_depth

    def statistics(self, min_depth: float = 0.02) -> dict:
        """Time below the surface [s], actuator energy [J] (whole log and in
        the soil), swept volume [m^3], peak tip force [N]."""
        dt = np.gradient(self.t)
        inside = self.in_soil(min_depth)
        work = np.maximum(self.power, 0.0) * dt
        return {"time_in_soil [s]": float(dt[inside].sum()),
                "energy [J]": float(work.sum()),
                "energy_in_soil [J]": float(work[inside].sum()),
                "swept_volume [m^3]": float(self.swept_volume[-1]),
                "peak_force [N]": float(np.nanmax(np.where(inside, self.force, 0.0)))
                if inside.any() else 0.0}


def inclination(bucket_abs, tooth_angle=0.0):
    """The tooth axis's inclination from the horizontal [rad], 0..90 deg."""
    return np.arcsin(np.minimum(1.0, np.abs(np.sin(bucket_abs + tooth_angle))))


def rake_angle(bucket_abs, tooth_angle=0.0, rake_offset=0.0):
    """Tooth axis from the horizontal plus ``rake_offset`` [rad], limited to
    15..90 deg (the ``fee_soil`` component's rake)."""
    return np.clip(inclination(bucket_abs, tooth_angle) + rake_offset, RAKE_MIN, RAKE_MAX)


def swept_volume(t, depth, speed, width, capacity):
    """V_s along a dig: ``dV/dt = w d |v| (1 - V/cap)``, exact per sample
    interval for a rate held over it (an interval whose rate a gap in the log
    leaves unknown adds nothing)."""
    v = np.zeros(len(t))
    for k in range(1, len(t)):
        rate = width * depth[k - 1] * speed[k - 1] / capacity
        if not math.isfinite(rate):
            rate = 0.0
        v[k] = capacity - (capacity - v[k - 1]) * math.exp(-rate * (t[k] - t[k - 1]))
    return v


RATE_WINDOW = 0.1      # [s] the Savitzky-Golay window of the joint rates
SPEED_WINDOW = 0.05    # [s] that of the cylinders' speeds (their friction)


def _derivatives(t, y, window_s, derivs):
    """The derivatives ``derivs`` of ``y`` (along its first axis) by a
    quadratic Savitzky-Golay fit over ``window_s`` [s]; zeros where the log is
    shorter than the window."""
    from scipy.signal import savgol_filter
    n = len(t)
    dt = float(np.median(np.diff(t))) if n > 1 else 1.0
    window = max(5, int(round(window_s / dt)) | 1)
    if n < window:
        return [np.zeros_like(y) for _ in derivs]
    return [savgol_filter(y, window, 2, deriv=d, delta=dt, axis=0) for d in derivs]


def joint_rates(t, q) -> tuple[np.ndarray, np.ndarray]:
    """Joint rates [rad/s] and accelerations [rad/s^2] (n, 3) of the angles
    ``q`` (n, 3) sampled at ``t`` over :data:`RATE_WINDOW` (it passes the oil
    columns' 3-10 Hz ringing, which the acceleration must see)."""
    qd, qdd = _derivatives(t, np.asarray(q, float), RATE_WINDOW, (1, 2))
    return qd, qdd


def cylinder_speeds(t, lengths) -> np.ndarray:
    """Speeds [m/s] of the cylinder lengths ``lengths`` [m] (along the first
    axis) sampled at ``t``, over :data:`SPEED_WINDOW` (what their friction
    sees)."""
    (v,) = _derivatives(t, np.asarray(lengths, float), SPEED_WINDOW, (1,))
    return v


def cylinder_friction(machine: Machine, t, lengths, p_cap=None, p_rod=None) -> np.ndarray:
    """(n, 3) [N]: the friction the cylinders of each joint oppose their
    measured motion with (``lengths`` (n, 3) pin to pin [m], their speed over
    :data:`SPEED_WINDOW`; the law of :attr:`Machine.friction`, times the
    joint's cylinder count; ``p_cap``, ``p_rod`` (n, 3) gauge [Pa] for a law
    whose seal friction grows with pressure, none: at no pressure)."""
    from hydrasim.components.cylinders import sliding_friction
    out = np.zeros((len(t), len(JOINTS)))
    if not machine.friction:
        return out
    v = cylinder_speeds(t, lengths)
    for k, j in enumerate(JOINTS):
        law = machine.friction.get(j)
        if law is not None:
            count = machine.cylinders[j][2]
            pc = np.zeros(len(t)) if p_cap is None else np.nan_to_num(p_cap[:, k])
            pr = np.zeros(len(t)) if p_rod is None else np.nan_to_num(p_rod[:, k])
            out[:, k] = count * np.array([sliding_friction(vi, a, b, law)
                                          for vi, a, b in zip(v[:, k], pc, pr)])
    return out


def from_log(machine: Machine, log, terrain: Terrain | None = None) -> DigGeometry:
    """The dig geometry and measured tip force of a field log (terrain from
    its meta file unless given)."""
    terrain = terrain or Terrain.from_meta(log.meta)
    lk = machine.linkage
    t = np.asarray(log.t, float)
    q = np.column_stack([log.column(f"{j}.angle") for j in JOINTS])
    qd = np.gradient(q, t, axis=0)
    n = len(t)
    x, z, vx, vz = (np.empty(n) for _ in range(4))
    for k in range(n):
        tip, J = lk.tip(q[k])
        x[k], z[k] = tip
        vx[k], vz[k] = J @ qd[k]
    depth = terrain.depth(x, z)
    alpha = np.array([terrain_slope(terrain.x, terrain.z, xi) for xi in x])
    inc = inclination(q.sum(axis=1), machine.tooth_angle)
    rake = rake_angle(q.sum(axis=1), machine.tooth_angle, machine.rake_offset)
    vs = swept_volume(t, depth, np.hypot(vx, vz), machine.width, machine.capacity)
    p_cap = np.column_stack([log.column(f"{j}_cyl.p_cap") for j in JOINTS])
    p_rod = np.column_stack([log.column(f"{j}_cyl.p_rod") for j in JOINTS])
    F = np.column_stack([S.cylinder_forces(p_cap[:, k], p_rod[:, k], *machine.cylinders[j])
                         for k, j in enumerate(JOINTS)])
    lengths = np.column_stack([log.column(f"{j}_cyl.length") for j in JOINTS])
    F_net = F - cylinder_friction(machine, t, lengths, p_cap, p_rod)
    qd_f, qdd_f = joint_rates(t, q) if machine.inertia else (None, None)
    W = np.full((n, 3), np.nan)
    per_kg = np.full((n, 3), np.nan)
    zero = np.zeros(3)
    for k in range(n):
        if not np.all(np.isfinite(q[k])):
            continue
        r = (None, None) if qd_f is None else (qd_f[k], qdd_f[k])
        if np.all(np.isfinite(F_net[k])) and (r[0] is None or np.all(np.isfinite(r))):
            W[k] = S.tip_wrench(lk, q[k], F_net[k], 0.0, *r)
        # a carried kilogram read as a tip load: the payload-free balance explains
        # its weight (and inertia) by an external pull, i.e. W(0 kg) - W(1 kg) for the
        # same forces
        if r[0] is None or np.all(np.isfinite(r)):
            per_kg[k] = S.tip_wrench(lk, q[k], zero, 0.0, *r) - S.tip_wrench(lk, q[k], zero,
                                                                              1.0, *r)
    power = np.sum(F * np.gradient(lengths, t, axis=0), axis=1)
    rate = qd_f.sum(axis=1) if qd_f is not None else qd.sum(axis=1)
    return DigGeometry(t, x, z, vx, vz, depth, alpha, rake, vs, W[:, 0], W[:, 1],
                       W[:, 2], power, machine.width, per_kg, machine.capacity, inc, rate)


def terrain_after(result, terrain: Terrain, linkage: str = "att") -> Terrain:
    """The terrain after a simulated dig: ``terrain`` cut along the tooth
    tip's path of ``result`` (outputs ``<linkage>.tip_x/tip_z``; the tip path
    lowers the surface wherever it ran below it)."""
    x = np.asarray(result[f"{linkage}.tip_x"])
    z = np.asarray(result[f"{linkage}.tip_z"])
    return terrain.cut(x, z)


def set_terrain(circuit, terrain: Terrain, soil: str = "soil") -> None:
    """Give the ``fee_soil`` component ``soil`` of ``circuit`` a new terrain
    (e.g. :func:`terrain_after` a dig, for the next one)."""
    comp = circuit.component(soil)
    comp.values["terrain_x"] = np.asarray(terrain.x, float).copy()
    comp.values["terrain_z"] = np.asarray(terrain.z, float).copy()

"""The cylinders' friction in motion, read from the logs through the linkage's
inverse dynamics: a model-free friction map.

The oil column (:mod:`hydrasim.diagnose.oil_column`) measures a cylinder's
friction where its valve is shut, from how its ringing decays: the friction
near rest. This module measures it where the cylinder moves. At every
logged sample of an excavator, the pressures give the force the oil puts on
each joint's pistons,

    F_h = n (p_cap A_cap - p_rod A_rod)      (the readings' lag taken off)

and the linkage's equations of motion, the ones the model integrates, give
the force its motion needs from the logged angles and their rates (a
Savitzky-Golay fit over :data:`~hydrasim.soil.dig.RATE_WINDOW`):

    F_need = (M(q) q'' + h(q, q') - g(q)) / (dL/dq)

In free air the difference is what the cylinders' friction takes (and a
load the linkage's masses miss, which does not change sign with the
speed). Per cylinder, over the samples that move (``|v|`` at least
:data:`V_MIN`) away from the stroke's ends (:data:`END_MARGIN` beyond any
cushion; a piston on its stop says nothing of its friction), it is fitted by
robust least squares (soft L1: the transients that the rates' window
smooths are outliers) with the cylinder's own law
(:func:`~hydrasim.components.cylinders.friction_force`)::

    F_h - F_need = n (e + b v + (F_c + (F_s - F_c) exp(-(v/v_s)^2)) tanh(v/v_eps))

``e`` [N] the load offset (reported, not a friction), ``b`` the viscous
friction [N s/m], ``F_c`` the sliding (Coulomb) friction [N], ``v_s`` the
Stribeck velocity [m/s]. ``F_s`` and ``v_eps`` are pinned to the ring-down's
law where the oil column has one (its friction near rest; the boom's 17.6 kN
tanh(v / 50 mm/s)); without one ``F_s = F_c`` (no Stribeck term) and
``v_eps`` is the cylinder's declared ``friction_smoothing``.

On the bundled free-air logs the map says what the ring-downs could not:
the boom slides at a few kN where its ring-down's 17.6 kN law, extrapolated,
held it at 17 kN at every speed, and the arm and the bucket lose more with
speed (a viscous term). docs/oil-column.md gives the figures.

:func:`measure` returns a :class:`FrictionMap`; the oil column writes its
laws into the circuit (``OilColumn.changes``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from hydrasim.circuit import Circuit
from hydrasim.components.linkages import JOINTS
from hydrasim.fielddata import Log

V_MIN = 5e-3           # [m/s] slower samples are the ring-down's, not sliding
END_MARGIN = 0.05      # [m] beyond the cushion, off each end of the stroke
MIN_SAMPLES = 100      # moving samples a cylinder needs for its map
V_TOLD = 0.1           # [m/s] the speed whose friction must be told ...
TOLD = 0.25            # ... to this relative standard error, for the map to be used
#: starts of the Stribeck velocity [m/s] (the fit is not convex in it)
V_S_STARTS = (0.02, 0.05, 0.1, 0.2)


@dataclass
class Motion:
    """One actuator's friction in motion (per cylinder)."""
    actuator: str
    joint: str
    samples: int
    offset: float                  # e [N]: a load the linkage's masses miss
    viscous: float                 # b [N s/m]
    coulomb: float                 # F_c [N]
    stribeck_velocity: float       # v_s [m/s] (nan: no Stribeck term)
    static: float                  # F_s [N]: the ring-down's, or F_c
    smoothing: float               # v_eps [m/s]: the ring-down's, or the declared
    pinned: bool                   # F_s, v_eps from the ring-down
    rms: float                     # [N] robust RMS of the residual (1.4826 MAD)
    se: dict = field(default_factory=dict)     # standard errors of the fitted ones
    force_se: float = math.nan     # [N] standard error of the friction at V_TOLD

    @property
    def told(self) -> bool:
        """The friction at :data:`V_TOLD` known to better than :data:`TOLD`
        (relative standard error): a joint that barely slides in the logs
        (shaken by the others) gives a map that says little."""
        f = float(self.force(V_TOLD))
        return f > 0 and self.force_se < TOLD * f

    def law(self) -> dict:
        """The cylinder parameters (SI) of this friction."""
        out = {"viscous_friction": self.viscous, "coulomb_friction": self.coulomb,
               "static_friction": self.static, "friction_smoothing": self.smoothing}
        if self.pinned:
            out["stribeck_velocity"] = self.stribeck_velocity
        return out

    def force(self, v) -> np.ndarray:
        """The fitted friction [N] per cylinder at speeds v [m/s] (without e)."""
        return _law(np.asarray(v, float), 0.0, self.viscous, self.coulomb, self.static,
                    self.stribeck_velocity if self.pinned else 1.0, self.smoothing)


@dataclass
class FrictionMap:
    """Outcome of :func:`measure`."""
    motions: dict = field(default_factory=dict)     # actuator name -> Motion
    notes: list = field(default_factory=list)

    def text(self) -> str:
        if not self.motions:
            return "  friction in motion: not measured" + (
                " (" + "; ".join(self.notes) + ")" if self.notes else "")
        out = ["  friction in motion (inverse dynamics, per cylinder; F at 0.05 / 0.1 / "
               "0.2 m/s):"]
        for m in self.motions.values():
            f = m.force([0.05, 0.1, 0.2])
            told = "" if m.told else (f" (NOT USED: at {V_TOLD:g} m/s it is told only to "
                                      f"+-{m.force_se / 1e3:.1f} kN)")
            se = m.se
            stri = (f", F_s {m.static / 1e3:.2f} kN and v_eps {1e3 * m.smoothing:.0f} mm/s "
                    f"from the ring-down, v_s {1e3 * m.stribeck_velocity:.0f} mm/s"
                    if m.pinned else f", v_eps {1e3 * m.smoothing:.0f} mm/s (declared)")
            out.append(f"    {m.actuator:12s} F_c {m.coulomb / 1e3:.2f} +- "
                       f"{se.get('coulomb', math.nan) / 1e3:.2f} kN, b {m.viscous / 1e3:.1f} +- "
                       f"{se.get('viscous', math.nan) / 1e3:.1f} kN s/m{stri}: "
                       f"{' / '.join(f'{x / 1e3:.1f}' for x in f)} kN; load offset "
                       f"{m.offset / 1e3:+.1f} kN; {m.samples} samples, RMS "
                       f"{m.rms / 1e3:.1f} kN{told}")
        out += [f"    note: {n}" for n in self.notes]
        return "\n".join(out)


def _law(v, e, b, f_c, f_s, v_s, v_eps):
    """The map's model at speeds v: the load offset e plus the cylinder's law
    (:func:`~hydrasim.components.cylinders.friction_force`, over arrays)."""
    return e + b * v + (f_c + (f_s - f_c) * np.exp(-(v / v_s) ** 2)) * np.tanh(v / v_eps)


def measure(circuit: Circuit, logs: list[Log], actuators, lag: float = 0.0,
            pins: dict | None = None) -> FrictionMap:
    """The friction in motion of each of ``actuators`` (the oil column's
    :class:`~hydrasim.diagnose.oil_column.Actuator` s) that drives a joint of
    the circuit's excavator linkage, from ``logs`` (module docstring).
    ``lag`` [s]: the pressure readings' lag (taken off by reading the
    pressures that much later); ``pins``: per actuator the ring-down's
    ``(F_s [N], v_eps [m/s])``."""
    from hydrasim.components.linkages import ExcavatorLinkage
    from hydrasim.soil.dig import cylinder_speeds, joint_rates
    fm = FrictionMap()
    links = [c for c in circuit.components.values() if isinstance(c, ExcavatorLinkage)]
    if len(links) != 1:
        fm.notes.append("no excavator linkage: the motion's need is not known")
        return fm
    lk = links[0].linkage
    # the actuators whose position a linkage's cylinder length reads
    by_joint = {a.joint: a for a in actuators if a.joint is not None}
    samples = {j: ([], []) for j in by_joint}
    for log in logs:
        cols = [f"{j}.angle" for j in JOINTS]
        if any(c not in log for c in cols):
            fm.notes.append(f"log {log.name} has no joint angles ({', '.join(cols)})")
            continue
        t = np.asarray(log.t, float)
        q = np.column_stack([log.column(c) for c in cols])
        if not np.all(np.isfinite(q)) or len(t) < 20:
            continue
        qd, qdd = joint_rates(t, q)
        need = np.empty((len(t), 3))
        for k in range(len(t)):
            M, h, g = lk.dynamics(q[k], qd[k], 0.0)
            _, dL = lk.lengths(q[k])
            need[k] = (M @ qdd[k] + h - g) / dL
        for j, a in by_joint.items():
            k = JOINTS.index(j)
            if any(c not in log for c in (a.position, a.p_cap, a.p_rod)):
                continue
            length = np.asarray(log.column(a.position), float)
            v = cylinder_speeds(t, length)
            x = length - a.position_offset
            p_cap, p_rod = (np.interp(t + lag, t, np.asarray(log.column(c), float))
                            for c in (a.p_cap, a.p_rod))
            F_h = a.n * (p_cap * a.area_cap - p_rod * a.area_rod)
            cushion = max(float(circuit.component(c)["cushion_length"]) for c in a.cylinders)
            margin = cushion + END_MARGIN
            ok = (np.abs(v) >= V_MIN) & (x > margin) & (x < a.stroke - margin) \
                & np.isfinite(F_h) & np.isfinite(v)
            samples[j][0].append(v[ok])
            samples[j][1].append((F_h[ok] - need[ok, k]) / a.n)
    for j, a in by_joint.items():
        v = np.concatenate(samples[j][0]) if samples[j][0] else np.zeros(0)
        f = np.concatenate(samples[j][1]) if samples[j][1] else np.zeros(0)
        if len(v) < MIN_SAMPLES or not (np.any(v > 0) and np.any(v < 0)):
            fm.notes.append(f"{a.name}: {len(v)} moving samples off its ends, both ways "
                            f"(at least {MIN_SAMPLES} needed)")
            continue
        pin = (pins or {}).get(a.name)
        declared = float(circuit.component(a.cylinders[0])["friction_smoothing"])
        fm.motions[a.name] = _fit(a.name, j, v, f, pin, declared)
    return fm


def _fit(name, joint, v, f, pin, declared_smoothing) -> Motion:
    """The robust fit of one cylinder's map (module docstring)."""
    # the fitted parameters p: (e, b, F_c, v_s) pinned, (e, b, F_c) with F_s = F_c
    if pin is not None:
        f_s, v_eps = pin

        def model(p, v=v):
            return _law(v, p[0], p[1], p[2], f_s, p[3], v_eps)
        starts = [[0.0, 1e4, 0.5 * f_s, vs] for vs in V_S_STARTS]
        bounds = ([-np.inf, 0.0, 0.0, 5e-3], [np.inf, np.inf, np.inf, 1.0])
    else:
        v_eps = declared_smoothing

        def model(p, v=v):
            return _law(v, p[0], p[1], p[2], p[2], 1.0, v_eps)
        starts = [[0.0, 1e4, 5e3]]
        bounds = ([-np.inf, 0.0, 0.0], [np.inf, np.inf, np.inf])
    # the robust loss's scale: the spread of a plain least-squares fit's residual
    first = least_squares(lambda p: model(p) - f, starts[0], bounds=bounds)
    scale = max(1.4826 * float(np.median(np.abs(first.fun - np.median(first.fun)))), 1.0)
    best = None
    for p0 in starts:
        r = least_squares(lambda p: model(p) - f, p0, bounds=bounds, loss="soft_l1",
                          f_scale=scale)
        if best is None or r.cost < best.cost:
            best = r
    p = best.x
    rms = 1.4826 * float(np.median(np.abs(best.fun - np.median(best.fun))))
    J = best.jac
    try:
        cov = np.linalg.inv(J.T @ J) * rms ** 2
    except np.linalg.LinAlgError:
        cov = np.full((len(p), len(p)), math.nan)
    names = ("offset", "viscous", "coulomb", "stribeck_velocity")
    ses = {n: float(math.sqrt(c)) if c >= 0 else math.nan for n, c in zip(names, np.diag(cov))}
    if pin is not None:
        m = Motion(name, joint, len(v), float(p[0]), float(p[1]), float(p[2]),
                   float(p[3]), float(f_s), float(v_eps), True, rms, ses)
    else:
        m = Motion(name, joint, len(v), float(p[0]), float(p[1]), float(p[2]), math.nan,
                   float(p[2]), float(v_eps), False, rms, ses)
    # the standard error of the friction at V_TOLD (the offset e is no friction:
    # its gradient is left 0), by differences in the fitted parameters
    at = np.array([V_TOLD])
    grad = np.zeros(len(p))
    for i in range(1, len(p)):
        h = 1e-6 * max(abs(p[i]), 1e-3 if i == 3 else 1.0)
        step = np.array(p, float)
        step[i] += h
        grad[i] = float(model(step, at)[0] - model(p, at)[0]) / h
    m.force_se = float(math.sqrt(max(grad @ cov @ grad, 0.0)))
    return m

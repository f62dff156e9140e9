"""The excavator attachment: geometry from YAML, kinematics both ways.

``load_linkage("linkage/excavator_20t.yaml")`` gives a :class:`Linkage`:

- ``lengths(q)``: pin-to-pin cylinder lengths and moment arms ``dL/dq``;
- ``angles(L)``: joint angles from cylinder lengths (each joint has its own
  cylinder; the bucket joint is solved through the four-bar on the branch of
  the reference pose, continuous over the stroke);
- ``tip(q)``: tooth-tip position and Jacobian;
- ``dynamics(q, qd)``: mass matrix, velocity-product and gravity forces.

The numbers live in one geometry vector used by the compiled DAE kernel too
(:mod:`hydrasim.mechanics.kinematics`).
"""
from __future__ import annotations

import copy
import math
import os

import numpy as np
import yaml

from hydrasim.errors import Collector, Diagnostic, HydrasimError, Location
from hydrasim.mechanics import kinematics as K
from hydrasim.units import UnitError, to_si

CYL = ("boom", "arm", "bucket")


class Linkage:
    """Boom / arm / bucket linkage (see module docstring)."""

    def __init__(self, spec: dict, source: str | None = None):
        self.source = source
        self.name = str(spec.get("name", "linkage"))
        self.published_envelope = {str(k): float(v) for k, v in
                                   (spec.get("published_envelope") or {}).items()}
        errs = Collector(file=source)
        G = np.zeros(K.NG)

        def pt(section, key, n=2, unit="m"):
            try:
                v = spec[section][key]
            except (KeyError, TypeError):
                errs.add(f"linkage: missing {section}.{key}")
                return [0.0] * n
            if n == 1:
                v = [v]
            if not isinstance(v, (list, tuple)) or len(v) != n:
                errs.add(f"linkage: {section}.{key} must have {n} value(s), got {v!r}")
                return [0.0] * n
            try:
                return [to_si(x, unit) for x in v]
            except UnitError as exc:
                errs.add(f"linkage: {section}.{key}: {exc}")
                return [0.0] * n

        def link_length(section, key):
            """Length of a link whose far pin defines its frame's x axis."""
            p = pt(section, key)
            if abs(p[1]) > 1e-9:
                errs.add(f"linkage: {section}.{key} must lie on the {section} x axis ([l, 0])")
            return math.hypot(*p)

        G[0:2] = pt("base", "boom_foot")
        G[2:4] = pt("base", "boom_cyl_base")
        G[4] = link_length("boom", "arm_pin")
        G[5:7] = pt("boom", "boom_cyl_rod")
        G[7:9] = pt("boom", "arm_cyl_base")
        G[9] = link_length("arm", "bucket_pin")
        G[10:12] = pt("arm", "arm_cyl_rod")
        G[12:14] = pt("arm", "bucket_cyl_base")
        G[14:16] = pt("arm", "rocker_pivot")
        G[16] = pt("four_bar", "rocker", 1)[0]
        G[17] = pt("four_bar", "link", 1)[0]
        G[19:21] = pt("bucket", "tooth_tip")
        G[21:23] = pt("bucket", "link_pin")
        for i, link in enumerate(("boom", "arm", "bucket")):
            G[23 + 4 * i] = pt(link, "mass", 1, "kg")[0]
            G[24 + 4 * i: 26 + 4 * i] = pt(link, "com")
            G[26 + 4 * i] = pt(link, "inertia", 1, "kg*m^2")[0]
        self.stroke = np.zeros(3)
        for i, c in enumerate(CYL):
            G[35 + i] = pt("cylinders", c, 1, "m")[0] if not isinstance(
                (spec.get("cylinders") or {}).get(c), dict) else \
                to_si(spec["cylinders"][c].get("retracted", 0.0), "m")
            if isinstance((spec.get("cylinders") or {}).get(c), dict):
                self.stroke[i] = to_si(spec["cylinders"][c].get("stroke", 0.0), "m")
        G[38] = to_si(spec.get("gravity", 9.81), "m/s^2")
        limits = spec.get("joint_limits_deg")
        self.joint_limits = (np.radians(np.array(limits, float)) if limits is not None
                             else np.array([[-math.pi, math.pi]] * 3))
        errs.raise_if_any("cannot load linkage")
        self.G = G
        # the four-bar branch: the side of P->K that the reference joint lies on
        fb = spec.get("four_bar", {})
        G[18] = 1.0
        if "reference_joint" in fb and "reference_pose_deg" in fb:
            q_ref = np.radians(np.array(fb["reference_pose_deg"], float))
            want = np.array(fb["reference_joint"], float)
            best = None
            for br in (1.0, -1.0):
                G[18] = br
                got = self.point_machine("rocker_joint", q_ref)
                err = float(np.hypot(*(got - want)))
                if best is None or err < best[0]:
                    best = (err, br)
            G[18] = best[1]
            if best[0] > 0.01:
                raise HydrasimError([Diagnostic(
                    f"linkage: the four-bar does not reach the reference rocker joint "
                    f"{list(want)} (closest {best[0] * 1000:.1f} mm away); check rocker/link "
                    "lengths and pins", Location(source))])

    # ------------------------------------------------------------------ geometry
    def point_machine(self, name: str, q) -> np.ndarray:
        """A named point in the machine frame at joint angles q [rad]."""
        G = self.G
        q1, q2, q3 = q
        B0 = G[0:2]
        R1 = lambda v: np.array(K._rot(q1, v[0], v[1]))              # noqa: E731
        R2 = lambda v: np.array(K._rot(q1 + q2, v[0], v[1]))         # noqa: E731
        B1 = B0 + R1((G[4], 0.0))
        if name == "boom_foot":
            return B0.copy()
        if name == "arm_pin":
            return B1
        if name == "bucket_pin":
            return B1 + R2((G[9], 0.0))
        if name == "rocker_joint":
            Rx, Rz, _, _ = K.four_bar_joint(G, q3)
            return B1 + R2((Rx, Rz))
        if name == "tooth_tip":
            x, z, _ = K.tooth_tip(G, np.asarray(q, float))
            return np.array([x, z])
        raise KeyError(name)

    def lengths(self, q):
        """(L, dL/dq): pin-to-pin cylinder lengths [m] and moment arms [m/rad]."""
        return K.cylinder_lengths(self.G, np.asarray(q, float))

    def tip(self, q):
        x, z, J = K.tooth_tip(self.G, np.asarray(q, float))
        return np.array([x, z]), J

    def dynamics(self, q, qd, payload=0.0):
        return K.dynamics(self.G, np.asarray(q, float), np.asarray(qd, float), float(payload))

    def angles(self, L) -> np.ndarray:
        """Joint angles [rad] from cylinder lengths [m], within the joint limits
        (each L_i(q_i) is monotonic there)."""
        from scipy.optimize import brentq      # imported here: scipy.optimize loads slowly
        fns = (K.boom_cylinder, K.arm_cylinder, K.bucket_cylinder)
        q = np.empty(3)
        for i in range(3):
            lo, hi = self.joint_limits[i]
            f = lambda x, i=i: fns[i](self.G, x)[0] - L[i]          # noqa: E731
            a, b = f(lo), f(hi)
            if a * b > 0:
                raise HydrasimError(f"{CYL[i]} cylinder length {L[i]:.4f} m is outside the "
                                    f"range {min(a, b) + L[i]:.4f}..{max(a, b) + L[i]:.4f} m "
                                    "over the joint limits")
            q[i] = brentq(f, lo, hi, xtol=1e-14, rtol=1e-15, maxiter=200)
        return q

    def length_range(self):
        """Cylinder lengths at the joint limits: [[L(lo), L(hi)] per cylinder]."""
        fns = (K.boom_cylinder, K.arm_cylinder, K.bucket_cylinder)
        return np.array([[fns[i](self.G, self.joint_limits[i][k])[0] for k in (0, 1)]
                         for i in range(3)])


#: linkages read, by (path, modification time, size): a calibration or a
#: diagnosis builds a replay of the circuit per log and parameter set (some 200
#: a diagnose round), and reading the excavator's linkage file (its YAML and
#: its units) was 3 of the 19 ms of each build
_READ: dict = {}


def load_linkage(path) -> Linkage:
    """The linkage of a file (a copy of the one read before, while the file is
    unchanged)."""
    path = os.fspath(path)
    try:
        st = os.stat(path)
        key = (os.path.abspath(path), st.st_mtime_ns, st.st_size)
    except OSError as exc:
        raise HydrasimError([Diagnostic(f"cannot read linkage file: {exc.strerror}",
                                        Location(path))]) from None
    if key not in _READ:
        if len(_READ) > 64:
            _READ.clear()
        _READ[key] = _read_linkage(path)
    return copy.deepcopy(_READ[key])      # its users may set parameters over theirs


def _read_linkage(path: str) -> Linkage:
    try:
        with open(path) as f:
            spec = yaml.safe_load(f)
    except OSError as exc:
        raise HydrasimError([Diagnostic(f"cannot read linkage file: {exc.strerror}",
                                        Location(path))]) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        raise HydrasimError([Diagnostic(f"linkage YAML syntax error: {exc}",
                                        Location(path, mark.line + 1 if mark else None))]) from None
    if not isinstance(spec, dict):
        raise HydrasimError([Diagnostic("a linkage file is a YAML mapping", Location(path, 1))])
    return Linkage(spec, path)

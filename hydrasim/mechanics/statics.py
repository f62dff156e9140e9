"""Inverse statics of the attachment: from cylinder forces and joint angles
to the wrench on the bucket at the tooth tip and the pin forces.

Quasi-static balance in joint space (inertia neglected)::

    tau_cyl + g(q) + J^T W = 0,   W = (F_x, F_z, M) on the bucket at the tip
    J = [d(tip)/dq ; 1 1 1]   ->   W = -J^-T (tau_cyl + g(q))

with ``tau_cyl,i = F_i dL_i/dq_i``. Pin forces follow from the force
balance of each body, from the bucket inwards: the rocker/link joint (the
rocker and link are massless two-force members), the bucket (pin B2), the
arm (pin B1), the boom (pin B0). All vectors are in the machine frame.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hydrasim.mechanics import kinematics as K
from hydrasim.mechanics.linkage import Linkage


def _R(phi, v):
    c, s = np.cos(phi), np.sin(phi)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


def _unit(v):
    return v / np.hypot(*v)


@dataclass
class Statics:
    wrench: np.ndarray            # (F_x, F_z, M) on the bucket at the tip [N, N, N m]
    tangential: float             # along the tooth axis [N]
    normal: float                 # perpendicular to it [N]
    pins: dict                    # name -> force on the downstream body at that pin [N]
    forces: dict                  # every force on every body, for balance checks


def cylinder_forces(p_cap, p_rod, area_cap, area_rod, count=1, p_ambient=0.0, area_face=0.0):
    """Net extension force of ``count`` equal cylinders [N] (pressures in one
    reference: gauge with p_ambient = 0, or absolute with the rod face)."""
    return count * (np.asarray(p_cap) * area_cap - np.asarray(p_rod) * area_rod
                    - p_ambient * area_face)


def solve(lk: Linkage, q, F_cyl, payload: float = 0.0, tooth_angle: float = 0.0) -> Statics:
    """Inverse statics at one pose (see module docstring); ``tooth_angle``
    [rad] is the tooth axis in the bucket frame."""
    G = lk.G
    q = np.asarray(q, float)
    F = np.asarray(F_cyl, float)
    W = tip_wrench(lk, q, F, payload)
    phi1, phi2 = q[0], q[0] + q[1]
    phi3 = phi2 + q[2]
    grav = np.array([0.0, -G[38]])
    B0 = G[0:2].copy()
    B1 = B0 + _R(phi1, (G[4], 0.0))
    B2 = B1 + _R(phi2, (G[9], 0.0))
    tip = B2 + _R(phi3, G[19:21])
    # four-bar joint R: cylinder + rocker + link forces balance
    Rx, Rz, _, _ = K.four_bar_joint(G, q[2])
    R = B1 + _R(phi2, (Rx, Rz))
    P = B1 + _R(phi2, G[14:16])
    Kp = B2 + _R(phi3, G[21:23])
    C3 = B1 + _R(phi2, G[12:14])
    u3, u_rk, u_lk = _unit(R - C3), _unit(R - P), _unit(R - Kp)
    f_r, f_l = np.linalg.solve(np.column_stack([u_rk, u_lk]), -F[2] * u3)
    on_K = -f_l * u_lk                       # link on the bucket
    on_P = -f_r * u_rk                       # rocker on the arm
    m3 = G[31] + payload
    c3 = B2 + _R(phi3, G[32:34])
    W_f = W[:2]
    F_B2 = -(on_K + m3 * grav + W_f)        # arm on the bucket at B2
    # arm: bucket reaction, rocker pivot, bucket cylinder base, arm cylinder rod, gravity
    C2b = B0 + _R(phi1, G[7:9])              # arm cylinder base (on the boom)
    A2 = B1 + _R(phi2, G[10:12])             # arm cylinder rod pin (on the arm)
    u2 = _unit(A2 - C2b)
    c2 = B1 + _R(phi2, G[28:30])
    on_arm = {"B2": -F_B2, "rocker": on_P, "bucket_cyl_base": -F[2] * u3,
              "arm_cyl": F[1] * u2, "gravity": G[27] * grav}
    F_B1 = -sum(on_arm.values())
    # boom: arm reaction, arm cylinder base, boom cylinder rod, gravity
    C1 = G[2:4].copy()
    A1 = B0 + _R(phi1, G[5:7])
    u1 = _unit(A1 - C1)
    c1 = B0 + _R(phi1, G[24:26])
    on_boom = {"B1": -F_B1, "arm_cyl_base": -F[1] * u2, "boom_cyl": F[0] * u1,
               "gravity": G[23] * grav}
    F_B0 = -sum(on_boom.values())
    t_dir = _R(phi3 + tooth_angle, (1.0, 0.0))
    n_dir = np.array([-t_dir[1], t_dir[0]])
    forces = {
        "bucket": {"K": (Kp, on_K), "gravity": (c3, m3 * grav), "tip": (tip, W_f),
                   "B2": (B2, F_B2), "moment": W[2]},
        "arm": {"B2": (B2, -F_B2), "rocker": (P, on_P), "bucket_cyl_base": (C3, -F[2] * u3),
                "arm_cyl": (A2, F[1] * u2), "gravity": (c2, G[27] * grav), "B1": (B1, F_B1),
                "moment": -W[2] * 0.0},
        "boom": {"B1": (B1, -F_B1), "arm_cyl_base": (C2b, -F[1] * u2),
                 "boom_cyl": (A1, F[0] * u1), "gravity": (c1, G[23] * grav), "B0": (B0, F_B0),
                 "moment": 0.0},
    }
    return Statics(W, float(W_f @ t_dir), float(W_f @ n_dir),
                   {"B0": F_B0, "B1": F_B1, "B2": F_B2}, forces)


def moment_residuals(st: Statics) -> dict:
    """Sum of moments (about the origin) of all forces on each body: zero
    when the joint-space balance and the pin forces agree."""
    out = {}
    for body, fs in st.forces.items():
        m = fs.get("moment", 0.0)
        for key, val in fs.items():
            if key == "moment":
                continue
            (x, z), (fx, fz) = val
            m += x * fz - z * fx
        out[body] = m
    return out


def tip_wrench(lk: Linkage, q, F_cyl, payload: float = 0.0, qd=None, qdd=None) -> np.ndarray:
    """The wrench (F_x, F_z, M) on the bucket at the tip [N, N, N m] that
    balances the cylinder forces ``F_cyl`` [N] at pose ``q`` [rad]: with the
    joint rates ``qd`` [rad/s] and accelerations ``qdd`` [rad/s^2] the
    linkage's inverse dynamics (the forward model's equations of motion
    ``M qdd + h = g + tau_cyl + J^T W``, the payload in the bucket's mass),
    without them the statics above (``qdd = h = 0``)::

        W = -J^-T (tau_cyl + g(q) - M(q) qdd - h(q, qd))
    """
    q = np.asarray(q, float)
    L, dL = lk.lengths(q)
    if qd is None:
        _, _, g = lk.dynamics(q, np.zeros(3), payload)
        rhs = np.asarray(F_cyl, float) * dL + g
    else:
        M, h, g = lk.dynamics(q, np.asarray(qd, float), payload)
        rhs = np.asarray(F_cyl, float) * dL + g - M @ np.asarray(qdd, float) - h
    _, Jt = lk.tip(q)
    return -np.linalg.solve(np.vstack([Jt, np.ones(3)]).T, rhs)


def from_log(lk: Linkage, log, cylinders: dict, payload: float = 0.0, tooth_angle: float = 0.0):
    """Tip wrench and pin forces over a log by the statics (inertia and
    friction left out; :func:`hydrasim.soil.dig.from_log` reads the tip wrench
    by the inverse dynamics). ``cylinders``: for 'boom', 'arm', 'bucket':
    (area_cap, area_rod, count) [m^2]; gauge pressures from the columns
    ``<j>_cyl.p_cap`` / ``p_rod``, angles from ``<j>.angle``."""
    n = len(log.t)
    out = {k: np.full(n, np.nan) for k in ("Fx", "Fz", "M", "F_t", "F_n", "B0", "B1", "B2")}
    joints = ("boom", "arm", "bucket")
    q = np.column_stack([log.column(f"{j}.angle") for j in joints])
    F = np.column_stack([cylinder_forces(log.column(f"{j}_cyl.p_cap"), log.column(f"{j}_cyl.p_rod"),
                                         *cylinders[j]) for j in joints])
    for k in range(n):
        if not (np.all(np.isfinite(q[k])) and np.all(np.isfinite(F[k]))):
            continue
        st = solve(lk, q[k], F[k], payload, tooth_angle)
        out["Fx"][k], out["Fz"][k], out["M"][k] = st.wrench
        out["F_t"][k], out["F_n"][k] = st.tangential, st.normal
        for p in ("B0", "B1", "B2"):
            out[p][k] = float(np.hypot(*st.pins[p]))
    return out

"""The excavator attachment as a circuit component: boom, arm and bucket
joints driven by their cylinders."""
from __future__ import annotations

import math
import os

import numpy as np
from numba import njit

from hydrasim.components.base import (SIGNAL_IN, SIGNAL_OUT, TRANSLATIONAL, Component, Output,
                                      Param, Port, State, register)
from hydrasim.mechanics import kinematics as K
from hydrasim.mechanics.kinematics import NG

JOINTS = ("boom", "arm", "bucket")


@njit(cache=True, inline="always")
def linkage_pose_kernel(t, y, yp, res, w, P, I):
    """Cylinder positions and speeds from the joint state (runs first: the
    linkage drives its cylinder nodes)."""
    s = I[13]
    o = I[14]
    G = P[:NG]
    q = y[s:s + 3]
    qd = y[s + 3:s + 6]
    L, J = K.cylinder_lengths(G, q)
    for j in range(3):
        n = I[j]
        if n >= 0:
            w[n] = L[j] - G[35 + j]
            w[n + 1] = J[j] * qd[j]
        w[o + j] = q[j]
        w[o + 3 + j] = L[j]
        w[o + 9 + j] = J[j]          # moment arm, reused by the dynamics kernel
    x, z, Jt = K.tooth_tip(G, q)
    w[I[5]] = x
    w[I[6]] = z
    w[I[7]] = Jt[0, 0] * qd[0] + Jt[0, 1] * qd[1] + Jt[0, 2] * qd[2]
    w[I[8]] = Jt[1, 0] * qd[0] + Jt[1, 1] * qd[1] + Jt[1, 2] * qd[2]
    w[I[9]] = q[0] + q[1] + q[2]
    w[I[12]] = qd[0] + qd[1] + qd[2]


@njit(cache=True, inline="always")
def linkage_dynamics_kernel(t, y, yp, res, w, P, I):
    """M(q) qdd + h(q, qd) = g(q) + J^T F - c qd (runs last: reads the forces
    the cylinders put on their nodes)."""
    s = I[13]
    o = I[14]
    G = P[:NG]
    damping = P[NG:NG + 3]
    payload = P[NG + 3] if I[10] < 0 else max(w[I[10]], 0.0)
    fx = P[NG + 4] if I[3] < 0 else w[I[3]]
    fz = P[NG + 5] if I[4] < 0 else w[I[4]]
    m_tip = P[NG + 6] if I[11] < 0 else w[I[11]]
    q = y[s:s + 3]
    qd = y[s + 3:s + 6]
    qdd = yp[s + 3:s + 6]
    J = w[o + 9:o + 12]              # moment arms from the pose kernel (same call)
    M, h, g = K.dynamics(G, q, qd, payload)
    _, _, Jt = K.tooth_tip(G, q)
    for j in range(3):
        n = I[j]
        f = 0.0
        if n >= 0:
            f = w[n + 2]
            M[j, j] += w[n + 3] * J[j] * J[j]      # piston masses on the node
        res[s + j] = yp[s + j] - qd[j]
        acc = 0.0
        for k in range(3):
            acc += M[j, k] * qdd[k]
        tau = f * J[j]
        # a pure moment on the bucket turns its absolute angle q0 + q1 + q2:
        # it acts on every joint alike
        tau_tip = Jt[0, j] * fx + Jt[1, j] * fz + m_tip
        res[s + 3 + j] = acc + h[j] - g[j] - tau - tau_tip + damping[j] * qd[j]
        w[o + 6 + j] = tau


@register
class ExcavatorLinkage(Component):
    """Planar boom / arm / bucket linkage with the bucket four-bar, coupled
    to its three cylinders.

    Ports: ``tip_fx``, ``tip_fz`` (signal in, N, optional: an external force
    on the bucket at the tooth tip, e.g. from the soil); ``tip_m`` (signal
    in, N m, optional: an external moment on the bucket, counter-clockwise
    positive, e.g. the soil's resistance to the bucket's turning); ``payload``
    (signal in, kg, optional: mass carried in the bucket); ``tip_x``,
    ``tip_z`` [m], ``tip_vx``, ``tip_vz`` [m/s], ``bucket_abs`` [rad]
    (signal out: tooth tip position and velocity in the machine frame, the
    bucket's absolute angle); ``bucket_rate`` (signal out, rad/s: d/dt of
    ``bucket_abs``); ``boom_cyl``,
    ``arm_cyl``, ``bucket_cyl`` (translational): join
    each to the rod port of its cylinder(s). The linkage drives these nodes:
    a cylinder's position is ``x = L_i(q_i) - L_retracted,i`` and its
    velocity ``v = (dL_i/dq_i) qd_i``; the force the cylinders put on the
    node acts back on the joint by virtual work.
    States: ``q_boom``, ``q_arm``, ``q_bucket`` [rad] (joint angles as in
    the datasheet) and ``w_boom``, ``w_arm``, ``w_bucket`` [rad/s],
    differential.
    Parameters: ``file``: linkage YAML (hinge points in link frames, masses,
    centres of mass, inertias, four-bar, cylinder lengths; relative to the
    circuit file); ``boom_angle_init``, ``arm_angle_init``,
    ``bucket_angle_init`` [rad]; ``joint_damping`` [N m s/rad] per joint
    (0); ``payload`` [kg] in the bucket at its centre of mass (0; the
    ``payload`` signal input replaces it when connected, e.g. from a
    ``fee_soil``);
    ``tip_force_x``, ``tip_force_z`` [N] (0) when the tip ports are free;
    ``tip_moment`` [N m] (0) when ``tip_m`` is free.
    Equations::

        L_i = |pin_rod,i(q_i) - pin_base,i|        (bucket: through the four-bar)
        x_i = L_i - L_retracted,i,   v_i = (dL_i/dq_i) qd_i
        M(q) qdd + h(q, qd) = g(q) + diag(dL/dq) F + J_tip^T F_tip + M_tip (1, 1, 1) - c qd
        M = sum_k m_k J_k^T J_k + I_k Jw_k^T Jw_k (+ piston masses (dL/dq)^2)

    with ``F_i`` the sum of forces on cylinder node i (extension positive),
    ``h`` the centripetal and Coriolis forces, ``g`` gravity.
    Outputs: ``boom_angle``, ``arm_angle``, ``bucket_angle`` [rad];
    ``boom_cyl_length``, ``arm_cyl_length``, ``bucket_cyl_length`` [m]
    (pin to pin);
    ``tau_boom``, ``tau_arm``, ``tau_bucket`` [N*m] (cylinder torques);
    ``boom_moment_arm``, ``arm_moment_arm``, ``bucket_moment_arm`` [m/rad]
    (dL/dq of each cylinder).
    """
    type_name = "excavator_linkage"
    ports = (Port("boom_cyl", TRANSLATIONAL, "boom cylinder rod"),
             Port("arm_cyl", TRANSLATIONAL, "arm cylinder rod"),
             Port("bucket_cyl", TRANSLATIONAL, "bucket cylinder rod"),
             Port("tip_fx", SIGNAL_IN, "external force at the tooth tip, x [N]", "tip_force_x"),
             Port("tip_fz", SIGNAL_IN, "external force at the tooth tip, z [N]", "tip_force_z"),
             Port("tip_x", SIGNAL_OUT, "tooth tip x, machine frame [m]"),
             Port("tip_z", SIGNAL_OUT, "tooth tip z, machine frame [m]"),
             Port("tip_vx", SIGNAL_OUT, "tooth tip velocity x [m/s]"),
             Port("tip_vz", SIGNAL_OUT, "tooth tip velocity z [m/s]"),
             Port("bucket_abs", SIGNAL_OUT, "bucket x axis from the horizontal [rad]"),
             Port("payload", SIGNAL_IN, "mass carried in the bucket [kg]", "payload"),
             Port("tip_m", SIGNAL_IN, "external moment on the bucket, counter-clockwise [N m]",
                  "tip_moment"),
             Port("bucket_rate", SIGNAL_OUT, "the bucket's absolute rotation rate [rad/s]"))
    params = (Param("file", "", None, "linkage YAML file", kind="str"),
              Param("boom_angle_init", "rad", 0.0, "initial boom angle"),
              Param("arm_angle_init", "rad", -1.5, "initial arm angle"),
              Param("bucket_angle_init", "rad", -1.5, "initial bucket angle"),
              Param("joint_damping", "N*m*s/rad", [0.0, 0.0, 0.0], "viscous joint damping",
                    "nonnegative", "table"),
              Param("payload", "kg", 0.0, "payload in the bucket", "nonnegative"),
              Param("tip_force_x", "N", 0.0, "external tip force x when tip_fx is free"),
              Param("tip_force_z", "N", 0.0, "external tip force z when tip_fz is free"),
              Param("tip_moment", "N*m", 0.0, "external moment on the bucket when tip_m is "
                    "free"))
    states = (State("q_boom", "rad", "diff", 1.0, "boom angle"),
              State("q_arm", "rad", "diff", 1.0, "arm angle"),
              State("q_bucket", "rad", "diff", 1.0, "bucket angle"),
              State("w_boom", "rad/s", "diff", 1.0, "boom angular speed"),
              State("w_arm", "rad/s", "diff", 1.0, "arm angular speed"),
              State("w_bucket", "rad/s", "diff", 1.0, "bucket angular speed"))
    outputs = tuple([Output(f"{j}_angle", "rad") for j in JOINTS]
                    + [Output(f"{j}_cyl_length", "m") for j in JOINTS]
                    + [Output(f"tau_{j}", "N*m") for j in JOINTS]
                    + [Output(f"{j}_moment_arm", "m/rad") for j in JOINTS])
    drives = ("boom_cyl", "arm_cyl", "bucket_cyl")
    free_to_ground = ("boom_cyl", "arm_cyl", "bucket_cyl")
    kernel = linkage_pose_kernel
    post_kernel = linkage_dynamics_kernel
    post_inputs = ("tip_fx", "tip_fz", "payload", "tip_m")
    # dq/dt = w reads only the joint state; joint j's equation of motion reads
    # the force of its own cylinder, the tip force and moment and the payload
    row_ports = {**{f"q_{j}": () for j in JOINTS},
                 **{f"w_{j}": (f"{j}_cyl", "tip_fx", "tip_fz", "payload", "tip_m")
                    for j in JOINTS}}
    linkage = None

    def bind(self, base_dir: str | None) -> list[tuple[str, str]]:
        """Load the linkage file (relative to the circuit's folder)."""
        from hydrasim.errors import HydrasimError
        from hydrasim.mechanics import load_linkage
        path = self["file"]
        if base_dir and not os.path.isabs(path):
            path = os.path.normpath(os.path.join(base_dir, path))
        try:
            self.linkage = load_linkage(path)
        except HydrasimError as exc:
            return [("file", str(exc))]
        q0 = self.q_init()
        for i, (lo, hi) in enumerate(self.linkage.joint_limits):
            if not lo - 1e-9 <= q0[i] <= hi + 1e-9:
                return [(f"{JOINTS[i]}_angle_init",
                         f"{JOINTS[i]}_angle_init {math.degrees(q0[i]):.2f} deg is outside the "
                         f"joint range {math.degrees(lo):.2f}..{math.degrees(hi):.2f} deg")]
        return []

    def validate(self):
        if self["joint_damping"].size != 3:
            return [("joint_damping", "joint_damping takes three values (boom, arm, bucket)")]
        return []

    def q_init(self) -> np.ndarray:
        return np.array([self["boom_angle_init"], self["arm_angle_init"],
                         self["bucket_angle_init"]])

    def initial_states(self, fluid):
        return list(self.q_init()) + [0.0, 0.0, 0.0]

    def pack(self, fluid):
        if self.linkage is None:
            raise RuntimeError(f"linkage {self.name!r}: file not loaded (bind() not called)")
        return list(self.linkage.G) + list(self["joint_damping"]) + [
            self["payload"], self["tip_force_x"], self["tip_force_z"], self["tip_moment"]]

"""A surrogate forward model of an AutoDig excavator: the actuator networks
in place of the hydraulics, with the circuit's own linkage kinematics, soil
model and controller.

Per step of the networks' dt (explicit, quasi-static)::

    x, z, J = tip(q);  (v_x, v_z) = J qd
    soil:     F_tip, payload, depth, dV_s/dt      (fee_soil's kernel, as in the DAE)
    loads:    F_i = -(g_i(q, payload) + (J^T F_tip)_i) / (n_i dL_i/dq_i)
              (hydrasim.surrogate.loads: the force that holds joint i against
              gravity and the soil; n_i cylinders on the joint; the networks
              must be trained on the same load, ``model_sequence(...,
              load="static")``)
    control:  u = AutoDig(tip_z, bucket_abs, F_arm, x_arm, depth)   (autodig's kernel)
    networks: v_i = net_i(u_i(t - d_i), F_i(t - d_i), v_i(t - dt))
    joints:   qd_i = v_i / (dL_i/dq_i),  q_i += qd_i dt   (held inside the joint limits)

The soil and controller kernels are the compiled ones of the circuit's
components, called on their own small work vectors, so the surrogate digs
with exactly the laws the DAE uses; their states (swept volume; phase,
filtered force, time clear of the ground) advance by explicit Euler steps of
the derivatives those kernels give. What the surrogate leaves out: the
hydraulics (pressures, valves, pumps: the networks stand for them) and the
linkage's inertia (loads are static), and a soil's turning resistance
(``rotation_damping``: the soil kernel's bucket rate is left free at 0). Its energy is the cylinders'
mechanical work ``int sum n_i |F_i v_i| dt``, not the pumps' shaft energy.
"""
from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass

import numpy as np
from numba import njit

from hydrasim.circuit import Circuit
from hydrasim.components.autodig import autodig_kernel
from hydrasim.components.soil import soil_kernel
from hydrasim.errors import HydrasimError
from hydrasim.mechanics import kinematics as K
from hydrasim.planning.action import DigAction, DigSite, Unreachable, start_pose
from hydrasim.planning.outcome import CLEAR_TIME, STUCK_DEPTH, STUCK_SPEED
from hydrasim.surrogate.data import JOINTS
from hydrasim.surrogate.loads import cylinders_per_joint, static_loads
from hydrasim.surrogate.net import ActuatorNet


@dataclass
class SurrogateDig:
    """What a surrogate dig did (SI)."""
    feasible: bool
    reason: str
    volume: float
    time: float
    work: float                   # J, cylinders' mechanical work
    stuck: float
    max_depth: float
    wall: float
    trace: dict


@njit(cache=True)
def _dig_loop(G, lims, P_s, P_c, W, scales, delays, n_cyl, q0, dt, n, hidden, a_cap,
              clear_time, stuck_depth, stuck_speed):
    """The surrogate dig, step by step (see the module docstring). Returns
    (steps, out of the ground, swept volume, work, stuck time, max depth) and
    the traces: tip x, tip z, depth, velocities, commands, loads."""
    w_s = np.zeros(13)
    w_c = np.zeros(12)
    # the soil's ports (tip x, z, vx, vz, bucket angle in; fx, fz, payload, depth,
    # bucket rate in (free: the surrogate's loads are static, no turning), moment
    # out), its state, its outputs
    I_s = np.array([0, 1, 2, 3, 4, 5, 6, 7, 8, -1, 9, 0, 10], np.int64)
    I_c = np.array([0, 1, 2, 3, 4, 5, 6, 7, 8, 0, 9], np.int64)
    y_s, res_s, yp_s = np.zeros(1), np.zeros(1), np.zeros(1)
    y_c, res_c, yp_c = np.zeros(3), np.zeros(3), np.zeros(3)
    tau_phase, tau_f = P_c[15], P_c[17]
    q = q0.copy()
    qd = np.zeros(3)
    v = np.zeros(3)
    hist_u = np.zeros((n + 1, 3))
    hist_f = np.zeros((n + 1, 3))
    tx, tz, dep = np.zeros(n), np.zeros(n), np.zeros(n)
    vs, us, fs = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))
    work = 0.0
    stuck = 0.0
    max_depth = 0.0
    out = False
    t = 0.0
    k = 0
    while k < n:
        L, dLdq = K.cylinder_lengths(G, q)
        x, z, J = K.tooth_tip(G, q)
        vx = J[0, 0] * qd[0] + J[0, 1] * qd[1] + J[0, 2] * qd[2]
        vz = J[1, 0] * qd[0] + J[1, 1] * qd[1] + J[1, 2] * qd[2]
        bucket = q[0] + q[1] + q[2]
        w_s[0] = x
        w_s[1] = z
        w_s[2] = vx
        w_s[3] = vz
        w_s[4] = bucket
        soil_kernel(t, y_s, yp_s, res_s, w_s, P_s, I_s)
        depth = w_s[8]
        force = static_loads(G, q, w_s[5], w_s[6], w_s[7], n_cyl)
        # the controller sees the arm force as its chamber pressures would give it
        w_c[0] = z
        w_c[1] = bucket
        w_c[2] = force[1] / a_cap
        w_c[3] = 0.0
        w_c[4] = L[1] - G[36]
        w_c[5] = depth
        autodig_kernel(t, y_c, yp_c, res_c, w_c, P_c, I_c)
        for i in range(3):
            hist_u[k, i] = w_c[6 + i]
            hist_f[k, i] = force[i]
            kk = max(k - delays[i], 0)
            a0 = hist_u[kk, i] / scales[i, 0]
            a1 = hist_f[kk, i] / scales[i, 1]
            a2 = v[i] / scales[i, 2]
            acc = W[i, 5 * hidden]
            for h in range(hidden):
                acc += W[i, 4 * hidden + h] * math.tanh(
                    W[i, 3 * hidden + h] + W[i, 3 * h] * a0 + W[i, 3 * h + 1] * a1
                    + W[i, 3 * h + 2] * a2)
            v[i] = scales[i, 2] * acc
        for i in range(3):
            qd[i] = v[i] / dLdq[i]
            q[i] = min(max(q[i] + qd[i] * dt, lims[i, 0]), lims[i, 1])
        # explicit Euler on the kernels' derivatives (their residuals at y' = 0)
        y_s[0] -= res_s[0] * dt
        y_c[0] -= res_c[0] / tau_phase * dt
        y_c[1] -= res_c[1] / tau_f * dt
        y_c[2] -= res_c[2] * dt
        for i in range(3):
            work += n_cyl[i] * abs(force[i] * v[i]) * dt
        if depth > stuck_depth and y_c[0] < 0.5 and math.hypot(vx, vz) < stuck_speed:
            stuck += dt
        max_depth = max(max_depth, depth)
        tx[k] = x
        tz[k] = z
        dep[k] = depth
        for i in range(3):
            vs[k, i] = v[i]
            us[k, i] = w_c[6 + i]
            fs[k, i] = force[i]
        t += dt
        k += 1
        if y_c[2] >= clear_time:
            out = True
            break
    return k, out, y_s[0], work, stuck, max_depth, tx, tz, dep, vs, us, fs


class SurrogateExcavator:
    """The surrogate of an AutoDig circuit with trained actuator networks
    (one per joint, all at one dt)."""

    def __init__(self, circuit: Circuit, nets: dict[str, ActuatorNet], site: DigSite = DigSite()):
        site.check(circuit)
        missing = [j for j in JOINTS if j not in nets]
        if missing:
            raise HydrasimError(f"the surrogate needs a network for every joint; missing: "
                                f"{', '.join(missing)}")
        dts = {round(n.dt, 12) for n in nets.values()}
        if len(dts) != 1:
            raise HydrasimError("the actuator networks were trained at different steps")
        if len({n.hidden for n in nets.values()}) != 1:
            raise HydrasimError("the actuator networks must have one hidden size")
        self.circuit, self.nets, self.site = circuit, nets, site
        self.dt = dts.pop()
        self.n_cyl = cylinders_per_joint(circuit, site.linkage)

    def dig(self, action: DigAction, t_max: float = 8.0) -> SurrogateDig:
        """One candidate dig until the bucket is out of the ground (or t_max)."""
        t0 = time.perf_counter()
        site, c = self.site, self.circuit
        att = c.component(site.linkage)
        surface = site.surface(c, action.start_x)
        try:
            q0 = start_pose(att.linkage, action.start_x, surface + action.clearance,
                            action.bucket_angle)
        except Unreachable as exc:
            return SurrogateDig(False, f"unreachable: {exc}", math.nan, math.nan, math.nan,
                                math.nan, math.nan, time.perf_counter() - t0, {})
        # the controller as the action sets it (a copy of its values, not of the circuit)
        ctrl = copy.copy(c.component(site.controller))
        ctrl.values = dict(ctrl.values, dig_z=surface - action.depth,
                           force_ref=action.force_ref, **dict(action.settings))
        soil = c.component(site.soil)
        nets = [self.nets[j] for j in JOINTS]
        W = np.array([n.weights for n in nets])
        scales = np.array([[n.scale_u, n.scale_f, n.scale_v] for n in nets])
        delays = np.array([n.delay for n in nets], np.int64)
        k, out, volume, work, stuck, max_depth, tx, tz, dep, vs, us, fs = _dig_loop(
            att.linkage.G, np.asarray(att.linkage.joint_limits, float),
            np.array(soil.pack(c.fluid), float), np.array(ctrl.pack(c.fluid), float), W,
            scales, delays, self.n_cyl, q0, self.dt,
            int(round(t_max / self.dt)), nets[0].hidden, math.pi / 4 * ctrl["arm_bore"] ** 2,
            CLEAR_TIME, STUCK_DEPTH, STUCK_SPEED)
        trace = {"t": np.arange(1, k + 1) * self.dt, "tip_x": tx[:k], "tip_z": tz[:k],
                 "depth": dep[:k], "v": vs[:k], "command": us[:k], "load": fs[:k]}
        reason = "" if out else f"not out of the ground within {t_max:g} s"
        return SurrogateDig(bool(out), reason, float(volume), k * self.dt, float(work),
                            float(stuck), float(max_depth), time.perf_counter() - t0, trace)

"""Mechanical loads: translational mass, spring, damper, force; rotational
inertia, friction, torque.

A mechanical node holds a position x [m] (or angle [rad]) and velocity v
[m/s] (or speed [rad/s]); components add forces (torques) and masses
(inertias) to it::

    dx/dt = v,      (sum m) dv/dt = sum F       (sum m = 0: algebraic)

A two-port element whose port ``b`` is left free is fixed to ground there.
"""
from __future__ import annotations

import math

from numba import njit

from hydrasim.components.base import (ROTATIONAL, SIGNAL_IN, TRANSLATIONAL, Component, Output,
                                      Param, Port, register)
from hydrasim.numerics import end_stop_force


@njit(cache=True, inline="always")
def mass_kernel(t, y, yp, res, w, P, I):
    n = I[0]
    o = I[2]
    m, g, b, x_min, x_max, k_s, c_s = P[0], P[1], P[2], P[3], P[4], P[5], P[6]
    x = w[n]
    v = w[n + 1]
    f = m * g - b * v
    if k_s > 0.0:
        f += end_stop_force(x, v, x_min, x_max, k_s, c_s, 1e-7)
    w[n + 2] += f
    w[n + 3] += m
    w[o] = x
    w[o + 1] = v


@register
class Mass(Component):
    """Translational mass with gravity, viscous friction and optional stops.

    Ports: ``port`` (translational).
    Parameters: ``mass`` m [kg]; ``gravity`` g_x [m/s^2]: acceleration of
    gravity along +x (``-9.81`` when +x points up; 0); ``viscous_friction``
    b [N s/m]; ``x_min``, ``x_max`` [m] stops (optional) with
    ``stop_stiffness`` [N/m] (1e9) and ``stop_damping`` [N s/m] (1e5);
    ``x_init`` [m], ``v_init`` [m/s].
    Equations (contribution to its node)::

        m dv/dt += m g_x - b v + F_stop(x, v)

    Outputs: ``x`` [m], ``v`` [m/s].
    """
    type_name = "mass"
    ports = (Port("port", TRANSLATIONAL),)
    params = (Param("mass", "kg", None, "mass", "positive"),
              Param("gravity", "m/s^2", 0.0, "gravity along +x"),
              Param("viscous_friction", "N*s/m", 0.0, "viscous friction", "nonnegative"),
              Param("x_min", "m", float("-inf"), "lower stop"),
              Param("x_max", "m", float("inf"), "upper stop"),
              Param("stop_stiffness", "N/m", 1e9, "stop stiffness", "positive"),
              Param("stop_damping", "N*s/m", 1e5, "stop damping", "nonnegative"),
              Param("x_init", "m", float("nan"), "initial position"),
              Param("v_init", "m/s", float("nan"), "initial velocity"))
    outputs = (Output("x", "m"), Output("v", "m/s"))
    capacitive = ("port",)
    kernel = mass_kernel

    def node_initial(self):
        d = {}
        if not math.isnan(self["x_init"]):
            d["x"] = self["x_init"]
        if not math.isnan(self["v_init"]):
            d["v"] = self["v_init"]
        return {"port": d} if d else {}

    def pack(self, fluid):
        stops = math.isfinite(self["x_min"]) or math.isfinite(self["x_max"])
        return [self["mass"], self["gravity"], self["viscous_friction"],
                self["x_min"] if math.isfinite(self["x_min"]) else -1e30,
                self["x_max"] if math.isfinite(self["x_max"]) else 1e30,
                self["stop_stiffness"] if stops else 0.0, self["stop_damping"]]


@njit(cache=True, inline="always")
def spring_damper_kernel(t, y, yp, res, w, P, I):
    a = I[0]
    b = I[1]
    o = I[3]
    k, c, x0 = P[0], P[1], P[2]
    xa = w[a]
    va = w[a + 1]
    xb = 0.0
    vb = 0.0
    if b >= 0:
        xb = w[b]
        vb = w[b + 1]
    f = k * (xa - xb - x0) + c * (va - vb)      # tension-positive force of the element
    w[a + 2] -= f
    if b >= 0:
        w[b + 2] += f
    w[o] = f


class _SpringDamper(Component):
    kernel = spring_damper_kernel

    def pack(self, fluid):
        return [self.values.get("stiffness", 0.0), self.values.get("damping", 0.0),
                self.values.get("x0", 0.0)]


@register
class Spring(_SpringDamper):
    """Linear spring between ports ``a`` and ``b`` (``b`` free: ground).

    Ports: ``a``, ``b`` (translational). Parameters: ``stiffness`` k [N/m],
    ``x0`` [m] (free length offset, 0). Equations: ``F = k (x_a - x_b - x0)``
    pulls ``a`` back and ``b`` forward. Outputs: ``force`` [N].
    """
    type_name = "spring"
    ports = (Port("a", TRANSLATIONAL), Port("b", TRANSLATIONAL, "ground if free"))
    params = (Param("stiffness", "N/m", None, "stiffness", "nonnegative"),
              Param("x0", "m", 0.0, "deflection-free offset x_a - x_b"))
    outputs = (Output("force", "N", "spring force (tension positive)"),)
    free_to_ground = ("b",)


@register
class Damper(_SpringDamper):
    """Linear viscous damper between ports ``a`` and ``b`` (``b`` free: ground).

    Ports: ``a``, ``b`` (translational). Parameters: ``damping`` c [N s/m].
    Equations: ``F = c (v_a - v_b)``. Outputs: ``force`` [N].
    """
    type_name = "damper"
    ports = (Port("a", TRANSLATIONAL), Port("b", TRANSLATIONAL, "ground if free"))
    params = (Param("damping", "N*s/m", None, "damping", "nonnegative"),)
    outputs = (Output("force", "N", "damper force"),)
    free_to_ground = ("b",)


@njit(cache=True, inline="always")
def force_source_kernel(t, y, yp, res, w, P, I):
    n = I[0]
    u = I[1]
    o = I[3]
    f = P[0] if u < 0 else w[u]
    w[n + 2] += f
    w[o] = f


@register
class ForceSource(Component):
    """External force on a translational node (positive along +x).

    Ports: ``port`` (translational), ``f_set`` (signal in, N, optional).
    Parameters: ``force`` [N] (0), used when ``f_set`` is free.
    Equations: ``F_node += f_set``. Outputs: ``force`` [N].
    """
    type_name = "force_source"
    ports = (Port("port", TRANSLATIONAL), Port("f_set", SIGNAL_IN, "force [N]", "force"))
    params = (Param("force", "N", 0.0, "force along +x"),)
    outputs = (Output("force", "N"),)
    kernel = force_source_kernel

    def pack(self, fluid):
        return [self["force"]]


@register
class Inertia(Component):
    """Rotational inertia with viscous friction.

    Ports: ``port`` (rotational). Parameters: ``inertia`` J [kg m^2],
    ``viscous_friction`` b [N m s/rad] (0), ``speed_init`` [rad/s].
    Equations: ``J domega/dt += -b omega``. Outputs: ``angle`` [rad],
    ``speed`` [rad/s].
    """
    type_name = "inertia"
    ports = (Port("port", ROTATIONAL),)
    params = (Param("inertia", "kg*m^2", None, "inertia", "positive"),
              Param("viscous_friction", "N*m*s/rad", 0.0, "viscous friction", "nonnegative"),
              Param("speed_init", "rad/s", float("nan"), "initial speed"))
    outputs = (Output("angle", "rad"), Output("speed", "rad/s"))
    capacitive = ("port",)
    kernel = mass_kernel

    def node_initial(self):
        return {} if math.isnan(self["speed_init"]) else {"port": {"v": self["speed_init"]}}

    def pack(self, fluid):
        return [self["inertia"], 0.0, self["viscous_friction"], -1e30, 1e30, 0.0, 0.0]


@njit(cache=True, inline="always")
def rotational_friction_kernel(t, y, yp, res, w, P, I):
    n = I[0]
    o = I[2]
    b, t_c, w_eps = P[0], P[1], P[2]
    om = w[n + 1]
    tq = b * om + t_c * math.tanh(om / w_eps)
    w[n + 2] -= tq
    w[o] = tq


@register
class RotationalFriction(Component):
    """Viscous + Coulomb friction on a rotational node.

    Ports: ``port`` (rotational). Parameters: ``viscous_friction`` b
    [N m s/rad] (0), ``coulomb_torque`` T_c [N m] (0), ``smoothing``
    [rad/s] (0.01). Equations: ``T = b omega + T_c tanh(omega/eps)``
    opposing the motion. Outputs: ``torque`` [N*m].
    """
    type_name = "rotational_friction"
    ports = (Port("port", ROTATIONAL),)
    params = (Param("viscous_friction", "N*m*s/rad", 0.0, "viscous", "nonnegative"),
              Param("coulomb_torque", "N*m", 0.0, "Coulomb torque", "nonnegative"),
              Param("smoothing", "rad/s", 0.01, "tanh width", "positive"))
    outputs = (Output("torque", "N*m", "friction torque"),)
    kernel = rotational_friction_kernel

    def pack(self, fluid):
        return [self["viscous_friction"], self["coulomb_torque"], self["smoothing"]]


@register
class TorqueSource(Component):
    """External (load) torque on a rotational node, positive along +angle;
    a load that resists a motor turning forward is negative.

    Ports: ``port`` (rotational), ``t_set`` (signal in, N m, optional).
    Parameters: ``torque`` [N m] (0), used when ``t_set`` is free.
    Equations: ``T_node += t_set``. Outputs: ``torque`` [N*m].
    """
    type_name = "torque_source"
    ports = (Port("port", ROTATIONAL), Port("t_set", SIGNAL_IN, "torque [N m]", "torque"))
    params = (Param("torque", "N*m", 0.0, "torque along +angle"),)
    outputs = (Output("torque", "N*m"),)
    kernel = force_source_kernel

    def pack(self, fluid):
        return [self["torque"]]

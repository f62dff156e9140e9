"""Fixed-displacement pump and hydraulic motor."""
from __future__ import annotations

from numba import njit

from hydrasim.components.base import (HYDRAULIC, ROTATIONAL, SIGNAL_IN, Component, Output,
                                      Param, Port, register)


@njit(cache=True, inline="always")
def fixed_pump_kernel(t, y, yp, res, w, P, I):
    a = I[0]
    b = I[1]
    u = I[2]
    o = I[4]
    disp = P[0]
    n = P[1] if u < 0 else w[u]
    k_leak = P[2]
    dp = w[b] - w[a]
    q = disp * n - k_leak * dp
    w[a + 1] -= q
    w[b + 1] += q
    w[o] = q
    w[o + 1] = disp * dp          # shaft torque, ideal
    w[o + 2] = n
    w[o + 3] = w[b]


@register
class FixedPump(Component):
    """Fixed-displacement pump with volumetric (laminar) leakage.

    Ports: ``inlet``, ``outlet`` (hydraulic); ``speed`` (signal in, rad/s,
    optional: the parameter ``speed`` is used when unconnected).
    States: none.
    Parameters: ``displacement`` [m^3/rad] (write ``"100 cm^3/rev"``),
    ``speed`` [rad/s] (``"1800 rpm"``), ``leakage`` [m^3/(s Pa)] (default 0).
    Equations::

        Q = D * n - k_leak * (p_out - p_in)     (into outlet, out of inlet)
        T = D * (p_out - p_in)                  (ideal shaft torque)

    Outputs: ``q`` [m^3/s], ``torque`` [N*m], ``speed`` [rad/s], ``p``
    [Pa] (outlet pressure).
    """
    type_name = "fixed_pump"
    ports = (Port("inlet", HYDRAULIC, "suction"), Port("outlet", HYDRAULIC, "delivery"),
             Port("speed", SIGNAL_IN, "shaft speed [rad/s]", "speed"))
    params = (Param("displacement", "m^3/rad", None, "displacement", "positive"),
              Param("speed", "rad/s", float("nan"), "shaft speed when the speed port is free"),
              Param("leakage", "m^3/s/Pa", 0.0, "laminar leakage coefficient", "nonnegative"))
    outputs = (Output("q", "m^3/s", "delivered flow"), Output("torque", "N*m", "shaft torque"),
               Output("speed", "rad/s", "shaft speed"), Output("p", "Pa", "outlet pressure"))
    kernel = fixed_pump_kernel

    def pack(self, fluid):
        return [self["displacement"], self["speed"], self["leakage"]]


@njit(cache=True, inline="always")
def fixed_motor_kernel(t, y, yp, res, w, P, I):
    a = I[0]
    b = I[1]
    m = I[2]
    o = I[4]
    disp = P[0]
    k_leak = P[1]
    pa = w[a]
    pb = w[b]
    omega = w[m + 1]
    q = disp * omega + k_leak * (pa - pb)     # A -> B through the motor
    w[a + 1] -= q
    w[b + 1] += q
    torque = disp * (pa - pb) - P[2] * omega
    w[m + 2] += torque
    w[m + 3] += P[3]
    w[o] = q
    w[o + 1] = torque
    w[o + 2] = omega


@register
class FixedMotor(Component):
    """Fixed-displacement hydraulic motor.

    Ports: ``A``, ``B`` (hydraulic; A high pressure turns the shaft
    positive), ``shaft`` (rotational).
    Parameters: ``displacement`` [m^3/rad], ``leakage`` [m^3/(s Pa)] (0),
    ``viscous_friction`` [N m s/rad] (0), ``inertia`` [kg m^2] (0: add an
    ``inertia`` component instead).
    Equations::

        Q_AB = D * omega + k_leak * (p_A - p_B)
        T    = D * (p_A - p_B) - b * omega       (on the shaft)

    Outputs: ``q`` [m^3/s], ``torque`` [N*m], ``speed`` [rad/s].
    """
    type_name = "fixed_motor"
    ports = (Port("A", HYDRAULIC), Port("B", HYDRAULIC), Port("shaft", ROTATIONAL))
    params = (Param("displacement", "m^3/rad", None, "displacement", "positive"),
              Param("leakage", "m^3/s/Pa", 0.0, "leakage coefficient A-B", "nonnegative"),
              Param("viscous_friction", "N*m*s/rad", 0.0, "viscous friction", "nonnegative"),
              Param("inertia", "kg*m^2", 0.0, "shaft inertia", "nonnegative"))
    outputs = (Output("q", "m^3/s", "flow A->B"), Output("torque", "N*m", "torque on the shaft"),
               Output("speed", "rad/s", "shaft speed"))
    kernel = fixed_motor_kernel

    def capacitive_ports(self):
        return ("shaft",) if self["inertia"] > 0 else ()

    def pack(self, fluid):
        return [self["displacement"], self["leakage"], self["viscous_friction"], self["inertia"]]

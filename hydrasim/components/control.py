"""Signal processing: PID controller, gain, sum, integrator."""
from __future__ import annotations

import math

from numba import njit

from hydrasim.components.base import (SIGNAL_IN, SIGNAL_OUT, Component, Output, Param, Port,
                                      State, register)
from hydrasim.numerics import smooth_clip


@njit(cache=True)
def pid_kernel(t, y, yp, res, w, P, I):
    sp = I[0]
    ms = I[1]
    out = I[2]
    s = I[3]
    o = I[4]
    kp, ki, kd, tf, u_min, u_max, kt, eps = P[0], P[1], P[2], P[3], P[4], P[5], P[6], P[7]
    e = w[sp] - w[ms]
    integ = y[s]
    e_f = y[s + 1]
    d_term = kd * (e - e_f) / tf
    u_raw = kp * e + integ + d_term
    if eps > 0.0:
        u = smooth_clip(u_raw, u_min, u_max, eps)
    else:
        u = u_raw
    # integral with back-calculation anti-windup
    res[s] = yp[s] - (ki * e + kt * (u - u_raw))
    res[s + 1] = tf * yp[s + 1] - (e - e_f)
    w[out] = u
    w[o] = e
    w[o + 1] = u_raw


@register
class PID(Component):
    """PID controller with derivative filter, output limits and
    back-calculation anti-windup.

    Ports: ``setpoint``, ``measurement`` (signal in); ``out`` (signal out).
    States: ``integral`` I (the integral term, in output units) and
    ``e_filtered`` (the low-passed error of the derivative filter),
    differential.
    Parameters: ``kp``, ``ki`` [1/s], ``kd`` [s] (gains on e = setpoint -
    measurement, output in the unit the consumer expects); ``derivative_filter``
    T_f [s] (0.01); ``u_min``, ``u_max`` (-inf, inf); ``tracking_gain`` k_t
    [1/s] (default ki/kp, or 1/T_f without proportional gain);
    ``integral_init`` (initial integral term, 0).
    Equations::

        e = setpoint - measurement
        T_f de_f/dt = e - e_f,          D = kd (e - e_f)/T_f     (= kd s/(T_f s + 1) e)
        u_raw = kp e + I + D,           u = clip(u_raw, u_min, u_max)   (rounded)
        dI/dt = ki e + k_t (u - u_raw)

    Outputs: ``out`` (u), ``error`` (e), ``u_unlimited``.
    """
    type_name = "pid"
    ports = (Port("setpoint", SIGNAL_IN), Port("measurement", SIGNAL_IN),
             Port("out", SIGNAL_OUT, "controller output"))
    params = (Param("kp", "any", 0.0, "proportional gain"),
              Param("ki", "any", 0.0, "integral gain"),
              Param("kd", "any", 0.0, "derivative gain"),
              Param("derivative_filter", "s", 0.01, "derivative filter time constant", "positive"),
              Param("u_min", "any", float("-inf"), "lower output limit"),
              Param("u_max", "any", float("inf"), "upper output limit"),
              Param("tracking_gain", "1/s", float("nan"), "anti-windup tracking gain",
                    "nonnegative"),
              Param("integral_init", "any", 0.0, "initial integral term"))
    states = (State("integral", "1", "diff", 1.0, "integral term"),
              State("e_filtered", "1", "diff", 1.0, "filtered error"))
    outputs = (Output("error", "1", "setpoint - measurement"),
               Output("u_unlimited", "1", "output before limits"))
    kernel = pid_kernel

    def validate(self):
        if self["u_min"] >= self["u_max"]:
            return [("u_min", f"u_min {self['u_min']:g} must be below u_max {self['u_max']:g}")]
        return []

    def initial_states(self, fluid):
        return [self["integral_init"], 0.0]

    def pack(self, fluid):
        lo, hi = self["u_min"], self["u_max"]
        limited = math.isfinite(lo) or math.isfinite(hi)
        lo = lo if math.isfinite(lo) else -1e300
        hi = hi if math.isfinite(hi) else 1e300
        eps = 0.0
        if limited:
            span = (hi - lo) if math.isfinite(hi - lo) and hi - lo < 1e299 else max(abs(lo), abs(hi))
            eps = 1e-3 * span
        kt = self["tracking_gain"]
        if math.isnan(kt):
            kt = (self["ki"] / self["kp"]) if self["kp"] != 0 else 1.0 / self["derivative_filter"]
        return [self["kp"], self["ki"], self["kd"], self["derivative_filter"], lo, hi,
                kt if limited else 0.0, eps]


@njit(cache=True, inline="always")
def gain_kernel(t, y, yp, res, w, P, I):
    w[I[1]] = P[0] * w[I[0]] + P[1]


@register
class Gain(Component):
    """Gain with offset: ``out = k in + offset``.

    Ports: ``in`` (signal in), ``out`` (signal out). Parameters: ``k`` (1),
    ``offset`` (0).
    """
    type_name = "gain"
    ports = (Port("in", SIGNAL_IN), Port("out", SIGNAL_OUT))
    params = (Param("k", "any", 1.0, "gain"), Param("offset", "any", 0.0, "offset"))
    kernel = gain_kernel

    def pack(self, fluid):
        return [self["k"], self["offset"]]


@njit(cache=True, inline="always")
def sum_kernel(t, y, yp, res, w, P, I):
    v = P[0] * w[I[0]]
    if I[1] >= 0:
        v += P[1] * w[I[1]]
    if I[2] >= 0:
        v += P[2] * w[I[2]]
    w[I[3]] = v


@register
class Sum(Component):
    """Weighted sum: ``out = s1 in1 + s2 in2 + s3 in3`` (free inputs count 0).

    Ports: ``in1``, ``in2``, ``in3`` (signal in; in2, in3 optional),
    ``out`` (signal out). Parameters: ``signs``: three weights (default
    [1, 1, 1]; ``[1, -1]`` makes a subtractor); ``zero``: the value a free
    input counts as (0).
    """
    type_name = "sum"
    ports = (Port("in1", SIGNAL_IN), Port("in2", SIGNAL_IN, "", "zero"),
             Port("in3", SIGNAL_IN, "", "zero"), Port("out", SIGNAL_OUT))
    params = (Param("signs", "1", [1.0, 1.0, 1.0], "weights of in1, in2, in3", kind="table"),
              Param("zero", "any", 0.0, "value of a free input (0)"))
    kernel = sum_kernel

    def validate(self):
        if not 1 <= len(self["signs"]) <= 3:
            return [("signs", "'signs' takes one to three weights")]
        return []

    def pack(self, fluid):
        s = list(self["signs"]) + [1.0] * (3 - len(self["signs"]))
        return s


@njit(cache=True, inline="always")
def integrator_kernel(t, y, yp, res, w, P, I):
    s = I[2]
    res[s] = yp[s] - P[0] * w[I[0]]     # out = value is filled by the assembler


@register
class Integrator(Component):
    """Integrator: ``d(out)/dt = k in``, ``out(0) = init``.

    Ports: ``in`` (signal in), ``out`` (signal out). States: ``value``
    (differential). Parameters: ``k`` (1), ``init`` (0).
    """
    type_name = "integrator"
    ports = (Port("in", SIGNAL_IN), Port("out", SIGNAL_OUT))
    params = (Param("k", "any", 1.0, "gain"), Param("init", "any", 0.0, "initial value"))
    states = (State("value", "1", "diff", 1.0, "integral"),)
    state_outputs = {"out": "value"}
    kernel = integrator_kernel

    def initial_states(self, fluid):
        return [self["init"]]

    def pack(self, fluid):
        return [self["k"]]

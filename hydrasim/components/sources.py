"""Signal sources: constant, step, ramp, sine, chirp, table.

Values may carry any unit (``"0.2 m"``, ``"5 MPa"``); they are converted to
SI. The output port of every source is ``out``.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from hydrasim.components.base import SIGNAL_OUT, Component, Param, Port, register
from hydrasim.numerics import table, table_uniform

OUT = (Port("out", SIGNAL_OUT, "signal"),)


@njit(cache=True, inline="always")
def constant_kernel(t, y, yp, res, w, P, I):
    w[I[0]] = P[0]


@register
class Constant(Component):
    """Constant signal: ``out = value``."""
    type_name = "constant"
    ports = OUT
    params = (Param("value", "any", None, "value"),)
    kernel = constant_kernel

    def pack(self, fluid):
        return [self["value"]]


@njit(cache=True, inline="always")
def step_kernel(t, y, yp, res, w, P, I):
    w[I[0]] = P[0] if t < P[2] else P[1]


@register
class Step(Component):
    """Step: ``out = initial`` for t < time, ``final`` after (exact step:
    the solver restarts at ``time``)."""
    type_name = "step"
    ports = OUT
    params = (Param("initial", "any", 0.0, "value before the step"),
              Param("final", "any", 1.0, "value after the step"),
              Param("time", "s", 0.0, "step time", "nonnegative"))
    kernel = step_kernel

    def breakpoints(self):
        return [self["time"]]

    def pack(self, fluid):
        return [self["initial"], self["final"], self["time"]]


class _Window(Component):
    """A source that changes between ``t_start`` and ``t_end`` (both exact
    breakpoints of the solver)."""

    def validate(self):
        if self["t_end"] <= self["t_start"]:
            return [("t_end", "t_end must be after t_start")]
        return []

    def breakpoints(self):
        return [self["t_start"], self["t_end"]]


@njit(cache=True, inline="always")
def ramp_kernel(t, y, yp, res, w, P, I):
    t0, t1 = P[2], P[3]
    if t <= t0:
        v = P[0]
    elif t >= t1:
        v = P[1]
    else:
        v = P[0] + (P[1] - P[0]) * (t - t0) / (t1 - t0)
    w[I[0]] = v


@register
class Ramp(_Window):
    """Ramp from ``initial`` at ``t_start`` to ``final`` at ``t_end``, constant
    outside: ``out = initial + (final - initial) (t - t_start)/(t_end - t_start)``."""
    type_name = "ramp"
    ports = OUT
    params = (Param("initial", "any", 0.0, "value before t_start"),
              Param("final", "any", 1.0, "value after t_end"),
              Param("t_start", "s", 0.0, "ramp start", "nonnegative"),
              Param("t_end", "s", 1.0, "ramp end", "nonnegative"))
    kernel = ramp_kernel

    def pack(self, fluid):
        return [self["initial"], self["final"], self["t_start"], self["t_end"]]


@njit(cache=True, inline="always")
def sine_kernel(t, y, yp, res, w, P, I):
    amp, f, ph, off, t0 = P[0], P[1], P[2], P[3], P[4]
    v = off
    if t >= t0:
        v += amp * math.sin(2.0 * math.pi * f * (t - t0) + ph)
    w[I[0]] = v


@register
class Sine(Component):
    """Sine: ``out = offset + amplitude sin(2 pi frequency (t - t_start) + phase)``
    for t >= t_start, ``offset`` before (``frequency`` in Hz, ``phase`` in rad)."""
    type_name = "sine"
    ports = OUT
    params = (Param("amplitude", "any", 1.0, "amplitude"),
              Param("frequency", "Hz", None, "frequency", "positive"),
              Param("phase", "rad", 0.0, "phase"),
              Param("offset", "any", 0.0, "offset"),
              Param("t_start", "s", 0.0, "start time", "nonnegative"))
    kernel = sine_kernel

    def breakpoints(self):
        return [self["t_start"]]

    def pack(self, fluid):
        return [self["amplitude"], self["frequency"], self["phase"], self["offset"],
                self["t_start"]]


@njit(cache=True, inline="always")
def chirp_kernel(t, y, yp, res, w, P, I):
    amp, f0, f1, dur, off, t0 = P[0], P[1], P[2], P[3], P[4], P[5]
    v = off
    tau = t - t0
    if tau >= 0.0:
        if tau > dur:
            tau = dur
        v += amp * math.sin(2.0 * math.pi * (f0 * tau + 0.5 * (f1 - f0) / dur * tau * tau))
    w[I[0]] = v


@register
class Chirp(Component):
    """Linear chirp from ``f_start`` to ``f_end`` [Hz] over ``duration`` [s],
    starting at ``t_start``, around ``offset`` with ``amplitude``::

        out = offset + amplitude sin(2 pi (f_start tau + (f_end - f_start) tau^2 / (2 duration)))
        tau = min(t - t_start, duration)       (the phase is held after the sweep)
    """
    type_name = "chirp"
    ports = OUT
    params = (Param("amplitude", "any", 1.0, "amplitude"),
              Param("f_start", "Hz", None, "start frequency", "nonnegative"),
              Param("f_end", "Hz", None, "end frequency", "nonnegative"),
              Param("duration", "s", None, "sweep duration", "positive"),
              Param("offset", "any", 0.0, "offset"),
              Param("t_start", "s", 0.0, "start time", "nonnegative"))
    kernel = chirp_kernel

    def breakpoints(self):
        return [self["t_start"], self["t_start"] + self["duration"]]

    def pack(self, fluid):
        return [self["amplitude"], self["f_start"], self["f_end"], self["duration"],
                self["offset"], self["t_start"]]


@njit(cache=True, inline="always")
def table_kernel(t, y, yp, res, w, P, I):
    n = int(P[0])
    if P[1] > 0.0:                   # uniform time grid: P = [n, 1/dt, t0, values]
        w[I[0]] = table_uniform(P[2], P[1], P[3:3 + n], t)
    else:                            # P = [n, 0, times, values]
        w[I[0]] = table(P[2:2 + n], P[2 + n:2 + 2 * n], t)


@register
class Table(Component):
    """Piecewise-linear table of time: ``out = interp(t, time, value)``,
    held at the end values outside."""
    type_name = "table"
    ports = OUT
    params = (Param("time", "s", None, "sample times (increasing)", kind="table"),
              Param("value", "any", None, "values at those times", kind="table"))
    kernel = table_kernel

    def validate(self):
        t, v = self["time"], self["value"]
        if t.size != v.size:
            return [("value", f"'value' has {v.size} entries but 'time' has {t.size}")]
        if t.size >= 2 and np.any(np.diff(t) <= 0):
            i = int(np.argmax(np.diff(t) <= 0))
            return [("time", f"'time' must increase strictly (entry {i + 1}: {t[i + 1]:g} s "
                             f"after {t[i]:g} s)")]
        return []

    @classmethod
    def from_arrays(cls, name: str, time, value) -> "Table":
        """A table from arrays already in SI (e.g. a column of a field log)."""
        comp = cls.__new__(cls)
        comp.name = name
        comp.raw = {}
        comp.values = {"time": np.ascontiguousarray(time, float),
                       "value": np.ascontiguousarray(value, float)}
        faults = comp.validate()
        if faults:
            raise ValueError(faults[0][1])
        return comp

    def pack(self, fluid):
        t, v = self["time"], self["value"]
        if t.size >= 3:
            dt = (t[-1] - t[0]) / (t.size - 1)
            if dt > 0 and np.max(np.abs(np.diff(t) - dt)) <= 1e-9 * dt:   # a log's sample grid
                return np.concatenate(([float(t.size), 1.0 / dt, t[0]], v))
        return np.concatenate(([float(t.size), 0.0], t, v))


@njit(cache=True, inline="always")
def pulse_kernel(t, y, yp, res, w, P, I):
    w[I[0]] = P[0] + P[1] if P[2] <= t < P[3] else P[0]


@register
class Pulse(_Window):
    """Rectangular pulse: ``out = base + amplitude`` for t_start <= t < t_end,
    ``base`` otherwise (exact edges: the solver restarts at both)."""
    type_name = "pulse"
    ports = OUT
    params = (Param("base", "any", 0.0, "value outside the pulse"),
              Param("amplitude", "any", 1.0, "height of the pulse"),
              Param("t_start", "s", 0.0, "pulse start", "nonnegative"),
              Param("t_end", "s", None, "pulse end", "nonnegative"))
    kernel = pulse_kernel

    def pack(self, fluid):
        return [self["base"], self["amplitude"], self["t_start"], self["t_end"]]

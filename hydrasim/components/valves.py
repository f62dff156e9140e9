"""Valves: orifice, check, relief, servo 4/3 and open-centre 6/3 sections.

Flow through every metering edge uses the smooth orifice law of
:func:`hydrasim.numerics.orifice_flow`::

    Q = Cd A sqrt(2/rho) dp / (dp^2 + p_tr^2)^(1/4)
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from hydrasim.components.base import (HYDRAULIC, SIGNAL_IN, SIGNAL_OUT, Component, Output,
                                      Param, Port, State, register)
from hydrasim.numerics import orifice_flow, smooth_clip, smooth_pos, table

P_TR = Param("transition_pressure", "Pa", 1e4, "laminar-turbulent transition pressure drop",
             "positive")
CD = Param("discharge_coefficient", "1", 0.67, "discharge coefficient Cd", "positive")


# --------------------------------------------------------------------------- orifice
@njit(cache=True, inline="always")
def orifice_kernel(t, y, yp, res, w, P, I):
    a = I[0]
    b = I[1]
    u = I[2]
    o = I[4]
    area = P[1] if u < 0 else w[u]
    if area < 0.0:
        area = 0.0
    dp = w[a] - w[b]
    q = orifice_flow(P[0] * area, P[2], dp, P[3])
    w[a + 1] -= q
    w[b + 1] += q
    w[o] = q
    w[o + 1] = dp


@register
class Orifice(Component):
    """Fixed or variable (signal-controlled area) sharp-edged orifice.

    Ports: ``A``, ``B`` (hydraulic); ``area`` (signal in, m^2, optional).
    Parameters: ``area`` [m^2] (needed when the area port is free),
    ``discharge_coefficient`` (0.67), ``transition_pressure`` [Pa] (1e4).
    Equations: ``Q_AB = Cd A sqrt(2/rho) dp / (dp^2 + p_tr^2)^(1/4)``,
    ``dp = p_A - p_B``. Outputs: ``q`` [m^3/s] (A to B), ``dp`` [Pa].
    """
    type_name = "orifice"
    ports = (Port("A", HYDRAULIC), Port("B", HYDRAULIC),
             Port("area", SIGNAL_IN, "opening area [m^2]", "area"))
    params = (Param("area", "m^2", float("nan"), "opening area", "nonnegative"), CD, P_TR)
    outputs = (Output("q", "m^3/s", "flow A->B"), Output("dp", "Pa", "p_A - p_B"))
    kernel = orifice_kernel

    def pack(self, fluid):
        return [self["discharge_coefficient"], self["area"], fluid.density,
                self["transition_pressure"]]


# --------------------------------------------------------------------------- check valve
@njit(cache=True, inline="always")
def check_valve_kernel(t, y, yp, res, w, P, I):
    a = I[0]
    b = I[1]
    o = I[3]
    dp = w[a] - w[b]
    # opening fraction rises from 0 at the cracking pressure to 1 over p_open
    f = smooth_clip((dp - P[1]) / P[2], 0.0, 1.0, 0.02)
    area = P[3] * f + P[4]
    q = orifice_flow(P[0] * area, P[5], dp, P[6])
    w[a + 1] -= q
    w[b + 1] += q
    w[o] = q
    w[o + 1] = f


@register
class CheckValve(Component):
    """Check (non-return, anti-cavitation, make-up) valve: flow A->B only.

    Ports: ``A`` (inlet), ``B`` (outlet), hydraulic.
    Parameters: ``cracking_pressure`` [Pa] (default 0.05 MPa),
    ``opening_pressure_range`` [Pa] over which it opens fully (0.2 MPa),
    ``area`` [m^2] fully open, ``leakage_area`` [m^2] (1e-12),
    ``discharge_coefficient``, ``transition_pressure``.
    Equations::

        f = clip((p_A - p_B - p_crack) / dp_open, 0, 1)      (rounded)
        A = area f + leakage_area
        Q_AB = orifice(Cd A, p_A - p_B)

    Outputs: ``q`` [m^3/s], ``opening`` [1].
    """
    type_name = "check_valve"
    ports = (Port("A", HYDRAULIC, "inlet"), Port("B", HYDRAULIC, "outlet"))
    params = (Param("cracking_pressure", "Pa", 5e4, "cracking pressure", "nonnegative"),
              Param("opening_pressure_range", "Pa", 2e5, "pressure rise to full opening",
                    "positive"),
              Param("area", "m^2", None, "area fully open", "positive"),
              Param("leakage_area", "m^2", 1e-12, "area when closed", "nonnegative"),
              CD, P_TR)
    outputs = (Output("q", "m^3/s", "flow A->B"), Output("opening", "1", "opening fraction"))
    kernel = check_valve_kernel

    def pack(self, fluid):
        return [self["discharge_coefficient"], self["cracking_pressure"],
                self["opening_pressure_range"], self["area"], self["leakage_area"],
                fluid.density, self["transition_pressure"]]


# --------------------------------------------------------------------------- relief valve
@njit(cache=True, inline="always")
def relief_valve_kernel(t, y, yp, res, w, P, I):
    a = I[0]
    b = I[1]
    s = I[2]
    o = I[3]
    p_crack, k_cs, inv_kcf, p_ref, k_max, tau, p_tr = P[0], P[1], P[2], P[3], P[4], P[5], P[6]
    p_h = P[7]
    dp = w[a] - w[b]
    sq_ref = math.sqrt(p_ref)
    b1 = sq_ref / k_cs + smooth_pos(dp, 1e3) * inv_kcf / sq_ref
    k_static = (dp - p_crack) / b1
    k = y[s]
    if p_h > 0.0:
        # the play: the target holds the opening while k_static stays within
        # half the band (in opening units) of it, and is the band's edge
        # beyond it. Its corners are sharp: rounded (C^1) ones either let a
        # shut valve creep open into the corner or, lying outside the band,
        # leave no pull at the edge, so that a reseating valve's opening
        # decays as 1/t instead of at its lag's rate
        half = 0.5 * p_h / b1
        lo = smooth_clip(k_static - half, 0.0, k_max, 1e-3 * k_max)
        hi = smooth_clip(k_static + half, 0.0, k_max, 1e-3 * k_max)
        k_target = lo if k < lo else hi if k > hi else k
    else:
        k_target = smooth_clip(k_static, 0.0, k_max, 1e-3 * k_max)
    if tau > 0.0:
        res[s] = tau * yp[s] - (k_target - k)
    else:
        res[s] = k - k_target
    # a lagging opening can undershoot zero by the solver's error: a negative
    # opening would pump against the pressure drop, so the flow sees k >= 0
    q = (k if k > 0.0 else 0.0) * dp / math.sqrt(math.sqrt(dp * dp + p_tr * p_tr))
    w[a + 1] -= q
    w[b + 1] += q
    w[o] = q
    w[o + 1] = k


@register
class ReliefValve(Component):
    """Direct-acting pressure relief valve with pressure-flow slope
    (override), optional first-order poppet lag and optional hysteresis.

    Ports: ``P`` (protected side), ``T`` (outlet), hydraulic.
    States: ``opening`` k [m^3/(s Pa^0.5)]: differential when
    ``time_constant`` > 0, else algebraic (static valve).
    Parameters: ``cracking_pressure`` [Pa] (p_P - p_T at which it opens),
    ``flow_gradient`` k_cs [m^3/(s Pa)]: extra flow per Pa of override, at
    the reference pressure drop; ``flow_force_gradient`` k_cf [m^3/(s Pa)]
    (optional: flow-force droop, default none); ``reference_pressure`` [Pa]
    (7 MPa); ``max_flow`` [m^3/s] fully open at the reference pressure
    drop; ``time_constant`` [s] (0); ``transition_pressure`` [Pa] (1e4:
    below it the flow law turns laminar); ``hysteresis`` p_h [Pa] (0: none;
    the poppet's friction: it opens at p_crack + p_h/2 and reseats at
    p_crack - p_h/2, and holds its opening while the pressure difference
    moves less than p_h; needs ``time_constant`` > 0, the lag being the
    opening's memory; Hopsan's and AMESim's relief valves have the same
    option).
    Equations::

        dp       = p_P - p_T
        b1       = sqrt(p_ref)/k_cs + max(dp, 0)/(k_cf sqrt(p_ref))
        k_static = (dp - p_crack)/b1
        k_max    = max_flow/sqrt(p_ref)
        k_target = clip(k_static, 0, k_max)                      (p_h = 0)
        k_target = clip(k, clip(k_static - p_h/(2 b1), 0, k_max),
                           clip(k_static + p_h/(2 b1), 0, k_max))  (p_h > 0)
        tau dk/dt = k_target - k
        Q_PT     = max(k, 0) sqrt(dp)    (regularised near dp = 0; a lagging
                                          k that undershoots 0 passes no flow)

    With only ``flow_gradient``: ``Q ~ k_cs (dp - p_crack) sqrt(dp/p_ref)``,
    i.e. the override is about ``Q / k_cs`` near the reference pressure.
    With hysteresis the steady characteristic has two branches, ``dp =
    p_crack +- p_h/2 + b1 k`` (opening, closing); between them the opening
    stays where it was.
    Outputs: ``q`` [m^3/s], ``opening`` [m^3/(s Pa^0.5)].
    """
    type_name = "relief_valve"
    ports = (Port("P", HYDRAULIC, "protected side"), Port("T", HYDRAULIC, "outlet"))
    params = (Param("cracking_pressure", "Pa", None, "cracking pressure p_P - p_T", "positive"),
              Param("flow_gradient", "m^3/s/Pa", 1e-8, "flow per Pa of override", "positive"),
              Param("flow_force_gradient", "m^3/s/Pa", float("inf"), "flow-force droop gradient",
                    "positive"),
              Param("reference_pressure", "Pa", 7e6, "reference pressure drop", "positive"),
              Param("max_flow", "m^3/s", None, "flow fully open at the reference drop", "positive"),
              Param("time_constant", "s", 0.0, "poppet time constant", "nonnegative"),
              P_TR,
              Param("hysteresis", "Pa", 0.0, "width of the band the opening holds in "
                    "(opens at p_crack + p_h/2, reseats at p_crack - p_h/2)", "nonnegative"))
    states = (State("opening", "m^3/s/Pa^0.5", "diff", 1e-7, "equivalent opening k"),)
    outputs = (Output("q", "m^3/s", "flow P->T"), Output("opening", "m^3/s/Pa^0.5", "opening"))
    kernel = relief_valve_kernel

    def state_kinds(self):
        return ["diff" if self["time_constant"] > 0 else "alg"]

    def validate(self):
        if self["hysteresis"] > 0 and not self["time_constant"] > 0:
            return [("hysteresis", "a hysteresis needs a time_constant > 0 (the poppet's "
                                   "lag is what remembers its opening); give one, e.g. "
                                   "time_constant: 5 ms")]
        return []

    def shut_below(self, cracking_pressure: float | None = None,
                   flow_gradient: float | None = None) -> float:
        """The pressure difference p_P - p_T [Pa] below which the opening is
        exactly 0 (k_target's rounded corner, 1e-3 of the full opening, ends
        there; for a valve with a hysteresis, half its band lower, where an
        open valve reseats), with these values in place of the valve's own.
        Below it the valve passes nothing, whatever its setting above."""
        p_crack = self["cracking_pressure"] if cracking_pressure is None else cracking_pressure
        k_cs = self["flow_gradient"] if flow_gradient is None else flow_gradient
        sq_ref = math.sqrt(self["reference_pressure"])
        # b1 at the setting (it grows with dp): the widest the corner can be below it
        b1 = sq_ref / k_cs + (p_crack + 1e3) / (self["flow_force_gradient"] * sq_ref)
        # an open valve with a hysteresis closes only half its band below the setting
        return p_crack - 0.5 * self["hysteresis"] - 1e-3 * (self["max_flow"] / sq_ref) * b1

    def pack(self, fluid):
        k_max = self["max_flow"] / math.sqrt(self["reference_pressure"])
        return [self["cracking_pressure"], self["flow_gradient"],
                1.0 / self["flow_force_gradient"], self["reference_pressure"], k_max,
                self["time_constant"], self["transition_pressure"], self["hysteresis"]]


# --------------------------------------------------------------------------- servo 4/3
@njit(cache=True)
def _spool_2nd(res, y, yp, s, x_ref, wn, zeta):
    """x'' = wn^2 (x_ref - x) - 2 zeta wn x'  as two first-order residuals."""
    x = y[s]
    v = y[s + 1]
    res[s] = yp[s] - v
    res[s + 1] = yp[s + 1] - (wn * wn * (x_ref - x) - 2.0 * zeta * wn * v)


@njit(cache=True)
def servo_valve_kernel(t, y, yp, res, w, P, I):
    pP = I[0]
    pT = I[1]
    pA = I[2]
    pB = I[3]
    u = I[4]
    spx = I[5]
    s = I[6]
    o = I[7]
    cd, wgrad, x_max, wn, zeta, gain, rho, p_tr = P[0], P[1], P[2], P[3], P[4], P[5], P[6], P[7]
    ov_pa, ov_pb, ov_at, ov_bt, a_leak = P[8], P[9], P[10], P[11], P[12]
    eps = 1e-3 * x_max
    x_ref = min(max(gain * w[u] + P[13], -x_max), x_max)
    _spool_2nd(res, y, yp, s, x_ref, wn, zeta)
    x = y[s]
    e = 0.02 * eps
    a_pa = wgrad * smooth_pos(x - ov_pa, e) + a_leak
    a_bt = wgrad * smooth_pos(x - ov_bt, e) + a_leak
    a_pb = wgrad * smooth_pos(-x - ov_pb, e) + a_leak
    a_at = wgrad * smooth_pos(-x - ov_at, e) + a_leak
    p_p = w[pP]
    p_t = w[pT]
    p_a = w[pA]
    p_b = w[pB]
    q_pa = orifice_flow(cd * a_pa, rho, p_p - p_a, p_tr)
    q_pb = orifice_flow(cd * a_pb, rho, p_p - p_b, p_tr)
    q_at = orifice_flow(cd * a_at, rho, p_a - p_t, p_tr)
    q_bt = orifice_flow(cd * a_bt, rho, p_b - p_t, p_tr)
    w[pP + 1] -= q_pa + q_pb
    w[pT + 1] += q_at + q_bt
    w[pA + 1] += q_pa - q_at
    w[pB + 1] += q_pb - q_bt
    w[spx] = x
    w[o] = q_pa - q_at
    w[o + 1] = q_pb - q_bt
    w[o + 2] = q_pa + q_pb
    w[o + 3] = q_at + q_bt


@register
class ServoValve(Component):
    """Servo / proportional 4/3 valve, closed centre, with second-order spool.

    Ports: ``P``, ``T``, ``A``, ``B`` (hydraulic); ``cmd`` (signal in);
    ``spool`` (signal out: spool position [m]).
    States: ``x`` spool position [m], ``v`` spool velocity [m/s] (differential).
    Parameters: ``spool_stroke`` x_max [m]; ``natural_frequency`` [Hz];
    ``damping`` [1] (0.7); ``area_gradient`` w [m] (metering area per metre
    of opening, ``f pi d`` for a full annulus) or instead ``rated_flow``
    [m^3/s] at ``rated_pressure_drop`` [Pa] (whole valve, two edges, default
    7 MPa) at full stroke; ``overlap_PA``, ``overlap_PB``, ``overlap_AT``,
    ``overlap_BT`` [m] (positive: overlap/dead band, negative: underlap);
    ``leakage_area`` [m^2] per edge (null leakage, 0); ``null_bias`` b [1]
    (the spool's offset at zero command, a share of the stroke: a servo
    valve's datasheet "null bias", typically within +-3 %; in a proportional
    position loop it holds the position b x_max / (loop gain) off the
    command; 0); ``command``:
    ``fraction`` (cmd in -1..1 of the stroke, default) or ``position``
    (cmd is the demanded spool position in m); ``discharge_coefficient``;
    ``transition_pressure`` [Pa] (laminar below it).
    Equations::

        x_ref = clip(cmd * (x_max or 1) + b x_max, -x_max, x_max)
        x'' = wn^2 (x_ref - x) - 2 zeta wn x'          (wn = 2 pi natural_frequency)
        A_PA = w max(x - o_PA, 0),  A_BT = w max(x - o_BT, 0)
        A_PB = w max(-x - o_PB, 0), A_AT = w max(-x - o_AT, 0)   (+ leakage_area)
        Q_ij = orifice(Cd A_ij, p_i - p_j)
        Q_A = Q_PA - Q_AT,  Q_B = Q_PB - Q_BT   (out of the valve into A, B)

    Outputs: ``q_A``, ``q_B`` (into the load ports), ``q_P`` (drawn from P),
    ``q_T`` (to T) [m^3/s]; ``spool`` [m].
    """
    type_name = "servo_valve"
    ports = (Port("P", HYDRAULIC, "supply"), Port("T", HYDRAULIC, "return"),
             Port("A", HYDRAULIC), Port("B", HYDRAULIC),
             Port("cmd", SIGNAL_IN, "spool command"),
             Port("spool", SIGNAL_OUT, "spool position [m]"))
    params = (Param("spool_stroke", "m", None, "maximum spool stroke", "positive"),
              Param("natural_frequency", "Hz", None, "spool natural frequency", "positive"),
              Param("damping", "1", 0.7, "spool damping ratio", "positive"),
              Param("area_gradient", "m", float("nan"), "metering area per opening", "positive"),
              Param("rated_flow", "m^3/s", float("nan"), "flow at full stroke and rated drop",
                    "positive"),
              Param("rated_pressure_drop", "Pa", 7e6, "valve pressure drop of the rated flow",
                    "positive"),
              Param("overlap_PA", "m", 0.0, "overlap P-A"),
              Param("overlap_PB", "m", 0.0, "overlap P-B"),
              Param("overlap_AT", "m", 0.0, "overlap A-T"),
              Param("overlap_BT", "m", 0.0, "overlap B-T"),
              Param("leakage_area", "m^2", 0.0, "null leakage area per edge", "nonnegative"),
              Param("null_bias", "1", 0.0, "spool offset at zero command, share of the stroke"),
              Param("command", "", "fraction", "fraction of stroke or position in m", kind="str",
                    choices=("fraction", "position")),
              CD, P_TR)
    states = (State("x", "m", "diff", 1e-3, "spool position"),
              State("v", "m/s", "diff", 1e-1, "spool velocity"))
    outputs = (Output("q_A", "m^3/s"), Output("q_B", "m^3/s"), Output("q_P", "m^3/s"),
               Output("q_T", "m^3/s"))
    kernel = servo_valve_kernel

    def validate(self):
        a, q = self["area_gradient"], self["rated_flow"]
        out = []
        if math.isnan(a) == math.isnan(q):
            out.append(("area_gradient", "give either 'area_gradient' or 'rated_flow' "
                        "(with 'rated_pressure_drop'), not both or neither"))
        if not abs(self["null_bias"]) < 1.0:
            out.append(("null_bias", f"null_bias is a share of the spool stroke: |b| < 1 "
                        f"(a servo valve's datasheet gives it within +-0.03), got "
                        f"{self['null_bias']:g}"))
        return out

    def area_gradient(self, fluid) -> float:
        if not math.isnan(self["area_gradient"]):
            return self["area_gradient"]
        dp_edge = 0.5 * self["rated_pressure_drop"]
        return self["rated_flow"] / (self["discharge_coefficient"] * self["spool_stroke"]
                                     * math.sqrt(2.0 * dp_edge / fluid.density))

    def pack(self, fluid):
        gain = self["spool_stroke"] if self["command"] == "fraction" else 1.0
        return [self["discharge_coefficient"], self.area_gradient(fluid), self["spool_stroke"],
                2 * math.pi * self["natural_frequency"], self["damping"], gain, fluid.density,
                self["transition_pressure"], self["overlap_PA"], self["overlap_PB"],
                self["overlap_AT"], self["overlap_BT"], self["leakage_area"],
                self["null_bias"] * self["spool_stroke"]]


# --------------------------------------------------------------------------- open centre 6/3
@njit(cache=True, inline="always")
def open_centre_kernel(t, y, yp, res, w, P, I):
    pP = I[0]
    pT = I[1]
    pA = I[2]
    pB = I[3]
    pCI = I[4]
    pCO = I[5]
    u = I[6]
    spx = I[7]
    s = I[8]
    o = I[9]
    cd, x_max, tau, wn, zeta, rho, p_tr, load_check = P[0], P[1], P[2], P[3], P[4], P[5], P[6], P[7]
    n = int(P[8])
    gain = P[9]
    signed = P[10] > 0.0
    k0 = 11
    xs = P[k0:k0 + n]
    t_pa = P[k0 + n:k0 + 2 * n]
    t_pb = P[k0 + 2 * n:k0 + 3 * n]
    t_at = P[k0 + 3 * n:k0 + 4 * n]
    t_bt = P[k0 + 4 * n:k0 + 5 * n]
    t_by = P[k0 + 5 * n:k0 + 6 * n]
    eps = 1e-3 * x_max
    x_ref = min(max(w[u] * gain, -x_max), x_max)
    x = y[s]
    v = y[s + 1]
    res[s] = yp[s] - v
    if wn > 0.0:
        res[s + 1] = yp[s + 1] - (wn * wn * (x_ref - x) - 2.0 * zeta * wn * v)
    else:
        res[s + 1] = v - (x_ref - x) / tau
    if signed:
        # tables over the signed spool position: every edge has its own curve
        a_pa = table(xs, t_pa, x)
        a_bt = table(xs, t_bt, x)
        a_pb = table(xs, t_pb, x)
        a_at = table(xs, t_at, x)
        a_by = table(xs, t_by, x)
    else:
        # tables over |x|: P-A and B-T open for x > 0, P-B and A-T for x < 0
        xp = smooth_pos(x, 0.02 * eps)
        xn = smooth_pos(-x, 0.02 * eps)
        a_pa = table(xs, t_pa, xp)
        a_bt = table(xs, t_bt, xp)
        a_pb = table(xs, t_pb, xn)
        a_at = table(xs, t_at, xn)
        a_by = table(xs, t_by, xp + xn)
    p_p = w[pP]
    p_t = w[pT]
    p_a = w[pA]
    p_b = w[pB]
    q_pa = orifice_flow(cd * a_pa, rho, p_p - p_a, p_tr)
    q_pb = orifice_flow(cd * a_pb, rho, p_p - p_b, p_tr)
    if load_check > 0.0:
        # the load check opens over load_check (Pa) of forward pressure drop
        q_pa *= smooth_clip((p_p - p_a) / load_check, 0.0, 1.0, 0.05)
        q_pb *= smooth_clip((p_p - p_b) / load_check, 0.0, 1.0, 0.05)
    g_leak = P[k0 + 6 * n]
    q_at = orifice_flow(cd * a_at, rho, p_a - p_t, p_tr) + g_leak * (p_a - p_t)
    q_bt = orifice_flow(cd * a_bt, rho, p_b - p_t, p_tr) + g_leak * (p_b - p_t)
    q_by = orifice_flow(cd * a_by, rho, w[pCI] - w[pCO], p_tr)
    w[pP + 1] -= q_pa + q_pb
    w[pT + 1] += q_at + q_bt
    w[pA + 1] += q_pa - q_at
    w[pB + 1] += q_pb - q_bt
    w[pCI + 1] -= q_by
    w[pCO + 1] += q_by
    w[spx] = x
    w[o] = q_pa - q_at
    w[o + 1] = q_pb - q_bt
    w[o + 2] = q_pa + q_pb
    w[o + 3] = q_at + q_bt
    w[o + 4] = q_by


@register
class OpenCentreValve(Component):
    """Open-centre 6/3 directional valve section with a centre bypass;
    sections chain on the bypass (``CO`` of one to ``CI`` of the next) while
    their ``P`` ports are fed in parallel.

    Ports: ``P`` (parallel supply), ``T`` (return), ``A``, ``B`` (work ports),
    ``CI``, ``CO`` (centre bypass in, out), hydraulic; ``cmd`` (signal in,
    -1..1 of the stroke, or the spool position in m with ``command:
    position``); ``spool`` (signal out, m).
    States: ``x`` spool position [m], ``v`` spool velocity [m/s]
    (algebraic for a first-order spool).
    Parameters: ``spool_stroke`` [m]; ``stroke`` table [m] with the metering
    tables ``area_PA``, ``area_PB``, ``area_AT``, ``area_BT``,
    ``area_bypass`` [m^2] over it (overlap, underlap and dead band come from
    the tables). A ``stroke`` table from 0 is unsigned travel (P-A, B-T used
    for x > 0, P-B, A-T for x < 0, the bypass at |x|, as datasheets give
    them); one that starts below 0 is the signed spool position and each
    edge is read at x (exact underlap at the centre); ``time_constant`` [s] for a first-order spool, or
    ``natural_frequency`` [Hz] and ``damping`` for a second-order one;
    ``load_check`` (true: no reverse flow from A/B to P; the check opens
    over ``load_check_pressure`` [Pa] of forward drop, default 0.05 MPa);
    ``discharge_coefficient`` (0.7), ``transition_pressure``;
    ``metering_gain`` and ``bypass_gain`` (1): scales on the P-A, P-B, A-T,
    B-T tables and on the bypass table (a section whose edges or bypass are
    cut larger or smaller than its datasheet's curves); ``leakage``
    [m^3/(s Pa)] (0): laminar leakage through the spool's clearance from each
    work port to T, in every position (drains a held load's trapped oil and
    damps its ringing).
    Equations::

        x_ref = clip(cmd, -1, 1) x_max
        tau x' = x_ref - x      or     x'' = wn^2 (x_ref - x) - 2 zeta wn x'
        unsigned tables: x > 0: P->A (area_PA(x)), B->T (area_BT(x));
                         x < 0: P->B, A->T (of |x|); bypass CI->CO: area_bypass(|x|)
        signed tables:   A_ij = area_ij(x) for every edge and the bypass
        A_ij <- metering_gain A_ij,   A_bypass <- bypass_gain A_bypass
        Q_ij = orifice(Cd A_ij, p_i - p_j)
        Q_AT += G_leak (p_A - p_T),   Q_BT += G_leak (p_B - p_T)
        load check: Q_P* *= clip((p_P - p_*) / load_check_pressure, 0, 1)

    Outputs: ``q_A``, ``q_B`` (into work ports), ``q_P``, ``q_T``, ``q_bypass`` [m^3/s].
    """
    type_name = "open_centre_valve"
    ports = (Port("P", HYDRAULIC, "parallel supply"), Port("T", HYDRAULIC, "return"),
             Port("A", HYDRAULIC), Port("B", HYDRAULIC),
             Port("CI", HYDRAULIC, "centre bypass in"), Port("CO", HYDRAULIC, "centre bypass out"),
             Port("cmd", SIGNAL_IN, "spool command, -1..1"),
             Port("spool", SIGNAL_OUT, "spool position [m]"))
    params = (Param("spool_stroke", "m", None, "maximum spool stroke", "positive"),
              Param("stroke", "m", None, "spool travel of the metering tables", kind="table"),
              Param("area_PA", "m^2", None, "P-A area over the stroke", "nonnegative", "table"),
              Param("area_PB", "m^2", None, "P-B area over the stroke", "nonnegative", "table"),
              Param("area_AT", "m^2", None, "A-T area over the stroke", "nonnegative", "table"),
              Param("area_BT", "m^2", None, "B-T area over the stroke", "nonnegative", "table"),
              Param("area_bypass", "m^2", None, "centre bypass area over the stroke",
                    "nonnegative", "table"),
              Param("time_constant", "s", 0.04, "first-order spool time constant", "positive"),
              Param("natural_frequency", "Hz", 0.0, "second-order spool (0: first order)",
                    "nonnegative"),
              Param("damping", "1", 0.7, "second-order spool damping", "positive"),
              Param("load_check", "", False, "load-check valve in the P feed", kind="bool"),
              Param("load_check_pressure", "Pa", 5e4, "pressure drop over which the load check "
                    "opens", "positive"),
              Param("command", "", "fraction", "fraction of stroke or position in m", kind="str",
                    choices=("fraction", "position")),
              Param("discharge_coefficient", "1", 0.7, "discharge coefficient Cd", "positive"),
              Param("metering_gain", "1", 1.0, "scale on the four metering tables", "positive"),
              Param("bypass_gain", "1", 1.0, "scale on the bypass table", "positive"),
              Param("leakage", "m^3/s/Pa", 0.0, "laminar spool leakage A-T and B-T",
                    "nonnegative"),
              P_TR)
    states = (State("x", "m", "diff", 1e-3, "spool position"),
              State("v", "m/s", "diff", 1e-1, "spool velocity"))
    outputs = (Output("q_A", "m^3/s"), Output("q_B", "m^3/s"), Output("q_P", "m^3/s"),
               Output("q_T", "m^3/s"), Output("q_bypass", "m^3/s"))
    kernel = open_centre_kernel
    TABLES = ("area_PA", "area_PB", "area_AT", "area_BT", "area_bypass")

    def state_kinds(self):
        return ["diff", "diff" if self["natural_frequency"] > 0 else "alg"]

    def validate(self):
        errs = []
        xs = self["stroke"]
        if xs.size < 2 or np.any(np.diff(xs) <= 0):
            errs.append(("stroke", "'stroke' must hold at least two strictly increasing values"))
        for k in self.TABLES:
            if self[k].size != xs.size:
                errs.append((k, f"'{k}' has {self[k].size} values but 'stroke' has {xs.size}"))
        return errs

    def pack(self, fluid):
        xs = self["stroke"]
        out = [self["discharge_coefficient"], self["spool_stroke"], self["time_constant"],
               2 * math.pi * self["natural_frequency"], self["damping"], fluid.density,
               self["transition_pressure"],
               self["load_check_pressure"] if self["load_check"] else 0.0, float(xs.size),
               self["spool_stroke"] if self["command"] == "fraction" else 1.0,
               1.0 if xs[0] < 0 else 0.0]
        out += list(xs)
        for k in self.TABLES:
            gain = self["bypass_gain"] if k == "area_bypass" else self["metering_gain"]
            out += list(gain * np.asarray(self[k], float))
        return out + [self["leakage"]]

"""Soil resistance on the bucket: the Fundamental Earthmoving Equation at
the tooth tip (see :mod:`hydrasim.soil.fee`)."""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from hydrasim.components.base import (SIGNAL_IN, SIGNAL_OUT, Component, Output, Param, Port,
                                      State, register)
from hydrasim.numerics import smooth_clip, smooth_pos, table

GRAV = 9.81
SLOPE_MAX = 0.6          # rad: terrain slopes are limited to +-34 deg inside the FEE
SLOPE_BASE = 0.05        # m: half-width of the central difference for the local slope


@njit(cache=True)
def _fee_force(d, wdt, rho, beta, phi, delta, c, gam, vs, alpha, ca):
    """Blade force [N] on the wedge failing at ``beta`` (all angles in rad):
    wedge equilibrium with the surface at slope ``alpha`` (rising ahead of
    the blade), see :mod:`hydrasim.soil.fee`."""
    ca_ = math.cos(alpha)
    s = d * ca_ / math.sin(rho + alpha)            # blade length in the soil
    r = d * ca_ / math.sin(beta - alpha)           # failure plane length
    weight = 0.5 * gam * GRAV * wdt * s * r * math.sin(rho + beta)
    surcharge = vs * gam * GRAV * (s * math.cos(rho) + r * math.cos(beta)) / d
    return ((weight + surcharge) * math.sin(beta + phi) + c * wdt * r * math.cos(phi)
            - ca * wdt * s * math.cos(rho + beta + phi)) / math.sin(rho + delta + beta + phi)


@njit(cache=True)
def fee_least(d, wdt, rho, phi, delta, c, gam, vs, alpha=0.0, ca=0.0):
    """(F [N], beta [rad]): the least force over the failure angle and that
    angle (golden-section search on the wedges in equilibrium, with the
    failure plane reaching the surface: ``alpha < beta < pi - phi - rho -
    delta``)."""
    lo = max(alpha, 0.0) + 1e-3
    hi = min(math.pi - phi - rho - delta, 89.0 * math.pi / 180.0) - 1e-6
    if hi <= lo:
        hi = lo + 1e-3
    g = 0.6180339887498949
    a, b = lo, hi
    x1 = b - g * (b - a)
    x2 = a + g * (b - a)
    f1 = _fee_force(d, wdt, rho, x1, phi, delta, c, gam, vs, alpha, ca)
    f2 = _fee_force(d, wdt, rho, x2, phi, delta, c, gam, vs, alpha, ca)
    for _ in range(40):
        if f1 < f2:
            b, x2, f2 = x2, x1, f1
            x1 = b - g * (b - a)
            f1 = _fee_force(d, wdt, rho, x1, phi, delta, c, gam, vs, alpha, ca)
        else:
            a, x1, f1 = x1, x2, f2
            x2 = a + g * (b - a)
            f2 = _fee_force(d, wdt, rho, x2, phi, delta, c, gam, vs, alpha, ca)
    if f1 < f2:
        return f1, x1
    return f2, x2


@njit(cache=True)
def fee_resistance(d, wdt, rho, phi, delta, c, gam, vs, alpha=0.0, ca=0.0):
    """Least force over the failure angle [N] (see :func:`fee_least`)."""
    return fee_least(d, wdt, rho, phi, delta, c, gam, vs, alpha, ca)[0]


@njit(cache=True)
def force_direction(vx, vz, delta, v_eps):
    """Unit-scaled direction of the soil force on the tip: the reversed tip
    velocity turned by ``delta`` clockwise in the machine frame (x away from
    the machine, z up), i.e. towards the ground for a bucket pulled in;
    magnitude ``|v| / sqrt(|v|^2 + v_eps^2)`` so that it vanishes at rest."""
    sp = math.sqrt(vx * vx + vz * vz + v_eps * v_eps)
    ux, uz = -vx / sp, -vz / sp
    cd, sd = math.cos(delta), math.sin(delta)
    return cd * ux + sd * uz, -sd * ux + cd * uz


@njit(cache=True)
def terrain_slope(tx, tz, x):
    """Slope alpha [rad] of the surface rising towards the machine (-x), by a
    central difference over +-SLOPE_BASE (continuous in x), limited to
    +-SLOPE_MAX."""
    dz = table(tx, tz, x + SLOPE_BASE) - table(tx, tz, x - SLOPE_BASE)
    a = -math.atan(dz / (2.0 * SLOPE_BASE))
    return min(max(a, -SLOPE_MAX), SLOPE_MAX)


INCLUSION_EDGE = 0.02    # m: width of the smoothed edge of a hard inclusion
TURNING_DEPTH = 0.05     # m: the tip's depth over which the turning resistance sets in


@njit(cache=True)
def _window(v, lo, hi):
    e = INCLUSION_EDGE
    a = min(max(-(v - lo) / e, -50.0), 50.0)
    b = min(max((v - hi) / e, -50.0), 50.0)
    return 1.0 / ((1.0 + math.exp(a)) * (1.0 + math.exp(b)))


@njit(cache=True)
def turning_ramp(depth):
    """The share of the turning resistance at tip depth ``depth`` [m]: 0 in
    the air (exactly), 1 from 5.25 cm deep, straight between
    (``(clip(d / 5 cm, 0.05, 1) - 0.05) / 0.95``, corners rounded)."""
    return (smooth_clip(depth / TURNING_DEPTH, 0.05, 1.0, 0.05) - 0.05) / 0.95


@njit(cache=True)
def soil_kernel(t, y, yp, res, w, P, I):
    x, z, vx, vz, th = w[I[0]], w[I[1]], w[I[2]], w[I[3]], w[I[4]]
    s = I[11]
    o = I[12]
    phi, delta, c, gam, wdt, cap, tooth, v_eps, ca = P[0], P[1], P[2], P[3], P[4], P[5], P[6], P[7], P[8]
    n = int(P[9])
    tx = P[10:10 + n]
    tz = P[10 + n:10 + 2 * n]
    surface = table(tx, tz, x)
    depth = smooth_pos(surface - z, 1e-3)
    alpha = terrain_slope(tx, tz, x)
    # rake: inclination of the tooth axis from the horizontal, 15..90 deg
    rho = smooth_clip(math.asin(min(1.0, abs(math.sin(th + tooth)))) + P[17 + 2 * n],
                      0.26, 1.5708, 0.02)
    vs = y[s]
    v_held = min(max(vs, 0.0), cap)
    f = 0.0
    if depth > 0.0:
        dc = P[15 + 2 * n]
        # below a critical depth the soil no longer lifts a wedge to the surface
        d_fee = dc * math.tanh(depth / dc) if dc > 0.0 else depth
        f = fee_resistance(d_fee, wdt, rho, phi, delta, c, gam, P[16 + 2 * n] * v_held,
                           alpha, ca)
        k_inc = P[10 + 2 * n]
        if k_inc != 1.0:                  # the blade's depth inside a harder patch
            z0, z1 = P[13 + 2 * n], min(P[14 + 2 * n], surface)
            d_in = smooth_clip(z1 - z, 0.0, max(z1 - z0, 0.0), INCLUSION_EDGE)
            across = _window(x, P[11 + 2 * n], P[12 + 2 * n])
            if d_in > 1e-6 and across > 1e-12:
                f += (k_inc - 1.0) * across * fee_resistance(d_in, wdt, rho, phi, delta, c,
                                                             gam, 0.0, 0.0, ca)
        k_fill = P[18 + 2 * n]
        if k_fill != 0.0:                 # a bucket coming full cuts less
            f *= 1.0 - k_fill * (v_held / cap) ** P[19 + 2 * n]
        f *= P[20 + 2 * n]                # 0: this soil is not where the run digs
    ex, ez = force_direction(vx, vz, delta, v_eps)
    w[I[5]] = f * ex
    w[I[6]] = f * ez
    w[I[7]] = gam * v_held * P[20 + 2 * n]
    speed = math.sqrt(vx * vx + vz * vz + v_eps * v_eps)
    fill = smooth_clip(1.0 - vs / cap, 0.0, 1.0, 0.02)
    res[s] = yp[s] - wdt * depth * (speed - v_eps) * fill
    w[I[8]] = depth
    c_w = P[21 + 2 * n]
    if c_w > 0.0:            # the soil resists the bucket's body turning in it
        rate = P[22 + 2 * n] if I[9] < 0 else w[I[9]]
        w[I[10]] = -c_w * turning_ramp(depth) * rate * P[20 + 2 * n]
    else:
        w[I[10]] = 0.0
    w[o] = rho
    w[o + 1] = f
    w[o + 2] = alpha


@register
class FEESoil(Component):
    """Soil resistance and payload on the bucket by the Fundamental
    Earthmoving Equation.

    Ports: ``tip_x``, ``tip_z``, ``tip_vx``, ``tip_vz``, ``bucket_abs``
    (signal in: from an ``excavator_linkage``); ``fx``, ``fz`` (signal out,
    N: join to the linkage's ``tip_fx``, ``tip_fz``); ``payload`` (signal
    out, kg: join to the linkage's ``payload``); ``depth`` (signal out, m:
    the tip's depth d below the surface, e.g. for a digging controller);
    ``bucket_rate`` (signal in, rad/s, optional) and ``m`` (signal out, N m):
    the turning resistance below.
    States: ``swept_volume`` V_s [m^3] (differential).
    Parameters: ``phi`` soil friction angle, ``delta`` soil-tool friction
    angle [rad]; ``cohesion`` c [Pa]; ``adhesion`` c_a [Pa] (soil-tool, 0);
    ``density`` gamma [kg/m^3]; ``width`` w [m]; ``capacity`` [m^3] (heaped
    bucket volume, caps V_s); ``terrain_x``, ``terrain_z`` [m] (surface
    profile before the dig, machine frame); ``tooth_angle`` [rad] (tooth
    axis in the bucket frame); ``rake_offset`` [rad] (0: added to the
    tooth's inclination, the rake the soil sees); ``speed_smoothing`` v_eps
    [m/s] (0.02).
    Equations::

        d = max(z_surface(x_tip) - z_tip, 0)          (depth of the tip)
        alpha = -atan(dz_surface/dx)                  (surface rising towards the machine)
        rho = asin|sin(bucket_abs + tooth_angle)| + rake_offset   (15..90 deg)
        F = min over beta of  d^2 w gamma g N_w + c w d N_c + V_s gamma g N_q + c_a w d N_a
        (F_x, F_z) = F R(-delta) (-v) / sqrt(|v|^2 + v_eps^2)
                     (opposes the tip's motion, turned by delta towards the ground)
        dV_s/dt = w d |v| (1 - V_s / capacity)
        payload = gamma min(V_s, capacity)             (soil carried in the bucket)
        F <- (1 - k (min(V_s, capacity) / capacity)^n) F   (the fill relief, below)

    Critical depth ``d_c`` (``critical_depth``, default 0: none): a blade
    cutting deeper than about d_c no longer lifts a wedge of soil to the
    surface; the soil below fails by flowing around and past the blade
    (Godwin and Spoor's critical depth, McKyes ch. 4), so the force stops
    growing with the square of the depth. The wedge is taken at the
    effective depth (smooth, equal to d for d << d_c, tending to d_c)::

        d_FEE = d_c tanh(d / d_c)      (d above: the tip's depth)

    On the field digs the log's statics reads 36 kN at 0.55 m, 90-100 kN at
    1.0-1.3 m and no more at 1.7-2.2 m (docs/soil.md).

    Surcharge share ``k_q`` (``surcharge``, default 1): Luengo's convention
    spreads all of the swept soil V_s over the wedge as a surcharge; the
    soil that went into the bucket does not rest on the wedge ahead of the
    blade, and 0 leaves it out (the carried weight, ``payload``, stays)::

        V_s -> k_q V_s  in the N_q term

    Fill relief (``fill_relief`` k, default 0: none; ``fill_exponent`` n, 8):
    the cutting force falls as the bucket comes full::

        F <- (1 - k (V_held / capacity)^n) F          (V_held = min(V_s, capacity))

    Fitted per soil type on the field digs' statics (hydrasim.soil.soil_types,
    docs/soil.md "Soil types and the fill relief"): k 0.44-0.58, n 8-16, the
    force halving over the last fifth of the fill, where the critical depth
    had stood in for it. What in the soil does it is not established (a full
    bucket that takes no more soil, which then spills past the lip rather than
    fails in a wedge, is one reading).

    Several soils (``soil_name``, default empty: any soil no named model is
    for): a circuit for a
    machine that digs in more than one soil holds one ``fee_soil`` per soil,
    each named by its type as the logs' metas name it (``soil: sandy loam,
    moist`` is of type ``sandy loam``), their ``fx``, ``fz`` and ``payload``
    summed (``sum`` components) into the linkage. Each log then runs with the
    soil its meta names ``present`` (1) and the others absent (0: no force, no
    payload), as it runs in the terrain its meta records (compare.apply_soil;
    ``hydrasim.soil.soil_types.add_soil`` adds a soil to a circuit so); a
    model without a name is present only where no named model is for the
    log's soil.

    A hard inclusion (a boulder, a frozen or compacted patch, a hard layer)
    is the box ``inclusion_x`` = [x0, x1] by ``inclusion_z`` = [z0, z1]
    (machine frame) in which the soil is ``inclusion_factor`` k times
    stronger. The part of the blade inside it, ``d_in``, cuts a second wedge
    of the stronger soil (its top at the box top or the surface, whichever
    is lower; no surcharge)::

        d_in = clip(min(z1, z_surface) - z_tip, 0, min(z1, z_surface) - z0)
        F <- F + (k - 1) window(x_tip; x0, x1) F_FEE(d_in)

    (window and clip smoothed over 2 cm). A blade wholly inside a box that
    reaches the level surface meets k F (less the surcharge and slope terms,
    which the second wedge leaves out); one lifted to the box top meets F,
    so raising the bucket over a hard patch relieves it. Default k = 1 (none).

    Turning resistance (``rotation_damping`` c_w [N m s/rad], default 0:
    none; ports ``bucket_rate`` in, from the linkage's ``bucket_rate`` (free:
    the parameter ``rotation_rate`` [rad/s], 0), and ``m`` out, to its
    ``tip_m``): the soil resists the bucket's body turning
    in it, a moment against the bucket's absolute rotation rate w, set in
    over the tip's first 5 cm of depth::

        M = -c_w ramp(d / 5 cm) w
        ramp(u) = (clip(u, 0.05, 1) - 0.05) / 0.95   (corners rounded over 0.05; 0 at d = 0)

    (the FEE acts at the tip and has no such term; the held-out sandy-loam
    digs' moment residual follows w at 7.8 and 8.0 kN m s/rad, docs/soil.md).

    Outputs: ``rake`` [rad], ``force`` [N], ``slope`` [rad].
    """
    type_name = "fee_soil"
    ports = (Port("tip_x", SIGNAL_IN), Port("tip_z", SIGNAL_IN), Port("tip_vx", SIGNAL_IN),
             Port("tip_vz", SIGNAL_IN), Port("bucket_abs", SIGNAL_IN),
             Port("fx", SIGNAL_OUT, "soil force on the tip x [N]"),
             Port("fz", SIGNAL_OUT, "soil force on the tip z [N]"),
             Port("payload", SIGNAL_OUT, "soil mass carried in the bucket [kg]"),
             Port("depth", SIGNAL_OUT, "depth of the tooth tip below the surface [m]"),
             Port("bucket_rate", SIGNAL_IN, "the bucket's absolute rotation rate [rad/s]",
                  "rotation_rate"),
             Port("m", SIGNAL_OUT, "soil moment on the bucket [N m] (join to the linkage's "
                  "tip_m)"))
    params = (Param("phi", "rad", None, "soil internal friction angle", "positive"),
              Param("delta", "rad", None, "soil-tool friction angle", "nonnegative"),
              Param("cohesion", "Pa", 0.0, "cohesion", "nonnegative"),
              Param("density", "kg/m^3", 1700.0, "soil unit mass", "positive"),
              Param("width", "m", None, "bucket width", "positive"),
              Param("capacity", "m^3", 1.0, "bucket heaped capacity", "positive"),
              Param("terrain_x", "m", None, "terrain profile x", kind="table"),
              Param("terrain_z", "m", None, "terrain profile z", kind="table"),
              Param("tooth_angle", "rad", 0.0, "tooth axis in the bucket frame"),
              Param("speed_smoothing", "m/s", 0.02, "speed rounding at rest", "positive"),
              Param("adhesion", "Pa", 0.0, "soil-tool adhesion", "nonnegative"),
              Param("inclusion_factor", "1", 1.0, "soil strength factor inside the inclusion",
                    "positive"),
              Param("inclusion_x", "m", [0.0, 0.0], "inclusion x range [x0, x1]", kind="table"),
              Param("inclusion_z", "m", [0.0, 0.0], "inclusion z range [z0, z1]", kind="table"),
              Param("critical_depth", "m", 0.0, "depth where the wedge stops deepening "
                    "(0: none)", "nonnegative"),
              Param("surcharge", "1", 1.0, "share of the swept soil that loads the wedge",
                    "nonnegative"),
              Param("rake_offset", "rad", 0.0, "added to the tooth's inclination to give "
                    "the rake the soil sees (then limited to 15..90 deg)"),
              Param("fill_relief", "1", 0.0, "share of the cutting force lost when the bucket "
                    "is full (0: none)", "fraction"),
              Param("fill_exponent", "1", 8.0, "how late in the fill the force falls",
                    "positive"),
              Param("soil_name", "", "", "the soil type this model is of, as a log's meta "
                    "names it (the text before the first comma; empty: any)", kind="str"),
              Param("present", "1", 1.0, "1: the run digs in this soil, 0: not (set per log "
                    "from its meta when soil_name is given)", "nonnegative"),
              Param("rotation_damping", "N*m*s/rad", 0.0, "the soil's resistance to the "
                    "bucket turning in it: a moment -c_w w (0: none)", "nonnegative"),
              Param("rotation_rate", "rad/s", 0.0, "the bucket's rotation rate when "
                    "bucket_rate is free"))
    states = (State("swept_volume", "m^3", "diff", 1e-2, "soil swept by the bucket"),)
    outputs = (Output("rake", "rad"), Output("force", "N"), Output("slope", "rad"))
    kernel = soil_kernel

    def validate(self):
        tx, tz = self["terrain_x"], self["terrain_z"]
        if tx.size != tz.size or tx.size < 2 or np.any(np.diff(tx) <= 0):
            return [("terrain_x", "terrain_x must increase and have as many values as terrain_z")]
        for key in ("inclusion_x", "inclusion_z"):
            v = self[key]
            if v.size != 2 or not v[0] <= v[1]:
                return [(key, f"{key} takes two values [low, high], low <= high")]
        return []

    def pack(self, fluid):
        tx, tz = self["terrain_x"], self["terrain_z"]
        return [self["phi"], self["delta"], self["cohesion"], self["density"], self["width"],
                self["capacity"], self["tooth_angle"], self["speed_smoothing"],
                self["adhesion"], float(tx.size)] + list(tx) + list(tz) + \
            [self["inclusion_factor"], *self["inclusion_x"], *self["inclusion_z"],
             self["critical_depth"], self["surcharge"], self["rake_offset"],
             self["fill_relief"], self["fill_exponent"], self["present"],
             self["rotation_damping"], self["rotation_rate"]]

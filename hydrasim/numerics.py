"""Smooth building blocks for right-hand sides that BDF can integrate.

Every function here is compiled with numba (``njit``) and is C^1 or better:
sqrt, sign, max and dead zones are regularised over a small width so that
IDA's Newton iteration sees a continuous Jacobian.
"""
from __future__ import annotations

import math

from numba import njit

SQRT2 = math.sqrt(2.0)


@njit(cache=True)
def orifice_flow(cd_area, rho, dp, p_tr):
    """Turbulent orifice flow, laminar near zero [m^3/s].

    ``Q = Cd A sqrt(2/rho) dp / (dp^2 + p_tr^2)^(1/4)``: equals the
    turbulent law ``Cd A sqrt(2|dp|/rho) sign(dp)`` for ``|dp| >> p_tr`` and
    is linear in ``dp`` for ``|dp| << p_tr``.
    """
    return cd_area * math.sqrt(2.0 / rho) * dp / math.sqrt(math.sqrt(dp * dp + p_tr * p_tr))


@njit(cache=True)
def smooth_pos(x, eps):
    """max(x, 0) with a C^1 quadratic corner on [-eps, eps]: exact (0 or x)
    outside the corner, ``(x + eps)^2 / (4 eps)`` inside."""
    if x >= eps:
        return x
    if x <= -eps:
        return 0.0
    return (x + eps) * (x + eps) / (4.0 * eps)


@njit(cache=True)
def smooth_sign(x, eps):
    """sign(x) rounded over width eps: ``tanh(x / eps)``."""
    return math.tanh(x / eps)


@njit(cache=True)
def smooth_clip(x, lo, hi, eps):
    """x limited to [lo, hi] with C^1 corners of half-width eps (exact
    inside [lo + eps, hi - eps] and outside the corners)."""
    return lo + smooth_pos(x - lo, eps) - smooth_pos(x - hi, eps)


@njit(cache=True)
def table(xs, ys, x):
    """Piecewise-linear table lookup, held constant beyond the ends."""
    n = xs.shape[0]
    if x <= xs[0]:
        return ys[0]
    if x >= xs[n - 1]:
        return ys[n - 1]
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if xs[mid] <= x:
            lo = mid
        else:
            hi = mid
    f = (x - xs[lo]) / (xs[hi] - xs[lo])
    return ys[lo] + f * (ys[hi] - ys[lo])


@njit(cache=True)
def end_stop_force(x, v, x_min, x_max, k, c, eps):
    """Penalty force of two end stops at x_min and x_max [N].

    Penetration ``d = smooth_pos(x_min - x)`` (lower) and
    ``smooth_pos(x - x_max)`` (upper); ``F = k d + c d/eps_d * v`` pushes
    back into the stroke; the damping is scaled by the penetration so it
    vanishes smoothly inside the stroke (no sticky stops).
    """
    d_lo = smooth_pos(x_min - x, eps)
    d_hi = smooth_pos(x - x_max, eps)
    f = k * (d_lo - d_hi)
    # damping acts only when in contact: weight by contact depth
    w_lo = d_lo / (d_lo + eps)
    w_hi = d_hi / (d_hi + eps)
    f -= c * (w_lo + w_hi) * v
    return f


@njit(cache=True)
def ramp_c1(x, eps):
    """max(x, 0) with a C^1 quadratic corner over [0, eps]; exactly 0 for x <= 0
    (a closed metering edge really is closed)."""
    if x <= 0.0:
        return 0.0
    if x >= eps:
        return x - 0.5 * eps
    return 0.5 * x * x / eps

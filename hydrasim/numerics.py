"""Smooth building blocks for right-hand sides that BDF can integrate.

Every function here is compiled with numba (``njit``) and is C^1 or better:
sqrt, sign, max and dead zones are regularised over a small width so that
IDA's Newton iteration sees a continuous Jacobian.
"""
from __future__ import annotations

import math

import numpy as np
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

    Penetration ``d_lo = smooth_pos(x_min - x)``, ``d_hi = smooth_pos(x - x_max)``;
    ``F = k (d_lo - d_hi)`` pushes back into the stroke, and a damper ``c``
    acts only while the body moves further into a stop (weighted by the
    contact depth), so the stop absorbs the impact without holding the body
    when the load pulls it away.
    """
    d_lo = smooth_pos(x_min - x, eps)
    d_hi = smooth_pos(x - x_max, eps)
    f = k * (d_lo - d_hi)
    if d_lo > 0.0 or d_hi > 0.0:
        ev = 1e-4
        v_in_lo = smooth_pos(-v, ev)      # speed towards the lower stop
        v_in_hi = smooth_pos(v, ev)       # speed towards the upper stop
        f += c * (d_lo / (d_lo + eps) * v_in_lo - d_hi / (d_hi + eps) * v_in_hi)
    return f


@njit(cache=True)
def hermite(t, y, yp, tq):
    """Cubic Hermite interpolation of states ``y`` and derivatives ``yp``
    given at the solver's steps ``t`` onto the times ``tq`` (4th-order
    accurate between steps); returns (y(tq), y'(tq))."""
    nq = tq.shape[0]
    n = y.shape[1]
    yq = np.empty((nq, n))
    dq = np.empty((nq, n))
    if t.shape[0] == 1:
        for k in range(nq):
            yq[k, :] = y[0]
            dq[k, :] = yp[0]
        return yq, dq
    i = 0
    for k in range(nq):
        while i < t.shape[0] - 2 and t[i + 1] <= tq[k]:
            i += 1
        h = t[i + 1] - t[i]
        s = (tq[k] - t[i]) / h
        s2 = s * s
        s3 = s2 * s
        h00 = 2 * s3 - 3 * s2 + 1
        h10 = (s3 - 2 * s2 + s) * h
        h01 = -2 * s3 + 3 * s2
        h11 = (s3 - s2) * h
        g00 = (6 * s2 - 6 * s) / h
        g10 = 3 * s2 - 4 * s + 1
        g01 = (-6 * s2 + 6 * s) / h
        g11 = 3 * s2 - 2 * s
        for j in range(n):
            yq[k, j] = h00 * y[i, j] + h10 * yp[i, j] + h01 * y[i + 1, j] + h11 * yp[i + 1, j]
            dq[k, j] = g00 * y[i, j] + g10 * yp[i, j] + g01 * y[i + 1, j] + g11 * yp[i + 1, j]
    return yq, dq

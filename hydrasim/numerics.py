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
def table_uniform(x0, inv_dx, ys, x):
    """:func:`table` on the uniform grid ``x0 + k / inv_dx`` (a field log's
    time column): the interval is found by division instead of a search."""
    n = ys.shape[0]
    u = (x - x0) * inv_dx
    if u <= 0.0:
        return ys[0]
    if u >= n - 1:
        return ys[n - 1]
    k = int(u)
    f = u - k
    return ys[k] + f * (ys[k + 1] - ys[k])


@njit(cache=True)
def end_stop_force(x, v, x_min, x_max, k, c, eps):
    """Penalty force of two end stops at x_min and x_max [N].

    Penetration ``d_lo = smooth_pos(x_min - x)``, ``d_hi = smooth_pos(x - x_max)``,
    speed into the stop ``v_in`` (``-v`` at the lower stop, ``v`` at the upper).
    Per stop a spring and a damper weighted by the contact depth (Hunt and
    Crossley's idea: the damping fades in with the penetration, so the force
    is continuous at first contact), in both directions of motion, and the
    stop only pushes::

        F_n = max(k d + c d / (d + eps) v_in, 0)
        F   = F_n,lo - F_n,hi

    A body resting on a stop is damped (it does not ring on the stop spring),
    and a load pulling it away is never held back.
    """
    f = 0.0
    d_lo = smooth_pos(x_min - x, eps)
    if d_lo > 0.0:
        f_lo = k * d_lo - c * d_lo / (d_lo + eps) * v
        if f_lo > 0.0:
            f += f_lo
    d_hi = smooth_pos(x - x_max, eps)
    if d_hi > 0.0:
        f_hi = k * d_hi + c * d_hi / (d_hi + eps) * v
        if f_hi > 0.0:
            f -= f_hi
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

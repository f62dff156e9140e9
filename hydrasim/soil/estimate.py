"""Soil estimation from digs (Luengo, Singh and Cannon 1998): fit the soil
parameters of the analytical model (the FEE) or the coefficients of the
empirical lumped model to measured tip forces along the dig geometry
(:mod:`hydrasim.soil.dig`).

Analytical model: ``Psi = (phi, delta, c, gamma)``. What the linkage's
inverse dynamics reads at the tip (without payload) is, per sample,
the soil's cutting force plus the weight of the soil carried in the bucket::

    W_model = F_FEE(d, rho, V_s, alpha; Psi) (e_x(delta), e_z(delta), 0)
              + gamma V_s payload_wrench

with ``F_FEE`` the least force over the failure angle (:func:`fee_least`,
the same compiled code as the ``fee_soil`` component) and ``e`` its
direction: the reversed tip velocity turned by ``delta`` towards the ground
(:func:`hydrasim.components.soil.force_direction`). Least squares on the
three wrench components (the moment divided by ``MOMENT_ARM``), on samples
in the soil with the tip moving (the FEE describes soil failing in front of
a moving tool). The direction carries ``delta``, the magnitude ``phi`` and
``c``, the weight of the carried soil and of the wedge ``gamma``; from the
magnitude alone phi and delta would trade off (correlation -1).

Global stage: a Latin hypercube of starts inside the bounds, the best few
refined by a bounded trust-region least squares (scipy) with the exact
Jacobian: at the least-force angle ``dF/dbeta = 0``, so ``dF/dPsi`` is the
partial derivative at fixed ``beta`` (envelope theorem); the direction turns
with ``de/d delta = (e_z, -e_x)``. Uncertainty: the covariance
``s^2 (J^T J)^-1`` at the optimum, ``s^2`` the residual variance.

Empirical model: per force component (F_x, F_z, tip moment) a linear
combination of the basis ``(d^2, cos rho, alpha, V_s, 1)``, by linear least
squares (columns that do not vary in the data are left out).
"""
from __future__ import annotations

import math
import os
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field

import numpy as np
from numba import njit
from scipy.optimize import least_squares
from scipy.stats import qmc

from hydrasim.components.soil import _fee_force, fee_least, force_direction
from hydrasim.soil.dig import DigGeometry

NAMES = ("phi", "delta", "cohesion", "gamma")
UNITS = ("rad", "rad", "Pa", "kg/m^3")
#: default bounds: friction angles 10-55 / 2-40 deg, cohesion 0-100 kPa, unit mass 800-3000
BOUNDS = (np.array([math.radians(10), math.radians(2), 0.0, 800.0]),
          np.array([math.radians(55), math.radians(40), 100e3, 3000.0]))
_SCALE = np.array([1.0, 1.0, 1e4, 1e3])      # optimiser works on Psi / scale
MOMENT_ARM = 1.0                              # m: moment residuals are divided by this
MIN_SPEED = 0.05                              # m/s: samples used by default move faster
V_EPS = 0.02                                  # m/s: as the fee_soil component


@njit(cache=True)
def fee_wrench_jacobian(d, w, rho, vs, vq, alpha, vx, vz, pw, phi, delta, c, gam):
    """Model wrench (n, 3) as the payload-free inverse dynamics reads it, and
    its partials (n, 3, 4) with respect to Psi (see module docstring); ``d``
    the wedge's depth (the critical depth applied), ``vs`` the carried
    volume, ``vq`` the surcharge volume."""
    n = d.shape[0]
    W = np.zeros((n, 3))
    J = np.zeros((n, 3, 4))
    h = 1e-6
    for k in range(n):
        ex, ez = force_direction(vx[k], vz[k], delta, V_EPS)
        W[k, :] = gam * vs[k] * pw[k, :]
        J[k, :, 3] = vs[k] * pw[k, :]
        if d[k] <= 0.0:
            continue
        q = vq[k]
        f, b = fee_least(d[k], w, rho[k], phi, delta, c, gam, q, alpha[k])
        g = np.zeros(4)
        g[0] = (_fee_force(d[k], w, rho[k], b, phi + h, delta, c, gam, q, alpha[k], 0.0)
                - _fee_force(d[k], w, rho[k], b, phi - h, delta, c, gam, q, alpha[k], 0.0)) / (2 * h)
        g[1] = (_fee_force(d[k], w, rho[k], b, phi, delta + h, c, gam, q, alpha[k], 0.0)
                - _fee_force(d[k], w, rho[k], b, phi, delta - h, c, gam, q, alpha[k], 0.0)) / (2 * h)
        g[2] = _fee_force(d[k], w, rho[k], b, phi, delta, 1.0, 0.0, q, alpha[k], 0.0)  # F is linear
        g[3] = _fee_force(d[k], w, rho[k], b, phi, delta, 0.0, 1.0, q, alpha[k], 0.0)  # in c, gamma
        W[k, 0] += f * ex
        W[k, 1] += f * ez
        for i in range(4):
            J[k, 0, i] += g[i] * ex
            J[k, 1, i] += g[i] * ez
        J[k, 0, 1] += f * ez                     # the direction turns with delta
        J[k, 1, 1] -= f * ex
    return W, J


def wedge_depth(depth, critical_depth: float = 0.0):
    """Depth of the failing wedge [m]: ``d_c tanh(d / d_c)`` below a critical
    depth ``d_c`` > 0 (the ``fee_soil`` component's law), else ``d``."""
    depth = np.asarray(depth, float)
    return critical_depth * np.tanh(depth / critical_depth) if critical_depth > 0 else depth


def _geometry(geom, m, critical_depth=0.0, surcharge=1.0):
    """What the model needs per sample (on the samples ``m``)."""
    c = np.ascontiguousarray
    held = np.clip(geom.swept_volume, 0.0, geom.capacity)
    pw = geom.payload_wrench if geom.payload_wrench is not None else np.zeros((len(geom.t), 3))
    pw = np.nan_to_num(pw)
    return (c(wedge_depth(geom.depth[m], critical_depth)), c(geom.rake[m]), c(held[m]),
            c(surcharge * held[m]), c(geom.alpha[m]), c(geom.vx[m]), c(geom.vz[m]), c(pw[m]))


def _arrays(geom, mask, critical_depth=0.0, surcharge=1.0):
    m = np.asarray(mask, bool) & np.isfinite(geom.fx) & np.isfinite(geom.fz) & \
        np.isfinite(geom.moment)
    return (_geometry(geom, m, critical_depth, surcharge),
            np.column_stack([geom.fx[m], geom.fz[m], geom.moment[m]]))


def default_mask(geom, min_depth: float = 0.02, min_speed: float = MIN_SPEED) -> np.ndarray:
    """Samples an estimator uses: tip in the soil and moving, its wrench read
    (a gap left in a log leaves the wrench, and the rates the inverse
    dynamics take over their window, unread)."""
    read = np.isfinite(geom.fx) & np.isfinite(geom.fz) & np.isfinite(geom.moment)
    if geom.payload_wrench is not None:
        read &= np.all(np.isfinite(geom.payload_wrench), axis=1)
    return geom.in_soil(min_depth) & (geom.speed > min_speed) & read


def model_wrench(geom, psi, mask=None, critical_depth: float = 0.0,
                 surcharge: float = 1.0) -> np.ndarray:
    """(n, 3) wrench [N, N, N m] the payload-free inverse dynamics would read
    for soil ``psi`` = (phi, delta, c, gamma) on the samples ``mask``, with
    the ``fee_soil`` component's ``critical_depth`` [m] (0: none) and
    ``surcharge`` share."""
    m = np.ones(len(geom.t), bool) if mask is None else np.asarray(mask, bool)
    d, *rest = _geometry(geom, m, critical_depth, surcharge)
    W, _ = fee_wrench_jacobian(d, geom.width, *rest, *map(float, psi))
    return W


@dataclass
class FEEFit:
    """Fitted soil: values and standard errors in SI (rad, Pa, kg/m^3)."""
    values: np.ndarray
    std: np.ndarray
    correlation: np.ndarray
    rms: float                     # residual RMS of the force components [N]
    n: int                         # samples used
    seconds: float                 # wall time of the fit
    starts: int
    critical_depth: float = 0.0    # [m] of the law fitted with (0: none)
    surcharge: float = 1.0         # share of the swept soil loading the wedge
    rake_offset: float = 0.0       # [rad] the geometry's (see fit_fee_rake)

    def params(self) -> dict:
        return dict(zip(NAMES, self.values))

    def predict_wrench(self, geom, mask=None) -> np.ndarray:
        """Tip wrench (fx, fz [N], moment [N m]) of the fitted law on ``geom``,
        at the fit's own rake: the tooth's inclination plus ``rake_offset``
        (``geom.with_rake_offset`` is applied here; it sets the rake from the
        inclination, so a geometry already offset gives the same answer)."""
        if self.rake_offset:
            if geom.inclination is None:
                raise ValueError("this fit has a rake offset: the dig geometry needs its "
                                 "tooth inclination (make it with hydrasim.soil.dig.from_log)")
            geom = geom.with_rake_offset(self.rake_offset)
        return model_wrench(geom, self.values, mask, self.critical_depth, self.surcharge)

    def predict(self, geom, mask=None) -> np.ndarray:
        """Tip force magnitude [N] as the payload-free inverse dynamics reads
        it (soil force plus carried soil), comparable with ``geom.force``."""
        W = self.predict_wrench(geom, mask)
        return np.hypot(W[:, 0], W[:, 1])

    def table(self) -> str:
        rows = ["| parameter | value | std error |", "|---|---|---|"]
        for k, (name, unit) in enumerate(zip(NAMES, UNITS)):
            v, s = self.values[k], self.std[k]
            if unit == "rad":
                rows.append(f"| {name} [deg] | {math.degrees(v):.2f} | {math.degrees(s):.2f} |")
            else:
                rows.append(f"| {name} [{unit}] | {v:.4g} | {s:.2g} |")
        return "\n".join(rows)


def fit_fee(geom, mask=None, bounds=BOUNDS, fixed: dict | None = None, starts: int = 16,
            refine: int = 3, seed: int = 0, moment_arm: float | None = MOMENT_ARM,
            critical_depth: float = 0.0, surcharge: float = 1.0) -> FEEFit:
    """Fit Psi = (phi, delta, c, gamma) to the measured tip wrench on the
    samples ``mask`` (default: :func:`default_mask`; see module docstring);
    ``fixed`` holds some of them (name -> value in SI); ``moment_arm`` [m]
    divides the moment residuals (None: fit the force components only);
    ``critical_depth``, ``surcharge``: the law's (see :func:`fit_fee_deep`)."""
    t0 = time.perf_counter()
    mask = default_mask(geom) if mask is None else mask
    (d, rho, vs, vq, al, vx, vz, pw), W_meas = _arrays(geom, mask, critical_depth, surcharge)
    fixed = dict(fixed or {})
    unknown = [k for k in fixed if k not in NAMES]
    if unknown:
        raise ValueError(f"unknown soil parameter(s) {unknown}: use {', '.join(NAMES)}")
    free = np.array([k for k, n in enumerate(NAMES) if n not in fixed], int)
    base = np.array([fixed.get(n, np.nan) for n in NAMES], float)
    if d.size < len(free) + 4:
        raise ValueError(f"{d.size} samples in the soil: too few to fit {len(free)} soil "
                         "parameters")
    w = geom.width
    lo, hi = (bounds[0] / _SCALE)[free], (bounds[1] / _SCALE)[free]
    weights = np.array([1.0, 1.0, 0.0 if moment_arm is None else 1.0 / moment_arm])
    scale_f = max(float(np.median(np.hypot(W_meas[:, 0], W_meas[:, 1]))), 1.0)

    def full(u):
        p = base.copy()
        p[free] = u * _SCALE[free]
        return p

    last = {}

    def model(u):       # least_squares asks for the residual, then the Jacobian, at one point
        key = u.tobytes()
        if key not in last:
            last.clear()
            last[key] = fee_wrench_jacobian(d, w, rho, vs, vq, al, vx, vz, pw, *full(u))
        return last[key]

    def res(u):
        return ((model(u)[0] - W_meas) * weights).ravel() / scale_f

    def jac(u):
        J = model(u)[1] * weights[None, :, None]
        return J.reshape(-1, 4)[:, free] * _SCALE[free] / scale_f

    pts = qmc.scale(qmc.LatinHypercube(d=len(free), seed=seed).random(starts), lo, hi)
    cost = np.array([np.sum(res(u) ** 2) for u in pts])
    best = None
    for u0 in pts[np.argsort(cost)[:refine]]:
        sol = least_squares(res, u0, jac=jac, bounds=(lo, hi), method="trf", x_scale="jac",
                            xtol=1e-10, ftol=1e-10)
        if best is None or sol.cost < best.cost:
            best = sol
    p = full(best.x)
    r = best.fun * scale_f
    J = jac(best.x) * scale_f / _SCALE[free]      # d residual / dPsi in SI, free parameters
    s2 = float(r @ r) / max(r.size - len(free), 1)
    std = np.zeros(4)
    corr = np.full((4, 4), np.nan)
    try:
        cov = s2 * np.linalg.inv(J.T @ J)
        sf = np.sqrt(np.maximum(np.diag(cov), 0.0))
        std[free] = sf
        corr[np.ix_(free, free)] = cov / np.outer(sf, sf)
    except np.linalg.LinAlgError:
        std[free] = np.inf
    rf = r.reshape(-1, 3)[:, :2]
    return FEEFit(p, std, corr, float(np.sqrt(np.mean(rf ** 2))), int(d.size),
                  time.perf_counter() - t0, starts, critical_depth, surcharge)


#: critical depths [m] the profile of :func:`fit_fee_deep` tries first
DEEP_GRID = (0.4, 0.6, 0.8, 1.0, 1.3, 1.7, 2.2, 3.0)


def fit_fee_deep(geom, mask=None, surcharge: float = 1.0, grid=DEEP_GRID, **kw) -> FEEFit:
    """Psi and the critical depth d_c (the ``fee_soil`` component's law,
    :func:`wedge_depth`): d_c by its profile (Psi fitted at each d_c of
    ``grid``, then a golden-section refinement between the neighbours of the
    best; the least residual wins), Psi by :func:`fit_fee` at it (``kw``).
    The returned fit's ``critical_depth`` is d_c; its intervals are Psi's at
    that d_c."""
    t0 = time.perf_counter()
    grid = sorted(float(g) for g in grid)
    fits = {dc: fit_fee(geom, mask, critical_depth=dc, surcharge=surcharge, **kw) for dc in grid}

    def rms(dc):
        if dc not in fits:
            fits[dc] = fit_fee(geom, mask, critical_depth=dc, surcharge=surcharge, **kw)
        return fits[dc].rms
    k = min(range(len(grid)), key=lambda i: fits[grid[i]].rms)
    a, b = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
    g = 0.6180339887498949
    x1, x2 = b - g * (b - a), a + g * (b - a)
    for _ in range(8):
        if rms(x1) < rms(x2):
            b, x2 = x2, x1
            x1 = b - g * (b - a)
        else:
            a, x1 = x1, x2
            x2 = a + g * (b - a)
    best = min(fits.values(), key=lambda f: f.rms)
    best.seconds = time.perf_counter() - t0
    return best


#: rake offsets [deg] the profile of :func:`fit_fee_rake` tries first
RAKE_GRID = (0.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0)
#: how far [deg] a rake-offset profile walks past its grid's edge: from 90 deg on
#: every tooth inclination is clipped to the 90 deg rake (a vertical blade)
OFFSET_LIMITS = (-45.0, 90.0)


def walk_offsets(grid, best, run, limits=OFFSET_LIMITS) -> None:
    """Walk a rake-offset profile past its grid's edge while its best point
    lies on that edge: ``run(offsets)`` fits the given offsets [deg],
    ``best()`` returns the best offset so far. A best point on the edge of
    the grid is no optimum: the grid, not the logs, stopped it (the sandy
    loam of dig_1m sits on the 40 deg edge and wants 75 deg or more). The
    walk steps by the grid's spacing and stops at ``limits`` [deg] or where
    the profile turns up."""
    pts = sorted(float(g) for g in grid)
    step = min((b - a for a, b in zip(pts, pts[1:])), default=5.0)
    lo, hi = pts[0], pts[-1]
    while True:
        b = best()
        if abs(b - hi) < 1e-9 and hi + step <= limits[1] + 1e-9:
            hi += step
            run((hi,))
        elif abs(b - lo) < 1e-9 and lo - step >= limits[0] - 1e-9:
            lo -= step
            run((lo,))
        else:
            return


def refined(best: float, refine: float, limits=OFFSET_LIMITS) -> list[float]:
    """The offsets [deg] +-``refine`` around ``best`` that lie within ``limits``."""
    return [o for o in (best - refine, best + refine) if limits[0] <= o <= limits[1]]


def _deep_at_offset(args):
    """One point of the rake-offset profile (a process-pool job)."""
    geom, mask, deg, kw = args
    f = fit_fee_deep(geom.with_rake_offset(math.radians(deg)), mask, **kw)
    f.rake_offset = math.radians(deg)
    return deg, f


def fit_fee_rake(geom, grid=RAKE_GRID, refine: float = 2.5, workers: int | None = None,
                 **kw) -> FEEFit:
    """The deep-cut law (:func:`fit_fee_deep`, ``kw``) with the rake offset of
    the ``fee_soil`` component by its profile: the rake the soil sees is the
    tooth's inclination plus an offset (limited to 15..90 deg). Fitted at the
    offsets of ``grid`` [deg], past its edge while the best lies on it
    (:func:`walk_offsets`), then at +-``refine`` [deg] around the best; the
    least residual wins. ``geom`` needs its ``inclination`` (as
    :func:`hydrasim.soil.dig.from_log` gives). The profile's points run in
    ``workers`` processes (default: every core; 1: in this process; the
    answer is the same). The returned fit's ``rake_offset`` [rad] is the
    offset; predict with ``geom.with_rake_offset(fit.rake_offset)``."""
    if geom.inclination is None:
        raise ValueError("the dig geometry has no tooth inclination (make it with "
                         "hydrasim.soil.dig.from_log)")
    t0 = time.perf_counter()
    mask = kw.pop("mask", None)
    mask = default_mask(geom) if mask is None else mask
    workers = workers or os.cpu_count() or 1
    pool = ProcessPoolExecutor(min(workers, len(grid))) if workers > 1 else None
    fits = {}

    def run(degs):
        jobs = [(geom, mask, float(d), kw) for d in degs if float(d) not in fits]
        done = pool.map(_deep_at_offset, jobs) if pool else map(_deep_at_offset, jobs)
        fits.update(done)
    try:
        run(grid)

        def best():
            return math.degrees(min(fits.values(), key=lambda f: f.rms).rake_offset)
        walk_offsets(grid, best, run)
        run(refined(best(), refine))
    finally:
        if pool:
            pool.shutdown()
    best = min(fits.values(), key=lambda f: f.rms)
    best.seconds = time.perf_counter() - t0
    return best


BASIS = ("d^2", "cos rho", "alpha", "V_s", "1")
TARGETS = ("fx", "fz", "moment")


def _basis(geom, m):
    return np.column_stack([geom.depth[m] ** 2, np.cos(geom.rake[m]), geom.alpha[m],
                            geom.swept_volume[m], np.ones(int(np.count_nonzero(m)))])


@dataclass
class EmpiricalFit:
    """Coefficients per target (F_x, F_z [N], moment [N m]) on BASIS; a
    basis column left out of the fit has coefficient 0."""
    coef: dict = field(default_factory=dict)
    used: np.ndarray = None
    n: int = 0
    seconds: float = 0.0

    def predict(self, geom, mask=None) -> dict:
        m = np.ones(len(geom.t), bool) if mask is None else np.asarray(mask, bool)
        A = _basis(geom, m)
        return {k: A @ c for k, c in self.coef.items()}

    def predict_force(self, geom, mask=None) -> np.ndarray:
        p = self.predict(geom, mask)
        return np.hypot(p["fx"], p["fz"])


def fit_empirical(geom, mask) -> EmpiricalFit:
    """Linear regression of F_x, F_z and the tip moment on the basis."""
    t0 = time.perf_counter()
    m = np.asarray(mask, bool) & np.isfinite(geom.fx) & np.isfinite(geom.fz) & \
        np.isfinite(geom.moment)
    A = _basis(geom, m)
    used = np.ptp(A, axis=0) > 1e-12
    used[-1] = True                               # the constant
    fit = EmpiricalFit(used=used, n=int(m.sum()))
    for k in TARGETS:
        c = np.zeros(A.shape[1])
        c[used] = np.linalg.lstsq(A[:, used], getattr(geom, k)[m], rcond=None)[0]
        fit.coef[k] = c
    fit.seconds = time.perf_counter() - t0
    return fit


@dataclass
class Prediction:
    """One step of :func:`cross_validate`: the dig predicted, mean absolute
    error of the tip force magnitude [N] of each model, the dig's peak."""
    dig: str
    samples: int
    mae_analytical: float
    mae_empirical: float
    peak: float
    fit: FEEFit


def cross_validate(digs: dict, window: int = 300, fixed: dict | None = None,
                   seed: int = 0, deep: bool = False, rake: bool = False) -> list[Prediction]:
    """The protocol of Luengo, Singh and Cannon: walk through the digs in
    order; before each dig (from the second on) fit both models on the last
    ``window`` usable samples (:func:`default_mask`) seen so far, then predict
    that whole dig. ``digs``: name -> DigGeometry, in the order dug. Error:
    mean absolute difference of the tip force magnitude (as the payload-free
    inverse dynamics reads it) over the dig's usable samples. ``deep``: the
    analytical model is the deep-cut law (:func:`fit_fee_deep`, no
    surcharge) instead of the plain FEE; ``rake``: the deep-cut law with the
    rake offset by its profile (:func:`fit_fee_rake`; the digs need their
    ``inclination``)."""
    names = list(digs)
    out = []
    for k in range(1, len(names)):
        seen = DigGeometry.concat([digs[n] for n in names[:k]])
        use = np.flatnonzero(default_mask(seen))[-window:]
        train = np.zeros(len(seen.t), bool)
        train[use] = True
        if rake:
            fee = fit_fee_rake(seen, mask=train, surcharge=0.0, fixed=fixed, seed=seed)
        elif deep:
            fee = fit_fee_deep(seen, train, surcharge=0.0, fixed=fixed, seed=seed)
        else:
            fee = fit_fee(seen, train, fixed=fixed, seed=seed)
        emp = fit_empirical(seen, train)
        g = digs[names[k]]
        m = default_mask(g) & np.isfinite(g.fx) & np.isfinite(g.fz)
        f = g.force[m]
        out.append(Prediction(names[k], int(m.sum()),
                              float(np.mean(np.abs(fee.predict(g, m) - f))),
                              float(np.mean(np.abs(emp.predict_force(g, m) - f))),
                              float(np.max(f)), fee))
    return out

"""Soil estimation from digs (Luengo, Singh and Cannon 1998): fit the soil
parameters of the analytical model (the FEE) or the coefficients of the
empirical lumped model to measured tip forces along the dig geometry
(:mod:`hydrasim.soil.dig`).

Analytical model: ``Psi = (phi, delta, c, gamma)``; the force magnitude is
the FEE least force over the failure angle (:func:`fee_least`, the same code
the ``fee_soil`` component runs)::

    minimise  sum_k (F_FEE(d_k, rho_k, V_s,k; Psi) - |F_meas,k|)^2

Global stage: a Latin hypercube of starts inside the bounds, the best few
refined by a bounded trust-region least squares (scipy) with the exact
Jacobian: at the least-force angle ``dF/dbeta = 0``, so ``dF/dPsi`` is the
partial derivative at fixed ``beta`` (envelope theorem). Uncertainty: the
covariance ``s^2 (J^T J)^-1`` at the optimum, ``s^2`` the residual variance.

Empirical model: per force component (F_x, F_z, tip moment) a linear
combination of the basis ``(d^2, cos rho, alpha, V_s, 1)``, by linear least
squares (columns that do not vary in the data are left out).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from numba import njit
from scipy.optimize import least_squares
from scipy.stats import qmc

from hydrasim.components.soil import _fee_force, fee_least

NAMES = ("phi", "delta", "cohesion", "gamma")
UNITS = ("rad", "rad", "Pa", "kg/m^3")
#: default bounds: friction angles 10-55 / 2-40 deg, cohesion 0-100 kPa, unit mass 800-3000
BOUNDS = (np.array([math.radians(10), math.radians(2), 0.0, 800.0]),
          np.array([math.radians(55), math.radians(40), 100e3, 3000.0]))
_SCALE = np.array([1.0, 1.0, 1e4, 1e3])      # optimiser works on Psi / scale


@njit(cache=True)
def fee_forces(d, w, rho, vs, phi, delta, c, gam):
    """Least FEE force [N] per sample (0 where the tip is not in the soil)."""
    n = d.shape[0]
    out = np.zeros(n)
    for k in range(n):
        if d[k] > 0.0:
            out[k] = fee_least(d[k], w, rho[k], phi, delta, c, gam, vs[k])[0]
    return out


@njit(cache=True)
def fee_forces_jacobian(d, w, rho, vs, phi, delta, c, gam):
    """(F, dF/dPsi) per sample: partials at the least-force angle."""
    n = d.shape[0]
    F = np.zeros(n)
    J = np.zeros((n, 4))
    h = 1e-6
    for k in range(n):
        if d[k] <= 0.0:
            continue
        f, b = fee_least(d[k], w, rho[k], phi, delta, c, gam, vs[k])
        F[k] = f
        J[k, 0] = (_fee_force(d[k], w, rho[k], b, phi + h, delta, c, gam, vs[k])
                   - _fee_force(d[k], w, rho[k], b, phi - h, delta, c, gam, vs[k])) / (2 * h)
        J[k, 1] = (_fee_force(d[k], w, rho[k], b, phi, delta + h, c, gam, vs[k])
                   - _fee_force(d[k], w, rho[k], b, phi, delta - h, c, gam, vs[k])) / (2 * h)
        J[k, 2] = _fee_force(d[k], w, rho[k], b, phi, delta, 1.0, 0.0, vs[k])    # F is linear
        J[k, 3] = _fee_force(d[k], w, rho[k], b, phi, delta, 0.0, 1.0, vs[k])    # in c, gamma
    return F, J


@dataclass
class FEEFit:
    """Fitted soil: values and standard errors in SI (rad, Pa, kg/m^3)."""
    values: np.ndarray
    std: np.ndarray
    correlation: np.ndarray
    rms: float                     # residual RMS [N]
    n: int                         # samples used
    seconds: float                 # wall time of the fit
    starts: int

    def params(self) -> dict:
        return dict(zip(NAMES, self.values))

    def predict(self, geom) -> np.ndarray:
        phi, delta, c, gam = self.values
        return fee_forces(geom.depth, geom.width, geom.rake, geom.swept_volume, phi, delta, c,
                          gam)

    def table(self) -> str:
        rows = ["| parameter | value | std error |", "|---|---|---|"]
        for k, (name, unit) in enumerate(zip(NAMES, UNITS)):
            v, s = self.values[k], self.std[k]
            if unit == "rad":
                rows.append(f"| {name} [deg] | {math.degrees(v):.2f} | {math.degrees(s):.2f} |")
            else:
                rows.append(f"| {name} [{unit}] | {v:.4g} | {s:.2g} |")
        return "\n".join(rows)


def _arrays(geom, mask):
    m = np.asarray(mask, bool) & np.isfinite(geom.fx) & np.isfinite(geom.fz)
    return (np.ascontiguousarray(geom.depth[m]), np.ascontiguousarray(geom.rake[m]),
            np.ascontiguousarray(geom.swept_volume[m]), geom.force[m])


def fit_fee(geom, mask, bounds=BOUNDS, fixed: dict | None = None, starts: int = 16,
            refine: int = 3, seed: int = 0) -> FEEFit:
    """Fit Psi = (phi, delta, c, gamma) to the measured force magnitude on
    the samples ``mask`` (see module docstring); ``fixed`` holds some of
    them (name -> value in SI), e.g. ``{"delta": ...}``: from the magnitude
    alone phi and delta trade off against each other (their correlation is
    close to -1), so one of them must come from elsewhere."""
    t0 = time.perf_counter()
    d, rho, vs, f_meas = _arrays(geom, mask)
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
    scale_f = max(float(np.median(np.abs(f_meas))), 1.0)

    def full(u):
        p = base.copy()
        p[free] = u * _SCALE[free]
        return p

    def res(u):
        return (fee_forces(d, w, rho, vs, *full(u)) - f_meas) / scale_f

    def jac(u):
        _, J = fee_forces_jacobian(d, w, rho, vs, *full(u))
        return J[:, free] * _SCALE[free] / scale_f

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
    J = jac(best.x) * scale_f / _SCALE[free]      # dF/dPsi in SI, free parameters
    s2 = float(r @ r) / max(d.size - len(free), 1)
    std = np.zeros(4)
    corr = np.full((4, 4), np.nan)
    try:
        cov = s2 * np.linalg.inv(J.T @ J)
        sf = np.sqrt(np.maximum(np.diag(cov), 0.0))
        std[free] = sf
        corr[np.ix_(free, free)] = cov / np.outer(sf, sf)
    except np.linalg.LinAlgError:
        std[free] = np.inf
    return FEEFit(p, std, corr, float(np.sqrt(np.mean(r ** 2))), int(d.size),
                  time.perf_counter() - t0, starts)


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

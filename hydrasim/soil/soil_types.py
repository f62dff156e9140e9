"""Soils by type, and the fill relief: one excavator, several soils.

A log's meta names the soil it was dug in (``soil: sandy loam, moist,
undisturbed``). Digs in the same soil share its strength; digs in another
soil do not, and pooling them in one fit mixes two materials. This module
groups digs by the soil they name and fits, together:

- per soil type ``s``: ``Psi_s = (phi, delta, c)`` (the unit mass ``gamma``
  held: the payload pins it, docs/soil.md);
- per soil type too, or shared by every soil where a type's digs cannot tell
  it: the rake offset (``fee_soil.rake_offset``), and the **fill relief**
  (``fee_soil.fill_relief`` k, ``fill_exponent`` n): the cutting force falls
  as the bucket comes full::

      F = (1 - k (V_held / capacity)^n) F_FEE(d, rho, V_s, alpha; Psi_s)

  with ``V_held = min(V_s, capacity)``, the carried soil. The model wrench
  is that force along the component's direction plus the carried soil's
  weight (``gamma V_held payload_wrench``, as :mod:`hydrasim.soil.estimate`).

Then, per soil type, the **turning resistance** (``fee_soil.rotation_damping``
c_w, :func:`fit_turning`): the moment the wrench carries beyond the law's,
against the bucket's absolute rotation rate w, ``M = -c_w ramp(d / 5 cm) w``
(the held-out sandy-loam digs: 7.9-8.5 kN m s/rad, docs/soil.md).

A type whose digs never fill the bucket (a shallow dig) cannot tell its fill
relief: it then borrows the fill relief (k and n) of the types whose digs
fill it, and fits its own strength and rake offset (``share="auto"``,
:func:`fit_fee_soils`); when no type's bucket fills, one law is shared.

Why: with the three field digs fitted per soil the law of the 1 m dig is the
plain FEE depth law (no critical depth) with the force halving over the last
fifth of the fill (k 0.47, n 8-16); pooled over two soils the fill relief is
not seen at all (k fits to 0) and the critical depth stands in for it
(docs/soil.md, "Soil types and the fill relief").

Fit: least squares with the exact Jacobian (the FEE's partials from
:func:`hydrasim.soil.estimate.fee_wrench_jacobian` scaled by the fill
factor; ``dW/dk = -(V/cap)^n W_cut``), from several starts; the rake
offset and the exponent by their profile (a grid, the points in a process
per core, walked past its edge while the best offset lies on it), the
offset then refined by +-2.5 deg. Intervals from
``s^2 (J^T J)^-1`` (the samples' residuals are autocorrelated: the real
intervals are wider, as for the other estimators).
"""
from __future__ import annotations

import math
import os
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares
from scipy.stats import qmc

from hydrasim.soil import estimate as E
from hydrasim.soil.dig import DigGeometry

#: fill exponents the profile tries
FILL_EXPONENTS = (4.0, 8.0, 16.0)
#: rake offsets [deg] the profile tries first
RAKE_GRID = (0.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0)
FILL_MAX = 0.95                       # the fill relief's upper bound
MIN_SAMPLES = 20                      # per soil type, to fit its three strengths
FULL = 0.95                           # a bucket this full (of its capacity) tells the fill relief


def soil_kind(name: str) -> str:
    """A soil's type from its description: the text before the first comma,
    lower case (``"sandy loam, moist, undisturbed"`` -> ``"sandy loam"``)."""
    return name.split(",")[0].strip().lower()


def soil_type(log) -> str | None:
    """The soil type a log's meta names (:func:`soil_kind`), or None when it
    names none."""
    name = (getattr(log, "meta", None) or {}).get("soil")
    if not isinstance(name, str) or not soil_kind(name):
        return None
    return soil_kind(name)


def group_by_soil(logs) -> dict:
    """Logs by :func:`soil_type` (in the order given; a log that names no
    soil goes under ``None``)."""
    out: dict = {}
    for lg in logs:
        out.setdefault(soil_type(lg), []).append(lg)
    return out


def fill_factor(held, capacity, relief, exponent):
    """``1 - k (V_held / capacity)^n``, the share of the cutting force a bucket
    holding ``held`` [m^3] still meets (the ``fee_soil`` component's law)."""
    u = np.clip(np.asarray(held, float) / capacity, 0.0, 1.0)
    return 1.0 - relief * u ** exponent


@dataclass
class SoilFit:
    """One soil type's fit: its strength (phi, delta, c, gamma) in SI with
    standard errors (gamma held: error 0), and the law it was fitted with
    (shared with the other types or its own, :attr:`SoilsFit.shared`)."""
    values: np.ndarray
    std: np.ndarray
    rms: float                      # residual RMS of its force components [N]
    n: int                          # samples
    rake_offset: float = 0.0        # [rad]
    fill_relief: float = 0.0        # k [1]
    fill_relief_std: float = 0.0
    fill_exponent: float = 8.0      # n [1]
    critical_depth: float = 0.0     # [m], held (0: none)
    fill_from: tuple = ()           # the types whose fill relief it borrowed (none: its own)
    rotation_damping: float = 0.0   # c_w [N m s/rad]: the turning resistance (0: none)
    rotation_damping_std: float = 0.0



@dataclass
class SoilsFit:
    """Per-soil strengths and laws (see the module docstring): ``shared``, one
    rake offset and fill relief for every type; else each type its own."""
    soils: dict                     # soil type -> SoilFit
    shared: bool = True
    rms: float = 0.0                # all soils [N]
    seconds: float = 0.0
    profile: dict = field(default_factory=dict)   # ([soil,] offset deg, n) -> rms [N]

    def component_values(self, soil: str) -> dict:
        """The ``fee_soil`` parameters of soil type ``soil`` (SI)."""
        f = self.soils[soil]
        v = f.values
        return {"phi": float(v[0]), "delta": float(v[1]), "cohesion": float(v[2]),
                "density": float(v[3]), "critical_depth": f.critical_depth,
                "surcharge": 0.0, "rake_offset": f.rake_offset,
                "fill_relief": f.fill_relief, "fill_exponent": f.fill_exponent,
                "rotation_damping": f.rotation_damping}

    def predict_wrench(self, soil: str, geom, mask=None) -> np.ndarray:
        """Tip wrench (fx, fz [N], moment [N m]) the payload-free inverse dynamics would
        read on ``geom`` in soil type ``soil``."""
        f = self.soils[soil]
        W = model_wrench(geom, f.values, mask, f.rake_offset, f.fill_relief,
                         f.fill_exponent, f.critical_depth)
        if f.rotation_damping > 0 and geom.bucket_rate is not None:
            m = np.ones(len(geom.t), bool) if mask is None else np.asarray(mask, bool)
            W[:, 2] -= f.rotation_damping * _turning(geom, m)
        return W

    def law_text(self, soil: str) -> str:
        f = self.soils[soil]
        k = (f"{f.fill_relief:.3f} (borrowed from the {' and '.join(f.fill_from)}: this "
             "type's bucket never fills)"
             if f.fill_from else f"{f.fill_relief:.3f} +- {f.fill_relief_std:.3f}")
        turn = (f", turning resistance {f.rotation_damping / 1e3:.2f} +- "
                f"{f.rotation_damping_std / 1e3:.2f} kN m s/rad" if f.rotation_damping > 0
                else "")
        return (f"rake offset {math.degrees(f.rake_offset):.1f} deg, fill relief {k}, fill "
                f"exponent {f.fill_exponent:g}{turn}")

    @property
    def borrowed(self) -> bool:
        """Whether a type borrowed its fill relief from others."""
        return any(f.fill_from for f in self.soils.values())


def _prepared(geom, mask, offset, critical_depth):
    g = geom.with_rake_offset(offset)
    geo, meas = E._arrays(g, mask, critical_depth, 0.0)
    return geo, meas, g.width, g.capacity


def _cut_and_pay(geo, width, phi, delta, c, gamma):
    """The cutting wrench (without the carried soil) and its partials with
    respect to (phi, delta, c), and the carried soil's wrench."""
    d, rho, vs, vq, al, vx, vz, pw = geo
    W, J = E.fee_wrench_jacobian(d, width, rho, vs, vq, al, vx, vz, np.zeros_like(pw),
                                 phi, delta, c, gamma)
    return W, J[:, :, :3], gamma * vs[:, None] * pw


def model_wrench(geom, psi, mask=None, rake_offset=0.0, fill_relief=0.0, fill_exponent=8.0,
                 critical_depth=0.0) -> np.ndarray:
    """(n, 3) wrench of the law with the fill relief for soil ``psi`` = (phi, delta, c, gamma)
    on the samples ``mask`` of ``geom`` (its rake from the inclination plus
    ``rake_offset``)."""
    m = np.ones(len(geom.t), bool) if mask is None else np.asarray(mask, bool)
    g = geom.with_rake_offset(rake_offset)
    geo = E._geometry(g, m, critical_depth, 0.0)
    Wc, _, Wp = _cut_and_pay(geo, g.width, *map(float, psi))
    return fill_factor(geo[2], g.capacity, fill_relief, fill_exponent)[:, None] * Wc + Wp


def _fit_at(job):
    """Per-soil Psi and the shared fill relief at one (offset, exponent); the
    fill relief held at ``fixed`` where given."""
    geoms, masks, offset, exponent, gamma, critical_depth, starts, seed, fixed = job
    nk = 1 if fixed is None else 0
    prep = [_prepared(g, m, offset, critical_depth) for g, m in zip(geoms, masks)]
    ns = len(prep)
    weights = np.array([1.0, 1.0, 1.0 / E.MOMENT_ARM])
    scale = max(float(np.median(np.concatenate(
        [np.hypot(p[1][:, 0], p[1][:, 1]) for p in prep]))), 1.0)
    powers = [1.0 - fill_factor(p[0][2], p[3], 1.0, exponent) for p in prep]   # (V/cap)^n
    sc = E._SCALE[:3]

    def unpack(x):
        return x[:3 * ns].reshape(ns, 3) * sc, (x[-1] if nk else fixed)

    def res_jac(x):
        psi, k = unpack(x)
        rs, rows = [], []
        for i, ((geo, meas, w, _), u) in enumerate(zip(prep, powers)):
            Wc, Jc, Wp = _cut_and_pay(geo, w, *psi[i], gamma)
            f = (1.0 - k * u)[:, None]
            rs.append(((f * Wc + Wp - meas) * weights).ravel() / scale)
            J = np.zeros((len(u), 3, 3 * ns + nk))
            J[:, :, 3 * i:3 * i + 3] = f[:, :, None] * Jc * sc
            if nk:
                J[:, :, -1] = -u[:, None] * Wc
            rows.append((J * weights[None, :, None]).reshape(-1, 3 * ns + nk) / scale)
        return np.concatenate(rs), np.vstack(rows)

    cache = {}

    def res(x):
        key = x.tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = res_jac(x)
        return cache[key][0]

    def jac(x):
        res(x)
        return cache[x.tobytes()][1]

    lo1, hi1 = E.BOUNDS[0][:3] / sc, E.BOUNDS[1][:3] / sc
    lo = np.concatenate([np.tile(lo1, ns), [0.0] * nk])
    hi = np.concatenate([np.tile(hi1, ns), [FILL_MAX] * nk])
    pts = qmc.scale(qmc.LatinHypercube(d=len(lo), seed=seed).random(starts), lo, hi)
    cost = [float(np.sum(res(p) ** 2)) for p in pts]
    best = None
    for x0 in pts[np.argsort(cost)[:2]]:
        sol = least_squares(res, x0, jac=jac, bounds=(lo, hi), method="trf", x_scale="jac",
                            xtol=1e-10, ftol=1e-10)
        if best is None or sol.cost < best.cost:
            best = sol
    r = best.fun * scale
    J = jac(best.x) * scale
    J[:, :3 * ns] /= np.tile(sc, ns)
    s2 = float(r @ r) / max(r.size - len(lo), 1)
    try:
        std = np.sqrt(np.maximum(np.diag(s2 * np.linalg.inv(J.T @ J)), 0.0))
    except np.linalg.LinAlgError:
        std = np.full(len(lo), np.inf)
    psi, k = unpack(best.x)
    per = []
    start = 0
    for i, (_, meas, _, _) in enumerate(prep):
        n = len(meas)
        rf = r[start:start + 3 * n].reshape(n, 3)[:, :2]
        start += 3 * n
        per.append(SoilFit(np.array([*psi[i], gamma]),
                           np.array([*std[3 * i:3 * i + 3], 0.0]),
                           float(np.sqrt(np.mean(rf ** 2))), n))
    allf = r.reshape(-1, 3)[:, :2]
    return (offset, exponent, per, float(k), float(std[-1]) if nk else 0.0,
            float(np.sqrt(np.mean(allf ** 2))))


def fills(geom, mask=None) -> bool:
    """Whether the bucket comes full (``FULL`` of its capacity) on the samples
    a fit uses: only then can a dig tell its fill relief."""
    m = E.default_mask(geom) if mask is None else np.asarray(mask, bool)
    held = np.clip(geom.swept_volume[m], 0.0, geom.capacity)
    return bool(held.size) and float(held.max()) >= FULL * geom.capacity


def _turning(geom, m) -> np.ndarray:
    """ramp(d) w on the samples ``m``: the turning resistance's moment per
    unit c_w, with its sign (:func:`hydrasim.components.soil.turning_ramp`)."""
    from hydrasim.components.soil import turning_ramp
    ramp = np.array([turning_ramp(float(d)) for d in geom.depth[m]])
    return ramp * np.nan_to_num(geom.bucket_rate[m])


def fit_turning(fit: SoilsFit, geoms: dict, masks: dict | None = None) -> SoilsFit:
    """Each soil type's turning resistance c_w [N m s/rad] (the ``fee_soil``'s
    ``rotation_damping``): the moment the digs' wrench carries beyond the
    law's (the carried soil's; the FEE acts at the tip), against the bucket's
    absolute rotation rate w on the fitted samples, by linear least squares
    ``M_log - M_law = -c_w ramp(d) w`` (c_w >= 0). The force law is not
    refitted: the tip force has no moment about the tip. Its standard error
    treats the samples as independent (they are not: the interval is too
    narrow by several times). A type without rates (a geometry not made by
    :func:`hydrasim.soil.dig.from_log`) keeps 0."""
    masks = masks or {}
    for s, f in fit.soils.items():
        g = geoms[s]
        if g.bucket_rate is None:
            continue
        m = masks.get(s, E.default_mask(g))
        m = np.asarray(m, bool) & np.isfinite(g.moment) & np.isfinite(g.bucket_rate)
        f.rotation_damping = 0.0
        y = g.moment[m] - fit.predict_wrench(s, g, m)[:, 2]
        x = -_turning(g, m)
        xx = float(x @ x)
        if xx <= 0:
            continue
        c = max(float(x @ y) / xx, 0.0)
        r = y - c * x
        f.rotation_damping = c
        f.rotation_damping_std = math.sqrt(float(r @ r) / max(len(r) - 1, 1) / xx)
    return fit


def fit_fee_soils(geoms: dict, masks: dict | None = None, gamma: float = 1700.0,
                  grid=RAKE_GRID, exponents=FILL_EXPONENTS, refine: float = 2.5,
                  critical_depth: float = 0.0, starts: int = 12, seed: int = 0,
                  workers: int | None = None, share="auto", fill=None,
                  turning: bool = True) -> SoilsFit:
    """:func:`_fit_fee_soils` (the force law), then, with ``turning``, each
    type's turning resistance from the moment (:func:`fit_turning`)."""
    fit = _fit_fee_soils(geoms, masks, gamma, grid, exponents, refine, critical_depth, starts,
                         seed, workers, share, fill)
    return fit_turning(fit, geoms, masks) if turning else fit


def _fit_fee_soils(geoms: dict, masks: dict | None = None, gamma: float = 1700.0,
                   grid=RAKE_GRID, exponents=FILL_EXPONENTS, refine: float = 2.5,
                   critical_depth: float = 0.0, starts: int = 12, seed: int = 0,
                   workers: int | None = None, share="auto", fill=None) -> SoilsFit:
    """Fit the fill relief to digs grouped by soil type (see the module
    docstring). ``geoms``: soil type -> DigGeometry (digs of one type
    concatenated, :meth:`DigGeometry.concat`; each needs its
    ``inclination``); ``masks``: the samples used per type (default
    :func:`hydrasim.soil.estimate.default_mask`); ``gamma`` [kg/m^3] held;
    ``grid`` rake offsets [deg] (walked past its edge while the best lies
    on it: :func:`hydrasim.soil.estimate.walk_offsets`) and ``exponents`` by
    their profile;
    ``critical_depth`` [m] held (0: none). ``share``: True, one rake offset
    and fill relief for every type; False, each type its own; "auto" (the
    default): each its own when every type's digs fill the bucket
    (:func:`fills`); where some do and some do not, the types whose bucket
    never comes full (they cannot tell their fill relief) borrow the fill
    relief the others' digs tell (fitted on them together) and fit their own
    strength and rake offset; where none does, one law shared. ``fill``: ``(k,
    n, from)`` holds the fill relief at k with exponent n (``from``: the
    types it came from). The profile's points run in ``workers`` processes
    (default every core; 1: here; the answer is the same)."""
    t0 = time.perf_counter()
    masks = masks or {}
    if share == "auto" and len(geoms) > 1:
        full = [s for s, g in geoms.items() if fills(g, masks.get(s))]
        if full and len(full) < len(geoms):
            return _borrowing(geoms, masks, full, gamma, grid, exponents, refine,
                              critical_depth, starts, seed, workers, t0)
        share = not full
    elif share == "auto":
        share = True
    if not share and len(geoms) > 1:
        parts = {s: _fit_fee_soils({s: g}, {s: masks[s]} if s in masks else None, gamma, grid,
                                  exponents, refine, critical_depth, starts, seed, workers,
                                  share=True, fill=fill) for s, g in geoms.items()}
        return _each_own({s: p.soils[s] for s, p in parts.items()}, t0,
                         {(s,) + k: v for s, p in parts.items() for k, v in p.profile.items()})
    names = list(geoms)
    if not names:
        raise ValueError("no digs to fit the soil on")
    for s in names:
        if geoms[s].inclination is None:
            raise ValueError(f"the dig geometry of soil {s!r} has no tooth inclination "
                             "(make it with hydrasim.soil.dig.from_log)")
    ms = [masks.get(s, E.default_mask(geoms[s])) for s in names]
    gs = [geoms[s] for s in names]
    for s, g, m in zip(names, gs, ms):
        n = len(E._arrays(g, m)[1])
        if n < MIN_SAMPLES:
            raise ValueError(f"soil {s!r}: {n} samples with the tip in the soil and moving "
                             f"(at least {MIN_SAMPLES} needed): are these digs?")
    workers = workers or os.cpu_count() or 1
    results = {}

    if fill is not None:
        exponents = (float(fill[1]),)

    def run(points, pool):
        jobs = [(gs, ms, math.radians(o), float(n), gamma, critical_depth, starts, seed,
                 None if fill is None else float(fill[0]))
                for o, n in points if (float(o), float(n)) not in results]
        done = pool.map(_fit_at, jobs) if pool else map(_fit_at, jobs)
        for out in done:
            results[(round(math.degrees(out[0]), 6), out[1])] = out

    pool = ProcessPoolExecutor(min(workers, len(grid) * len(exponents))) if workers > 1 else None
    try:
        run([(o, n) for o in grid for n in exponents], pool)
        E.walk_offsets(grid, lambda: min(results, key=lambda key: results[key][-1])[0],
                       lambda offsets: run([(o, n) for o in offsets for n in exponents], pool))
        (o_best, n_best) = min(results, key=lambda key: results[key][-1])
        run([(o, n_best) for o in E.refined(o_best, refine)], pool)
    finally:
        if pool:
            pool.shutdown()
    key = min(results, key=lambda k: results[k][-1])
    offset, n, per, k, k_std, rms = results[key]
    for f in per:
        f.rake_offset, f.fill_relief, f.fill_relief_std = offset, k, k_std
        f.fill_exponent, f.critical_depth = n, critical_depth
        f.fill_from = tuple(fill[2]) if fill is not None else ()
    return SoilsFit(dict(zip(names, per)), bool(share) or len(names) == 1, rms,
                    time.perf_counter() - t0, {kk: v[-1] for kk, v in results.items()})


def _borrowing(geoms, masks, full, gamma, grid, exponents, refine, critical_depth, starts,
               seed, workers, t0) -> SoilsFit:
    """``share="auto"`` with some types' buckets full and some never: each
    full type its own law; the fill relief of the full types (their own, or
    shared by them where there are several) held for each of the others,
    which fit their strength and rake offset alone."""
    common = (gamma, grid, exponents, refine, critical_depth, starts, seed, workers)

    def sub(names):
        return {s: masks[s] for s in names if s in masks} or None

    own = _fit_fee_soils({s: geoms[s] for s in full}, sub(full), *common,
                        share=len(full) == 1)
    law = own if len(full) == 1 else _fit_fee_soils({s: geoms[s] for s in full}, sub(full),
                                                   *common, share=True)
    ref = next(iter(law.soils.values()))
    soils = dict(own.soils)
    profile = dict(own.profile) if len(full) > 1 else \
        {(full[0],) + k: v for k, v in own.profile.items()}
    for s in geoms:
        if s in soils:
            continue
        part = _fit_fee_soils({s: geoms[s]}, sub([s]), *common, share=True,
                             fill=(ref.fill_relief, ref.fill_exponent, full))
        soils[s] = part.soils[s]
        profile.update({(s,) + k: v for k, v in part.profile.items()})
    return _each_own({s: soils[s] for s in geoms}, t0, profile)


def _each_own(soils: dict, t0: float, profile: dict) -> SoilsFit:
    """Soil types fitted each alone, as one fit (its force RMS over all their
    samples)."""
    n = sum(f.n for f in soils.values())
    rms = math.sqrt(sum(f.rms ** 2 * f.n for f in soils.values()) / n)
    return SoilsFit(soils, False, rms, time.perf_counter() - t0, profile)


def geometries_by_soil(machine, logs, made: dict | None = None) -> dict:
    """The dig geometries of ``logs`` (:func:`hydrasim.soil.dig.from_log`, or
    ``made[log.name]`` where given), concatenated per :func:`soil_type` (a log
    naming no soil: ``None``)."""
    from hydrasim.soil.dig import from_log
    made = made or {}
    return {s: DigGeometry.concat([made.get(lg.name) or from_log(machine, lg) for lg in group])
            for s, group in group_by_soil(logs).items()}


#: the soil model's outputs that a second soil adds to (through ``sum`` components)
_SUMMED = ("fx", "fz", "payload", "m")


def add_soil(circuit, name: str, soil_name: str, values: dict | None = None,
             template: str = "soil", template_soil: str | None = None):
    """Give ``circuit`` a second soil: a copy of the ``fee_soil`` ``template``
    named ``name``, for soil type ``soil_name``, with ``values`` (SI) set; its
    inputs read what the template's read, and its ``fx``, ``fz``,
    ``payload`` and ``m`` are summed with the template's (a ``sum`` component each,
    ``NAME_fx`` ...) wherever those went. ``template_soil``: the template's own
    soil type (else it must have one). ``soil_name`` empty: the new model
    serves the logs whose soil no named model is for. Each log then runs in the
    soil its meta names (compare.apply_soil). Returns the new component."""
    import copy
    from hydrasim.components import REGISTRY
    t = circuit.component(template)
    if t.type_name != "fee_soil":
        raise ValueError(f"{template!r} is a {t.type_name}, not a fee_soil")
    if template_soil is not None:
        t.values["soil_name"] = template_soil
    if not soil_kind(t["soil_name"]):
        raise ValueError(f"the soil model {template!r} serves any soil: give it its "
                         "soil_name (template_soil) before adding another")
    new = copy.deepcopy(t)
    new.name = name
    new.values.update(values or {})
    new.values["soil_name"] = soil_name
    new.values["present"] = 1.0
    circuit.add(new)
    signals = list(circuit.signals)
    for src, dst, loc in signals:
        if dst[0] == template:                      # the same inputs
            circuit.signals.append((src, (name, dst[1]), loc))
    for port in _SUMMED:
        outs = [(s, d, loc) for s, d, loc in circuit.signals if s == (template, port)]
        if not outs:
            continue
        total = circuit.add(REGISTRY["sum"](f"{name}_{port}", {}))
        for s, d, loc in outs:
            circuit.signals.remove((s, d, loc))
            circuit.signals.append(((total.name, "out"), d, loc))
        loc = outs[0][2]
        circuit.signals.append(((template, port), (total.name, "in1"), loc))
        circuit.signals.append(((name, port), (total.name, "in2"), loc))
    return new


#: how a fitted soil's parameters are written (unit, and a factor from SI)
_WRITTEN = {"phi": ("deg", 180 / math.pi), "delta": ("deg", 180 / math.pi),
            "rake_offset": ("deg", 180 / math.pi), "cohesion": ("kPa", 1e-3),
            "density": ("kg/m^3", 1.0), "critical_depth": ("m", 1.0), "surcharge": ("", 1.0),
            "fill_relief": ("", 1.0), "fill_exponent": ("", 1.0),
            "rotation_damping": ("N*m*s/rad", 1.0)}


def _plain(v):
    """A loaded YAML value as plain Python (for writing it again)."""
    if isinstance(v, dict):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    return v


def _flow(v) -> str:
    import yaml
    return yaml.safe_dump(_plain(v), default_flow_style=True, width=10 ** 6).strip() \
        .removesuffix("...").strip()


def variant_text(circuit, circuit_path: str, fit: SoilsFit, output: str,
                 header: list[str]) -> str:
    """A circuit file (text) for digs of several soils: ``circuit_path``
    extended (``extends:``, relative to ``output``'s folder) with its one
    ``fee_soil`` replaced by one per soil type of ``fit`` (its other
    parameters as the user wrote them, the fitted ones set, each named by its
    ``soil_name``), their ``fx``, ``fz`` and ``payload`` summed where the
    template's went and their inputs read where its did (its other outputs
    from the first). Each log then replays in the soil its meta names."""
    import os
    import re
    soils = [n for n, c in circuit.components.items() if c.type_name == "fee_soil"]
    if len(soils) != 1:
        raise ValueError(f"the circuit has {len(soils)} fee_soil models; one is needed as the "
                         "template of the soils by type")
    tname = soils[0]
    tmpl = circuit.component(tname)
    types = list(fit.soils)
    if len(types) > 3:
        raise ValueError(f"{len(types)} soil types: a sum adds at most three soils")
    names = []
    for kind in types:
        base = re.sub(r"[^0-9a-zA-Z]+", "_", kind or "other_soil").strip("_") or "soil"
        name = base if base not in circuit.components else f"{base}_soil"
        while name in circuit.components or name in names:
            name += "_"
        names.append(name)
    keep = {k: v for k, v in (tmpl.raw or {}).items()
            if k not in _WRITTEN and k not in ("soil_name", "present")}
    rel = os.path.relpath(os.path.abspath(circuit_path), os.path.dirname(os.path.abspath(output)))
    if rel.count(".." + os.sep) > 1:        # far apart: the path as it is
        rel = os.path.abspath(circuit_path)
    lines = [f"# {h}" for h in header]
    lines += [f"extends: {rel}", f"name: {circuit.name} (soils by type)", "components:",
              f"  {tname}: null              # one soil model per soil type instead"]
    for name, kind in zip(names, types):
        f = fit.soils[kind]
        lines += [f"  {name}:", "    type: fee_soil", f"    soil_name: {kind}"]
        for key, value in fit.component_values(kind).items():
            unit, k = _WRITTEN[key]
            x = value * k if abs(value * k) > 1e-9 else 0.0
            v = f"{x:.6g}" + (f" {unit}" if unit else "")
            note = ""
            if key in ("phi", "delta"):
                note = f"   # +- {f.std[0 if key == 'phi' else 1] * k:.2g}"
            elif key == "cohesion":
                note = f"   # +- {f.std[2] * k:.2g}"
            elif key == "density":
                note = "   # held"
            elif key == "fill_relief":
                note = (f"   # borrowed from the {' and '.join(f.fill_from)} (this type's "
                        "bucket never fills)"
                        if f.fill_from else f"   # +- {f.fill_relief_std:.2g}")
            elif key == "rotation_damping":
                note = (f"   # +- {f.rotation_damping_std:.2g} (the turning resistance, "
                        "from the digs' moment)")
            lines.append(f"    {key}: {v}{note}")
        lines += [f"    {k}: {_flow(v)}" for k, v in keep.items()]
    inputs, outputs = {}, {}
    for src, dst, _ in circuit.signals:
        if dst[0] == tname:
            inputs[dst[1]] = src
        if src[0] == tname:
            outputs.setdefault(src[1], []).append(dst)
    sums = {}
    for port in _SUMMED:
        if port in outputs:
            sums[port] = f"{tname}_{port}"
            while sums[port] in circuit.components:
                sums[port] += "_"
            lines.append(f"  {sums[port]}: {{type: sum}}")
    lines.append("connections:")
    for port, (c, p) in inputs.items():
        lines.append(f"  - [{c}.{p}, " + ", ".join(f"{n}.{port}" for n in names) + "]")
    for port, dsts in outputs.items():
        to = ", ".join(f"{c}.{p}" for c, p in dsts)
        if port in sums:
            lines += [f"  - [{n}.{port}, {sums[port]}.in{i}]" for i, n in enumerate(names, 1)]
            lines.append(f"  - [{sums[port]}.out, {to}]")
        else:
            lines.append(f"  - [{names[0]}.{port}, {to}]")
    return "\n".join(lines) + "\n"


def plot_fit(fit: SoilsFit, digs: dict, path: str) -> str:
    """A PNG of each dig's tip force as the payload-free inverse dynamics read it
    against the fitted law of its soil type, over time: ``digs`` maps a dig's
    name to (soil type, DigGeometry). The samples the fit used (in the soil,
    moving) are marked. Returns ``path``."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(len(digs), 1, figsize=(10, 2.8 * len(digs) + 0.6), squeeze=False)
    for ax, (name, (soil, g)) in zip(axes[:, 0], digs.items()):
        W = fit.predict_wrench(soil, g)
        used = E.default_mask(g)
        ax.plot(g.t, g.force / 1e3, color="k", lw=2.2, alpha=0.35, label="log's tip force")
        ax.plot(g.t, np.hypot(W[:, 0], W[:, 1]) / 1e3, color="C0", lw=1.0,
                label=f"fitted law ({soil})")
        ax.fill_between(g.t, 0, 1, where=used, color="C2", alpha=0.08,
                        transform=ax.get_xaxis_transform(), label="samples fitted")
        ax.set_ylabel("tip force [kN]")
        ax.set_title(f"{name}: {soil}, force RMS {fit.soils[soil].rms / 1e3:.1f} kN "
                     f"(its type's samples); {fit.law_text(soil)}", fontsize=9)
        ax.legend(fontsize=8, loc="upper right")
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle("soil by type, the law " + ("shared" if fit.shared else
                                             "each type's own, a fill relief borrowed"
                                             if fit.borrowed else "each type's own"),
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path

"""Least-squares calibration of declared circuit parameters on field logs.

Residual: for every log, every compared channel, every sample,
``(simulated - measured) / range(measured)`` (so pressures in Pa and angles
in rad weigh alike), concatenated. Parameters are fitted in scaled
coordinates: ``log(x)`` when the lower bound is positive (scale-like
parameters), ``(x - lo) / (hi - lo)`` otherwise. Several starts (the nominal
value and a Latin hypercube in the box) each run bounded trust-region least
squares (scipy ``least_squares``) with forward-difference Jacobians; every
log of a residual and of each Jacobian column is one job of a process pool
(:mod:`hydrasim.calibration.pool`: one replay per log and parameter set and
process, built once); the starts run side by side, one thread each. The
best start is reported with:

- standard errors from the Jacobian at the optimum,
  ``cov = s^2 (J^T J)^-1``, ``s^2 = SSR / (m - n)``, with ``m`` replaced by
  the effective number of samples ``m (1 - rho) / (1 + rho)`` (``rho``:
  lag-one autocorrelation of the residual; model-error residuals of a
  dynamic system are far from white, and ignoring that makes intervals
  too narrow);
- 95 % intervals ``x +- 1.96 sd`` (mapped through the scaling);
- the parameter correlation matrix;
- every start's final cost (a spread shows local minima).
"""
from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy.optimize import least_squares
from scipy.stats import qmc

from hydrasim.calibration.pool import SimPool
from hydrasim.calibration.replay import ParamRef, Replay, parse_bounds
from hydrasim.circuit import Circuit
from hydrasim.compare import metrics
from hydrasim.errors import HydrasimError
from hydrasim.fielddata import Log


@dataclass
class FitParam:
    """A parameter to fit: reference, bounds [SI] and nominal (start) value.
    ``tied``: further parameters that take the same value (e.g. the two boom
    cylinders' friction)."""
    ref: ParamRef
    lo: float
    hi: float
    nominal: float
    unit: str
    tied: tuple = ()

    @property
    def refs(self) -> list[ParamRef]:
        return [self.ref, *self.tied]

    @property
    def key(self) -> str:
        return ",".join(r.key for r in self.refs)

    @property
    def log_scale(self) -> bool:
        return self.lo > 0

    def to_u(self, x):
        if self.log_scale:
            return math.log(x)
        return (x - self.lo) / (self.hi - self.lo)

    def from_u(self, u):
        if self.log_scale:
            # an interval edge of a parameter the data cannot tell (standard error
            # of hundreds of e-folds) is unbounded, not an overflow
            return math.exp(u) if u < 709.0 else math.inf
        return self.lo + u * (self.hi - self.lo)

    def dx_du(self, x):
        return x if self.log_scale else self.hi - self.lo

    def u_bounds(self):
        return (self.to_u(self.lo), self.to_u(self.hi))


def fit_params(circuit: Circuit, specs: dict[str, tuple[float, float] | None]) -> list[FitParam]:
    """FitParams from {'comp.param': (lo, hi) or None}; None takes the bounds
    from the circuit's ``calibration.parameters`` or nominal / 10 .. nominal x 10."""
    declared = ((circuit.calibration or {}).get("parameters") or {}) if \
        isinstance(circuit.calibration, dict) else {}
    out = []
    for key, bounds in specs.items():
        refs = [ParamRef.parse(k, circuit) for k in str(key).split(",")]
        ref = refs[0]
        unit = ref.unit(circuit)
        other = [r for r in refs[1:] if r.unit(circuit) != unit]
        if other:
            raise HydrasimError(f"tied parameters {key}: {other[0].key} is in "
                                f"{other[0].unit(circuit)}, {ref.key} in {unit}")
        nominal = ref.get(circuit)
        if bounds is None and key in declared:
            bounds = _declared_bounds(key, declared[key], unit)
        if bounds is None:
            if not (math.isfinite(nominal) and nominal > 0):
                raise HydrasimError(
                    f"parameter {key}: its value is {nominal:g} {unit}, so no default range "
                    f"(nominal / 10 .. x 10) exists; give bounds, e.g. --fit "
                    f"'{key}={_suggested_range(circuit, ref.key)} {unit}', or in the circuit "
                    "under calibration.parameters")
            bounds = (nominal / 10, nominal * 10)
        lo, hi = bounds
        for r in refs:
            fault = _range_fault(circuit, r, float(lo), float(hi))
            if fault:
                raise HydrasimError(f"parameter {key}: {fault}")
        if not math.isfinite(nominal) or not lo <= nominal <= hi:
            nominal = math.sqrt(lo * hi) if lo > 0 else 0.5 * (lo + hi)
        out.append(FitParam(ref, float(lo), float(hi), float(nominal), unit, tuple(refs[1:])))
    return out


def _range_fault(circuit, ref: ParamRef, lo: float, hi: float) -> str:
    """Why a fit range reaches values the component refuses (its parameter's
    declared check: not negative, greater than zero, a fraction), or ''."""
    if ref.virtual or ref.owner == "fluid":
        return ""             # the fluid's own check runs with every value set
    p = circuit.component(ref.owner).param(ref.name)
    span = f"the range {lo:g}..{hi:g} {p.unit}"
    if not lo <= hi:
        return f"{span} is empty: give LOW..HIGH with LOW <= HIGH"
    if p.check == "nonnegative" and lo < 0:
        return f"{span} reaches below 0, and {ref.key} must not be negative; start it at 0"
    if p.check == "positive" and lo <= 0:
        v = ref.get(circuit)
        eg = _suggested_range(circuit, ref.key)
        if eg == "LOW..HIGH" and math.isfinite(v) and v > 0:
            eg = f"{v / 10:.3g}..{v * 10:.3g}"
        return (f"{span} reaches 0 or below, and {ref.key} must be greater than zero; "
                f"start it above 0, e.g. {eg} {p.unit}")
    if p.check == "fraction" and (lo < 0 or hi >= 1):
        return f"{span} leaves [0, 1), and {ref.key} is a fraction"
    return ""


def _suggested_range(circuit, key: str) -> str:
    """The range diagnose's effect library fits ``key`` in ("LOW..HIGH", in
    the parameter's unit), or "LOW..HIGH" when no effect covers it."""
    from hydrasim.diagnose.effects import candidates
    try:
        lib = candidates(circuit)
    except HydrasimError:
        lib = []
    for c in lib:
        for p in c.params:
            if key in [r.key for r in p.refs]:
                return f"{p.lo:.3g}..{p.hi:.3g}"
    return "LOW..HIGH"


def _declared_bounds(key, spec, unit):
    from hydrasim.units import UnitError, to_si
    if isinstance(spec, str):
        return parse_bounds(spec, unit)
    if isinstance(spec, dict) and "min" in spec and "max" in spec:
        try:
            return to_si(spec["min"], unit), to_si(spec["max"], unit)
        except UnitError as exc:
            raise HydrasimError(f"calibration.parameters.{key}: {exc}") from None
    raise HydrasimError(f"calibration.parameters.{key}: give bounds as 'LOW..HIGH' "
                        f"or {{min: .., max: ..}} in {unit}")


@dataclass
class Calibration:
    """Outcome of :func:`calibrate`."""
    params: list[FitParam]
    values: np.ndarray
    std: np.ndarray
    ci95: np.ndarray                 # (n, 2)
    corr: np.ndarray
    cost_start: float                # 0.5 * sum r^2 at the nominal values
    cost: float
    starts: list[tuple[np.ndarray, float]]
    metrics_before: list = field(default_factory=list)
    metrics_after: list = field(default_factory=list)
    holdout_before: list = field(default_factory=list)     # logs not used for the fit
    holdout_after: list = field(default_factory=list)
    holdout_cost_before: float = math.nan                   # 0.5 sum r^2 on the holdout logs
    holdout_cost_after: float = math.nan
    n_samples: int = 0
    n_effective: float = 0.0
    wall: float = 0.0
    runs: int = 0

    def table(self) -> str:
        rows = [f"{'parameter':32s} {'start':>12s} {'fitted':>12s} {'95 % interval':>27s}  unit"]
        for p, v, (a, b) in zip(self.params, self.values, self.ci95):
            rows.append(f"{p.key:32s} {p.nominal:12.5g} {v:12.5g} "
                        f"[{a:11.5g}, {b:11.5g}]  {p.unit}")
        return "\n".join(rows)


def normalised_residual(rp: Replay, col: str, y: np.ndarray) -> np.ndarray:
    """(simulated - measured) / range(measured) of one channel; 0 where the
    measurement is missing."""
    ok, span = rp.measured_where[col], rp.measured_range[col]
    return np.where(ok, (y - rp.measured[col]) / span, 0.0)


def averaged(r: np.ndarray, window: float, dt: float) -> np.ndarray:
    """Moving average of r over ``window`` [s] (samples ``dt`` apart)."""
    n = max(int(round(window / dt)), 1)
    return np.convolve(r, np.full(n, 1.0 / n), mode="same")


def residual_pair(runs, window: float) -> tuple[np.ndarray, np.ndarray]:
    """(full, averaged over ``window`` [s]) normalised residuals of
    ``[(replay, simulated channels)]``, concatenated log by log, channel by
    channel (the residual's order everywhere)."""
    full, smooth = [], []
    for rp, sim in runs:
        for col, y in sim.items():
            r = normalised_residual(rp, col, y)
            full.append(r)
            smooth.append(averaged(r, window, rp.log.dt) if window > 0 else r)
    return np.concatenate(full), np.concatenate(smooth)


class ReplaySet:
    """Replays of several logs with the same fitted parameters: the
    normalised residual and the metrics at a parameter vector.

    ``groups``: per fitted parameter, the ParamRefs it sets (tied parameters
    share a value). ``pool``: a :class:`~hydrasim.calibration.pool.SimPool`
    of the same circuit holding these logs: the runs go there, one job per
    log (the replays here then only remember runs and normalise)."""

    def __init__(self, circuit, logs, groups, channels=None, solver=None, rtol=None,
                 pool: SimPool | None = None):
        refs = [r for g in groups for r in g]
        self.widths = [len(g) for g in groups]
        self.replays = [Replay(circuit, log, refs, channels, solver, rtol) for log in logs]
        self.last_error = None
        if pool is not None and (pool.circuit is not circuit or pool.solver != solver):
            raise ValueError("the pool replays another circuit or solver")
        self.pool = pool

    def set_rtol(self, rtol) -> None:
        """The IDA tolerance of the next runs (the coarse stage runs looser)."""
        for rp in self.replays:
            rp.rtol = rtol

    def flat(self, x) -> list[float]:
        """One value per ParamRef (tied parameters repeated)."""
        return [xi for xi, k in zip(x, self.widths) for _ in range(k)]

    def runs_many(self, xs) -> list[list | str]:
        """Per parameter vector of ``xs``: [(replay, simulated channels)], or
        the message of the first log the model cannot run (every log of
        every vector goes to the pool at once, if there is one)."""
        xfs = [self.flat(x) for x in xs]
        if self.pool is None:
            out = []
            for xf in xfs:
                try:
                    out.append([(rp, rp.run(xf)) for rp in self.replays])
                except HydrasimError as exc:
                    out.append(str(exc))
            return out
        jobs = []
        for xf in xfs:
            row = []
            for rp in self.replays:
                hit = rp.recall(xf)
                if hit is None:
                    rp.runs += 1
                    hit = self.pool.submit(rp.log, rp.params, rp.requested, xf, rp.rtol)
                row.append(hit)
            jobs.append(row)
        out = []
        for xf, row in zip(xfs, jobs):
            runs, error = [], None
            for rp, hit in zip(self.replays, row):
                if isinstance(hit, dict):
                    runs.append((rp, hit))
                    continue
                status, sim = hit.result()
                if status == "ok":
                    rp.remember(xf, sim)
                    runs.append((rp, sim))
                elif error is None:
                    error = sim
            out.append(error if error is not None else runs)
        return out

    def runs(self, x):
        """[(replay, simulated channels)] at x (HydrasimError if the model
        cannot run there)."""
        if self.pool is None:
            xf = self.flat(x)
            return [(rp, rp.run(xf)) for rp in self.replays]
        got = self.runs_many([x])[0]
        if isinstance(got, str):
            raise HydrasimError(got)
        return got

    def residual(self, x, window: float = 0.0) -> np.ndarray | None:
        """Normalised residual at x (None if the model cannot run there: the
        reason is in ``last_error``); with ``window`` [s] > 0 each channel's
        residual is averaged over that window first (the coarse stage)."""
        return self.residual_many([x], window)[0]

    def residual_many(self, xs, window: float = 0.0) -> list[np.ndarray | None]:
        """:meth:`residual` at each of ``xs`` (run side by side in the pool)."""
        return [None if pair is None else pair[window > 0]
                for pair in self.residuals_many(xs, window)]

    def residuals(self, x, window: float) -> tuple[np.ndarray, np.ndarray] | None:
        """(full, averaged over ``window`` [s]) normalised residuals at x, from
        one simulation per log (None if the model cannot run there)."""
        return self.residuals_many([x], window)[0]

    def residuals_many(self, xs, window: float) -> list:
        out = []
        for got in self.runs_many(xs):
            if isinstance(got, str):
                self.last_error = got
                out.append(None)
            else:
                out.append(residual_pair(got, window))
        return out

    def metrics(self, x) -> list:
        """R, RMSE, NRMSE, max error per log and channel at x (phase = log name)."""
        rows = []
        for rp, sim in self.runs(x):
            for c in rp.channels:
                m = metrics(rp.t, sim[c.column], rp.measured[c.column], c.column, "")
                m.phase = rp.log.name
                rows.append(m)
        return rows


#: relative cost decrease below which an iteration is not progress: the cost's own
#: noise from the solver. Measured on the excavator (three free-air logs, arm
#: friction near its fit, rtol 1e-7): successive costs 1e-5 apart in the parameter
#: differ by 7e-6 of the cost at random (1.2e-5 at rtol 1e-6). With ftol 1e-8 the
#: optimiser chased that noise: the arm friction fit spent 60 of its 104 replays per
#: log moving 75 N inside its +-850 N interval.
FTOL = 1e-5


def _solve(rs: ReplaySet, params: list[FitParam], u0: np.ndarray, max_nfev: int,
           window: float = 0.0, ftol: float = None, h: float = 1e-3, secant: bool = False,
           rtol: float | None = None):
    """One bounded least-squares run from u0; the Jacobian's columns (forward
    differences, step ``h`` in scaled coordinates) run side by side in the
    ReplaySet's pool, if it has one.
    Besides scipy's own tests it stops after two accepted steps in a row
    shorter than ``h`` in every coordinate: a step the finite-difference
    Jacobian cannot resolve is not progress (on the excavator's friction fits
    the optimiser otherwise crept on in steps of 0.02 % of the value, each
    lowering the cost by about its noise), or after one such trial step that
    does not lower the cost; the fine stage (finite differences) also after
    an accepted step shorter than :data:`STOP_SD` of every parameter's
    standard error (nothing the data can tell apart). ``secant``: after the first
    finite-difference Jacobian, Broyden's rank-one updates along the
    accepted steps (one run per iteration instead of 1 + n). ``rtol``: the
    IDA tolerance of this run's replays (default: the ReplaySet's)."""
    rtol = rtol if rtol is not None else rs.replays[0].rtol
    rs.set_rtol(rtol)
    lo = np.array([p.u_bounds()[0] for p in params])
    hi = np.array([p.u_bounds()[1] for p in params])
    state = {"n": None, "u": None, "r": None, "at": None, "short": 0}

    def checked(r):
        if r is None:
            if state["n"] is None:
                raise HydrasimError(f"the model cannot run at the start values: "
                                    f"{rs.last_error}")
            return np.full(state["n"], 10.0)        # penalty: the optimiser steps back
        state["n"] = len(r)
        return r

    def physical(uu):
        return [p.from_u(ui) for p, ui in zip(params, uu)]

    def fun(u):
        r = checked(rs.residual(physical(u), window))
        state["u"], state["r"] = np.array(u), r
        at = state["at"]
        if at is not None and np.max(np.abs(u - at)) < h and \
                float(r @ r) >= float(state["r_at"] @ state["r_at"]):
            # a trial step shorter than the finite-difference step that does not lower
            # the cost: the fit is down to the cost's noise (scipy would shrink its
            # trust region and try again; on the excavator's air content four more
            # runs of every log, none of them resolvable)
            raise _Resolved(at, state["r_at"], state["J"])
        return r

    def jac(u):
        u = np.asarray(u, float)
        if state["u"] is None or not np.array_equal(state["u"], u):
            fun(u)
        r0 = state["r"]
        if secant and state.get("J") is not None:
            # Broyden's rank-one update along the step just accepted: the slope over
            # the whole step, not the local one
            du, dr = u - state["at"], r0 - state["r_at"]
            J = state["J"]
            if float(du @ du) > 0:
                J = J + np.outer(dr - J @ du, du) / float(du @ du)
        else:
            steps = []
            for j in range(len(u)):
                uj = u.copy()
                d = h if u[j] + h <= hi[j] else -h          # stay inside the bounds
                uj[j] += d
                steps.append((uj, d))
            cols = rs.residual_many([physical(uj) for uj, _ in steps], window)
            J = np.column_stack([(checked(rc) - r0) / d for rc, (_, d) in zip(cols, steps)])
        # scipy evaluates the Jacobian at every accepted point: the step since the last
        moved = None if state["at"] is None else np.abs(u - state["at"])
        short = moved is not None and np.max(moved) < h
        state["short"] = state["short"] + 1 if short else 0
        state["at"], state["r_at"], state["J"] = u, r0, J
        if state["short"] >= 2 or (not secant and moved is not None and
                                   np.all(moved < STOP_SD * _uncertainty(J, r0)[1])):
            raise _Resolved(u, r0, J)
        return J

    try:
        sol = least_squares(fun, np.clip(u0, lo, hi), jac=jac, bounds=(lo, hi), method="trf",
                            x_scale=1.0, max_nfev=max_nfev, xtol=1e-7, ftol=ftol or FTOL)
    except _Resolved as stop:
        return stop.u, float(0.5 * np.sum(stop.r ** 2)), stop.J, stop.r
    return sol.x, float(sol.cost), sol.jac, sol.fun


#: the fine stage stops after an accepted step below this share of every
#: parameter's standard error: on the excavator a valve-gain fit otherwise took
#: six more runs of every log to move 0.2 % inside its +-10 % interval
STOP_SD = 0.1


class _Resolved(Exception):
    """Raised from the Jacobian to end a fit whose steps fell below its resolution."""

    def __init__(self, u, r, J):
        super().__init__("steps below the finite-difference resolution")
        self.u, self.r, self.J = np.array(u), r, J


def calibrate(circuit: Circuit, logs: list[Log], params: list[FitParam],
              channels: list[str] | None = None, starts: int = 1, workers: int | None = None,
              max_nfev: int = 60, solver: str | None = None, seed: int = 0,
              rtol: float | None = None, holdout: list[Log] | None = None,
              coarse: float = 0.0, ftol: float | None = None,
              coarse_rtol: float | None = None, report_start: bool = True,
              pool: SimPool | None = None,
              progress: Callable[[str], None] | None = None) -> Calibration:
    """Fit ``params`` of ``circuit`` to ``logs`` (see module docstring).

    ``rtol``: IDA tolerance of the runs (default: the circuit's, tightened
    to at most 1e-7): the solver's error is noise on the cost, and the
    finite-difference Jacobian divides it by the step. ``holdout``: logs
    not fitted on, whose metrics are reported before and after.
    ``coarse`` [s] > 0: each start is first fitted on residuals averaged over
    that window, then refined on the full ones. Ringing makes the full cost
    multimodal in every parameter that moves its frequency or phase (a
    stiffness, an air content, a delay: a narrow basin at the truth between
    ridges); averaged over a few ringing periods it is smooth. ``ftol``: stop
    when an iteration lowers the cost by less than this share (default
    :data:`FTOL`, the solver noise of the cost). ``coarse_rtol``: the IDA
    tolerance of the coarse stage (default: the circuit's own, not tighter
    than ``rtol``; the averaged residual does not need the fine one's).
    ``report_start=False``: no cost and metrics at the start values (on the
    fit and the holdout logs: ``cost_before``, ``metrics_before``,
    ``holdout_before`` stay empty; diagnose scores its candidates by their
    fitted costs only and saves the runs). ``pool``: a
    :class:`~hydrasim.calibration.pool.SimPool` of this circuit holding the
    logs and the holdout logs, to run in (diagnose shares one between the
    fits it runs at once); without one, ``workers`` > 1 (default: one per
    core) starts one for this fit. ``progress``: called with a line of text
    at the start and as each start's stages end."""
    own = None
    if pool is None and (workers or os.cpu_count() or 1) > 1:
        pool = own = SimPool(circuit, list(logs) + list(holdout or []), solver, workers)
    try:
        return _calibrate(circuit, logs, params, channels, starts, max_nfev, solver, seed,
                          rtol, holdout, coarse, ftol, coarse_rtol, report_start, pool,
                          progress or (lambda line: None))
    finally:
        if own is not None:
            own.shutdown()


def _calibrate(circuit, logs, params, channels, starts, max_nfev, solver, seed, rtol,
               holdout, coarse, ftol, coarse_rtol, report_start, pool, say) -> Calibration:
    t0 = time.perf_counter()
    refs = [p.refs for p in params]
    if rtol is None:
        rtol = min(float(circuit.settings.rtol), 1e-7)
    if coarse_rtol is None:
        coarse_rtol = max(float(circuit.settings.rtol), rtol)
    rs = ReplaySet(circuit, logs, refs, channels, solver, rtol, pool)
    nominal = np.array([p.nominal for p in params])
    r0, before = None, []
    if report_start:
        r0 = rs.residual(nominal)
        if r0 is None:
            raise HydrasimError(f"the model cannot run at the nominal values: {rs.last_error}")
        before = rs.metrics(nominal)
        say(f"calibrate: {len(params)} parameters on {len(logs)} log(s), {starts} start(s), "
            f"{pool.workers if pool else 1} process(es); cost at the nominal values "
            f"{0.5 * float(r0 @ r0):.5g}")
    u_nom = np.array([p.to_u(p.nominal) for p in params])
    u_starts = [u_nom]
    if starts > 1:
        lo = np.array([p.u_bounds()[0] for p in params])
        hi = np.array([p.u_bounds()[1] for p in params])
        lhs = qmc.LatinHypercube(d=len(params), seed=seed).random(starts - 1)
        u_starts += list(lo + lhs * (hi - lo))
    sets = [rs]
    if pool is not None and pool.parallel and len(u_starts) > 1:
        # the starts side by side, one thread and replay set each, their runs in the pool
        sets += [ReplaySet(circuit, logs, refs, channels, solver, rtol, pool)
                 for _ in u_starts[1:]]
        outs = pool.threads(
            lambda ksu: _two_stage(ksu[1], params, ksu[2], max_nfev, coarse, ftol, coarse_rtol,
                                   say, f"start {ksu[0]} of {len(u_starts)}"),
            [(k + 1, s_, u) for k, (s_, u) in enumerate(zip(sets, u_starts))])
    else:
        outs = [_two_stage(rs, params, u, max_nfev, coarse, ftol, coarse_rtol, say,
                           f"start {k + 1} of {len(u_starts)}")
                for k, u in enumerate(u_starts)]
    best = min(range(len(outs)), key=lambda k: outs[k][1])
    u, cost, jac, res = outs[best]
    x = np.array([p.from_u(ui) for p, ui in zip(params, u)])
    # uncertainty from the Jacobian in scaled coordinates, mapped to physical units
    m, n = jac.shape
    cov_u, sd_u, m_eff = _uncertainty(jac, res)
    std = np.array([abs(p.dx_du(xi)) * s for p, xi, s in zip(params, x, sd_u)])
    ci = np.array([[p.from_u(ui - 1.96 * s), p.from_u(ui + 1.96 * s)]
                   for p, ui, s in zip(params, u, sd_u)])
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov_u / np.outer(sd_u, sd_u)
    after = rs.metrics(x)
    starts_out = [(np.array([p.from_u(ui) for p, ui in zip(params, o[0])]), o[1]) for o in outs]
    runs = sum(rp.runs for s_ in sets for rp in s_.replays)
    hold_before, hold_after = [], []
    hc_before = hc_after = math.nan
    if holdout:
        hs = ReplaySet(circuit, holdout, refs, channels, solver, rtol, pool)
        if report_start:
            hold_before = hs.metrics(nominal)
            rb = hs.residual(nominal)
            hc_before = math.inf if rb is None else float(0.5 * np.sum(rb ** 2))
        hold_after = hs.metrics(x)
        ra = hs.residual(x)
        hc_after = math.inf if ra is None else float(0.5 * np.sum(ra ** 2))
    cost0 = float(0.5 * np.sum(r0 ** 2)) if r0 is not None else math.nan
    return Calibration(params, x, std, ci, corr, cost0, cost, starts_out,
                       before, after, hold_before, hold_after, hc_before, hc_after, m, m_eff,
                       time.perf_counter() - t0, runs)


#: the coarse stage: finite-difference step, cost-decrease stop (it only has to
#: bring the fit into the basin the full residual is then refined in)
COARSE_H, COARSE_FTOL = 1e-2, 1e-4


def _two_stage(rs, params, u, max_nfev, coarse, ftol=None, coarse_rtol=None,
               say=lambda line: None, label: str = "the start"):
    """The coarse stage (averaged residuals, at ``coarse_rtol``, Broyden
    updates: the excavator's friction fits converged linearly, each
    Gauss-Newton step with the local slope covering half of the remaining
    way, 33 iterations for one parameter), then the fine one (full
    residuals, finite-difference Jacobians at the fit's rtol). ``say`` gets
    a line as each stage ends, naming the start by ``label``."""
    t0 = time.perf_counter()
    fine_rtol = rs.replays[0].rtol
    if coarse > 0:
        u, c = _solve(rs, params, u, max_nfev, coarse, max(ftol or FTOL, COARSE_FTOL),
                      h=COARSE_H, secant=True, rtol=coarse_rtol or fine_rtol)[:2]
        say(f"{label}: coarse stage (residuals averaged over {coarse:g} s) ends at "
            f"cost {c:.5g}, {time.perf_counter() - t0:.0f} s")
    out = _solve(rs, params, u, max_nfev, ftol=ftol, rtol=fine_rtol)
    say(f"{label}: ends at cost {out[1]:.5g}, {time.perf_counter() - t0:.0f} s")
    return out


def _uncertainty(J, r):
    """(covariance, standard errors, effective number of residuals) in the
    scaled coordinates: ``s^2 (J^T J)^-1`` with the residuals' lag-1
    autocorrelation rho counted in, ``m_eff = m (1 - rho) / (1 + rho)``."""
    m, n = J.shape
    rho = _lag1(r)
    m_eff = max(m * (1 - rho) / (1 + rho), n + 1.0)
    s2 = float(r @ r) / max(m_eff - n, 1.0)
    try:
        cov_u = s2 * np.linalg.inv(J.T @ J * (m_eff / m))
    except np.linalg.LinAlgError:
        cov_u = np.full((n, n), np.inf)
    return cov_u, np.sqrt(np.clip(np.diag(cov_u), 0, np.inf)), m_eff


def _lag1(r: np.ndarray) -> float:
    r = r - r.mean()
    d = float(np.dot(r, r))
    return float(np.clip(np.dot(r[1:], r[:-1]) / d, 0.0, 0.999)) if d > 0 else 0.0

"""Solve an assembled circuit with SUNDIALS IDA (scikit-sundae).

- consistent initial values: IDA's ``calc_initcond='yp0'`` corrects the
  algebraic states and the derivatives of the differential ones;
- per-state absolute tolerances ``atol = rtol * scale`` (pressures ~1e6 Pa
  beside spool positions ~1e-3 m);
- discontinuities of the inputs (steps, ramp corners) split the run into
  segments; inside a segment the inputs are evaluated at ``min(t, t_end of
  the segment)`` so that IDA never steps across a jump, and the solver is
  restarted at each one;
- failures raise :class:`~hydrasim.errors.SolverError` naming the time,
  the states that moved most against their tolerance in the last interval,
  and carrying the result up to the failure.
"""
from __future__ import annotations

import hashlib
import math
import os
import time as _time

import numpy as np

import hydrasim
from hydrasim.assembly import Model, assemble
from hydrasim.circuit import Circuit
from hydrasim.errors import Diagnostic, HydrasimError, Interrupted, SolverError, suggest
from hydrasim.numerics import hermite
from hydrasim.result import Result, now_iso


class _Residual:
    """IDA callback: the compiled residual with the input clock held at the
    end of the current segment."""

    def __init__(self, model: Model):
        from hydrasim.assembly import dispatch
        self.f = dispatch.residual
        self.w = np.zeros(model.nw)
        self.arrays = model.arrays
        self.t_hold = math.inf

    def __call__(self, t, y, yp, res):
        self.f(t if t < self.t_hold else self.t_hold, y, yp, res, self.w, *self.arrays)


class _Jacobian:
    """IDA Jacobian callback: grouped finite differences in compiled code
    (one Python call per Jacobian instead of one per column)."""

    def __init__(self, model: Model, fn: _Residual):
        from hydrasim.assembly.jacobian import fd_jacobian, plan_for
        self.f = fd_jacobian
        self.fn = fn
        self.plan = plan_for(model)
        self.scale = model.atol_scale.copy()

    def __call__(self, t, y, yp, res, cj, JJ):
        fn = self.fn
        self.f(t if t < fn.t_hold else fn.t_hold, y, yp, cj, JJ, fn.w, self.scale,
               self.plan.packed, *fn.arrays)


def warm_up(model: Model) -> float:
    """Load the compiled residual, Jacobian and observer (compiling them the
    first time after an install); returns the seconds it took."""
    t0 = _time.perf_counter()
    from hydrasim import ida_c    # loads or compiles the C callbacks
    fn = _Residual(model)
    y = model.y0.copy()
    yp = np.zeros(model.n)
    res = np.zeros(model.n)
    fn(0.0, y, yp, res)
    if not ida_c.AVAILABLE:
        # only the scikit-sundae fallback calls the Jacobian from Python (a C-order
        # matrix); the C callback's column-major one was compiled with ida_c: a
        # warm-up here would compile a second one for nothing (5 s after an install)
        _Jacobian(model, fn)(0.0, y, yp, res, 1.0, np.zeros((model.n, model.n)))
    model.observe(np.zeros(1), y[None, :], yp[None, :])
    hermite(np.zeros(1), y[None, :], yp[None, :], np.zeros(1))
    return _time.perf_counter() - t0


class _Failure:
    """Why a segment stopped early: 'start' (no consistent initial values) or
    'step' (IDA failed during the integration)."""

    def __init__(self, kind, t, message, states, label="States with the largest error"):
        self.kind, self.t, self.message, self.states = kind, t, message, states
        self.label = label


class _SksundaeBackend:
    """``sksundae.ida.IDA`` with the compiled residual and Jacobian as Python
    callbacks (the reference path; about 3 us of overhead per callback)."""

    name = "sksundae"

    def __init__(self, model, rtol, atol, max_step, algebraic_error_test=True):
        self.model = model
        self.fn = _Residual(model)
        self.opts = dict(rtol=rtol, atol=atol, calc_initcond="yp0", linsolver="dense",
                         jacfn=_Jacobian(model, self.fn))
        if len(model.algebraic_idx):
            self.opts["algebraic_idx"] = model.algebraic_idx
        if max_step > 0:
            self.opts["max_step"] = max_step
        self.atol, self.rtol = atol, rtol
        self.nsteps = self.nfev = self.njev = 0
        self.error_test = "all states"        # sksundae cannot leave the algebraic ones out

    def segment(self, a, b, y, yp, t_hold, ic_step, max_steps=2_000_000, hi=None):
        from sksundae.ida import IDA     # imported here: it pulls in scipy.optimize (0.3 s)
        self.fn.t_hold = t_hold
        solver = IDA(self.fn, calc_init_dt=ic_step, **self.opts)
        try:
            sol = solver.solve(np.array([a, b]), y, yp)
        except RuntimeError as exc:          # IDACalcIC and other setup failures
            return (np.array([a]), y[None, :], yp[None, :],
                    _Failure("start", a, str(exc), _imbalanced(self.model, a, y, yp, self.fn)))
        self.nfev += sol.nfev
        self.njev += sol.njev
        self.nsteps += max(len(sol.t) - 1, 0)
        ts, ys, yps = sol.t, np.ascontiguousarray(sol.y), np.ascontiguousarray(sol.yp)
        fail = None
        if not sol.success:
            t_fail = float(sol.t[-1]) if len(sol.t) else a
            fail = _Failure("step", t_fail, f"{sol.message.strip()} (status {sol.status})",
                            _suspects(self.model, sol, self.atol, self.rtol))
        if hi is not None and len(ts):      # the same limit check as the compiled loop
            bad = ~(ys <= hi) | ~np.isfinite(ys)
            rows = np.flatnonzero(bad.any(axis=1))
            if rows.size:
                k = int(rows[0]) + 1
                ts, ys, yps = ts[:k], ys[:k], yps[:k]
                fail = _out_of_range(self.model, ts[-1], ys[-1], hi)
        return ts, ys, yps, fail

    def close(self):
        pass


class _CBackend:
    """SUNDIALS IDA through its C API with compiled callbacks
    (:mod:`hydrasim.ida_c`): no Python inside a step."""

    name = "sundials"

    def __init__(self, model, rtol, atol, max_step, algebraic_error_test=True):
        from hydrasim import ida_c
        self.model = model
        self.ida_c = ida_c
        self.s = ida_c.Solver(model, rtol, atol, max_step, algebraic_error_test)
        self.error_test = "all states" if self.s.algebraic_error_test or \
            not self.s.has_algebraic else "differential states"

    def segment(self, a, b, y, yp, t_hold, ic_step, max_steps=2_000_000, hi=None):
        ida_c = self.ida_c
        names = self.model.state_names
        units = self.model.state_units
        try:
            ts, ys, yps, err = self.s.segment(a, b, y, yp, t_hold, ic_step, max_steps, hi)
        except ida_c.IDAError as exc:
            fn = _Residual(self.model)
            kind = "start" if exc.where in ("IDACalcIC", "IDAGetConsistentIC") else "step"
            return (np.array([a]), y[None, :], yp[None, :],
                    _Failure(kind, a, str(exc), _imbalanced(self.model, a, y, yp, fn)))
        fail = None
        if err is not None and err.where == "interrupt":
            return ts, ys, yps, _Failure("interrupt", float(ts[-1]), "interrupted", [])
        if err is not None and err.where == "range":
            return ts, ys, yps, _out_of_range(self.model, float(ts[-1]), ys[-1], hi)
        if err is not None:
            yl = ys[-1]
            cut = _cut_off(self.model, float(ts[-1]), ys[-1], yps[-1])
            states = cut or [f"{names[i]} (= {yl[i]:.4g} {units[i]})" for i in err.suspects]
            msg = f"{err.name} (flag {err.flag})"
            label = "States with the largest error"
            if cut:
                msg += ("; the equations are singular: every path into a node without volume "
                        "has closed, so nothing sets its pressure (give the node a volume, or "
                        "a leakage)")
                label = "Nodes cut off"
            fail = _Failure("step", float(ts[-1]), msg, states, label)
        return ts, ys, yps, fail

    @property
    def nsteps(self):
        return self.s.nsteps

    @property
    def nfev(self):
        return self.s.nfev

    @property
    def njev(self):
        return self.s.njev

    def close(self):
        self.s.close()


def _backend(name: str | None):
    from hydrasim import ida_c
    name = name or os.environ.get("HYDRASIM_SOLVER") or "auto"
    if name == "auto":
        return _CBackend if ida_c.AVAILABLE else _SksundaeBackend
    if name == "sundials":
        if not ida_c.AVAILABLE:
            raise SolverError("solver 'sundials' needs the SUNDIALS libraries that "
                              "scikit-sundae ships; they were not found", 0.0, [])
        return _CBackend
    if name == "sksundae":
        return _SksundaeBackend
    raise SolverError(f"unknown solver {name!r}: use 'auto', 'sundials' or 'sksundae'", 0.0, [])


def simulate(circuit: Circuit | Model, t_end: float | None = None,
             output_step: float | None = None, rtol: float | None = None,
             max_step: float | None = None, progress=None, solver: str | None = None,
             stop: tuple[str, float] | None = None,
             algebraic_error_test: bool | None = None) -> Result:
    """Simulate a circuit (or an assembled model) from t = 0 to ``t_end``.

    Defaults come from the circuit's ``simulation:`` settings. ``progress``,
    if given, is called as ``progress(t, t_end)`` after every segment.
    With the C solver it is also called every 4096 steps inside a segment.
    Ctrl-C stops the run with :class:`~hydrasim.errors.Interrupted`, which
    carries the results so far (``partial``), as a failure does.
    ``solver``: ``"sundials"`` (IDA through its C API with compiled callbacks,
    the default when available), ``"sksundae"`` (``sksundae.ida.IDA``), or
    ``"auto"``; the environment variable ``HYDRASIM_SOLVER`` sets the default.
    ``stop``: ``(state name, value)`` ends the run at the first step where
    that state reaches the value (e.g. ``("autodig.clear", 0.05)``: the
    bucket out of the ground); the result then ends at the last output time
    before it, and ``provenance["status"]`` says where it stopped.
    ``algebraic_error_test`` (default: the setting, off): see
    :class:`~hydrasim.circuit.Settings`. A run that fails in IDA's steps with
    the algebraic states left out of the error test is run again with every
    state tested before the failure is reported (``stats["error_test"]``
    says so): leaving them out lets the steps grow past what the Newton
    iteration on a stiff passage node can follow in a few fitted cases.
    """
    model = circuit if isinstance(circuit, Model) else assemble(circuit)
    circ = model.circuit
    st = circ.settings
    t_end = float(st.t_end if t_end is None else t_end)
    dt = float(st.output_step if output_step is None else output_step)
    rtol = float(st.rtol if rtol is None else rtol)
    max_step = float(st.max_step if max_step is None else max_step)
    alg_test = bool(st.algebraic_error_test if algebraic_error_test is None
                    else algebraic_error_test)
    if not (t_end > 0 and dt > 0):
        raise SolverError(f"t_end ({t_end:g} s) and output_step ({dt:g} s) must be positive",
                          0.0, [])
    n_out = int(round(t_end / dt))
    grid = np.linspace(0.0, n_out * dt, n_out + 1)
    grid = grid[grid <= t_end * (1 + 1e-12)]
    if abs(grid[-1] - t_end) <= 1e-9 * t_end:
        grid[-1] = t_end
    else:
        grid = np.append(grid, t_end)
    cuts = [b for b in model.breakpoints if 0.0 < b < t_end]
    for b in cuts:          # grid points a rounding error away from a breakpoint sit on it
        grid[np.abs(grid - b) <= 1e-9 * max(b, dt)] = b
    edges = [0.0] + cuts + [t_end]

    atol = rtol * model.atol_scale
    hi = state_limits(model, float(st.p_limit))
    hi_run, stop_at = _stop_limits(model, hi, stop)
    try:
        backend = _backend(solver)(model, rtol, atol, max_step, alg_test)
    except KeyboardInterrupt:         # while loading or compiling the solver
        raise Interrupted(0.0, None) from None
    if progress is not None and hasattr(backend, "s"):
        backend.s.on_chunk = lambda t: progress(t, t_end)
    ts, ys, yps = [], [], []         # solution on the output grid
    stopped = None
    y = model.y0.copy()
    yp = np.zeros_like(y)
    wall0 = _time.perf_counter()
    try:
        for k, (a, b) in enumerate(zip(edges[:-1], edges[1:])):
            if b - a <= 0:
                continue
            # every internal step is returned (t, y, y'); the output grid is filled by
            # cubic Hermite interpolation, far cheaper than stopping IDA at each output
            try:
                st_t, st_y, st_yp, fail = backend.segment(
                    a, b, y, yp, np.nextafter(b, -math.inf), min(1e-6, 0.01 * (b - a)),
                    st.max_steps, hi_run)
            except KeyboardInterrupt:        # outside the compiled loop (or sksundae)
                st_t, st_y, st_yp = np.array([a]), y[None, :], yp[None, :]
                fail = _Failure("interrupt", a, "interrupted", [])
            inner = grid[(grid >= a) & (grid < b)] if k < len(edges) - 2 else \
                grid[(grid >= a) & (grid <= b)]
            if fail is None or fail.kind != "start":
                tq = inner[inner <= st_t[-1]]
                yq, ypq = hermite(st_t, st_y, st_yp, np.ascontiguousarray(tq))
                ts.append(tq)
                ys.append(yq)
                yps.append(ypq)
            if fail is not None and fail.kind == "range" and _reached(stop_at, st_y[-1], hi):
                stopped = _trim_at_stop(stop_at, ts, ys, yps, float(st_t[-1]))
                break
            if fail is not None and fail.kind == "step" and \
                    backend.error_test == "differential states":
                retry = simulate(model, t_end, output_step, rtol, max_step, progress, solver, stop,
                                 algebraic_error_test=True)
                retry.stats["error_test"] = (f"all states (the run with the differential "
                                             f"states only failed at t = {fail.t:.6g} s)")
                return retry
            if fail is not None:
                partial = _result(model, ts, ys, yps, {}, st, t_end) \
                    if ts and sum(map(len, ts)) else None
                if partial is not None:
                    why = {"interrupt": "interrupted (Ctrl-C)", "range": "a state left its range",
                           "step": "IDA failed", "start": "IDA could not restart"}[fail.kind]
                    partial.provenance["status"] = (
                        f"partial: {why} at t = {fail.t:.6g} s of {t_end:g} s")
                if fail.kind == "interrupt":
                    raise Interrupted(fail.t, partial)
                if fail.kind == "range":
                    raise SolverError(f"{fail.message} Results up to t = {fail.t:.6g} s are "
                                      "kept (error.partial).", fail.t, fail.states, partial)
                if fail.kind == "start":
                    raise SolverError(
                        f"IDA could not start at t = {a:.6g} s: {fail.message}. No consistent "
                        f"initial values exist: the equations furthest from balance are "
                        f"{', '.join(fail.states)}. A node without volume must be able to pass "
                        "its flow somewhere (is a valve closed on it, or a flow source pumping "
                        f"into a dead end?). Results up to t = {a:.6g} s are kept "
                        "(error.partial).", a, fail.states, partial)
                raise SolverError(
                    f"IDA failed at t = {fail.t:.6g} s: {fail.message}. {fail.label}: "
                    f"{', '.join(fail.states)}. Results up to the failure are "
                    "kept (error.partial).", fail.t, fail.states, partial)
            y = st_y[-1].copy()
            yp = st_yp[-1].copy()
            if progress is not None:
                progress(b, t_end)
    except KeyboardInterrupt:          # between segments: keep the finished ones
        n_kept = min(len(ts), len(ys), len(yps))
        ts, ys, yps = ts[:n_kept], ys[:n_kept], yps[:n_kept]
        partial = _result(model, ts, ys, yps, {}, st, t_end) if n_kept else None
        t_stop = float(ts[-1][-1]) if n_kept and len(ts[-1]) else 0.0
        if partial is not None:
            partial.provenance["status"] = (
                f"partial: interrupted (Ctrl-C) at t = {t_stop:.6g} s of {t_end:g} s")
        raise Interrupted(t_stop, partial) from None
    finally:
        backend.close()
    wall = _time.perf_counter() - wall0
    stats = {"nfev": backend.nfev, "njev": backend.njev, "steps": backend.nsteps,
             "wall_time": wall, "segments": len(edges) - 1, "n_states": model.n, "rtol": rtol,
             "solver": backend.name, "error_test": backend.error_test}
    result = _result(model, ts, ys, yps, stats, st, t_end)
    if stopped is not None:
        result.provenance["status"] = (f"stopped: {stop[0]} reached {stop[1]:g} at "
                                       f"t = {stopped:.6g} s of {t_end:g} s")
    return result


def _stop_limits(model: Model, hi: np.ndarray, stop):
    """The state limits with the stop condition's state capped at its value,
    and (state index, value), or (hi, None) without a stop."""
    if stop is None:
        return hi, None
    name, value = stop
    if name not in model.state_names:
        raise HydrasimError(Diagnostic(
            f"stop condition on {name!r}: the circuit has no such state",
            suggestion=suggest(name, model.state_names) or
            "a stop condition takes the name of a state, such as 'autodig.clear'"))
    k = model.state_names.index(name)
    capped = hi.copy()
    capped[k] = min(hi[k], float(value))
    return capped, (k, float(value))


def _trim_at_stop(stop_at, ts, ys, yps, t_step: float) -> float:
    """Drop the outputs at and after the stop state's crossing (found on the
    interpolated output grid of the last segment); return the crossing time
    (linear between the outputs around it; ``t_step``, the IDA step that
    passed it, when the segment has no output before it)."""
    k, value = stop_at
    if not ts or not len(ts[-1]):
        return t_step
    t, v = ts[-1], ys[-1][:, k]
    over = np.flatnonzero(v >= value)
    if not over.size:
        return t_step
    j = int(over[0])
    if j == 0:
        t_cross = float(t[0])
    else:
        t_cross = float(t[j - 1] + (value - v[j - 1]) / (v[j] - v[j - 1]) * (t[j] - t[j - 1]))
    ts[-1], ys[-1], yps[-1] = t[:j], ys[-1][:j], yps[-1][:j]
    return t_cross


def _reached(stop_at, y: np.ndarray, hi: np.ndarray) -> bool:
    """The step stopped on the stop condition, not on a state out of range."""
    if stop_at is None:
        return False
    k, value = stop_at
    inside = np.isfinite(y) & (y <= hi)
    inside[k] = True
    return bool(y[k] >= value and inside.all())


def state_limits(model: Model, p_limit: float) -> np.ndarray:
    """Upper limit of each state: ``p_limit`` for pressures, +inf otherwise
    (every state must also stay finite)."""
    units = np.array(model.state_units, dtype=object)
    return np.where(units == "Pa", p_limit, np.inf).astype(np.float64)


def _out_of_range(model: Model, t: float, y: np.ndarray, hi: np.ndarray) -> _Failure:
    """Explain the first state that left its range at t: which, its value, and
    (for a node pressure) what is connected to the node."""
    bad = np.flatnonzero(~(y <= hi) | ~np.isfinite(y))
    i = int(bad[0]) if bad.size else int(np.argmax(y - hi))
    name = model.state_names[i]
    states = [f"{model.state_names[j]} (= {y[j]:.4g} {model.state_units[j]})" for j in bad[:4]]
    if not np.isfinite(y[i]):
        msg = (f"state {name} became {y[i]} at t = {t:.6g} s: the equations produced a "
               "non-finite value (a division by a zero area, volume or mass, or an overflow)")
        return _Failure("range", t, msg, states)
    members = [f"{c}.{p}" for nd in model.nodes if nd.y_index == i for c, p in nd.node.members]
    where = f" (node joining {', '.join(members)})" if members else ""
    msg = (f"pressure {name}{where} reached {y[i] / 1e6:.4g} MPa at t = {t:.6g} s, above "
           f"simulation.p_limit ({hi[i] / 1e6:.4g} MPa): flow is being forced into a volume "
           "that cannot take it - a closed volume pumped with no relief valve, or a cylinder "
           "driven against its end stop. Add a relief valve on that line (or raise p_limit "
           "if such pressures are real).")
    return _Failure("range", t, msg, states)


def _cut_off(model: Model, t, y, yp) -> list[str]:
    """Algebraic states on which their own equation no longer depends (a
    node whose every conductance has closed): names, or [] if none."""
    if not len(model.algebraic_idx):
        return []
    fn = _Residual(model)
    r0 = np.zeros(model.n)
    r1 = np.zeros(model.n)
    fn(t, y, yp, r0)
    diag = {}
    for i in model.algebraic_idx:
        yy = y.copy()
        h = 1e-4 * max(abs(y[i]), model.atol_scale[i])
        yy[i] += h
        fn(t, yy, yp, r1)
        diag[i] = abs(r1[i] - r0[i]) / h
    out = []
    for i, d in diag.items():
        same = [v for j, v in diag.items() if model.state_units[j] == model.state_units[i]]
        if d <= 1e-300 or d < 1e-9 * max(same):
            out.append(f"{model.state_names[i]} (= {y[i]:.4g} {model.state_units[i]})")
    return out


def _imbalanced(model: Model, t, y, yp, fn, n: int = 3) -> list[str]:
    """Algebraic states whose equations are furthest from zero at (t, y, y')."""
    res = np.zeros(model.n)
    fn(t, y, yp, res)
    idx = model.algebraic_idx if len(model.algebraic_idx) else np.arange(model.n)
    order = idx[np.argsort(np.abs(res[idx]))[::-1][:n]]
    return [f"{model.state_names[i]} (residual {res[i]:.3g})" for i in order]


def _suspects(model: Model, sol, atol, rtol, n: int = 4) -> list[str]:
    """States with the largest weighted derivative at the last good point,
    or non-finite ones."""
    if len(sol.t) == 0:
        return model.state_names[:n]
    y = sol.y[-1]
    yp = sol.yp[-1]
    bad = [model.state_names[i] for i in np.flatnonzero(~np.isfinite(y) | ~np.isfinite(yp))]
    if bad:
        return bad[:n]
    dtau = max(float(sol.t[-1] - (sol.t[-2] if len(sol.t) > 1 else 0.0)), 1e-9)
    wt = rtol * np.abs(y) + atol
    score = np.abs(yp) * dtau / wt
    order = np.argsort(score)[::-1][:n]
    return [f"{model.state_names[i]} (= {y[i]:.4g} {model.state_units[i]})" for i in order]


def _result(model: Model, ts, ys, yps, stats, st, t_end) -> Result:
    t = np.concatenate(ts)
    y = np.vstack(ys)
    yp = np.vstack(yps)
    index = model.trace_index()
    units = {name: (model.outputs[name][1] if kind == "w" else model.state_units[j])
             for name, (kind, j) in index.items()}
    circ = model.circuit
    prov = {"hydrasim": hydrasim.__version__, "date": now_iso(), "circuit": circ.source or circ.name}
    if circ.source_lines:
        prov["circuit_sha256"] = hashlib.sha256("".join(circ.source_lines).encode()).hexdigest()
    files = getattr(circ, "source_files", {})
    if len(files) > 1:            # a circuit that extends others: each file it was read from
        prov["extends"] = {f: hashlib.sha256("\n".join(lines).encode()).hexdigest()
                           for f, lines in files.items() if f != circ.source}
    result = Result(t, units=units, stats=stats, provenance=prov,
                    states=(y, yp, index, lambda: model.observe(t, y, yp)))
    result.model = model            # for audits (hydrasim.energy) and linearisation
    return result

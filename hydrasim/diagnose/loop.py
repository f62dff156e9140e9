"""``diagnose``: trace the residual to a missing effect, add it, refit, and
report the error before and after on logs not used for fitting.

One round:

1. the current model (baseline + effects accepted so far, at their fitted
   values) is replayed on the fit logs; its normalised residual ``e`` (as in
   calibration: per channel, divided by the measured range) and its
   signature (what it correlates with, :mod:`hydrasim.diagnose.signature`)
   are recorded;
2. **evidence**: every candidate of the effect library is probed: one replay
   with a small, clearly present amount of the effect gives the change
   ``d`` it makes to the traces; its evidence is the share of the residual
   that change can remove to first order, ``max(0, -d.e)^2 / (|d|^2 |e|^2)``
   (the score test of adding the parameter: a change along the residual
   scores 1, an unrelated one 0); an effect that can act either way (its
   "off" value inside its bounds: a gain, a stiffness, a refitted declared
   value) scores ``(d.e)^2 / (|d|^2 |e|^2)`` and is then fitted from the
   probe mirrored through "off". Probes run in the diagnosis's process
   pool (:mod:`hydrasim.calibration.pool`), one log per job; timing
   effects (command delay, sensor lag), whose cost is multimodal (a delay of
   one ringing period fits the ringing again), are probed on a coarse grid
   and a fine one (2.5 ms) around the lags the residual signatures show
   (cross-correlation of simulated and measured rates); the best point is
   the probe and the fit's start (the global stage). A command's delay or
   gain is simulated only on the logs where that command moves (is not
   zero), a valve's spool lag only where its command does, a relief's
   setting and override only where the base run brings it within 7 % of
   its setting or to where the probe's opening starts: elsewhere the
   replay is the base run's, exactly (:func:`_acts_on`);
3. the best-ranked candidates are each **fitted** (their parameters plus the
   baseline's and the accepted effects', jointly; a one-parameter candidate
   from the best point of a scan across its bounds, :func:`_scan_start`) on
   the fit logs, side by side (one thread each, their runs one log per job
   in the same pool), and **scored on the holdout logs** (every fit first on residuals averaged over
   0.2 s, then on the full ones: ringing makes the full cost multimodal in
   stiffness- and timing-like parameters, and on the excavator a friction
   fit without the coarse stage stopped at another minimum, 10.1 instead of
   12.2 kN, after which the next round no longer found the boom's friction) (or, without holdout logs, by AIC on the
   fit logs with the effective number of residuals); a candidate the
   holdout logs are blind to (:func:`_blind`: switched off there at its
   fitted values it could not move their cost by a tenth of ``min_gain``)
   is judged by that AIC too, and wins only a round in which no candidate
   the holdout sees qualifies, and only if its joint refit does not raise
   the holdout cost by more than ``min_gain`` through the parameters it
   shares with the holdout (:func:`_qualifies`). A batch in which every candidate fails is
   followed by one more (``depth``, default 2 batches a round): the next
   ``top_k`` ranked by their evidence without the fit log that shows them
   best (:func:`_spread`, at least :data:`MIN_SPREAD`), since the plain
   evidence also ranks what explains one log's own residual and nothing on
   the others (on the excavator after the measured oil column the bucket's
   end cushion, 0.81 of bucket_curldump's residual and 0.00 of the other
   two's, lost 2.3 % on the holdout; the tank line's back pressure, 0.48 and
   0.65 of two logs', won the second batch by 35.7 %). A candidate that
   cannot change any holdout log's replay at all (:func:`_unseen`, by the
   rules of :func:`_acts_on` on the holdout logs' base runs: an end cushion
   no holdout piston reaches) can only win a round nothing the holdout sees
   wins: one of the best-ranked ``top_k`` (or a runner-up) is kept out of
   these batches, its place left empty, and fitted after them, in a last
   batch of a round that would otherwise end the loop
   (:func:`_deferred_batch`; on the excavator the bucket's end cushion and
   cushion throttle had been fitted, and rejected, in every round and both
   branches of a close one);
4. the winner (the best holdout gain) is added if it lowers the holdout cost by at least ``min_gain``
   (default 3 %: on clean synthetic data no candidate gains over 0.7 %; on
   the excavator, where one effect acts on one of three cylinders seen by
   14 channels, a real effect gains 5-10 %) and its fitted value differs
   significantly from "off" (the 95 % interval excludes it); otherwise the
   loop stops. A candidate that fails these tests is not offered again,
   except once one whose holdout gain is large (at least
   :data:`LARGE_GAIN`) while its interval still includes "off": a missing
   effect can hide a real one (on the MTS rig the reading's offset from the
   command, +33 % on the holdout, is not told from 0 until the valve's lag
   is in); one that passes them but gains less than the winner is fitted
   again in the next round, beside (not instead of) that round's best-ranked others (the
   winner changes the residual; a first-order evidence score can then miss
   what a fit finds). A close round (a runner-up gaining at least
   ``lookahead``, default 0.8, of the winner's holdout gain) is followed one
   round further on both: each is added on its own copy of the model, the
   next round is run on each, and the branch whose next round ends with the
   lower holdout cost is kept (its next round is not run again). The greedy
   choice is not always the better path: on dig_1m held out the hoses'
   viscoelasticity won round 1 by +43.0 % against the boom's friction's
   +39.8 %, and after it no friction gained 3 %;
5. the backward step: an accepted effect whose final interval (after the
   later effects' joint refits) includes "off" is refitted out, and goes if
   the holdout cost rises by less than ``min_gain`` without it (the mirror
   of the adding rule); one the holdout still needs stays and is reported
   (:attr:`Diagnosis.faded`), and the next faded one is tried. One accepted
   on the fit logs' AIC because the holdout is blind to it is judged by that
   AIC here too (the holdout would let it go whatever it does).
"""
from __future__ import annotations

import copy
import math
import os
import time
from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np

from hydrasim.calibration.fit import FitParam, ReplaySet, calibrate, residual_pair
from hydrasim.calibration.pool import SimPool
from hydrasim.circuit import Circuit
from hydrasim.errors import HydrasimError
from hydrasim.diagnose.effects import Candidate, candidates
from hydrasim.diagnose.signature import dead_stops, is_position, signature, strongest
from hydrasim.fielddata import Log


@dataclass
class Round:
    """What one round found."""
    residual_cost: float
    evidence: list[tuple[str, float]]                 # (candidate, score), best first
    fitted: list[dict]                                # per candidate tried: name, values, ci, costs
    accepted: str | None
    signatures: dict[str, list[tuple[str, float]]]    # channel -> strongest correlations
    lags: dict[str, float]
    wall_evidence: float = 0.0                        # [s] residual, signatures, probes
    wall_fits: float = 0.0                            # [s] the candidates' fits
    probes: int = 0                                   # simulated probes
    stops: dict[str, tuple[int, int]] = field(default_factory=dict)   # dead stops: log, model
    # a close round followed one round further on both branches: per branch its
    # name, gain, the next round's winner and the holdout cost after it
    lookahead: list[dict] = field(default_factory=list)
    # per candidate, the evidence with the log that shows it best left out (_spread)
    spread: dict[str, float] = field(default_factory=dict)


@dataclass
class Diagnosis:
    """Outcome of :func:`diagnose`."""
    params: list[FitParam]                 # baseline + accepted effects
    values: np.ndarray
    ci95: np.ndarray
    effects: list[Candidate]
    rounds: list[Round]
    before_fit: list = field(default_factory=list)
    after_fit: list = field(default_factory=list)
    before_holdout: list = field(default_factory=list)
    after_holdout: list = field(default_factory=list)
    wall: float = 0.0
    start_params: list = field(default_factory=list)    # the (calibrated) baseline
    start_values: np.ndarray = None
    dropped: list = field(default_factory=list)   # (effect, holdout cost change without it)
    runs: int = 0              # simulations of one log each (a measure of work the host's
    repeats: int = 0           # speed does not move); jobs asked for again, handed back
    # the oil column measured from the fit logs' held cylinders (oil_column=True):
    # the analysis, the changes made to the circuit before the loop ("key: old ->
    # new"; none if it was not identified or raised the holdout cost) and the
    # costs (fit, holdout) of the circuit as given and as measured
    oil_column: object = None
    oil_column_applied: list = field(default_factory=list)
    oil_column_costs: tuple = ()
    # the circuit the loop ran on (the given one, the measured oil column set in
    # a copy if it was) and the holdout gain an effect had to reach
    circuit: Circuit | None = None
    min_gain: float = 0.03

    @property
    def accepted(self) -> list[str]:
        return [c.name for c in self.effects]

    @property
    def faded(self) -> list[str]:
        """Accepted effects whose final 95 % interval (after the later effects'
        joint refits) includes their "off" value: significant when added, no
        longer with the others in (on the MTS rig the round-1 viscous
        friction, 28 kN s/m, ends at 2 N s/m [0.001 .. 4600] once the force
        scale and the sensor lag are in)."""
        return [self.effects[j].name for j in
                _faded(self.effects, self.ci95, len(self.start_params))]


def _faded(effects, ci95, k0: int) -> list[int]:
    """Indices of the effects (their parameters in order from position k0 of
    the fitted vector) whose 95 % interval includes their "off" value."""
    out = []
    for j, c in enumerate(effects):
        n = len(c.params)
        if any(a <= off <= b for (a, b), off in zip(ci95[k0:k0 + n], c.off)):
            out.append(j)
        k0 += n
    return out


#: effects probed on a grid from 0 to this value (their cost is multimodal)
SCANNED = {"command_delay": 0.3, "sensor_lag": 0.2}


def _acts_on(c: Candidate, log: Log, base=None, circuit: Circuit | None = None) -> bool:
    """False where candidate c cannot change log's replay at all: its run
    there would be the base run's bit for bit, so it is not simulated (the
    free-air logs drive one joint each: a boom command delay need not be
    simulated on the arm's log). ``base``: the log's base run (the
    :class:`Replay` that ran it, with its ``last_result``), for the rules
    that read it:

    - a delay of a command that is constant in the log, a gain on one that is
      zero throughout;
    - the spool lag of a valve whose command is a logged column that is zero
      throughout (the spool stays at rest whatever its lag);
    - a relief's setting (probed 5 % lower), override or hysteresis where
      its pressure difference in the base run stays below
      :data:`RELIEF_IDLE` of its setting and below where the probe's
      opening starts (``ReliefValve.shut_below``: its opening is exactly 0
      there, in the probe as in the base run);
    - an end cushion (its probe length) or a declared cushion's throttle
      where the base run's pistons stay out of the cushion zones (the
      cushion's force is exactly 0 outside its length and the fade's corner,
      :class:`~hydrasim.components.cylinders.Cylinder`).
    Tested: each of these runs equals the base
      run. The base-run rules are for a candidate whose parameters the model
      does not already fit (``base`` None otherwise)."""
    if c.effect in ("command_delay", "command_gain"):
        return c.target not in log or _moves(log, c.target, c.effect == "command_delay")
    if c.effect == "spool_lag" and circuit is not None:
        col = _command_column(circuit, c.target)
        return col is None or col not in log or _moves(log, col, False)
    if c.effect in ("relief_setting", "relief_override", "relief_hysteresis") and \
            base is not None:
        r = base.last_result
        relief = circuit.component(c.target)
        crack, k_cs, probe = relief["cracking_pressure"], relief["flow_gradient"], c.probe[0]
        # a hysteresis only raises where a shut valve opens (p_crack + p_h/2):
        # below where the declared one lets it reseat it is shut whatever p_h
        shut = relief.shut_below(min(crack, probe), None) if c.effect == "relief_setting" \
            else relief.shut_below(None, min(k_cs, probe)) if c.effect == "relief_override" \
            else relief.shut_below()
        dp = np.asarray(r[f"{c.target}.P.p"]) - np.asarray(r[f"{c.target}.T.p"])
        return float(np.max(dp)) >= min(RELIEF_IDLE * crack, shut)
    if c.effect in ("end_cushion", "cushion_throttle") and base is not None:
        r = base.last_result
        for name in c.target.split("+"):
            cyl = circuit.component(name)
            zone = CUSHION_MARGIN * (c.probe[0] if c.effect == "end_cushion"
                                     else cyl["cushion_length"])
            x = np.asarray(r[f"{name}.x"])
            if np.any(x < zone) or np.any(x > cyl["stroke"] - zone):
                return True
        return False
    return True


#: a cushion acts within its length and the first 0.5 % beyond it (the fade's
#: rounded corner): a piston that stays 1 % further out is not touched by it
CUSHION_MARGIN = 1.01


def _moves(log: Log, col: str, varies: bool) -> bool:
    """Whether log column ``col`` varies (``varies``) or is anywhere non-zero."""
    y = np.asarray(log.column(col), float)
    y = y[np.isfinite(y)]
    if not len(y):
        return False
    return bool(np.ptp(y) > 0) if varies else bool(np.any(y != 0))


def _command_column(circuit: Circuit, valve: str) -> str | None:
    """The log column driving ``valve``'s command directly (its ``cmd`` port
    wired to a driven signal source), else None."""
    from hydrasim.compare import channel_map
    src = circuit.signal_source().get((valve, "cmd"))
    if src is None:
        return None
    for col, d in channel_map(circuit)[0].items():
        if d.source == src[0]:
            return col
    return None


#: points of the start scan of a candidate's parameter (see :func:`_scan_start`)
SCAN_POINTS = 9


def _scan_start(circuit, logs, ps, channels, rtol, coarse, pool=None) -> list[FitParam]:
    """The global stage of a one-parameter candidate: its averaged cost (the
    coarse stage's objective, at the probes' tolerance) on a grid across its
    bounds, log-spaced for a scale-like parameter; the fit starts from the
    best point. On the excavator the arm's viscous friction, probed at 1 %
    of its range, wants the top of it: from the probe the fit crept there
    in Gauss-Newton steps of half the remaining way (540 replays, 159 s).
    The grid's runs go to ``pool`` (a SimPool) at once."""
    cand = ps[-1]
    lo, hi = cand.lo, cand.hi
    grid = np.geomspace(lo, hi, SCAN_POINTS) if cand.log_scale else \
        np.linspace(lo, hi, SCAN_POINTS)
    rs = ReplaySet(circuit, logs, [p.refs for p in ps], channels, None, rtol, pool)
    base = [p.nominal for p in ps[:-1]]
    best = (math.inf, cand.nominal)
    points = [cand.nominal, *grid]
    for v, r in zip(points, rs.residual_many([base + [float(v)] for v in points], coarse)):
        if r is not None and 0.5 * float(r @ r) < best[0]:
            best = (0.5 * float(r @ r), float(v))
    return ps[:-1] + [replace(cand, nominal=best[1])]


def _fit(circuit, logs, ps, channels, rtol, holdout, coarse, pool, scan_rtol):
    """One candidate's fit (from its scan if ``scan_rtol``), its runs in ``pool``."""
    t0 = time.perf_counter()
    if scan_rtol is not None:
        ps = _scan_start(circuit, logs, ps, channels, scan_rtol, coarse, pool)
    cal = calibrate(circuit, logs, ps, channels=channels, rtol=rtol, holdout=holdout,
                    coarse=coarse, report_start=False, pool=pool)
    cal.wall = time.perf_counter() - t0          # the scan included
    return cal


def _at_bound(p: FitParam, v: float) -> str:
    """'lower' / 'upper' when a fitted value ended on its bound (within 1 % of
    the scaled range), else ''. A value pressed against the physical range
    of its effect is a sign the effect stands in for another."""
    a, b = p.u_bounds()
    u = p.to_u(min(max(v, p.lo), p.hi))
    span = b - a
    if not math.isfinite(span) or span <= 0:
        return ""
    return "lower" if u - a < 0.01 * span else "upper" if b - u < 0.01 * span else ""


def _scanned_start(c: Candidate) -> bool:
    """Whether a candidate's fit starts from a scan of its bounds: one
    parameter with finite bounds, not a timing effect (already probed on a
    grid) nor a sensor calibration (acts on the reading only: its cost is a
    quadratic the fit solves in a step or two)."""
    return (len(c.params) == 1 and c.effect not in SCANNED and
            not c.effect.startswith("sensor_") and abs(c.params[0].hi - c.params[0].lo) < 1e20)


def _score(d, e, two_sided: bool = False) -> tuple[float, int]:
    """Share of |e|^2 that a step along d removes to first order, and the
    step's direction (+1: along d). A one-sided effect (its "off" value at a
    bound: a friction cannot be negative) scores 0 when d makes e worse; a
    two-sided one (a gain, a stiffness, a refitted declared value) scores the
    step against d as well."""
    dd, ee = float(np.dot(d, d)), float(np.dot(e, e))
    if not (dd > 0 and ee > 0):
        return 0.0, 1
    de = float(np.dot(d, e))
    if de <= 0:
        return de * de / (dd * ee), 1
    return (de * de / (dd * ee), -1) if two_sided else (0.0, 1)


def _spread(pairs, cuts, way: int) -> float:
    """The evidence with the fit log that shows a candidate best left out: per
    log (``cuts``: where each log's part of the residual starts), the share
    of that log's residual the change removes to first order (the better of
    the ``pairs`` (change, residual): full and averaged), stepping the way
    the whole residual asks (``way``, as from :func:`_score`; a log asking
    the other way gives 0); the second best of these (one log: its share).
    An effect that explains one log alone scores 0 here."""
    shares = []
    for a, b in zip(cuts[:-1], cuts[1:]):
        # _score two-sided: the share either way and the way this log asks
        scored = [_score(d[a:b], e[a:b], two_sided=True) for d, e in pairs]
        shares.append(max((s for s, w in scored if w == way), default=0.0))
    shares.sort(reverse=True)
    return shares[1] if len(shares) > 1 else shares[0] if shares else 0.0


def _two_sided(c: Candidate) -> bool:
    return all(p.lo < off < p.hi for p, off in zip(c.params, c.off))


def _mirrored(c: Candidate) -> list[float]:
    """The probe reflected through "off" (in the fit's scaled coordinates)."""
    return [p.from_u(min(max(2 * p.to_u(off) - p.to_u(v), p.u_bounds()[0]), p.u_bounds()[1]))
            for p, off, v in zip(c.params, c.off, c.probe)]


def _with_nominal(p: FitParam, v: float) -> FitParam:
    return replace(p, nominal=float(min(max(v, p.lo), p.hi)))


def _cost(r) -> float:
    return math.inf if r is None else float(0.5 * np.sum(r ** 2))


def diagnose(circuit: Circuit, fit_logs: list[Log], holdout: list[Log] | None = None,
             baseline: list[FitParam] | None = None, channels: list[str] | None = None,
             max_effects: int = 3, top_k: int = 3, min_gain: float = 0.03,
             min_evidence: float = 0.02, workers: int | None = None,
             rtol: float | None = None, effects: list[str] | None = None,
             coarse: float = 0.2, lookahead: float = 0.8, oil_column: bool = True,
             depth: int = 2,
             progress: Callable[[str], None] | None = None) -> Diagnosis:
    """Find, fit and add the effects the circuit lacks (see module docstring).

    ``baseline``: parameters calibrated first and refitted with every
    candidate; ``effects``: restrict the library to these effect names;
    ``coarse``: window [s] of the coarse fitting stage (see
    :func:`~hydrasim.calibration.calibrate`); ``lookahead``: a round whose
    runner-up gains at least this share of the winner's holdout gain is
    followed one round further on both (module docstring, step 4; above 1:
    never, the greedy loop); ``progress``: called with a line of text as
    the diagnosis goes (the start, each round's evidence and fits, a close
    round, the backward step), for a user watching a run of minutes;
    ``depth``: a round whose ``top_k`` fitted candidates all fail fits the
    next ``top_k`` ranked by the evidence without the log that shows each
    best (at least :data:`MIN_SPREAD`), up to ``depth`` batches (module
    docstring, step 3; 1: only the best-ranked);
    ``oil_column`` (default on; off: those effects are fitted from the
    library like any other): first measure the oil column from the fit logs' held
    cylinders (:mod:`hydrasim.diagnose.oil_column`: the effective bulk
    modulus, the port volumes, the pressure readings' lag, the cylinders'
    friction from their ring-downs) and set it in
    (a copy of) the circuit if that does not raise the holdout cost (the fit
    cost without holdout logs), and leave out of the library the effects it
    measured (:data:`OIL_COLUMN_EFFECTS`, and the lossy hose wall when the oil
    loses nothing); the before metrics are the given circuit's. Logs with
    no held cylinder (fewer than three chambers at two positions) change
    nothing, and the library stays whole."""
    t0 = time.perf_counter()
    _check_settings(max_effects, top_k, depth, min_gain, lookahead, workers)
    _check_effects(effects, candidates(circuit, channels))
    holdout = holdout or []
    rtol = rtol if rtol is not None else min(float(circuit.settings.rtol), 1e-7)
    probe_rtol = float(circuit.settings.rtol)
    workers = workers or os.cpu_count() or 1
    say = progress or (lambda line: None)
    oc, oc_applied, oc_costs, given = None, [], (), None
    if oil_column:
        circuit, given, oc, oc_applied, oc_costs = _with_oil_column(
            circuit, fit_logs, holdout, channels, rtol, workers, say)
    params = list(baseline or [])
    values = np.array([p.nominal for p in params], float)
    ci = np.zeros((len(params), 2))
    groups = lambda ps: [p.refs for p in ps]          # noqa: E731
    # every simulation of the diagnosis, one log per job, on every core
    pool = SimPool(circuit, list(fit_logs) + list(holdout), None, workers)
    try:
        if params:
            cal = calibrate(circuit, fit_logs, params, channels=channels, rtol=rtol, pool=pool)
            values, ci = cal.values, cal.ci95
            params = [_with_nominal(p, v) for p, v in zip(params, values)]
        start_params, start_values = list(params), np.array(values)
        fit_rs = ReplaySet(circuit, fit_logs, groups(params), channels, None, rtol, pool)
        cost_fit = _cost(fit_rs.residual(values))
        cost_hold = math.nan
        before_hold = []
        if holdout:
            hold_rs = ReplaySet(circuit, holdout, groups(params), channels, None, rtol, pool)
            cost_hold = _cost(hold_rs.residual(values))
            before_hold = hold_rs.metrics(values)
        before_fit = fit_rs.metrics(values)
        if given is not None:           # the metrics before are the given circuit's
            before_fit, before_hold = given
        lib = [c for c in candidates(circuit, channels)
               if effects is None or c.effect in effects]
        measured = _measured_effects(oc) if oc_applied else set()
        if measured:
            lib = [c for c in lib if c.effect not in measured]
            say("oil column measured: " + ", ".join(sorted(measured)) + " left out of the "
                "library")
        _fill_offsets(lib, fit_logs)
        say(f"diagnose: {len(lib)} candidate effects, {len(fit_logs)} fit and "
            f"{len(holdout)} holdout logs, {pool.workers} processes; start: fit cost "
            f"{cost_fit:.4g}" + (f", holdout cost {cost_hold:.4g}" if holdout else ""))
        ctx = _Context(circuit, fit_logs, holdout, channels, rtol, probe_rtol, coarse, pool,
                       top_k, min_gain, min_evidence, depth, groups, say)
        path = _Path(params, values, ci, cost_fit, cost_hold, [], set(), set(), set(), lib, [])
        pending = None                    # a round already run for the chosen branch
        while len(path.accepted) < max_effects:
            rnd, best, tried, deferred = pending or _round(ctx, path)
            pending = None
            if best is None and deferred:
                best = _deferred_batch(ctx, path, rnd, tried, deferred)
            path.rounds.append(rnd)
            if best is None:
                break
            alt = _close_second(tried, best, lookahead) if holdout and \
                len(path.accepted) + 1 < max_effects else None
            if alt is None:
                path.accept(*best, bool(holdout))
                continue
            # the round is close: follow the winner and the close second one round
            # further each, and keep the branch whose next round ends lower on the
            # holdout logs (on dig_1m the hoses, +43.0 %, against the boom friction,
            # +39.8 %: the greedy choice led to the worse model)
            say(f"round {len(path.rounds)} is close ({best[0].name} "
                f"{best[1]['gain']:+.1%}, {alt[0].name} {alt[1]['gain']:+.1%}): "
                "following both one round further")
            branches = []
            for c, entry in (best, alt):
                b = path.branch()
                b.accept(c, entry, True)
                nxt = _round(ctx, b)
                after = nxt[1][1]["holdout_cost"] if nxt[1] is not None else b.cost_hold
                branches.append((after, c.name, entry["gain"], b, nxt))
            rnd.lookahead = [{"name": name, "gain": gain, "next": nx[0].accepted,
                              "holdout_cost": after} for after, name, gain, _, nx in branches]
            after, name, _, chosen, nxt = min(branches, key=lambda x: x[0])
            say(f"round {len(path.rounds)}: kept the branch of {name} (holdout cost "
                f"{after:.4g} after its next round)")
            rnd.accepted = name
            path, pending = chosen, nxt
        accepted, params, values, ci = path.accepted, path.params, path.values, path.ci
        cost_hold, rounds, cost_fit = path.cost_hold, path.rounds, path.cost_fit
        dropped: list[tuple[str, float]] = []
        if holdout and accepted:
            if _faded(accepted, ci, len(start_params)):
                say("backward step: refitting without the effects whose interval "
                    "includes 'off'")

            def refit(ps):
                return calibrate(circuit, fit_logs, ps, channels=channels, rtol=rtol,
                                 holdout=holdout, coarse=coarse, report_start=False, pool=pool)
            accepted, params, values, ci, cost_hold, gone = _backward(
                accepted, params, values, ci, cost_hold, len(start_params), refit, min_gain,
                path.blind, cost_fit)
            dropped.extend(gone)
        after_fit = _metrics_of(circuit, fit_logs, params, values, channels, rtol, pool)
        after_hold = _metrics_of(circuit, holdout, params, values, channels, rtol, pool)
    finally:
        pool.shutdown()
    return Diagnosis(params, values, ci, accepted, rounds, before_fit, after_fit, before_hold,
                     after_hold, time.perf_counter() - t0, start_params, start_values, dropped,
                     pool.runs + ctx.local_runs, pool.repeats, oc, oc_applied, oc_costs,
                     circuit, min_gain)


def _check_settings(max_effects, top_k, depth, min_gain, lookahead, workers) -> None:
    """The loop's settings, refused with what to give instead (each named by
    the command line's option and the keyword)."""
    bad = []
    for name, v, default in (("max_effects", max_effects, 3), ("top_k", top_k, 3),
                             ("depth", depth, 2)):
        if int(v) != v or v < 1:
            bad.append(f"--{name.replace('_', '-')} {v} ({name}={v!r}): give a whole "
                       f"number >= 1 (default {default})")
    if workers is not None and (int(workers) != workers or workers < 1):
        bad.append(f"--workers {workers} (workers={workers!r}): give a whole number >= 1 (default: "
                   "one per core)")
    if not 0 <= min_gain < 1:
        bad.append(f"--min-gain {min_gain} (min_gain={min_gain!r}): give the share of the holdout cost "
                   "an effect must remove, 0 <= share < 1 (default 0.03)")
    if not lookahead >= 0:
        bad.append(f"--lookahead {lookahead} (lookahead={lookahead!r}): give a share of the winner's gain "
                   ">= 0 (default 0.8; above 1: never look ahead)")
    if bad:
        raise HydrasimError(bad, "diagnose: settings refused")


def _check_effects(effects, offered: list[Candidate]) -> None:
    """Every effect name asked for is one the library offers for this circuit."""
    if effects is None:
        return
    names = sorted({c.effect for c in offered})
    unknown = [e for e in effects if e not in names]
    if unknown:
        raise HydrasimError(
            f"effects {', '.join(map(repr, unknown))}: not offered for this circuit; "
            f"offered: {', '.join(names)} (docs/diagnose.md, the effect library)",
            "diagnose: effects refused")


#: the effects whose physics a measured oil column pins: its stiffness (oil, air,
#: hose walls, lumped in the measured bulk modulus: one value fits every chamber
#: at every pressure) and, when it finds no oil-side loss, the lossy hose wall
OIL_COLUMN_EFFECTS = ("bulk_modulus", "entrained_air", "hose_compliance")


def _measured_effects(oc) -> set:
    """The library effects a measured oil column leaves nothing to find for."""
    out = set(OIL_COLUMN_EFFECTS)
    if oc.lossless:
        out.add("hose_viscoelasticity")
    return out


def _with_oil_column(circuit, fit_logs, holdout, channels, rtol, workers, say):
    """(circuit to diagnose, metrics of the given circuit (fit, holdout) or
    None, the oil column, the changes applied, the costs (fit given, fit
    measured, holdout given, holdout measured))."""
    from hydrasim.diagnose import oil_column as OC
    oc = OC.measure(circuit, fit_logs)
    say(oc.text())
    if not oc.identified:
        return circuit, None, oc, [], ()
    measured = copy.deepcopy(circuit)
    changes = OC.apply(measured, oc)
    costs, metrics = [], []
    for c in (circuit, measured):
        pool = SimPool(c, list(fit_logs) + list(holdout), None, workers)
        try:
            pair = []
            for logs in (fit_logs, holdout):
                rs = ReplaySet(c, logs, [], channels, None, rtol, pool) if logs else None
                pair.append((_cost(rs.residual(np.zeros(0))), rs.metrics(np.zeros(0)))
                            if rs else (math.nan, []))
        finally:
            pool.shutdown()
        costs.append((pair[0][0], pair[1][0]))
        metrics.append((pair[0][1], pair[1][1]))
    (fit0, hold0), (fit1, hold1) = costs
    before, after = (hold0, hold1) if holdout else (fit0, fit1)
    if not after <= before:
        say(f"oil column: not applied (it raises the {'holdout' if holdout else 'fit'} cost "
            f"{before:.4g} -> {after:.4g})")
        return circuit, metrics[0], oc, [], (fit0, fit1, hold0, hold1)
    say("oil column applied: " + "; ".join(changes) + f" (fit cost {fit0:.4g} -> {fit1:.4g}"
        + (f", holdout cost {hold0:.4g} -> {hold1:.4g})" if holdout else ")"))
    return measured, metrics[0], oc, changes, (fit0, fit1, hold0, hold1)


@dataclass
class _Context:
    """What every round of one diagnosis shares."""
    circuit: Circuit
    fit_logs: list
    holdout: list
    channels: list | None
    rtol: float
    probe_rtol: float
    coarse: float
    pool: SimPool
    top_k: int
    min_gain: float
    min_evidence: float
    depth: int
    groups: object
    say: Callable[[str], None]
    local_runs: int = 0        # the rounds' reference runs outside the pool


@dataclass
class _Path:
    """The model a diagnosis has reached: its parameters and values, the effects
    accepted, the candidates struck off or kept as runners-up, the library
    (whose probes the rounds move) and the rounds so far."""
    params: list
    values: np.ndarray
    ci: np.ndarray
    cost_fit: float
    cost_hold: float
    accepted: list
    rejected: set
    runners_up: set
    gridded: set              # command delays already probed on the coarse grid
    lib: list
    rounds: list
    blind: set = field(default_factory=set)   # accepted on the fit logs' AIC (holdout blind)
    retried: set = field(default_factory=set)  # kept once: large gain, interval includes off
    unseen: set = field(default_factory=set)   # found blind by the holdout when fitted

    def branch(self) -> "_Path":
        """A copy to follow one choice without touching this one."""
        return _Path(list(self.params), self.values.copy(), self.ci.copy(), self.cost_fit,
                     self.cost_hold, list(self.accepted), set(self.rejected),
                     set(self.runners_up), set(self.gridded), copy.deepcopy(self.lib),
                     list(self.rounds), set(self.blind), set(self.retried),
                     set(self.unseen))

    def accept(self, c: Candidate, entry: dict, holdout: bool) -> None:
        cal = entry["cal"]
        self.accepted.append(c)
        self.params = [_with_nominal(p, v) for p, v in zip(self.params + c.params, cal.values)]
        self.values, self.ci = cal.values, cal.ci95
        self.cost_fit = cal.cost
        self.cost_hold = cal.holdout_cost_after if holdout else math.nan
        self.runners_up.discard(c.name)
        if entry.get("blind"):
            self.blind.add(c.name)


def _close_second(tried: list[dict], best, share: float):
    """The runner-up of a round (qualified: significant, and gaining at least
    min_gain) whose holdout gain is at least ``share`` of the winner's, as
    (candidate, entry); None if there is none."""
    c_best, e_best = best
    close = [t for t in tried if t["name"] != c_best.name and t["kept"] and
             not t.get("pending") and
             t.get("blind") == e_best.get("blind") and t["gain"] >= share * e_best["gain"]]
    if not close:
        return None
    t = max(close, key=lambda t_: t_["gain"])
    return t["cand"], t


def _round(ctx: _Context, path: _Path):
    """One round on ``path`` (module docstring, steps 1-4): the evidence, the
    fits of the best-ranked candidates and of last round's runners-up, and the
    verdicts; a batch that wins nothing is followed by the next ``ctx.depth``
    - 1 at most (:func:`_fit_batch`). Strikes the failed candidates from the
    path's library and sets its runners-up; accepts nothing. Returns (Round, best (candidate, entry)
    or None, the fitted entries)."""
    # the shared settings
    circuit, fit_logs, channels = ctx.circuit, ctx.fit_logs, ctx.channels
    rtol, probe_rtol, coarse = ctx.rtol, ctx.probe_rtol, ctx.coarse
    pool, groups = ctx.pool, ctx.groups
    top_k, min_evidence = ctx.top_k, ctx.min_evidence
    # the path's model; the sets and the library are the path's own (changed here)
    params, values = path.params, path.values
    cost_fit = path.cost_fit
    accepted, rejected, gridded, lib = path.accepted, path.rejected, path.gridded, path.lib
    runners_up = path.runners_up
    t_round = time.perf_counter()
    sigs, lags, stops = _signatures(circuit, fit_logs, params, values, channels, rtol)
    # probes and their reference run at the circuit's own tolerance (an effect's
    # change is far above that solver error); fits run at rtol
    bases = _base_runs(circuit, fit_logs, params, values, channels, probe_rtol)
    ctx.local_runs += 1 + len(fit_logs)       # the signatures' log and the base runs
    e_probe = residual_pair(bases, coarse)
    pool_c = [c for c in lib if c.name not in rejected and
              c.name not in {a.name for a in accepted}]
    # timing effects make the cost multimodal (a delay of one ringing period fits
    # the ringing again): they are probed on a grid, and the best point is the probe
    jobs, owner = [], []
    runs0 = pool.runs
    centres = sorted({round(v, 4) for v in lags.values() if v > 0})
    sensor_probes = {}
    current = {r for p in params for r in p.refs}       # what the model already fits
    for i, c in enumerate(pool_c):
        grid = [c.probe]
        if c.effect in SCANNED:
            # a coarse grid, and a fine one around the lags the signatures show
            near = centres if c.effect == "command_delay" else \
                [v for v in [lags.get(c.target, 0.0)] if v > 0]
            # a delay (simulated) gets the coarse grid once; later rounds start
            # from its best point (the probe) and the fine grids around the
            # current residual's lags
            vals = {round(float(c.probe[0]), 6)} if c.name in gridded else \
                set(np.round(np.linspace(0.0, SCANNED[c.effect], 11)[1:], 6))
            if c.effect == "command_delay":
                gridded.add(c.name)
            for m in near:
                vals |= set(np.round(m + np.arange(-4, 5) * 0.0025, 6))
            grid = [[v] for v in sorted(vals) if 0 < v <= SCANNED[c.effect]]
        if c.effect.startswith("sensor_") and not (c.effect == "sensor_lag" and
                                                   c.off[0] > 0):
            # a sensor effect acts on the simulated reading only: no new simulation
            # (a declared lag is in the base runs already: its refit goes to the
            # pool, which runs the circuit once a log for every such probe and
            # reads the channels through each probe's lag)
            sensor_probes[i] = [(g, _sensor_residual(bases, c, g[0], coarse))
                                for g in grid]
            continue
        act = _acting(c, fit_logs, bases, current, circuit)
        if not act:
            continue                  # acts on none of the logs: evidence 0
        gs = groups(params + c.params)
        refs = [r for g_ in gs for r in g_]
        for g in grid:
            xf = [v for v, g_ in zip(np.concatenate([values, g]), gs) for _ in g_]
            # one job per log the candidate acts on
            jobs.append([pool.submit(fit_logs[k], refs, channels, xf, probe_rtol)
                         for k in act])
            owner.append((i, g, act))
    outs = []
    for (_, _, act), futs in zip(owner, jobs):
        got = [f.result() for f in futs]
        if any(status != "ok" for status, _ in got):
            outs.append(None)         # the model cannot run with this probe
            continue
        sim = [out for _, out in got]
        # the logs the candidate cannot act on keep the base run
        mine = dict(zip(act, sim))
        outs.append(residual_pair([(rp, mine.get(k, base)) for k, (rp, base)
                                   in enumerate(bases)], coarse))
    owner = [(i, g) for i, g, _ in owner]
    for i, lst in sensor_probes.items():
        for g, r in lst:
            owner.append((i, g))
            outs.append(r)
    probes = [None] * len(pool_c)
    for (i, g), r in zip(owner, outs):
        if r is not None and (probes[i] is None or _cost(r[0]) < _cost(probes[i][0])):
            probes[i] = r
            pool_c[i].probe = list(g)
    e, e_smooth = e_probe if e_probe is not None else (None, None)
    # where each fit log's residual starts and ends (residual_pair's order)
    cuts = np.cumsum([0] + [sum(len(y) for y in sim.values()) for _, sim in bases])
    evidence, spread = [], {}
    for c, r in zip(pool_c, probes):
        if r is None or e is None:
            evidence.append((c, 0.0))
            spread[c.name] = 0.0
            continue
        # the better of the full residual and the one averaged over the coarse
        # window (a stiffness or air probe shifts the ringing's phase: its full
        # change is not along the residual even when its slow change is)
        ts = _two_sided(c)
        s, way = max(_score(r[0] - e, e, ts), _score(r[1] - e_smooth, e_smooth, ts))
        if way < 0:               # the residual asks for the other direction
            c.probe = _mirrored(c)
        evidence.append((c, s))
        spread[c.name] = _spread([(r[0] - e, e), (r[1] - e_smooth, e_smooth)], cuts, way)
    evidence.sort(key=lambda ce: -ce[1])
    tried = []
    best = None
    # the best-ranked of the others, and last round's runners-up whatever their
    # evidence now (a first-order score can miss what a fit finds: after the
    # hoses on dig_1m, the boom friction's probe no longer ranks it in the top
    # three); a runner-up takes none of the others' places
    ranked = [(c, sc) for c, sc in evidence if c.name not in runners_up
              and sc >= min_evidence]
    # one the holdout cannot see can win only a round in which nothing it sees
    # qualifies (step 4): of these, those that would be fitted now are fitted
    # then, after the other batches (:func:`_deferred_batch`), and take no
    # other's place
    back = [(c, sc) for c, sc in evidence if c.name in runners_up]
    unseen = _unseen(ctx, path, [c for c, _ in ranked[:top_k] + back])
    deferred = [ce for ce in ranked[:top_k] + back if ce[0].name in unseen]
    chosen = [ce for ce in ranked[:top_k] + back if ce[0].name not in unseen]
    ranked = [(c, sc) for c, sc in ranked if c.name not in unseen]
    t_fits = time.perf_counter()
    k_round = len(path.rounds) + 1
    ctx.say(f"round {k_round}" + (f" (after {accepted[-1].name})" if accepted else "") +
            f": evidence from {len(jobs) + sum(map(len, sensor_probes.values()))} probes "
            f"({len(jobs)} simulated, {pool.runs - runs0} runs) in {t_fits - t_round:.0f} s; "
            "fitting " +
            (", ".join(c.name for c, _ in chosen) or "nothing"))
    batch = 1
    path.runners_up = set()
    while True:
        best = _fit_batch(ctx, path, chosen, tried, batch)
        if best is not None or batch >= ctx.depth:
            break
        # every candidate fitted failed: the first-order evidence ranked what
        # explains one fit log's own residual (on the excavator after the measured
        # oil column, bucket_curldump's held arm at the bucket's end stop: 0.81 of
        # that log's residual, 0.00 of the others'), not what carries over to the
        # holdout. The next batch is the best by the evidence the other logs
        # give (:func:`_spread`; the back pressure: 0.48 and 0.65 of two logs'),
        # those at least MIN_SPREAD
        done = {t_["name"] for t_ in tried}
        chosen = sorted((ce for ce in ranked if ce[0].name not in done
                         and spread[ce[0].name] >= MIN_SPREAD),
                        key=lambda ce: -spread[ce[0].name])[:top_k]
        if not chosen:
            break
        batch += 1
        ctx.say(f"round {k_round}, batch {batch} (every candidate so far failed): fitting "
                + ", ".join(c.name for c, _ in chosen))
    rounds_entry = Round(cost_fit, [(c.name, s) for c, s in evidence], _entries(tried),
        best[0].name if best else None, sigs, lags, t_fits - t_round,
        time.perf_counter() - t_fits, len(jobs), stops, spread=spread)
    return rounds_entry, best, tried, deferred


def _unseen(ctx: _Context, path: _Path, cands: list[Candidate]) -> set:
    """The names of the candidates the holdout logs cannot see: those that
    cannot change any holdout log's replay at all (:func:`_acts_on` on each
    holdout log's base run at the path's values: a delay of a command the
    holdout holds at zero, a cushion of the probe's length that no holdout
    piston reaches), and those an earlier round on this path found blind at
    their fitted values (:func:`_blind`: the bucket's end cushion, fitted to
    18 mm, which the holdout's bucket never reaches, though it comes within
    the probe's length). None without holdout logs."""
    if not ctx.holdout or not cands:
        return set()
    out = {c.name for c in cands if c.name in path.unseen}
    cands = [c for c in cands if c.name not in out]
    if not cands:
        return out
    current = {r for p in path.params for r in p.refs}
    bases = _base_runs(ctx.circuit, ctx.holdout, path.params, path.values, ctx.channels,
                       ctx.probe_rtol)
    ctx.local_runs += len(ctx.holdout)
    return out | {c.name for c in cands
                  if not _acting(c, ctx.holdout, bases, current, ctx.circuit)}


def _acting(c: Candidate, logs, bases, current: set, circuit: Circuit) -> list[int]:
    """The indices of ``logs`` whose replay candidate c can change
    (:func:`_acts_on`, with each log's base run in ``bases``; a candidate
    refitting what the model already fits (in ``current``) is not judged by
    the base run, which it moves)."""
    fitted = any(r in current for p in c.params for r in p.refs)
    return [k for k, lg in enumerate(logs)
            if _acts_on(c, lg, None if fitted else bases[k][0], circuit)]


def _deferred_batch(ctx: _Context, path: _Path, rnd: Round, tried: list[dict], deferred):
    """The last batch of a round whose other batches won nothing: the
    candidates the holdout logs cannot see (:func:`_unseen`), judged by the
    fit logs' AIC and the blind-holdout guard (:func:`_qualifies`). Adds
    their entries (``deferred`` marked) to ``tried`` and ``rnd``; returns the
    round's best (candidate, entry) or None."""
    t0 = time.perf_counter()
    batch = max((t_["batch"] for t_ in tried), default=0) + 1
    ctx.say(f"round {len(path.rounds) + 1}, batch {batch} (nothing the holdout sees "
            "qualifies): fitting the candidates it is blind to, "
            + ", ".join(c.name for c, _ in deferred))
    n0 = len(tried)
    best = _fit_batch(ctx, path, deferred, tried, batch)
    for t_ in tried[n0:]:
        t_["deferred"] = True
    rnd.fitted = _entries(tried)
    rnd.accepted = best[0].name if best else None
    rnd.wall_fits += time.perf_counter() - t0
    return best


def _entries(tried: list[dict]) -> list[dict]:
    """A round's fitted entries as the report keeps them (without the fit and
    the candidate objects)."""
    return [{k: v for k, v in t_.items() if k not in ("cal", "cand")} for t_ in tried]


def _fit_batch(ctx: _Context, path: _Path, chosen, tried: list[dict], batch: int = 1):
    """Fit the ``chosen`` (candidate, evidence) of a round side by side on the
    path's model, score them, append their entries (marked with their
    ``batch``, the round's first = 1) to ``tried`` and give the
    verdicts (:func:`_verdicts`: the failed ones struck from the path's
    library, its runners-up set). Returns the round's best (candidate, entry)
    among everything tried so far, or None."""
    circuit, fit_logs, holdout, channels = ctx.circuit, ctx.fit_logs, ctx.holdout, ctx.channels
    rtol, probe_rtol, coarse, pool = ctx.rtol, ctx.probe_rtol, ctx.coarse, ctx.pool
    min_gain = ctx.min_gain
    params, cost_fit, cost_hold = path.params, path.cost_fit, path.cost_hold
    rejected = path.rejected
    best = None
    t_fits = time.perf_counter()
    # the candidates are fitted side by side, one thread each, their runs one log
    # per job in the shared pool (one process per fit left a core idle for the
    # last third of a round: three fits on two cores)
    fit_jobs = [(circuit, fit_logs,
                 params + [_with_nominal(p, v) for p, v in zip(c.params, c.probe)],
                 channels, rtol, holdout, coarse, pool,
                 probe_rtol if _scanned_start(c) else None)
                for c, _ in chosen]
    if pool.parallel and len(chosen) > 1:
        cals = pool.threads(lambda j: _fit(*j), fit_jobs)
    else:
        cals = [_fit(*j) for j in fit_jobs]
    blind = _blind(ctx, params, chosen, cals) if holdout else [False] * len(chosen)
    for (c, score), cal, unseen in zip(chosen, cals, blind):
        k = len(c.params)
        new_vals = cal.values[-k:]
        new_ci = cal.ci95[-k:]
        significant = all(not (a <= off <= b) for (a, b), off in zip(new_ci, c.off))
        gain = 1.0 - cal.holdout_cost_after / cost_hold if holdout and not unseen else \
            _aic_gain(cost_fit, cal, k)
        entry = {"name": c.name, "evidence": score, "values": new_vals.tolist(),
                 "at_bound": [_at_bound(p, v) for p, v in zip(c.params, new_vals)],
                 "ci95": new_ci.tolist(), "units": [p.unit for p in c.params],
                 "fit_cost": cal.cost, "holdout_cost": cal.holdout_cost_after,
                 "gain": gain, "significant": significant, "wall": cal.wall,
                 "blind": unseen, "cal": cal, "cand": c, "batch": batch,
                 # what the joint refit does to the holdout through the shared
                 # parameters (a blind effect itself changes nothing there)
                 "holdout_rise": cal.holdout_cost_after / cost_hold - 1.0
                 if holdout and unseen else 0.0}
        tried.append(entry)
        if unseen:
            path.unseen.add(c.name)
    # the holdout's verdict first: an effect judged in-sample (the holdout is blind
    # to it) wins only a round in which no effect the holdout sees qualifies
    for t_ in sorted(tried, key=lambda t_: (t_["blind"], -t_["gain"])):
        if _qualifies(t_, min_gain):
            best = (t_["cand"], t_)
            break
    new = tried[len(tried) - len(chosen):]
    # the verdicts on this batch (an earlier batch of the round won nothing: its
    # entries are struck off or, gaining much but not told from "off", kept)
    path.runners_up = path.runners_up | _verdicts(new, best, min_gain, rejected, path.retried)
    for t_ in new:
        verdict = "the best of the round" if best and t_["name"] == best[0].name else \
            "kept for the next round (its interval includes off)" if t_["pending"] else \
            "kept for the next round" if t_["kept"] else "rejected"
        how = "AIC gain on the fit logs (the holdout is blind to it)" if t_["blind"] else \
            "holdout gain" if holdout else "AIC gain"
        rise = f" (its refit raises the holdout cost {t_['holdout_rise']:+.1%})" \
            if t_["holdout_rise"] > min_gain else ""
        ctx.say(f"  {t_['name']}: {how} {t_['gain']:+.1%}{rise}, {verdict}")
    ctx.say(f"  ({time.perf_counter() - t_fits:.0f} s for the fits)")
    return best


def _verdicts(tried: list[dict], best, min_gain: float, rejected: set, retried: set) -> set:
    """A round's verdicts on its fitted entries besides the winner ``best``
    ((candidate, entry) or None): one that failed (gaining less than
    ``min_gain``, or not told from "off") goes into ``rejected`` and is not
    offered again; one that qualified but lost to a better one stays in the
    library (after the winner is in the residual is another: on dig_1m held
    out, the boom's friction, +39.8 % in round 1 behind the hoses' +43.0 %);
    so, once (its name then in ``retried``), does one gaining at least
    :data:`LARGE_GAIN` on the holdout that its interval cannot yet tell from
    "off" (an effect still missing can be what blurs it). Marks each entry's
    ``pending`` (kept once so) and ``kept``; returns the runners-up, the
    kept entries other than the winner."""
    won = best[0].name if best is not None else None
    for t_ in tried:
        t_["pending"] = not t_["significant"] and t_["gain"] >= LARGE_GAIN and \
            t_.get("holdout_rise", 0.0) <= min_gain and t_["name"] not in retried
        if t_["name"] != won and not _qualifies(t_, min_gain) and not t_["pending"]:
            rejected.add(t_["name"])
        if t_["pending"]:
            retried.add(t_["name"])
        t_["kept"] = t_["name"] not in rejected
    return {t_["name"] for t_ in tried if t_["kept"] and t_["name"] != won}


def _qualifies(t_: dict, min_gain: float) -> bool:
    """A fitted entry may be added: told from "off", gaining ``min_gain``
    (on the holdout, or by AIC where the holdout is blind to it) and, judged
    by AIC, its joint refit not raising the holdout cost by more than
    ``min_gain`` through the parameters it shares with the holdout (tried on
    the excavator with the bucket's end-stop stiffness as a candidate: AIC
    +54 % on the fit logs, and the back pressure and the bucket's friction
    refitted with it cost the holdout 8.6 %; docs/diagnose.md)."""
    return t_["significant"] and t_["gain"] >= min_gain and \
        t_.get("holdout_rise", 0.0) <= min_gain


def _aic_gain(cost_fit: float, cal, k: int) -> float:
    """The share by which adding k parameters lowers the fit logs' AIC (with
    the effective number of residuals m: ``m ln(2 cost / n) + 2 k``), as a
    cost ratio: ``1 - exp((AIC_new - AIC_old) / m)`` = ``1 - (cost_new /
    cost_old) exp(2 k / m)``, from the fit cost ``cost_fit`` without them to
    ``cal.cost`` with them."""
    return _aic_share(cost_fit, cal.cost, k, cal.n_effective)


def _aic_share(cost_without: float, cost_with: float, k: int, m: float) -> float:
    """:func:`_aic_gain` from the two costs and the effective residual count m."""
    return 1.0 - cost_with / cost_without * math.exp(2 * k / m)


#: a candidate gaining at least this share of the holdout cost is kept for one
#: more round though its interval includes "off" (module docstring, step 4)
LARGE_GAIN = 0.10

#: a round's later batch (``depth``) fits only candidates whose evidence
#: without the log that shows them best (:func:`_spread`) is at least this: an
#: effect two logs show. On the excavator after the oil column: the back
#: pressure 0.48, the bucket's frictions 0.23 (round 1, batch 2 won); after the
#: last effect the best left 0.06 (a pressure reading's gain, whose fit then
#: loses 6.8 % on the holdout)
MIN_SPREAD = 0.10

#: a fitted candidate is "unseen" by the holdout logs when switching it off there
#: could move their cost by less than this share of ``min_gain``
BLIND_SHARE = 0.1


def _blind(ctx, params, chosen, cals) -> list[bool]:
    """Per fitted candidate, whether the holdout logs are blind to it: at its
    fitted values, the change ``d`` that switching it off makes to their
    residual ``e`` could move their cost by at most ``(2 |d| |e| + |d|^2) /
    |e|^2 < BLIND_SHARE min_gain`` whatever its direction (the holdout
    cylinder that never reaches a stop cannot tell an end cushion). Such a
    candidate is judged on the fit logs by AIC instead: a holdout gain of
    nought is no verdict on it. Two holdout runs each, side by side."""
    sets = []
    for (c, _), cal in zip(chosen, cals):
        rs = ReplaySet(ctx.circuit, ctx.holdout, ctx.groups(params + c.params), ctx.channels,
                       None, ctx.rtol, ctx.pool)
        off = np.concatenate([cal.values[:-len(c.params)], c.off])
        sets.append((rs, [cal.values, off]))
    out = []
    for rs, xs in sets:
        e, e_off = rs.residual_many(xs)
        if e is None or e_off is None:
            out.append(False)
            continue
        d, ee = float(np.linalg.norm(e_off - e)), float(e @ e)
        out.append(ee > 0 and (2 * d * math.sqrt(ee) + d * d) / ee < BLIND_SHARE * ctx.min_gain)
    return out


def _backward(accepted, params, values, ci, cost_hold, k0, refit, min_gain,
              blind=frozenset(), cost_fit=math.nan):
    """The backward step: each accepted effect whose interval includes "off"
    (after the later effects' joint refits) is refitted out (``refit(params)``
    returns a :class:`Calibration` with its costs) and goes if the holdout
    cost rises by less than ``min_gain`` without it; one the holdout still
    needs stays, and the next faded one is tried. An effect accepted on the
    fit logs' AIC because the holdout is blind to it (named in ``blind``) is
    judged as it was accepted: it stays if its AIC gain over the refit
    without it (fit cost ``cost_fit`` with it) is at least ``min_gain``; the
    holdout, which cannot see it, would let it go whatever it does. Returns
    (accepted, params, values, ci, holdout cost, [(dropped name, holdout
    change)])."""
    accepted, dropped, needed = list(accepted), [], set()
    while True:
        faded = [j for j in _faded(accepted, ci, k0) if accepted[j].name not in needed]
        if not faded:
            return accepted, params, values, ci, cost_hold, dropped
        j = faded[0]
        i0 = k0 + sum(len(a.params) for a in accepted[:j])
        k = len(accepted[j].params)
        ps = params[:i0] + params[i0 + k:]
        cal = refit(ps)
        change = cal.holdout_cost_after / cost_hold - 1.0
        if accepted[j].name in blind:
            keep = _aic_share(cal.cost, cost_fit, k, cal.n_effective) >= min_gain
        else:
            keep = change > min_gain
        if keep:
            needed.add(accepted[j].name)      # still needed: it stays (reported)
            continue
        dropped.append((accepted[j].name, change))
        del accepted[j]
        params = [_with_nominal(p, v) for p, v in zip(ps, cal.values)]
        values, ci = cal.values, cal.ci95
        cost_hold, cost_fit = cal.holdout_cost_after, cal.cost


def _base_runs(circuit, logs, params, values, channels, rtol):
    """The current model's simulated channels on every log, with the replays."""
    return ReplaySet(circuit, logs, [p.refs for p in params], channels, None, rtol).runs(values)


#: a relief whose pressure difference stays below this share of its setting in
#: a fit log is idle there: its setting (probed 5 % lower) and its override
#: cannot change that log's traces (:func:`_acts_on`)
RELIEF_IDLE = 0.93


def _sensor_residual(bases, c: Candidate, v: float, window: float):
    """(full, window-averaged) normalised residual with sensor effect c at value v
    applied to the base runs' readings."""
    from hydrasim.compare import first_order_lag

    def read(rp, col, y):
        if col != c.target:
            return y
        if c.effect == "sensor_lag":
            return first_order_lag(rp.t, y, v) if v > 0 else y
        return y + v if c.effect == "sensor_offset" else v * y
    return residual_pair([(rp, {col: read(rp, col, y) for col, y in sim.items()})
                          for rp, sim in bases], window)


def _fill_offsets(lib: list[Candidate], logs: list[Log]) -> None:
    """Sensor-offset candidates get bounds and probe from the channel's range,
    around their "off" (0 for a logged copy's offset, the declared one for a
    sensor inside a loop)."""
    for c in lib:
        if c.effect == "sensor_offset":
            span = max(float(np.nanmax(lg.column(c.target)) - np.nanmin(lg.column(c.target)))
                       for lg in logs if c.target in lg) or 1.0
            base = c.off[0]
            c.params[0] = replace(c.params[0], lo=base - 0.5 * span, hi=base + 0.5 * span,
                                  nominal=base)
            c.probe = [base + 0.02 * span]


def _metrics_of(circuit, logs, params, values, channels, rtol, pool):
    if not logs:
        return []
    return ReplaySet(circuit, logs, [p.refs for p in params], channels, None, rtol,
                     pool).metrics(values)


def _signatures(circuit, logs, params, values, channels, rtol):
    """Strongest correlations and best lag of each channel's residual on the
    first fit log, and the dead stops (log, model) of its position channels."""
    rp, sim = ReplaySet(circuit, logs[:1], [p.refs for p in params], channels, None,
                        rtol).runs(values)[0]
    result = rp.last_result
    commands = {col: rp.log.column(col) for col in rp.drive}
    sigs, lags, stops = {}, {}, {}
    for col, y in sim.items():
        meas = rp.measured[col]
        sig = signature(rp.t, y - meas, meas, y, result, commands)
        sigs[col] = strongest(sig)
        lags[col] = sig["lag [s]"]
        if is_position(col):
            stops[col] = (dead_stops(rp.t, meas), dead_stops(rp.t, y))
    return sigs, lags, stops

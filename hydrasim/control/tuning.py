"""PID tuning of a loop in a circuit: rules, optimisation, loop metrics.

The plant ``P(s)`` comes from :func:`hydrasim.control.loop.open_loop`; the
controller is hydrasim's ``pid`` component in the linear range::

    C(s) = kp + ki/s + kd s/(T_f s + 1),    L(s) = C(s) P(s),
    S = 1/(1 + L),   T = L/(1 + L)   (setpoint -> measurement)

Metrics (:func:`analyse`), all from the frequency response on a dense
logarithmic grid, refined by root finding, so no transfer-function
conversion of a many-state plant is needed:

- gain margin [dB] and phase-crossover frequency (phase of L = -180 deg),
- phase margin [deg] and gain-crossover frequency (|L| = 1),
- peak sensitivity ``Ms = max |S|`` (1/Ms is the distance of L to -1),
- closed-loop bandwidth: the first frequency where |T| is 3 dB below |T(0)|,
- step metrics of T: 10-90 % rise time, overshoot, 2 % settling time.

Tuning:

- :func:`ziegler_nichols`: the classical ultimate-gain rule, the ultimate
  gain ``K_u`` and period ``T_u`` read from the linear plant (no
  experiment): P ``0.5 K_u``; PI ``0.45 K_u, T_i = T_u/1.2``; PID
  ``0.6 K_u, T_i = T_u/2, T_d = T_u/8``.
- :func:`gain_margin_rule`: the proportional gain that leaves a stated gain
  margin, the usual rule for valve-controlled (integrating) servos.
- :func:`tune`: minimise ITAE (or IAE, ISE) of the closed-loop step,
  ``integral t |e| dt``, subject to a minimum gain and phase margin and an
  optional maximum ``Ms``, by Nelder-Mead on the logarithms of the gains
  from several starts (penalty for violated constraints).

:func:`verify` runs the nonlinear circuit with the gains (valve limits, flow
saturation and all) and measures the same step metrics on the simulated
trace.
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq, minimize

from hydrasim.errors import HydrasimError

STRUCTURES = ("P", "PI", "PD", "PID")
OBJECTIVES = ("itae", "iae", "ise")


@dataclass
class PIDGains:
    """Gains of hydrasim's ``pid``: ``kp`` [u/e], ``ki`` [u/(e s)], ``kd``
    [u s/e], derivative filter ``tf`` [s]."""
    kp: float
    ki: float = 0.0
    kd: float = 0.0
    tf: float = 0.01

    def response(self, w: np.ndarray) -> np.ndarray:
        """C(jw)."""
        s = 1j * np.asarray(w, float)
        return self.kp + self.ki / s + self.kd * s / (self.tf * s + 1.0)

    def ss(self):
        """The controller as a ``control.StateSpace`` (states: integral,
        derivative filter)."""
        import control
        a = np.array([[0.0, 0.0], [0.0, -1.0 / self.tf]])
        b = np.array([[self.ki], [1.0 / self.tf]])
        c = np.array([[1.0, -self.kd / self.tf]])
        d = np.array([[self.kp + self.kd / self.tf]])
        return control.ss(a, b, c, d)

    def params(self) -> dict:
        """The ``pid`` component's parameter values."""
        return {"kp": self.kp, "ki": self.ki, "kd": self.kd, "derivative_filter": self.tf}

    def __str__(self) -> str:
        return f"kp {self.kp:.4g}, ki {self.ki:.4g} 1/s, kd {self.kd:.4g} s (T_f {self.tf:g} s)"


@dataclass
class Margins:
    """Stability margins of a loop transfer function L."""
    gain_margin_db: float           # inf when the phase never reaches -180 deg
    w_phase_crossover: float        # rad/s
    phase_margin_deg: float         # inf when |L| never crosses 1
    w_gain_crossover: float         # rad/s
    sensitivity_peak: float         # Ms = max |1/(1 + L)|


@dataclass
class StepMetrics:
    """Step response metrics: rise (10-90 %) and settling (2 % band) times
    [s] after the step, overshoot [%] of the step, final error [fraction of
    the step] (mean over the last 5 % of the record)."""
    rise_time: float
    overshoot_pct: float
    settling_time: float
    final_error: float


@dataclass
class LoopReport:
    """Linear metrics of a tuned loop (:func:`analyse`)."""
    gains: PIDGains
    stable: bool
    margins: Margins
    bandwidth: float                # rad/s, closed loop, -3 dB
    step: StepMetrics
    t: np.ndarray = field(repr=False)
    y: np.ndarray = field(repr=False)     # unit step response of T
    #: right-half-plane modes of the plant that the loop does not move (the
    #: loop is called stable without them; they drift whatever the gains)
    drift_modes: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def summary(self) -> str:
        m, s = self.margins, self.step
        return (f"{self.gains}: GM {m.gain_margin_db:.1f} dB at {m.w_phase_crossover:.4g} rad/s, "
                f"PM {m.phase_margin_deg:.1f} deg at {m.w_gain_crossover:.4g} rad/s, "
                f"Ms {m.sensitivity_peak:.2f}, bandwidth {self.bandwidth / (2 * math.pi):.3g} Hz; "
                f"step: rise {s.rise_time * 1e3:.1f} ms, overshoot {s.overshoot_pct:.1f} %, "
                f"settling {s.settling_time * 1e3:.1f} ms"
                + (f"; the plant drifts outside the loop (modes {', '.join(f'{e.real:.3g}' for e in self.drift_modes)} 1/s)"
                   if self.drift_modes.size else ""))


def step_metrics(t, y, t_step: float, y0: float, y1: float, band: float = 0.02) -> StepMetrics:
    """Metrics of a recorded step response ``y(t)`` from ``y0`` towards
    ``y1`` starting at ``t_step`` (works on simulated traces and on linear
    responses alike)."""
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    keep = t >= t_step
    t, y = t[keep] - t_step, y[keep]
    amp = y1 - y0
    if amp == 0 or t.size < 3:
        raise HydrasimError("step metrics need a step of non-zero size and a record after it")
    x = (y - y0) / amp                                   # normalised: 0 -> 1

    def first(level):
        k = np.flatnonzero(x >= level)
        if k.size == 0:
            return math.inf
        k = k[0]
        if k == 0:
            return t[0]
        return t[k - 1] + (level - x[k - 1]) * (t[k] - t[k - 1]) / (x[k] - x[k - 1])

    rise = first(0.9) - first(0.1)
    overshoot = max(0.0, 100.0 * (x.max() - 1.0))
    outside = np.flatnonzero(np.abs(x - 1.0) > band)
    if outside.size == 0:
        settling = 0.0
    elif outside[-1] == x.size - 1:
        settling = math.inf
    else:                                 # interpolate the last exit from the band
        i = outside[-1]
        d0, d1 = abs(x[i] - 1.0) - band, abs(x[i + 1] - 1.0) - band
        settling = t[i] + d0 * (t[i + 1] - t[i]) / (d0 - d1)
    tail = x[t >= 0.95 * t[-1]]
    return StepMetrics(rise, overshoot, settling, float(1.0 - tail.mean()))


def _grid(plant, n: int = 3000) -> np.ndarray:
    poles = np.abs(plant.poles())
    fast = poles.max() if poles.size and poles.max() > 0 else 1e3
    return np.logspace(-3, math.log10(10 * fast), n)


class _Plant:
    """A plant's frequency response on a grid, kept for repeated analysis."""

    def __init__(self, plant, w=None):
        if plant.ninputs != 1:
            raise HydrasimError(f"the plant has {plant.ninputs} inputs; tuning needs one")
        self.sys = plant[0, 0] if plant.noutputs > 1 else plant
        self.w = _grid(self.sys) if w is None else np.asarray(w, float)
        a, b = self.sys.A, self.sys.B[:, 0]
        c, d = self.sys.C[0], self.sys.D[0, 0]
        eye = np.eye(a.shape[0])
        self.eval = lambda w: np.array([c @ np.linalg.solve(1j * wk * eye - a, b) + d
                                        for wk in np.atleast_1d(w)])
        self.p = self.eval(self.w)
        self.open_eigs = np.linalg.eigvals(a)


def _as_plant(plant) -> _Plant:
    """A ``control.StateSpace``, a :class:`~hydrasim.control.loop.Loop` or a
    ``_Plant`` as a ``_Plant``."""
    return plant if isinstance(plant, _Plant) else _Plant(getattr(plant, "plant", plant))


def _margins(plant: _Plant, gains: PIDGains) -> Margins:
    w = plant.w
    L = gains.response(w) * plant.p
    lw = np.log10(w)

    def loop(x):
        return gains.response(np.array([10.0 ** x]))[0] * plant.eval(10.0 ** x)[0]

    # phase crossover: the phase of L is -180 deg (mod 360) where -L is real
    # and positive, i.e. angle(-L) changes sign away from its +-180 deg wrap
    a = np.angle(-L)
    gm, wpc = math.inf, math.nan
    for i in np.flatnonzero((np.sign(a[:-1]) != np.sign(a[1:]))
                            & (np.abs(a[:-1]) < math.pi / 2) & (np.abs(a[1:]) < math.pi / 2)):
        x = brentq(lambda x: np.angle(-loop(x)), lw[i], lw[i + 1])
        g = -20.0 * math.log10(abs(loop(x)))
        if abs(g) < abs(gm):                  # the crossing nearest instability
            gm, wpc = g, 10.0 ** x
    # gain crossover: |L| = 1; phase margin = angle(-L) there, in degrees
    mag = np.abs(L)
    pm, wgc = math.inf, math.nan
    for i in np.flatnonzero(np.diff(np.sign(mag - 1.0)) != 0):
        x = brentq(lambda x: abs(loop(x)) - 1.0, lw[i], lw[i + 1])
        p = math.degrees(np.angle(-loop(x)))
        if p < pm:
            pm, wgc = p, 10.0 ** x
    ms = float(np.max(1.0 / np.abs(1.0 + L)))
    return Margins(gm, wpc, pm, wgc, ms)


def _closed_loop(plant: _Plant, gains: PIDGains):
    import control
    return control.feedback(control.series(gains.ss(), plant.sys), 1)


def _unstable(cl, plant: _Plant) -> tuple[np.ndarray, np.ndarray]:
    """Closed-loop eigenvalues in the right half plane, split into those
    the loop creates or keeps (the loop is unstable) and the plant's own
    drift modes that the feedback does not move (within 0.1 %: modes the
    loop neither sees nor drives, e.g. a neighbouring actuator's slow creep
    under load)."""
    ev = np.linalg.eigvals(cl.A)
    tol = 1e-9 * max(1.0, np.abs(ev).max())
    bad = ev[ev.real > tol]
    if bad.size == 0:
        return bad, bad
    own = plant.open_eigs
    drift = np.array([abs(own - e).min() <= 1e-3 * abs(e) + tol for e in bad])
    return bad[~drift], bad[drift]


def _stable(cl, plant: _Plant) -> bool:
    return _unstable(cl, plant)[0].size == 0


def _horizon(plant: _Plant, gains: PIDGains) -> float:
    m = _margins(plant, gains)
    wc = m.w_gain_crossover if math.isfinite(m.w_gain_crossover) else 1.0
    return 30.0 / wc


def _step(sys, t_end: float, n: int = 1500):
    import control
    t = np.linspace(0.0, t_end, n)
    return t, np.asarray(control.step_response(sys, T=t).outputs).reshape(-1)


def _bandwidth(plant: _Plant, gains: PIDGains) -> float:
    L = gains.response(plant.w) * plant.p
    T = np.abs(L / (1.0 + L))
    below = np.flatnonzero(T < T[0] / math.sqrt(2.0))
    if below.size == 0:
        return math.inf
    i = below[0]
    if i == 0:
        return plant.w[0]
    return float(np.interp(-1 / math.sqrt(2.0), [-T[i - 1] / T[0], -T[i] / T[0]],
                           [plant.w[i - 1], plant.w[i]]))


def analyse(plant, gains: PIDGains, t_end: float | None = None) -> LoopReport:
    """Margins, bandwidth and unit-step metrics of the loop ``gains`` closes
    around ``plant`` (a SISO ``control.StateSpace``, or the plant of a
    :class:`~hydrasim.control.loop.Loop`); ``t_end`` [s]: the step's record
    (default 30 / gain-crossover frequency)."""
    plant = _as_plant(plant)
    cl = _closed_loop(plant, gains)
    unstable, drift = _unstable(cl, plant)
    t_end = t_end or _horizon(plant, gains)
    t, y = _step(cl, t_end)
    return LoopReport(gains, unstable.size == 0, _margins(plant, gains), _bandwidth(plant, gains),
                      step_metrics(t, y, 0.0, 0.0, 1.0), t, y, drift)


def ultimate_gain(plant) -> tuple[float, float]:
    """(K_u, T_u [s]): the proportional gain that brings the loop to the
    stability limit and the period of the oscillation there."""
    plant = _as_plant(plant)
    m = _margins(plant, PIDGains(1.0))
    if not math.isfinite(m.gain_margin_db):
        raise HydrasimError("the plant's phase never reaches -180 deg: no ultimate gain "
                            "(any proportional gain is stable); use tune() instead")
    return 10 ** (m.gain_margin_db / 20.0), 2 * math.pi / m.w_phase_crossover


def ziegler_nichols(plant, structure: str = "PID", tf: float | None = None) -> PIDGains:
    """Ziegler-Nichols ultimate-gain rule (see the module docstring);
    ``tf`` [s]: derivative filter (default T_d / 10)."""
    structure = _structure(structure)
    ku, tu = ultimate_gain(plant)
    if structure == "P":
        return PIDGains(0.5 * ku)
    if structure == "PI":
        kp = 0.45 * ku
        return PIDGains(kp, kp / (tu / 1.2))
    if structure == "PD":
        kp, td = 0.8 * ku, tu / 8
        return PIDGains(kp, 0.0, kp * td, tf or td / 10)
    kp, ti, td = 0.6 * ku, tu / 2, tu / 8
    return PIDGains(kp, kp / ti, kp * td, tf or td / 10)


def gain_margin_rule(plant, gain_margin_db: float = 10.0) -> PIDGains:
    """Proportional gain that leaves ``gain_margin_db`` of gain margin."""
    ku, _ = ultimate_gain(plant)
    return PIDGains(ku / 10 ** (gain_margin_db / 20.0))


def _structure(structure: str) -> str:
    s = structure.upper()
    if s not in STRUCTURES:
        raise HydrasimError(f"controller structure {structure!r}: expected one of "
                            f"{', '.join(STRUCTURES)}")
    return s


@dataclass
class Tuning:
    """Result of :func:`tune`: the gains, the loop metrics on each plant
    (``reports``, in the order given; ``report`` is the first), the cost
    (objective per unit step, summed over the plants; s^2 for ITAE) and the
    number of cost evaluations."""
    gains: PIDGains
    reports: list
    objective: str
    cost: float
    evaluations: int
    constraints: dict

    @property
    def report(self) -> LoopReport:
        return self.reports[0]


def _as_plants(plant) -> list[_Plant]:
    many = plant if isinstance(plant, (list, tuple)) else [plant]
    if not many:
        raise HydrasimError("tune needs at least one plant")
    return [_as_plant(p) for p in many]


def _shortfall(m: Margins, overshoot_pct: float, c: dict) -> float:
    """How far a design misses its constraints (0: met), in units of each."""
    short = max(0.0, c["gm_min_db"] - m.gain_margin_db) / 6.0 \
        + max(0.0, c["pm_min_deg"] - m.phase_margin_deg) / 45.0
    if c["ms_max"] is not None:
        short += max(0.0, m.sensitivity_peak - c["ms_max"]) / c["ms_max"]
    if c["overshoot_max_pct"] is not None:
        short += max(0.0, overshoot_pct - c["overshoot_max_pct"]) / 10.0
    return short


def tune(plant, structure: str = "PI", objective: str = "itae", *, gm_min_db: float = 6.0,
         pm_min_deg: float = 45.0, ms_max: float | None = None,
         overshoot_max_pct: float | None = None, t_end: float | None = None,
         tf: float | None = None, start: PIDGains | None = None) -> Tuning:
    """Gains of ``structure`` (P, PI, PD, PID) minimising ``objective``
    (itae, iae, ise) of the closed-loop unit step over ``t_end`` [s] with
    gain margin >= ``gm_min_db``, phase margin >= ``pm_min_deg`` and, if
    given, ``Ms <= ms_max`` and a linear step overshoot <=
    ``overshoot_max_pct``.

    ``plant`` may be a list of plants (the loop linearised at several
    operating points, e.g. at rest and moving, or across the stroke): the
    constraints then hold on every one and the objective is their sum, a
    robust design. Starts from ``start``, the gain-margin rule and
    Ziegler-Nichols on the plant with the smallest ultimate gain."""
    structure = _structure(structure)
    if objective not in OBJECTIVES:
        raise HydrasimError(f"objective {objective!r}: expected one of {', '.join(OBJECTIVES)}")
    plants = _as_plants(plant)
    cons = {"gm_min_db": gm_min_db, "pm_min_deg": pm_min_deg, "ms_max": ms_max,
            "overshoot_max_pct": overshoot_max_pct}
    names = {"P": ["kp"], "PI": ["kp", "ki"], "PD": ["kp", "kd"],
             "PID": ["kp", "ki", "kd"]}[structure]
    starts = []
    limited = []
    for p in plants:
        try:
            limited.append((ultimate_gain(p)[0], p))
        except HydrasimError:
            pass
    if limited:
        worst = min(limited, key=lambda kp: kp[0])[1]
        starts += [gain_margin_rule(worst, gm_min_db + 4.0), ziegler_nichols(worst, structure)]
    if start is not None:
        starts.insert(0, start)
    if not starts:
        starts = [PIDGains(1.0)]
    base_tf = tf or next((s.tf for s in starts if s.kd > 0), None) or 0.01
    t_end = t_end or max(_horizon(p, starts[0]) for p in plants)
    count = [0]

    def gains_of(z):
        g = dict(zip(names, 10.0 ** np.asarray(z)))
        return PIDGains(g.get("kp", 0.0), g.get("ki", 0.0), g.get("kd", 0.0), base_tf)

    def cost(z):
        count[0] += 1
        g = gains_of(z)
        total, short = 0.0, 0.0
        for p in plants:
            cl = _closed_loop(p, g)
            if not _stable(cl, p):
                return 1e6
            t, y = _step(cl, t_end)
            e = 1.0 - y
            if objective == "itae":
                total += np.trapezoid(t * np.abs(e), t)
            elif objective == "iae":
                total += np.trapezoid(np.abs(e), t)
            else:
                total += np.trapezoid(e * e, t)
            short = max(short, _shortfall(_margins(p, g), max(0.0, 100.0 * (y.max() - 1.0)),
                                          cons))
        return total * (1.0 + 100.0 * short) + (1e3 * short if short > 0 else 0.0)

    best = None
    for s in starts:
        z0 = [math.log10(getattr(s, n)) if getattr(s, n) > 0 else
              math.log10(s.kp * {"ki": 1.0, "kd": 1e-3}[n]) for n in names]
        r = minimize(cost, z0, method="Nelder-Mead",
                     options={"xatol": 1e-3, "fatol": 1e-9, "maxfev": 150 * len(names)})
        if best is None or r.fun < best.fun:
            best = r
    g = gains_of(best.x)
    reports = [analyse(p, g, t_end) for p in plants]
    worst = max(_shortfall(rep.margins, rep.step.overshoot_pct, cons) for rep in reports)
    if worst > 1e-3:
        raise HydrasimError(f"no {structure} gains meet GM >= {gm_min_db} dB, PM >= {pm_min_deg} "
                            f"deg{f', Ms <= {ms_max}' if ms_max else ''}"
                            f"{f', overshoot <= {overshoot_max_pct} %' if overshoot_max_pct else ''}"
                            f" on every plant (best: {reports[0].summary()}); relax a constraint "
                            "or change the structure")
    return Tuning(g, reports, objective, float(best.fun), count[0], cons)


@dataclass
class Verification:
    """A nonlinear closed-loop step (:func:`verify`)."""
    gains: PIDGains
    step: StepMetrics
    y0: float
    y1: float
    t_step: float
    result: object = field(repr=False)


def verify(circuit, gains: PIDGains, controller: str = "pid", amplitude: float | None = None,
           t_end: float | None = None) -> Verification:
    """Simulate ``circuit`` (nonlinear, as declared) with ``gains`` in
    ``controller``, whose set point must come from a ``step`` source, and
    measure the step metrics of the controller's measured signal. With
    ``amplitude`` the step's final value is set to initial + amplitude (a
    small step checks the linear design; the declared step checks the
    saturated one)."""
    import hydrasim
    c = copy.deepcopy(circuit)
    pid = c.component(controller)
    pid.values.update(gains.params())
    src = c.signal_source()
    sp = src.get((controller, "setpoint"))
    ms = src.get((controller, "measurement"))
    if sp is None or c.component(sp[0]).type_name != "step":
        raise HydrasimError(f"verify needs {controller!r}'s set point from a 'step' source "
                            f"(got {sp[0] + ' (' + c.component(sp[0]).type_name + ')' if sp else 'none'})")
    step = c.component(sp[0])
    if amplitude is not None:
        step.values["final"] = step["initial"] + amplitude
    if t_end is not None:
        c.settings.t_end = t_end
    r = hydrasim.simulate(c)
    y = r[f"{ms[0]}.{ms[1]}"]
    return Verification(gains, step_metrics(r.t, y, step["time"], step["initial"], step["final"]),
                        step["initial"], step["final"], step["time"], r)

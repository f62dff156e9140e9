"""A small recurrent network for one actuator: cylinder velocity from its
valve command, its load and its own previous velocity (after Cannon &
Singh, "Models for Automated Earthmoving": three inputs, five hidden nodes,
one output, the inputs delayed to match the system's latency).

For sample k (time step dt), with the command and load delayed by ``delay``
samples and the previous *predicted* velocity fed back::

    a_k = [u_{k-d}, F_{k-d}, v_{k-1}] scaled to O(1)
    h_k = tanh(W1 a_k + b1)                   (hidden, ``hidden`` nodes)
    v_k = scale_v (w2 . h_k + b2)

The recurrence runs on the network's own output (a free run): what a
forward model needs, where no measured velocity exists. Training
(:func:`fit`) first fits the one-step predictor with the measured previous
velocity in place of the prediction (teacher forcing, a smooth problem),
then refines all weights on the free-run error, from several starts; the
delay is the one whose free run fits best: on validation records when
given, else on the training ones.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit
from scipy.optimize import least_squares


@njit(cache=True)
def _free_run(w, n_hidden, u, f, v0, delay):
    """Velocities predicted sample by sample, fed back (scaled units)."""
    n = u.shape[0]
    W1 = w[:3 * n_hidden].reshape(n_hidden, 3)
    b1 = w[3 * n_hidden:4 * n_hidden]
    w2 = w[4 * n_hidden:5 * n_hidden]
    b2 = w[5 * n_hidden]
    v = np.empty(n)
    prev = v0
    for k in range(n):
        j = k - delay
        if j < 0:
            j = 0
        acc = b2
        for i in range(n_hidden):
            s = b1[i] + W1[i, 0] * u[j] + W1[i, 1] * f[j] + W1[i, 2] * prev
            acc += w2[i] * math.tanh(s)
        v[k] = acc
        prev = acc
    return v


TEACHER_NFEV = 100       # iterations of a teacher-forced fit
REFINED_DELAYS = 3       # delays whose free run is refined


def n_weights(hidden: int) -> int:
    return 5 * hidden + 1


@dataclass
class Sequence:
    """One actuator's record: command [1], load [N], velocity [m/s] at a
    fixed step ``dt`` [s]."""
    name: str
    dt: float
    command: np.ndarray
    load: np.ndarray
    velocity: np.ndarray


@dataclass
class ActuatorNet:
    """A trained network (see the module docstring). Scales: command,
    load [N], velocity [m/s] are divided by them inside the network."""
    hidden: int
    delay: int                      # samples
    dt: float                       # s
    weights: np.ndarray
    scale_u: float = 1.0
    scale_f: float = 1.0
    scale_v: float = 1.0
    info: dict = field(default_factory=dict)

    @property
    def delay_s(self) -> float:
        return self.delay * self.dt

    def predict(self, command, load, v0: float = 0.0) -> np.ndarray:
        """Free-run velocity [m/s] for command and load sequences at ``dt``."""
        u = np.ascontiguousarray(command, float) / self.scale_u
        f = np.ascontiguousarray(load, float) / self.scale_f
        return self.scale_v * _free_run(self.weights, self.hidden, u, f, v0 / self.scale_v,
                                        self.delay)

    def to_dict(self) -> dict:
        return {"hidden": self.hidden, "delay": self.delay, "dt": self.dt,
                "weights": [float(x) for x in self.weights], "scale_u": self.scale_u,
                "scale_f": self.scale_f, "scale_v": self.scale_v, "info": self.info}

    @classmethod
    def from_dict(cls, d: dict) -> "ActuatorNet":
        return cls(int(d["hidden"]), int(d["delay"]), float(d["dt"]),
                   np.array(d["weights"], float), float(d["scale_u"]), float(d["scale_f"]),
                   float(d["scale_v"]), dict(d.get("info", {})))


def _scales(seqs):
    cat = lambda key: np.concatenate([getattr(s, key) for s in seqs])    # noqa: E731
    return (float(np.max(np.abs(cat("command")))) or 1.0,
            float(np.max(np.abs(cat("load")))) or 1.0,
            float(np.max(np.abs(cat("velocity")))) or 1.0)


def _scaled(seqs, su, sf, sv):
    return [(s.command / su, s.load / sf, s.velocity / sv) for s in seqs]


def _teacher_forced(data, hidden, delay, w0):
    """One-step fit with the measured previous velocity (analytic Jacobian)."""
    rows = []
    for u, f, v in data:
        j = np.clip(np.arange(len(u)) - delay, 0, None)
        rows.append((np.stack([u[j], f[j], np.concatenate([[v[0]], v[:-1]])]), v))
    a = np.concatenate([r[0] for r in rows], axis=1)          # (3, m)
    target = np.concatenate([r[1] for r in rows])

    def parts(w):
        W1 = w[:3 * hidden].reshape(hidden, 3)
        h = np.tanh(W1 @ a + w[3 * hidden:4 * hidden, None])  # (hidden, m)
        return h, w[4 * hidden:5 * hidden]

    def res(w):
        h, w2 = parts(w)
        return w2 @ h + w[5 * hidden] - target

    def jac(w):
        h, w2 = parts(w)
        g = (w2[:, None] * (1.0 - h * h))                       # d out / d pre-activation
        dW1 = (g[:, None, :] * a[None, :, :]).reshape(3 * hidden, -1)
        return np.vstack([dW1, g, h, np.ones((1, a.shape[1]))]).T

    return least_squares(res, w0, jac=jac, method="lm", max_nfev=TEACHER_NFEV).x


def _free_residual(w, data, hidden, delay):
    return np.concatenate([_free_run(w, hidden, np.ascontiguousarray(u), np.ascontiguousarray(f),
                                     v[0], delay) - v for u, f, v in data])


def fit(seqs: list[Sequence], hidden: int = 5, delays=range(0, 31, 2), starts: int = 4,
        seed: int = 0, max_nfev: int = 100,
        validation: list[Sequence] | None = None) -> ActuatorNet:
    """Train on ``seqs`` (all at the same dt): for each delay [samples],
    teacher-forced fits from ``starts`` random starts, scored by their
    free run; the free runs of the ``REFINED_DELAYS`` best delays are then
    refined on the free-run error; the best of those wins, by its free-run
    error on the ``validation`` sequences when given (not trained on), else
    on the training ones."""
    from threadpoolctl import threadpool_limits
    with threadpool_limits(1):        # BLAS threads only slow matrices this small
        return _fit(seqs, hidden, delays, starts, seed, max_nfev, validation or [])


def _fit(seqs, hidden, delays, starts, seed, max_nfev, validation):
    dt = seqs[0].dt
    if any(abs(s.dt - dt) > 1e-9 for s in seqs):
        raise ValueError("all training sequences must share one time step")
    su, sf, sv = _scales(seqs)
    data = _scaled(seqs, su, sf, sv)
    rng = np.random.default_rng(seed)
    n = n_weights(hidden)
    screened = {}
    for d in delays:
        best_d = None
        for _ in range(starts):
            w = _teacher_forced(data, hidden, int(d), 0.5 * rng.standard_normal(n))
            cost = float(np.sum(_free_residual(w, data, hidden, int(d)) ** 2))
            if math.isfinite(cost) and (best_d is None or cost < best_d[0]):
                best_d = (cost, w)
        if best_d is not None:
            screened[int(d)] = best_d
    if not screened:
        raise ValueError("no delay gave a finite free run")
    check = _scaled(validation, su, sf, sv)
    best = None
    for d in sorted(screened, key=lambda k: screened[k][0])[:REFINED_DELAYS]:
        sol = least_squares(_free_residual, screened[d][1], args=(data, hidden, d),
                            method="trf", max_nfev=max_nfev, x_scale="jac")
        cost = float(np.sum(sol.fun ** 2))
        judged = float(np.sum(_free_residual(sol.x, check, hidden, d) ** 2)) if check else cost
        if not math.isfinite(judged):
            judged = math.inf
        if best is None or judged < best[0]:
            best = (judged, d, sol.x, cost)
    m = sum(len(s.velocity) for s in seqs)
    info = {"train": [s.name for s in seqs], "rms_train [m/s]": sv * math.sqrt(best[3] / m),
            "delay_costs": {d: sv * math.sqrt(c / m) for d, (c, _) in screened.items()}}
    if check:
        mv = sum(len(s.velocity) for s in validation)
        info["validation"] = [s.name for s in validation]
        info["rms_validation [m/s]"] = sv * math.sqrt(best[0] / mv)
    return ActuatorNet(hidden, best[1], dt, best[2], su, sf, sv, info)

"""The signature of a residual: what it moves with.

For each compared channel, the residual ``e = simulated - measured`` is
correlated with quantities that betray a missing effect:

- ``sign(v)`` of each cylinder (Coulomb friction, dead band),
- ``v`` (viscous friction), ``dv/dt`` (inertia, compliance),
- ``p_cap - p_rod`` of each cylinder (internal leakage),
- the measured level of the channel (pressure-dependent effects: entrained
  air, pump leakage, sensor gain),
- the driven commands;

and the lag at which the simulated and measured traces agree best
(transport delay, sensor lag: positive when the measurement is late) and the
fraction of the residual's power above 2 Hz (ringing the model has and the
machine has not, or the reverse).

And, on the position channels (cylinder lengths, joint angles), the **dead
stops** of the measurement and of the simulation (:func:`dead_stops`): a
motion that stops dead after moving is what static (Coulomb) friction does
and a viscous loss does not (the excavator's logs stop dead after every
command; the frictionless model rings on).
"""
from __future__ import annotations

import numpy as np


def _corr(a, b) -> float:
    ok = np.isfinite(a) & np.isfinite(b)
    if ok.sum() < 3:
        return 0.0
    a, b = a[ok] - a[ok].mean(), b[ok] - b[ok].mean()
    d = np.sqrt(np.dot(a, a) * np.dot(b, b))
    return float(np.dot(a, b) / d) if d > 0 else 0.0


def best_lag(t, sim, meas, max_lag=0.5) -> float:
    """Shift [s] of the measurement against the simulation that correlates
    their rates best (positive: the measurement is late)."""
    dt = float(np.median(np.diff(t)))
    ds, dm = np.gradient(sim, t), np.gradient(meas, t)
    ok = np.isfinite(ds) & np.isfinite(dm)
    ds, dm = np.where(ok, ds, 0.0), np.where(ok, dm, 0.0)
    n = int(max_lag / dt)
    best, arg = -np.inf, 0
    for k in range(-n, n + 1):
        a = ds[max(0, -k):len(ds) - max(0, k)]
        b = dm[max(0, k):len(dm) - max(0, -k)]
        c = float(np.dot(a, b))
        if c > best:
            best, arg = c, k
    return arg * dt


def signature(t, residual, meas, sim, result, commands: dict[str, np.ndarray]) -> dict[str, float]:
    """Correlations and lag of one channel's residual (see module docstring)."""
    out = {}
    names = result.names
    for name in names:
        if name.endswith(".v") and f"{name[:-2]}.p_cap" in result:
            cyl = name[:-2]
            v = np.interp(t, result.t, result[name])
            out[f"sign({cyl}.v)"] = _corr(residual, np.tanh(v / 0.005))
            out[f"{cyl}.v"] = _corr(residual, v)
            out[f"d{cyl}.v/dt"] = _corr(residual, np.gradient(v, t))
            dp = np.interp(t, result.t, result[f"{cyl}.p_cap"] - result[f"{cyl}.p_rod"])
            out[f"{cyl}.p_cap - p_rod"] = _corr(residual, dp)
    out["level"] = _corr(residual, meas)
    for col, u in commands.items():
        out[f"command {col}"] = _corr(residual, u)
    out["lag [s]"] = best_lag(t, sim, meas)
    e = np.where(np.isfinite(residual), residual, 0.0)
    spec = np.abs(np.fft.rfft(e - e.mean())) ** 2
    f = np.fft.rfftfreq(len(e), float(np.median(np.diff(t))))
    out["power above 2 Hz"] = float(spec[f > 2.0].sum() / spec.sum()) if spec.sum() > 0 else 0.0
    return out


#: a dead stop: still within STILL_SHARE of the trace's range for STILL_TIME [s]
#: right after moving by more than 10 x that within the MOVE_TIME [s] before
STILL_SHARE, STILL_TIME, MOVE_TIME = 5e-5, 0.3, 0.5


def dead_stops(t, x) -> int:
    """Number of times the trace ``x(t)`` comes to a dead stop after moving:
    a window of STILL_TIME in which it stays within STILL_SHARE of its
    range, where the MOVE_TIME before it spans more than ten times that."""
    t, x = np.asarray(t, float), np.asarray(x, float)
    ok = np.isfinite(x)
    if ok.sum() < 3 or np.ptp(x[ok]) <= 0:
        return 0
    t, x = t[ok], x[ok]
    tol = STILL_SHARE * float(np.ptp(x))
    dt = float(np.median(np.diff(t)))
    n_still, n_move = max(int(round(STILL_TIME / dt)), 2), max(int(round(MOVE_TIME / dt)), 2)
    count, k = 0, n_move
    while k + n_still <= len(x):
        if np.ptp(x[k:k + n_still]) <= tol and np.ptp(x[k - n_move:k + 1]) > 10 * tol:
            count += 1
            k += n_still
            while k < len(x) and abs(x[k] - x[k - 1]) <= tol:     # ride out the stop
                k += 1
            k += n_move
        else:
            k += 1
    return count


def is_position(channel: str) -> bool:
    """A cylinder length / position or a joint angle channel."""
    return channel.endswith((".length", ".x", ".angle", ".position"))


def strongest(sig: dict[str, float], n: int = 3) -> list[tuple[str, float]]:
    """The n largest correlations (by magnitude), for the report."""
    corr = [(k, v) for k, v in sig.items() if k not in ("lag [s]", "power above 2 Hz")]
    return sorted(corr, key=lambda kv: -abs(kv[1]))[:n]

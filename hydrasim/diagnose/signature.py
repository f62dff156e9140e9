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


def strongest(sig: dict[str, float], n: int = 3) -> list[tuple[str, float]]:
    """The n largest correlations (by magnitude), for the report."""
    corr = [(k, v) for k, v in sig.items() if k not in ("lag [s]", "power above 2 Hz")]
    return sorted(corr, key=lambda kv: -abs(kv[1]))[:n]

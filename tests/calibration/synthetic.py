"""Synthetic 'measurements' for the calibration tests: the servo lift run
with known parameter values, sampled at 200 Hz, with noise."""
from __future__ import annotations

import numpy as np

import hydrasim
from hydrasim.components.sources import Table
from tests.conftest import ROOT

CIRCUIT = ROOT / "tests" / "calibration" / "servo_lift.yaml"


def command(t):
    return (np.where((t > 0.3) & (t < 1.3), 0.6, 0.0) + np.where((t > 2.0) & (t < 2.8), -0.5, 0.0)
            + np.where((t > 3.2) & (t < 3.6), 0.3, 0.0)
            + 0.15 * np.sin(2 * np.pi * 1.3 * t) * (t > 1.5))


def command_b(t):
    """Another manoeuvre (for holdout logs): other steps, a slower sine."""
    return (np.where((t > 0.2) & (t < 0.9), 0.9, 0.0) + np.where((t > 1.2) & (t < 2.1), -0.35, 0.0)
            + 0.25 * np.sin(2 * np.pi * 0.7 * t) * (t > 2.2))


def make_log(path, truth: dict[str, float], noise: float = 0.01, seed: int = 1,
             t_end: float = 4.0, dt: float = 0.005, circuit=CIRCUIT, cmd=command,
             traces=("cyl.x [m]", "cyl.p_cap [Pa]", "cyl.p_rod [Pa]")):
    """Write a log CSV at ``path`` from ``circuit`` with ``truth`` values
    ({'cyl.coulomb_friction': 800, 'drive:cmd.delay': 0.03, 'drive:cmd.gain': 1.2,
    'channel:cyl.p_cap.lag': 0.02, ...}); noise: fraction of each channel's range;
    ``traces``: the logged columns ("TRACE [unit]")."""
    from hydrasim.compare import first_order_lag
    c = hydrasim.load_circuit(circuit)
    delay, gain, lags = 0.0, 1.0, {}
    for key, v in truth.items():
        comp, _, name = key.rpartition(".")
        if comp.startswith("drive:"):
            delay, gain = (v, gain) if name == "delay" else (delay, v)
        elif comp.startswith("channel:"):
            lags[comp[8:]] = v
        elif comp == "fluid":
            setattr(c.fluid, name, v)
        else:
            c.component(comp).values[name] = v
    t = np.arange(0.0, t_end + dt / 2, dt)
    u = cmd(t)
    c.graph.nodes["cmd"]["component"] = Table.from_arrays("cmd", t + delay, gain * u)
    r = hydrasim.simulate(c, t_end=t_end, output_step=dt)
    rng = np.random.default_rng(seed)
    cols = {head: r[head.split(" [")[0]] for head in traces}
    data = [t, u]
    for head, y in cols.items():
        y = np.interp(t, r.t, y)
        name = head.split(" [")[0]
        if name in lags:
            y = first_order_lag(t, y, lags[name])
        data.append(y + noise * np.ptp(y) * rng.standard_normal(len(t)))
    header = "time [s],cmd [1]," + ",".join(cols)
    np.savetxt(path, np.column_stack(data), delimiter=",", header=header, comments="",
               fmt="%.9g")
    return path

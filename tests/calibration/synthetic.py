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


def make_log(path, truth: dict[str, float], noise: float = 0.01, seed: int = 1,
             t_end: float = 4.0, dt: float = 0.005):
    """Write a log CSV at ``path`` from the circuit with ``truth`` values
    ({'cyl.coulomb_friction': 800, ...}); noise: fraction of each channel's range."""
    c = hydrasim.load_circuit(CIRCUIT)
    for key, v in truth.items():
        comp, _, name = key.rpartition(".")
        if comp == "fluid":
            setattr(c.fluid, name, v)
        else:
            c.component(comp).values[name] = v
    t = np.arange(0.0, t_end + dt / 2, dt)
    u = command(t)
    c.graph.nodes["cmd"]["component"] = Table.from_arrays("cmd", t, u)
    r = hydrasim.simulate(c, t_end=t_end, output_step=dt)
    rng = np.random.default_rng(seed)
    cols = {"cyl.x [m]": r["cyl.x"], "cyl.p_cap [Pa]": r["cyl.p_cap"],
            "cyl.p_rod [Pa]": r["cyl.p_rod"]}
    data = [t, u]
    for y in cols.values():
        y = np.interp(t, r.t, y)
        data.append(y + noise * np.ptp(y) * rng.standard_normal(len(t)))
    header = "time [s],cmd [1]," + ",".join(cols)
    np.savetxt(path, np.column_stack(data), delimiter=",", header=header, comments="",
               fmt="%.9g")
    return path

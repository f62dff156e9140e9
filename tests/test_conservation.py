"""Volume conservation over a whole servo run: what left the tank is what is
stored in compression plus the rod volume that entered the cylinder."""
import math

import numpy as np
import pytest

import hydrasim
from tests.conftest import ROOT


def test_pumped_volume_is_returned_or_stored():
    c = hydrasim.load_circuit(ROOT / "circuits" / "servo_position.yaml")
    c.fluid.air_fraction = 0.0
    r = hydrasim.simulate(c, t_end=1.0, output_step=2e-4, rtol=1e-9)
    beta = c.fluid.bulk_modulus
    drawn = r["tank.volume"][0] - r["tank.volume"][-1]
    pumped = np.trapezoid(r["pump.q"], r.t)
    # compression of every capacitive node: sum of  int V_i(t)/beta dp_i
    stored = 0.0
    cyl = c.component("cyl")
    a_a, a_b, a_face = cyl.areas()
    x = r["cyl.x"]
    vols = {
        "node:supply.p": np.full_like(x, 1e-3),
        "cyl.A.p": cyl["dead_volume_A"] + a_a * x + 0.5 * math.pi * 0.012 ** 2 / 4,
        "cyl.B.p": cyl["dead_volume_B"] + a_b * (cyl["stroke"] - x) + 0.5 * math.pi * 0.012 ** 2 / 4,
        "valve.A.p": np.full_like(x, 0.5 * math.pi * 0.012 ** 2 / 4),
        "valve.B.p": np.full_like(x, 0.5 * math.pi * 0.012 ** 2 / 4),
    }
    hose_wall = 1e9
    for name, v in vols.items():
        p = r[name]
        comp = 1 / beta + (1 / hose_wall if name.startswith("valve") else 0.0)
        if name.startswith("cyl"):
            # the hose half at the cylinder has wall compliance, the chamber does not
            half = 0.5 * math.pi * 0.012 ** 2 / 4
            stored += np.trapezoid((v / beta + half / hose_wall) * np.gradient(p, r.t), r.t)
        else:
            stored += np.trapezoid(v * comp * np.gradient(p, r.t), r.t)
    rod_volume = a_face * (x[-1] - x[0])
    assert stored > 1e-7                           # the test is not vacuous
    assert drawn == pytest.approx(stored + rod_volume, rel=1e-6, abs=1e-6 * pumped)
    # the tank's reported net inflow integrates to its volume change
    # (trapezoid rule on the 0.2 ms output grid: a consistency check only)
    assert -np.trapezoid(r["tank.q_in"], r.t) == pytest.approx(drawn, rel=1e-3)
    assert pumped > 10 * drawn                     # most of the flow went round the relief

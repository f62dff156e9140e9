"""The soil component: its compiled FEE agrees with the documented model,
and on a real dig it resists the tip's motion with that force."""
import math

import numpy as np
import pytest

import hydrasim
from hydrasim import compare
from hydrasim.components.soil import fee_resistance
from hydrasim.fielddata import read_log
from hydrasim.soil import FEE
from tests.conftest import ROOT


def test_compiled_least_force_equals_the_reference_model():
    rng = np.random.default_rng(7)
    for _ in range(30):
        phi, delta = math.radians(rng.uniform(20, 40)), math.radians(rng.uniform(0, 25))
        c, gam = rng.uniform(0, 20e3), rng.uniform(1400, 2000)
        d, w, rho = rng.uniform(0.05, 1.2), rng.uniform(0.5, 1.5), math.radians(rng.uniform(30, 90))
        vs = rng.uniform(0, 1.0)
        ref, _ = FEE(phi, delta, c, gam).resistance(d, w, rho, vs)
        got = fee_resistance(d, w, rho, phi, delta, c, gam, vs)
        assert got == pytest.approx(ref, rel=1e-6)


def test_soil_resists_the_dig():
    c = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t_soil.yaml")
    cmp = compare.compare(c, read_log(ROOT / "data" / "excavator-field" / "dig_1m.csv"))
    r = cmp.result
    soil = c.component("soil")
    fx, fz = r["soil.fx"], r["soil.fz"]
    vx, vz = r["att.tip_vx"], r["att.tip_vz"]
    inside = r["soil.depth"] > 0.05
    assert inside.sum() > 100                               # the bucket does dig
    # opposes the motion ...
    assert np.all(fx[inside] * vx[inside] + fz[inside] * vz[inside] <= 0)
    # ... with the FEE force at the depth and rake it reports
    for k in np.flatnonzero(inside)[::40]:
        ref = fee_resistance(r["soil.depth"][k], soil["width"], r["soil.rake"][k], soil["phi"],
                             soil["delta"], soil["cohesion"], soil["density"],
                             min(max(r["soil.swept_volume"][k], 0.0), soil["capacity"]))
        assert r["soil.force"][k] == pytest.approx(ref, rel=1e-9)
        sp = math.sqrt(vx[k] ** 2 + vz[k] ** 2 + 0.02 ** 2)
        assert math.hypot(fx[k], fz[k]) == pytest.approx(ref * math.hypot(vx[k], vz[k]) / sp,
                                                         rel=1e-9)
    # and the swept volume grows while digging, capped by the bucket
    assert 0.05 < r["soil.swept_volume"][-1] <= soil["capacity"] * 1.001
    # the arm's dig pressure now follows the log far better than without soil
    m = {x.channel: x for x in cmp.metrics if x.phase == "all"}
    assert m["arm_cyl.p_cap"].r > 0.8

"""AutoDig: the control law against its stated equations, the exit phase
latches, and a 1 m dig in the excavator circuit fills the bucket without
stalling."""
import math

import numpy as np
import pytest

import hydrasim
from tests.conftest import ROOT, run

A_CAP = math.pi / 4 * 0.135 ** 2
A_ROD = A_CAP - math.pi / 4 * 0.095 ** 2


def _law(z_tip, p_cap, p_rod, dig_z=-1.0, k_z=2.0, boom_down=0.6, f_ref=150e3, f_span=100e3,
         k_f=1.0, arm_speed=1.0, arm_min=0.4, band=0.5, curl=0.2):
    """The docstring's dig-phase equations, corners left out."""
    clip = lambda v, lo, hi: min(max(v, lo), hi)          # noqa: E731
    e = max((A_CAP * p_cap - A_ROD * p_rod - f_ref) / f_span, 0.0)
    h = z_tip - dig_z
    boom = clip(-k_z * h * clip(1 - e, 0, 1) + k_f * e, -boom_down, 1)
    arm = arm_speed * clip(1 - h / band, arm_min, 1) * clip(1 - e, 0.1, 1)
    bucket = clip(curl * (1 + e), -1, 1)
    return boom, arm, bucket, e


def _controller(z_tip, p_cap, p_rod, arm_x="{type: constant, value: 0.3}", t_end=0.05):
    return run(f"""
        simulation: {{t_end: {t_end} s, output_step: 1 ms}}
        components:
          z: {{type: constant, value: {z_tip}}}
          b: {{type: constant, value: -1.5}}
          pc: {{type: constant, value: {p_cap}}}
          pr: {{type: constant, value: {p_rod}}}
          ax: {arm_x}
          ad: {{type: autodig, dig_z: -1.0 m, arm_end: 0.9 m, bucket_end: -150 deg,
                arm_bore: 135 mm, arm_rod: 95 mm}}
        connections:
          - [z.out, ad.tip_z]
          - [b.out, ad.bucket_abs]
          - [pc.out, ad.arm_p_cap]
          - [pr.out, ad.arm_p_rod]
          - [ax.out, ad.arm_x]
    """)


@pytest.mark.parametrize("z_tip, p_cap, p_rod", [
    (0.5, 1e6, 1e6),          # above the ground: boom down at its limit, arm slow
    (-0.8, 5e6, 2e6),         # near the depth, soft soil: depth seeking only
    (-1.0, 14e6, 3e6),        # at depth, hard soil (F = 178 kN): boom lifts, arm slows
    (-1.2, 25e6, 1e6),        # too deep and very hard: full lift, arm at its floor
])
def test_dig_phase_follows_the_stated_law(z_tip, p_cap, p_rod):
    r = _controller(z_tip, p_cap, p_rod)
    boom, arm, bucket, e = _law(z_tip, p_cap, p_rod)
    got = [r["ad.boom"][-1], r["ad.arm"][-1], r["ad.bucket"][-1], r["ad.excess"][-1]]
    # the rounded corners (half-width 0.02) move a value by at most 0.005
    assert got == pytest.approx([boom, arm, bucket, e], abs=6e-3)
    assert r["ad.arm_force"][-1] == pytest.approx(A_CAP * p_cap - A_ROD * p_rod, rel=1e-12)


def test_exit_phase_latches_after_arm_end():
    # the arm passes arm_end (0.9 m) at 0.33 s and comes back below it: the
    # controller stays in the exit phase (boom up, arm stopped, bucket curling)
    r = _controller(-1.0, 5e6, 2e6, t_end=2.0,
                    arm_x="{type: table, time: [0, 0.5, 1.0, 2.0], value: [0.8, 0.95, 0.8, 0.8]}")
    ph = r["ad.phase"]
    assert ph[r.t < 0.3].max() < 1e-6                 # no creep before the trigger
    assert np.all(ph[r.t > 1.5] > 0.999)
    assert r["ad.boom"][-1] == pytest.approx(1.0, abs=1e-3)
    assert abs(r["ad.arm"][-1]) < 1e-3
    # bucket_abs -1.5 rad is 1.12 rad short of -150 deg: full curl
    assert r["ad.bucket"][-1] == pytest.approx(1.0, abs=1e-3)


def test_one_metre_dig_fills_the_bucket_without_stalling():
    c = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t_autodig.yaml")
    r = hydrasim.simulate(c, t_end=8.0)
    depth, phase = r["soil.depth"], r["autodig.phase"]
    speed = np.hypot(r["att.tip_vx"], r["att.tip_vz"])
    digging = (depth > 0.05) & (phase < 0.5)
    dt = r.t[1] - r.t[0]
    assert digging.sum() * dt > 2.0                           # a real dig, not a skim
    assert (digging & (speed < 0.02)).sum() * dt < 0.05       # never stuck in the soil
    capacity = c.component("soil")["capacity"]
    assert r["soil.swept_volume"][-1] > 0.95 * capacity
    assert 0.9 < depth.max() < 1.4                            # near the 1 m target
    out = np.flatnonzero((phase > 0.9) & (depth <= 1e-3))
    assert out.size and r.t[out[0]] < 6.0                     # out of the ground
    # while digging no cylinder reaches its port relief (36 MPa)
    for cyl in ("boom_cyl", "arm_cyl", "bucket_cyl"):
        for side in ("p_cap", "p_rod"):
            assert r[f"{cyl}.{side}"][digging].max() < 36e6

"""AutoDig: the control law against its stated equations, the exit phase
latches, and a 1 m dig in the excavator circuit fills the bucket without
stalling."""
import math

import numpy as np
import pytest

import hydrasim
from hydrasim.planning import DigAction, apply
from tests.conftest import ROOT, run

A_CAP = math.pi / 4 * 0.135 ** 2
A_ROD = A_CAP - math.pi / 4 * 0.095 ** 2


def _law(z_tip, p_cap, p_rod, dig_z=-1.0, k_z=2.0, boom_down=0.5, f_ref=150e3, f_span=100e3,
         k_f=1.0, arm_speed=1.0, arm_min=1.0, band=0.5, curl=0.2, arm_yield=0.0):
    """The docstring's dig-phase equations, corners left out."""
    clip = lambda v, lo, hi: min(max(v, lo), hi)          # noqa: E731
    e = max((A_CAP * p_cap - A_ROD * p_rod - f_ref) / f_span, 0.0)
    h = z_tip - dig_z
    boom = clip(-k_z * h * clip(1 - e, 0, 1) + k_f * e, -boom_down, 1)
    arm = arm_speed * clip(1 - h / band, arm_min, 1) * (1 - arm_yield * clip(e, 0, 1))
    bucket = clip(curl * (1 + e), -1, 1)
    return boom, arm, bucket, e


def _controller(z_tip, p_cap, p_rod, arm_x="{type: constant, value: 0.3}", t_end=0.05, **extra):
    settings = "".join(f", {k}: {v}" for k, v in extra.items())
    return run(f"""
        simulation: {{t_end: {t_end} s, output_step: 1 ms}}
        components:
          z: {{type: constant, value: {z_tip}}}
          b: {{type: constant, value: -1.5}}
          pc: {{type: constant, value: {p_cap}}}
          pr: {{type: constant, value: {p_rod}}}
          ax: {arm_x}
          d: {{type: constant, value: 0.5}}
          ad: {{type: autodig, dig_z: -1.0 m, arm_end: 0.9 m, bucket_end: -150 deg,
                arm_bore: 135 mm, arm_rod: 95 mm{settings}}}
        connections:
          - [z.out, ad.tip_z]
          - [b.out, ad.bucket_abs]
          - [pc.out, ad.arm_p_cap]
          - [pr.out, ad.arm_p_rod]
          - [ax.out, ad.arm_x]
          - [d.out, ad.depth]
    """)


@pytest.mark.parametrize("z_tip, p_cap, p_rod", [
    (0.5, 1e6, 1e6),          # above the ground: boom down at its limit
    (-0.8, 5e6, 2e6),         # near the depth, soft soil: depth seeking only
    (-1.0, 14e6, 3e6),        # at depth, hard soil (F = 178 kN): boom lifts
    (-1.2, 25e6, 1e6),        # too deep and very hard: full lift
])
@pytest.mark.parametrize("arm", [{}, {"arm_min": 0.4, "arm_yield": 0.9}],
                         ids=["arm_full", "arm_slowed"])
def test_dig_phase_follows_the_stated_law(z_tip, p_cap, p_rod, arm):
    # a 1 ms force filter settles within the 50 ms run (its own test below)
    r = _controller(z_tip, p_cap, p_rod, force_filter="1 ms", **arm)
    boom, arm, bucket, e = _law(z_tip, p_cap, p_rod, **arm)
    got = [r["ad.boom"][-1], r["ad.arm"][-1], r["ad.bucket"][-1], r["ad.excess"][-1]]
    # the rounded corners (half-width 0.02) move a value by at most 0.005
    assert got == pytest.approx([boom, arm, bucket, e], abs=6e-3)
    assert r["ad.arm_force"][-1] == pytest.approx(A_CAP * p_cap - A_ROD * p_rod, rel=1e-12)


def test_force_filter_is_first_order():
    # a constant force from t = 0 with the filter at 0: F_f = F (1 - exp(-t/tau))
    r = _controller(-1.0, 14e6, 3e6, t_end=0.6, force_filter="0.15 s")
    force = A_CAP * 14e6 - A_ROD * 3e6
    expected = force * (1.0 - np.exp(-r.t / 0.15))
    assert np.max(np.abs(r["ad.arm_force_filtered"] - expected)) < 2e-3 * force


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


def _dig(dig_z, t_end=8.0, pose_deg=None, inclusion=None, start=None, **settings):
    """The AutoDig circuit run for one dig: target depth, start pose (boom,
    arm, bucket angles, or ``start``: tip x [m] and bucket angle [deg] 0.3 m
    above the ground), a hard inclusion (factor, x range, z range) and
    controller settings."""
    c = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t_autodig.yaml")
    if start is not None:
        c = apply(c, DigAction(start[0], math.radians(start[1]), -dig_z, 150e3))
    ad = c.component("autodig")
    ad.values["dig_z"] = dig_z
    ad.values.update(settings)
    if pose_deg is not None:
        att = c.component("att")
        for key, deg in zip(("boom_angle_init", "arm_angle_init", "bucket_angle_init"), pose_deg):
            att.values[key] = math.radians(deg)
    if inclusion is not None:
        soil = c.component("soil")
        soil.values["inclusion_factor"] = inclusion[0]
        soil.values["inclusion_x"] = np.array(inclusion[1])
        soil.values["inclusion_z"] = np.array(inclusion[2])
    return c, hydrasim.simulate(c, t_end=t_end)


def _dig_summary(r):
    depth, phase = r["soil.depth"], r["autodig.phase"]
    speed = np.hypot(r["att.tip_vx"], r["att.tip_vz"])
    digging = (depth > 0.05) & (phase < 0.5)
    dt = r.t[1] - r.t[0]
    out = np.flatnonzero((phase > 0.9) & (depth <= 1e-3))
    return dict(digging=digging, dig_time=digging.sum() * dt,
                stuck=(digging & (speed < 0.02)).sum() * dt,
                out=r.t[out[0]] if out.size else math.inf)


# (target tip height [m], start, settings): the surface dig starts further out
# than the circuit's pose, with the bucket steeper (tip at 9.3 m, bucket -66 deg,
# 0.3 m above the ground: a start the planner found), the 2 m dig from the
# pose of the dig_2m field log
DIGS = {
    "surface": (-0.55, {"start": (9.3, -66.0)}, {"arm_end": 1.1}),
    "1 m": (-1.0, {}, {}),
    "2 m": (-2.0, {"pose_deg": (15.0, -55.0, -40.0)}, {}),
}


@pytest.mark.parametrize("name", list(DIGS))
def test_dig_fills_the_bucket_without_stalling(name):
    dig_z, start, settings = DIGS[name]
    c, r = _dig(dig_z, **start, **settings)
    s = _dig_summary(r)
    assert s["dig_time"] > 1.5                                # a real dig, not a skim
    assert s["stuck"] < 0.05                                  # never stuck in the soil
    capacity = c.component("soil")["capacity"]
    assert r["soil.swept_volume"][-1] > 0.9 * capacity          # a full bucket
    assert r["soil.depth"].max() > 0.6 * -dig_z               # it went down to dig
    assert s["out"] < 6.0                                     # out of the ground
    # while digging no cylinder reaches its port relief (36 MPa)
    for cyl in ("boom_cyl", "arm_cyl", "bucket_cyl"):
        for side in ("p_cap", "p_rod"):
            assert r[f"{cyl}.{side}"][s["digging"]].max() < 36e6


# soil twenty times stronger from 0.4 m down to 1.5 m, across 6.4-7.2 m: in the
# path of the 1 m dig's drag
HARD_PATCH = (20.0, [6.4, 7.2], [-1.5, -0.4])


def test_bucket_rides_over_a_hard_inclusion():
    _, r = _dig(-1.0, inclusion=HARD_PATCH)
    s = _dig_summary(r)
    assert s["stuck"] < 0.05 and s["out"] < 5.0
    x, z = r["att.tip_x"], r["att.tip_z"]
    over = (x > 6.4) & (x < 7.2)
    assert over.sum() * (r.t[1] - r.t[0]) < 1.5               # crosses it, does not stay
    assert z[over].max() > -0.9                               # rising over it
    # the same dig without force following (k_F = 0) holds the depth and
    # stays against the patch: still in it at the end
    _, r0 = _dig(-1.0, inclusion=HARD_PATCH, force_gain=0.0)
    x0 = r0["att.tip_x"]
    assert _dig_summary(r0)["out"] == math.inf and 6.4 < x0[-1] < 7.2
    # riding up keeps the soil force well below what stops the fixed-depth dig
    assert r["soil.force"].max() < 0.85 * r0["soil.force"].max()

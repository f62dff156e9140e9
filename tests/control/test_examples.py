"""The control-tuning example scripts of examples/ run and show what they
say (issue 7)."""
import numpy as np
import pytest

from tests.conftest import example, shared


def test_servo_position_tuning_meets_its_specs_in_nonlinear_simulation(tmp_path, capsys):
    out = example("tune_servo_position").main(["-o", str(tmp_path)])
    gm, pm, overshoot, settling = 10.0, 60.0, 5.0, 0.25           # the script's default specs
    after = out["after"]
    for key in ("moving", "rest"):                                # linear, both plants
        assert after[key].stable
        assert after[key].margins.gain_margin_db >= gm - 0.05
        assert after[key].margins.phase_margin_deg >= pm - 0.05
    small, big = after["small"].step, after["big"].step           # nonlinear circuit
    assert small.overshoot_pct <= overshoot and big.overshoot_pct <= overshoot
    assert small.settling_time <= settling
    assert abs(small.final_error) < 0.01 and abs(big.final_error) < 1e-3
    assert out["verdict"] == {"before": False, "after": True}
    # the declared gain misses the gain margin only where the piston moves
    before = out["before"]
    assert before["moving"].margins.gain_margin_db < gm <= before["rest"].margins.gain_margin_db
    for png in ("bode.png", "steps.png"):
        assert (tmp_path / png).stat().st_size > 20_000
    assert "| after |" in capsys.readouterr().out


def test_arm_loop_schedule_across_the_stroke(tmp_path):
    gm = 10.0
    out = example("arm_loop_across_stroke").main(["-o", str(tmp_path), "--points", "3",
                                                  "--gm", str(gm)])
    rows = out["rows"]
    assert len(rows) == 3 and rows[0]["x"] < rows[1]["x"] < rows[2]["x"]
    for r in rows:
        # the arm's oil column on the linkage inertia: a few hertz on a 20 t machine
        assert 1.0 < r["f"] < 10.0 and 0.0 < r["zeta"] < 0.35
        # the scheduled gain leaves the stated margin on its own plant; the fixed
        # (smallest) gain leaves at least that everywhere
        assert r["scheduled"].stable and r["fixed"].stable
        assert r["scheduled"].margins.gain_margin_db == pytest.approx(gm, abs=0.05)
        assert r["fixed"].margins.gain_margin_db >= gm - 0.05
    assert out["fixed"] == min(r["kp"] for r in rows)
    assert (tmp_path / "arm_loop.png").stat().st_size > 20_000


def test_mts_loop_identified_from_one_chirp_and_tuned(tmp_path):
    data = shared("data/mts-actuator/chirp_0A.csv").parent
    out = example("tune_mts_loop").main(["-o", str(tmp_path), "--data", str(data), "--fast"])
    f, H, coh = out["measured"]["0A"]
    assert coh[(f >= 0.5) & (f <= 20)].min() > 0.99                # a clean measurement
    # identified on the 0 A chirp, checked on the held-out 1 A chirp
    cal = out["calibration"]
    before, after = cal.holdout_before[0], cal.holdout_after[0]
    assert after.r > 0.995 and after.nrmse < 0.5 * before.nrmse
    # the identified model's response at 10 Hz against the measured one (1 A)
    pick = lambda f, H: H[abs(f - 10.0).argmin()]                    # noqa: E731
    meas = pick(*out["measured"]["1A"][:2])
    model = pick(out["chirps"]["rig"]["f"], out["chirps"]["rig"]["H"])
    assert abs(model) == pytest.approx(abs(meas), rel=0.1)
    lag = lambda h: -np.angle(h) / (2 * np.pi * 10.0)                # noqa: E731
    assert lag(model) == pytest.approx(lag(meas), abs=2e-3)
    # the tuned P gain meets the specs on both linear plants
    for plant in ("moving", "rest"):
        rep = out["reports"]["tuned"][plant]
        assert rep.stable and rep.margins.gain_margin_db >= 10.0 - 0.05
        assert rep.margins.phase_margin_deg >= 60.0 - 0.05
    # and in the nonlinear circuit it follows the command more closely than the rig
    assert out["steps"]["tuned"].step.overshoot_pct < 5.0
    assert out["steps"]["tuned"].step.rise_time < out["steps"]["rig"].step.rise_time
    rig, tuned = out["chirps"]["rig"], out["chirps"]["tuned"]
    assert tuned["tracking_rms"] < rig["tracking_rms"]
    assert lag(pick(tuned["f"], tuned["H"])) < lag(pick(rig["f"], rig["H"]))
    for png in ("bode.png", "chirp.png"):
        assert (tmp_path / png).stat().st_size > 20_000

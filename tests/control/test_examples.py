"""The control-tuning example scripts of examples/ run and show what they
say (issue 7)."""
import importlib.util


from tests.conftest import ROOT


def example(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "examples" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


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

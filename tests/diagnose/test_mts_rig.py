"""The MTS rig's real chirps (issue 6): the effects ``diagnose`` adds to the
servo-loop circuit (examples/diagnose_mts.py: a slower spool, a smaller
effect of the measured damper force and the valve's null bias; 96 s, so
not run here) are fitted with the loop gain on the 0 A windows, and on the
whole held-out 1 A chirp the circuit must do better than the issue's fitted
second-order transfer function (NRMSE 1.7 %, R 0.9992) and than the
calibrated baseline."""
import dataclasses

import hydrasim
from hydrasim.calibration import calibrate, fit_params
from hydrasim.calibration.fit import ReplaySet
from hydrasim.fielddata import read_log
from tests.conftest import ROOT, example, shared

TF_NRMSE, TF_R = 0.017, 0.9992          # the second-order transfer function, 1 A chirp


def _windows(log):
    window = example("diagnose_mts").window
    return [window(log, s, 3.0, 0.3) for s in (6.0, 26.0, 46.0)]


def test_the_diagnosed_effects_beat_the_transfer_function_on_the_held_out_chirp():
    data = shared("data/mts-actuator/chirp_0A.csv").parent
    circuit = hydrasim.load_circuit(ROOT / "circuits" / "mts_actuator.yaml")
    fit = _windows(read_log(data / "chirp_0A.csv"))
    whole = read_log(data / "chirp_1A.csv")
    scores = {}
    spec = {"pid.kp": (20.0, 2000.0)}
    values = {}
    for label, more in (("baseline", {}),
                        ("spool and force", {"valve.natural_frequency": (2.0, 100.0),
                                             "drive:force.gain": (0.01, 100.0)}),
                        ("diagnosed", {"valve.null_bias": (-0.2, 0.2)})):
        # each stage from the last one's values, in the order the loop adds them
        # (fitted together from the nominal values, the force scale, which the
        # 0 A windows hardly see, ends in another basin: 1.5-2)
        spec.update(more)
        params = [dataclasses.replace(p, nominal=values.get(k, p.nominal))
                  for k, p in zip(spec, fit_params(circuit, spec))]
        cal = calibrate(circuit, fit, params, rtol=1e-6, workers=2)
        rs = ReplaySet(circuit, [whole], [p.refs for p in params], ["x_meas"], None, 1e-6)
        values = dict(zip(spec, cal.values))
        scores[label] = (rs.metrics(cal.values)[0], values)
    assert scores["spool and force"][0].nrmse < TF_NRMSE
    base, (diag, values) = scores["baseline"][0], scores["diagnosed"]
    assert diag.nrmse < TF_NRMSE and diag.r > TF_R, (diag.nrmse, diag.r, values)
    assert diag.nrmse < 0.8 * base.nrmse and diag.r > base.r
    # the valve is slower than the declared 100 Hz, and the damper force acts far
    # less than on the guessed 10 cm^2 piston (see docs/diagnose.md)
    assert 40.0 < values["valve.natural_frequency"] < 80.0
    assert values["drive:force.gain"] < 0.3
    # the rig holds its reading off the command (y - x_cmd: -0.03 .. -0.09 mm in both
    # chirps): a null bias well inside a servo valve's usual +-3 %; without it the
    # same effects reach 1.68 %
    assert -0.03 < values["valve.null_bias"] < 0.0
    assert diag.nrmse < 0.7 * TF_NRMSE, diag.nrmse

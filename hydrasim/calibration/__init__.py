"""Calibration: fit declared circuit parameters to field logs
(:func:`calibrate`), and write the calibrated circuit file
(:func:`hydrasim.calibration.yaml_edit.write_calibrated`)."""
from hydrasim.calibration.fit import Calibration, FitParam, calibrate, fit_params
from hydrasim.calibration.replay import ParamRef, Replay, parse_bounds

__all__ = ["Calibration", "FitParam", "calibrate", "fit_params", "ParamRef", "Replay",
           "parse_bounds"]

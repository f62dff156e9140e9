"""Control engineering on circuits: linearisation to python-control, loops
opened at an operating point, PID tuning and its nonlinear verification."""
from hydrasim.control.linearise import OperatingPoint, linearise, linearise_model
from hydrasim.control.loop import Loop, open_loop
from hydrasim.control.tuning import (LoopReport, Margins, PIDGains, StepMetrics, Tuning, analyse,
                                     gain_margin_rule, step_metrics, tune, ultimate_gain, verify,
                                     ziegler_nichols)

__all__ = ["OperatingPoint", "linearise", "linearise_model", "Loop", "open_loop", "LoopReport",
           "Margins", "PIDGains", "StepMetrics", "Tuning", "analyse", "gain_margin_rule",
           "step_metrics", "tune", "ultimate_gain", "verify", "ziegler_nichols"]

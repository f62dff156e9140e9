"""Dig planning (issue 7): candidate digs as action parameters, each
simulated with the forward model until the bucket leaves the ground,
scored by a utility of volume, time and energy under constraints, and
evaluated in batches on local processes or a Dask cluster."""
from hydrasim.planning.action import (DigAction, DigSite, Unreachable, apply,  # noqa: F401
                                      declared_action, start_pose)
from hydrasim.planning.batch import DigEvaluator  # noqa: F401
from hydrasim.planning.outcome import DigOutcome, Utility, evaluate_dig, measure  # noqa: F401
from hydrasim.planning.planner import ActionSpace, Plan, plan, tip_paths  # noqa: F401

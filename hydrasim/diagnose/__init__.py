"""Diagnose: find the physical effects a model lacks from its residual
against measurements, fit them, and keep those that improve held-out logs
(:func:`diagnose`; the effect library in :mod:`hydrasim.diagnose.effects`)."""
from hydrasim.diagnose.effects import Candidate, candidates
from hydrasim.diagnose.loop import Diagnosis, diagnose

__all__ = ["Candidate", "candidates", "Diagnosis", "diagnose"]

"""Wrenches a soil law generated, with measurement noise (for the
estimators' recovery tests)."""
import copy

import numpy as np


def noisy(g, W, seed):
    """``g`` with the tip wrench ``W`` (n, 3) plus noise of 5 % of the force
    magnitude on each force component and 5 % on the moment."""
    rng = np.random.default_rng(seed)
    F = np.hypot(W[:, 0], W[:, 1])
    s = copy.copy(g)
    s.fx = W[:, 0] + 0.05 * F * rng.standard_normal(len(F))
    s.fz = W[:, 1] + 0.05 * F * rng.standard_normal(len(F))
    s.moment = W[:, 2] * (1 + 0.05 * rng.standard_normal(len(F)))
    return s

"""The Fundamental Earthmoving Equation (Reece; McKyes' wedge form; as adapted
for excavators by Luengo, Singh and Cannon, 1998)::

    F = d^2 w gamma g N_w + c w d N_c + V_s gamma g N_q

for a blade of width ``w`` at depth ``d`` below the surface with rake angle
``rho`` (blade face from the horizontal, 90 deg = vertical), soil-tool friction
``delta``, soil internal friction ``phi``, cohesion ``c``, unit mass ``gamma``
and the soil heaped ahead of the blade ``V_s`` acting as a surcharge. The
failure plane leaves the blade tip at ``beta`` from the horizontal; the soil
fails on the plane that needs the least force, so ``beta`` minimises F over
the wedges that can be in equilibrium (``beta + phi + rho + delta < 180 deg``).
Factors for level ground (wedge equilibrium, McKyes 1985)::

    D   = cos(rho + delta) + sin(rho + delta) cot(beta + phi)
    N_w = (cot rho + cot beta) / (2 D)
    N_c = (1 + cot beta cot(beta + phi)) / D
    N_q = (cot rho + cot beta) / (D d w)          (per unit surcharge volume)

F acts on the blade at ``delta`` from its normal. Sloping terrain (``alpha``)
is not in these factors yet.

Check (tests/soil/test_fee.py): a vertical, frictionless blade in level ground
gives Rankine's passive state: ``beta = 45 deg - phi/2`` and
``F = 1/2 gamma g d^2 w K_p + 2 c d w sqrt(K_p)`` with
``K_p = tan^2(45 deg + phi/2)``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from scipy.optimize import minimize_scalar

G = 9.81


def n_factors(rho: float, delta: float, phi: float, beta: float, depth: float = 1.0,
              width: float = 1.0) -> tuple[float, float, float]:
    """(N_w, N_c, N_q) for level ground; angles in rad (see module docstring)."""
    cot = lambda a: math.cos(a) / math.sin(a)       # noqa: E731
    D = math.cos(rho + delta) + math.sin(rho + delta) * cot(beta + phi)
    n_w = (cot(rho) + cot(beta)) / (2.0 * D)
    n_c = (1.0 + cot(beta) * cot(beta + phi)) / D
    n_q = (cot(rho) + cot(beta)) / (D * depth * width)
    return n_w, n_c, n_q


@dataclass
class FEE:
    """Soil parameters: ``phi``, ``delta`` [rad], ``cohesion`` [Pa],
    ``gamma`` [kg/m^3] (unit mass)."""
    phi: float
    delta: float
    cohesion: float
    gamma: float

    def force(self, depth: float, width: float, rho: float, beta: float,
              swept_volume: float = 0.0) -> float:
        """Blade force [N] on the failure plane at ``beta``."""
        if depth <= 0.0:
            return 0.0
        n_w, n_c, n_q = n_factors(rho, self.delta, self.phi, beta, depth, width)
        return (depth ** 2 * width * self.gamma * G * n_w + self.cohesion * width * depth * n_c
                + swept_volume * self.gamma * G * n_q * depth * width)

    def failure_angle(self, depth: float, width: float, rho: float,
                      swept_volume: float = 0.0) -> float:
        """``beta`` [rad] minimising the force (bounded search)."""
        # D = sin(beta + phi + rho + delta) / sin(beta + phi) must stay positive:
        # beyond beta = pi - phi - rho - delta the wedge cannot be in equilibrium
        lo = 1e-3
        hi = min(math.pi - self.phi - rho - self.delta, math.radians(89.0)) - 1e-6
        if hi <= lo:
            raise ValueError("no failure wedge: rake + soil-tool + soil friction angles "
                             "exceed 180 deg")
        res = minimize_scalar(lambda b: self.force(depth, width, rho, b, swept_volume),
                              bounds=(lo, hi), method="bounded",
                              options={"xatol": 1e-10, "maxiter": 500})
        return float(res.x)

    def resistance(self, depth, width, rho, swept_volume=0.0) -> tuple[float, float]:
        """(F [N], beta [rad]) at the failure plane the soil chooses."""
        b = self.failure_angle(depth, width, rho, swept_volume)
        return self.force(depth, width, rho, b, swept_volume), b


def passive_force(gamma: float, cohesion: float, phi: float, depth: float, width: float) -> float:
    """Rankine passive force on a smooth vertical wall [N] (independent check)."""
    kp = math.tan(math.pi / 4 + phi / 2) ** 2
    return (0.5 * gamma * G * depth ** 2 * kp + 2 * cohesion * depth * math.sqrt(kp)) * width

"""The Fundamental Earthmoving Equation (Reece; McKyes' wedge form; as adapted
for excavators by Luengo, Singh and Cannon, 1998)::

    F = d^2 w gamma g N_w + c w d N_c + V_s gamma g N_q + c_a w d N_a

for a blade of width ``w`` whose tip is at depth ``d`` below the surface,
rake angle ``rho`` (blade from the horizontal behind it, 90 deg = vertical),
soil-tool friction ``delta``, soil internal friction ``phi``, cohesion ``c``,
soil-tool adhesion ``c_a``, unit mass ``gamma``, the surface at slope
``alpha`` (rising ahead of the blade) and the soil heaped in front of and in
the bucket, ``V_s``, acting as a surcharge on the wedge. The failure plane
leaves the tip at ``beta`` from the horizontal; the soil fails on the plane
that needs the least force, so ``beta`` minimises F over the wedges that can
be in equilibrium and reach the surface (``alpha < beta < 180 deg - phi -
rho - delta``).

Wedge (tip at the origin, x ahead): the blade meets the surface after
``s = d cos(alpha) / sin(rho + alpha)``, the failure plane after
``r = d cos(alpha) / sin(beta - alpha)``; wedge area ``s r sin(rho+beta)/2``,
top length (horizontal) ``s cos rho + r cos beta``. Forces on the wedge:
weight ``W``, surcharge ``Q = V_s gamma g (s cos rho + r cos beta) / d`` (the
swept soil spread over the wedge top as a pressure ``V_s gamma g / (w d)``,
Luengo's convention; on level ground ``Q/D = V_s gamma g N_q`` below),
cohesion ``c w r`` along the failure plane, adhesion ``c_a w s`` along the
blade, the soil reaction at ``phi`` from the failure plane's normal and the
blade force at ``delta`` from the blade's normal. Eliminating the soil
reaction::

    F = [(W + Q) sin(beta + phi) + c w r cos(phi) - c_a w s cos(rho + beta + phi)]
        / sin(rho + delta + beta + phi)

which on level ground is McKyes' form with
``D = cos(rho + delta) + sin(rho + delta) cot(beta + phi)``::

    N_w = (cot rho + cot beta) / (2 D)
    N_c = (1 + cot beta cot(beta + phi)) / D
    N_q = (cot rho + cot beta) / D
    N_a = (1 - cot rho cot(beta + phi)) / D

Checks (tests/soil/test_fee.py): a vertical, frictionless blade in level
ground gives Rankine's passive state (``beta = 45 deg - phi/2``,
``F = 1/2 gamma g d^2 w K_p + 2 c d w sqrt(K_p)``); with wall friction and a
sloping surface the least force is Coulomb's passive thrust; the closed form
equals a direct solution of the wedge's force balance.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

G = 9.81


def n_factors(rho: float, delta: float, phi: float, beta: float, alpha: float = 0.0
              ) -> tuple[float, float, float, float]:
    """(N_w, N_c, N_q, N_a), dimensionless, angles in rad (see the module
    docstring): ``F = d^2 w gamma g N_w + c w d N_c + V_s gamma g N_q +
    c_a w d N_a``."""
    den = math.sin(rho + delta + beta + phi)
    s = math.cos(alpha) / math.sin(rho + alpha)          # blade and failure-plane
    r = math.cos(alpha) / math.sin(beta - alpha)         # lengths per unit depth
    n_w = 0.5 * s * r * math.sin(rho + beta) * math.sin(beta + phi) / den
    n_c = r * math.cos(phi) / den
    n_q = (s * math.cos(rho) + r * math.cos(beta)) * math.sin(beta + phi) / den
    n_a = -s * math.cos(rho + beta + phi) / den
    return n_w, n_c, n_q, n_a


@dataclass
class FEE:
    """Soil parameters: ``phi``, ``delta`` [rad], ``cohesion`` [Pa],
    ``gamma`` [kg/m^3] (unit mass), ``adhesion`` [Pa]."""
    phi: float
    delta: float
    cohesion: float
    gamma: float
    adhesion: float = 0.0

    def force(self, depth: float, width: float, rho: float, beta: float,
              swept_volume: float = 0.0, alpha: float = 0.0) -> float:
        """Blade force [N] on the failure plane at ``beta``."""
        if depth <= 0.0:
            return 0.0
        n_w, n_c, n_q, n_a = n_factors(rho, self.delta, self.phi, beta, alpha)
        return (depth ** 2 * width * self.gamma * G * n_w + self.cohesion * width * depth * n_c
                + swept_volume * self.gamma * G * n_q + self.adhesion * width * depth * n_a)

    def failure_angle(self, depth: float, width: float, rho: float,
                      swept_volume: float = 0.0, alpha: float = 0.0) -> float:
        """``beta`` [rad] minimising the force (bounded search)."""
        # the plane must reach the surface (beta > alpha), and the wedge stays in
        # equilibrium only while beta + phi + rho + delta < 180 deg
        lo = max(alpha, 0.0) + 1e-3
        hi = min(math.pi - self.phi - rho - self.delta, math.radians(89.0)) - 1e-6
        if hi <= lo:
            raise ValueError("no failure wedge: rake + soil-tool + soil friction angles "
                             "exceed 180 deg, or the surface is steeper than the wedge")
        res = minimize_scalar(lambda b: self.force(depth, width, rho, b, swept_volume, alpha),
                              bounds=(lo, hi), method="bounded",
                              options={"xatol": 1e-10, "maxiter": 500})
        return float(res.x)

    def resistance(self, depth, width, rho, swept_volume=0.0, alpha=0.0) -> tuple[float, float]:
        """(F [N], beta [rad]) at the failure plane the soil chooses."""
        b = self.failure_angle(depth, width, rho, swept_volume, alpha)
        return self.force(depth, width, rho, b, swept_volume, alpha), b


def wedge_balance(soil: FEE, depth, width, rho, beta, swept_volume=0.0, alpha=0.0) -> float:
    """Blade force [N] by solving the wedge's two force-balance equations for
    the blade force and the soil reaction directly (an independent route to
    :meth:`FEE.force`; x ahead of the blade, z up)."""
    d, w = depth, width
    s = d * math.cos(alpha) / math.sin(rho + alpha)
    r = d * math.cos(alpha) / math.sin(beta - alpha)
    blade = np.array([-math.cos(rho), math.sin(rho)])          # tip -> surface along the blade
    plane = np.array([math.cos(beta), math.sin(beta)])         # tip -> surface along the plane
    area = 0.5 * abs(blade[0] * plane[1] - blade[1] * plane[0]) * s * r
    weight = soil.gamma * G * w * area
    top = s * math.cos(rho) + r * math.cos(beta)
    load = np.array([0.0, -(weight + swept_volume * soil.gamma * G * top / d)])
    # the wedge slides up the plane and up along the blade: cohesion and
    # adhesion oppose that; the reactions lean by phi and delta against it
    cohesion = -soil.cohesion * w * r * plane
    adhesion = -soil.adhesion * w * s * blade
    n_blade = np.array([math.sin(rho), math.cos(rho)])         # blade normal into the soil
    n_plane = np.array([-math.sin(beta), math.cos(beta)])      # plane normal into the wedge
    on_soil_by_blade = math.cos(soil.delta) * n_blade - math.sin(soil.delta) * blade
    on_soil_by_ground = math.cos(soil.phi) * n_plane - math.sin(soil.phi) * plane
    A = np.column_stack([on_soil_by_blade, on_soil_by_ground])
    P, _ = np.linalg.solve(A, -(load + cohesion + adhesion))
    return float(P)


def passive_force(gamma: float, cohesion: float, phi: float, depth: float, width: float) -> float:
    """Rankine passive force on a smooth vertical wall [N] (independent check)."""
    kp = math.tan(math.pi / 4 + phi / 2) ** 2
    return (0.5 * gamma * G * depth ** 2 * kp + 2 * cohesion * depth * math.sqrt(kp)) * width


def coulomb_passive_force(gamma: float, phi: float, delta: float, alpha: float, depth: float,
                          width: float) -> float:
    """Coulomb's passive thrust on a vertical wall of height ``depth`` with
    wall friction ``delta`` and the backfill rising at ``alpha`` [N]
    (cohesionless; independent check)::

        K_p = cos^2 phi / (cos delta (1 - sqrt(sin(phi + delta) sin(phi + alpha)
                                                / (cos delta cos alpha)))^2)
    """
    root = math.sqrt(math.sin(phi + delta) * math.sin(phi + alpha)
                     / (math.cos(delta) * math.cos(alpha)))
    kp = math.cos(phi) ** 2 / (math.cos(delta) * (1.0 - root) ** 2)
    return 0.5 * gamma * G * depth ** 2 * kp * width

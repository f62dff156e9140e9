"""The hydraulic fluid: density, bulk modulus (constant or with entrained
air), viscosity, and the cavitation (void) pressure.

Effective compliance of a volume ``V`` of oil at absolute pressure ``p``
(per unit volume, [1/Pa]), with an air volume fraction ``a0`` at
``p_atm`` and polytropic index ``n``::

    x(p)        = a0/(1 - a0) * (p_atm / p)^(1/n)        air per oil volume
    1/beta_eff  = 1/(1+x) * 1/beta_oil + x/(1+x) * 1/(n p)

With ``a0 = 0`` this is the constant ``1/beta_oil``. Hose wall compliance is
added per element in series: ``C = V/beta_eff + V/beta_wall``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from hydrasim.numerics import smooth_pos

# index of the fields in the packed fluid vector
F_RHO, F_BETA, F_AIR, F_POLY, F_PATM, F_PCAV, F_PCAVW, F_NU = range(8)


@dataclass
class Fluid:
    """Oil properties. Pressures are absolute [Pa].

    Parameters
    ----------
    density : float, kg/m^3 (default 860)
    bulk_modulus : float, Pa (default 1.5e9): pure-oil bulk modulus
    air_fraction : float, 1 (default 0): entrained air volume fraction at p_atm
    polytropic_index : float, 1 (default 1.4)
    p_atm : float, Pa (default 101325)
    cavitation_pressure : float, Pa absolute (default 0): below it a node
        forms a void instead of reaching lower pressure; the void is tracked
        (the node's pressure state keeps integrating) and is refilled before
        the pressure rises again
    cavitation_width : float, Pa (default 1000): rounding of the floor
    viscosity : float, m^2/s (default 46e-6): kinematic viscosity
    """
    density: float = 860.0
    bulk_modulus: float = 1.5e9
    air_fraction: float = 0.0
    polytropic_index: float = 1.4
    p_atm: float = 101325.0
    cavitation_pressure: float = 0.0
    cavitation_width: float = 1000.0
    viscosity: float = 46e-6

    UNITS = {"density": "kg/m^3", "bulk_modulus": "Pa", "air_fraction": "1",
             "polytropic_index": "1", "p_atm": "Pa", "cavitation_pressure": "Pa",
             "cavitation_width": "Pa", "viscosity": "m^2/s"}

    def faults(self) -> list[tuple[str, str]]:
        """(setting, message) for every value outside its physical range."""
        out = [(k, "must be finite") for k in self.UNITS if not np.isfinite(getattr(self, k))]
        for k in ("density", "bulk_modulus", "polytropic_index", "p_atm", "cavitation_width",
                  "viscosity"):
            if not getattr(self, k) > 0:
                out.append((k, f"must be greater than zero, got {getattr(self, k):g} "
                               f"{self.UNITS[k]}"))
        if not 0.0 <= self.air_fraction < 1.0:
            out.append(("air_fraction", f"must be in [0, 1) (a volume fraction), got "
                                        f"{self.air_fraction:g}"))
        if not 0.0 <= self.cavitation_pressure < self.p_atm:
            out.append(("cavitation_pressure", "must be an absolute pressure in [0, p_atm), "
                                               f"got {self.cavitation_pressure:g} Pa"))
        return out

    def pack(self) -> np.ndarray:
        return np.array([self.density, self.bulk_modulus, self.air_fraction,
                         self.polytropic_index, self.p_atm, self.cavitation_pressure,
                         self.cavitation_width, self.viscosity], dtype=np.float64)

    def effective_bulk_modulus(self, p: float) -> float:
        """Effective bulk modulus at absolute pressure p [Pa] (for reports)."""
        return 1.0 / compliance(self.pack(), p)


@njit(cache=True)
def compliance(fl, p):
    """Oil compliance per unit volume, 1/beta_eff(p) [1/Pa] (see module doc)."""
    a0 = fl[F_AIR]
    if a0 <= 0.0:
        return 1.0 / fl[F_BETA]
    # keep p positive for the air law (1 kPa floor, smooth)
    pp = 1000.0 + smooth_pos(p - 1000.0, 500.0)
    n = fl[F_POLY]
    x = a0 / (1.0 - a0) * (fl[F_PATM] / pp) ** (1.0 / n)
    return (1.0 / (1.0 + x)) / fl[F_BETA] + (x / (1.0 + x)) / (n * pp)


@njit(cache=True)
def physical_pressure(fl, p_state):
    """Pressure seen by resistive elements: the node state held at the
    cavitation pressure while a void exists (smooth floor)."""
    pc = fl[F_PCAV]
    return pc + smooth_pos(p_state - pc, fl[F_PCAVW])

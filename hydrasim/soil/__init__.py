"""Soil-tool interaction: the Fundamental Earthmoving Equation, the terrain,
the dig geometry and statistics, and soil estimation."""
from hydrasim.soil.fee import (FEE, coulomb_passive_force, n_factors, passive_force,  # noqa: F401
                              wedge_balance)
from hydrasim.soil.terrain import Terrain  # noqa: F401

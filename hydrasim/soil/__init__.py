"""Soil-tool interaction: the Fundamental Earthmoving Equation, the terrain,
the dig geometry and statistics, and soil estimation."""
from hydrasim.soil.fee import FEE, n_factors, passive_force  # noqa: F401
from hydrasim.soil.terrain import Terrain  # noqa: F401

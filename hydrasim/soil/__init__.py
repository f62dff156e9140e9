"""Soil-tool interaction: the Fundamental Earthmoving Equation."""
from hydrasim.soil.fee import FEE, n_factors, passive_force  # noqa: F401

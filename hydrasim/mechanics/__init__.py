"""Planar mechanisms: the excavator boom / arm / bucket linkage."""
from hydrasim.mechanics.linkage import Linkage, load_linkage  # noqa: F401

"""The component library. Importing this package registers every type."""
from hydrasim.components.base import REGISTRY, Component  # noqa: F401
from hydrasim.components import (boundaries, control, cylinders, lines, loads, pumps,  # noqa: F401
                                 sensors, sources, valves)

"""The component library. Importing this package registers every type."""
from hydrasim.components.base import REGISTRY, Component  # noqa: F401
from hydrasim.components import (autodig, boundaries, control, cylinders, lines, linkages,  # noqa: F401
                                 loads, pumps, sensors, soil, sources, valves)

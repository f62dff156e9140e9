"""Control engineering on circuits: linearisation to python-control."""
from hydrasim.control.linearise import OperatingPoint, linearise  # noqa: F401

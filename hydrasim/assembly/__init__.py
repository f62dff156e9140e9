"""Graph -> DAE: node layout, state layout, the compiled residual and checks."""
from hydrasim.assembly.model import Model, assemble  # noqa: F401

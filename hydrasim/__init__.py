"""hydrasim: hydraulic circuits declared in YAML, solved as one DAE with SUNDIALS IDA.

Public API::

    import hydrasim
    circuit = hydrasim.load_circuit("circuits/servo_position.yaml")
    result = hydrasim.simulate(circuit, t_end=2.0)
    result["cyl.x"]          # piston position [m]
    result.to_csv("out.csv")  # header names carry units
"""
import time as _time

IMPORT_STARTED = _time.perf_counter()

from importlib.metadata import PackageNotFoundError, version as _version  # noqa: E402

try:
    __version__ = _version("hydrasim")
except PackageNotFoundError:  # running from a source tree
    __version__ = "0.1.0+src"

from hydrasim import _jit  # noqa: E402,F401  (cache folder before any kernel compiles)
from hydrasim.errors import HydrasimError, SolverError  # noqa: E402
from hydrasim.yaml_io import load_circuit, loads_circuit  # noqa: E402
from hydrasim.solve import simulate  # noqa: E402
from hydrasim.result import Result  # noqa: E402

__all__ = ["HydrasimError", "SolverError", "load_circuit", "loads_circuit",
           "simulate", "Result", "__version__"]

IMPORT_SECONDS = _time.perf_counter() - IMPORT_STARTED

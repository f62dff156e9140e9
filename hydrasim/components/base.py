"""The component protocol.

A component type declares, as class attributes:

- ``ports``: :class:`Port` s (hydraulic, translational, rotational, signal in/out);
- ``params``: :class:`Param` s with SI unit, default and checks;
- ``states``: its own :class:`State` s, differential or algebraic;
- ``outputs``: named traces it reports (besides its signal outputs);
- ``kernel``: a numba-compiled function that evaluates its equations.

The kernel signature is ``kernel(t, y, yp, res, w, P, I)``:

``y, yp``
    the DAE state and its derivative;
``res``
    the residual; the kernel writes ``res[s + k]`` for its own k-th state;
``w``
    the work vector shared by all components of the circuit. A hydraulic node
    at base ``b`` holds ``w[b] = p`` (pressure, Pa abs), ``w[b+1]`` the sum of
    flows into the node (m^3/s), ``w[b+2]`` the oil volume attached (m^3) and
    ``w[b+3]`` the wall compliance attached (m^3/Pa). A mechanical node holds
    ``x, v, sum of forces, mass`` (or angle, speed, torque, inertia);
    a signal is one slot;
``P``
    the parameter vector made by :meth:`Component.pack`;
``I``
    indices: one per port (node base, or the signal's slot; -1 when an
    optional signal input is unconnected), then the index in ``y`` of the
    first own state, then the index in ``w`` of the first output.

Kernels only add (``+=``) to node accumulators, so their order does not
matter except for signals and driven nodes, which the assembler sorts.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from hydrasim.units import UnitError, describe, to_si

HYDRAULIC = "hydraulic"
TRANSLATIONAL = "translational"
ROTATIONAL = "rotational"
SIGNAL_IN = "signal_in"
SIGNAL_OUT = "signal_out"
MECHANICAL = (TRANSLATIONAL, ROTATIONAL)
PHYSICAL = (HYDRAULIC, TRANSLATIONAL, ROTATIONAL)

# offsets inside a node block of w
P_, Q_, V_, C_ = 0, 1, 2, 3          # hydraulic: pressure, flow sum, volume, wall compliance
X_, VEL_, F_, M_ = 0, 1, 2, 3        # mechanical: position, velocity, force sum, mass
NODE_SIZE = 4


@dataclass(frozen=True)
class Port:
    """A connection point. ``kind`` is one of hydraulic, translational,
    rotational, signal_in, signal_out. A signal input with ``default_param``
    may stay unconnected: the kernel then uses that parameter."""
    name: str
    kind: str
    doc: str = ""
    default_param: str | None = None

    @property
    def optional(self) -> bool:
        return self.kind == SIGNAL_IN and self.default_param is not None


@dataclass(frozen=True)
class Param:
    """A parameter: SI ``unit`` (pint syntax, ``"1"`` for pure numbers),
    ``default`` (None: required), ``check`` one of None, "positive",
    "nonnegative", "fraction" (0 <= v < 1); ``kind`` "float", "table"
    (a list of numbers, each with the unit), "bool" or "str"."""
    name: str
    unit: str
    default: Any = None
    doc: str = ""
    check: str | None = None
    kind: str = "float"
    choices: tuple = ()
    no_limit: bool = False      # inf accepted (meaning none) though the default is finite


@dataclass(frozen=True)
class State:
    """An own state: ``kind`` "diff" or "alg"; ``scale`` a typical magnitude
    (sets the absolute tolerance ``atol = rtol * scale``)."""
    name: str
    unit: str
    kind: str = "diff"
    scale: float = 1.0
    doc: str = ""
    from_port: str = ""     # starts at the initial pressure of this port's node


@dataclass(frozen=True)
class Output:
    """A named trace the component reports."""
    name: str
    unit: str
    doc: str = ""


class Component:
    """Base class of every component type (see the module docstring)."""

    type_name: ClassVar[str] = ""
    ports: ClassVar[tuple[Port, ...]] = ()
    params: ClassVar[tuple[Param, ...]] = ()
    states: ClassVar[tuple[State, ...]] = ()
    outputs: ClassVar[tuple[Output, ...]] = ()
    kernel: ClassVar[Any] = None
    #: a second kernel evaluated after every other component (e.g. a mechanism
    #: that drives its nodes first and sums the forces on them last)
    post_kernel: ClassVar[Any] = None
    #: signal inputs read only by the post kernel: their producers may depend
    #: on what the main kernel computes without forming a loop
    post_inputs: ClassVar[tuple[str, ...]] = ()
    #: own state -> the ports whose dependencies reach that state's equation
    #: (besides the component's own states); states not listed depend on all
    #: ports. Lets the Jacobian group more columns per residual call.
    row_ports: ClassVar[dict[str, tuple[str, ...]]] = {}
    #: ports whose across variable (pressure, position) this component sets
    drives: ClassVar[tuple[str, ...]] = ()
    #: ports to which this component attaches capacitance (volume or mass)
    capacitive: ClassVar[tuple[str, ...]] = ()
    #: mechanical ports that are fixed to ground when left unconnected
    free_to_ground: ClassVar[tuple[str, ...]] = ()
    #: a port whose node's net inflow is reported as this component's first
    #: output (and integrated into its first state, if it has states) after
    #: every other component has added its flow: for boundaries
    node_flow: ClassVar[str | None] = None
    #: False for components that only read their physical ports (sensors, plugs)
    acts_on_ports: ClassVar[bool] = True
    #: signal outputs that are just a state (no direct feedthrough): filled
    #: before any kernel runs, so they never form an algebraic loop
    state_outputs: ClassVar[dict[str, str]] = {}

    def __init__(self, name: str, values: dict[str, Any] | None = None):
        self.name = name
        self.values: dict[str, Any] = {}
        self.raw = dict(values or {})
        errors = self.set_values(self.raw)
        if errors:
            raise ValueError(errors)

    # ----- parameters -------------------------------------------------------
    @classmethod
    def param(cls, name: str) -> Param:
        for p in cls.params:
            if p.name == name:
                return p
        raise KeyError(name)

    @classmethod
    def port(cls, name: str) -> Port:
        for p in cls.ports:
            if p.name == name:
                return p
        raise KeyError(name)

    def set_values(self, raw: dict[str, Any]) -> list[tuple[str, str]]:
        """Convert raw (YAML) values to SI; return [(key, message)] faults."""
        errors: list[tuple[str, str]] = []
        known = {p.name for p in self.params}
        for key in raw:
            if key not in known:
                errors.append((key, f"unknown parameter {key!r} for type {self.type_name!r}"))
        for p in self.params:
            if p.name in raw:
                try:
                    self.values[p.name] = convert(p, raw[p.name])
                except (UnitError, ValueError) as exc:
                    errors.append((p.name, f"parameter {p.name!r}: {exc}"))
            elif p.default is None:
                errors.append((p.name, f"missing required parameter {p.name!r} "
                                       f"({describe(p.unit)}: {p.doc})"))
            else:
                self.values[p.name] = convert(p, p.default) if p.kind == "table" else p.default
        if not errors:
            errors += [(k, m) for k, m in self.validate()]
        return errors

    def validate(self) -> list[tuple[str, str]]:
        """Cross-parameter checks (e.g. rod < bore); [(key, message)]."""
        return []

    def fit_fault(self, name: str) -> str | None:
        """Why parameter ``name`` cannot be fitted in place (it would change the
        model's structure), or None."""
        return None

    def __getitem__(self, key: str):
        return self.values[key]

    # ----- assembly hooks ---------------------------------------------------
    def pack(self, fluid) -> list[float]:
        """The kernel's parameter vector ``P``."""
        raise NotImplementedError

    def initial_states(self, fluid) -> list[float]:
        """Initial values of the own states, in declared order."""
        return [0.0] * len(self.states)

    def bind(self, base_dir: str | None) -> list[tuple[str, str]]:
        """Load files the parameters name (relative to the circuit's folder);
        returns [(key, message)] faults."""
        return []

    def capacitive_ports(self) -> tuple[str, ...]:
        """Ports whose node gets a volume (hydraulic) or a mass (mechanical)
        from this component: such nodes have differential states. A kernel
        adds to a node's volume, wall compliance or mass only through these
        ports (the Jacobian records those parts only there)."""
        return self.capacitive

    def state_kinds(self) -> list[str]:
        """'diff' or 'alg' per own state (may depend on parameters)."""
        return [s.kind for s in self.states]

    def node_initial(self) -> dict[str, dict[str, float]]:
        """Initial values this component sets on its nodes:
        ``{port: {"p": ...}}`` or ``{port: {"x": ..., "v": ...}}``."""
        return {}

    def breakpoints(self) -> list[float]:
        """Times of discontinuities in this component's inputs (steps)."""
        return []

    def output_names(self) -> list[tuple[str, str]]:
        """(name, unit) of every w-slot output, in order."""
        return [(o.name, o.unit) for o in self.outputs]

    def __repr__(self) -> str:
        return f"<{self.type_name} {self.name!r}>"


def convert(p: Param, value):
    """One raw value to its SI form for parameter ``p`` (raises UnitError)."""
    if p.kind == "bool":
        if not isinstance(value, bool):
            raise UnitError(f"expected true or false, got {value!r}")
        return value
    if p.kind == "str":
        if not isinstance(value, str):
            raise UnitError(f"expected text, got {value!r}")
        if p.choices and value not in p.choices:
            raise UnitError(f"expected one of {', '.join(p.choices)}, got {value!r}")
        return value
    if p.kind == "table":
        if isinstance(value, (int, float, str)) and not isinstance(value, bool):
            value = [value]
        if not isinstance(value, (list, tuple)) or not value:
            raise UnitError(f"expected a list of numbers in {p.unit}, got {value!r}")
        unit_all = None
        out = []
        for v in value:
            out.append(to_si(v, p.unit) if unit_all is None else v * unit_all)
        arr = np.asarray(out, dtype=np.float64)
        _check(p, arr)
        return arr
    v = to_si(value, p.unit)
    _check(p, np.asarray([v]))
    return v


#: no parameter of a hydraulic machine is this large in SI units (stiffnesses ~1e12 N/m,
#: bulk moduli ~1e9 Pa); a larger value is a unit slip or garbage and would overflow
PLAUSIBLE = 1e18


def _check(p: Param, arr: np.ndarray) -> None:
    if np.any(np.isinf(arr)) and not (p.no_limit or isinstance(p.default, float)
                                      and math.isinf(p.default)):
        raise UnitError(f"expected a finite number, got {_fmt(arr)} (inf is only allowed "
                        "where it means 'no limit', as for u_max or wall_bulk_modulus)")
    fin = arr[np.isfinite(arr)]
    if np.any(np.abs(fin) > PLAUSIBLE):
        raise UnitError(f"{_fmt(arr)} {p.unit} is implausibly large (over {PLAUSIBLE:g} in SI "
                        "units); check the value and its unit")
    if p.check == "positive" and np.any(arr <= 0):
        raise UnitError(f"must be greater than zero, got {_fmt(arr)} {p.unit}")
    if p.check == "nonnegative" and np.any(arr < 0):
        raise UnitError(f"must not be negative, got {_fmt(arr)} {p.unit}")
    if p.check == "fraction" and np.any((arr < 0) | (arr >= 1)):
        raise UnitError(f"must be in [0, 1), got {_fmt(arr)}")


def _fmt(arr: np.ndarray) -> str:
    return f"{arr[0]:g}" if arr.size == 1 else str(list(arr))


REGISTRY: dict[str, type[Component]] = {}


def register(cls: type[Component]) -> type[Component]:
    """Class decorator: make the type available to YAML by its ``type_name``."""
    if not cls.type_name:
        raise TypeError(f"{cls.__name__} has no type_name")
    if cls.type_name in REGISTRY:
        raise TypeError(f"duplicate component type {cls.type_name!r}")
    REGISTRY[cls.type_name] = cls
    return cls

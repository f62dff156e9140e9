"""Circuit: a networkx graph of component instances and their connections.

Graph nodes are component names (attribute ``component``). Physical
connections (hydraulic, translational, rotational) are undirected edges
``(a, b, ports=(port_a, port_b), kind=...)``; ports joined this way form one
physical node with one pressure (or one position and velocity). Signal
connections are directed from a ``signal_out`` port to ``signal_in`` ports
and stored in :attr:`Circuit.signals`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import networkx as nx

from hydrasim.components.base import PHYSICAL, SIGNAL_IN, SIGNAL_OUT, Component
from hydrasim.errors import Diagnostic, HydrasimError, Location, suggest
from hydrasim.fluid import Fluid


@dataclass
class Settings:
    """Simulation settings (YAML ``simulation:``)."""
    t_end: float = 1.0
    output_step: float = 1e-3
    rtol: float = 1e-5
    max_step: float = 0.0          # 0: unbounded
    max_steps: int = 2_000_000     # IDA steps per segment before giving up
    p_limit: float = 1e9           # a pressure above this stops the run (no relief?)
    #: IDA's local error test on the algebraic states as well (SUNDIALS'
    #: default) or, False, on the differential states only: an index-1
    #: circuit's algebraic states (node pressures without volume, a
    #: first-order spool's velocity) are solved from the differential ones at
    #: every step, so testing them again only shortens steps (15-35 % fewer
    #: residual calls on the excavator, errors against an rtol 1e-9 run of
    #: the same size, docs/benchmarks.md; OpenModelica's IDA default). A run
    #: whose steps fail without them is run again with them (simulate). The
    #: sksundae solver path always tests every state.
    algebraic_error_test: bool = False

    UNITS = {"t_end": "s", "output_step": "s", "rtol": "1", "max_step": "s", "max_steps": "1",
             "p_limit": "Pa", "algebraic_error_test": "bool"}

    def faults(self) -> list[tuple[str, str]]:
        """(setting, message) for every value outside its sensible range."""
        out = []
        for k in ("t_end", "output_step", "rtol", "max_step", "max_steps"):
            if math.isinf(getattr(self, k)):
                out.append((k, "must be finite (only p_limit may be inf: no limit)"))
        for k in ("t_end", "output_step", "p_limit"):
            if not getattr(self, k) > 0:
                out.append((k, f"must be greater than zero, got {getattr(self, k):g} "
                               f"{self.UNITS[k]}"))
        if not 1e-12 <= self.rtol <= 1e-2:
            out.append(("rtol", f"must be between 1e-12 and 1e-2 (typical 1e-5), got "
                                f"{self.rtol:g}"))
        if not self.max_step >= 0:
            out.append(("max_step", f"must not be negative (0: unbounded), got {self.max_step:g} s"))
        if not (self.max_steps >= 1 and float(self.max_steps).is_integer()):
            out.append(("max_steps", f"must be a whole number of steps >= 1, got "
                                     f"{self.max_steps:g}"))
        return out


@dataclass
class PhysicalNode:
    """Ports joined into one physical node."""
    name: str
    kind: str                                # hydraulic / translational / rotational
    members: list[tuple[str, str]] = field(default_factory=list)   # (component, port)


class Circuit:
    """A circuit: components, connections, fluid and settings."""

    def __init__(self, name: str = "circuit", fluid: Fluid | None = None,
                 settings: Settings | None = None, source: str | None = None,
                 source_lines: list[str] | None = None):
        self.name = name
        self.graph = nx.MultiGraph()
        self.fluid = fluid or Fluid()
        self.settings = settings or Settings()
        self.source = source
        self.source_lines = source_lines or []
        self.locations: dict[str, Location] = {}
        self.signals: list[tuple[tuple[str, str], tuple[str, str], Location]] = []
        self._node_labels: dict[tuple[str, str], str] = {}
        self._joined: list[tuple[list[tuple[str, str]], Location]] = []
        self.channels: dict = {}
        self.calibration: dict = {}     # YAML 'calibration:' (parameters to fit, bounds)
        #: initial node values {(component, port): {"p" | "x" | "v": value}}
        self.initial: dict[tuple[str, str], dict[str, float]] = {}

    # ----- building ----------------------------------------------------------
    def add(self, component: Component, location: Location | None = None) -> Component:
        if component.name in self.graph:
            raise HydrasimError([Diagnostic(f"duplicate component name {component.name!r}",
                                            location or Location(self.source))])
        self.graph.add_node(component.name, component=component)
        self.locations[component.name] = location or Location(self.source)
        return component

    @property
    def components(self) -> dict[str, Component]:
        return {n: d["component"] for n, d in self.graph.nodes(data=True)}

    def component(self, name: str) -> Component:
        return self.graph.nodes[name]["component"]

    def parse_ref(self, ref: str) -> tuple[str, str]:
        """'comp.port' -> (comp, port); raises with suggestions."""
        if not isinstance(ref, str) or "." not in ref:
            raise ValueError(f"expected 'component.port', got {ref!r}")
        comp, port = ref.rsplit(".", 1)
        if comp not in self.graph:
            hint = suggest(comp, self.graph.nodes)
            raise ValueError(f"unknown component {comp!r} in {ref!r}" + (f"; {hint}" if hint else ""))
        c = self.component(comp)
        names = [p.name for p in c.ports]
        if port not in names:
            hint = suggest(port, names)
            raise ValueError(f"component {comp!r} ({c.type_name}) has no port {port!r}; ports: "
                             f"{', '.join(names)}" + (f"; {hint}" if hint else ""))
        return comp, port

    def connect(self, *refs: str, node: str | None = None,
                location: Location | None = None) -> None:
        """Join ports. Physical ports become one node (optionally named);
        a signal output joins one or more signal inputs."""
        loc = location or Location(self.source)
        if len(refs) < 2:
            raise ValueError("a connection joins at least two ports")
        parsed = [self.parse_ref(r) for r in refs]
        kinds = [self.component(c).port(p).kind for c, p in parsed]
        if all(k in PHYSICAL for k in kinds):
            if len(set(kinds)) > 1:
                desc = ", ".join(f"{c}.{p} ({k})" for (c, p), k in zip(parsed, kinds))
                raise ValueError(f"cannot join ports of different kinds: {desc}")
            seen = {}
            for members, where in self._joined:
                for m in members:
                    seen[m] = where
            for k, m in enumerate(parsed):
                if m in parsed[:k]:
                    raise ValueError(f"port {m[0]}.{m[1]} is listed twice in this connection")
                if m in seen:
                    was = seen[m]
                    at = f" ({was.file}:{was.line})" if was.line and was.file and \
                        was.file != (loc.file if loc else None) else \
                        f" (line {was.line})" if was.line else ""
                    raise ValueError(f"port {m[0]}.{m[1]} is connected twice: it is already in "
                                     f"an earlier connection{at}; list all ports of one node "
                                     "in one connection")
            for (ca, pa), (cb, pb) in zip(parsed[:-1], parsed[1:]):
                self.graph.add_edge(ca, cb, ports={ca: pa, cb: pb} if ca != cb else (pa, pb),
                                    kind=kinds[0], refs=((ca, pa), (cb, pb)), location=loc)
            self._joined.append((parsed, loc))
            if node:
                for m in parsed:
                    self._node_labels[m] = node
            return
        if all(k in (SIGNAL_IN, SIGNAL_OUT) for k in kinds):
            outs = [m for m, k in zip(parsed, kinds) if k == SIGNAL_OUT]
            ins = [m for m, k in zip(parsed, kinds) if k == SIGNAL_IN]
            if len(outs) != 1:
                raise ValueError("a signal connection needs exactly one signal output "
                                 f"(got {len(outs)}: {', '.join(f'{c}.{p}' for c, p in outs) or 'none'})")
            for i in ins:
                self.signals.append((outs[0], i, loc))
            return
        desc = ", ".join(f"{c}.{p} ({k})" for (c, p), k in zip(parsed, kinds))
        raise ValueError(f"cannot join physical and signal ports: {desc}")

    # ----- queries -----------------------------------------------------------
    def physical_nodes(self) -> list[PhysicalNode]:
        """Union of joined ports into nodes, in connection order."""
        parent: dict[tuple[str, str], tuple[str, str]] = {}

        def find(a):
            while parent[a] != a:
                parent[a] = parent[parent[a]]
                a = parent[a]
            return a

        order: list[tuple[str, str]] = []
        for members, _ in self._joined:
            for m in members:
                if m not in parent:
                    parent[m] = m
                    order.append(m)
            for m in members[1:]:
                ra, rb = find(members[0]), find(m)
                if ra != rb:
                    parent[rb] = ra
        groups: dict[tuple[str, str], list[tuple[str, str]]] = {}
        for m in order:
            groups.setdefault(find(m), []).append(m)
        nodes = []
        for root, members in groups.items():
            c, p = members[0]
            kind = self.component(c).port(p).kind
            label = next((self._node_labels[m] for m in members if m in self._node_labels),
                         f"{c}.{p}")
            nodes.append(PhysicalNode(label, kind, members))
        return nodes

    def signal_source(self) -> dict[tuple[str, str], tuple[str, str]]:
        """signal input (comp, port) -> the output (comp, port) feeding it."""
        return {dst: src for src, dst, _ in self.signals}

    def __repr__(self) -> str:
        return f"<Circuit {self.name!r}: {self.graph.number_of_nodes()} components>"

"""Assemble a :class:`~hydrasim.circuit.Circuit` into one DAE
``F(t, y, y') = 0`` with named states.

Layout of ``y``: one pressure per hydraulic node that is not driven by a
boundary (differential when a component gives the node a volume, algebraic
otherwise), ``x, v`` per mechanical node (``v`` algebraic for a massless
node), then every component's own states in declaration order.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from hydrasim.assembly import dispatch
from hydrasim.assembly.dispatch import ALGEBRAIC, CAPACITIVE, DRIVEN
from hydrasim.circuit import Circuit, PhysicalNode
from hydrasim.components.base import (HYDRAULIC, MECHANICAL, NODE_SIZE, PHYSICAL, SIGNAL_IN,
                                      SIGNAL_OUT)
from hydrasim.errors import Collector, Location

NODE_VARS = {HYDRAULIC: (("p", "Pa"), ("q_net", "m^3/s"), ("volume", "m^3"),
                         ("wall_compliance", "m^3/Pa")),
             "translational": (("x", "m"), ("v", "m/s"), ("force", "N"), ("mass", "kg")),
             "rotational": (("angle", "rad"), ("speed", "rad/s"), ("torque", "N*m"),
                            ("inertia", "kg*m^2"))}
STATE_SCALE = {"p": 1e6, "x": 1.0, "v": 1.0}


@dataclass
class NodeInfo:
    node: PhysicalNode
    kind: int                     # DRIVEN / CAPACITIVE / ALGEBRAIC
    w_base: int
    y_index: int                  # -1 when driven


@dataclass
class Model:
    """The assembled DAE of a circuit (see module docstring)."""
    circuit: Circuit
    state_names: list[str]
    state_units: list[str]
    algebraic_idx: np.ndarray
    atol_scale: np.ndarray
    y0: np.ndarray
    nw: int
    outputs: dict[str, tuple[int, str]]
    nodes: list[NodeInfo]
    order: list[str]
    arrays: tuple
    breakpoints: list[float]
    _w: np.ndarray = field(init=False, repr=False)
    pattern: np.ndarray = field(init=False, repr=False, default=None)
    #: for the Jacobian (hydrasim.assembly.jacobian): states each component
    #: reads (and, where narrower, each own state's equation), the component
    #: of each kernel row, (port, node index, gives the node volume or mass)
    #: per physical port, (first index, count) of each component's own states
    reads: dict = field(init=False, repr=False, default=None)
    row_reads: dict = field(init=False, repr=False, default=None)
    kernel_owner: list = field(init=False, repr=False, default=None)
    port_nodes: dict = field(init=False, repr=False, default=None)
    state_base: dict = field(init=False, repr=False, default=None)

    def __post_init__(self):
        self._w = np.zeros(self.nw)

    @property
    def n(self) -> int:
        return len(self.state_names)

    def residual(self, t, y, yp, res):
        """F(t, y, y') into res (the IDA callback)."""
        dispatch.residual(t, y, yp, res, self._w, *self.arrays)

    def trace_index(self) -> dict[str, tuple[str, int]]:
        """Trace name -> ("w", output column) or ("y", state index); a state
        that shares an output's name is called ``state:<name>``."""
        index: dict[str, tuple[str, int]] = {name: ("w", j) for name, (j, _) in self.outputs.items()}
        for j, name in enumerate(self.state_names):
            index[name if name not in index else f"state:{name}"] = ("y", j)
        return index

    def observe(self, ts, ys, yps) -> np.ndarray:
        return dispatch.observe(np.ascontiguousarray(ts, float), np.ascontiguousarray(ys, float),
                                np.ascontiguousarray(yps, float), self.nw, *self.arrays)


def _loc(circuit: Circuit, comp: str) -> Location:
    return circuit.locations.get(comp, Location(circuit.source))


def assemble(circuit: Circuit) -> Model:
    """Build the DAE; every fault of the circuit is reported together."""
    errs = Collector(circuit.source_lines, circuit.source)
    errs.files = getattr(circuit, "source_files", {})
    comps = circuit.components
    fluid = circuit.fluid

    def add(msg, comp=None, suggestion=None):
        loc = _loc(circuit, comp) if comp else Location(circuit.source)
        errs.add(msg, loc.line, loc.column, suggestion, loc.file)

    # values set through the API after loading are checked here too, and a
    # component whose own states depend on its parameters sets them now
    for name, c in comps.items():
        for key, msg in c.validate():
            add(f"{name}.{key}: {msg}", name)

    # ---- physical nodes -----------------------------------------------------
    nodes = circuit.physical_nodes()
    port_node: dict[tuple[str, str], int] = {}
    for i, nd in enumerate(nodes):
        for m in nd.members:
            port_node[m] = i
    for name, c in comps.items():
        for p in c.ports:
            if p.kind in PHYSICAL and (name, p.name) not in port_node and p.name not in c.free_to_ground:
                add(f"port {name}.{p.name} ({p.kind}) of {c.type_name} {name!r} is not connected",
                    name, "join it to another port in 'connections', e.g. "
                          f"[{name}.{p.name}, other.port]")

    drivers: dict[int, list[str]] = {}
    capac: dict[int, list[str]] = {}
    for (cname, pname), i in port_node.items():
        c = comps[cname]
        if pname in c.drives:
            drivers.setdefault(i, []).append(cname)
        if pname in c.capacitive_ports():
            capac.setdefault(i, []).append(cname)

    infos: list[NodeInfo] = []
    for i, nd in enumerate(nodes):
        d = drivers.get(i, [])
        if len(d) > 1:
            add(f"node {nd.name} is held by {len(d)} boundaries ({', '.join(d)}): "
                "its pressure would be set twice", d[1], "join them through a resistance "
                "(orifice, hose) or remove one")
        kind = DRIVEN if d else (CAPACITIVE if capac.get(i) else ALGEBRAIC)
        infos.append(NodeInfo(nd, kind, NODE_SIZE * i, -1))

    _check_pressure_paths(circuit, nodes, infos, port_node, add)

    # ---- initial values of nodes -----------------------------------------------
    init: dict[int, dict[str, tuple[float, str]]] = {}
    for cname, c in comps.items():
        for port, vals in c.node_initial().items():
            i = port_node.get((cname, port))
            if i is None:
                continue
            for var, v in vals.items():
                prev = init.setdefault(i, {}).get(var)
                if prev is not None and not math.isclose(prev[0], v, rel_tol=1e-12, abs_tol=1e-12):
                    add(f"node {nodes[i].name}: initial {var} set to {prev[0]:g} by {prev[1]} and "
                        f"to {v:g} by {cname}", cname, "give the initial value in one place only")
                init[i][var] = (v, cname)
    for ref, var_vals in getattr(circuit, "initial", {}).items():
        i = port_node.get(ref)
        if i is None:
            add(f"initial value for {ref[0]}.{ref[1]}: no such connected port")
            continue
        for var, v in var_vals.items():
            init.setdefault(i, {})[var] = (v, "initial:")

    # ---- states ------------------------------------------------------------------
    names: list[str] = []
    units: list[str] = []
    alg: list[int] = []
    scale: list[float] = []
    y0: list[float] = []
    for i, info in enumerate(infos):
        nd = info.node
        iv = init.get(i, {})
        if info.kind == DRIVEN:
            continue
        info.y_index = len(names)
        if nd.kind == HYDRAULIC:
            names.append(f"{nd.name}.p")
            units.append("Pa")
            scale.append(STATE_SCALE["p"])
            y0.append(iv.get("p", (fluid.p_atm, ""))[0])
            if info.kind == ALGEBRAIC:
                alg.append(info.y_index)
        else:
            xn, vn = NODE_VARS[nd.kind][0], NODE_VARS[nd.kind][1]
            names += [f"{nd.name}.{xn[0]}", f"{nd.name}.{vn[0]}"]
            units += [xn[1], vn[1]]
            scale += [STATE_SCALE["x"], STATE_SCALE["v"]]
            y0 += [iv.get("x", (0.0, ""))[0], iv.get("v", (0.0, ""))[0]]
            if info.kind == ALGEBRAIC:
                alg.append(info.y_index + 1)
    state_base: dict[str, int] = {}
    for cname, c in comps.items():
        if not c.states:
            continue
        state_base[cname] = len(names)
        for s, kind, v in zip(c.states, c.state_kinds(), c.initial_states(fluid)):
            if s.from_port:
                nd = infos[port_node[(cname, s.from_port)]]
                v = y0[nd.y_index] if nd.y_index >= 0 else v
            if kind == "alg":
                alg.append(len(names))
            names.append(f"{cname}.{s.name}")
            units.append(s.unit)
            scale.append(s.scale)
            y0.append(v)

    # ---- work vector: nodes, then signals and outputs --------------------------------
    nw = NODE_SIZE * len(nodes)
    outputs: dict[str, tuple[int, str]] = {}
    slot_of: dict[tuple[str, str], int] = {}
    out_base: dict[str, int] = {}
    for cname, c in comps.items():
        for p in c.ports:
            if p.kind == SIGNAL_OUT:
                slot_of[(cname, p.name)] = nw
                outputs[f"{cname}.{p.name}"] = (nw, _signal_unit(p.doc))
                nw += 1
        onames = c.output_names()
        out_base[cname] = nw if onames else -1
        for oname, unit in onames:
            outputs[f"{cname}.{oname}"] = (nw, unit)
            nw += 1
    for info in infos:
        nd = info.node
        across = (0,) if nd.kind == HYDRAULIC else (0, 1)
        for k in across:
            var, unit = NODE_VARS[nd.kind][k]
            for cname, pname in nd.members:
                outputs.setdefault(f"{cname}.{pname}.{var}", (info.w_base + k, unit))
            outputs.setdefault(f"node:{nd.name}.{var}", (info.w_base + k, unit))

    # ---- index vectors and evaluation order --------------------------------------------
    src_of = circuit.signal_source()
    seen_inputs: dict[tuple[str, str], int] = {}
    for _, dst, _ in circuit.signals:
        seen_inputs[dst] = seen_inputs.get(dst, 0) + 1
    for dst, n in seen_inputs.items():
        if n > 1:
            add(f"signal input {dst[0]}.{dst[1]} is fed by {n} outputs", dst[0],
                "a signal input takes one output; add a 'sum' block to combine them")
    index: dict[str, list[int]] = {}
    for cname, c in comps.items():
        idx: list[int] = []
        for p in c.ports:
            if p.kind in PHYSICAL:
                i = port_node.get((cname, p.name))
                idx.append(infos[i].w_base if i is not None else -1)
            elif p.kind == SIGNAL_IN:
                src = src_of.get((cname, p.name))
                if src is not None:
                    idx.append(slot_of[src])
                else:
                    idx.append(-1)
                    if not p.optional:
                        add(f"signal input {cname}.{p.name} of {c.type_name} {cname!r} is not "
                            "connected", cname, f"connect a signal output to it, e.g. "
                            f"[source.out, {cname}.{p.name}]")
                    elif isinstance(c[p.default_param], float) and math.isnan(c[p.default_param]):
                        add(f"{c.type_name} {cname!r}: connect the signal input "
                            f"{cname}.{p.name} or give the parameter '{p.default_param}'", cname)
            else:  # signal out
                idx.append(slot_of[(cname, p.name)])
        idx.append(state_base.get(cname, -1))
        idx.append(out_base[cname])
        index[cname] = idx

    order = _evaluation_order(circuit, comps, port_node, drivers, add)
    reads, writes, row_reads = _dependencies(circuit, comps, order, port_node, infos, state_base, src_of)
    errs.raise_if_any(f"circuit {circuit.name!r} is not well posed")

    kid, poff, ioff, P, I = [], [0], [0], [], []
    rows = [(cname, type(comps[cname]).kernel) for cname in order]
    rows += [(cname, type(comps[cname]).post_kernel) for cname in order
             if type(comps[cname]).post_kernel is not None]
    for cname, kern in rows:
        c = comps[cname]
        kid.append(dispatch.kernel_id(kern))
        try:
            p = [float(v) for v in c.pack(fluid)]
        except (ArithmeticError, ValueError) as exc:
            add(f"{c.type_name} {cname!r}: its parameters give no usable model ({exc}); "
                "check their values and units", cname)
            continue
        P += p
        I += index[cname]
        poff.append(len(P))
        ioff.append(len(I))
    errs.raise_if_any(f"circuit {circuit.name!r} cannot be assembled")
    sout_rows, acc_rows = [], []
    for cname, c in comps.items():
        for port, state in c.state_outputs.items():
            k = [s.name for s in c.states].index(state)
            sout_rows.append([slot_of[(cname, port)], state_base[cname] + k])
        if c.node_flow is not None and (cname, c.node_flow) in port_node:
            i = port_node[(cname, c.node_flow)]
            acc_rows.append([infos[i].w_base + 1, state_base.get(cname, -1), out_base[cname]])
    hyd = np.array([[inf.w_base, inf.y_index, inf.kind] for inf in infos
                    if inf.node.kind == HYDRAULIC], dtype=np.int64).reshape(-1, 3)
    mech = np.array([[inf.w_base, inf.y_index, inf.kind] for inf in infos
                     if inf.node.kind in MECHANICAL], dtype=np.int64).reshape(-1, 3)
    arrays = (fluid.pack(), hyd, mech, np.array(sout_rows, np.int64).reshape(-1, 2),
              np.array(acc_rows, np.int64).reshape(-1, 3), np.array(kid, np.int64), np.array(poff, np.int64),
              np.array(ioff, np.int64), np.array(P, np.float64) if P else np.zeros(1),
              np.array(I, np.int64) if I else np.zeros(1, np.int64))
    bps = sorted({b for c in comps.values() for b in c.breakpoints()})
    model = Model(circuit, names, units, np.array(sorted(alg), np.int64),
                  np.array(scale, float), np.array(y0, float), nw, outputs, infos, order,
                  arrays, bps)
    model.pattern = _pattern(len(names), infos, reads, writes)
    model.reads = {c: sorted(r) for c, r in reads.items()}
    model.row_reads = {r: sorted(v) for r, v in row_reads.items()}
    model.kernel_owner = [cname for cname, _ in rows]
    model.port_nodes = {cname: [] for cname in comps}
    for (cname, pname), i in sorted(port_node.items()):
        model.port_nodes[cname].append((pname, i, pname in comps[cname].capacitive_ports()))
    model.state_base = {c: (b, len(comps[c].states)) for c, b in state_base.items()}
    _structural_check(model, errs, circuit)
    return model


def _structural_check(model: Model, errs: Collector, circuit: Circuit) -> None:
    """Equations and unknowns must pair up: a perfect matching of the
    bipartite graph (equation i, state j) over the structural pattern of
    dF/dy + c dF/dy'. An unmatched state appears in no equation that is not
    already needed for another state."""
    n = model.n
    if n == 0:
        errs.add("the circuit has no states: nothing to integrate (add a volume, a mass "
                 "or a component with dynamics)")
        errs.raise_if_any(f"circuit {circuit.name!r} is not well posed")
        return
    g = nx.Graph()
    eqs = [("eq", i) for i in range(n)]
    g.add_nodes_from(eqs, bipartite=0)
    g.add_nodes_from((("var", j) for j in range(n)), bipartite=1)
    rows, cols = np.nonzero(model.pattern)
    g.add_edges_from((("eq", int(i)), ("var", int(j))) for i, j in zip(rows, cols))
    match = nx.bipartite.hopcroft_karp_matching(g, top_nodes=eqs)
    free = [j for j in range(n) if ("var", j) not in match]
    for j in free:
        errs.add(f"state {model.state_names[j]} is not determined by any equation "
                 f"({n} equations for {n} unknowns, but no one-to-one pairing exists)")
    errs.raise_if_any(f"circuit {circuit.name!r} is not well posed")


def _node_states(info: NodeInfo) -> list[int]:
    if info.kind == DRIVEN:
        return []
    return [info.y_index] if info.node.kind == HYDRAULIC else [info.y_index, info.y_index + 1]


def _dependencies(circuit, comps, order, port_node, infos, state_base, src_of):
    """Conservative read and write sets (state indices) of every component;
    a signal consumer reads everything its producer read."""
    reads: dict[str, set[int]] = {}
    writes: dict[str, set[int]] = {}
    driver_of: dict[int, str] = {}
    for (cname, pname), i in port_node.items():
        if pname in comps[cname].drives:
            driver_of[i] = cname
    for cname in order:
        c = comps[cname]
        r: set[int] = set()
        wr: set[int] = set()
        for p in c.ports:
            if p.kind in PHYSICAL:
                i = port_node.get((cname, p.name))
                if i is not None:
                    st = _node_states(infos[i])
                    r.update(st)
                    d = driver_of.get(i)
                    if d is not None and d != cname:
                        r |= reads.get(d, set())
                    if c.acts_on_ports:
                        wr.update(st)
            elif p.kind == SIGNAL_IN:
                src = src_of.get((cname, p.name))
                if src is None:
                    continue
                prod = comps[src[0]]
                if src[1] in prod.state_outputs:
                    k = [s.name for s in prod.states].index(prod.state_outputs[src[1]])
                    r.add(state_base[src[0]] + k)
                else:
                    r |= reads.get(src[0], set())
        if cname in state_base:
            own = range(state_base[cname], state_base[cname] + len(c.states))
            r.update(own)
            wr.update(own)
        reads[cname] = r
        writes[cname] = wr

    def others_at(cname, i):
        """What the other components at node i read."""
        if i is None:
            return set()
        return set().union(*(reads[o] for (o, _), i2 in port_node.items()
                              if i2 == i and o != cname))

    row_reads: dict[int, set[int]] = {}
    for cname in order:                 # equations that read only some ports
        c = comps[cname]
        if not c.row_ports or cname not in state_base:
            continue
        own = set(range(state_base[cname], state_base[cname] + len(c.states)))
        for k, s in enumerate(c.states):
            if s.name not in c.row_ports:
                continue
            rr = set(own)
            for pname in c.row_ports[s.name]:
                rr |= others_at(cname, port_node.get((cname, pname)))
                src = src_of.get((cname, pname))
                if src is not None:
                    rr |= reads.get(src[0], set())
            row_reads[state_base[cname] + k] = rr
    for cname in order:                 # a post kernel sums what acts on its nodes
        if type(comps[cname]).post_kernel is None:
            continue
        for p in comps[cname].post_inputs:
            src = src_of.get((cname, p))
            if src is not None:
                reads[cname] |= reads.get(src[0], set())
        for p in comps[cname].ports:
            reads[cname] |= others_at(cname, port_node.get((cname, p.name)))
    return reads, writes, row_reads


def _pattern(n, infos, reads, writes) -> np.ndarray:
    pat = np.zeros((n, n), bool)
    for info in infos:
        st = _node_states(info)
        if not st:
            continue
        if info.node.kind == HYDRAULIC:
            if info.kind == CAPACITIVE:            # C(p) dp/dt
                pat[st[0], st[0]] = True
        else:
            x, v = st
            pat[x, x] = pat[x, v] = True            # dx/dt - v
            if info.kind == CAPACITIVE:             # m dv/dt
                pat[v, v] = True
    for cname, wr in writes.items():
        r = sorted(reads[cname])
        for i in wr:
            pat[i, r] = True
    return pat


def _signal_unit(doc: str) -> str:
    if "[" in doc and "]" in doc:
        return doc[doc.index("[") + 1:doc.index("]")]
    return "1"


def _check_pressure_paths(circuit, nodes, infos, port_node, add):
    """Every group of hydraulic nodes linked through components needs a
    boundary or a volume somewhere; otherwise its pressures are undetermined."""
    g = nx.Graph()
    for i, nd in enumerate(nodes):
        if nd.kind == HYDRAULIC:
            g.add_node(i)
    for cname, c in circuit.components.items():
        hyd = [port_node[(cname, p.name)] for p in c.ports
               if p.kind == HYDRAULIC and (cname, p.name) in port_node]
        for a, b in zip(hyd[:-1], hyd[1:]):
            g.add_edge(a, b)
    for group in nx.connected_components(g):
        if all(infos[i].kind == ALGEBRAIC for i in group):
            names = sorted(nodes[i].name for i in group)
            members = [m for i in group for m in nodes[i].members]
            add(f"hydraulic node(s) {', '.join(names)} have no pressure reference: nothing "
                "gives them a volume or holds their pressure", members[0][0],
                "connect a tank, a volume, a hose or a cylinder chamber to them")


def _evaluation_order(circuit, comps, port_node, drivers, add) -> list[str]:
    """Components sorted so that signal producers and node drivers run first."""
    g = nx.DiGraph()
    g.add_nodes_from(comps)
    for src, dst, _ in circuit.signals:
        if src[1] in comps[src[0]].state_outputs or dst[1] in comps[dst[0]].post_inputs:
            continue
        g.add_edge(src[0], dst[0])
    members: dict[int, list[str]] = {}
    for (cname, _), i in port_node.items():
        members.setdefault(i, []).append(cname)
    for i, ds in drivers.items():
        for d in ds:
            for m in members[i]:
                if m not in ds:        # two drivers on a node are reported on their own
                    g.add_edge(d, m)
    try:
        return list(nx.lexicographical_topological_sort(g, key=list(comps).index))
    except nx.NetworkXUnfeasible:
        cycle = nx.find_cycle(g)
        path = " -> ".join([a for a, _ in cycle] + [cycle[0][0]])
        add(f"algebraic loop in signals: {path}", cycle[0][0],
            "break the loop with a state (an integrator, a filter or a PID's integral)")
        return list(comps)

"""YAML circuit files -> :class:`~hydrasim.circuit.Circuit`.

Every mapping and list keeps the line and column of its keys and items, so
each fault is reported with ``file:line:column``, the offending line and a
caret, and a close-match suggestion for unknown types, ports and keys. All
faults of a file are collected and raised together.

Format (see docs/yaml-reference.md)::

    name: servo position loop
    fluid: {bulk_modulus: 1.4 GPa}
    simulation: {t_end: 2 s, output_step: 1 ms}
    components:
      pump: {type: fixed_pump, displacement: 10 cm^3/rev, speed: 1500 rpm}
      ...
    connections:
      - [tank.port, pump.inlet]
      - {node: supply, ports: [pump.outlet, relief.P, valve.P]}
      - [pid.out, valve.cmd]
    initial:
      cyl.rod: {x: 0.1 m}
"""
from __future__ import annotations

import os

import numpy as np
import yaml

from hydrasim.circuit import Circuit, Settings
from hydrasim.components import REGISTRY
from hydrasim.errors import Collector, Diagnostic, HydrasimError, Location, suggest
from hydrasim.fluid import Fluid
from hydrasim.units import UnitError, describe, to_si

TOP_KEYS = ("name", "description", "extends", "fluid", "simulation", "components",
            "connections", "initial", "channels", "calibration",
            "templates")   # templates: YAML anchors to reuse, ignored
MAX_EXTENDS = 8            # files in one chain of 'extends'
#: sections a file that extends another merges key by key into its base's
MERGED = ("fluid", "simulation", "initial", "calibration")
CHANNEL_MAPS = ("drive", "compare", "initial", "groups")
MAX_BYTES = 20 * 1024 * 1024


class LDict(dict):
    """dict that remembers where its keys and values stood (and the file it
    was read from: ``src``)."""
    line: int = 0
    column: int = 0
    src: str | None = None

    def __init__(self, *a, **k):
        super().__init__(*a, **k)
        self.key_pos: dict = {}
        self.value_pos: dict = {}


class LList(list):
    """list that remembers where its items stood."""
    line: int = 0
    column: int = 0

    def __init__(self, *a, **k):
        super().__init__(*a, **k)
        self.item_pos: list = []


class _Loader(yaml.SafeLoader):
    def __init__(self, stream, offset: int = 0, source: str | None = None):
        super().__init__(stream)
        self.duplicates: list[tuple[str, int, int]] = []
        self.offset = offset       # lines of the files read before this one (extends)
        self.source = source


def _mapping(loader: _Loader, node):
    loader.flatten_mapping(node)
    d = LDict()
    off = loader.offset
    d.line, d.column = node.start_mark.line + 1 + off, node.start_mark.column + 1
    d.src = loader.source
    for kn, vn in node.value:
        k = loader.construct_object(kn, deep=True)
        try:
            hash(k)
        except TypeError:
            k = str(k)
        if k in d:
            loader.duplicates.append((str(k), kn.start_mark.line + 1 + off,
                                      kn.start_mark.column + 1))
        d[k] = loader.construct_object(vn, deep=True)
        d.key_pos[k] = (kn.start_mark.line + 1 + off, kn.start_mark.column + 1)
        d.value_pos[k] = (vn.start_mark.line + 1 + off, vn.start_mark.column + 1)
    return d


def _sequence(loader: _Loader, node):
    lst = LList()
    off = loader.offset
    lst.line, lst.column = node.start_mark.line + 1 + off, node.start_mark.column + 1
    for it in node.value:
        lst.append(loader.construct_object(it, deep=True))
        lst.item_pos.append((it.start_mark.line + 1 + off, it.start_mark.column + 1))
    return lst


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _mapping)
_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_SEQUENCE_TAG, _sequence)


def _read_text(path: str) -> str:
    """A circuit file's text (HydrasimError when it is not one)."""
    try:
        size = os.path.getsize(path)
    except OSError as exc:
        raise HydrasimError([Diagnostic(f"cannot read circuit file: {exc.strerror}",
                                        Location(path))]) from None
    if size > MAX_BYTES:
        raise HydrasimError([Diagnostic(f"file is {size / 1e6:.0f} MB; a circuit file over "
                                        f"{MAX_BYTES // 2**20} MiB is not plausible",
                                        Location(path))])
    if os.path.isdir(path):
        raise HydrasimError([Diagnostic("this is a folder, not a circuit file",
                                        Location(path))])
    try:
        with open(path, "rb") as f:
            raw = f.read()
    except OSError as exc:
        raise HydrasimError([Diagnostic(f"cannot read circuit file: {exc.strerror}",
                                        Location(path))]) from None
    if b"\x00" in raw:
        raise HydrasimError([Diagnostic("this is a binary file, not a YAML circuit",
                                        Location(path))])
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise HydrasimError([Diagnostic(f"not UTF-8 text (byte {exc.start})",
                                        Location(path))]) from None


def load_circuit(path: str) -> Circuit:
    """Read a circuit YAML file (raises HydrasimError listing every fault)."""
    path = os.fspath(path)
    return loads_circuit(_read_text(path), path)


def _copy(d):
    if isinstance(d, LList):
        out = LList(d)
        out.item_pos = list(d.item_pos)
    else:
        out = LDict(d)
        out.key_pos, out.value_pos = dict(d.key_pos), dict(d.value_pos)
        out.src = d.src
    out.line, out.column = d.line, d.column
    return out


def _put(out: LDict, child: LDict, key, value) -> None:
    out[key] = value
    out.key_pos[key] = child.key_pos[key]
    out.value_pos[key] = child.value_pos[key]


def _over(base: LDict, child: LDict) -> LDict:
    """``base`` with ``child``'s keys set over it."""
    out = _copy(base)
    for k, v in child.items():
        _put(out, child, k, v)
    return out


def _channel_entry(old, spec, first: str):
    """A channel entry of a file that extends another: a mapping without its
    ``first`` key (trace / source) sets its options over the base's entry."""
    if old is None or not isinstance(spec, dict) or first in spec:
        return spec
    if isinstance(old, dict):
        return _over(old, spec)
    out = _copy(spec)
    out[first] = old
    out.key_pos[first] = out.value_pos[first] = (spec.line, spec.column)
    return out


def _merge(base: LDict, child: LDict) -> LDict:
    """The document of a circuit that ``extends`` ``base`` (docs/yaml-reference.md):
    ``fluid``, ``simulation``, ``initial``, ``calibration`` merged key by key;
    ``components`` added, or set over the base's component of the same name
    (a mapping without another ``type``: its parameters over the base's; with
    another type: in its place); ``connections`` after the base's;
    ``channels`` merged per map (``drive``, ``compare``, ``initial``,
    ``groups``: an entry replaced, or a mapping of options set over the base's
    entry); anything else replaced."""
    out = _copy(base)
    out.line, out.column, out.src = child.line, child.column, child.src
    removed: set = set()
    unknown: list = []           # (name, removal?, position): base components that are not
    for k, v in child.items():
        old = base.get(k)
        if k == "extends":
            continue
        if k in MERGED and isinstance(v, dict) and isinstance(old, dict):
            v = _over(old, v)
        elif k == "components" and isinstance(v, dict) and isinstance(old, dict):
            comps = _copy(old)
            for name, spec in v.items():
                was = old.get(name)
                if spec is None and name in comps:      # removed, with its connections
                    del comps[name]
                    removed.add(str(name))
                    continue
                if was is None and (spec is None or isinstance(spec, dict) and "type" not in spec):
                    unknown.append((str(name), spec is None, v.key_pos[name]))
                    continue
                if isinstance(was, dict) and isinstance(spec, dict) and \
                        spec.get("type", was.get("type")) == was.get("type"):
                    spec = _over(was, spec)
                    spec.src = was.src          # paths read from the file that declares it
                _put(comps, v, name, spec)
            v = comps
        elif k == "connections" and isinstance(v, list) and isinstance(old, list):
            cut = {str(r) for it in v if isinstance(it, dict) and isinstance(it.get("remove"), list)
                   for r in it["remove"]}
            old = _without_ports(old, cut) if cut else old
            v_pos = getattr(v, "item_pos", [(None, None)] * len(v))
            kept = [(it, at) for it, at in zip(v, v_pos)
                    if not (isinstance(it, dict) and "remove" in it)]
            v = LList([it for it, _ in kept])
            v.item_pos = [at for _, at in kept]
            items = list(old)
            pos = list(getattr(old, "item_pos", [(None, None)] * len(old)))
            named = {}                  # a base node by its name, or by its first port
            for n, it in enumerate(items):
                ports = it.get("ports") if isinstance(it, dict) else it
                if isinstance(it, dict) and it.get("node") is not None:
                    named[str(it["node"])] = n
                elif isinstance(ports, list) and ports:
                    named.setdefault(str(ports[0]), n)
            for it, at in zip(v, getattr(v, "item_pos", [(None, None)] * len(v))):
                n = named.get(str(it.get("node"))) if isinstance(it, dict) else None
                if n is not None and isinstance(it.get("ports"), list):
                    was = items[n]                   # more ports on the base's node
                    if isinstance(was, dict):
                        grown = _copy(was)
                        grown["ports"] = list(was["ports"]) + list(it["ports"])
                    else:
                        grown = list(was) + list(it["ports"])
                    items[n] = grown
                    continue
                items.append(it)
                pos.append(at)
            joined = LList(items)
            joined.item_pos = pos
            joined.line, joined.column = getattr(v, "line", 0), getattr(v, "column", 0)
            v = joined
        elif k == "channels" and isinstance(v, dict) and isinstance(old, dict):
            ch = _copy(old)
            for sub, sv in v.items():
                was = old.get(sub)
                if sv is None:
                    ch.pop(sub, None)
                    continue
                if sub in CHANNEL_MAPS and isinstance(sv, dict) and isinstance(was, dict):
                    first = {"compare": "trace", "drive": "source"}.get(sub)
                    merged = _copy(was)
                    for col, spec in sv.items():
                        if spec is None:                 # an entry of the base's removed
                            merged.pop(col, None)
                            continue
                        _put(merged, sv, col, _channel_entry(was.get(col), spec, first)
                             if first else spec)
                    sv = merged
                _put(ch, v, sub, sv)
            v = ch
        if v is None and k in ("channels", "initial", "calibration"):
            out.pop(k, None)
            continue
        _put(out, child, k, v)
    if removed:
        _drop(out, removed)
    if unknown:
        out.unknown_overrides = (unknown, list((base.get("components") or {}).keys()))
    return out


def _without_ports(conns, keep) -> LList:
    """``conns`` with the port references ``keep`` refuses (a callable, or a
    set of references to take out) taken out; a connection left with fewer
    than two goes."""
    if not callable(keep):
        cut = keep
        keep = lambda ref: str(ref) not in cut          # noqa: E731
    kept = LList()
    kept.line, kept.column = getattr(conns, "line", 0), getattr(conns, "column", 0)
    pos = getattr(conns, "item_pos", [(None, None)] * len(conns))
    for item, at in zip(conns, pos):
        if isinstance(item, dict) and isinstance(item.get("ports"), list):
            ports = [r for r in item["ports"] if keep(r)]
            if len(ports) < 2:
                continue
            item = _copy(item)
            item["ports"] = ports
        elif isinstance(item, list):
            ports = [r for r in item if keep(r)]
            if len(ports) < 2:
                continue
            if len(ports) < len(item):
                item = ports
        kept.append(item)
        kept.item_pos.append(at)
    return kept


def _drop(doc: LDict, removed: set) -> None:
    """Take the ports of the ``removed`` components out of ``doc``'s
    connections (a connection left with fewer than two goes), and their
    ``initial`` entries."""
    def keep(ref):
        return str(ref).partition(".")[0] not in removed
    conns = doc.get("connections")
    if isinstance(conns, list):
        doc["connections"] = _without_ports(conns, keep)
    init = doc.get("initial")
    if isinstance(init, dict):
        for ref in [r for r in init if not keep(r)]:
            del init[ref]


def _extend(doc: LDict, source, errs: Collector, offset: int, chain: list) -> LDict:
    """``doc`` merged over the circuit file it ``extends`` (recursively); each
    file read is added to ``errs.segments`` with its lines numbered on from
    ``offset``."""
    if "extends" not in doc:
        return doc
    ln, col = doc.value_pos["extends"]
    ref = doc["extends"]
    hint = "e.g. extends: excavator_20t.yaml (a path from this file's folder)"
    if not isinstance(ref, str) or not ref.strip():
        errs.add("'extends' names the circuit file this one builds on", ln, col, hint)
        return doc
    here = os.path.dirname(os.path.abspath(source)) if source else os.getcwd()
    path = os.path.normpath(os.path.join(here, ref))
    seen = [os.path.abspath(c) for c in chain if c]
    if path in seen:
        errs.add(f"'extends: {ref}' goes round in a circle: "
                 f"{' -> '.join(os.path.basename(c) for c in seen + [path])}", ln, col,
                 "a circuit cannot build on itself")
        return doc
    if len(chain) >= MAX_EXTENDS:
        errs.add(f"'extends' chains more than {MAX_EXTENDS} files", ln, col)
        return doc
    try:
        text = _read_text(path)
    except HydrasimError as exc:
        errs.add(f"'extends: {ref}': {exc.diagnostics[0].message} ({path})", ln, col,
                 "the path is read from the folder of the file that names it")
        return doc
    lines = text.splitlines()
    errs.segments.append((offset, path, lines))
    errs.files[path] = lines
    loader = _Loader(text, offset, path)
    try:
        base = loader.get_single_data()
    except yaml.YAMLError:
        try:
            loads_circuit(text, path)            # its own report, in its own file
        except HydrasimError as exc:
            errs.items.extend(exc.diagnostics)
        return doc
    finally:
        loader.dispose()
    for key, kl, kc in loader.duplicates:
        errs.add(f"duplicate key {key!r}: the later value would silently replace the earlier",
                 kl, kc, "give every key once (component names must be unique)")
    if not isinstance(base, dict):
        errs.add(f"'extends: {ref}': {path} is not a circuit (its top level is not a mapping)",
                 ln, col)
        return doc
    base = _extend(base, path, errs, offset + len(lines), chain + [path])
    merged = _merge(base, doc)
    wrong, names = getattr(merged, "unknown_overrides", ([], []))
    for name, removal, (kl, kc) in wrong:
        what = (f"'{name}: null' removes a component of the circuit it extends"
                if removal else f"'{name}' has no 'type': it would set parameters of a "
                "component of the circuit it extends")
        errs.add(f"{what}, and {os.path.basename(path)} has no component {name!r}", kl, kc,
                 suggest(name, names) or "give a new component its 'type'")
    return merged


def loads_circuit(text: str, source: str | None = None) -> Circuit:
    """Build a circuit from YAML text; ``source`` names it in messages."""
    lines = text.splitlines()
    errs = Collector(lines, source)
    if not text.strip():
        errs.add("the circuit file is empty", 1, None,
                 "a circuit needs at least 'components:' and 'connections:'")
        errs.raise_if_any("cannot load circuit")
    loader = _Loader(text, 0, source)
    try:
        doc = loader.get_single_data()
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        msg = f"YAML syntax error: {exc.problem or exc.context}"
        if exc.context and exc.problem:
            msg += f" ({exc.context})"
        hint = None
        if "'\\t'" in msg:
            hint = "YAML does not allow a tab for indentation; indent with spaces"
        elif "found character" in msg or "mapping values are not allowed" in msg:
            hint = "quote text that holds ':' or starts with a special character"
        errs.add(msg, mark.line + 1 if mark else None, mark.column + 1 if mark else None, hint)
        errs.raise_if_any("cannot load circuit")
    except yaml.YAMLError as exc:
        errs.add(f"YAML error: {exc}")
        errs.raise_if_any("cannot load circuit")
    finally:
        loader.dispose()
    for key, line, col in loader.duplicates:
        errs.add(f"duplicate key {key!r}: the later value would silently replace the earlier",
                 line, col, "give every key once (component names must be unique)")
    if doc is None:
        errs.add("the circuit file holds only comments (no YAML content)", 1, None,
                 "a circuit needs at least 'components:' and 'connections:'")
        errs.raise_if_any("cannot load circuit")
    if not isinstance(doc, dict):
        kind = {"LList": "a list", "str": "a single text value"}.get(type(doc).__name__,
                                                                     type(doc).__name__)
        errs.add(f"the top level must be a mapping with keys {', '.join(TOP_KEYS)}; got "
                 f"{kind}", 1, 1)
        errs.raise_if_any("cannot load circuit")

    errs.segments = [(0, source, lines)]
    errs.files = {source: lines}
    doc = _extend(doc, source, errs, len(lines), [source])
    errs.raise_if_any(f"cannot load circuit {source or ''}".strip())
    for k in doc:
        if k not in TOP_KEYS:
            ln, col = doc.key_pos[k]
            errs.add(f"unknown top-level key {k!r}", ln, col, suggest(k, TOP_KEYS))

    fluid = _dataclass_from(Fluid, doc.get("fluid"), "fluid", errs, doc)
    settings = _dataclass_from(Settings, doc.get("simulation"), "simulation", errs, doc)
    settings.max_steps = int(settings.max_steps) if np.isfinite(settings.max_steps) else 1
    circuit = Circuit(str(doc.get("name", os.path.basename(source or "circuit"))), fluid,
                      settings, source, [ln + "\n" for ln in lines])
    circuit.source_files = dict(errs.files)

    comps = doc.get("components")
    if not isinstance(comps, dict) or not comps:
        ln = doc.key_pos.get("components", (1, 1))
        errs.add("'components' must be a mapping of component names to their type and "
                 "parameters", *ln, "e.g.\n      components:\n        pump: {type: fixed_pump, "
                 "displacement: 10 cm^3/rev, speed: 1500 rpm}")
        comps = {}
    for name, spec in comps.items():
        _add_component(circuit, name, spec, comps, errs)

    conns = doc.get("connections", [])
    if not isinstance(conns, list):
        errs.add("'connections' must be a list of port lists", *doc.key_pos.get("connections", (1, 1)))
        conns = []
    for k, item in enumerate(conns):
        line, col = conns.item_pos[k] if isinstance(conns, LList) else (None, None)
        node = None
        if isinstance(item, dict):
            node = item.get("node")
            unknown = [x for x in item if x not in ("node", "ports")]
            if unknown:
                errs.add(f"unknown key {unknown[0]!r} in a connection", line, col,
                         "a connection is [a.port, b.port] or {node: NAME, ports: [...]}")
            item = item.get("ports")
        if not isinstance(item, list) or len(item) < 2:
            errs.add(f"a connection must list at least two ports, got {item!r}", line, col,
                     "write e.g. [pump.outlet, valve.P]")
            continue
        try:
            circuit.connect(*[str(r) for r in item], node=node,
                            location=errs.locate(line, col)[0])
        except ValueError as exc:
            errs.add(str(exc), line, col)

    init = doc.get("initial", {}) or {}
    if not isinstance(init, dict):
        errs.add("'initial' must map 'component.port' to {p: ..} or {x: .., v: ..}",
                 *doc.key_pos.get("initial", (1, 1)))
        init = {}
    units = {"p": "Pa", "x": "any", "v": "any"}
    for ref, vals in init.items():
        line, col = init.key_pos.get(ref, (None, None))
        try:
            cp = circuit.parse_ref(str(ref))
        except ValueError as exc:
            errs.add(str(exc), line, col)
            continue
        if not isinstance(vals, dict):
            errs.add(f"initial values of {ref} must be a mapping like {{p: 10 MPa}}", line, col)
            continue
        out = {}
        for var, v in vals.items():
            if var not in units:
                errs.add(f"unknown initial variable {var!r} for {ref}", line, col,
                         "use p (hydraulic), x and v (mechanical)")
                continue
            try:
                out[var] = to_si(v, units[var])
            except UnitError as exc:
                errs.add(f"initial {var} of {ref}: {exc}", line, col)
        circuit.initial[cp] = out
    circuit.channels = doc.get("channels", {}) or {}
    circuit.calibration = doc.get("calibration", {}) or {}
    errs.raise_if_any(f"cannot load circuit {source or ''}".strip())
    return circuit


def _dataclass_from(cls, spec, section, errs, doc):
    obj = cls()
    if spec is None:
        return obj
    if not isinstance(spec, dict):
        errs.add(f"'{section}' must be a mapping", *doc.key_pos.get(section, (1, 1)))
        return obj
    unread = set()
    for k, v in spec.items():
        line, col = spec.key_pos.get(k, (None, None))
        if k not in cls.UNITS:
            errs.add(f"unknown {section} setting {k!r}", line, col,
                     suggest(k, cls.UNITS) or f"known: {', '.join(cls.UNITS)}")
            continue
        if cls.UNITS[k] == "bool":
            if isinstance(v, bool):
                setattr(obj, k, v)
            else:
                errs.add(f"{section}.{k}: expected true or false, got {v!r}", line, col)
                unread.add(k)
            continue
        try:
            setattr(obj, k, to_si(v, cls.UNITS[k]))
        except UnitError as exc:
            errs.add(f"{section}.{k}: {exc}", line, col)
            unread.add(k)                            # no follow-on fault for it
    for k, msg in obj.faults():
        if k in spec and k not in unread:
            line, col = spec.key_pos.get(k, (None, None))
            errs.add(f"{section}.{k}: {msg}", line, col)
    return obj


def _add_component(circuit: Circuit, name, spec, comps: LDict, errs: Collector) -> None:
    line, col = comps.key_pos.get(name, (None, None))
    if not isinstance(spec, dict):
        errs.add(f"component {name!r} must be a mapping with a 'type' and its parameters",
                 line, col)
        return
    if "." in str(name):
        errs.add(f"component name {name!r} must not contain '.' (it separates component and "
                 "port)", line, col)
        return
    typ = spec.get("type")
    if typ is None:
        errs.add(f"component {name!r} has no 'type'", line, col,
                 f"known types: {', '.join(sorted(REGISTRY))}")
        return
    if not isinstance(typ, str):
        tl, tc = spec.value_pos.get("type", (line, col))
        errs.add(f"the type of {name!r} must be a type name, got {typ!r}", tl, tc,
                 f"known types: {', '.join(sorted(REGISTRY))}")
        return
    if typ not in REGISTRY:
        tl, tc = spec.value_pos.get("type", (line, col))
        errs.add(f"unknown component type {typ!r} for {name!r}", tl, tc,
                 suggest(typ, REGISTRY) or f"known types: {', '.join(sorted(REGISTRY))}")
        return
    cls = REGISTRY[typ]
    values = {k: v for k, v in spec.items() if k != "type"}
    comp = cls.__new__(cls)
    comp.name = str(name)
    comp.values = {}
    comp.raw = dict(values)
    faults = comp.set_values(values)
    if not faults:
        src = getattr(spec, "src", None) or circuit.source
        base = os.path.dirname(os.path.abspath(src)) if src else None
        comp.base_dir = base          # files it names are read from the file that declares it
        faults = comp.bind(base)
    for key, msg in faults:
        kl, kc = spec.key_pos.get(key, (line, col))
        hint = None
        if msg.startswith("unknown parameter"):
            hint = suggest(key, [p.name for p in cls.params]) or \
                f"parameters of {typ}: {', '.join(p.name for p in cls.params)}"
        elif msg.startswith("missing required"):
            p = cls.param(key)
            hint = f"add e.g. '{key}: <{describe(p.unit)}>' to {name!r}"
        errs.add(f"{typ} {name!r}: {msg}", kl, kc, hint)
    if not faults:
        circuit.add(comp, errs.locate(line, col)[0])
    else:
        # keep a placeholder so connections to it do not add follow-on errors
        circuit.graph.add_node(comp.name, component=comp)
        circuit.locations[comp.name] = errs.locate(line, col)[0]

"""Simulate a circuit driven by a field log and compare it with the log.

The circuit's ``channels:`` section says which log columns drive the model and
which simulated traces are compared with which columns::

    channels:
      drive:                      # log column: signal source it replaces
        x_cmd: setpoint
        force: {source: load_cell, delay: 2 ms, gain: 0.1}   # played late, scaled
      compare:                    # log column: trace ('-trace' negates)
        x_meas: sensor.out
        boom_cyl.p_cap: {trace: boom_cyl.p_cap, offset: 0, gain: 1, lag: 20 ms}
      pressures: gauge            # compared [Pa] traces lose fluid.p_atm (logs are gauge)

The simulation is interpolated onto the log's time base (never the other way
round) and every compared channel gets R, RMSE, NRMSE (RMSE / measured range),
the largest absolute error and when it occurs, and the mean error (bias),
over the whole log and per marked phase.
"""
from __future__ import annotations

import math
import os
import time as _time
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from hydrasim.circuit import Circuit
from hydrasim.components.sources import Table
from hydrasim.errors import Diagnostic, HydrasimError, Location, suggest
from hydrasim.fielddata import Log, meta_path, phases as log_phases
from hydrasim.result import Result


@dataclass
class Channel:
    column: str
    trace: str
    gain: float = 1.0
    offset: float = 0.0
    sign: float = 1.0
    lag: float = 0.0            # [s] first-order sensor lag of the reading


@dataclass
class Drive:
    """A log column playing a signal source: late by ``delay`` [s], scaled by ``gain``."""
    source: str
    delay: float = 0.0
    gain: float = 1.0


@dataclass
class Metrics:
    """Agreement of one simulated channel with its measurement."""
    channel: str
    unit: str
    phase: str
    n: int
    r: float
    rmse: float
    nrmse: float
    max_error: float
    t_max_error: float
    bias: float

    def row(self) -> dict:
        return {"channel": self.channel, "phase": self.phase, "unit": self.unit, "n": self.n,
                "R": self.r, "RMSE": self.rmse, "NRMSE": self.nrmse,
                "max_error": self.max_error, "t_max_error": self.t_max_error, "bias": self.bias}


@dataclass
class Comparison:
    """Everything ``hydrasim compare`` reports."""
    log: Log
    result: Result
    t: np.ndarray                                   # log time base, from 0
    simulated: dict[str, np.ndarray]
    measured: dict[str, np.ndarray]
    units: dict[str, str]
    metrics: list[Metrics]
    timing: dict[str, float] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)


def _same_dimension(a: str, b: str) -> bool:
    from hydrasim.units import ureg
    norm = {"1": "dimensionless", "": "dimensionless"}
    try:
        return ureg.Quantity(1, norm.get(a, a)).dimensionality == \
            ureg.Quantity(1, norm.get(b, b)).dimensionality
    except Exception:
        return a == b


def _si(spec: dict, key: str, unit: str, default: float, what: str, where) -> float:
    from hydrasim.units import UnitError, to_si
    if key not in spec:
        return default
    try:
        return float(to_si(spec[key], unit))
    except (UnitError, TypeError, ValueError) as exc:
        raise HydrasimError([Diagnostic(f"{what}: {key} {spec[key]!r}: {exc}", where)]) from None


def _options(spec: dict, allowed: list[str], what: str, where) -> None:
    bad = [k for k in spec if k not in allowed]
    if bad:
        raise HydrasimError([Diagnostic(f"{what}: unknown key {bad[0]!r} (it takes "
                                        f"{', '.join(allowed)})", where,
                                        suggest(str(bad[0]), allowed))])


def first_order_lag(t, y, tau):
    """A sensor with time constant tau [s] reading y(t): exact for y linear
    between samples (the response to each ramp segment)."""
    return _lag(np.asarray(t, float), np.asarray(y, float), float(tau))


@njit(cache=True)
def _lag(t, y, tau):
    out = np.empty_like(y)
    out[0] = y[0]
    for k in range(1, len(y)):
        dt = t[k] - t[k - 1]
        a = math.exp(-dt / tau)
        b = 1.0 - (tau / dt) * (1.0 - a)          # weight of the segment's end value
        out[k] = a * out[k - 1] + (1 - a - b) * y[k - 1] + b * y[k]
    return out


def channel_map(circuit: Circuit) -> tuple[dict[str, Drive], list[Channel], str]:
    """(drive {column: Drive}, compare channels, pressure reference)."""
    ch = circuit.channels or {}
    where = Location(circuit.source)
    if not isinstance(ch, dict):
        raise HydrasimError([Diagnostic("'channels' must be a mapping with 'drive' and "
                                        "'compare'", where)])
    keys = ["drive", "compare", "pressures", "groups", "initial"]
    unknown = [k for k in ch if k not in keys]
    if unknown:
        raise HydrasimError([Diagnostic(f"unknown key {unknown[0]!r} in channels", where,
                                        suggest(unknown[0], keys))])
    drive = {}
    for col, spec in (ch.get("drive") or {}).items():
        what = f"channels.drive.{col}"
        if isinstance(spec, dict):
            _options(spec, ["source", "delay", "gain"], what, where)
            if "source" not in spec:
                raise HydrasimError([Diagnostic(f"{what}: name the signal source it plays "
                                                "(source: COMPONENT)", where)])
            drive[str(col)] = Drive(str(spec["source"]), _si(spec, "delay", "s", 0.0, what, where),
                                    _si(spec, "gain", "1", 1.0, what, where))
        else:
            drive[str(col)] = Drive(str(spec))
    compare = []
    for col, spec in (ch.get("compare") or {}).items():
        if isinstance(spec, dict):
            what = f"channels.compare.{col}"
            _options(spec, ["trace", "gain", "offset", "lag"], what, where)
            trace = str(spec.get("trace", ""))
            c = Channel(str(col), trace, float(spec.get("gain", 1.0)),
                        float(spec.get("offset", 0.0)), lag=_si(spec, "lag", "s", 0.0, what, where))
        else:
            c = Channel(str(col), str(spec))
        if c.trace.startswith("-"):
            c.sign, c.trace = -1.0, c.trace[1:].strip()
        compare.append(c)
    ref = str(ch.get("pressures", "absolute"))
    if ref not in ("absolute", "gauge"):
        raise HydrasimError([Diagnostic(f"channels.pressures must be 'absolute' or 'gauge', "
                                        f"got {ref!r}", where)])
    if not compare:
        raise HydrasimError([Diagnostic("the circuit's channels.compare lists no channel to "
                                        "compare with the log", where,
                                        "add e.g.\n      channels:\n        compare:\n"
                                        "          x_meas: sensor.out")])
    return drive, compare, ref


def set_reading(circuit: Circuit, column: str, key: str, value: float) -> float:
    """Set a compared channel's reading (``key``: lag [s], gain, offset) in
    ``circuit.channels`` (in memory, the channel spec turned into a mapping if
    it was a trace name); returns the value it had (SI)."""
    old = getattr(next(c for c in channel_map(circuit)[1] if c.column == column), key)
    compare = circuit.channels["compare"]
    spec = compare[column]
    spec = dict(spec) if isinstance(spec, dict) else {"trace": spec}
    spec[key] = value
    compare[column] = spec
    return old


def apply_drive(circuit: Circuit, log: Log, drive: dict[str, Drive]) -> None:
    """Replace each driven source by a table of its log column (time from 0,
    played ``delay`` late and scaled by ``gain``)."""
    t = log.t - log.t[0]
    problems = []
    for col, d in drive.items():
        comp = d.source
        if comp not in circuit.graph:
            problems.append(Diagnostic(f"channels.drive: no component {comp!r} for log column "
                                       f"{col!r}", Location(circuit.source),
                                       suggest(comp, circuit.graph.nodes)))
            continue
        if col not in log:
            problems.append(Diagnostic(
                f"log {log.path} has no column {col!r} (channels.drive needs it for {comp}); "
                f"columns present: {', '.join(log.columns)}", Location(log.path, 1),
                suggest(col, log.columns)))
            continue
        old = circuit.component(comp)
        if [p.name for p in old.ports] != ["out"]:
            problems.append(Diagnostic(f"channels.drive: {comp!r} ({old.type_name}) is not a "
                                       "signal source; drive a source with one 'out' port",
                                       circuit.locations.get(comp, Location(circuit.source))))
            continue
        y = log.column(col)
        ok = ~np.isnan(y)
        circuit.graph.nodes[comp]["component"] = Table.from_arrays(comp, t[ok] + d.delay,
                                                                   d.gain * y[ok])
    if problems:
        raise HydrasimError(problems, title="cannot drive the circuit from the log")


def apply_initial(circuit: Circuit, log: Log, ref: str) -> None:
    """Set parameters from the first sample of log columns
    (``channels.initial: {component.param: column}``); a pressure parameter
    read from a gauge log gets the atmosphere added."""
    spec = (circuit.channels or {}).get("initial") or {}
    problems = []
    for target, col in spec.items():
        comp, _, param = str(target).rpartition(".")
        if comp not in circuit.graph:
            problems.append(Diagnostic(f"channels.initial: no component {comp!r}",
                                       Location(circuit.source), suggest(comp, circuit.graph.nodes)))
            continue
        c = circuit.component(comp)
        names = [p.name for p in c.params]
        if param not in names:
            problems.append(Diagnostic(f"channels.initial: {comp} ({c.type_name}) has no "
                                       f"parameter {param!r}", Location(circuit.source),
                                       suggest(param, names)))
            continue
        if col not in log:
            problems.append(Diagnostic(f"log {log.path} has no column {col!r} (channels.initial "
                                       f"needs it for {target}); columns present: "
                                       f"{', '.join(log.columns)}", Location(log.path, 1),
                                       suggest(col, log.columns)))
            continue
        y = log.column(col)
        v = float(y[np.flatnonzero(np.isfinite(y))[0]])
        if c.param(param).unit == "Pa" and ref == "gauge":
            v += circuit.fluid.p_atm
        c.values[param] = v
    if problems:
        raise HydrasimError(problems, title="cannot set initial values from the log")
    base = os.path.dirname(os.path.abspath(circuit.source)) if circuit.source else None
    touched = {str(t).rpartition(".")[0] for t in spec}
    for name in sorted(touched):
        c = circuit.component(name)
        faults = c.validate() + c.bind(getattr(c, "base_dir", base))
        if faults:
            raise HydrasimError([Diagnostic(f"{name}: {faults[0][1]} (set from the log's first "
                                            "sample by channels.initial)", Location(log.path, 2))])


def log_terrain(log: Log) -> tuple[np.ndarray, np.ndarray] | None:
    """The terrain the log's meta records (``terrain_before_m.points_x_z``,
    machine frame, [m]), or None when it records none."""
    terrain = (log.meta or {}).get("terrain_before_m")
    if not terrain:
        return None
    where = Location(meta_path(log.path or "log"))
    pts = terrain.get("points_x_z") if isinstance(terrain, dict) else None
    try:
        arr = np.array(pts, float)
        ok = arr.ndim == 2 and arr.shape[1] == 2 and len(arr) >= 2 and np.all(np.isfinite(arr))
    except (TypeError, ValueError):
        ok = False
    if not ok or np.any(np.diff(arr[:, 0]) <= 0):
        raise HydrasimError([Diagnostic(
            "terrain_before_m.points_x_z must be a list of at least two [x, z] points [m] "
            f"with x increasing; found {pts!r}", where,
            "write it as points_x_z: [[-2.0, 0.0], [14.0, 0.0]]")])
    return arr[:, 0], arr[:, 1]


def apply_terrain(circuit: Circuit, log: Log) -> list[str]:
    """Give every soil model of the circuit the terrain the log was dug in (its
    meta's ``terrain_before_m``): the same machine works a level site one day
    and stands at a pit's edge the next, and a circuit holds one terrain.
    Returns a note per soil model changed."""
    found = log_terrain(log)
    if found is None:
        return []
    tx, tz = found
    notes = []
    for name, c in circuit.components.items():
        if c.type_name != "fee_soil":
            continue
        if np.array_equal(np.asarray(c["terrain_x"], float), tx) and \
                np.array_equal(np.asarray(c["terrain_z"], float), tz):
            continue
        c.values["terrain_x"], c.values["terrain_z"] = tx.copy(), tz.copy()
        notes.append(f"{name}: terrain from the log's meta ({len(tx)} points, "
                     f"z {tz.min():.2f} .. {tz.max():.2f} m)")
    return notes


def apply_soil(circuit: Circuit, log: Log) -> list[str]:
    """Make present the soil the log was dug in. A ``fee_soil`` with a
    ``soil_name`` is present (1) when that name is the soil type the log's meta
    names (``hydrasim.soil.soil_types.soil_type``: ``soil: sandy loam, moist``
    is ``sandy loam``) and absent (0) otherwise; the models without a name are
    present when no named model is for the log's soil (they serve any other
    soil) and absent when one is. A log that names no soil runs every model as
    the circuit declares it. A log naming a soil that no model is for, where
    every model is named, is an error (the run would dig in no soil). Returns a
    note per soil model changed."""
    from hydrasim.components.base import convert
    from hydrasim.soil.soil_types import soil_kind, soil_type
    soils = {n: c for n, c in circuit.components.items() if c.type_name == "fee_soil"}
    named = {n: soil_kind(c["soil_name"]) for n, c in soils.items() if soil_kind(c["soil_name"])}
    if not named:
        return []
    want = soil_type(log)
    match = {n for n, kind in named.items() if kind == want}
    if want is not None and not match and len(named) == len(soils):
        raise HydrasimError([Diagnostic(
            f"log {log.name} is dug in {want!r} (its meta's soil), but the circuit's soil "
            f"models are for {', '.join(repr(v) for v in named.values())}",
            Location(meta_path(log.path)),
            "add a fee_soil with that soil_name, or one without a soil_name for any soil")],
            title="no soil for this log")
    notes = []
    for name, c in soils.items():
        if want is None:            # as declared
            present = float(convert(c.param("present"), c.raw.get("present", 1.0)))
        else:
            present = 1.0 if name in match or (not match and name not in named) else 0.0
        if c["present"] != present:
            c.values["present"] = present
            said = f"{want} in the log's meta" if want else "the log names no soil"
            notes.append(f"{name}: {'present' if present else 'absent'} ({said})")
    return notes


def metrics(t, sim, meas, channel, unit, phase="all") -> Metrics:
    ok = np.isfinite(sim) & np.isfinite(meas)
    s, m, tt = sim[ok], meas[ok], t[ok]
    n = int(ok.sum())
    if n < 2:
        return Metrics(channel, unit, phase, n, *([math.nan] * 6))
    err = s - m
    rmse = float(np.sqrt(np.mean(err ** 2)))
    span = float(np.ptp(m))
    r = float(np.corrcoef(s, m)[0, 1]) if np.std(s) > 0 and np.std(m) > 0 else math.nan
    k = int(np.argmax(np.abs(err)))
    return Metrics(channel, unit, phase, n, r, rmse, rmse / span if span > 0 else math.nan,
                   float(abs(err[k])), float(tt[k]), float(np.mean(err)))


def dig_phases(circuit: Circuit, log: Log, t) -> list[tuple[str, np.ndarray]]:
    """For an excavator with a measured terrain (meta ``terrain_before_m``):
    'in soil' where the tooth tip, placed by the logged joint angles, is below
    the terrain, 'free' elsewhere. Nothing when the log never digs."""
    found = log_terrain(log)
    cols = [f"{j}.angle" for j in ("boom", "arm", "bucket")]
    if found is None or not all(c in log for c in cols):
        return []
    lk = next((c.linkage for c in circuit.components.values()
               if getattr(c, "linkage", None) is not None), None)
    if lk is None:
        return []
    px, pz = found
    q = np.column_stack([log.column(c) for c in cols])
    below = np.zeros(len(t), bool)
    for k in range(len(t)):
        if np.all(np.isfinite(q[k])):
            x, z = lk.tip(q[k])[0]
            below[k] = z < np.interp(x, px, pz) - 1e-3
    if not below.any():
        return []
    return [("in soil", below), ("free", ~below)]


def replay_log(cmp: Comparison) -> Log:
    """A comparison's replay as a log of its own: the compared channels as
    simulated (read as the channels read them), every other column (the
    commands) as logged, on the log's time base."""
    log = cmp.log
    t = np.asarray(cmp.t, float) + log.t[0]
    cols = {k: np.interp(t, log.t, log.column(k)) for k in log.columns if k not in cmp.simulated}
    cols.update({k: np.asarray(v, float) for k, v in cmp.simulated.items()})
    return Log(f"{log.name} (replayed)", log.path, t, cols, dict(log.units),
               dict(log.raw_units), dict(log.meta))


def compare(circuit: Circuit, log: Log, progress=None, solver=None,
            extra_phases: list[tuple[str, float, float]] | None = None) -> Comparison:
    """Drive ``circuit`` with ``log``, simulate its duration and compare."""
    import hydrasim
    timing = {}
    drive, channels, ref = channel_map(circuit)
    apply_drive(circuit, log, drive)
    apply_initial(circuit, log, ref)
    terrain_notes = apply_terrain(circuit, log) + apply_soil(circuit, log)
    missing = [c.column for c in channels if c.column not in log]
    if missing:
        raise HydrasimError([Diagnostic(
            f"log {log.path} has no column {m!r} (channels.compare); columns present: "
            f"{', '.join(log.columns)}", Location(log.path, 1), suggest(m, log.columns))
            for m in missing], title="cannot compare")
    t = log.t - log.t[0]
    t0 = _time.perf_counter()
    result = hydrasim.simulate(circuit, t_end=float(t[-1]), output_step=log.dt,
                               progress=progress, solver=solver)
    timing["solve"] = _time.perf_counter() - t0
    sim, meas, units = {}, {}, {}
    notes = list(terrain_notes)
    bad_units = []
    for c in channels:
        try:
            trace = result[c.trace]
        except KeyError as exc:
            raise HydrasimError([Diagnostic(f"channels.compare: {exc.args[0]}",
                                            Location(circuit.source))]) from None
        unit = result.unit(c.trace)
        y = c.sign * c.gain * np.interp(t, result.t, trace) + c.offset
        if ref == "gauge" and unit == "Pa":
            y = y - circuit.fluid.p_atm
        if c.lag > 0:
            y = first_order_lag(t, y, c.lag)
        log_unit = log.units.get(c.column)
        if log_unit is not None and not _same_dimension(log_unit, unit):
            bad_units.append(Diagnostic(
                f"log column {c.column!r} is in [{log.raw_units.get(c.column)}] "
                f"({log_unit} in SI) but the trace {c.trace} it is compared with is in [{unit}]",
                Location(log.path, 1), "fix the unit in the log header or the channels.compare "
                "entry"))
            continue
        sim[c.column] = y
        meas[c.column] = log.column(c.column)
        units[c.column] = unit
        if log.missing.get(c.column):
            notes.append(f"{c.column}: {log.missing[c.column]} samples missing in the log, "
                         "left out of the metrics")
    if bad_units:
        raise HydrasimError(bad_units, title="cannot compare")
    masks = [(name, (t >= a) & (t <= b)) for name, a, b in log_phases(log) + list(extra_phases or [])]
    masks += dig_phases(circuit, log, t)
    rows = []
    for col in sim:
        rows.append(metrics(t, sim[col], meas[col], col, units[col]))
        for name, m in masks:
            rows.append(metrics(t[m], sim[col][m], meas[col][m], col, units[col], name))
    return Comparison(log, result, t, sim, meas, units, rows, timing, notes)

"""Simulate a circuit driven by a field log and compare it with the log.

The circuit's ``channels:`` section says which log columns drive the model and
which simulated traces are compared with which columns::

    channels:
      drive:                      # log column: signal source it replaces
        x_cmd: setpoint
      compare:                    # log column: trace ('-trace' negates)
        x_meas: sensor.out
        boom_cyl.p_cap: {trace: boom_cyl.p_cap, offset: 0, gain: 1}
      pressures: gauge            # compared [Pa] traces lose fluid.p_atm (logs are gauge)

The simulation is interpolated onto the log's time base (never the other way
round) and every compared channel gets R, RMSE, NRMSE (RMSE / measured range),
the largest absolute error and when it occurs, and the mean error (bias),
over the whole log and per marked phase.
"""
from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field

import numpy as np

from hydrasim.circuit import Circuit
from hydrasim.components.sources import Table
from hydrasim.errors import Diagnostic, HydrasimError, Location, suggest
from hydrasim.fielddata import Log, phases as log_phases
from hydrasim.result import Result


@dataclass
class Channel:
    column: str
    trace: str
    gain: float = 1.0
    offset: float = 0.0
    sign: float = 1.0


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


def channel_map(circuit: Circuit) -> tuple[dict[str, str], list[Channel], str]:
    """(drive {column: component}, compare channels, pressure reference)."""
    ch = circuit.channels or {}
    where = Location(circuit.source)
    if not isinstance(ch, dict):
        raise HydrasimError([Diagnostic("'channels' must be a mapping with 'drive' and "
                                        "'compare'", where)])
    unknown = [k for k in ch if k not in ("drive", "compare", "pressures", "groups")]
    if unknown:
        raise HydrasimError([Diagnostic(f"unknown key {unknown[0]!r} in channels", where,
                                        suggest(unknown[0], ["drive", "compare", "pressures",
                                                             "groups"]))])
    drive = {str(k): str(v) for k, v in (ch.get("drive") or {}).items()}
    compare = []
    for col, spec in (ch.get("compare") or {}).items():
        if isinstance(spec, dict):
            trace = str(spec.get("trace", ""))
            c = Channel(str(col), trace, float(spec.get("gain", 1.0)), float(spec.get("offset", 0.0)))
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


def apply_drive(circuit: Circuit, log: Log, drive: dict[str, str]) -> None:
    """Replace each driven source by a table of its log column (time from 0)."""
    t = log.t - log.t[0]
    problems = []
    for col, comp in drive.items():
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
        circuit.graph.nodes[comp]["component"] = Table.from_arrays(comp, t[ok], y[ok])
    if problems:
        raise HydrasimError(problems, title="cannot drive the circuit from the log")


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


def compare(circuit: Circuit, log: Log, progress=None, solver=None,
            extra_phases: list[tuple[str, float, float]] | None = None) -> Comparison:
    """Drive ``circuit`` with ``log``, simulate its duration and compare."""
    import hydrasim
    timing = {}
    drive, channels, ref = channel_map(circuit)
    apply_drive(circuit, log, drive)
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
    notes = []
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
        sim[c.column] = y
        meas[c.column] = log.column(c.column)
        units[c.column] = log.units.get(c.column, unit)
        if log.units.get(c.column) not in (None, unit) and not (unit == "1"):
            notes.append(f"{c.column}: log unit [{log.units[c.column]}] vs trace "
                         f"{c.trace} [{unit}]")
        if log.missing.get(c.column):
            notes.append(f"{c.column}: {log.missing[c.column]} samples missing in the log, "
                         "left out of the metrics")
    ph = log_phases(log) + list(extra_phases or [])
    rows = []
    for col in sim:
        rows.append(metrics(t, sim[col], meas[col], col, units[col]))
        for name, a, b in ph:
            m = (t >= a - t[0] * 0) & (t <= b)
            rows.append(metrics(t[m], sim[col][m], meas[col][m], col, units[col], name))
    return Comparison(log, result, t, sim, meas, units, rows, timing, notes)

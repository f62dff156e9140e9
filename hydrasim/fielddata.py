"""Field logs: a CSV with ``signal [unit]`` headers plus ``NAME.meta.yaml``.

``read_log(path)`` checks everything a measured file can get wrong and says so
with the file and line: the delimiter, headers without units, units pint does
not know or that do not fit the signal, rows of the wrong length, text where a
number belongs, time that repeats or runs backwards, NaNs in time, a single
row, an empty or binary file. Columns are converted to SI on load.

Gaps: NaN cells inside a column are filled by linear interpolation when the gap
is at most ``max_gap`` seconds (default 0.1 s); longer gaps and NaNs at the
ends stay NaN and are left out of every metric (the report says how many).
Pauses in time (a step over 5x the median) are listed in ``Log.time_gaps``.
"""
from __future__ import annotations

import csv
import math
import io
import os
import re
from dataclasses import dataclass, field

import numpy as np
import yaml

from hydrasim.errors import Collector, Diagnostic, HydrasimError, Location, suggest
from hydrasim.units import ureg

HEADER = re.compile(r"^\s*(?P<name>[^\[\]]+?)\s*\[(?P<unit>[^\[\]]*)\]\s*$")
MAX_BYTES = 512 * 1024 * 1024


@dataclass
class Log:
    """A measured log in SI units on its own time base."""
    name: str
    path: str
    t: np.ndarray
    columns: dict[str, np.ndarray]
    units: dict[str, str]                 # SI unit of each column after conversion
    raw_units: dict[str, str]             # as written in the header
    meta: dict = field(default_factory=dict)
    filled: dict[str, int] = field(default_factory=dict)    # samples filled per column
    missing: dict[str, int] = field(default_factory=dict)   # samples left NaN per column
    time_gaps: list[tuple[float, float]] = field(default_factory=list)

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])

    @property
    def dt(self) -> float:
        """The median sample step [s] (kept while ``t`` is the same array of the
        same ends: a diagnosis asks for it some 45,000 times)."""
        key = (id(self.t), self.t.size, float(self.t[0]), float(self.t[-1]))
        cached = self.__dict__.get("_dt")
        if cached is None or cached[0] != key:
            cached = (key, float(np.median(np.diff(self.t))))
            self.__dict__["_dt"] = cached
        return cached[1]

    def __contains__(self, name: str) -> bool:
        return name in self.columns

    def column(self, name: str, where: str | None = None) -> np.ndarray:
        """A column by name; a missing one is an error listing what is there."""
        if name not in self.columns:
            hint = suggest(name, self.columns)
            msg = (f"log {self.path} has no column {name!r}" + (f" (needed by {where})" if where else "")
                   + f"; columns present: {', '.join(self.columns)}")
            raise HydrasimError([Diagnostic(msg, Location(self.path, 1), hint)])
        return self.columns[name]


def _si_factor(unit: str) -> tuple[float, float, str]:
    """(scale, offset, SI unit text) so that SI = scale * value + offset."""
    text = unit.strip()
    if text in ("", "1", "-"):
        return 1.0, 0.0, "1"
    q = ureg.Quantity(1.0, text)
    base = q.to_base_units()
    zero = ureg.Quantity(0.0, text).to_base_units().magnitude       # offsets (degC)
    si = f"{base.units:~}".replace(" ", "") or "1"
    si = {"kg/m/s**2": "Pa", "kg/m/s²": "Pa", "kg*m/s**2": "N", "m**3/s": "m^3/s",
          "m/s": "m/s", "1/s": "1/s", "": "1", "rad": "rad"}.get(si, si.replace("**", "^"))
    return float(base.magnitude - zero), float(zero), si


def meta_path(path) -> str:
    """The meta file beside a log: ``NAME.csv`` -> ``NAME.meta.yaml``."""
    return re.sub(r"\.csv$", "", str(path)) + ".meta.yaml"


def read_log(path, max_gap: float = 0.1, time_column: str = "time") -> Log:
    """Read and check a field log (see the module docstring)."""
    path = os.fspath(path)
    loc = Location(path)
    try:
        size = os.path.getsize(path)
    except OSError as exc:
        raise HydrasimError([Diagnostic(f"cannot read log: {exc.strerror}", loc)]) from None
    if size == 0:
        raise HydrasimError([Diagnostic("the log file is empty", loc,
                                        "a log starts with a header line 'time [s],...'")])
    if size > MAX_BYTES:
        raise HydrasimError([Diagnostic(f"log is {size / 2**20:.0f} MiB, over the "
                                        f"{MAX_BYTES // 2**20} MiB limit", loc)])
    with open(path, "rb") as f:
        raw = f.read()
    if b"\x00" in raw[:65536]:
        raise HydrasimError([Diagnostic("this is a binary file, not a CSV log", loc)])
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise HydrasimError([Diagnostic(f"not UTF-8 text (byte {exc.start})", loc)]) from None
    lines = text.splitlines()
    errs = Collector(lines, path)
    # skip leading comment lines (provenance headers written by hydrasim)
    first = 0
    while first < len(lines) and (lines[first].startswith("#") or not lines[first].strip()):
        first += 1
    if first >= len(lines):
        errs.add("the log has no header line", 1, None, "the first line must be 'time [s],...'")
        errs.raise_if_any("cannot read log")
    head_line = lines[first]
    if "," not in head_line:
        for d, name in ((";", "semicolons"), ("\t", "tabs"), (" ", "spaces")):
            if d in head_line.strip():
                errs.add(f"the header is separated by {name}, but logs are comma separated",
                         first + 1, None, "export the file with ',' as the delimiter "
                         "(and '.' as the decimal mark)")
                break
        else:
            if len(lines) - first < 2:
                pass
            else:
                errs.add("the header has a single column; a log needs time and signals",
                         first + 1, None)
        errs.raise_if_any("cannot read log")
    reader = csv.reader(io.StringIO("\n".join(lines[first:])))
    rows = list(reader)
    header = rows[0]
    names, scales, offsets, si_units, raw_units = [], [], [], [], []
    for k, h in enumerate(header):
        m = HEADER.match(h)
        col = sum(len(x) + 1 for x in header[:k]) + 1
        if not m:
            errs.add(f"column {k + 1} header {h.strip()!r} has no unit: columns are named "
                     "'signal [unit]'", first + 1, col, f"e.g. '{h.strip()} [Pa]' or "
                     f"'{h.strip()} [1]' for a pure number")
            names.append(h.strip())
            scales.append(1.0)
            offsets.append(0.0)
            si_units.append("1")
            raw_units.append("")
            continue
        name, unit = m.group("name").strip(), m.group("unit").strip()
        if name in names:
            errs.add(f"column {name!r} appears twice", first + 1, col)
        try:
            sc, off, si = _si_factor(unit)
        except Exception:
            errs.add(f"column {name!r}: unknown unit [{unit}]", first + 1, col,
                     "use SI or a unit pint knows, e.g. [Pa], [bar], [mm], [deg], [1]")
            sc, off, si = 1.0, 0.0, "1"
        names.append(name)
        scales.append(sc)
        offsets.append(off)
        si_units.append(si)
        raw_units.append(unit)
    if names and names[0] != time_column:
        errs.add(f"the first column must be '{time_column} [s]', found {header[0].strip()!r}",
                 first + 1, 1)
    elif si_units and si_units[0] != "s":
        errs.add(f"time is in [{raw_units[0]}], which is not a time unit", first + 1, 1,
                 "use [s] or [ms]")
    errs.raise_if_any("cannot read log")
    body = rows[1:]
    ncol = len(names)
    data = np.full((len(body), ncol), np.nan)
    bad_cells = 0
    for r, row in enumerate(body):
        line = first + 2 + r
        if not row or all(not c.strip() for c in row):
            data[r, 0] = np.nan
            continue
        if len(row) != ncol:
            errs.add(f"row has {len(row)} values, the header has {ncol}", line, None)
            continue
        for c, cell in enumerate(row):
            cell = cell.strip()
            if cell == "" or cell.lower() in ("nan", "na", "null"):
                continue
            try:
                data[r, c] = v = float(cell)
                if math.isinf(v):
                    raise OverflowError
            except OverflowError:
                if bad_cells < 5:
                    errs.add(f"{names[c]!r}: {cell!r} is not a finite number (a logger's "
                             "overflow mark?)", line, None,
                             "leave the cell empty (or NaN) for a missing sample")
                bad_cells += 1
            except ValueError:
                if bad_cells < 5:
                    hint = "use '.' as the decimal mark" if re.fullmatch(r"-?\d+,\d+", cell) else None
                    errs.add(f"{names[c]!r}: {cell!r} is not a number", line, None, hint)
                bad_cells += 1
        if len(errs.items) > 20:
            break
    errs.raise_if_any("cannot read log")
    keep = ~np.all(np.isnan(data), axis=1)
    lineno = np.arange(len(body))[keep] + first + 2
    data = data[keep]
    if len(data) < 2:
        errs.add(f"the log has {len(data)} data row(s); at least two are needed", first + 2)
        errs.raise_if_any("cannot read log")
    with np.errstate(over="ignore"):
        data = data * np.array(scales) + np.array(offsets)
    for c in np.flatnonzero(np.isinf(data).any(axis=0))[:5]:
        r = int(np.flatnonzero(np.isinf(data[:, c]))[0])
        errs.add(f"{names[c]!r}: the value on this line overflows when converted to SI "
                 f"from [{raw_units[c]}]", int(lineno[r]), None, "check the value and its unit")
    errs.raise_if_any("cannot read log")
    t = data[:, 0]
    nan_t = np.flatnonzero(np.isnan(t))
    for i in nan_t[:5]:
        errs.add("time is missing (NaN)", int(lineno[i]), 1)
    if nan_t.size == 0:
        dt = np.diff(t)
        for i in np.flatnonzero(dt <= 0)[:5]:
            what = "repeats" if dt[i] == 0 else "runs backwards"
            errs.add(f"time {what}: {t[i + 1]:g} s after {t[i]:g} s (time must increase "
                     "strictly)", int(lineno[i + 1]), 1)
    errs.raise_if_any("cannot read log")
    log = Log(os.path.splitext(os.path.basename(path))[0], path, t, {}, {}, {})
    med = float(np.median(np.diff(t)))
    for i in np.flatnonzero(np.diff(t) > 5 * med):
        log.time_gaps.append((float(t[i]), float(t[i + 1])))
    for c in range(1, ncol):
        y = data[:, c].copy()
        nan = np.isnan(y)
        if nan.any():
            filled = _fill_gaps(t, y, max_gap)
            log.filled[names[c]] = int(nan.sum() - np.isnan(filled).sum())
            log.missing[names[c]] = int(np.isnan(filled).sum())
            if np.all(np.isnan(filled)):
                raise HydrasimError([Diagnostic(f"column {names[c]!r} holds no numbers",
                                                Location(path, first + 1))])
            y = filled
        log.columns[names[c]] = y
        log.units[names[c]] = si_units[c]
        log.raw_units[names[c]] = raw_units[c]
    meta = meta_path(path)
    if os.path.exists(meta):
        try:
            with open(meta) as f:
                log.meta = yaml.safe_load(f) or {}
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            raise HydrasimError([Diagnostic(f"meta file is not valid YAML: {exc}",
                                            Location(meta, mark.line + 1 if mark else None))]) from None
        if not isinstance(log.meta, dict):
            raise HydrasimError([Diagnostic("meta file must be a YAML mapping",
                                            Location(meta, 1))])
    return log


def _fill_gaps(t, y, max_gap):
    """Linear interpolation over interior NaN runs no longer than max_gap [s]."""
    out = y.copy()
    nan = np.isnan(y)
    idx = np.flatnonzero(nan)
    if idx.size == 0:
        return out
    runs = np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1)
    for run in runs:
        a, b = run[0] - 1, run[-1] + 1
        if a < 0 or b >= len(y):
            continue
        if t[b] - t[a] > max_gap + 1e-12:
            continue
        out[run] = np.interp(t[run], [t[a], t[b]], [y[a], y[b]])
    return out


def phases(log: Log) -> list[tuple[str, float, float]]:
    """Phases marked in the meta file: ``phases: [{name, start, end}]`` [s]."""
    out = []
    for p in log.meta.get("phases", []) or []:
        try:
            out.append((str(p["name"]), float(p["start"]), float(p["end"])))
        except (KeyError, TypeError, ValueError):
            raise HydrasimError([Diagnostic(f"phase {p!r} needs name, start and end [s]",
                                            Location(log.path))]) from None
    return out



"""Simulation results: named traces in SI with units, CSV export with a
provenance header."""
from __future__ import annotations

import csv
import datetime as _dt
import hashlib
import io
import os
import tempfile

import numpy as np

from hydrasim.errors import suggest


class Result:
    """Named traces on a common time base.

    ``result["cyl.p_cap"]`` is an array [Pa]; ``result.unit("cyl.p_cap")``
    gives ``"Pa"``; ``result.names`` lists every trace; ``result.t`` is time [s].
    """

    def __init__(self, t, traces: dict[str, np.ndarray] | None = None,
                 units: dict[str, str] | None = None, stats: dict | None = None,
                 provenance: dict | None = None, states=None):
        self.t = np.asarray(t)
        self._traces = dict(traces or {})
        self._units = dict(units or {})
        self.stats = stats or {}
        self.provenance = provenance or {}
        # states = (y, yp, {name: ("y"|"w", column)}, compute_w): traces that are
        # component outputs are computed from the states on first access
        self._index: dict[str, tuple[str, int]] = {}
        self._y = self._yp = self._w = None
        self._compute_w = None
        if states is not None:
            self._y, self._yp, self._index, self._compute_w = states

    @property
    def names(self) -> list[str]:
        return list(self._traces) + [n for n in self._index if n not in self._traces]

    def __contains__(self, name: str) -> bool:
        return name in self._traces or name in self._index

    def __getitem__(self, name: str) -> np.ndarray:
        if name in ("t", "time"):
            return self.t
        if name in self._traces:
            return self._traces[name]
        if name in self._index:
            kind, j = self._index[name]
            if kind == "y":
                return self._y[:, j]
            if self._w is None:
                self._w = self._compute_w()
            return self._w[:, j]
        hint = suggest(name, self.names, n=5)
        raise KeyError(f"no trace {name!r}" + (f"; {hint}" if hint else ""))

    def unit(self, name: str) -> str:
        return self._units[name]

    def at(self, name: str, t: float) -> float:
        """Linear interpolation of a trace at time t."""
        return float(np.interp(t, self.t, self[name]))

    def to_csv(self, path: str, names=None, provenance: bool = True) -> None:
        """Write ``time [s],name [unit],...`` (atomically: temporary file +
        rename). ``names``: trace names, or a mapping {column: trace} to
        write traces under other column names (a trace may appear twice).
        A commented provenance header comes first unless ``provenance=False``
        (for tools that read exactly one header line)."""
        if names is None:
            names = self.names
        cols = dict(names) if isinstance(names, dict) else {n: n for n in names}
        for trace in cols.values():
            self[trace]                     # unknown names fail with a suggestion
        buf = io.StringIO()
        if provenance:
            for k, v in self.provenance.items():
                buf.write(f"# {k}: {v}\n")
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["time [s]"] + [f"{c} [{self._units[n]}]" for c, n in cols.items()])
        data = np.column_stack([self.t] + [self[n] for n in cols.values()])
        for row in data:
            w.writerow([f"{v:.10g}" for v in row])
        atomic_write(path, buf.getvalue())

    def __repr__(self) -> str:
        return (f"<Result {len(self.t)} samples, t = {self.t[0]:g}..{self.t[-1]:g} s, "
                f"{len(self.names)} traces>")


def atomic_write(path: str, text: str) -> None:
    """Write text to path via a temporary file in the same folder + rename."""
    folder = os.path.dirname(os.path.abspath(path)) or "."
    fd, tmp = tempfile.mkstemp(prefix=".hydrasim-", dir=folder)
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)          # mkstemp makes 0600; keep the user's umask
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def same_file(a: str, b: str) -> bool:
    """True if paths a and b name the same file (links and relative paths
    resolved; a path that does not exist yet is compared by its real path)."""
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.realpath(a) == os.path.realpath(b)


def guard_outputs(outputs, inputs) -> None:
    """Refuse to write any output over one of the user's input files."""
    from hydrasim.errors import HydrasimError
    for o in outputs:
        for i in inputs:
            if same_file(o, i):
                raise HydrasimError(f"refusing to write {o}: it is the input file {i}; "
                                    "give another output name (-o)")


def guard_folder(path) -> None:
    """Refuse an output file whose folder does not exist (before the work, not
    after it)."""
    from hydrasim.errors import HydrasimError
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise HydrasimError(f"cannot write {path}: the folder {folder} does not exist "
                            "(make it first, or give -o a path in an existing folder)")


def file_sha256(path, n: int = 16) -> str:
    """The first n hex digits of a file's SHA-256 (provenance), or '-'."""
    try:
        with open(path, "rb") as f:
            return hashlib.sha256(f.read()).hexdigest()[:n]
    except OSError:
        return "-"


def now_iso() -> str:
    return _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat()

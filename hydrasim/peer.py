"""The peer check: hydrasim circuits against Hopsan reference traces.

A peer circuit (``circuits/peer/NAME.yaml``) lists under ``channels.compare``
the reference column each hydrasim trace stands for (``-trace`` negates).
:func:`export` writes the candidate CSV in the reference layout and
:func:`check` scores it with the reference suite's own
``check_figures_of_merit.py``.
"""
from __future__ import annotations

import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hydrasim.result import Result, atomic_write


@dataclass
class Figure:
    id: str
    cls: str              # strict / statistic / advisory
    passed: bool
    detail: str


def columns(result: Result, compare: dict[str, str]) -> dict[str, np.ndarray]:
    """Reference column -> candidate trace (a leading '-' negates)."""
    out = {}
    for col, expr in compare.items():
        expr = str(expr).strip()
        sign = -1.0 if expr.startswith("-") else 1.0
        out[col] = sign * result[expr.lstrip("-").strip()]
    return out


def export(result: Result, compare: dict[str, str], path) -> None:
    """Candidate CSV with one header line ``time [s],col [-],...``."""
    cols = columns(result, compare)
    lines = [",".join(["time [s]"] + [f"{c} [-]" for c in cols])]
    data = np.column_stack([result.t] + list(cols.values()))
    lines += [",".join(f"{v:.10g}" for v in row) for row in data]
    atomic_write(str(path), "\n".join(lines) + "\n")


_LINE = re.compile(r"^(\S+)\s+(strict|statistic|advisory)\s+(PASS|FAIL|MISSING)\s*(.*)$")


def check(reference_dir, candidate) -> list[Figure]:
    """Run the reference suite's checker on a candidate CSV."""
    script = Path(reference_dir).parent / "check_figures_of_merit.py"
    proc = subprocess.run([sys.executable, str(script), str(reference_dir), str(candidate)],
                          capture_output=True, text=True, timeout=300)
    figs = []
    for line in proc.stdout.splitlines():
        m = _LINE.match(line.strip())
        if m:
            figs.append(Figure(m.group(1), m.group(2), m.group(3) == "PASS", m.group(4)))
    if not figs:
        raise RuntimeError(f"checker printed no figures:\n{proc.stdout}\n{proc.stderr}")
    return figs

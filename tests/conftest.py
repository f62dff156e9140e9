"""Shared helpers: build circuits from YAML text, find shared data."""
from __future__ import annotations

import importlib.util
import os
import pathlib
import textwrap

import pytest

import hydrasim
import hydrasim.solve

ROOT = pathlib.Path(__file__).resolve().parents[1]
SHARED = pathlib.Path(os.environ.get("HYDRASIM_SHARED", ROOT.parent / "shared"))


def circuit(text: str, name: str = "test.yaml"):
    """A circuit from an indented YAML snippet."""
    return hydrasim.loads_circuit(textwrap.dedent(text), name)


def run(text: str, **kw):
    return hydrasim.simulate(circuit(text), **kw)


def shared(path: str) -> pathlib.Path:
    """Path under ../shared; skips the test when the data are absent."""
    p = SHARED / path
    if not p.exists():
        pytest.skip(f"shared data {p} not present (the team's ../shared folder is needed)")
    return p


def example(name: str):
    """The script examples/NAME.py, imported as a module."""
    spec = importlib.util.spec_from_file_location(name, ROOT / "examples" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


#: component types simulated by the suite so far (see tests/test_registry.py)
SIMULATED_TYPES: set[str] = set()
_simulate = hydrasim.solve.simulate


def _recording_simulate(circuit, *a, **k):
    result = _simulate(circuit, *a, **k)
    circ = getattr(circuit, "circuit", circuit)
    SIMULATED_TYPES.update(c.type_name for c in circ.components.values())
    return result


hydrasim.simulate = hydrasim.solve.simulate = _recording_simulate

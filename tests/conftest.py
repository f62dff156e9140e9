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


# The suite runs in two processes (pytest-xdist, ``-n 2`` in pyproject.toml):
# each worker knows only what it simulated, so the workers hand their sets to the
# controller, which checks the union at the session's end when the registry test
# was run (the test itself skips on a worker, saying so).
REGISTRY_TEST = "tests/test_zz_registry.py::test_every_registered_type_is_simulated_by_the_suite"
_from_workers: set[str] = set()
_registry_test_run = False


def pytest_sessionfinish(session, exitstatus):
    workeroutput = getattr(session.config, "workeroutput", None)
    if workeroutput is not None:                     # on a worker: report to the controller
        workeroutput["simulated_types"] = sorted(SIMULATED_TYPES)
        return
    if not _registry_test_run or len(_from_workers) < 5:
        return                                       # not the whole suite (as the test)
    from hydrasim.components import REGISTRY
    missing = sorted(set(REGISTRY) - _from_workers)
    if missing:
        reporter = session.config.pluginmanager.get_plugin("terminalreporter")
        if reporter is not None:
            reporter.write_sep("=", f"FAILED {REGISTRY_TEST} (checked across the workers): "
                                    f"component types no test simulates: {missing}", red=True)
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


@pytest.hookimpl(optionalhook=True)
def pytest_testnodedown(node, error):
    _from_workers.update(getattr(node, "workeroutput", {}).get("simulated_types", []))


def pytest_runtest_logreport(report):
    global _registry_test_run
    if report.nodeid == REGISTRY_TEST and report.when == "setup":
        _registry_test_run = True

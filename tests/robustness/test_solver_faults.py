"""Circuits that drive the solver to failure: the error gives the time, the
cause and the states involved by name, and the results up to the failure
are kept (in memory and, from the command line, on disk)."""
import os
import select
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import hydrasim
from hydrasim import SolverError
from hydrasim.errors import Interrupted
from tests.conftest import ROOT, circuit

PUMPED_SHUT = """
    name: pumped_shut
    simulation: {t_end: 5 s}
    fluid: {bulk_modulus: 1.5 GPa}
    components:
      tank: {type: tank}
      pump: {type: fixed_pump, displacement: 10 cm^3/rev, speed: 1500 rpm}
      vol: {type: volume, volume: 1 L}
    connections:
      - [tank.port, pump.inlet]
      - [pump.outlet, vol.port]
"""

AGAINST_STOP = """
    name: against_stop
    simulation: {t_end: 10 s}
    components:
      tank: {type: tank}
      pump: {type: fixed_pump, displacement: 10 cm^3/rev, speed: 1500 rpm}
      cyl: {type: cylinder, bore: 80 mm, rod_diameter: 40 mm, stroke: 200 mm,
            dead_volume_A: 0.1 L, dead_volume_B: 0.1 L, x_init: 150 mm}
      load: {type: mass, mass: 100 kg}
    connections:
      - [tank.port, pump.inlet, cyl.B]
      - [pump.outlet, cyl.A]
      - [cyl.rod, load.port]
"""


@pytest.mark.parametrize("solver", ["sundials", "sksundae"])
def test_closed_volume_pumped_without_relief(solver):
    """p(t) = p0 + beta Q t / V exactly (constant bulk modulus, ideal pump):
    the run stops at the first step past p_limit, names the node and its
    ports, and the kept results follow the analytic line."""
    c = circuit(PUMPED_SHUT)
    with pytest.raises(SolverError) as e:
        hydrasim.simulate(c, solver=solver)
    err = e.value
    msg = str(err)
    assert "reached" in msg and "p_limit (1000 MPa)" in msg
    assert "pump.outlet" in msg and "vol.port" in msg and "relief" in msg
    q = 10e-6 * 1500 / 60
    t_limit = (1e9 - 101325) * 1e-3 / (1.5e9 * q)            # 2.666 s
    assert t_limit <= err.t_fail < 1.2 * t_limit
    part = err.partial
    assert part is not None and part.t[-1] <= err.t_fail
    p_exact = 101325 + 1.5e9 * q * part.t / 1e-3
    assert np.max(np.abs(part["vol.p"] - p_exact)) < 1e-6 * 1e9
    assert part.provenance["status"].startswith("partial: a state left its range")


def test_cylinder_driven_against_its_end_stop():
    """The pump extends the cylinder to its stop (50 mm to go at 3.9 cm/s);
    then the cap side is a closed volume and its pressure runs away."""
    with pytest.raises(SolverError) as e:
        hydrasim.simulate(circuit(AGAINST_STOP))
    err = e.value
    assert "cyl.A" in str(err) and "end stop" in str(err)
    q = 10e-6 * 1500 / 60
    t_stop = 0.05 / (q / (np.pi / 4 * 0.08 ** 2))
    assert err.t_fail > t_stop
    part = err.partial
    x = part["cyl.x"]
    # held by the stop: penetration = cap force / stop stiffness (1e9 N/m), ~5 mm at 1 GPa
    push = (part["cyl.p_cap"][-1] - 101325) * np.pi / 4 * 0.08 ** 2
    assert x[-1] - 0.2 == pytest.approx(push / 1e9, rel=0.02)
    # and never further through it than the largest pressure reached can push
    assert np.max(x) - 0.2 <= 1.001 * np.max(part["cyl.p_cap"]) * np.pi / 4 * 0.08 ** 2 / 1e9


def test_cli_keeps_partial_results_on_disk_and_never_writes_over_the_input(tmp_path):
    src = tmp_path / "shut.yaml"
    import textwrap
    src.write_text(textwrap.dedent(PUMPED_SHUT))
    before = src.read_bytes()
    out = tmp_path / "shut.csv"
    p = subprocess.run([sys.executable, "-m", "hydrasim.cli", "simulate", str(src), "-o",
                        str(out)], capture_output=True, text=True, timeout=300)
    assert p.returncode == 1 and "Traceback" not in p.stderr
    part = tmp_path / "shut.partial.csv"
    assert f"to {part}" in p.stderr
    text = part.read_text()
    assert "# status: partial: a state left its range" in text
    assert "# circuit_sha256:" in text
    assert not out.exists()                      # no complete-looking result
    p = subprocess.run([sys.executable, "-m", "hydrasim.cli", "simulate", str(src), "-o",
                        str(src)], capture_output=True, text=True, timeout=300)
    assert p.returncode == 1 and "refusing to write" in p.stderr
    assert src.read_bytes() == before


LONG_RUN = """
name: long_servo
simulation: {t_end: 10000 s, max_step: 10 us}
""" + (ROOT / "circuits" / "servo_position.yaml").read_text().split("components:", 1)[1].join(
    ["components:", ""])


def test_interrupt_in_process_keeps_partial_result():
    """SIGINT sent once the run is past 1 s of simulated time (from the
    progress callback, so the test does not depend on the machine's speed)."""
    c = hydrasim.loads_circuit(LONG_RUN, "long.yaml")

    def progress(t, t_end):
        if t > 1.0 and not sent:
            sent.append(t)
            os.kill(os.getpid(), signal.SIGINT)
    sent = []
    # a test run started with SIGINT ignored (e.g. `(pytest &)` in a script) would never see
    # the signal: install Python's own handler for the test, as an interactive run has it
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(Interrupted) as e:
            hydrasim.simulate(c, progress=progress)
    finally:
        signal.signal(signal.SIGINT, old)
    part = e.value.partial
    assert part is not None and sent[0] - 1e-3 <= part.t[-1] < 10000     # 1 ms output grid
    assert np.all(np.diff(part.t) > 0)
    assert np.all(np.isfinite(part["cyl.x"]))
    assert "interrupted" in part.provenance["status"]


@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT to a child process")
def test_ctrl_c_on_the_command_line_writes_partial_results_and_exits_cleanly(tmp_path):
    src = tmp_path / "long.yaml"
    src.write_text(LONG_RUN)
    out = tmp_path / "long.csv"
    # the child gets the default SIGINT disposition even when this test run ignores SIGINT
    # (background jobs do), as a user's terminal gives it
    p = subprocess.Popen([sys.executable, "-m", "hydrasim.cli", "simulate", str(src), "-o",
                          str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    seen = b""
    deadline = time.time() + 240
    while b"simulated" not in seen and time.time() < deadline and p.poll() is None:
        ready, _, _ = select.select([p.stderr], [], [], 1.0)
        if ready:
            seen += os.read(p.stderr.fileno(), 4096)
    assert b"simulated" in seen, seen.decode(errors="replace")   # the run is under way
    t0 = time.time()
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    latency = time.time() - t0
    err = (seen + err).decode()
    assert p.returncode == 130, err
    assert "Traceback" not in err and "interrupted (Ctrl-C)" in err
    part = tmp_path / "long.partial.csv"
    assert part.exists() and "interrupted" in part.read_text()[:2000]
    assert not out.exists()
    assert latency < 30

"""Random circuits (tests/robustness/random_circuits.py: pumps, reliefs,
servo valves, hoses, cylinders with masses, orifice chains, check valves in
random valid topologies) assemble, solve, and conserve oil volume and energy,
or fail with a named, explained solver error.

Tolerances (relative; see docs/robustness.md): volume 1e-5 of the oil
pumped, energy 2e-3 of the pump energy, passive elements' power >= -1e-6 of
the largest pump power. IDA runs at rtol 1e-8; the volume and energy sums
are quadratures on the 0.02 ms output grid, whose error is largest where a
cylinder hits its end stop (seed 72: energy 1.3e-2 on a 0.1 ms grid, 1.8e-4
on 0.02 ms: the impact is resolved).
``HYDRASIM_RANDOM_CIRCUITS`` sets how many (default 12)."""
import os

import pytest

from tests.robustness.random_circuits import run

N = int(os.environ.get("HYDRASIM_RANDOM_CIRCUITS", "12"))


@pytest.mark.parametrize("seed", range(N))
def test_random_circuit_conserves_volume_and_energy(seed):
    status, info = run(seed)
    if status == "failed":
        # allowed, if explained: the time and the states involved by name
        assert "t = " in info and ("States" in info or "Nodes" in info or "pressure" in info), info
        return
    assert info["pumped_L"] > 0.01                 # the run did something
    assert info["volume"] < 1e-5, info
    assert info["energy"] < 2e-3, info
    assert info["passivity"] < 1e-6, info

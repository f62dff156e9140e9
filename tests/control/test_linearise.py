"""Linearisation: poles of a mass on a locked cylinder are the oil column's
natural frequency (analytic), and the linear step response matches the
nonlinear simulation for a small step."""

import control
import numpy as np
import pytest

import hydrasim
from hydrasim.control import linearise
from tests.conftest import circuit

BETA, M, AREA, V_DEAD, C_VISC = 1.2e9, 100.0, 1e-3, 2e-4, 2000.0


def _text(force, t_end=0.1):
    return f"""
        fluid: {{bulk_modulus: {BETA}}}
        simulation: {{t_end: {t_end} s, output_step: 0.05 ms, rtol: 1e-9}}
        components:
          cyl: {{type: cylinder, area_A: {AREA}, area_B: {AREA}, stroke: 1.0,
                dead_volume_A: {V_DEAD}, dead_volume_B: {V_DEAD}, x_init: 0.3,
                ambient_pressure: 0, p_A_init: 5 MPa, p_B_init: 5 MPa}}
          load: {{type: mass, mass: {M}, viscous_friction: {C_VISC}}}
          push: {{type: force_source, force: {force}}}
          pa: {{type: plug}}
          pb: {{type: plug}}
        connections:
          - [cyl.A, pa.port]
          - [cyl.B, pb.port]
          - [cyl.rod, load.port, push.port]
    """


@pytest.fixture(scope="module")
def rest():
    return hydrasim.simulate(circuit(_text(0.0, 0.01)))


def test_poles_are_the_oil_column(rest):
    sys = linearise(rest, 0.0, ["push.force"], ["cyl.x", "cyl.p_cap"])
    va, vb = V_DEAD + AREA * 0.3, V_DEAD + AREA * 0.7
    k_oil = BETA * AREA ** 2 * (1 / va + 1 / vb)
    expected = np.roots([M, C_VISC, k_oil])           # m s^2 + c s + k = 0
    poles = sys.poles()
    osc = poles[np.abs(poles) > 1.0]
    assert sorted(osc.imag) == pytest.approx(sorted(expected.imag), rel=1e-5)
    assert osc.real == pytest.approx(expected.real, rel=1e-4)
    assert sys.input_labels == ["push:force"] and sys.output_labels == ["cyl:x", "cyl:p_cap"]
    # static gain dx/dF = 1/k_oil: where the step response settles (the closed
    # chambers keep a conserved oil volume, an uncontrollable pole at 0, so
    # dcgain's A^-1 B does not exist)
    final = control.step_response(sys[0, 0], T=np.linspace(0.0, 3.0, 30001)).outputs[-1]
    assert final == pytest.approx(1 / k_oil, rel=1e-5)


def test_small_step_matches_the_nonlinear_model(rest):
    sys = linearise(rest, 0.0, ["push.force"], ["cyl.x", "cyl.p_cap"])
    step = 200.0                                       # N: a small push
    r = hydrasim.simulate(circuit(_text(step, 0.1)))
    t = r.t
    lin = control.forced_response(sys, t, np.full(t.size, step)).outputs
    for i, name in enumerate(["cyl.x", "cyl.p_cap"]):
        dev = r[name] - r[name][0]
        nrmse = np.sqrt(np.mean((lin[i] - dev) ** 2)) / np.ptp(dev)
        assert nrmse < 0.02, (name, nrmse)


def test_unknown_inputs_and_outputs_are_named(rest):
    from hydrasim.errors import HydrasimError
    with pytest.raises(HydrasimError, match="'cyl.p_A' is not a trace.*cyl.p_cap"):
        linearise(rest, 0.0, ["push.force"], ["cyl.p_A"])
    with pytest.raises(HydrasimError, match="'push.thrust': expected 'component.parameter'"):
        linearise(rest, 0.0, ["push.thrust"], ["cyl.x"])

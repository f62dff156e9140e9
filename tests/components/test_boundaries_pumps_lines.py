"""Pump flow, pressure build-up and compliance against closed-form solutions."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hydrasim.fluid import Fluid
from tests.conftest import run

BETA = 1.0e9
V = 1e-3


def test_pressure_build_up_dp_dt_equals_beta_q_over_v():
    r = run(f"""
        fluid: {{bulk_modulus: {BETA}}}
        simulation: {{t_end: 0.02 s, output_step: 1 ms}}
        components:
          src: {{type: flow_source, flow: 0.5 L/s}}
          vol: {{type: volume, volume: 1 L}}
        connections:
          - [src.port, vol.port]
    """)
    expected = 101325 + BETA * 5e-4 / V * r.t
    np.testing.assert_allclose(r["vol.p"], expected, rtol=1e-8)


def test_fixed_pump_into_closed_volume_with_leakage_is_exponential():
    """dp/dt = beta/V (D n - k p_gauge): p -> D n / k with time constant V/(beta k)."""
    d, n, k = 10e-6 / (2 * math.pi), 1500 * 2 * math.pi / 60, 1e-11
    r = run(f"""
        fluid: {{bulk_modulus: {BETA}}}
        simulation: {{t_end: 0.3 s, output_step: 1 ms, rtol: 1e-8}}
        components:
          tank: {{type: tank}}
          pump: {{type: fixed_pump, displacement: 10 cm^3/rev, speed: 1500 rpm, leakage: {k}}}
          vol: {{type: volume, volume: 1 L}}
        connections:
          - [tank.port, pump.inlet]
          - [pump.outlet, vol.port]
    """)
    p_ss = d * n / k
    tau = V / (BETA * k)
    expected = 101325 + p_ss * (1 - np.exp(-r.t / tau))
    np.testing.assert_allclose(r["vol.p"], expected, rtol=2e-6)
    # the pump's own flow output obeys Q = D n - k dp
    np.testing.assert_allclose(r["pump.q"], d * n - k * (r["vol.p"] - 101325), rtol=1e-6)
    # what left the tank is what the pump delivered
    drawn = 0.1 - r["tank.volume"][-1]
    assert drawn == pytest.approx(np.trapezoid(r["pump.q"], r.t), rel=1e-5)


def test_entrained_air_bulk_modulus_matches_independent_ode():
    fl = Fluid(bulk_modulus=1.5e9, air_fraction=0.01)
    q = 2e-5
    r = run("""
        fluid: {bulk_modulus: 1.5 GPa, air_fraction: 0.01}
        simulation: {t_end: 0.5 s, output_step: 1 ms, rtol: 1e-8}
        components:
          src: {type: flow_source, flow: 2e-5}
          vol: {type: volume, volume: 1 L}
        connections:
          - [src.port, vol.port]
    """)

    def comp(p):   # independent evaluation of the documented law
        a0, n, patm = 0.01, 1.4, 101325.0
        x = a0 / (1 - a0) * (patm / p) ** (1 / n)
        return (1 / (1 + x)) / 1.5e9 + (x / (1 + x)) / (n * p)

    sol = solve_ivp(lambda t, p: [q / (V * comp(p[0]))], (0, 0.5), [101325.0],
                    t_eval=r.t, rtol=1e-10, atol=1e-3)
    np.testing.assert_allclose(r["vol.p"], sol.y[0], rtol=1e-5)
    # the effective modulus is much lower at low pressure than at high pressure
    assert fl.effective_bulk_modulus(2e5) < 0.1 * fl.effective_bulk_modulus(20e6)


def test_hose_wall_compliance_in_series():
    """C = V (1/beta_oil + 1/beta_wall): build-up slows accordingly."""
    r = run("""
        fluid: {bulk_modulus: 1 GPa}
        simulation: {t_end: 0.01 s, output_step: 1 ms}
        components:
          src: {type: flow_source, flow: 1e-5}
          hose: {type: hose, length: 2 m, diameter: 20 mm, wall_bulk_modulus: 0.5 GPa}
          plug: {type: plug}
        connections:
          - [src.port, hose.A]
          - [hose.B, plug.port]
    """)
    vol = math.pi * 0.02 ** 2 / 4 * 2.0
    c = vol * (1 / 1e9 + 1 / 0.5e9)
    slope = np.polyfit(r.t[2:], r["hose.A.p"][2:], 1)[0]
    assert slope == pytest.approx(1e-5 / c, rel=1e-4)


def test_hose_loss_coefficient_adds_a_turbulent_drop():
    """60 L/min through a 5 m, 12.7 mm hose with zeta = 10 of fittings into a
    tank: p_A - p_T = R Q + zeta rho/2 (Q/a)^2 (Hagen-Poiseuille plus the
    local losses), and without zeta the laminar drop alone."""
    text = """
        fluid: {density: 870, viscosity: 46e-6}
        simulation: {t_end: 0.2 s, output_step: 1 ms}
        components:
          src: {type: flow_source, flow: 60 L/min}
          hose: {type: hose, length: 5 m, diameter: 12.7 mm, loss_coefficient: ZETA}
          tank: {type: tank, pressure: 0.1 MPa}
        connections:
          - [src.port, hose.A]
          - [hose.B, tank.port]
    """
    q, d = 1e-3, 0.0127
    a = math.pi * d ** 2 / 4
    r_lam = 128 * 870 * 46e-6 * 5.0 / (math.pi * d ** 4)
    for zeta in (0.0, 10.0):
        r = run(text.replace("ZETA", str(zeta)))
        assert r["hose.q"][-1] == pytest.approx(q, rel=1e-6)
        dp = r["hose.A.p"][-1] - 0.1e6
        assert dp == pytest.approx(r_lam * q + zeta * 870 / 2 * (q / a) ** 2, rel=1e-5)
    assert zeta * 870 / 2 * (q / a) ** 2 > 0.5 * r_lam * q      # a test that can tell them apart


def test_pressure_source_and_tank_flow_accounting():
    """A pressure source pushes flow through an orifice into a tank: the flow
    the tank receives equals the orifice law."""
    r = run("""
        simulation: {t_end: 0.2 s, output_step: 1 ms}
        components:
          ps: {type: pressure_source, pressure: 10.1 MPa}
          ori: {type: orifice, area: 1 mm^2, discharge_coefficient: 0.6}
          vol: {type: volume, volume: 0.1 L}
          ori2: {type: orifice, area: 1 mm^2, discharge_coefficient: 0.6}
          tank: {type: tank, pressure: 0.1 MPa}
        connections:
          - [ps.port, ori.A]
          - [ori.B, vol.port, ori2.A]
          - [ori2.B, tank.port]
    """)
    # symmetric orifices: the middle settles at the mean pressure
    assert r["vol.p"][-1] == pytest.approx(5.1e6, rel=1e-5)
    q = 0.6 * 1e-6 * math.sqrt(2 * 5e6 / 860)
    assert r["tank.q_in"][-1] == pytest.approx(q, rel=1e-4)
    assert r["ps.q_in"][-1] == pytest.approx(-q, rel=1e-4)


def test_viscoelastic_wall_follows_its_closed_form():
    """A constant flow Q into a volume whose wall also creeps (C_ve = V/beta_ve,
    time constant tau): with e = p - p_wall, e' = Q/C - e (C + C_ve)/(C tau),
    so e = e_inf (1 - exp(-t/tau_e)), e_inf = Q tau/(C + C_ve), tau_e = C tau/(C + C_ve),
    and p = p0 + Q t/C - C_ve/(C tau) e_inf (t - tau_e (1 - exp(-t/tau_e))):
    stiff (C) to the first step, soft (C + C_ve) once the wall has crept."""
    q, beta_ve, tau = 1e-4, 0.5e9, 0.01
    r = run(f"""
        fluid: {{bulk_modulus: {BETA}}}
        simulation: {{t_end: 0.05 s, output_step: 0.5 ms, rtol: 1e-8}}
        components:
          src: {{type: flow_source, flow: {q}}}
          vol: {{type: volume, volume: 1 L, viscoelastic_bulk_modulus: {beta_ve},
                viscoelastic_time_constant: {tau}}}
        connections:
          - [src.port, vol.port]
    """)
    c, c_ve = V / BETA, V / beta_ve
    e_inf, tau_e = q * tau / (c + c_ve), c * tau / (c + c_ve)
    t = r.t
    e = e_inf * (1 - np.exp(-t / tau_e))
    p = 101325 + q * t / c - c_ve / (c * tau) * e_inf * (t - tau_e * (1 - np.exp(-t / tau_e)))
    np.testing.assert_allclose(r["vol.p"], p, rtol=1e-6)
    np.testing.assert_allclose(r["vol.p"] - r["vol.p_wall"], e, rtol=1e-4, atol=1.0)
    # late on the pressure rises at Q/(C + C_ve): the wall's slow part has joined in
    late = t > 10 * tau_e
    slope = np.polyfit(t[late], r["vol.p"][late], 1)[0]
    assert slope == pytest.approx(q / (c + c_ve), rel=1e-3)


def test_viscoelastic_wall_set_after_loading_adds_its_state():
    """A value set through the API after the circuit is loaded (as calibrate and
    diagnose do) is checked and takes effect: the wall's state appears, and it
    starts at the node's initial pressure (no start-up transient)."""
    import hydrasim
    from tests.conftest import circuit
    c = circuit("""
        fluid: {bulk_modulus: 1 GPa}
        simulation: {t_end: 0.02 s, output_step: 1 ms}
        components:
          src: {type: flow_source, flow: 0}
          vol: {type: volume, volume: 1 L, p_init: 10 MPa}
        connections:
          - [src.port, vol.port]
    """)
    c.component("vol").values["viscoelastic_bulk_modulus"] = 0.5e9
    r = hydrasim.simulate(c)
    np.testing.assert_allclose(r["vol.p_wall"], 10e6, rtol=1e-9)
    np.testing.assert_allclose(r["vol.p"], 10e6, rtol=1e-9)


def test_hose_viscoelastic_wall_matches_the_volumes_closed_form():
    """A short, wide hose (no pressure drop between its ends) with a creeping
    wall is one volume with that wall: the closed form of
    test_viscoelastic_wall_follows_its_closed_form, both ends' states too."""
    q, beta_ve, tau = 1e-4, 0.5e9, 0.01
    length = V / (math.pi * 0.2 ** 2 / 4)
    r = run(f"""
        fluid: {{bulk_modulus: {BETA}}}
        simulation: {{t_end: 0.05 s, output_step: 0.5 ms, rtol: 1e-8}}
        components:
          src: {{type: flow_source, flow: {q}}}
          hose: {{type: hose, length: {length}, diameter: 0.2, wall_bulk_modulus: .inf,
                 viscoelastic_bulk_modulus: {beta_ve}, viscoelastic_time_constant: {tau}}}
          plug: {{type: plug}}
        connections:
          - [src.port, hose.A]
          - [hose.B, plug.port]
    """)
    c, c_ve = V / BETA, V / beta_ve
    e_inf, tau_e = q * tau / (c + c_ve), c * tau / (c + c_ve)
    t = r.t
    p = 101325 + q * t / c - c_ve / (c * tau) * e_inf * (t - tau_e * (1 - np.exp(-t / tau_e)))
    np.testing.assert_allclose(r["hose.A.p"], p, rtol=1e-5)
    np.testing.assert_allclose(r["hose.B.p"], p, rtol=1e-5)
    np.testing.assert_allclose(r["hose.p_wall_A"], r["hose.p_wall_B"], rtol=1e-5)

"""Cylinder: steady speed, oil-column natural frequency, end stops, friction."""
import math

import numpy as np
import pytest

from tests.conftest import run

BETA = 1.2e9


def test_steady_speed_is_net_flow_over_area():
    q, bore, rod = 20e-3 / 60, 0.05, 0.03
    r = run(f"""
        fluid: {{bulk_modulus: {BETA}}}
        simulation: {{t_end: 1.5 s, output_step: 1 ms, rtol: 1e-9}}
        components:
          tank: {{type: tank}}
          src: {{type: flow_source, flow: 20 L/min}}
          cyl: {{type: cylinder, bore: {bore}, rod_diameter: {rod}, stroke: 1 m,
                dead_volume_A: 0.05 L, dead_volume_B: 0.05 L, x_init: 0.1 m,
                leakage: 1e-12}}
          load: {{type: mass, mass: 50 kg, viscous_friction: 2000}}
          out: {{type: orifice, area: 50 mm^2}}
        connections:
          - [src.port, cyl.A]
          - [cyl.B, out.A]
          - [out.B, tank.port]
          - [cyl.rod, load.port]
    """)
    a_a = math.pi * bore ** 2 / 4
    dp = r["cyl.p_cap"][-1] - r["cyl.p_rod"][-1]
    q_net = q - 1e-12 * dp
    assert r["cyl.v"][-1] == pytest.approx(q_net / a_a, rel=1e-6)
    # rod-side outflow = A_B v + leakage
    a_b = a_a - math.pi * rod ** 2 / 4
    assert r["out.q"][-1] == pytest.approx(a_b * r["cyl.v"][-1] + 1e-12 * dp, rel=1e-6)


def locked_cylinder(m, area, v_dead, x0, stroke, v0):
    return f"""
        fluid: {{bulk_modulus: {BETA}}}
        simulation: {{t_end: 0.2 s, output_step: 0.05 ms, rtol: 1e-8}}
        components:
          cyl: {{type: cylinder, area_A: {area}, area_B: {area}, stroke: {stroke},
                dead_volume_A: {v_dead}, dead_volume_B: {v_dead}, x_init: {x0},
                ambient_pressure: 0, p_A_init: 5 MPa, p_B_init: 5 MPa}}
          load: {{type: mass, mass: {m}, v_init: {v0}}}
          pa: {{type: plug}}
          pb: {{type: plug}}
        connections:
          - [cyl.A, pa.port]
          - [cyl.B, pb.port]
          - [cyl.rod, load.port]
    """


@pytest.mark.parametrize("x0", [0.2, 0.5])
def test_oil_column_natural_frequency(x0):
    m, area, v_dead, stroke = 100.0, 1e-3, 2e-4, 1.0
    r = run(locked_cylinder(m, area, v_dead, x0, stroke, 1e-3))
    va, vb = v_dead + area * x0, v_dead + area * (stroke - x0)
    f_expected = math.sqrt(BETA * area ** 2 * (1 / va + 1 / vb) / m) / (2 * math.pi)
    v = r["cyl.v"]
    up = np.flatnonzero((v[:-1] < 0) & (v[1:] >= 0))
    # interpolate the crossing times
    tc = r.t[up] - v[up] * (r.t[up + 1] - r.t[up]) / (v[up + 1] - v[up])
    f = (len(tc) - 1) / (tc[-1] - tc[0])
    assert f == pytest.approx(f_expected, rel=0.02)
    assert f == pytest.approx(f_expected, rel=2e-3)    # the lumped model is exact up to amplitude


def test_end_stop_holds_piston_at_full_stroke():
    r = run("""
        simulation: {t_end: 1.0 s, output_step: 1 ms}
        components:
          tank: {type: tank}
          ps: {type: pressure_source, pressure: 5 MPa}
          cyl: {type: cylinder, bore: 40 mm, rod_diameter: 20 mm, stroke: 0.2 m,
                dead_volume_A: 0.02 L, dead_volume_B: 0.02 L, x_init: 0.1 m}
          load: {type: mass, mass: 20 kg, viscous_friction: 5000}
        connections:
          - [ps.port, cyl.A]
          - [cyl.B, tank.port]
          - [cyl.rod, load.port]
    """)
    f_hyd = r["cyl.force_hydraulic"][-1]
    assert r["cyl.x"][-1] == pytest.approx(0.2 + f_hyd / 1e9, abs=1e-7)
    assert abs(r["cyl.v"][-1]) < 1e-6
    assert r["cyl.force_end_stop"][-1] == pytest.approx(-f_hyd, rel=1e-5)


def test_coulomb_friction_holds_below_breakaway():
    """A 1 kN push against 1.5 kN Coulomb friction barely creeps (tanh smoothing)."""
    r = run("""
        simulation: {t_end: 0.5 s, output_step: 1 ms}
        components:
          tank: {type: tank}
          cyl: {type: cylinder, bore: 50 mm, rod_diameter: 30 mm, stroke: 1 m,
                dead_volume_A: 0.05 L, dead_volume_B: 0.05 L, x_init: 0.5 m,
                coulomb_friction: 1500, friction_smoothing: 1e-4}
          pa: {type: tank}
          f: {type: force_source, force: 1000}
          load: {type: mass, mass: 10 kg}
        connections:
          - [cyl.A, pa.port]
          - [cyl.B, tank.port]
          - [cyl.rod, load.port, f.port]
    """)
    # both chambers at atmosphere: their net force p_atm (A_A - A_B) cancels the
    # ambient pressure on the rod face, so F_c tanh(v/eps) = 1000 N
    v_exp = 1e-4 * math.atanh(1000 / 1500)
    assert r["cyl.v"][-1] == pytest.approx(v_exp, rel=1e-4)


PUSHED = """
    simulation: {{t_end: {t_end} s, output_step: 1 ms}}
    components:
      tank: {{type: tank}}
      cyl: {{type: cylinder, bore: 50 mm, rod_diameter: 30 mm, stroke: 1 m,
            dead_volume_A: 0.05 L, dead_volume_B: 0.05 L, x_init: 0.5 m,
            coulomb_friction: 1500, {friction}}}
      pa: {{type: tank}}
      f: {{type: force_source, force: {force}}}
      load: {{type: mass, mass: 10 kg}}
    connections:
      - [cyl.A, pa.port]
      - [cyl.B, tank.port]
      - [cyl.rod, load.port, f.port]
"""


def test_the_stick_slip_law_holds_below_breakaway_without_creeping():
    """The push of test_coulomb_friction_holds_below_breakaway with LuGre's
    bristles (sigma0 1e7 N/m, sigma1 2 sqrt(sigma0 m)): the rod comes to rest
    with the bristles deflected by F / sigma0 = 0.1 mm and stays there; the
    smoothed law creeps on at 1e-4 artanh(2/3) m/s."""
    r = run(PUSHED.format(t_end=0.5, force=1000, friction="bristle_stiffness: 1e7, "
                          "bristle_damping: 2e4"))
    assert r["cyl.force_friction"][-1] == pytest.approx(1000.0, rel=1e-6)
    assert r["cyl.z"][-1] == pytest.approx(1000.0 / 1e7, rel=1e-6)     # F = sigma0 z at rest
    # the rod moved by the bristles' deflection plus what slid while the step load
    # took hold (LuGre's presliding is part elastic, part plastic): under 0.2 mm
    assert 1e-4 < r["cyl.x"][-1] - 0.5 < 2e-4
    k = r.t >= 0.25
    assert np.ptp(r["cyl.x"][k]) < 1e-9 and np.max(np.abs(r["cyl.v"][k])) < 1e-8


def test_the_stick_slip_law_slides_on_the_stribeck_curve():
    """Above breakaway (2 kN against 1.5 kN, viscous 10 kN s/m) the rod slides
    at the speed where F = F_c + b v: 0.05 m/s, as with the smoothed law."""
    for friction in ("viscous_friction: 1e4, bristle_stiffness: 1e7",
                     "viscous_friction: 1e4, friction_smoothing: 1e-5"):
        r = run(PUSHED.format(t_end=0.5, force=2000, friction=friction))
        assert r["cyl.v"][-1] == pytest.approx(0.05, rel=1e-4), friction
        assert r["cyl.force_friction"][-1] == pytest.approx(2000.0, rel=1e-5)


def test_the_stick_slip_law_needs_a_friction_and_is_fitted_only_where_declared():
    from hydrasim.calibration.replay import ParamRef
    from hydrasim.errors import HydrasimError
    from tests.conftest import circuit
    with pytest.raises(HydrasimError, match="needs a friction to hold"):
        circuit(PUSHED.format(t_end=0.1, force=0, friction="bristle_stiffness: 1e7")
                .replace("coulomb_friction: 1500, ", ""))
    plain = circuit(PUSHED.format(t_end=0.1, force=0, friction="viscous_friction: 0"))
    with pytest.raises(HydrasimError, match="declare bristle_stiffness > 0"):
        ParamRef.parse("cyl.bristle_stiffness", plain)
    lugre = circuit(PUSHED.format(t_end=0.1, force=0, friction="bristle_stiffness: 1e7"))
    assert ParamRef.parse("cyl.bristle_stiffness", lugre).key == "cyl.bristle_stiffness"


def test_seal_friction_grows_with_the_chamber_pressures():
    """Cap at 2 MPa abs, rod at atmosphere, pushed back by 2 kN, viscous
    10 kN s/m: the rod slides where (p_A - p_atm) A_A - 2000 = F_c + f_p
    (p_A - p_atm) + b v (gauge pressures press the seals; the rod side's
    none). Without f_p the same push slides faster by f_p (p_A - p_atm) / b."""
    tpl = PUSHED.replace("pa: {{type: tank}}", "pa: {{type: tank, pressure: 2 MPa}}")
    a_a, gauge = math.pi * 0.05 ** 2 / 4, 2e6 - 101325.0
    for f_p in (0.0, 5e-5):
        r = run(tpl.format(t_end=0.3, force=-2000, friction="viscous_friction: 1e4, "
                           f"friction_smoothing: 1e-5, friction_pressure: {f_p}"))
        v = (gauge * a_a - 2000 - 1500 - f_p * gauge) / 1e4
        assert r["cyl.v"][-1] == pytest.approx(v, rel=1e-4), f_p
        assert r["cyl.force_friction"][-1] == pytest.approx(1500 + f_p * gauge + 1e4 * v,
                                                            rel=1e-5)


@pytest.mark.parametrize("end", ["extend", "retract"])
def test_end_cushion_decelerates_as_a_throttled_outflow(end):
    """A mass coasting into an end cushion with both chambers at tank
    pressure meets only the cushion: m dv/dt = -k v^2 with k = rho A^3 /
    (2 (C_d a)^2) of the chamber that closes (the rod side at the extending
    end, the cap side at the retracting end), so v(t) = v0 / (1 + k v0 t / m)
    (independent: the closed-form solution)."""
    m, a_a, a_b, ca, rho = 10.0, 1e-3, 5e-4, 2e-6, 860.0
    x0, v0, area = (0.97, 0.2, a_b) if end == "extend" else (0.03, -0.2, a_a)
    r = run(f"""
        fluid: {{density: {rho} kg/m^3, bulk_modulus: {BETA}}}
        simulation: {{t_end: 0.05 s, output_step: 1 ms, rtol: 1e-9}}
        components:
          ta: {{type: tank}}
          tb: {{type: tank}}
          cyl: {{type: cylinder, area_A: {a_a}, area_B: {a_b}, stroke: 1 m,
                dead_volume_A: 0.05 L, dead_volume_B: 0.05 L, x_init: {x0},
                cushion_length: 50 mm, cushion_area: {ca}}}
          load: {{type: mass, mass: {m}, v_init: {v0}}}
        connections:
          - [cyl.A, ta.port]
          - [cyl.B, tb.port]
          - [cyl.rod, load.port]
    """)
    k = rho * area ** 3 / (2 * ca ** 2)
    speed = np.abs(v0) / (1 + k * abs(v0) * r.t / m)
    np.testing.assert_allclose(np.abs(r["cyl.v"]), speed, rtol=1e-4)
    np.testing.assert_allclose(np.abs(r["cyl.force_cushion"]), k * speed ** 2, rtol=1e-3)
    assert abs(r["cyl.x"][-1] - x0) < 0.02                  # still inside the 50 mm zone


def test_a_cushion_longer_than_half_the_stroke_is_refused():
    from hydrasim.errors import HydrasimError
    from tests.conftest import circuit
    with pytest.raises(HydrasimError, match="cushion_length 0.06 m must be less than half "
                                            "the stroke"):
        circuit("""
            components:
              tank: {type: tank}
              cyl: {type: cylinder, bore: 50 mm, rod_diameter: 30 mm, stroke: 100 mm,
                    dead_volume_A: 0.05 L, dead_volume_B: 0.05 L, cushion_length: 60 mm}
            connections:
              - [cyl.A, cyl.B, tank.port]
        """)

"""Orifice, relief, check, servo and open-centre valves against hand results."""
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from tests.conftest import run

RHO = 860.0


def test_orifice_steady_pressure_matches_turbulent_law():
    q, cd, a = 1e-4, 0.65, 2e-6
    r = run(f"""
        simulation: {{t_end: 0.2 s, output_step: 1 ms}}
        components:
          src: {{type: flow_source, flow: {q}}}
          vol: {{type: volume, volume: 0.1 L}}
          ori: {{type: orifice, area: {a}, discharge_coefficient: {cd}, transition_pressure: 100}}
          tank: {{type: tank}}
        connections:
          - [src.port, vol.port, ori.A]
          - [ori.B, tank.port]
    """)
    dp = RHO / 2 * (q / (cd * a)) ** 2
    assert r["ori.dp"][-1] == pytest.approx(dp, rel=1e-6)
    assert r["ori.q"][-1] == pytest.approx(q, rel=1e-6)


def test_orifice_area_from_signal():
    r = run("""
        simulation: {t_end: 0.4 s, output_step: 1 ms}
        components:
          src: {type: flow_source, flow: 1e-4}
          vol: {type: volume, volume: 0.1 L}
          ori: {type: orifice, transition_pressure: 100}
          area: {type: step, initial: 2 mm^2, final: 1 mm^2, time: 0.2 s}
          tank: {type: tank}
        connections:
          - [src.port, vol.port, ori.A]
          - [ori.B, tank.port]
          - [area.out, ori.area]
    """)
    i1, i2 = np.searchsorted(r.t, 0.19), -1
    assert r["ori.dp"][i2] / r["ori.dp"][i1] == pytest.approx(4.0, rel=1e-5)


def relief_circuit(q_pump, extra=""):
    return f"""
        simulation: {{t_end: 0.5 s, output_step: 1 ms}}
        components:
          tank: {{type: tank}}
          src: {{type: flow_source, flow: {q_pump}}}
          vol: {{type: volume, volume: 1 L}}
          rv: {{type: relief_valve, cracking_pressure: 20 MPa, flow_gradient: 1e-8,
                max_flow: 0.01, {extra}}}
        connections:
          - [src.port, vol.port, rv.P]
          - [rv.T, tank.port]
    """


@pytest.mark.parametrize("extra", ["time_constant: 0", "time_constant: 5 ms"])
def test_blocked_pump_settles_at_relief_pressure_of_its_slope(extra):
    """All flow over the relief: Q = k_cs (dp - p_c) sqrt(dp / p_ref), solved by brentq."""
    q = 5e-4
    r = run(relief_circuit(q, extra))
    dp = brentq(lambda dp: 1e-8 * (dp - 20e6) * math.sqrt(dp / 7e6) - q, 20e6, 30e6, xtol=1e-6)
    assert r["vol.p"][-1] - 101325 == pytest.approx(dp, rel=1e-7)
    assert r["rv.q"][-1] == pytest.approx(q, rel=1e-6)
    assert r["vol.p"].max() < 21.5e6


@pytest.mark.parametrize("droop", ["", "flow_force_gradient: 2e-9,"])
def test_relief_passes_nothing_below_shut_below_and_flows_above(droop):
    """``shut_below`` (what diagnose relies on to skip a relief's probe where
    it cannot open): the kernel's flow is exactly 0 a few Pa below it and not
    0 just above the end of the rounded corner; for the setting and flow
    gradient of the valve and for others put in their place."""
    import hydrasim
    from tests.conftest import circuit

    def flow(dp, crack=20e6, k_cs=1e-8):
        c = circuit(f"""
            simulation: {{t_end: 0.05 s, output_step: 1 ms}}
            components:
              hi: {{type: pressure_source, pressure: {101325 + dp}}}
              rv: {{type: relief_valve, cracking_pressure: {crack}, flow_gradient: {k_cs},
                    max_flow: 0.01, {droop}}}
              tank: {{type: tank}}
            connections:
              - [hi.port, rv.P]
              - [rv.T, tank.port]
        """)
        r = hydrasim.simulate(c)
        assert r["rv.P.p"][-1] - r["rv.T.p"][-1] == pytest.approx(dp, abs=1e-3)
        return c.component("rv"), float(np.max(np.abs(r["rv.q"])))
    rv, _ = flow(1e6)
    for crack, k_cs in ((20e6, 1e-8), (19e6, 1e-8), (20e6, 2e-9)):
        shut = rv.shut_below(crack, k_cs)
        assert 0.0 < 20e6 - shut < 0.2 * 20e6
        assert flow(shut - 5.0, crack, k_cs)[1] == 0.0
        assert flow(crack, crack, k_cs)[1] > 0.0


def test_relief_hysteresis_opens_high_reseats_low_and_holds_between():
    """A relief with a 2 MPa hysteresis on a slowly swept pressure (20 +- 3
    MPa, 0.25 Hz; lag 1 ms): it stays shut until p_crack + p_h/2 on the
    rise, passes flow down to p_crack - p_h/2 on the fall, follows the
    opening branch Q = k_cs (dp - p_crack - p_h/2) sqrt(dp/p_ref) while it
    opens and the closing one (+ p_h/2) while it closes, and holds its
    opening in between (hand results)."""
    p_c, h, k_cs = 20e6, 2e6, 1e-9
    r = run(f"""
        simulation: {{t_end: 4 s, output_step: 1 ms}}
        components:
          sweep: {{type: sine, amplitude: 3 MPa, frequency: 0.25 Hz, offset: {101325 + p_c}}}
          hi: {{type: pressure_source}}
          rv: {{type: relief_valve, cracking_pressure: {p_c}, flow_gradient: {k_cs},
                max_flow: 0.005, time_constant: 1 ms, hysteresis: {h}}}
          tank: {{type: tank}}
        connections:
          - [sweep.out, hi.p_set]
          - [hi.port, rv.P]
          - [rv.T, tank.port]
    """)
    t = r.t
    dp = r["rv.P.p"] - r["rv.T.p"]
    q = r["rv.q"]
    rising = (t < 1.0)
    falling = (t > 1.0) & (t < 3.0)
    corner = 1e-3 * 0.005 / k_cs           # the rounded corner of shut: 1e-3 of full open
    # shut below p_c + h/2 on the first rise, open above it
    assert np.all(q[rising & (dp < p_c + h / 2 - corner)] == 0.0)
    assert np.all(q[rising & (dp > p_c + h / 2 + 5e4)] > 0.0)
    # on the fall it passes flow below p_c + h/2, down to p_c - h/2
    assert np.all(q[falling & (dp < p_c + h / 2 - 1e4) & (dp > p_c - h / 2 + 5e4)] > 0.0)
    below = falling & (dp < p_c - h / 2 - corner)
    t_x = t[below][0]                      # then the lag (1 ms) takes the opening to 0
    assert np.all(q[below & (t > t_x + 0.02)] < 1e-8 * q.max())
    assert np.all(q[falling & (t < t_x) & (dp > p_c - h / 2 + 2 * corner)] > 0.0)

    def branch(d, sign):          # the steady characteristic of each branch
        return k_cs * (d - p_c + sign * h / 2) * np.sqrt(d / 7e6)
    # (a MPa into each branch: there the 1 ms lag is under 0.6 % of the flow)
    op = rising & (dp > p_c + h / 2 + 1e6)
    assert q[op] == pytest.approx(branch(dp[op], -1), rel=0.01)
    # closing, after the band is crossed at the top (dp fell by h from its peak)
    cl = falling & (dp < p_c + 3e6 - h - 2e5) & (dp > p_c - h / 2 + 1e6)
    assert cl.sum() > 100
    assert q[cl] == pytest.approx(branch(dp[cl], +1), rel=0.01)
    # held in between: the opening of the peak while dp falls by less than h
    k = r["rv.opening"]
    top = int(np.argmax(dp))
    held = (t > t[top] + 0.01) & (dp > dp[top] - h + 2e5) & falling
    assert held.sum() > 50
    assert k[held] == pytest.approx(k[top], rel=1e-3)


def test_relief_hysteresis_without_a_lag_is_refused():
    from hydrasim import HydrasimError
    with pytest.raises(HydrasimError, match="hysteresis needs a time_constant"):
        run(relief_circuit(1e-4, "hysteresis: 1 MPa"))


def test_check_valve_blocks_reverse_and_opens_forward():
    r = run("""
        simulation: {t_end: 0.2 s, output_step: 1 ms}
        components:
          hi: {type: pressure_source, pressure: 5 MPa}
          cv_fwd: {type: check_valve, area: 10 mm^2, cracking_pressure: 0.1 MPa}
          cv_rev: {type: check_valve, area: 10 mm^2, cracking_pressure: 0.1 MPa}
          vol: {type: volume, volume: 0.1 L}
          ori: {type: orifice, area: 1 mm^2}
          tank: {type: tank}
        connections:
          - [hi.port, cv_fwd.A, cv_rev.B]
          - [cv_fwd.B, cv_rev.A, vol.port, ori.A]
          - [ori.B, tank.port]
    """)
    assert r["cv_fwd.q"][-1] > 5e-5
    assert r["cv_fwd.q"][-1] == pytest.approx(r["ori.q"][-1], rel=1e-6)
    assert abs(r["cv_rev.q"][-1]) < 1e-9
    # with the reverse one closed the middle node drops only by the forward valve's drop
    assert r["vol.p"][-1] > 4.5e6


def test_servo_spool_matches_second_order_step_response():
    wn, zeta, xmax = 2 * math.pi * 80, 0.5, 1e-3
    r = run(f"""
        simulation: {{t_end: 0.05 s, output_step: 0.1 ms, rtol: 1e-8}}
        components:
          ps: {{type: pressure_source, pressure: 10 MPa}}
          tank: {{type: tank}}
          valve: {{type: servo_valve, spool_stroke: {xmax}, natural_frequency: 80 Hz,
                  damping: {zeta}, area_gradient: 5 mm}}
          va: {{type: volume, volume: 0.1 L}}
          vb: {{type: volume, volume: 0.1 L}}
          cmd: {{type: step, initial: 0, final: 0.5, time: 0.005 s}}
        connections:
          - [ps.port, valve.P]
          - [tank.port, valve.T]
          - [valve.A, va.port]
          - [valve.B, vb.port]
          - [cmd.out, valve.cmd]
    """)
    t = r.t - 0.005
    wd = wn * math.sqrt(1 - zeta ** 2)
    env = np.exp(-zeta * wn * np.clip(t, 0, None))
    ref = 0.5 * xmax * (1 - env * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta ** 2) * np.sin(wd * t)))
    ref[t < 0] = 0.0
    np.testing.assert_allclose(r["valve.spool"], ref, atol=1e-5 * xmax)


def servo_on_orifice(valve: str, cmd: float, load_area: str, t_end: str = "0.2 s"):
    """A servo valve (spool stroke 1 mm, 200 Hz, Cd 0.6; ``valve``: its other
    parameters) between a 10 MPa supply and a load orifice across A and B."""
    return run(f"""
        simulation: {{t_end: {t_end}, output_step: 1 ms}}
        components:
          ps: {{type: pressure_source, pressure: 10.1 MPa}}
          tank: {{type: tank, pressure: 0.1 MPa}}
          valve: {{type: servo_valve, spool_stroke: 1 mm, natural_frequency: 200 Hz, damping: 1,
                  discharge_coefficient: 0.6, {valve}}}
          load: {{type: orifice, area: {load_area}, discharge_coefficient: 0.6}}
          cmd: {{type: constant, value: {cmd}}}
          va: {{type: volume, volume: 0.1 L}}
          vb: {{type: volume, volume: 0.1 L}}
        connections:
          - [ps.port, valve.P]
          - [tank.port, valve.T]
          - [valve.A, va.port, load.A]
          - [valve.B, vb.port, load.B]
          - [cmd.out, valve.cmd]
    """)


def series_flow(*cd_areas):
    """The flow of equal-law orifices in series across 10 MPa."""
    return math.sqrt(10e6 / sum(RHO / 2 / k ** 2 for k in cd_areas))


def test_servo_valve_null_bias_holds_the_spool_off_centre():
    """Zero command with a 3 % null bias: the spool settles at 0.03 x_max and
    passes P-A the flow of that opening into the load orifice; -3 % opens
    P-B alike (the same flow, the other way). The small opening fills the
    0.1 L chambers with a time constant of about 33 ms: 0.6 s to settle."""
    out = {}
    for b in (0.03, -0.03):
        out[b] = servo_on_orifice(f"area_gradient: 10 mm, null_bias: {b}", 0, "0.2 mm^2", "0.6 s")
        assert out[b]["valve.spool"][-1] == pytest.approx(b * 1e-3, rel=1e-6)
    a = 10e-3 * 0.03e-3
    q = series_flow(0.6 * a, 0.6 * 0.2e-6, 0.6 * a)
    assert out[0.03]["valve.q_A"][-1] == pytest.approx(q, rel=1e-4)
    assert out[-0.03]["valve.q_A"][-1] == pytest.approx(-q, rel=1e-4)


def test_servo_valve_metering_flow_with_overlap():
    """Spool held at 0.6 mm with 0.1 mm overlap: Q = Cd w (x - o) sqrt(2 dp / rho)."""
    w, o, x = 10e-3, 0.1e-3, 0.6e-3
    r = servo_on_orifice(f"area_gradient: {w}, overlap_PA: {o}, overlap_BT: {o}, "
                         f"overlap_PB: {o}, overlap_AT: {o}", 0.6, "2 mm^2")
    a = w * (x - o)
    # three equal-law orifices in series P-A, load, B-T: solve for the flow
    q = series_flow(0.6 * a, 0.6 * 2e-6, 0.6 * a)
    assert r["valve.q_A"][-1] == pytest.approx(q, rel=1e-4)
    assert r["valve.q_P"][-1] == pytest.approx(q, rel=1e-4)
    assert r["valve.q_T"][-1] == pytest.approx(q, rel=1e-4)


#: the test section (its lines inside ``components:``)
SECTION = """
          sec:
            type: open_centre_valve
            spool_stroke: 5 mm
            time_constant: 20 ms
            discharge_coefficient: 0.7
            stroke: [0, 1 mm, 2 mm, 5 mm]
            area_PA: [0, 0, 5 mm^2, 20 mm^2]
            area_PB: [0, 0, 5 mm^2, 20 mm^2]
            area_AT: [0, 0, 6 mm^2, 25 mm^2]
            area_BT: [0, 0, 6 mm^2, 25 mm^2]
            area_bypass: [30 mm^2, 25 mm^2, 10 mm^2, 0]"""


def open_centre(cmd, load_orifice=True):
    return f"""
        simulation: {{t_end: 0.5 s, output_step: 1 ms}}
        components:
          tank: {{type: tank, pressure: 0.1 MPa}}
          src: {{type: flow_source, flow: 60 L/min}}
          vol: {{type: volume, volume: 0.5 L}}{SECTION}
          va: {{type: volume, volume: 0.1 L}}
          vb: {{type: volume, volume: 0.1 L}}
          load: {{type: orifice, area: 10 mm^2, discharge_coefficient: 0.7}}
          cmd: {{type: constant, value: {cmd}}}
        connections:
          - [src.port, vol.port, sec.P, sec.CI]
          - [sec.CO, sec.T, tank.port]
          - [sec.A, va.port, load.A]
          - [sec.B, vb.port, load.B]
          - [cmd.out, sec.cmd]
    """


def test_open_centre_neutral_bypass_pressure():
    r = run(open_centre(0.0))
    q = 1e-3
    dp = RHO / 2 * (q / (0.7 * 30e-6)) ** 2
    assert r["vol.p"][-1] - 0.1e6 == pytest.approx(dp, rel=1e-4)
    assert r["sec.q_bypass"][-1] == pytest.approx(q, rel=1e-6)


def test_open_centre_full_stroke_sends_all_flow_through_load():
    r = run(open_centre(1.0))
    # bypass closed at 5 mm: the whole flow goes P->A->load->B->T
    assert r["sec.q_A"][-1] == pytest.approx(1e-3, rel=1e-5)
    assert abs(r["sec.q_bypass"][-1]) < 1e-9
    assert r["sec.spool"][-1] == pytest.approx(5e-3, rel=1e-3)
    # pressure = sum of three series drops
    dp = sum(RHO / 2 * (1e-3 / (0.7 * a)) ** 2 for a in (20e-6, 10e-6, 25e-6))
    assert r["vol.p"][-1] - 0.1e6 == pytest.approx(dp, rel=1e-4)
    # negative command mirrors it
    rn = run(open_centre(-1.0))
    assert rn["sec.q_B"][-1] == pytest.approx(1e-3, rel=1e-5)


def test_open_centre_metering_and_bypass_gains_scale_the_flow_areas():
    """60 L/min through a section into tank: centred, all of it through the
    bypass; at full stroke with A to tank and CI closed, all of it P->A.
    Each drop is the orifice law on the datasheet area times the gain,
    dp = rho/2 (Q / (Cd g A))^2 (bypass 140 mm^2 at the centre, P-A 110 mm^2
    at full stroke)."""
    text = """
        fluid: {density: 860}
        simulation: {t_end: 0.3 s, output_step: 1 ms, rtol: 1e-8}
        components:
          src: {type: flow_source, flow: 60 L/min}
          vol: {type: volume, volume: 0.1 L}
          tank: {type: tank, pressure: 0.1 MPa}
          vb: {type: volume, volume: 0.1 L}
          cmd: {type: constant, value: CMD}
          section:
            type: open_centre_valve
            spool_stroke: 10 mm
            time_constant: 5 ms
            stroke:      [0, 1.5 mm, 2.5 mm, 3.5 mm, 5 mm, 6.5 mm, 8 mm, 10 mm]
            area_PA:     [0, 0, 4.4 mm^2, 13.2 mm^2, 33 mm^2, 60.5 mm^2, 88 mm^2, 110 mm^2]
            area_PB:     [0, 0, 2.8 mm^2, 8.4 mm^2, 21 mm^2, 38.5 mm^2, 56 mm^2, 70 mm^2]
            area_AT:     [0, 0, 5.6 mm^2, 16.8 mm^2, 42 mm^2, 77 mm^2, 112 mm^2, 140 mm^2]
            area_BT:     [0, 0, 4.4 mm^2, 13.2 mm^2, 33 mm^2, 60.5 mm^2, 88 mm^2, 110 mm^2]
            area_bypass: [140 mm^2, 126 mm^2, 98 mm^2, 63 mm^2, 28 mm^2, 7 mm^2, 0, 0]
            metering_gain: MG
            bypass_gain: BG
            transition_pressure: 100     # Pa: the turbulent law down to small drops
        connections:
          - [src.port, vol.port, section.P, section.CI]
          - [section.CO, section.T, section.A, tank.port]
          - [section.B, vb.port]
          - [cmd.out, section.cmd]
    """
    q, cd, rho = 1e-3, 0.7, 860.0
    for cmd, area, mg, bg in ((0, 140e-6, 1.0, 0.6), (1, 110e-6, 0.8, 1.0)):
        r = run(text.replace("CMD", str(cmd)).replace("MG", str(mg)).replace("BG", str(bg)))
        gain = bg if cmd == 0 else mg
        dp = r["vol.p"][-1] - 0.1e6
        assert dp == pytest.approx(rho / 2 * (q / (cd * gain * area)) ** 2, rel=1e-3)


def test_open_centre_spool_leakage_is_laminar_from_the_work_ports_to_tank():
    """Spool centred (every metering edge closed): 1 L/min pushed into A can
    only leave through the spool clearance, so p_A - p_T = Q / G_leak, and B
    at tank pressure leaks nothing."""
    g = 1e-11
    r = run(f"""
        simulation: {{t_end: 0.5 s, output_step: 1 ms}}
        components:
          tank: {{type: tank, pressure: 0.1 MPa}}
          src: {{type: flow_source, flow: 1 L/min}}
          va: {{type: volume, volume: 0.1 L}}{SECTION}
            leakage: {g}
          cmd: {{type: constant, value: 0}}
        connections:
          - [src.port, va.port, sec.A]
          - [sec.P, sec.CI, sec.CO, sec.T, sec.B, tank.port]
          - [cmd.out, sec.cmd]
    """)
    q = 1e-3 / 60
    assert r["va.p"][-1] - 0.1e6 == pytest.approx(q / g, rel=1e-6)
    assert r["sec.q_A"][-1] == pytest.approx(-q, rel=1e-6)
    assert abs(r["sec.q_B"][-1]) < 1e-12

"""Mechanical loads, motor, sources and PID against closed forms."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tests.conftest import run


def test_mass_spring_damper_oscillation():
    m, k, c = 2.0, 800.0, 4.0
    r = run(f"""
        simulation: {{t_end: 2 s, output_step: 1 ms, rtol: 1e-9}}
        components:
          m: {{type: mass, mass: {m}, x_init: 0.01}}
          s: {{type: spring, stiffness: {k}}}
          d: {{type: damper, damping: {c}}}
        connections:
          - [m.port, s.a, d.a]
    """)
    wn = math.sqrt(k / m)
    z = c / (2 * math.sqrt(k * m))
    wd = wn * math.sqrt(1 - z * z)
    t = r.t
    ref = 0.01 * np.exp(-z * wn * t) * (np.cos(wd * t) + z / math.sqrt(1 - z * z) * np.sin(wd * t))
    np.testing.assert_allclose(r["m.x"], ref, atol=1e-7)
    assert r["s.force"][0] == pytest.approx(k * 0.01)


def test_mass_under_gravity_and_force_source_signal():
    r = run("""
        simulation: {t_end: 0.5 s, output_step: 1 ms}
        components:
          m: {type: mass, mass: 10 kg, gravity: -9.81}
          f: {type: force_source}
          fs: {type: ramp, initial: 0, final: 200 N, t_start: 0, t_end: 0.5}
          vs: {type: velocity_sensor}
        connections:
          - [m.port, f.port, vs.port]
          - [fs.out, f.f_set]
    """)
    # a = (400 t - 98.1) / 10  ->  v = 20 t^2 - 9.81 t
    t = r.t
    np.testing.assert_allclose(r["m.v"], 20 * t ** 2 - 9.81 * t, atol=1e-6)
    np.testing.assert_allclose(r["vs.out"], r["m.v"], rtol=0, atol=1e-15)


def test_motor_with_inertia_and_load_torque():
    """Flow source into motor: omega = Q/D; pressure = (T_load + b omega)/D
    (b = 2 N m s/rad damps the oil-spring/inertia mode, zeta ~ 0.5)."""
    d = 20e-6 / (2 * math.pi)
    r = run("""
        simulation: {t_end: 3 s, output_step: 1 ms, rtol: 1e-8}
        components:
          tank: {type: tank, pressure: 0.1 MPa}
          src: {type: flow_source, flow: 12 L/min}
          vol: {type: volume, volume: 0.2 L}
          mot: {type: fixed_motor, displacement: 20 cm^3/rev}
          j: {type: inertia, inertia: 0.05}
          fr: {type: rotational_friction, viscous_friction: 2}
          tl: {type: torque_source, torque: -30}
          spd: {type: speed_sensor}
        connections:
          - [src.port, vol.port, mot.A]
          - [mot.B, tank.port]
          - [mot.shaft, j.port, fr.port, tl.port, spd.port]
    """)
    omega = 0.2e-3 / d
    assert r["spd.out"][-1] == pytest.approx(omega, rel=1e-6)
    assert r["mot.speed"][-1] == pytest.approx(omega, rel=1e-6)
    assert r["vol.p"][-1] - 0.1e6 == pytest.approx((30 + 2 * omega) / d, rel=1e-6)


def test_body_resting_on_a_stop_is_damped_and_never_held():
    """A mass pressed on its lower stop by gravity and knocked: it rings on
    the stop spring as a linear oscillator, so its speed decays as
    exp(-c t / 2m) (damping acts in both directions). Knocked hard, it
    leaves the stop; the stop never pulls (force >= 0 at the lower stop)."""
    m, k, c = 1000.0, 1e9, 1e5
    def knocked(v0):
        return run(f"""
            simulation: {{t_end: 0.06 s, output_step: 0.02 ms, rtol: 1e-9}}
            components:
              m: {{type: mass, mass: {m}, gravity: -9.81, x_min: 0, stop_stiffness: {k},
                   stop_damping: {c}, x_init: {-m * 9.81 / k}, v_init: {v0}}}
              f: {{type: force_source, force: 0}}
            connections:
              - [m.port, f.port]
        """)
    r = knocked(-0.005)                  # amplitude 5 um < static squeeze 9.8 um
    v = r["m.v"]
    peaks = [i for i in range(1, len(v) - 1) if v[i] > v[i - 1] and v[i] >= v[i + 1] and v[i] > 0]
    rate = -np.polyfit(r.t[peaks], np.log(v[peaks]), 1)[0]
    assert rate == pytest.approx(c / (2 * m), rel=0.02)
    hard = knocked(-2.0)                 # rebounds off the stop into free flight
    assert hard["m.x"].max() > 1e-3
    stop_force = m * (np.gradient(hard["m.v"], hard.t) + 9.81)
    assert stop_force.min() > -1e-3 * stop_force.max()


@pytest.mark.parametrize("kind,params,fn", [
    ("sine", "amplitude: 2, frequency: 5 Hz, phase: 0.3, offset: 1",
     lambda t: 1 + 2 * np.sin(2 * np.pi * 5 * t + 0.3)),
    ("chirp", "amplitude: 1, f_start: 1 Hz, f_end: 11 Hz, duration: 1 s",
     lambda t: np.sin(2 * np.pi * (t + 5 * t ** 2))),
    ("ramp", "initial: 1, final: 3, t_start: 0.2, t_end: 0.6",
     lambda t: np.interp(t, [0.2, 0.6], [1, 3])),
    ("table", "time: [0, 0.5, 1], value: [0, 2 MPa, 1 MPa]",
     lambda t: np.interp(t, [0, 0.5, 1], [0, 2e6, 1e6])),
    # a uniform time grid (as a field log's) takes the search-free lookup
    ("table", "time: [0, 0.25, 0.5, 0.75, 1], value: [0, 2 MPa, 1 MPa, -1 MPa, 0.5 MPa]",
     lambda t: np.interp(t, [0, 0.25, 0.5, 0.75, 1], [0, 2e6, 1e6, -1e6, 0.5e6])),
    ("constant", "value: 34.3 MPa", lambda t: 34.3e6 + 0 * t),
    ("pulse", "base: 1, amplitude: 2, t_start: 0.25, t_end: 0.5",
     lambda t: np.where((t >= 0.25) & (t < 0.5), 3.0, 1.0)),
])
def test_signal_sources_and_integrator(kind, params, fn):
    r = run(f"""
        simulation: {{t_end: 1 s, output_step: 1 ms, rtol: 1e-9}}
        components:
          src: {{type: {kind}, {params}}}
          g: {{type: gain, k: 2, offset: 1}}
          i: {{type: integrator}}
        connections:
          - [src.out, g.in, i.in]
    """)
    np.testing.assert_allclose(r["src.out"], fn(r.t), rtol=1e-9, atol=1e-9 * max(1, abs(fn(r.t)).max()))
    np.testing.assert_allclose(r["g.out"], 2 * fn(r.t) + 1, rtol=1e-9, atol=1e-6)
    if kind == "pulse":     # exact: the trapezoid rule would smear the jumps
        integral = r.t + 2 * np.clip(r.t - 0.25, 0, 0.25)
    else:
        integral = np.concatenate(([0], np.cumsum(np.diff(r.t) * 0.5 * (fn(r.t)[1:] + fn(r.t)[:-1]))))
    scale = max(1.0, abs(integral).max())
    np.testing.assert_allclose(r["i.out"], integral, atol=1e-4 * scale)


def test_pid_first_order_plant_and_anti_windup():
    """PI on an integrator plant x' = u: closed loop x'' + kp x' + ki x = kp r' + ki r;
    with output limits the integral must not wind up."""
    r = run("""
        simulation: {t_end: 3 s, output_step: 1 ms, rtol: 1e-8}
        components:
          sp: {type: step, initial: 0, final: 1, time: 0.0}
          pid: {type: pid, kp: 4, ki: 4}
          plant: {type: integrator}
        connections:
          - [sp.out, pid.setpoint]
          - [plant.out, pid.measurement]
          - [pid.out, plant.in]
    """)
    # critically damped: wn = 2, zeta = 1: x = 1 - exp(-2t) (1 + 2t) + ... with zero at ki/kp:
    # X/R = (kp s + ki)/(s^2 + kp s + ki) = 4(s+1)/(s+2)^2 -> x = 1 - e^{-2t} + 2 t e^{-2t}
    t = r.t
    np.testing.assert_allclose(r["plant.out"], 1 - np.exp(-2 * t) + 2 * t * np.exp(-2 * t),
                               atol=1e-5)
    def limited(kt):
        return run(f"""
            simulation: {{t_end: 3 s, output_step: 1 ms, rtol: 1e-8}}
            components:
              sp: {{type: step, initial: 0, final: 1, time: 0.0}}
              pid: {{type: pid, kp: 4, ki: 4, u_min: -0.5, u_max: 0.5, tracking_gain: {kt}}}
              plant: {{type: integrator}}
            connections:
              - [sp.out, pid.setpoint]
              - [plant.out, pid.measurement]
              - [pid.out, plant.in]
        """)

    lim = limited(1.0)
    assert lim["pid.out"].max() <= 0.5 + 1e-9

    # independent implementation of the documented law (hard clip, back-calculation)
    def rhs(t, s):
        x, i = s
        e = 1.0 - x
        raw = 4 * e + i
        u = min(max(raw, -0.5), 0.5)
        return [u, 4 * e + 1.0 * (u - raw)]

    sol = solve_ivp(rhs, (0, 3), [0.0, 0.0], t_eval=lim.t, rtol=1e-10, atol=1e-12, max_step=1e-3)
    np.testing.assert_allclose(lim["plant.out"], sol.y[0], atol=2e-3)
    # without tracking the integral winds up and the overshoot grows
    wound = limited(0.0)
    assert wound["plant.out"].max() > lim["plant.out"].max() + 0.05


def test_sum_and_pressure_and_angle_sensors():
    """A pressure sensor reads a ramping volume; the sum block subtracts a
    constant; an angle sensor integrates a motor shaft driven at constant speed."""
    r = run("""
        fluid: {bulk_modulus: 1 GPa}
        simulation: {t_end: 0.1 s, output_step: 1 ms, rtol: 1e-9}
        components:
          src: {type: flow_source, flow: 1e-4}
          vol: {type: volume, volume: 1 L}
          ps: {type: pressure_sensor, gain: 1e-6}
          ref: {type: constant, value: 0.101325}
          diff: {type: sum, signs: [1, -1]}
          i: {type: integrator}
          w: {type: constant, value: 5 rad/s}
          j: {type: inertia, inertia: 1, speed_init: 5}
          ang: {type: angle_sensor}
        connections:
          - [src.port, vol.port, ps.port]
          - [ps.out, diff.in1]
          - [ref.out, diff.in2]
          - [diff.out, i.in]
          - [j.port, ang.port]
    """)
    mpa = 1e9 * 1e-4 / 1e-3 * r.t / 1e6                  # gauge pressure in MPa
    np.testing.assert_allclose(r["diff.out"], mpa, atol=1e-9)
    np.testing.assert_allclose(r["i.out"], 0.5 * 100 * r.t ** 2, atol=1e-9)
    np.testing.assert_allclose(r["ang.out"], 5 * r.t, atol=1e-9)

"""Well-posedness faults, each named by component, port and YAML line."""
import pytest

import hydrasim
from hydrasim import HydrasimError
from tests.conftest import circuit


def faults(text):
    with pytest.raises(HydrasimError) as e:
        hydrasim.simulate(circuit(text), t_end=0.01)
    return str(e.value)


def test_unconnected_port_named_with_line():
    msg = faults("""\
components:
  tank: {type: tank}
  pump: {type: fixed_pump, displacement: 10 cm^3/rev, speed: 1000 rpm}
  vol: {type: volume, volume: 1 L}
connections:
  - [tank.port, pump.inlet]
""")
    assert "port pump.outlet (hydraulic)" in msg and "test.yaml:3:" in msg
    assert "port vol.port" in msg


def test_node_without_pressure_reference():
    msg = faults("""\
components:
  src: {type: flow_source, flow: 1 L/min}
  o1: {type: orifice, area: 1 mm^2}
  o2: {type: orifice, area: 1 mm^2}
  vol: {type: volume, volume: 1 L}
  tank: {type: tank}
connections:
  - [src.port, o1.A]
  - [o1.B, o2.A, o2.B]
  - [vol.port, tank.port]
""")
    assert "no pressure reference" in msg and "src.port" in msg


def test_two_boundaries_on_one_node():
    msg = faults("""\
components:
  t1: {type: tank}
  t2: {type: tank}
  vol: {type: volume, volume: 1 L}
connections:
  - [t1.port, t2.port, vol.port]
""")
    assert "held by 2 boundaries" in msg


def test_algebraic_signal_loop_and_unconnected_signal():
    msg = faults("""\
components:
  g1: {type: gain}
  g2: {type: gain}
  i: {type: integrator}
  v: {type: servo_valve, spool_stroke: 1 mm, natural_frequency: 50 Hz, area_gradient: 1 mm}
  vol: {type: volume, volume: 1 L}
connections:
  - [g1.out, g2.in]
  - [g2.out, g1.in, i.in]
  - [v.P, v.T, v.A, v.B, vol.port]
""")
    assert "algebraic loop in signals" in msg and "g1" in msg
    assert "signal input v.cmd" in msg


def test_an_integrator_breaks_a_signal_loop():
    c = circuit("""\
simulation: {t_end: 1 s, rtol: 1e-9}
components:
  g: {type: gain, k: -2}
  i: {type: integrator, init: 1}
connections:
  - [i.out, g.in]
  - [g.out, i.in]
""")
    r = hydrasim.simulate(c)
    assert r["i.out"][-1] == pytest.approx(pytest.importorskip("math").exp(-2), rel=1e-5)


def test_kind_mismatch_and_bad_signal_connection():
    msg = faults("""\
components:
  m: {type: mass, mass: 1}
  vol: {type: volume, volume: 1 L}
  c1: {type: constant, value: 1}
  c2: {type: constant, value: 2}
connections:
  - [m.port, vol.port]
  - [c1.out, c2.out]
""")
    assert "different kinds" in msg and "test.yaml:7" in msg
    assert "exactly one signal output" in msg and "test.yaml:8" in msg


def test_optional_signal_needs_parameter_when_free():
    msg = faults("""\
components:
  tank: {type: tank}
  pump: {type: fixed_pump, displacement: 10 cm^3/rev}
  vol: {type: volume, volume: 1 L}
connections:
  - [tank.port, pump.inlet]
  - [pump.outlet, vol.port]
""")
    assert "connect the signal input pump.speed or give the parameter 'speed'" in msg


def test_state_names_and_algebraic_index():
    from hydrasim.assembly import assemble
    c = circuit("""\
components:
  tank: {type: tank}
  src: {type: flow_source, flow: 1 L/min}
  o1: {type: orifice, area: 1 mm^2}
  o2: {type: orifice, area: 1 mm^2}
  vol: {type: volume, volume: 1 L}
connections:
  - {node: supply, ports: [src.port, vol.port, o1.A]}
  - [o1.B, o2.A]
  - [o2.B, tank.port]
""")
    m = assemble(c)
    assert m.state_names == ["supply.p", "o1.B.p", "tank.volume"]
    assert list(m.algebraic_idx) == [1]
    assert m.pattern[1, 0] and m.pattern[1, 1] and not m.pattern[0, 2]


def test_circuit_without_states_and_undetermined_state():
    msg = faults("""\
components:
  t1: {type: pressure_source}
  t2: {type: pressure_source, pressure: 1 MPa}
  o: {type: orifice, area: 1 mm^2}
connections:
  - [t1.port, o.A]
  - [o.B, t2.port]
""")
    assert "no states" in msg
    # a body without mass that nothing pushes: its velocity is in no equation
    msg = faults("""\
components:
  s: {type: position_sensor}
  s2: {type: position_sensor}
  g: {type: gain}
  g2: {type: gain}
connections:
  - [s.port, s2.port]
  - [s.out, g.in]
  - [s2.out, g2.in]
""")
    assert "is not determined by any equation" in msg and "s.port.v" in msg

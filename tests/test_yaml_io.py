"""YAML loading: every fault with file:line, the quoted line, a caret and a
suggestion; all faults of a file together."""
import pytest

import hydrasim
from hydrasim import HydrasimError
from tests.conftest import circuit

GOOD = """
components:
  tank: {type: tank}
  src: {type: flow_source, flow: 1 L/min}
  vol: {type: volume, volume: 1 L}
  ori: {type: orifice, area: 1 mm^2}
connections:
  - [src.port, vol.port, ori.A]
  - [ori.B, tank.port]
"""


def test_good_circuit_loads_with_units():
    c = circuit(GOOD)
    assert c.component("src")["flow"] == pytest.approx(1e-3 / 60)
    assert c.component("ori")["area"] == pytest.approx(1e-6)
    assert len(c.physical_nodes()) == 2


def errors_of(text):
    with pytest.raises(HydrasimError) as e:
        hydrasim.simulate(circuit(text), t_end=0.01)
    return e.value


def test_unknown_type_key_and_port_are_all_reported_with_lines_and_hints():
    text = """\
components:
  tank: {type: tnak}
  src: {type: flow_source, flwo: 1 L/min}
  vol: {type: volume, volume: 1 L}
connections:
  - [src.prt, vol.port]
"""
    err = errors_of(text)
    msg = str(err)
    assert len(err.diagnostics) == 3
    assert "test.yaml:2:" in msg and "'tank'" in msg          # did you mean 'tank'
    assert "test.yaml:3:" in msg and "'flow'" in msg
    assert "test.yaml:6:" in msg and "'port'" in msg
    assert "^" in msg                                           # caret under the text


def test_wrong_unit_and_negative_values():
    text = """\
components:
  tank: {type: tank}
  cyl: {type: cylinder, bore: 34.3 MPa, rod_diameter: 30 mm, stroke: -1 m,
        dead_volume_A: 1 L, dead_volume_B: 1 L}
"""
    msg = str(errors_of(text))
    assert "is a pressure, but a value in m" in msg
    assert "must be greater than zero" in msg


def test_rod_larger_than_bore():
    text = """\
components:
  cyl: {type: cylinder, bore: 50 mm, rod_diameter: 60 mm, stroke: 1 m,
        dead_volume_A: 1 L, dead_volume_B: 1 L}
"""
    assert "must be smaller than the bore" in str(errors_of(text))


def test_syntax_error_points_to_line():
    err = errors_of("components:\n  tank: {type: tank\n  x: 1\n")
    assert "YAML syntax error" in str(err) and "test.yaml:" in str(err)


def test_duplicate_component_names():
    err = errors_of("components:\n  a: {type: tank}\n  a: {type: tank}\n")
    assert "duplicate key 'a'" in str(err)
    assert "test.yaml:3" in str(err)


def test_empty_and_binary_files(tmp_path):
    p = tmp_path / "empty.yaml"
    p.write_text("")
    with pytest.raises(HydrasimError, match="empty"):
        hydrasim.load_circuit(p)
    b = tmp_path / "bin.yaml"
    b.write_bytes(b"\x00\x01\x02")
    with pytest.raises(HydrasimError, match="binary"):
        hydrasim.load_circuit(b)
    with pytest.raises(HydrasimError, match="cannot read"):
        hydrasim.load_circuit(tmp_path / "missing.yaml")


def test_missing_required_parameter_names_unit():
    err = errors_of("components:\n  v: {type: volume}\n")
    assert "missing required parameter 'volume'" in str(err)
    assert "m^3" in str(err)


def test_a_switch_setting_takes_true_or_false_only():
    ok = circuit("simulation: {algebraic_error_test: true}\n" + GOOD)
    assert ok.settings.algebraic_error_test is True
    assert circuit(GOOD).settings.algebraic_error_test is False       # the default
    msg = str(errors_of("simulation:\n  algebraic_error_test: 1\n" + GOOD))
    assert "test.yaml:2:" in msg
    assert "simulation.algebraic_error_test: expected true or false, got 1" in msg

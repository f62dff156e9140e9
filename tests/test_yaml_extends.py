"""A circuit file that extends another (``extends:``): what it inherits,
what it sets over the base, what it removes, where faults are reported,
and calibrated copies of it."""
import numpy as np
import pytest

import hydrasim
from hydrasim import HydrasimError
from hydrasim.calibration.yaml_edit import calibrated_text
from hydrasim.compare import channel_map
from tests.conftest import ROOT

CIRCUITS = ROOT / "circuits"


def values(c, name):
    return {k: (tuple(np.ravel(v)) if isinstance(v, np.ndarray) else v)
            for k, v in c.component(name).values.items()}


def test_the_soil_circuit_is_the_datasheet_circuit_and_its_soil():
    base = hydrasim.load_circuit(CIRCUITS / "excavator_20t.yaml")
    soil = hydrasim.load_circuit(CIRCUITS / "excavator_20t_soil.yaml")
    assert set(soil.components) == set(base.components) | {"soil"}
    for name in base.components:
        assert values(soil, name) == values(base, name), name
    assert soil.channels == base.channels
    assert soil.name == "FG-200 20 t excavator with soil"
    assert soil.settings == base.settings and soil.fluid == base.fluid
    # every base connection kept, the soil's ten signals added (the turning moment's two)
    assert {(s, d) for s, d, _ in base.signals} < {(s, d) for s, d, _ in soil.signals}
    assert len(soil.signals) == len(base.signals) + 10
    # where each part was declared
    assert soil.locations["soil"].file.endswith("excavator_20t_soil.yaml")
    assert soil.locations["pump1"].file.endswith("excavator_20t.yaml")


def test_the_autodig_circuit_removes_the_commands_and_grows_the_arm_nodes():
    soil = hydrasim.load_circuit(CIRCUITS / "excavator_20t_soil.yaml")
    auto = hydrasim.load_circuit(CIRCUITS / "excavator_20t_autodig.yaml")
    gone = {"boom_cmd", "arm_cmd", "bucket_cmd"}
    assert gone <= set(soil.components) and not gone & set(auto.components)
    assert not any(s[0] in gone or d[0] in gone for s, d, _ in auto.signals)
    assert auto.channels == {}
    assert auto.component("boom_cyl")["p_A_init"] == pytest.approx(10.07e6)
    assert auto.component("boom_cyl")["bore"] == soil.component("boom_cyl")["bore"]
    assert auto.component("soil")["critical_depth"] == 0.0
    assert auto.component("soil")["width"] == soil.component("soil")["width"]
    nodes = {nd.name: set(nd.members) for nd in auto.physical_nodes()}
    assert ("arm_p_cap", "port") in nodes["arm_cyl_A"]
    assert {("arm_cyl", "rod"), ("arm_pos", "port"), ("att", "arm_cyl")} <= \
        next(m for m in nodes.values() if ("arm_cyl", "rod") in m)


def write(p, text):
    p.write_text(text)
    return p


def test_overrides_removals_channels_and_paths_from_another_folder(tmp_path):
    """A file elsewhere extends the datasheet circuit: its linkage file is
    still read from the base's folder; a parameter set over a base
    component, a component of another type in place of one, a component
    removed with its ports, a channel's lag over the base's trace."""
    base = CIRCUITS / "excavator_20t.yaml"
    p = write(tmp_path / "variant.yaml", f"""
extends: {base}
components:
  boom_cyl: {{coulomb_friction: 2 kN}}
  others1: {{type: hose, length: 1 m, diameter: 20 mm}}
  bucket_cmd: null
  bucket_constant: {{type: constant, value: 0.3}}
connections:
  - [bucket_constant.out, bucket_valve.cmd]
channels:
  compare:
    boom_cyl.p_cap: {{lag: 5 ms}}
    pump2.p: null
  groups: null
""")
    c = hydrasim.load_circuit(p)
    b = hydrasim.load_circuit(base)
    assert c.component("boom_cyl")["coulomb_friction"] == 2000.0
    assert c.component("boom_cyl")["bore"] == b.component("boom_cyl")["bore"]
    assert c.component("others1").type_name == "hose"
    assert "bucket_cmd" not in c.components
    assert c.signal_source()[("bucket_valve", "cmd")] == ("bucket_constant", "out")
    _, chans, _ = channel_map(c)
    cap = next(ch for ch in chans if ch.column == "boom_cyl.p_cap")
    assert cap.trace == "boom_cyl.p_cap" and cap.lag == pytest.approx(0.005)
    assert "groups" not in c.channels and "bucket.cmd" in c.channels["drive"]
    assert "pump2.p" not in c.channels["compare"] and "pump1.p" in c.channels["compare"]
    assert c.component("att").linkage is not None


def test_faults_are_reported_in_the_file_that_has_them(tmp_path):
    base = write(tmp_path / "base.yaml", """name: base
components:
  tank: {type: tank}
  pump: {type: fixed_pump, displacement: 10 cm^3/rev, speed: 1500 rpm, colour: red}
  v: {type: volume, volume: 1 L}
connections:
  - [tank.port, pump.inlet]
  - [pump.outlet, v.port]
""")
    child = write(tmp_path / "child.yaml", """extends: base.yaml
components:
  v: {volume: 2 L, colur: blue}
""")
    with pytest.raises(HydrasimError) as e:
        hydrasim.load_circuit(child)
    text = str(e.value)
    assert f"{base}:4:" in text and "colour" in text          # the base's own fault
    assert f"{child}:3:" in text and "colur" in text          # the child's
    folder = write(tmp_path / "folder.yaml", "extends: .\n")
    with pytest.raises(HydrasimError, match=r"folder.yaml:1:10: 'extends: .': this is a folder"):
        hydrasim.load_circuit(folder)
    missing = write(tmp_path / "missing.yaml", "extends: nowhere.yaml\n")
    with pytest.raises(HydrasimError, match=r"missing.yaml:1:10: 'extends: nowhere.yaml'"):
        hydrasim.load_circuit(missing)
    a = write(tmp_path / "a.yaml", "extends: b.yaml\n")
    write(tmp_path / "b.yaml", "extends: a.yaml\n")
    with pytest.raises(HydrasimError, match="goes round in a circle: a.yaml -> b.yaml -> a.yaml"):
        hydrasim.load_circuit(a)
    write(tmp_path / "broken.yaml", "components:\n  tank: {type: tank\n")
    bad = write(tmp_path / "on_broken.yaml", "extends: broken.yaml\n")
    with pytest.raises(HydrasimError, match="broken.yaml:3:1: YAML syntax error"):
        hydrasim.load_circuit(bad)


def test_a_calibrated_copy_of_an_extending_file_sets_over_the_base(tmp_path):
    """calibrate / diagnose / oil-column write a copy of the user's file: for a
    file that extends another, a changed parameter of a base component and a
    base channel's lag go in as overrides; the copy loads with them, the
    user's text above them unchanged."""
    src = (CIRCUITS / "excavator_20t_soil.yaml").read_text()
    new = calibrated_text(src, [("boom_cyl.coulomb_friction", 17627.2, "N"),
                                ("boom_cyl.friction_smoothing", 0.05, "m/s"),
                                ("soil.phi", 25.0, "deg"),
                                ("channel:arm_cyl.p_cap.lag", 0.0046, "s")], ["test"])
    out = tmp_path / "soil_calibrated.yaml"
    out.write_text(new.replace("extends: excavator_20t.yaml",
                               f"extends: {CIRCUITS / 'excavator_20t.yaml'}"))
    c = hydrasim.load_circuit(out)
    assert c.component("boom_cyl")["coulomb_friction"] == pytest.approx(17627.2)
    assert c.component("boom_cyl")["friction_smoothing"] == pytest.approx(0.05)
    assert c.component("boom_cyl_2")["coulomb_friction"] == 0.0
    assert np.degrees(c.component("soil")["phi"]) == pytest.approx(25.0)
    _, chans, _ = channel_map(c)
    lag = {ch.column: ch.lag for ch in chans}
    assert lag["arm_cyl.p_cap"] == pytest.approx(0.0046) and lag["arm_cyl.p_rod"] == 0.0
    assert new.count("boom_cyl:") == 1
    assert src.splitlines()[0] in new


def test_an_override_or_removal_of_a_component_the_base_lacks_names_the_close_ones(tmp_path):
    p = write(tmp_path / "typo.yaml", f"""extends: {CIRCUITS / 'excavator_20t.yaml'}
components:
  boom_cy: {{coulomb_friction: 2 kN}}
  bucket_cmdd: null
""")
    with pytest.raises(HydrasimError) as e:
        hydrasim.load_circuit(p)
    text = str(e.value)
    assert "typo.yaml:3:3: 'boom_cy' has no 'type'" in text and "boom_cyl" in text
    assert "typo.yaml:4:3: 'bucket_cmdd: null' removes" in text and "bucket_cmd" in text


def test_a_line_goes_in_between_where_the_base_joined_two_ports():
    """tests/diagnose/pump_lift_lines.yaml: the base's [valve.A, cyl.A] taken
    out (``{remove: [...]}``) and a hose put in between."""
    base = hydrasim.load_circuit(ROOT / "tests" / "diagnose" / "pump_lift.yaml")
    lines = hydrasim.load_circuit(ROOT / "tests" / "diagnose" / "pump_lift_lines.yaml")

    def node_of(c, port):
        return next(set(nd.members) for nd in c.physical_nodes() if port in nd.members)
    assert ("cyl", "A") in node_of(base, ("valve", "A"))
    assert node_of(lines, ("valve", "A")) == {("valve", "A"), ("line_A", "A")}
    assert node_of(lines, ("cyl", "B")) == {("cyl", "B"), ("line_B", "B")}
    assert lines.channels["compare"]["supply.p"] == "supply.p"

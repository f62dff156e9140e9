"""The valves' metering read from the logs (hydrasim.diagnose.metering):
recovered from simulated logs of a section cut otherwise than its tables,
read as declared on the field logs, and refused with the reason when the
logs cannot tell it."""
import numpy as np
import pytest

import hydrasim
from hydrasim.cli import main
from hydrasim.diagnose import metering as ME
from hydrasim.errors import HydrasimError
from hydrasim.fielddata import read_log
from tests.calibration.synthetic import make_log
from tests.conftest import ROOT

OC = ROOT / "tests" / "diagnose" / "oc_lift.yaml"
TRACES = ("cyl.x [m]", "cyl.p_cap [Pa]", "cyl.p_rod [Pa]", "supply.p [Pa]")
FIELD = ROOT / "data" / "excavator-field"


def staircase(t):
    """Part openings held 0.4 s each, lifting then lowering."""
    up = (0.38, 0.42, 0.47, 0.55, 0.6, 0.7)
    u = np.zeros_like(t)
    for k, c in enumerate(up):
        u[(t >= 0.2 + 0.4 * k) & (t < 0.6 + 0.4 * k)] = c
    for k, c in enumerate((-0.3, -0.45, -0.7)):
        u[(t >= 2.8 + 0.4 * k) & (t < 3.2 + 0.4 * k)] = c
    return u


# the pump of the excavator's section (210 L/min): its centre bypass then holds the
# supply well above the load at part stroke, as the excavator's does
PUMP = {"pump.displacement": 140e-6 / (2 * np.pi)}


def lift():
    c = hydrasim.load_circuit(OC)
    c.component("pump").values["displacement"] = PUMP["pump.displacement"]
    return c


def lift_log(tmp_path, gain):
    p = make_log(tmp_path / f"lift_{gain}.csv", {"section.metering_gain": gain, **PUMP},
                 noise=0.002, circuit=OC, cmd=staircase, t_end=4.2, traces=TRACES)
    return read_log(p)


@pytest.mark.parametrize("gain", [1.0, 0.7])
def test_the_meter_in_area_is_read_from_a_lift_cut_otherwise(tmp_path, gain):
    """The lift run with its section's metering at ``gain`` of the tables
    and read against the tables as declared: every well-filled bin of the
    lifting edge (P-A) reads ``gain`` of its declared area to 8 %, whatever
    the load (the area comes from the orifice law between the measured
    pressures and the cylinder's speed, through the spool's 43 ms lag)."""
    m = ME.read_metering(lift(), [lift_log(tmp_path, gain)])
    pa = next(e for e in m.edges if e.edge == "P-A")
    assert pa.cylinders == [("cyl", "A")] and pa.supply == "supply.p"
    full = [b for b in pa.bins if b.n >= 20]
    assert len(full) >= 3, m.text()
    for b in full:
        assert b.ratio == pytest.approx(gain, rel=0.08), m.text()
    assert pa.ratio() == pytest.approx(gain, rel=0.05)


def test_an_over_running_load_is_left_out(tmp_path):
    """Lowering the 2 t mass, the rod side (P-B) is fed below 1 MPa: the
    anti-cavitation check may feed it too, so those samples are not read
    (a bin of them would read the check's flow as the edge's)."""
    lg = lift_log(tmp_path, 1.0)
    m = ME.read_metering(lift(), [lg])
    pb = next(e for e in m.edges if e.edge == "P-B")
    lowering = (staircase(lg.t) < 0) & (np.gradient(lg.column("cyl.x"), lg.t) < -1e-3)
    assert lowering.sum() > 100
    assert np.median(lg.column("cyl.p_rod")[lowering]) < ME.MIN_PORT
    assert pb.samples < 0.1 * lowering.sum()


def test_the_field_valves_meter_near_their_datasheet():
    """The seven field logs through the excavator circuit: every bin of 50 or
    more samples of the boom's, arm's and bucket's meter-in edges reads
    within 20 % of the datasheet's table (2026-12-18: 0.84-0.97 over 18
    bins), the digs' part strokes included; the supply is the pump's gauge,
    the travel the linkage's cylinder length."""
    logs = [read_log(FIELD / f"{n}.csv") for n in
            ("boom_updown", "arm_inout", "bucket_curldump", "boom_bucket_combined",
             "dig_surface", "dig_1m", "dig_2m")]
    m = ME.read_metering(hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t_soil.yaml"),
                         logs)
    got = {(e.valve, e.edge): e for e in m.edges}
    assert set(got) == {(v, e) for v in ("boom_valve", "arm_valve", "bucket_valve")
                        for e in ("P-A", "P-B")}
    assert got["boom_valve", "P-A"].cylinders == [("boom_cyl", "A"), ("boom_cyl_2", "A")]
    assert got["arm_valve", "P-A"].supply == "pump2.p"
    full = [b for e in m.edges for b in e.bins if b.n >= 50]
    assert len([b for b in full if b.hi <= 5e-3]) >= 6        # the part strokes are read
    for e in m.edges:
        for b in e.bins:
            if b.n >= 50:
                assert 0.8 <= b.ratio <= 1.2, (e.valve, e.edge, b)


def test_against_the_replay_the_method_s_bias_cancels(tmp_path):
    """The lift cut to 0.7 of its tables, read against its circuit's replay
    of the same log (declared 1.0): measured over replayed is 0.7 to 5 % in
    every bin both fill; the clean lift reads 1.0 so."""
    c = lift()
    for gain in (0.7, 1.0):
        lg = lift_log(tmp_path, gain)
        m = ME.read_metering(c, [lg], against=ME.replay_logs(c, [lg], workers=1))
        pa = next(e for e in m.edges if e.edge == "P-A")
        both = [b for b in pa.bins if b.n >= 20 and b.model_n >= 20]
        assert len(both) >= 3, m.text()
        for b in both:
            assert b.against_model == pytest.approx(gain, rel=0.05), m.text()
        assert "measured / replay" in m.text()


def test_what_the_logs_cannot_tell_is_refused_with_the_reason(tmp_path):
    c = hydrasim.load_circuit(OC)
    lg = lift_log(tmp_path, 1.0)
    del c.channels["compare"]["supply.p"]
    with pytest.raises(HydrasimError, match="supply node 'supply'"):
        ME.read_metering(c, [lg])
    no_valve = hydrasim.load_circuit(ROOT / "tests" / "calibration" / "servo_lift.yaml")
    with pytest.raises(HydrasimError, match="no open_centre_valve"):
        ME.read_metering(no_valve, [lg])
    # a log without the supply's column: the log, the column and who needs it
    p = tmp_path / "short.csv"
    p.write_text("time [s],cmd [1],cyl.x [m],cyl.p_cap [Pa],cyl.p_rod [Pa]\n"
                 "0,0,0.1,3e6,1e5\n0.01,0,0.1,3e6,1e5\n")
    with pytest.raises(HydrasimError, match="no column 'supply.p'.*metering check"):
        ME.read_metering(hydrasim.load_circuit(OC), [read_log(p)])


def test_the_command_line_reads_and_plots(tmp_path, capsys):
    lg = lift_log(tmp_path, 0.7)
    rc = main(["metering", str(OC), lg.path, "--plot", str(tmp_path / "plots")])
    out = capsys.readouterr().out
    assert rc == 0
    assert "section P-A" in out and "off its table" in out and "0.7" in out
    png = tmp_path / "plots" / "metering.png"
    assert png.stat().st_size > 10_000
    assert main(["metering", str(OC), lg.path, "--min-drop", "two bar"]) == 1
    assert "--min-drop" in capsys.readouterr().err
    circ = tmp_path / "lift.yaml"                   # the lift with its pump, as a variant
    circ.write_text(f"extends: {OC}\ncomponents:\n  pump: {{displacement: 140 cm^3/rev}}\n")
    assert main(["metering", str(circ), lg.path, "--replay", "--workers", "1"]) == 0
    out = capsys.readouterr().out
    assert "measured / replay" in out and "off the model's replay" in out


def test_diagnose_reports_the_meter_in_edges_beside_the_effects(tmp_path, capsys):
    """`hydrasim diagnose` on an open-centre circuit adds the meter-in edges
    read from the fit logs against the given circuit's replay to its report:
    the lift cut to 0.7 reads 0.7 of its replay there, flagged, beside the
    valve_metering effect the loop fits."""
    circ = tmp_path / "lift.yaml"
    circ.write_text(f"extends: {OC}\ncomponents:\n  pump: {{displacement: 140 cm^3/rev}}\n")
    fit = lift_log(tmp_path, 0.7)
    hold = read_log(make_log(tmp_path / "hold.csv", {"section.metering_gain": 0.7, **PUMP},
                             noise=0.002, seed=2, circuit=OC, cmd=staircase, t_end=4.2,
                             traces=TRACES))
    rc = main(["diagnose", str(circ), fit.path, "--holdout", hold.path, "--effects",
               "valve_metering", "--workers", "1", "-o", str(tmp_path / "rep")])
    out = capsys.readouterr().out
    assert rc == 0
    assert "meter-in edges from the fit logs against the circuit's replay: off" in out
    assert "section P-A" in out
    report = (tmp_path / "rep" / "report.md").read_text()
    assert "## The valves' meter-in edges" in report and "measured / replay" in report
    rows = [ln for ln in report.splitlines() if ln.startswith("  | 5.0-6.5 |")]
    assert rows and float(rows[0].split("|")[-2]) == pytest.approx(0.7, rel=0.05)

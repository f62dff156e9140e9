"""The oil column measured from held cylinders (hydrasim.diagnose.oil_column):
logs made with a known bulk modulus, hose volume and pressure-sensor lag on
tests/diagnose/held_lift.yaml (a 10 t load ringing on the shut oil column
after each stop), analysed with the circuit's other (declared) values; and
the bundled excavator logs against their datasheet."""
import math

import numpy as np
import pytest

import hydrasim
from hydrasim.components.sources import Table
from hydrasim.compare import first_order_lag
from hydrasim.diagnose import diagnose
from hydrasim.diagnose import oil_column as OC
from hydrasim.fielddata import read_log
from tests.conftest import ROOT

LIFT = ROOT / "tests" / "diagnose" / "held_lift.yaml"
FIELD = ROOT / "data" / "excavator-field"
BETA, HOSE, LAG = 1.2e9, 1.6e-3, 5e-3        # the truth; the circuit declares 1.5 GPa, 1 L, 0


def lifts(t, starts=(0.3, 1.5, 2.7, 3.9, 5.1)):
    """Five lifts of 0.45 s, each followed by a hold, then two lowerings."""
    up = sum(np.where((t > a) & (t < a + 0.45), 1.0, 0.0) for a in starts)
    down = sum(np.where((t > a) & (t < a + 0.5), -0.8, 0.0) for a in (6.3, 7.5))
    return up + down


def held_log(path, beta=BETA, hose=HOSE, lag=LAG, wall=None, cmd=lifts, seed=1, t_end=9.0):
    """A 500 Hz log of the lift: position with 2 um noise, pressures read
    through a first-order lag with 20 kPa noise."""
    c = hydrasim.load_circuit(LIFT)
    c.fluid.bulk_modulus = beta
    for h in ("hose_A", "hose_B"):
        c.component(h).values["volume"] = hose
        if wall:
            c.component(h).values["viscoelastic_bulk_modulus"] = wall
    dt = 0.002
    t = np.arange(0.0, t_end + dt / 2, dt)
    u = cmd(t)
    c.graph.nodes["cmd"]["component"] = Table.from_arrays("cmd", t, u)
    r = hydrasim.simulate(c, t_end=t_end, output_step=dt)
    rng = np.random.default_rng(seed)
    x = np.interp(t, r.t, r["cyl.x"]) + 2e-6 * rng.standard_normal(len(t))
    ps = [np.interp(t, r.t, r[k]) for k in ("cyl.p_cap", "cyl.p_rod")]
    ps = [(first_order_lag(t, p, lag) if lag else p) + 2e4 * rng.standard_normal(len(t))
          for p in ps]
    np.savetxt(path, np.column_stack([t, u, x] + ps), delimiter=",", comments="", fmt="%.9g",
               header="time [s],cmd [1],cyl.x [m],cyl.p_cap [Pa],cyl.p_rod [Pa]")
    return read_log(path)


def test_the_held_lift_gives_bulk_modulus_port_volume_and_lag(tmp_path):
    circuit = hydrasim.load_circuit(LIFT)
    oc = OC.measure(circuit, [held_log(tmp_path / "a.csv")])
    assert oc.identified and len(oc.chambers) >= 4
    assert oc.bulk_modulus == pytest.approx(BETA, rel=0.02)
    assert oc.bulk_modulus_ci[0] < BETA < oc.bulk_modulus_ci[1] * 1.01
    port = HOSE + 0.3e-3                                   # the hose and the dead volume
    assert oc.port_volume["cyl"] == pytest.approx(port, rel=0.05)
    assert oc.lag == pytest.approx(LAG, rel=0.05)
    assert oc.lossless and oc.oil_damping < 1e-3             # the oil itself loses nothing
    # the ringing mass on the oil spring is the load's (10 t), its loss the
    # cylinder's viscous friction (5 kN s/m, the circuit's only loss when shut)
    assert oc.ring_downs and all(rd.mass == pytest.approx(1e4, rel=0.05) for rd in oc.ring_downs)
    assert all(rd.viscous == pytest.approx(5000.0, rel=0.1) for rd in oc.ring_downs)
    got = {k: v for k, v, _ in oc.changes(circuit)}
    assert got["cyl.viscous_friction"] == pytest.approx(5000.0, rel=0.1)
    assert got["fluid.bulk_modulus"] == oc.bulk_modulus
    assert got["hose_A.volume"] == pytest.approx(HOSE, rel=0.06)
    assert got["channel:cyl.p_cap.lag"] == got["channel:cyl.p_rod.lag"] == oc.lag
    applied = OC.apply(circuit, oc)
    assert len(applied) == len(got) and circuit.fluid.bulk_modulus == oc.bulk_modulus
    assert circuit.channels["compare"]["cyl.p_cap"] == {"trace": "cyl.p_cap", "lag": oc.lag}


def test_readings_without_lag_get_none(tmp_path):
    oc = OC.measure(hydrasim.load_circuit(LIFT), [held_log(tmp_path / "a.csv", lag=0.0)])
    assert oc.bulk_modulus == pytest.approx(BETA, rel=0.02)
    assert abs(oc.lag) < 2e-4
    assert not any(k.startswith("channel:") for k, _, _ in oc.changes(
        hydrasim.load_circuit(LIFT)))


def test_a_lossy_hose_wall_shows_as_an_oil_side_loss(tmp_path):
    """Viscoelastic hose walls (1 GPa creep modulus, 50 ms) damp the ringing
    in the oil: the apparent lag falls with the chamber's share of hose."""
    oc = OC.measure(hydrasim.load_circuit(LIFT), [held_log(tmp_path / "a.csv", wall=1e9)])
    assert oc.identified and oc.oil_loss_ci[1] < 0.0 and not oc.lossless
    assert oc.oil_damping > 0.01


def test_too_few_windows_is_said_not_guessed(tmp_path):
    one = held_log(tmp_path / "a.csv", cmd=lambda t: lifts(t, (0.3,)) * (t < 1.0), t_end=2.0)
    oc = OC.measure(hydrasim.load_circuit(LIFT), [one])
    assert not oc.identified and oc.changes(hydrasim.load_circuit(LIFT)) == []
    assert "at least 3" in oc.text()
    blind = hydrasim.load_circuit(LIFT)                  # no channel reads the position
    del blind.channels["compare"]["cyl.x"]
    oc = OC.measure(blind, [one])
    assert not oc.identified and "no compared channel reads its position" in oc.text()


def test_the_excavator_logs_against_their_datasheet():
    """The bundled free-air logs: one effective bulk modulus explains every
    shut chamber of the three cylinders, and the port volumes, less the
    cylinders' dead volumes, are the datasheet's 'hoses 1.5 L per port' (one
    hose per valve port: the circuit's boom, two cylinders, declared 3 L)."""
    circuit = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t.yaml")
    logs = [read_log(FIELD / f"{n}.csv") for n in ("boom_updown", "arm_inout",
                                                     "bucket_curldump")]
    oc = OC.measure(circuit, logs)
    assert len(oc.chambers) >= 10 and oc.fit_error < 0.01
    for a in oc.actuators:
        hose = oc.port_volume[a.name] - a.dead_cap
        assert hose == pytest.approx(1.5e-3, rel=0.12), a.name
    assert oc.lossless                    # the ringing's loss is in the mechanics
    assert 0.0 < oc.lag_ci[0] <= oc.lag <= oc.lag_ci[1] < 0.01


def test_diagnose_measures_the_oil_column_first(tmp_path):
    """diagnose(oil_column=True) on logs with the truth's oil column: it sets
    the measured values, the holdout cost falls, and the metrics before are
    the given circuit's."""
    fit = held_log(tmp_path / "fit.csv")
    hold = held_log(tmp_path / "hold.csv", cmd=lambda t: lifts(t, (0.5, 2.0, 3.5)), seed=2)
    d = diagnose(hydrasim.load_circuit(LIFT), [fit], [hold], workers=2,
                 effects=["coulomb_friction"], oil_column=True)
    assert d.oil_column.identified and d.oil_column_applied
    fit0, fit1, hold0, hold1 = d.oil_column_costs
    assert hold1 < 0.5 * hold0 and fit1 < 0.5 * fit0
    nr = lambda rows: float(np.mean([m.nrmse for m in rows if "p_" in m.channel]))  # noqa: E731
    assert nr(d.after_holdout) < 0.6 * nr(d.before_holdout)
    assert not math.isnan(d.oil_column.bulk_modulus)
    from hydrasim.diagnose import report
    said = report.text(d)
    assert "set in the circuit before the loop: fluid.bulk_modulus" in said
    assert f"holdout cost {hold0:.4g} -> {hold1:.4g}" in said
    # the residual plots' runs are the report's models: before the given
    # circuit, after the measured oil column with the fitted values (their RMS
    # errors the metrics'; the plots had shown the given circuit's oil column
    # with the fitted values)
    c = hydrasim.load_circuit(LIFT)
    rp, before, after = report.before_after(d, c, hold, min(float(c.settings.rtol), 1e-7))
    for rows, sim in ((d.before_holdout, before), (d.after_holdout, after)):
        for m in rows:
            err = sim[m.channel] - rp.measured[m.channel]
            assert float(np.sqrt(np.mean(err ** 2))) == pytest.approx(m.rmse, rel=1e-3), \
                m.channel


def test_diagnose_on_the_command_line_measures_the_oil_column_unless_told_not_to(tmp_path):
    """`hydrasim diagnose` measures the oil column first by default: the
    measured bulk modulus goes into the diagnosed circuit, its header says so,
    and the library leaves out the effects it pinned; `--no-oil-column`
    measures nothing and offers the whole library."""
    import shutil
    import subprocess
    import sys
    circuit = tmp_path / "lift.yaml"
    shutil.copy(LIFT, circuit)
    fit = held_log(tmp_path / "fit.csv")
    hold = held_log(tmp_path / "hold.csv", cmd=lambda t: lifts(t, (0.5, 2.0, 3.5)), seed=2)
    improved = tmp_path / "lift.diagnosed.yaml"
    said = {}
    for flag in ([], ["--no-oil-column"]):
        p = subprocess.run([sys.executable, "-m", "hydrasim.cli", "diagnose", str(circuit),
                            fit.path, "--holdout", hold.path, "--effects",
                            "coulomb_friction,bulk_modulus", "--max-effects", "1",
                            "-o", str(tmp_path / "rep"), *flag],
                           capture_output=True, text=True, timeout=600)
        assert p.returncode == 0, p.stderr
        said[tuple(flag)] = (p.stderr, improved.read_text(),
                             hydrasim.load_circuit(improved).fluid.bulk_modulus)
    err, text, beta = said[()]
    assert "oil column applied: fluid.bulk_modulus" in err
    assert "bulk_modulus" in err.split("left out of the library")[0].splitlines()[-1]
    assert "diagnose: 1 candidate effects" in err
    assert "# oil column measured from the fit logs' held cylinders" in text
    assert beta == pytest.approx(BETA, rel=0.02)
    err, text, beta = said[("--no-oil-column",)]
    assert "oil column" not in err and "oil column measured" not in text
    assert "diagnose: 2 candidate effects" in err


def test_oil_column_on_the_command_line(tmp_path):
    """`hydrasim oil-column CIRCUIT LOG -o NEW`: the report, a new circuit
    file with the measured values that loads, the user's file untouched; -o
    onto an input is refused with a clear message."""
    import shutil
    import subprocess
    import sys
    circuit = tmp_path / "lift.yaml"
    shutil.copy(LIFT, circuit)
    before = circuit.read_bytes()
    log = held_log(tmp_path / "held.csv")
    out = tmp_path / "lift.measured.yaml"
    run = lambda *a: subprocess.run([sys.executable, "-m", "hydrasim.cli", "oil-column",   # noqa
                                     str(circuit), log.path, *a], capture_output=True,
                                    text=True, timeout=300)
    p = run("-o", str(out))
    assert p.returncode == 0, p.stderr
    assert "effective bulk modulus 1.20" in p.stdout and "pressure readings lag 5.0" in p.stdout
    assert circuit.read_bytes() == before
    c = hydrasim.load_circuit(out)
    assert c.fluid.bulk_modulus == pytest.approx(BETA, rel=0.02)
    assert c.component("hose_A")["volume"] == pytest.approx(HOSE, rel=0.06)
    assert "# oil column measured by hydrasim" in out.read_text()
    p = run("-o", str(circuit))
    assert p.returncode != 0 and "Traceback" not in p.stderr
    assert circuit.read_bytes() == before
    # written away from a circuit that names a file by a relative path: refused, said why
    away = tmp_path / "excavator.measured.yaml"
    p = subprocess.run([sys.executable, "-m", "hydrasim.cli", "oil-column",
                        str(ROOT / "circuits" / "excavator_20t.yaml"),
                        str(FIELD / "boom_updown.csv"), str(FIELD / "arm_inout.csv"),
                        "-o", str(away)], capture_output=True, text=True, timeout=300)
    assert p.returncode == 1 and "nothing written" in p.stderr and "relative" in p.stderr
    assert "Traceback" not in p.stderr and not away.exists()


def test_apply_reads_a_declared_lag_given_with_its_unit(tmp_path):
    """A channel that declares its lag with a unit ("2 ms"): apply reports the
    old value in SI and replaces it with the measured one."""
    circuit = hydrasim.load_circuit(LIFT)
    circuit.channels["compare"]["cyl.p_cap"] = {"trace": "cyl.p_cap", "lag": "2 ms"}
    oc = OC.measure(circuit, [held_log(tmp_path / "a.csv")])
    done = OC.apply(circuit, oc)
    assert f"channel:cyl.p_cap.lag: 0.002 -> {oc.lag:.6g}" in done
    assert circuit.channels["compare"]["cyl.p_cap"]["lag"] == oc.lag


def test_a_log_without_an_actuators_columns_is_named_not_passed_over(tmp_path):
    """A log lacking the columns that read an actuator (its command, position,
    chamber pressures) says which, instead of '0 held windows' alone."""
    f = tmp_path / "short.csv"
    f.write_text("time [s],boom.cmd [1]\n0,0\n0.1,0\n0.2,0.5\n")
    oc = OC.measure(hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t.yaml"),
                    [read_log(f)])
    assert not oc.identified
    assert ("boom_cyl: log short has no column 'boom_cyl.length', 'boom_cyl.p_cap', "
            "'boom_cyl.p_rod'") in oc.text()
    assert "arm_cyl: log short has no column 'arm.cmd'," in oc.text()

"""Property-based fuzzing (hypothesis): valid circuits and logs are mutated at
random; every outcome must be a valid result or a HydrasimError with a
message: never another exception, a hang, an exception swallowed inside the
compiled residual, or a result with non-finite values.

Budget: ``HYDRASIM_FUZZ_EXAMPLES`` examples per property (default 60 in the
test suite, derandomised so CI is repeatable; by hand e.g.
``HYDRASIM_FUZZ_EXAMPLES=3000 HYDRASIM_FUZZ_RANDOM=1 pytest tests/robustness/test_fuzz.py``).
"""
import copy
import os
import textwrap

import numpy as np
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import hydrasim
from hydrasim import HydrasimError
from hydrasim.assembly import assemble
from hydrasim.fielddata import read_log
from tests.conftest import ROOT

N = int(os.environ.get("HYDRASIM_FUZZ_EXAMPLES", "60"))
FUZZ = settings(max_examples=N, deadline=None, derandomize=not os.environ.get("HYDRASIM_FUZZ_RANDOM"),
                suppress_health_check=list(HealthCheck), database=None)

SEEDS = {name: yaml.safe_load((ROOT / "circuits" / f"{name}.yaml").read_text())
         for name in ("servo_position", "open_centre_lift", "mts_actuator")}
SEEDS["relief"] = yaml.safe_load(textwrap.dedent("""
    simulation: {t_end: 0.05 s}
    components:
      tank: {type: tank}
      pump: {type: fixed_pump, displacement: 10 cm^3/rev, speed: 1500 rpm}
      relief: {type: relief_valve, cracking_pressure: 20 MPa, max_flow: 100 L/min}
      vol: {type: volume, volume: 1 L}
      ori: {type: orifice, area: 2 mm^2}
      chk: {type: check_valve, area: 5 mm^2, cracking_pressure: 0.1 MPa}
    connections:
      - [tank.port, pump.inlet, relief.T, chk.B]
      - [pump.outlet, vol.port, relief.P, ori.A]
      - [ori.B, chk.A]
"""))

VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, -1, 1, 1e-300, 1e300, -1e9, 2**63, True, None, "", "abc", [], {},
                     [1, 2], {"a": 1}, "12 mm", "-3 MPa", "0 L", "1e40 Pa", "5 rpm", "10 kg",
                     "34.3 MPa", "120 mm", "1 L/min", "nan", "inf", "1 m/s^2", ".5", "1e-12",
                     "\x00", "𝛽", "1 1 1", "[1,2]", "{}", "100 %", "2 degC"]),
    st.text(max_size=12))


def _is_number(text):
    try:
        float(text)
        return True
    except ValueError:
        return False


@st.composite
def mutated_circuit(draw):
    name = draw(st.sampled_from(sorted(SEEDS)))
    doc = copy.deepcopy(SEEDS[name])
    doc.setdefault("simulation", {})
    doc["simulation"]["t_end"] = "0.02 s"
    for _ in range(draw(st.integers(1, 4))):
        comps = doc.get("components") or {}
        names = list(comps)
        kind = draw(st.sampled_from(["scale", "scale", "scale", "scale",
                                     "param", "param", "param", "drop_param", "drop_comp",
                                     "type", "conn_drop", "conn_edit", "conn_dup", "top",
                                     "settings", "fluid"]))
        if kind in ("scale", "param", "drop_param", "type") and names:
            c = comps[draw(st.sampled_from(names))]
            if not isinstance(c, dict):
                continue
            keys = [k for k in c if k != "type"] or ["type"]
            if kind == "scale":     # a plausible but different machine: value x 1e-3..1e3
                k = draw(st.sampled_from(keys))
                f = 10 ** draw(st.floats(-3, 3))
                v = c.get(k)
                if isinstance(v, (int, float)) and not isinstance(v, bool):
                    c[k] = v * f
                elif isinstance(v, str) and v.split() and _is_number(v.split()[0]):
                    num, *unit = v.split()
                    c[k] = " ".join([repr(float(num) * f)] + unit)
            elif kind == "param":
                c[draw(st.sampled_from(keys + ["bore", "volume", "area", "leakage"]))] = \
                    draw(VALUES)
            elif kind == "drop_param":
                c.pop(draw(st.sampled_from(keys)), None)
            else:
                c["type"] = draw(st.sampled_from(["tank", "volume", "orifice", "cylinder",
                                                  "servo_valve", "pid", "mass", "nonsense"]))
        elif kind == "drop_comp" and names:
            comps.pop(draw(st.sampled_from(names)))
        elif kind.startswith("conn") and doc.get("connections"):
            conns = doc["connections"]
            k = draw(st.integers(0, len(conns) - 1))
            if kind == "conn_drop":
                conns.pop(k)
            elif kind == "conn_dup":
                conns.append(copy.deepcopy(conns[k]))
            else:
                item = conns[k]
                ports = item["ports"] if isinstance(item, dict) else item
                if isinstance(ports, list) and ports:
                    j = draw(st.integers(0, len(ports) - 1))
                    ports[j] = draw(st.one_of(
                        st.sampled_from([f"{n}.{p}" for n in names for p in
                                         ("port", "A", "B", "P", "T", "out", "in", "rod", "x")]
                                        or ["a.b"]),
                        st.text(max_size=8)))
        elif kind == "top":
            doc[draw(st.sampled_from(["componets", "initial", "channels", "name", "fluid"]))] = \
                draw(VALUES)
        elif kind == "settings":
            doc["simulation"][draw(st.sampled_from(["rtol", "output_step", "max_step",
                                                    "max_steps", "p_limit"]))] = draw(VALUES)
        else:
            doc.setdefault("fluid", {})
            if isinstance(doc["fluid"], dict):
                doc["fluid"][draw(st.sampled_from(["bulk_modulus", "density", "air_fraction",
                                                   "viscosity", "cavitation_pressure"]))] = \
                    draw(VALUES)
    text = yaml.safe_dump(doc, sort_keys=False, allow_unicode=True)
    # and sometimes damage the text itself
    cut = draw(st.sampled_from(["none", "none", "none", "truncate", "drop_line", "insert"]))
    lines = text.splitlines(keepends=True)
    if cut == "truncate":
        text = text[:draw(st.integers(0, len(text)))]
    elif cut == "drop_line" and lines:
        lines.pop(draw(st.integers(0, len(lines) - 1)))
        text = "".join(lines)
    elif cut == "insert":
        k = draw(st.integers(0, len(text)))
        text = text[:k] + draw(st.sampled_from([":", "- ", "{", "]", "\t", "&a", "*a", "!!python/object:os.system", "\n  x: 1\n", "#"])) + text[k:]
    return text


def _check_result(r):
    for name in r.names:
        v = r[name]
        assert np.all(np.isfinite(v)), f"{name} has non-finite values in a 'successful' result"


@FUZZ
@given(mutated_circuit())
def test_mutated_circuits_give_a_result_or_a_clean_error(capfd, text):
    try:
        c = hydrasim.loads_circuit(text, "fuzz.yaml")
        c.settings.max_steps = min(c.settings.max_steps, 20000)
        c.settings.t_end = min(c.settings.t_end, 0.02)
        c.settings.output_step = max(min(c.settings.output_step, 1e-3), 1e-5)
        r = hydrasim.simulate(assemble(c))
        _check_result(r)
    except HydrasimError as exc:
        assert str(exc).strip(), "an error without a message"
    err = capfd.readouterr().err
    assert "Exception ignored" not in err and "Traceback" not in err, err


LOG_HEAD, *LOG_ROWS = (ROOT / "data" / "excavator-field" / "boom_updown.csv").read_text() \
    .splitlines()[:41]

CELLS = st.sampled_from(["", "nan", "NaN", "inf", "-inf", "1e999", "abc", "1,5", "0x10", " ",
                         "1e-320", "--1", "1.0.0", "\"3\"", "NULL", "-0"])


@st.composite
def mutated_log(draw):
    head = LOG_HEAD.split(",")
    rows = [r.split(",") for r in LOG_ROWS]
    for _ in range(draw(st.integers(1, 5))):
        kind = draw(st.sampled_from(["cell", "cell", "unit", "drop_cell", "swap", "dup",
                                     "drop_rows", "header", "time"]))
        i = draw(st.integers(0, len(rows) - 1)) if rows else 0
        j = draw(st.integers(0, len(head) - 1))
        if kind == "cell" and rows:
            rows[i][min(j, len(rows[i]) - 1)] = draw(CELLS)
        elif kind == "unit":
            name = head[j].split("[")[0].strip()
            head[j] = f"{name} [{draw(st.sampled_from(['', 'bar', 'm', 'Pa', 'xyz', 's', 'ms', 'deg', '%', '1/0', 'kg']))}]"
        elif kind == "drop_cell" and rows and rows[i]:
            rows[i].pop(min(j, len(rows[i]) - 1))
        elif kind == "swap" and len(rows) > 1:
            k = draw(st.integers(0, len(rows) - 1))
            rows[i], rows[k] = rows[k], rows[i]
        elif kind == "dup" and rows:
            rows.insert(i, list(rows[i]))
        elif kind == "drop_rows":
            rows = rows[:draw(st.integers(0, len(rows)))]
        elif kind == "header":
            head[j] = draw(st.text(max_size=10))
        elif kind == "time" and rows:
            rows[i][0] = draw(st.sampled_from(["0", "-1", "1e9", "nan", rows[0][0]]))
    return "\n".join([",".join(head)] + [",".join(r) for r in rows]) + "\n"


@FUZZ
@given(mutated_log())
def test_mutated_logs_give_a_log_or_a_clean_error(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("fuzz") / "log.csv"
    path.write_text(text)
    try:
        log = read_log(path)
    except HydrasimError as exc:
        assert str(exc).strip()
        return
    assert len(log.t) >= 2 and np.all(np.diff(log.t) > 0) and np.all(np.isfinite(log.t))
    for name, col in log.columns.items():
        assert len(col) == len(log.t)
        assert not np.any(np.isinf(col)), f"{name}: infinite values accepted"

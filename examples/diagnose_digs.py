#!/usr/bin/env python3
"""The model-improvement loop on the excavator's field digs (issue 6), with
the 1 m dig held out of everything:

1. the soil (the deep-cut law: critical depth, no surcharge, the rake
   offset, unit mass held at 1700 kg/m^3) is fitted on the statics of
   dig_surface and dig_2m only (``hydrasim.soil.estimate.fit_fee_rake``) and
   written into the soil circuit in memory;
2. ``diagnose`` runs on dig_surface and dig_2m with the whole effect library
   and scores its candidates on dig_1m;  ``--hold dig_surface`` / ``--hold
   dig_2m`` hold out another dig instead (leave-one-dig-out);
3. prints the rounds, the per-channel table, and the held-out dig's arm and
   bucket pressures against the issue's goal (R >= 0.97, NRMSE <= 5 %); with
   ``--plot DIR`` the residual plot of the held-out dig.

``--free-air``: fit on boom_updown and arm_inout as well and hold out
boom_bucket_combined as well (digs and free-air logs in one run; each log
replays in the terrain its meta records).

``--soil-types``: the digs' metas name their soil (dig_surface and dig_1m:
sandy loam; dig_2m: loamy sand, loose, dry). The soil is then fitted by
type (``hydrasim.soil.soil_types.fit_fee_soils``: a strength per soil type,
the rake offset and the fill relief per type, or shared where a type's digs
never fill the bucket, and each type's turning resistance from the digs'
moment) on the other two digs, and the
held-out dig gets its own type's strength; when no fit dig is of its type
it gets the other soil's, and the report says so. The circuit holds one
``fee_soil`` per soil type (``hydrasim.soil.soil_types.add_soil``) and each
log runs in the one its meta names, so ``diagnose`` runs on both fit digs.

``--hydraulics FILE``: start from the hydraulics a diagnosis of the free-air
logs found: every value that FILE (the ``.diagnosed.yaml`` that ``hydrasim
diagnose circuits/excavator_20t.yaml ...`` wrote; docs/diagnose.md's dig
figures: ``--depth 1``, the measured oil column alone) changed from
``circuits/excavator_20t.yaml`` is carried into the soil circuit (the same
machine, the same component names), before the soil fit and the loop.

    python examples/diagnose_digs.py [--hold DIG] [--plot docs] [--free-air]
        [--hydraulics excavator_20t.diagnosed.yaml] [--soil-types]
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import os
import pathlib
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import hydrasim  # noqa: E402
from hydrasim.diagnose import diagnose  # noqa: E402
from hydrasim.diagnose import report  # noqa: E402
from hydrasim.fielddata import read_log  # noqa: E402
from hydrasim.soil import estimate as E  # noqa: E402
from hydrasim.soil import soil_types as ST  # noqa: E402
from hydrasim.soil.dig import DigGeometry, Machine, from_log  # noqa: E402

DIGS = ["dig_surface", "dig_1m", "dig_2m"]
GOAL = ("arm_cyl.p_cap", "arm_cyl.p_rod", "bucket_cyl.p_cap", "bucket_cyl.p_rod")
# the dig loop does not measure the oil column again: the hydraulics come from
# the free-air diagnosis (--hydraulics, which measured it) or the datasheet, and
# the figures of docs/diagnose.md's dig section were measured so. (The digs'
# held cylinders give the same bulk modulus and reading lag, docs/oil-column.md,
# but their ring-downs' friction law is not told apart.)
DIG_OIL_COLUMN = False


def soil_from_statics(circuit, logs) -> E.FEEFit:
    """The deep-cut soil fitted on the logs' statics, written into circuit."""
    machine = dataclasses.replace(Machine.from_circuit(circuit), rake_offset=0.0)
    geom = DigGeometry.concat([from_log(machine, lg) for lg in logs])
    fit = E.fit_fee_rake(geom, surcharge=0.0, fixed={"gamma": 1700.0})
    soil = circuit.component("soil")
    for key, v in zip(("phi", "delta", "cohesion", "density"), fit.values):
        soil.values[key] = float(v)
    soil.values["critical_depth"] = fit.critical_depth
    soil.values["surcharge"] = 0.0
    soil.values["rake_offset"] = fit.rake_offset
    return fit


def soil_by_type(circuit, fit_digs, held) -> tuple[ST.SoilsFit, str]:
    """The fill relief fitted per soil type on ``fit_digs``' statics, one
    ``fee_soil`` per type in ``circuit`` (the circuit's ``soil`` for the
    first, :func:`hydrasim.soil.soil_types.add_soil` for the others; each log
    then runs in the soil its meta names). When no fit dig is of the held-out
    log's type, a model without a soil name, with the first type's values,
    serves it (a prediction across soils). Returns the fit and a line saying which soil the held-out dig got."""
    machine = dataclasses.replace(Machine.from_circuit(circuit), rake_offset=0.0)
    fit = ST.fit_fee_soils(ST.geometries_by_soil(machine, fit_digs))
    types = list(fit.soils)
    want = ST.soil_type(held)
    soil = circuit.component("soil")
    soil.values.update(fit.component_values(types[0]))
    soil.values["soil_name"] = types[0]
    for k, name in enumerate(types[1:], start=2):
        ST.add_soil(circuit, f"soil_{k}", name, fit.component_values(name))
    if want not in fit.soils:       # a model for any other soil: the first type's
        ST.add_soil(circuit, "soil_other", "", fit.component_values(types[0]))
    if want in fit.soils:
        return fit, f"the held-out dig's soil ({want}) fitted on the digs of that soil"
    return fit, (f"no fit dig is of the held-out dig's soil ({want}): it gets the "
                 f"{types[0]}'s strength (a prediction across soils)")


def carry_over(circuit, diagnosed: str, datasheet: str) -> list[str]:
    """Set in ``circuit`` every fluid setting, component parameter and compared
    channel's reading (lag, gain, offset) that the circuit file ``diagnosed``
    changed from ``datasheet`` (components and channels of the same name);
    returns them as "name.param: old -> new"."""
    a, b = hydrasim.load_circuit(datasheet), hydrasim.load_circuit(diagnosed)
    changed = []
    for f in dataclasses.fields(b.fluid):
        old, new = getattr(a.fluid, f.name), getattr(b.fluid, f.name)
        if old != new:
            setattr(circuit.fluid, f.name, new)
            changed.append(f"fluid.{f.name}: {old:.6g} -> {new:.6g}")
    comps = circuit.components
    for name, comp in b.components.items():
        if name not in comps or name not in a.components:
            continue
        for key, new in comp.values.items():
            old = a.component(name).values.get(key)
            if isinstance(new, float) and isinstance(old, float) and old != new and \
                    not (math.isnan(old) and math.isnan(new)):
                comps[name].values[key] = new
                changed.append(f"{name}.{key}: {old:.6g} -> {new:.6g}")
    # the compared channels' readings (a lag, an offset, a gain the diagnosis set)
    from hydrasim.compare import channel_map, set_reading
    before = {c.column: c for c in channel_map(a)[1]}
    for c in channel_map(b)[1]:
        o = before.get(c.column)
        if o is None or c.column not in circuit.channels["compare"]:
            continue
        for key in ("lag", "gain", "offset"):
            if getattr(c, key) != getattr(o, key):
                set_reading(circuit, c.column, key, getattr(c, key))
                changed.append(f"channel {c.column}.{key}: {getattr(o, key):.6g} -> "
                               f"{getattr(c, key):.6g}")
    return changed


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--circuit", default=str(ROOT / "circuits" / "excavator_20t_soil.yaml"))
    ap.add_argument("--logs", default=str(ROOT / "data" / "excavator-field"))
    ap.add_argument("--plot", help="folder for the held-out dig's residual plot")
    ap.add_argument("--hold", default="dig_1m", choices=DIGS,
                    help="the dig held out of the soil fit and of diagnose (default dig_1m)")
    ap.add_argument("--free-air", action="store_true",
                    help="free-air logs too (fit boom_updown, arm_inout; hold out "
                    "boom_bucket_combined)")
    ap.add_argument("--hydraulics", help="a diagnosed free-air circuit whose changes from "
                    "circuits/excavator_20t.yaml are carried into the soil circuit first")
    ap.add_argument("--soil-types", action="store_true",
                    help="fit the soil per soil type (the logs' metas) with the fill relief, "
                    "one soil model per type, each log in its own")
    args = ap.parse_args(argv)
    circuit = hydrasim.load_circuit(args.circuit)
    if args.hydraulics:
        changed = carry_over(circuit, args.hydraulics,
                             str(ROOT / "circuits" / "excavator_20t.yaml"))
        print(f"hydraulics from {args.hydraulics}: " + ("; ".join(changed) or "nothing changed"))
    logs = pathlib.Path(args.logs)
    FIT, HOLD = [n for n in DIGS if n != args.hold], [args.hold]
    digs = [read_log(logs / f"{n}.csv") for n in FIT]
    fit_logs = digs + ([read_log(logs / f"{n}.csv") for n in ("boom_updown", "arm_inout")]
                       if args.free_air else [])
    hold = [read_log(logs / f"{n}.csv") for n in HOLD +
            (["boom_bucket_combined"] if args.free_air else [])]
    t0 = time.perf_counter()
    if args.soil_types:
        return by_soil_type(circuit, digs, fit_logs, hold, FIT, args)
    soil = soil_from_statics(circuit, digs)
    v = soil.values
    print(f"soil on the statics of {' and '.join(FIT)}: critical depth "
          f"{soil.critical_depth:.3f} m, rake offset {math.degrees(soil.rake_offset):.1f} "
          f"deg, phi {math.degrees(v[0]):.1f} deg, delta "
          f"{math.degrees(v[1]):.1f} deg, c {v[2] / 1e3:.1f} kPa, gamma {v[3]:.0f} kg/m^3; force "
          f"RMS {soil.rms / 1e3:.1f} kN ({soil.seconds:.1f} s)\n")
    d = diagnose(circuit, fit_logs, hold, oil_column=DIG_OIL_COLUMN)
    print(report.text(d))
    print(f"\n{time.perf_counter() - t0:.0f} s")
    goal_lines(d.before_holdout, d.after_holdout)
    _plot(d, circuit, hold, args.plot)
    return d


def goal_lines(before, after):
    print("\nheld-out dig against the goal (R >= 0.97, NRMSE <= 5 %):")
    for a, b in zip(before, after):
        if a.channel in GOAL:
            ok = "meets" if b.r >= 0.97 and b.nrmse <= 0.05 else "short of"
            print(f"  {a.phase} {a.channel:18s} R {a.r:.3f} -> {b.r:.3f}, NRMSE "
                  f"{100 * a.nrmse:.1f} -> {100 * b.nrmse:.1f} % ({ok} it)")


def by_soil_type(circuit, digs, fit_logs, hold, fit_names, args):
    """``--soil-types``: the soil by type (:func:`soil_by_type`), then the loop on
    the fit digs, each in its own soil."""
    t0 = time.perf_counter()
    fit, line = soil_by_type(circuit, digs, hold[0])
    print(f"soil by type on the tip forces of {' and '.join(fit_names)} ({fit.seconds:.1f} s), the "
          f"law {'shared' if fit.shared else 'of each type, a fill relief borrowed' if fit.borrowed else 'of each type'}; force RMS {fit.rms / 1e3:.1f} kN")
    for name, sf in fit.soils.items():
        v = sf.values
        print(f"  {name}: phi {math.degrees(v[0]):.1f} deg, delta {math.degrees(v[1]):.1f} deg, "
              f"c {v[2] / 1e3:.1f} kPa, gamma {v[3]:.0f} kg/m^3 (held); {fit.law_text(name)}; "
              f"{sf.n} samples, force RMS {sf.rms / 1e3:.1f} kN")
    print(line + "\n")
    d = diagnose(circuit, fit_logs, hold, oil_column=DIG_OIL_COLUMN)
    print(report.text(d))
    print(f"\n{time.perf_counter() - t0:.0f} s")
    goal_lines(d.before_holdout, d.after_holdout)
    _plot(d, circuit, hold, args.plot)
    return d


def _plot(d, circuit, hold, folder):
    """``--plot``: the held-out dig's residual plot into ``folder``."""
    if folder:
        os.makedirs(folder, exist_ok=True)
        for p in report.plots(d, circuit, hold[:1], folder, 1e-7):
            print(f"wrote {p}")


if __name__ == "__main__":
    main()

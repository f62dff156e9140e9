"""The ``hydrasim`` command line.

    hydrasim simulate CIRCUIT.yaml [--t-end 2] [-o out.csv]
    hydrasim compare CIRCUIT.yaml LOG.csv [-o report]
    hydrasim calibrate CIRCUIT.yaml LOG.csv... --fit COMP.PARAM[=LOW..HIGH] [-o OUT.yaml]
    hydrasim diagnose CIRCUIT.yaml LOG.csv... --holdout LOG.csv [--no-oil-column] [-o report_dir]
    hydrasim oil-column CIRCUIT.yaml LOG.csv... [-o MEASURED.yaml]
    hydrasim plan CIRCUIT.yaml [--candidates 100] [--scheduler ADDRESS] [-o report_dir]
    hydrasim surrogate train CIRCUIT.yaml LOG.csv... [--holdout LOG.csv] [-o nets.json]
    hydrasim surrogate evaluate NETS.json CIRCUIT.yaml LOG.csv...
    hydrasim energy CIRCUIT.yaml [--t-end 2]
    hydrasim validate CIRCUIT.yaml
    hydrasim types [TYPE]

Errors end with a non-zero exit code and one explained paragraph per fault,
never a Python traceback (exit 1: bad input or a solver failure, with the
results so far written to NAME.partial.csv; 130: Ctrl-C, likewise; 3: an
internal error, with the traceback in a file for a bug report).
"""
from __future__ import annotations

import argparse
import os
import sys
import time

from hydrasim.errors import Diagnostic, HydrasimError, Interrupted, Location, SolverError
from hydrasim.result import guard_folder, guard_outputs


def _progress_printer(stream=sys.stderr):
    start = time.perf_counter()
    state = {"shown": False, "last": 0.0}

    def show(t, t_end):
        el = time.perf_counter() - start
        if (el > 2.0 or state["shown"]) and (el - state["last"] > 0.2 or t >= t_end):
            state["shown"] = True
            state["last"] = el
            stream.write(f"\r  simulated {t:8.3f} / {t_end:g} s   ({el:5.1f} s wall)")
            stream.flush()
            if t >= t_end:
                stream.write("\n")
    return show


def _partial_path(out: str) -> str:
    stem, ext = os.path.splitext(out)
    return f"{stem}.partial{ext or '.csv'}"


def _keep_partial(exc: SolverError, path: str, inputs: list[str]) -> None:
    """Write the results a failed or interrupted run got before it stopped,
    and say so in the error (never over an input file)."""
    part = exc.partial
    if part is None or len(part.t) == 0:
        exc.diagnostics[-1].message += " (no results to keep: it stopped at the start)"
        return
    guard_outputs([path], inputs)
    part.to_csv(path)
    exc.diagnostics[-1].message += (f"\nwrote the results up to t = {part.t[-1]:.6g} s "
                                    f"({len(part.t)} samples) to {path}")


def cmd_simulate(args) -> int:
    import hydrasim
    from hydrasim.assembly import assemble
    circuit = hydrasim.load_circuit(args.circuit)
    model = assemble(circuit)
    from hydrasim.solve import warm_up
    jit = warm_up(model)
    if jit > 3.0:
        print(f"compiled the residual kernels in {jit:.1f} s (first run after install only)")
    out = args.output or os.path.splitext(os.path.basename(args.circuit))[0] + ".csv"
    guard_outputs([out, _partial_path(out)], [args.circuit])
    names = args.traces.split(",") if args.traces else None
    t0 = time.perf_counter()
    try:
        result = hydrasim.simulate(model, t_end=args.t_end, output_step=args.output_step,
                                   progress=_progress_printer())
    except SolverError as exc:
        _keep_partial(exc, _partial_path(out), [args.circuit])
        raise
    wall = time.perf_counter() - t0
    if names:
        for n in names:
            result[n]   # raises a KeyError with suggestions
    result.to_csv(out, names)
    st = result.stats
    print(f"{circuit.name}: {result.t[-1]:g} s simulated in {wall:.3f} s wall "
          f"({result.t[-1] / wall:.3g}x real time), {st['n_states']} states, "
          f"{st['nfev']} residual calls")
    print(f"wrote {len(names or result.names)} traces x {len(result.t)} samples to {out}")
    return 0


def cmd_compare(args) -> int:
    t0 = time.perf_counter()
    import hydrasim
    from hydrasim import compare, report
    from hydrasim.assembly import assemble
    from hydrasim.fielddata import read_log
    from hydrasim.solve import warm_up
    t_import = hydrasim.IMPORT_SECONDS + (time.perf_counter() - t0)
    circuit = hydrasim.load_circuit(args.circuit)
    log = read_log(args.log)
    phases = []
    for p in args.phase or []:
        try:
            name, a, b = p.split(":")
            phases.append((name, float(a), float(b)))
        except ValueError:
            raise HydrasimError(f"--phase {p!r}: expected NAME:START:END in seconds, "
                                "e.g. dig:2.5:8") from None
    t1 = time.perf_counter()
    jit = warm_up(assemble(circuit))
    t_jit = time.perf_counter() - t1
    out = args.output or f"report_{log.name}"
    try:
        cmp = compare.compare(circuit, log, progress=_progress_printer(), solver=args.solver,
                              extra_phases=phases)
    except SolverError as exc:
        if exc.partial is not None:
            from hydrasim.result import file_sha256
            exc.partial.provenance.update(log=args.log, log_sha256=file_sha256(args.log, 64))
        os.makedirs(out, exist_ok=True)
        _keep_partial(exc, os.path.join(out, "simulated.partial.csv"), [args.circuit, args.log])
        raise
    t2 = time.perf_counter()
    print(f"{circuit.name} vs {log.name} ({len(log.t)} samples, {log.duration:g} s)\n")
    print(report.table(cmp))
    for n in cmp.notes:
        print(f"note: {n}")
    files = report.write(cmp, out, args.circuit, [args.circuit, args.log],
                         (circuit.channels or {}).get("groups"))
    t_report = time.perf_counter() - t2
    print(f"\nwrote {len(files)} files to {out}/ (report.md, metrics.csv, plots)")
    print(f"time: import {t_import:.2f} s, kernels {max(jit, t_jit):.2f} s, "
          f"solve {cmp.timing['solve']:.2f} s, report {t_report:.2f} s, "
          f"total {hydrasim.IMPORT_SECONDS + time.perf_counter() - t0:.2f} s")
    return 0


def _fit_specs(items, circuit) -> dict:
    """--fit 'COMP.PARAM[,COMP.PARAM...][=LOW..HIGH]' items -> {key: (lo, hi) or None}."""
    from hydrasim.calibration import parse_bounds
    from hydrasim.calibration.replay import ParamRef
    specs, given = {}, {}
    for item in items:
        key, _, bounds = item.partition("=")
        key = key.strip()
        if key in given:
            raise HydrasimError(f"--fit {key} is given twice ({given[key]!r} and {item!r}): "
                                "give each parameter once, with the bounds you mean")
        given[key] = item
        ref = ParamRef.parse(key.split(",")[0], circuit)
        specs[key] = parse_bounds(bounds, ref.unit(circuit)) if bounds else None
    return specs


def cmd_calibrate(args) -> int:
    import hydrasim
    from hydrasim.calibration import calibrate, fit_params
    from hydrasim.calibration.replay import file_values
    from hydrasim.calibration.yaml_edit import calibrated_text
    from hydrasim.fielddata import read_log
    from hydrasim.result import file_sha256
    from hydrasim.result import atomic_write, now_iso
    circuit = hydrasim.load_circuit(args.circuit)
    logs = [read_log(p) for p in args.logs]
    declared = list(((circuit.calibration or {}).get("parameters") or {}))
    specs = _fit_specs(args.fit or declared, circuit)
    if not specs:
        raise HydrasimError("nothing to fit: give --fit COMPONENT.PARAM[=LOW..HIGH] (repeatable) "
                            "or list parameters under calibration.parameters in the circuit")
    stem, _ = os.path.splitext(args.circuit)
    out = args.output or f"{stem}.calibrated.yaml"      # beside the circuit: relative paths hold
    guard_outputs([out], [args.circuit] + list(args.logs) + list(args.holdout or []))
    guard_folder(out)
    params = fit_params(circuit, specs)
    with open(args.circuit, encoding="utf-8") as f:
        text = f.read()
    try:                                   # the file to be written must load: check it first
        hydrasim.loads_circuit(calibrated_text(text, file_values(
            circuit, [(r, p.nominal) for p in params for r in p.refs]), []), out)
    except HydrasimError as exc:
        raise HydrasimError(f"the calibrated circuit could not be loaded from {out}:\n{exc}\n"
                            "(a file the circuit names by a relative path is not found from "
                            "there; write it beside the circuit, the default)") from None
    channels = args.channels.split(",") if args.channels else \
        (circuit.calibration or {}).get("channels")
    holdout = [read_log(p) for p in args.holdout or []]
    cal = calibrate(circuit, logs, params, channels=channels, starts=args.starts,
                    workers=args.workers, holdout=holdout,
                    progress=lambda line: print(line, file=sys.stderr, flush=True))
    print(f"{circuit.name}: {len(params)} parameters fitted on {len(logs)} log(s), "
          f"{cal.n_samples} residuals ({cal.n_effective:.0f} effective), "
          f"{len(cal.starts)} starts, {cal.wall:.1f} s\n")
    print(cal.table())
    if len(params) > 1:
        print("\ncorrelation:")
        for p, row in zip(params, cal.corr):
            print(f"  {p.key[:32]:32s} " + " ".join(f"{v:6.2f}" for v in row))
    spread = [c for _, c in cal.starts]
    print(f"\ncost 0.5*sum(r^2): {cal.cost_start:.6g} at the start values -> {cal.cost:.6g}"
          f" (starts ended at {min(spread):.6g} .. {max(spread):.6g})")
    print(f"\n{'log':20s} {'channel':24s} {'R before':>9s} {'R after':>8s} "
          f"{'NRMSE before':>13s} {'NRMSE after':>12s}")
    for title, rows in (("fitted on", zip(cal.metrics_before, cal.metrics_after)),
                        ("held out", zip(cal.holdout_before, cal.holdout_after))):
        rows = list(rows)
        if rows:
            print(f"-- {title}")
        for a, b in rows:
            print(f"{a.phase:20s} {a.channel:24s} {a.r:9.4f} {b.r:8.4f} {100 * a.nrmse:12.2f}% "
                  f"{100 * b.nrmse:11.2f}%")
    header = [f"calibrated by hydrasim {hydrasim.__version__} on {now_iso()} from "
              f"{args.circuit} (sha256 {file_sha256(args.circuit)})",
              "logs: " + ", ".join(f"{p} (sha256 {file_sha256(p)})" for p in args.logs)]
    for p, v, (a, b) in zip(params, cal.values, cal.ci95):
        header.append(f"  {p.key}: {p.nominal:.6g} -> {v:.6g} {p.unit} "
                      f"(95 % interval {a:.6g} .. {b:.6g})")
    new = calibrated_text(text, file_values(circuit, [(r, v) for p, v in zip(params, cal.values)
                                                      for r in p.refs]), header)
    hydrasim.loads_circuit(new, out)          # the written file must load
    atomic_write(out, new)
    print(f"\nwrote {out} (the fitted values in place; {args.circuit} is unchanged)")
    return 0


def cmd_diagnose(args) -> int:
    import hydrasim
    from hydrasim.calibration import fit_params
    from hydrasim.calibration.replay import file_values
    from hydrasim.calibration.yaml_edit import calibrated_text
    from hydrasim.diagnose import diagnose
    from hydrasim.diagnose import report as drep
    from hydrasim.fielddata import read_log
    from hydrasim.result import file_sha256
    from hydrasim.result import atomic_write, now_iso
    circuit = hydrasim.load_circuit(args.circuit)
    logs = [read_log(p) for p in args.logs]
    holdout = [read_log(p) for p in args.holdout or []]
    specs = _fit_specs(args.fit or [], circuit)
    baseline = fit_params(circuit, specs) if specs else []
    folder = args.output or f"diagnose_{os.path.splitext(os.path.basename(args.circuit))[0]}"
    stem, _ = os.path.splitext(args.circuit)
    improved = f"{stem}.diagnosed.yaml"
    inputs = [args.circuit] + list(args.logs) + list(args.holdout or [])
    guard_outputs([improved, os.path.join(folder, "report.md")], inputs)
    d = diagnose(circuit, logs, holdout, baseline=baseline,
                 effects=args.effects.split(",") if args.effects else None,
                 max_effects=args.max_effects, top_k=args.top_k, workers=args.workers,
                 min_gain=args.min_gain, lookahead=args.lookahead,
                 oil_column=args.oil_column, depth=args.depth,
                 progress=lambda line: print(line, file=sys.stderr, flush=True))
    print(drep.text(d))
    os.makedirs(folder, exist_ok=True)
    rtol = min(float(circuit.settings.rtol), 1e-7)
    pngs = drep.plots(d, circuit, holdout or logs, folder, rtol)
    atomic_write(os.path.join(folder, "report.md"), drep.markdown(
        d, args.circuit, logs, holdout, pngs, _metering_section(circuit, logs, args.workers)))
    written = file_values(circuit, [(r, v) for p, v in zip(d.params, d.values) for r in p.refs])
    if d.oil_column_applied:         # the measured oil column, unless the loop refitted it
        fitted = {k for k, _, _ in written}
        written = [w for w in d.oil_column.changes(circuit) if w[0] not in fitted] + written
    header = [f"diagnosed by hydrasim {hydrasim.__version__} on {now_iso()} from {args.circuit} "
              f"(sha256 {file_sha256(args.circuit)})",
              "fit logs: " + ", ".join(args.logs) + "; holdout: " +
              (", ".join(args.holdout) if args.holdout else "none"),
              "effects added: " + (", ".join(d.accepted) or "none")]
    if d.oil_column_applied:
        header.append("oil column measured from the fit logs' held cylinders: "
                      + "; ".join(d.oil_column_applied))
    with open(args.circuit, encoding="utf-8") as f:
        text = f.read()
    new = calibrated_text(text, written, header)
    hydrasim.loads_circuit(new, improved)
    atomic_write(improved, new)
    print(f"\nwrote {improved} and {folder}/ (report.md, residual plots) in {d.wall:.1f} s "
          f"({d.runs:,} simulations of one log)")
    return 0


def _metering_section(circuit, logs, workers) -> list[str]:
    """The report's section on the valves' meter-in edges read from the fit
    logs against the circuit's own replay (evidence beside the effects'
    for the valve_* candidates); empty for a circuit without open-centre
    sections or logs that do not tell them."""
    from hydrasim.diagnose import metering as ME
    if not any(c.type_name == "open_centre_valve" for c in circuit.components.values()):
        return []
    try:
        m = ME.read_metering(circuit, logs, against=ME.replay_logs(circuit, logs, workers))
    except HydrasimError as exc:
        return ["## The valves' meter-in edges", "", f"not read from the fit logs: {exc}", ""]
    flagged = [f"{e.valve} {e.edge} at {b.lo * 1e3:.1f}-{b.hi * 1e3:.1f} mm: {m.ratio(b):.2f}"
               for e, b in m.off()]
    print("\nthe valves' meter-in edges from the fit logs against the circuit's replay: " +
          ("off by more than 0.80-1.25 at " + "; ".join(flagged) if flagged else
           "every well-filled bin within 0.80-1.25 (docs/metering.md)"))
    return ["## The valves' meter-in edges (`hydrasim metering --replay` on the fit logs)", "",
            "The meter-in area each section's edge passes, read from the logs' pressures and "
            "speeds, against the given circuit's replay read alike (docs/metering.md): "
            "evidence beside the effects' for the valve candidates.", "", "```", m.text(),
            "```", ""]


def cmd_oil_column(args) -> int:
    import hydrasim
    from hydrasim.diagnose import oil_column as OC
    from hydrasim.fielddata import read_log
    from hydrasim.result import file_sha256, now_iso
    circuit = hydrasim.load_circuit(args.circuit)
    if args.output:
        guard_outputs([args.output], [args.circuit] + list(args.logs))
        guard_folder(args.output)
    logs = [read_log(p) for p in args.logs]
    oc = OC.measure(circuit, logs, settle=_si(args.settle, "s", "--settle"))
    print(oc.text())
    for c in oc.chambers:
        print(f"    {c.log:24s} {c.actuator:12s} {c.side} {c.t0:6.2f}-{c.t1:6.2f} s  "
              f"{c.pressure / 1e6:6.2f} MPa  swept {1e3 * c.volume:6.2f} L  dp/dx "
              f"{c.stiffness / 1e9:+7.3f} MPa/mm  lag {1e3 * c.lag:5.2f} ms  r {c.r:.4f}")
    changes = oc.changes(circuit)
    if not args.output:
        return 0 if oc.identified else 1
    if not changes:
        raise HydrasimError(f"nothing written to {args.output}: the oil column was not "
                            "identified from these logs")
    header = [f"oil column measured by hydrasim {hydrasim.__version__} on {now_iso()} from "
              f"{args.circuit} (sha256 {file_sha256(args.circuit)})",
              "logs: " + ", ".join(args.logs)] + [f"  {line}" for line in OC.apply(circuit, oc)]
    _write_edited(args.circuit, args.output, changes, header, "measured")
    return 0


def cmd_metering(args) -> int:
    import os

    import hydrasim
    from hydrasim.diagnose import metering as ME
    from hydrasim.fielddata import read_log
    circuit = hydrasim.load_circuit(args.circuit)
    logs = [read_log(p) for p in args.logs]
    min_drop = _si(args.min_drop, "Pa", "--min-drop")
    against = None
    if args.replay:
        print(f"replaying {len(logs)} log(s) through {args.circuit} ...", flush=True)
        against = ME.replay_logs(circuit, logs, args.workers)
    m = ME.read_metering(circuit, logs, min_drop=min_drop, against=against)
    print(f"the open-centre sections' meter-in edges read from {', '.join(lg.name for lg in logs)} "
          "(docs/metering.md):")
    print(m.text())
    what = "the model's replay" if args.replay else "its table"
    off = m.off()
    if off:
        print(f"\nbins of {ME.FLAG_SAMPLES} or more samples off {what} by more than "
              f"{ME.AGREE[0]:.2f}-{ME.AGREE[1]:.2f}:")
        for e, b in off:
            print(f"  {e.valve} {e.edge} at {b.lo * 1e3:.1f}-{b.hi * 1e3:.1f} mm: {m.ratio(b):.2f} "
                  f"of {what}'s area ({b.n} samples)")
    else:
        print(f"\nevery bin of {ME.FLAG_SAMPLES} or more samples within {ME.AGREE[0]:.2f}-"
              f"{ME.AGREE[1]:.2f} of {what} ({len(m.full())} bins)")
    if args.plot:
        os.makedirs(args.plot, exist_ok=True)
        print(f"wrote {ME.plot(m, os.path.join(args.plot, 'metering.png'))}")
    return 0


def _write_edited(source: str, output: str, changes, header, what: str) -> None:
    """``source``'s text with ``changes`` (key, value, unit) written in and the
    ``header`` comment, to the new file ``output``, once it loads from there."""
    import hydrasim
    from hydrasim.calibration.yaml_edit import calibrated_text
    from hydrasim.result import atomic_write
    with open(source, encoding="utf-8") as f:
        text = f.read()
    new = calibrated_text(text, changes, header)
    try:                                   # the file to be written must load from there
        hydrasim.loads_circuit(new, output)
    except HydrasimError as exc:
        raise HydrasimError(f"nothing written: the {what} circuit could not be loaded from "
                            f"{output}:\n{exc}\n(a file the circuit names by a relative "
                            "path is not found from there; write it beside the circuit)") from None
    atomic_write(output, new)
    print(f"\nwrote {output} ({source} is unchanged)")


def cmd_soil(args) -> int:
    import dataclasses
    import math

    import hydrasim
    from hydrasim.fielddata import read_log
    from hydrasim.result import file_sha256, now_iso
    from hydrasim.fielddata import meta_path
    from hydrasim.soil import soil_types as ST
    from hydrasim.soil.dig import Machine, from_log
    circuit = hydrasim.load_circuit(args.circuit)
    if args.output:
        guard_outputs([args.output], [args.circuit] + list(args.logs))
        guard_folder(args.output)
    soils = [n for n, c in circuit.components.items() if c.type_name == "fee_soil"]
    try:
        machine = dataclasses.replace(Machine.from_circuit(circuit), rake_offset=0.0)
    except ValueError as exc:
        raise HydrasimError(f"{args.circuit}: {exc}") from None
    logs = [read_log(p) for p in args.logs]
    groups = ST.group_by_soil(logs)
    per_log = {}
    for lg in logs:
        try:
            per_log[lg.name] = from_log(machine, lg)
        except ValueError as exc:
            raise HydrasimError(Diagnostic(
                f"{lg.name}: {exc}", Location(meta_path(lg.path)),
                suggestion="the soil fit needs the terrain the dig started from: "
                "terrain_before_m: {points_x_z: [[-2.0, 0.0], [14.0, 0.0]]} in the meta file")) \
                from None
    geoms = ST.geometries_by_soil(machine, logs, per_log)
    try:
        fit = ST.fit_fee_soils(geoms, gamma=_si(args.gamma, "kg/m^3", "--gamma"))
    except ValueError as exc:
        raise HydrasimError(f"soil not fitted on {', '.join(lg.name for lg in logs)}: {exc}") from None
    deg = math.degrees
    print(f"soil by type on the tip forces of {', '.join(lg.name for lg in logs)} "
          f"({fit.seconds:.1f} s; docs/soil.md)")
    if fit.shared and len(fit.soils) > 1:
        law = "shared by the soil types (no type's digs fill the bucket)"
    elif fit.borrowed:
        law = ("each soil type its own; " + ", ".join(
            f"the {s} borrows the fill relief of the {' and '.join(f.fill_from)} (its bucket "
            "never fills)" for s, f in fit.soils.items() if f.fill_from))
    else:
        law = "each soil type its own"
    print("  the rake offset and the fill relief (the cutting force's share lost with a full "
          f"bucket): {law}; force RMS {fit.rms / 1e3:.2f} kN")
    print("  | soil type | digs | phi [deg] | delta [deg] | cohesion [kPa] | density [kg/m^3] "
          "| rake offset [deg] | fill relief | fill exponent | turning [kN m s/rad] | samples "
          "| force RMS [kN] |")
    for name, sf in fit.soils.items():
        v, e = sf.values, sf.std
        print(f"  | {name or '(not named)'} | {', '.join(lg.name for lg in groups[name])} | "
              f"{deg(v[0]):.1f} +- {deg(e[0]):.1f} | {deg(v[1]):.1f} +- {deg(e[1]):.1f} | "
              f"{v[2] / 1e3:.2f} +- {e[2] / 1e3:.2f} | {v[3]:.0f} (held) | "
              f"{deg(sf.rake_offset):.1f} | {sf.fill_relief:.3f} "
              f"{'(borrowed)' if sf.fill_from else f'+- {sf.fill_relief_std:.3f}'} | "
              f"{sf.fill_exponent:g} | {sf.rotation_damping / 1e3:.2f} +- "
              f"{sf.rotation_damping_std / 1e3:.2f} | {sf.n} | {sf.rms / 1e3:.2f} |")
    if args.plot:
        import os
        os.makedirs(args.plot, exist_ok=True)
        digs = {lg.name: (ST.soil_type(lg), per_log[lg.name]) for lg in logs}
        print(f"wrote {ST.plot_fit(fit, digs, os.path.join(args.plot, 'soil_fit.png'))}")
    if not args.output:
        return 0
    header = [f"soil fitted by hydrasim {hydrasim.__version__} on {now_iso()} from "
              f"{args.circuit} (sha256 {file_sha256(args.circuit)})",
              "on the tip forces (inverse dynamics, less the cylinders' friction) of: "
              + ", ".join(args.logs)]
    if len(fit.soils) > 1:
        # digs of several soils: a variant of the circuit with a soil model per type
        from hydrasim.result import atomic_write
        try:
            text = ST.variant_text(circuit, args.circuit, fit, args.output, header + [
                f"{len(fit.soils)} soil types: a fee_soil each, every log in the one its "
                "meta names (docs/soil.md)"])
        except ValueError as exc:
            raise HydrasimError(f"nothing written to {args.output}: {exc}") from None
        try:
            hydrasim.loads_circuit(text, args.output)
        except HydrasimError as exc:
            raise HydrasimError(f"nothing written: the circuit of the soils by type could not "
                                f"be loaded from {args.output}:\n{exc}") from None
        atomic_write(args.output, text)
        print(f"\nwrote {args.output}: {args.circuit} extended with a fee_soil per soil type "
              f"({', '.join(fit.soils)}); {args.circuit} is unchanged")
        return 0
    if len(soils) != 1:
        raise HydrasimError(f"nothing written to {args.output}: {args.circuit} has "
                            f"{len(soils)} fee_soil models; the fit is for one")
    name = soils[0]
    units = {"phi": "deg", "delta": "deg", "rake_offset": "deg"}
    changes = []
    for key, value in fit.component_values(next(iter(fit.soils))).items():
        unit = units.get(key, circuit.component(name).param(key).unit)
        shown = deg(value) if unit == "deg" else value
        changes.append((f"{name}.{key}", shown, unit))
    _write_edited(args.circuit, args.output, changes, header, "fitted")
    return 0


def _at_least(low: int):
    """An argparse type: a whole number >= ``low`` (a count of processes,
    starts, grid points), refused with what to give instead."""
    def whole(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            n = None
        if n is None or n < low:
            raise argparse.ArgumentTypeError(f"give a whole number >= {low}, got {text!r}")
        return n
    return whole


def _si(text: str, unit: str, flag: str) -> float:
    from hydrasim.units import UnitError, to_si
    try:
        return to_si(text, unit)
    except UnitError as exc:
        raise HydrasimError(f"{flag} {text!r}: {exc}") from None


def _plan_space(args):
    from hydrasim.calibration import parse_bounds
    from hydrasim.errors import suggest
    from hydrasim.planning.planner import PARAMETERS     # the sampled ones, with SI units
    ranges = {}
    for item in args.range or []:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or name not in PARAMETERS:
            hint = suggest(name, PARAMETERS) or "one of " + ", ".join(PARAMETERS)
            raise HydrasimError(f"--range {item!r}: write NAME=LOW..HIGH (or NAME=VALUE to hold "
                                f"it) with NAME {hint}")
        unit = PARAMETERS[name]
        ranges[name] = parse_bounds(text, unit) if ".." in text else \
            (_si(text, unit, "--range " + name),) * 2
    settings = []
    for item in args.set or []:
        name, sep, text = item.partition("=")
        if not sep:
            raise HydrasimError(f"--set {item!r}: write PARAM=VALUE, e.g. 'arm_end=1.1 m'")
        settings.append((name.strip(), text.strip()))
    return ranges, settings


def cmd_plan(args) -> int:
    import hydrasim
    from hydrasim.calibration.yaml_edit import calibrated_text
    from hydrasim.components.base import convert
    from hydrasim.errors import Diagnostic, suggest
    from hydrasim.planning import ActionSpace, DigSite, Utility, plan
    from hydrasim.planning import report as prep
    from hydrasim.units import UnitError
    circuit = hydrasim.load_circuit(args.circuit)
    site = DigSite(args.controller, args.linkage, args.soil)
    site.check(circuit)
    ranges, raw_settings = _plan_space(args)
    ctrl = circuit.component(site.controller)
    known = [p.name for p in ctrl.params]
    settings = []
    for name, text in raw_settings:
        if name not in known:
            raise HydrasimError(Diagnostic(
                f"--set {name}: the {ctrl.type_name} controller {ctrl.name!r} has no such "
                "setting", suggestion=suggest(name, known) or
                f"see 'hydrasim types {ctrl.type_name}'"))
        try:
            settings.append((name, float(convert(ctrl.param(name), text))))
        except UnitError as exc:
            raise HydrasimError(f"--set {name}={text}: {exc}") from None
    space = ActionSpace(**ranges, clearance=_si(args.clearance, "m", "--clearance"),
                        settings=tuple(settings))
    utility = Utility(time_weight=args.time_weight, energy_weight=args.energy_weight * 1e-6,
                      max_pressure=_si(args.max_pressure, "Pa", "--max-pressure"),
                      t_max=args.t_max)
    stem, _ = os.path.splitext(args.circuit)
    folder = args.output or f"plan_{os.path.basename(stem)}"
    best_yaml = os.path.join(os.path.dirname(os.path.abspath(args.circuit)),
                             f"{os.path.basename(stem)}.planned.yaml")
    guard_outputs([best_yaml, os.path.join(folder, "candidates.csv"),
                   os.path.join(folder, "plan.png")], [args.circuit])
    screened = None
    if args.surrogate:
        from hydrasim.surrogate import excavator as E
        from hydrasim.surrogate.planning import plan_on_surrogate
        try:
            nets = E.load(args.surrogate)
        except (OSError, ValueError, KeyError) as exc:
            raise HydrasimError(f"cannot read the networks from {args.surrogate}: {exc} "
                                "(train them with 'hydrasim surrogate train CIRCUIT "
                                "--from-model N')") from None
        result, screened = plan_on_surrogate(circuit, nets, args.candidates, space, utility,
                                             site, args.seed, args.confirm, args.workers,
                                             args.scheduler)
    else:
        result = plan(circuit, args.candidates, space, utility, site, seed=args.seed,
                      workers=args.workers, scheduler=args.scheduler)
    print(result.summary())
    os.makedirs(folder, exist_ok=True)
    if screened is not None:
        from hydrasim.surrogate.planning import write_screened
        write_screened(screened, os.path.join(folder, "surrogate_candidates.csv"))
        print(f"wrote {folder}/surrogate_candidates.csv (every candidate on the surrogate)")
    prep.write_candidates(result, os.path.join(folder, "candidates.csv"))
    prep.plot(circuit, result, os.path.join(folder, "plan.png"), utility, site)
    print(f"\nwrote {folder}/candidates.csv (every candidate and the declared dig), "
          f"{folder}/plan.png")
    if result.best is None:
        raise HydrasimError("no candidate dig was feasible: widen the --range boxes, or relax "
                            "--max-pressure / --t-max (the rejection reasons are listed above)")
    with open(args.circuit, encoding="utf-8") as f:
        text = f.read()
    new = calibrated_text(text, prep.best_values(circuit, result, site),
                          prep.header_lines(result, args.circuit))
    hydrasim.loads_circuit(new, best_yaml)          # the written file must load
    from hydrasim.result import atomic_write
    atomic_write(best_yaml, new)
    print(f"wrote {best_yaml} (the best dig written in; {args.circuit} is unchanged)")
    return 0


def _surrogate_logs(paths):
    from hydrasim.fielddata import read_log
    return [read_log(p) for p in paths]


def _surrogate_report(nets, circuit, logs, train_logs):
    from hydrasim.surrogate import excavator as E
    scores = E.evaluate(nets, circuit, logs)
    static = E.evaluate_static(E.static_maps(circuit, train_logs, list(nets)), circuit, logs) \
        if train_logs else None
    print(E.table(scores))
    if static:
        net_mae = sum(s.mae for s in scores) / len(scores)
        st_mae = sum(s.mae for s in static) / len(static)
        print(f"\nmean MAE {net_mae * 1e3:.1f} mm/s; a delayed static gain fitted on the same "
              f"training logs: {st_mae * 1e3:.1f} mm/s")


def cmd_surrogate(args) -> int:
    import hydrasim
    from hydrasim.surrogate import excavator as E
    if args.action == "train":
        circuit = hydrasim.load_circuit(args.circuit)
        out = args.output or "actuators.json"
        guard_outputs([out], [args.circuit] + list(args.logs) + list(args.holdout or []) +
                      list(args.validation or []))
        logs = _surrogate_logs(args.logs)
        if not logs and not args.from_model:
            raise HydrasimError("nothing to train on: give log files, or --from-model N to "
                                "train on N digs of the (AutoDig) circuit's full model")
        joints = args.joints.split(",") if args.joints else E.JOINTS
        unknown = [j for j in joints if j not in E.JOINTS]
        if unknown:
            raise HydrasimError(f"--joints: {', '.join(unknown)} not among "
                                f"{', '.join(E.JOINTS)}")
        t0 = time.perf_counter()
        delays = range(0, args.max_delay + 1, args.delay_step)
        if args.from_model:
            from hydrasim.planning import ActionSpace
            from hydrasim.surrogate.planning import train_from_model
            if logs:
                raise HydrasimError("--from-model trains on the circuit's own digs: leave the "
                                    "log files out (or train on logs without it)")
            nets = train_from_model(circuit, ActionSpace().sample(args.from_model, args.seed),
                                    hidden=args.hidden, delays=delays, starts=args.starts,
                                    seed=args.seed)
            what = f"{args.from_model} full-model digs (static loads, for the forward model)"
        else:
            nets = E.train(circuit, logs, joints, args.hidden, delays, args.starts, args.seed,
                           args.workers, _surrogate_logs(args.validation or []))
            what = f"{len(logs)} log(s)"
        print(f"trained {len(nets)} networks (3-{args.hidden}-1) on {what} in "
              f"{time.perf_counter() - t0:.1f} s:")
        for j, n in nets.items():
            print(f"  {j:7s} delay {n.delay_s * 1e3:.0f} ms, training free-run RMS "
                  f"{n.info['rms_train [m/s]'] * 1e3:.1f} mm/s")
        E.save(nets, out)
        print(f"wrote {out}")
        if args.holdout:
            print("\nheld-out logs (free run):")
            _surrogate_report(nets, circuit, _surrogate_logs(args.holdout), logs or None)
        return 0
    circuit = hydrasim.load_circuit(args.circuit)
    try:
        nets = E.load(args.nets)
    except (OSError, ValueError, KeyError) as exc:
        raise HydrasimError(f"cannot read the networks from {args.nets}: {exc} (write them "
                            "with 'hydrasim surrogate train')") from None
    _surrogate_report(nets, circuit, _surrogate_logs(args.logs), None)
    return 0


def cmd_energy(args) -> int:
    import hydrasim
    from hydrasim import energy
    circuit = hydrasim.load_circuit(args.circuit)
    result = hydrasim.simulate(circuit, t_end=args.t_end, progress=_progress_printer())
    acc, _ = energy.audit(result)
    delivered = sum(acc.delivered.values())
    print(f"{circuit.name}: energy account over {result.t[-1]:g} s "
          f"(positive: drawn from the circuit, i.e. dissipated or stored; negative: delivered)")
    print(acc.table())
    print(f"delivered in total {delivered:.6g} J")
    return 0


def cmd_envelope(args) -> int:
    from hydrasim.mechanics import load_linkage
    from hydrasim.mechanics.envelope import plot, working_envelope
    lk = load_linkage(args.linkage)
    env = working_envelope(lk, n=args.grid)
    pub = lk.published_envelope
    print(f"{lk.name}: working envelope from the stroke limits")
    for name, val in env.table():
        extra = ""
        if name in pub:
            extra = f"   published {pub[name]:.3f} m ({100 * (val - pub[name]) / pub[name]:+.2f} %)"
        print(f"  {name:30s} {val:7.3f} m{extra}")
    out = args.output or "envelope.png"
    plot(env, lk, out, pub)
    print(f"wrote {out}")
    return 0


def cmd_validate(args) -> int:
    import hydrasim
    from hydrasim.assembly import assemble
    circuit = hydrasim.load_circuit(args.circuit)
    model = assemble(circuit)
    n_alg = len(model.algebraic_idx)
    bases = [os.path.relpath(f) for f in getattr(circuit, "source_files", {})
             if f != circuit.source]
    print(f"{args.circuit}"
          + (f" (extends {' <- '.join(bases)})" if bases else "")
          + f": OK - {len(circuit.components)} components, "
          f"{len(model.nodes)} nodes, {model.n} states ({model.n - n_alg} differential, "
          f"{n_alg} algebraic)")
    return 0


def cmd_types(args) -> int:
    from hydrasim.components import REGISTRY
    from hydrasim.errors import suggest
    if args.type:
        cls = REGISTRY.get(args.type)
        if cls is None:
            raise HydrasimError(f"unknown component type {args.type!r}"
                                + (f"; {suggest(args.type, REGISTRY)}" if suggest(args.type, REGISTRY) else ""))
        print(f"{cls.type_name}\n\n{(cls.__doc__ or '').strip()}\n")
        print("parameters:")
        for p in cls.params:
            d = "required" if p.default is None else f"default {p.default}"
            print(f"  {p.name:24s} [{p.unit or '-'}] {d}: {p.doc}")
        return 0
    for name in sorted(REGISTRY):
        doc = (REGISTRY[name].__doc__ or "").strip().splitlines()[0]
        print(f"  {name:22s} {doc}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    from hydrasim import __version__
    p = argparse.ArgumentParser(prog="hydrasim", description="Simulate hydraulic circuits "
                                "declared in YAML (one DAE, solved with SUNDIALS IDA).")
    p.add_argument("--version", action="version", version=f"hydrasim {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    s = sub.add_parser("simulate", help="run a circuit and write its traces to CSV")
    s.add_argument("circuit", help="circuit YAML file")
    s.add_argument("--t-end", type=float, default=None, help="simulated time [s] "
                   "(default: the circuit's simulation.t_end)")
    s.add_argument("--output-step", type=float, default=None, help="output interval [s]")
    s.add_argument("-o", "--output", help="CSV file to write (default: CIRCUIT.csv here)")
    s.add_argument("--traces", help="comma-separated trace names to write (default: all)")
    s.set_defaults(func=cmd_simulate)
    c = sub.add_parser("compare", help="drive a circuit with a field log and compare traces")
    c.add_argument("circuit", help="circuit YAML file with a 'channels:' map")
    c.add_argument("log", help="field log CSV ('signal [unit]' headers; NAME.meta.yaml beside)")
    c.add_argument("-o", "--output", help="report folder (default: report_LOGNAME)")
    c.add_argument("--phase", action="append", metavar="NAME:START:END",
                   help="extra phase for per-phase metrics, in seconds (repeatable)")
    c.add_argument("--solver", choices=("auto", "sundials", "sksundae"), default=None)
    c.set_defaults(func=cmd_compare)
    k = sub.add_parser("calibrate", help="fit circuit parameters to field logs; write a "
                       "calibrated copy of the circuit")
    k.add_argument("circuit", help="circuit YAML with a 'channels:' map")
    k.add_argument("logs", nargs="+", help="field log CSV(s) to fit on")
    k.add_argument("--fit", action="append", metavar="COMP.PARAM[=LOW..HIGH]",
                   help="parameter to fit, with bounds in its unit, e.g. "
                   "'cyl.coulomb_friction=0..2000 N' (repeatable; default: the circuit's "
                   "calibration.parameters)")
    k.add_argument("--holdout", action="append", metavar="LOG",
                   help="a log not fitted on: its metrics before and after (repeatable)")
    k.add_argument("--channels", help="comma-separated log columns to fit (default: all "
                   "compared channels)")
    k.add_argument("--starts", type=_at_least(1), default=1, help="multistart: the start values plus "
                   "N-1 Latin-hypercube points in the bounds (default 1; use 3-5 where the fit "
                   "may have local minima: the output shows where each start ended)")
    k.add_argument("--workers", type=_at_least(1), default=None, help="processes (default: all cores)")
    k.add_argument("-o", "--output", help="calibrated circuit to write "
                   "(default: CIRCUIT.calibrated.yaml beside the circuit)")
    k.set_defaults(func=cmd_calibrate)
    dg = sub.add_parser("diagnose", help="find the effects a circuit lacks from its residual "
                        "against logs, fit them, keep what improves held-out logs")
    dg.add_argument("circuit", help="circuit YAML with a 'channels:' map")
    dg.add_argument("logs", nargs="+", help="field log CSV(s) to fit on")
    dg.add_argument("--holdout", action="append", metavar="LOG",
                    help="a log not fitted on, that scores the candidates (repeatable)")
    dg.add_argument("--fit", action="append", metavar="COMP.PARAM[=LOW..HIGH]",
                    help="baseline parameters calibrated first and refitted with every "
                    "candidate (repeatable)")
    dg.add_argument("--effects", help="comma-separated effect names to consider (default: "
                    "the whole library, see docs/diagnose.md)")
    dg.add_argument("--max-effects", type=_at_least(1), default=3)
    dg.add_argument("--top-k", type=_at_least(1), default=3, help="candidates fitted per round")
    dg.add_argument("--depth", type=_at_least(1), default=2, metavar="N",
                    help="a round whose fitted candidates all fail fits the next TOP_K, "
                         "ranked by the evidence of the fit logs that show them second best, "
                         "up to N batches (default 2; 1: the best-ranked only)")
    dg.add_argument("--lookahead", type=float, default=0.8, metavar="SHARE",
                    help="a round whose runner-up gains at least SHARE of the winner's "
                         "holdout gain is followed one round further on both; the branch "
                         "ending lower on the holdout is kept (above 1: greedy)")
    dg.add_argument("--min-gain", type=float, default=0.03, help="holdout cost reduction an "
                    "effect must bring to be added (default 0.03)")
    dg.add_argument("--oil-column", action=argparse.BooleanOptionalAction, default=True,
                    help="first measure the oil column (bulk modulus, port volumes, "
                    "pressure-reading lag, ring-down friction) from the fit logs' held "
                    "cylinders and set it in the circuit if the holdout cost does not rise "
                    "(see 'hydrasim oil-column'; default: on; logs without held cylinders "
                    "change nothing); --no-oil-column: fit those effects from the library")
    dg.add_argument("--workers", type=_at_least(1), default=None, help="processes (default: all cores)")
    dg.add_argument("-o", "--output", help="report folder (default diagnose_CIRCUIT)")
    dg.set_defaults(func=cmd_diagnose)
    oc = sub.add_parser("oil-column", help="measure the oil column from the logs' held "
                        "cylinders: effective bulk modulus, port volumes, the pressure "
                        "readings' lag, the ring-down's friction (no simulation)")
    oc.add_argument("circuit", help="circuit YAML with a 'channels:' map")
    oc.add_argument("logs", nargs="+", help="field log CSV(s)")
    oc.add_argument("--settle", default="0.3 s", help="a command zero this long shuts its "
                    "valve's ports (default 0.3 s)")
    oc.add_argument("-o", "--output", help="write the circuit with the measured values to "
                    "this new file (default: only report)")
    oc.set_defaults(func=cmd_oil_column)
    me = sub.add_parser("metering", help="read the open-centre sections' meter-in areas "
                        "over the spool travel from the logs' pressures and speeds, against "
                        "the declared tables (no simulation unless --replay)")
    me.add_argument("circuit", help="circuit YAML with a 'channels:' map")
    me.add_argument("logs", nargs="+", help="field log CSV(s)")
    me.add_argument("--min-drop", default="0.5 MPa", help="least pressure drop over the edge "
                    "for a sample to count (default 0.5 MPa)")
    me.add_argument("--replay", action="store_true", help="also replay each log through the "
                    "circuit and read the replay alike: measured over replayed cancels the "
                    "method's own bias (one simulation per log)")
    me.add_argument("--workers", type=_at_least(1), default=None, help="processes for --replay "
                    "(default: all cores)")
    me.add_argument("--plot", metavar="DIR", help="folder for metering.png")
    me.set_defaults(func=cmd_metering)
    so = sub.add_parser("soil", help="fit the soil on digs' tip forces by soil type (the "
                        "logs' metas): strengths per soil, rake offset and fill relief "
                        "shared (no simulation)")
    so.add_argument("circuit", help="excavator circuit with an excavator_linkage (and a "
                    "fee_soil for the bucket)")
    so.add_argument("logs", nargs="+", help="dig log CSV(s), each with its NAME.meta.yaml")
    so.add_argument("--gamma", default="1700 kg/m^3", help="soil unit mass, held "
                    "(default 1700 kg/m^3)")
    so.add_argument("-o", "--output", help="write the circuit with the fitted soil to this "
                    "new file (digs of one soil; default: only report)")
    so.add_argument("--plot", metavar="DIR", help="folder for soil_fit.png: each dig's "
                    "tip force against the fitted law")
    so.set_defaults(func=cmd_soil)
    pl = sub.add_parser("plan", help="plan a dig: simulate candidate AutoDig digs, keep the "
                        "best by utility of volume, time and energy")
    pl.add_argument("circuit", help="AutoDig excavator circuit, e.g. "
                    "circuits/excavator_20t_autodig.yaml")
    pl.add_argument("--candidates", type=_at_least(1), default=100, help="candidate digs (100)")
    pl.add_argument("--seed", type=int, default=0, help="seed of the Latin hypercube (0)")
    pl.add_argument("--range", action="append", metavar="NAME=LOW..HIGH",
                    help="range of an action parameter: start_x (7..9.5 m), bucket_angle "
                    "(-100..-55 deg), depth (0.4..1.4 m), force_ref (100..250 kN); NAME=VALUE "
                    "holds it (repeatable)")
    pl.add_argument("--set", action="append", metavar="PARAM=VALUE",
                    help="controller setting for every candidate, e.g. 'arm_end=1.1 m' "
                    "(repeatable)")
    pl.add_argument("--clearance", default="0.3 m", help="tip height above the surface at "
                    "the start (0.3 m)")
    pl.add_argument("--time-weight", type=float, default=0.1, help="utility per second of "
                    "dig time (0.1 per s; volume counts 1 per m^3)")
    pl.add_argument("--energy-weight", type=float, default=0.2, help="utility per MJ drawn by "
                    "the pumps (0.2)")
    pl.add_argument("--max-pressure", default="34 MPa", help="no cylinder chamber above this "
                    "while digging (34 MPa)")
    pl.add_argument("--t-max", type=float, default=8.0, help="a dig must be out of the ground "
                    "within this [s] (8)")
    pl.add_argument("--workers", type=_at_least(1), default=None, help="local processes (default: all "
                    "cores)")
    pl.add_argument("--scheduler", metavar="ADDRESS", help="run on a Dask cluster, e.g. "
                    "tcp://10.0.0.5:8786 (needs hydrasim[cluster])")
    pl.add_argument("--surrogate", metavar="NETS.json", help="screen the candidates on the "
                    "surrogate forward model with these networks (hydrasim surrogate train "
                    "--from-model), then dig the best --confirm of them with the full model")
    pl.add_argument("--confirm", type=_at_least(1), default=5, help="surrogate candidates confirmed "
                    "with the full model (5)")
    pl.add_argument("--controller", default="autodig", help="the autodig component (autodig)")
    pl.add_argument("--linkage", default="att", help="the excavator_linkage component (att)")
    pl.add_argument("--soil", default="soil", help="the fee_soil component (soil)")
    pl.add_argument("-o", "--output", help="report folder (default plan_CIRCUIT)")
    pl.set_defaults(func=cmd_plan)
    su = sub.add_parser("surrogate", help="learned actuator models: train recurrent networks "
                        "on logs, evaluate them on others")
    ss = su.add_subparsers(dest="action", metavar="ACTION", required=True)
    st = ss.add_parser("train", help="one 3-5-1 network per joint from logs")
    st.add_argument("circuit", help="the excavator circuit (cylinder areas for the load)")
    st.add_argument("logs", nargs="*", help="field log CSV(s) to train on")
    st.add_argument("--from-model", type=_at_least(1), metavar="N", help="train on N digs of the "
                    "AutoDig circuit's full model instead (networks for 'hydrasim plan "
                    "--surrogate')")
    st.add_argument("--holdout", action="append", metavar="LOG",
                    help="a log to score the networks on (repeatable)")
    st.add_argument("--validation", action="append", metavar="LOG",
                    help="a log not trained on that chooses among the refined delays "
                    "(repeatable; recommended: training error alone chooses noisily)")
    st.add_argument("--joints", help="comma-separated joints (default boom,arm,bucket)")
    st.add_argument("--hidden", type=_at_least(1), default=5, help="hidden nodes (5)")
    st.add_argument("--max-delay", type=_at_least(0), default=30, help="largest input delay tried "
                    "[samples] (30)")
    st.add_argument("--delay-step", type=_at_least(1), default=2, help="delay grid step [samples] (2)")
    st.add_argument("--starts", type=_at_least(1), default=4, help="random starts per delay (4)")
    st.add_argument("--seed", type=int, default=0)
    st.add_argument("--workers", type=_at_least(1), default=None, help="processes (default: all cores)")
    st.add_argument("-o", "--output", help="networks JSON to write (default actuators.json)")
    se = ss.add_parser("evaluate", help="free-run errors of trained networks on logs")
    se.add_argument("nets", help="networks JSON from 'hydrasim surrogate train'")
    se.add_argument("circuit", help="the excavator circuit (cylinder areas for the load)")
    se.add_argument("logs", nargs="+", help="field log CSV(s)")
    su.set_defaults(func=cmd_surrogate)
    g = sub.add_parser("energy", help="run a circuit and print where its energy went, per "
                       "component [J]")
    g.add_argument("circuit", help="circuit YAML file")
    g.add_argument("--t-end", type=float, default=None, help="simulated time [s]")
    g.set_defaults(func=cmd_energy)
    e = sub.add_parser("envelope", help="working envelope of an excavator linkage (+ PNG)")
    e.add_argument("linkage", help="linkage YAML, e.g. linkage/excavator_20t.yaml")
    e.add_argument("-o", "--output", help="PNG to write (default envelope.png)")
    e.add_argument("--grid", type=_at_least(2), default=40, help="grid points per joint (40)")
    e.set_defaults(func=cmd_envelope)
    v = sub.add_parser("validate", help="load a circuit and check that it is well posed")
    v.add_argument("circuit")
    v.set_defaults(func=cmd_validate)
    t = sub.add_parser("types", help="list component types, or describe one")
    t.add_argument("type", nargs="?")
    t.set_defaults(func=cmd_types)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return args.func(args)
    except Interrupted as exc:
        print(f"\nhydrasim {args.command}: {exc}", file=sys.stderr)
        return 130
    except HydrasimError as exc:
        print(f"hydrasim {args.command}: error\n{exc}", file=sys.stderr)
        return 1
    except KeyError as exc:
        print(f"hydrasim {args.command}: error: {exc.args[0]}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # output piped into head and closed
        sys.stderr.close()
        return 0
    except Exception as exc:  # a bug in hydrasim, not the user's fault: say so, keep details
        import tempfile
        import traceback
        fd, path = tempfile.mkstemp(prefix="hydrasim-crash-", suffix=".txt")
        with os.fdopen(fd, "w") as f:
            f.write(f"hydrasim {' '.join(argv or sys.argv[1:])}\n")
            traceback.print_exc(file=f)
        print(f"hydrasim {args.command}: internal error ({type(exc).__name__}: {exc}).\n"
              f"This is a bug in hydrasim, not in your input; the details are in {path}. "
              "Please report it with that file.", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        print(f"\nhydrasim {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

#!/usr/bin/env python3
"""hydrasim benchmark: wall time of simulating the example and peer circuits.

Per case: simulated time, wall time (median of --repeat runs after a warm-up;
loading or compiling the numba kernels is timed separately), real-time factor,
IDA steps, residual and Jacobian calls, and the error against a tight-tolerance
reference run of the same circuit. Peer circuits are listed beside Hopsan's own
times from ../shared/data/hopsan-reference (skipped when that folder is absent).

    python benchmarks/run.py [--repeat 5] [--rtol R] [--markdown out.md]
"""
from __future__ import annotations

import argparse
import os
import pathlib
import platform
import statistics
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import hydrasim  # noqa: E402
from hydrasim.assembly import assemble  # noqa: E402
from hydrasim.assembly.jacobian import plan_for  # noqa: E402
from hydrasim.solve import warm_up  # noqa: E402

# (name, circuit file, simulated time [s] or None for the file's, traces for the error check)
CASES = [
    ("servo position loop (a)", "circuits/servo_position.yaml", 10.0, ["cyl.x", "cyl.p_cap"]),
    ("open-centre lift (b)", "circuits/open_centre_lift.yaml", None, ["cyl.x", "cyl.p_cap"]),
    ("two open-centre sections (c)", "circuits/open_centre_two_sections.yaml", 10.0,
     ["lift.x", "push.x", "node:supply.p"]),
    ("20 t excavator, boom_updown log (16 s)", "circuits/excavator_20t.yaml",
     "data/excavator-field/boom_updown.csv", ["att.boom_angle", "boom_cyl.p_cap"]),
    ("20 t excavator, arm_inout log (18 s)", "circuits/excavator_20t.yaml",
     "data/excavator-field/arm_inout.csv", ["att.arm_angle", "arm_cyl.p_cap"]),
    ("20 t excavator, bucket_curldump log", "circuits/excavator_20t.yaml",
     "data/excavator-field/bucket_curldump.csv", ["att.bucket_angle", "bucket_cyl.p_cap"]),
    ("20 t excavator, boom_bucket_combined log", "circuits/excavator_20t.yaml",
     "data/excavator-field/boom_bucket_combined.csv", ["att.boom_angle", "boom_cyl.p_cap"]),
]
# Hopsan 2.24 times from the reference README (SimulationTime, hopsancli wall)
PEERS = [
    ("position_servo", 12.27e-3, 28e-3, ["sensor.out", "cyl.p_cap"]),
    ("open_centre", 13.75e-3, 38e-3, ["speed1.out", "pump_volume.p"]),
    ("relief_valve", 0.23e-3, 10e-3, ["volume.p"]),
    ("cylinder_q_endstop_test", 2.47e-3, 15e-3, ["position.out", "piston.p_cap"]),
    ("cylinder_q_test", 6.08e-3, 26e-3, ["D_x.out", "A_cyl.p_cap"]),
]


def machine() -> str:
    cpu = platform.processor() or ""
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import numba
    import sksundae
    return (f"{cpu}, {os.cpu_count()} cores; Python {platform.python_version()}, "
            f"numpy {np.__version__}, numba {numba.__version__}, "
            f"scikit-sundae {sksundae.__version__}")


def bench(path, t_end, traces, repeat, rtol):
    circuit = hydrasim.load_circuit(ROOT / path)
    kw = {"t_end": t_end, "rtol": rtol}
    if isinstance(t_end, str):            # a field log drives the circuit (as compare does)
        from hydrasim import compare
        from hydrasim.fielddata import read_log
        log = read_log(ROOT / t_end)
        drive, _, ref = compare.channel_map(circuit)
        compare.apply_drive(circuit, log, drive)
        compare.apply_initial(circuit, log, ref)
        kw = {"t_end": float(log.t[-1] - log.t[0]), "output_step": log.dt, "rtol": rtol}
        t_end = kw["t_end"]
    model = assemble(circuit)
    jit = warm_up(model)
    hydrasim.simulate(model, **kw)                      # warm-up run
    walls, walls_all = [], []
    for _ in range(repeat):
        t0 = time.perf_counter()
        r = hydrasim.simulate(model, **kw)
        walls.append(time.perf_counter() - t0)
        for n in traces:
            r[n]
        r[r.names[0]]
        walls_all.append(time.perf_counter() - t0)
    ref = hydrasim.simulate(model, **{**kw, "rtol": 1e-9})
    err = {n: float(np.max(np.abs(r[n] - ref[n])) / max(np.ptp(ref[n]), 1e-300)) for n in traces}
    return {"t_sim": float(r.t[-1]), "wall": statistics.median(walls),
            "wall_all": statistics.median(walls_all), "jit": jit, "steps": r.stats["steps"],
            "nfev": r.stats["nfev"], "njev": r.stats["njev"], "n": model.n,
            "jac_calls": r.stats["njev"] * (plan_for(model).n_groups + 1),
            "rtol": r.stats["rtol"], "err": max(err.values())}


def row(name, b, extra=""):
    return (f"| {name} | {b['n']} | {b['rtol']:g} | {b['t_sim']:g} | {b['wall'] * 1e3:.1f} | "
            f"{b['wall_all'] * 1e3:.1f} | {b['t_sim'] / b['wall']:.0f}x | {b['steps']} | "
            f"{b['nfev']} + {b['jac_calls']} | {b['njev']} | {b['err']:.1e} |{extra}")


CALIBRATION = [("boom_cyl.viscous_friction", (1e3, 1e6)), ("arm_cyl.viscous_friction", (1e3, 1e6)),
               ("bucket_cyl.viscous_friction", (1e3, 1e6)),
               ("boom_cyl.coulomb_friction", (10.0, 2e4)), ("fluid.bulk_modulus", (5e8, 2e9))]


def bench_calibration(repeat):
    """Issue 6 target: 5 parameters on one 16 s excavator log, one start,
    both cores for the Jacobian columns."""
    import hydrasim
    from hydrasim.calibration import calibrate, fit_params
    from hydrasim.fielddata import read_log
    c = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t.yaml")
    log = read_log(ROOT / "data" / "excavator-field" / "boom_updown.csv")
    params = fit_params(c, dict(CALIBRATION))
    walls = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        cal = calibrate(c, [log], params, starts=1)
        walls.append(time.perf_counter() - t0)
    return statistics.median(walls), min(walls), max(walls), cal


def bench_soil(repeat):
    """Soil estimation from 300 samples of dig_1m (the issue's case): the
    analytical fit (all four soil parameters, on the model's own wrenches
    with 5 % noise so that the answer is known), the empirical regression,
    and the FEE force prediction per sample."""
    import copy
    import dataclasses
    import math
    from hydrasim.fielddata import read_log
    from hydrasim.soil import estimate as E
    from hydrasim.soil.dig import Machine, from_log
    c = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t_soil.yaml")
    # the tooth's own inclination as the rake (rake_offset 0): the geometry of
    # issue 5's figures and of the recovery test (tests/soil/test_estimate.py)
    machine = dataclasses.replace(Machine.from_circuit(c), rake_offset=0.0)
    g = from_log(machine, read_log(ROOT / "data" / "excavator-field" / "dig_1m.csv"))
    true = np.array([math.radians(35), math.radians(22), 5e3, 1700.0])
    W = E.model_wrench(g, true)
    F = np.hypot(W[:, 0], W[:, 1])
    rng = np.random.default_rng(0)
    s = copy.copy(g)
    s.fx = W[:, 0] + 0.05 * F * rng.standard_normal(len(F))
    s.fz = W[:, 1] + 0.05 * F * rng.standard_normal(len(F))
    s.moment = W[:, 2] * (1 + 0.05 * rng.standard_normal(len(F)))
    m = np.zeros(len(g.t), bool)
    m[np.flatnonzero(E.default_mask(g))[:300]] = True
    E.fit_fee(s, m)
    E.fit_empirical(s, m)                        # warm-up (kernel load)
    fee, emp, pred = [], [], []
    for _ in range(repeat):
        fee.append(E.fit_fee(s, m).seconds)
        emp.append(E.fit_empirical(s, m).seconds)
        t0 = time.perf_counter()
        E.model_wrench(g, true, m)
        pred.append((time.perf_counter() - t0) / m.sum())
    # the soil by type on the three field digs (hydrasim soil; every core)
    from hydrasim.soil import soil_types as ST
    digs = [read_log(ROOT / "data" / "excavator-field" / f"{n}.csv")
            for n in ("dig_surface", "dig_1m", "dig_2m")]
    geoms = ST.geometries_by_soil(machine, digs)
    by_type = [ST.fit_fee_soils(geoms).seconds for _ in range(repeat)]
    return (statistics.median(fee), statistics.median(emp), statistics.median(pred),
            statistics.median(by_type))


def bench_plan(repeat, n=100):
    """Issue 7 target: 100 candidate digs with the full DAE model in under
    5 s on 2 cores. The pool starts first, from a process that has not yet
    loaded the kernels (as ``hydrasim plan`` does); then the same digs in
    this process (serial) and on a local Dask cluster of as many workers."""
    from hydrasim.planning import ActionSpace, DigEvaluator
    c = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t_autodig.yaml")
    actions = ActionSpace().sample(n, seed=0)
    workers = os.cpu_count() or 1
    out = {"n": n, "workers": workers}

    def timed(ev):
        walls, outs = [], None
        for _ in range(repeat):
            t0 = time.perf_counter()
            outs = ev.evaluate(actions)
            walls.append(time.perf_counter() - t0)
        return statistics.median(walls), min(walls), max(walls), ev.startup, outs

    with DigEvaluator(c, workers=workers) as ev:
        out["pool"] = timed(ev)
    with DigEvaluator(c, workers=1) as ev:
        out["serial"] = timed(ev)
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        out["dask"] = None
    else:
        t0 = time.perf_counter()
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster, Client(cluster) as client:
            up = time.perf_counter() - t0
            with DigEvaluator(c, scheduler=client) as ev:
                out["dask"] = timed(ev)
        out["dask_cluster_start"] = up
    outs = out["serial"][4]
    feasible = [o for o in outs if o.feasible]
    out["per_dig"] = statistics.median(o.wall for o in outs if o.kinds != ("unreachable",))
    out["feasible"] = len(feasible)
    out["sim_time"] = statistics.median(o.time for o in feasible)
    same = all(a.utility == b.utility or a.kinds == b.kinds
               for a, b in zip(outs, out["pool"][4]))
    out["same"] = same and (out["dask"] is None or all(
        a.utility == b.utility or a.kinds == b.kinds for a, b in zip(outs, out["dask"][4])))
    return out


def bench_surrogate(repeat, n=100):
    """Issue 9 target: the surrogate forward model at least 20x faster than
    the full DAE per dig, and what it costs in planning quality: networks
    trained on 40 digs of the full model (seed 3), then the same 100
    candidates (seed 0) on both."""
    from hydrasim.planning import ActionSpace
    from hydrasim.surrogate.planning import compare, train_from_model
    c = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t_autodig.yaml")
    t0 = time.perf_counter()
    nets = train_from_model(c, ActionSpace().sample(40, seed=3), delays=range(0, 21, 4),
                            starts=2)
    train = time.perf_counter() - t0
    actions = ActionSpace().sample(n, seed=0)
    runs = [compare(c, nets, actions) for _ in range(repeat)]
    return runs, train


def bench_diagnose(repeat, oil_column=True):
    """Issue 6 target: diagnose on three free-air excavator logs (14-18 s each)
    with the effect library and one holdout log, all cores. ``oil_column``:
    the default, the oil column measured first and its effects left out of
    the library; off: every effect of the library fitted (the whole
    library, the issue's wording)."""
    import hydrasim
    from hydrasim.diagnose import diagnose
    from hydrasim.fielddata import read_log
    c = hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t.yaml")
    data = ROOT / "data" / "excavator-field"
    logs = [read_log(data / f"{n}.csv") for n in ("boom_updown", "arm_inout", "bucket_curldump")]
    hold = [read_log(data / "boom_bucket_combined.csv")]
    walls, d = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        d = diagnose(c, logs, hold, oil_column=oil_column)
        walls.append(time.perf_counter() - t0)
    return statistics.median(walls), min(walls), max(walls), d


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--rtol", type=float, default=None, help="override every circuit's rtol")
    ap.add_argument("--markdown", help="also write the tables to this file")
    ap.add_argument("--shared", default=str(ROOT.parent / "shared"))
    ap.add_argument("--calibration", action="store_true",
                    help="only the calibration case (5 parameters, one excavator log)")
    ap.add_argument("--diagnose", action="store_true",
                    help="only diagnose on three free-air excavator logs (the default, oil "
                    "column first, then --no-oil-column: the whole effect library; about 1.7 + 1.6 "
                    "minutes a run)")
    ap.add_argument("--soil", action="store_true",
                    help="only the soil estimation cases (300 samples of dig_1m; the "
                    "soil by type on the three field digs)")
    ap.add_argument("--plan", action="store_true",
                    help="only the dig planner case (100 candidate digs, pool, serial, Dask)")
    ap.add_argument("--surrogate", action="store_true",
                    help="only the surrogate forward model against the full DAE (100 digs)")
    args = ap.parse_args(argv)
    if args.surrogate:
        runs, train = bench_surrogate(args.repeat)
        cmp = runs[-1]
        full = statistics.median(r.per_dig[0] for r in runs)
        sur = statistics.median(r.per_dig[1] for r in runs)
        cmp.full_wall = statistics.median(r.full_wall for r in runs)
        cmp.surrogate_wall = statistics.median(r.surrogate_wall for r in runs)
        ag = cmp.agreement()
        bf, bs = cmp.best_full, cmp.best_surrogate
        lines = [f"machine: {machine()}",
                 f"surrogate forward model: networks trained on 40 full-model digs in "
                 f"{train:.1f} s; {len(cmp.actions)} candidates (utility of volume and time), "
                 f"median of {args.repeat}",
                 f"  per dig: full DAE {full * 1e3:.1f} ms, surrogate {sur * 1e3:.2f} ms: "
                 f"{full / sur:.0f}x",
                 f"  all candidates: full DAE {cmp.full_wall:.2f} s on {cmp.backend}, surrogate "
                 f"{cmp.surrogate_wall:.3f} s in one process",
                 f"  agreement over {ag['n']} digs both dug out: |dV| median "
                 f"{ag['volume_median']:.3f} m^3 (90 % {ag['volume_p90']:.3f}), |dT| median "
                 f"{ag['time_median']:.2f} s (90 % {ag['time_p90']:.2f}), cylinder work "
                 f"{100 * ag['work_median']:.0f} % (90 % {100 * ag['work_p90']:.0f} %); "
                 f"feasibility agrees on {ag['feasibility_agrees']} of {len(cmp.actions)}"]
        if bf is not None and bs is not None:
            o, (d, _, u, _) = cmp.full[bf], cmp.surrogate[bs]
            lines += [f"  best by the full model: candidate {bf}, utility {o.utility:.3f} "
                      f"({o.volume:.2f} m^3 in {o.time:.2f} s)",
                      f"  best by the surrogate: candidate {bs}, surrogate utility {u:.3f} "
                      f"({d.volume:.2f} m^3 in {d.time:.2f} s); the full model scores it "
                      f"{cmp.full[bs].utility:.3f} ({cmp.full[bs].volume:.2f} m^3 in "
                      f"{cmp.full[bs].time:.2f} s)"]
        print("\n".join(lines))
        return
    if args.plan:
        b = bench_plan(args.repeat)
        med = {k: b[k][0] for k in ("serial", "pool") if b[k]}
        lines = [f"machine: {machine()}",
                 f"dig planner, {b['n']} candidate digs (AutoDig circuit, full DAE, each run until "
                 f"the bucket is out of the ground: median {b['sim_time']:.2f} s simulated; "
                 f"{b['feasible']} feasible), median of {args.repeat}:",
                 f"  per dig (in this process): {b['per_dig'] * 1e3:.0f} ms",
                 f"  serial, 1 process: {med['serial']:.2f} s",
                 f"  process pool, {b['workers']} workers: {med['pool']:.2f} s (min "
                 f"{b['pool'][1]:.2f}, max {b['pool'][2]:.2f}); workers started and kernels "
                 f"loaded in {b['pool'][3]:.2f} s; speed-up {med['serial'] / med['pool']:.2f}x"]
        if b["dask"]:
            d = b["dask"]
            lines.append(f"  Dask local cluster, {b['workers']} workers: {d[0]:.2f} s (min "
                         f"{d[1]:.2f}, max {d[2]:.2f}); overhead over the pool "
                         f"{d[0] - med['pool']:+.2f} s per {b['n']} digs; cluster started in "
                         f"{b['dask_cluster_start']:.2f} s, circuit scattered and kernels "
                         f"loaded in {d[3]:.2f} s")
        else:
            lines.append("  Dask: distributed not installed (pip install 'hydrasim[cluster]')")
        lines.append(f"  outcomes identical on every backend: {b['same']}")
        print("\n".join(lines))
        return
    if args.soil:
        fee, emp, pred, by_type = bench_soil(args.repeat)
        print(f"machine: {machine()}\nsoil estimation from 300 samples, median of {args.repeat}: "
              f"analytical (4 parameters, 16 starts, 3 refined) {fee * 1e3:.1f} ms, empirical "
              f"{emp * 1e3:.2f} ms; FEE wrench prediction {pred * 1e6:.1f} us per sample\n"
              f"soil by type on the three field digs (1,685 samples, two soils, the fill "
              f"relief's profile on {os.cpu_count()} processes): {by_type:.1f} s")
        return
    if args.diagnose:
        print(f"machine: {machine()}")
        for oil, label in ((True, "default (the oil column measured first)"),
                           (False, "--no-oil-column (every effect of the library fitted)")):
            med, lo, hi, d = bench_diagnose(args.repeat, oil)
            per_round = "; ".join(f"round {k}: evidence {r.wall_evidence:.0f} s, fits "
                                  f"{r.wall_fits:.0f} s" for k, r in enumerate(d.rounds, 1))
            print(f"diagnose {label}, 3 free-air excavator logs + 1 holdout, "
                  f"{os.cpu_count()} processes: median {med:.0f} s of {args.repeat} (min "
                  f"{lo:.0f}, max {hi:.0f}); added {', '.join(d.accepted) or 'nothing'}; "
                  f"{d.runs:,} simulations of one log a run ({d.repeats} asked again, "
                  f"handed back)\n  last run: {per_round}",
                  flush=True)
        return
    if args.calibration:
        med, lo, hi, cal = bench_calibration(args.repeat)
        print(f"machine: {machine()}\ncalibration, 5 parameters on boom_updown (16 s), 1 start, "
              f"{os.cpu_count()} processes: median {med:.1f} s of {args.repeat} "
              f"(min {lo:.1f}, max {hi:.1f}); cost {cal.cost_start:.4g} -> {cal.cost:.4g}")
        return
    head = ("| case | states | rtol | simulated [s] | wall, solve [ms] | wall, + all traces [ms] "
            "| real-time factor | IDA steps | residual calls (steps + Jacobians) | Jacobians "
            "| max error / range |")
    sep = "|" + "---|" * (head.count("|") - 1)
    out = [f"machine: {machine()}", f"median of {args.repeat} runs after a warm-up", "", head, sep]
    jits = []
    for name, path, t_end, traces in CASES:
        b = bench(path, t_end, traces, args.repeat, args.rtol)
        jits.append(b["jit"])
        out.append(row(name, b))
        print(out[-1], flush=True)
    ref_dir = pathlib.Path(args.shared) / "data" / "hopsan-reference"
    if ref_dir.exists():
        out += ["", "Peer circuits beside Hopsan 2.24 (its SimulationTime and hopsancli wall time, "
                "from the reference README):", "",
                head + " Hopsan SimulationTime [ms] | Hopsan wall [ms] |",
                sep + "---|---|"]
        for name, h_sim, h_wall, traces in PEERS:
            b = bench(f"circuits/peer/{name}.yaml", None, traces, args.repeat, args.rtol)
            out.append(row(name, b, f" {h_sim * 1e3:.2f} | {h_wall * 1e3:.0f} |"))
            print(out[-1], flush=True)
    else:
        out.append(f"(peer circuits skipped: {ref_dir} not found)")
    out.append("")
    out.append(f"kernel load per process (numba cache; compile on the first run after an "
               f"install): {jits[0]:.2f} s")
    text = "\n".join(out)
    print("\n" + text)
    if args.markdown:
        pathlib.Path(args.markdown).write_text(text + "\n")


if __name__ == "__main__":
    main()

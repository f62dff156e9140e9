#!/usr/bin/env python3
"""Soil estimation on the 20 t excavator's field digs (issue 5): fit the FEE
soil on all three digs, run the sliding-window cross-validation of Luengo,
Singh and Cannon (fit on the last 300 samples, predict the next dig), and
replay the three digs through the soil circuit. Prints the markdown tables
of docs/soil.md.

    python examples/soil_estimation.py [--circuit circuits/excavator_20t_soil.yaml]
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import pathlib
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import hydrasim  # noqa: E402
from hydrasim import compare  # noqa: E402
from hydrasim.fielddata import read_log  # noqa: E402
from hydrasim.soil import estimate as E  # noqa: E402
from hydrasim.soil.dig import DigGeometry, Machine, from_log  # noqa: E402

DIGS = ["dig_surface", "dig_1m", "dig_2m"]


def deg(x):
    return f"{math.degrees(x):.1f}"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--circuit", default=str(ROOT / "circuits" / "excavator_20t_soil.yaml"))
    ap.add_argument("--logs", default=str(ROOT / "data" / "excavator-field"))
    ap.add_argument("--density", type=float, default=1700.0,
                    help="soil unit mass held in the fit [kg/m^3] (0: fit it)")
    args = ap.parse_args(argv)
    circuit = hydrasim.load_circuit(args.circuit)
    # the digs with the rake the tooth's own inclination: the laws below add the offset
    machine = dataclasses.replace(Machine.from_circuit(circuit), rake_offset=0.0)
    logs = {n: read_log(pathlib.Path(args.logs) / f"{n}.csv") for n in DIGS}
    digs = {n: from_log(machine, logs[n]) for n in DIGS}
    fixed = {"gamma": args.density} if args.density else None

    print("## Joint fit on the three digs\n")
    both = DigGeometry.concat(list(digs.values()))
    for label, fx, law in (("plain FEE, gamma free", None, "plain"),
                           (f"plain FEE, gamma held at {args.density:g}", fixed, "plain"),
                           ("deep-cut law, gamma free", None, "deep"),
                           (f"deep-cut law, gamma held at {args.density:g}", fixed, "deep"),
                           ("deep-cut law and rake offset, gamma free", None, "rake"),
                           (f"deep-cut law and rake offset, gamma held at {args.density:g}",
                            fixed, "rake")):
        if law == "rake":
            fit = E.fit_fee_rake(both, fixed=fx, surcharge=0.0)
        elif law == "deep":
            fit = E.fit_fee_deep(both, fixed=fx, surcharge=0.0)
        else:
            fit = E.fit_fee(both, fixed=fx)
        v, s = fit.values, fit.std
        if law != "plain":
            label += f" (critical depth {fit.critical_depth:.3f} m, no surcharge"
            label += (f", rake offset {deg(fit.rake_offset)} deg)" if law == "rake" else ")")
        maes = [np.mean(np.abs(fit.predict(g, E.default_mask(g))
                               - g.force[E.default_mask(g)])) for g in digs.values()]
        print(f"- {label}: phi {deg(v[0])} +- {deg(s[0])} deg, delta {deg(v[1])} +- "
              f"{deg(s[1])} deg, c {v[2]:.0f} +- {s[2]:.0f} Pa, gamma {v[3]:.0f} +- {s[3]:.0f} "
              f"kg/m^3; {fit.n} samples, force RMS {fit.rms / 1e3:.1f} kN, "
              f"{fit.seconds * 1e3:.0f} ms; in-sample MAE per dig "
              + " / ".join(f"{m / 1e3:.1f}" for m in maes) + " kN")

    print("\n## Cross-validation (window 300 samples, predict the next dig)\n")
    print("| law | fit on -> predict | samples | analytical MAE [N] | empirical MAE [N] | "
          "peak [N] | fitted phi / delta / c / gamma (d_c) |")
    print("|---|---|---|---|---|---|---|")
    names = list(digs)
    for law, deep, rake in (("plain FEE", False, False), ("deep-cut", True, False),
                            ("deep-cut + rake offset", True, True)):
        for k, p in enumerate(E.cross_validate(digs, fixed=fixed, deep=deep, rake=rake)):
            v = p.fit.values
            dc = f" ({p.fit.critical_depth:.2f} m)" if deep else ""
            if rake:
                dc = f" ({p.fit.critical_depth:.2f} m, {deg(p.fit.rake_offset)} deg)"
            print(f"| {law} | {names[k]} -> {p.dig} | {p.samples} | {p.mae_analytical:,.0f} | "
                  f"{p.mae_empirical:,.0f} | {p.peak:,.0f} | {deg(v[0])} deg / {deg(v[1])} deg / "
                  f"{v[2]:.0f} Pa / {v[3]:.0f}{dc} |")

    print("\n## Simulated digs (the field commands through the soil circuit)\n")
    soil = circuit.component("soil")
    relief = max(c["cracking_pressure"] for c in circuit.components.values()
                 if c.type_name == "relief_valve")
    print(f"soil: phi {deg(soil['phi'])} deg, delta {deg(soil['delta'])} deg, c "
          f"{soil['cohesion']:.0f} Pa, gamma {soil['density']:.0f} kg/m^3, critical depth "
          f"{soil['critical_depth']:.3f} m, surcharge {soil['surcharge']:g}, rake offset "
          f"{deg(soil['rake_offset'])} deg; highest relief "
          f"setting {relief / 1e6:.1f} MPa\n")
    print("| dig | peak tip force sim / field [kN] | max depth sim / field [m] | payload [kg] "
          "| peak cap pressure arm / bucket / boom [MPa] | arm p_cap R | bucket p_cap R | wall [s] |")
    print("|---|---|---|---|---|---|---|---|")
    for n in DIGS:
        c = hydrasim.load_circuit(args.circuit)
        t0 = time.perf_counter()
        cmp = compare.compare(c, logs[n])
        wall = time.perf_counter() - t0
        r = cmp.result
        m = {x.channel: x for x in cmp.metrics if x.phase == "all"}
        g = digs[n]
        inside = g.in_soil()
        pk = [r[f"{j}_cyl.p_cap"].max() / 1e6 for j in ("arm", "bucket", "boom")]
        print(f"| {n} | {r['soil.force'].max() / 1e3:.0f} / {g.force[inside].max() / 1e3:.0f} | "
              f"{r['soil.depth'].max():.2f} / {g.depth.max():.2f} | "
              f"{r['soil.payload'][-1]:.0f} | " + " / ".join(f"{p:.1f}" for p in pk)
              + f" | {m['arm_cyl.p_cap'].r:.3f} | {m['bucket_cyl.p_cap'].r:.3f} | {wall:.2f} |")


if __name__ == "__main__":
    main()

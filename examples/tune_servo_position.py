#!/usr/bin/env python3
"""Tune the position loop of circuits/servo_position.yaml (issue 7, example a).

1. Simulate the circuit as declared (kp = 40 /m) and open the loop twice:
   at rest after the step, and while the piston moves with the valve
   unsaturated. Coulomb friction at rest acts as a stiff damper in the
   linear model (the slope of F_c tanh(v/v_eps) at v = 0), so the rest
   model hides the oil column's resonance that the moving one shows.
2. Check the declared gain against the specs on both plants.
3. Tune a controller of the chosen structure for minimum ITAE under the
   specs on both plants at once (a robust design).
4. Verify in the nonlinear circuit: a small step (linear range) and the
   declared 100 mm step (valve saturated).
5. Write a Bode plot of L(s) and the step responses, before and after, as
   PNG files, and print a markdown table.

Also shown: the trap of tuning on the rest model alone.

    python examples/tune_servo_position.py [-o tune_servo] [--gm 10] [--pm 60]
"""
from __future__ import annotations

import argparse
import math
import pathlib
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import hydrasim  # noqa: E402
from hydrasim.control import analyse, open_loop, tune, verify  # noqa: E402


def moving_time(result, controller="pid", u_max=0.4):
    """First time after the set-point step when the valve command is back
    inside +-u_max while the piston still moves: a moving, unsaturated
    operating point."""
    u = result[f"{controller}.out"]
    step = result.model.circuit.component("setpoint")["time"]
    k = np.flatnonzero((result.t > step) & (np.abs(u) < u_max))
    return float(result.t[k[0]])


def row(label, rep_moving, rep_rest, small, big):
    m, s = rep_moving.margins, small.step
    return (f"| {label} | {rep_moving.gains.kp:.1f} | {m.gain_margin_db:.1f} / "
            f"{rep_rest.margins.gain_margin_db:.1f} | {m.phase_margin_deg:.0f} / "
            f"{rep_rest.margins.phase_margin_deg:.0f} | {m.sensitivity_peak:.2f} | "
            f"{rep_moving.bandwidth / (2 * math.pi):.1f} | {s.rise_time * 1e3:.0f} | "
            f"{s.overshoot_pct:.1f} | {s.settling_time * 1e3:.0f} | "
            f"{big.step.overshoot_pct:.2f} | {big.step.settling_time * 1e3:.0f} | "
            f"{abs(big.step.final_error) * 100:.3f} |")


def meets(rep_list, small, big, spec):
    ok = all(r.stable and r.margins.gain_margin_db >= spec["gm"] - 0.05
             and r.margins.phase_margin_deg >= spec["pm"] - 0.05 for r in rep_list)
    ok &= small.step.overshoot_pct <= spec["overshoot"] and big.step.overshoot_pct <= spec["overshoot"]
    ok &= small.step.settling_time <= spec["settling"] and abs(big.step.final_error) <= 1e-3
    return bool(ok)


def plots(out, plant, before, after, runs):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    w = np.logspace(0, 4, 800)
    fig, (ax_m, ax_p) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
    for g, label in ((before, "before"), (after, "after")):
        L = g.response(w) * np.array([complex(plant.plant[0, 0](1j * x)) for x in w])
        ax_m.semilogx(w, 20 * np.log10(np.abs(L)), label=f"{label}: kp {g.kp:.1f}")
        ax_p.semilogx(w, np.degrees(np.unwrap(np.angle(L))))
    ax_m.axhline(0, color="k", lw=0.5)
    ax_p.axhline(-180, color="k", lw=0.5)
    ax_m.set_ylabel("|L| [dB]")
    ax_p.set_ylabel("phase of L [deg]")
    ax_p.set_xlabel("frequency [rad/s]")
    ax_m.set_title("loop transfer function, piston moving")
    ax_m.legend()
    ax_m.grid(True, which="both", alpha=0.3)
    ax_p.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "bode.png", dpi=110)
    plt.close(fig)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, key, title in ((axes[0], "small", "small step (linear range)"),
                           (axes[1], "big", "declared 100 mm step (valve saturated)")):
        for label in ("before", "after"):
            v, lin = runs[label][key], runs[label]["moving"]
            k = v.result.t >= v.t_step - 0.02
            t = v.result.t[k] - v.t_step
            ax.plot(t * 1e3, (v.result["sensor.out"][k] - v.y0) * 1e3, label=f"{label} (nonlinear)")
            if key == "small":
                ax.plot(lin.t * 1e3, lin.y * (v.y1 - v.y0) * 1e3, "--",
                        label=f"{label} (linear, moving)")
        ax.set_xlabel("time after step [ms]")
        ax.set_ylabel("position change [mm]")
        ax.set_title(title)
        ax.set_xlim(-20, 500)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "steps.png", dpi=110)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--circuit", default=str(ROOT / "circuits" / "servo_position.yaml"))
    ap.add_argument("-o", "--output", default="tune_servo", help="folder for the PNG files")
    ap.add_argument("--structure", default="P", help="P, PI, PD or PID (default P: the "
                    "valve-controlled cylinder integrates already)")
    ap.add_argument("--gm", type=float, default=10.0, help="minimum gain margin [dB]")
    ap.add_argument("--pm", type=float, default=60.0, help="minimum phase margin [deg]")
    ap.add_argument("--overshoot", type=float, default=5.0, help="maximum overshoot [%%]")
    ap.add_argument("--settling", type=float, default=0.25,
                    help="maximum 2 %% settling time of the small step [s]")
    ap.add_argument("--small", type=float, default=0.002, help="small step [m]")
    ap.add_argument("--no-plots", action="store_true")
    args = ap.parse_args(argv)
    spec = {"gm": args.gm, "pm": args.pm, "overshoot": args.overshoot, "settling": args.settling}
    circuit = hydrasim.load_circuit(args.circuit)
    t0 = time.perf_counter()
    r = hydrasim.simulate(circuit)
    t_move = moving_time(r)
    moving, rest = open_loop(r, t_move), open_loop(r, r.t[-1] - 0.05)
    before = moving.gains
    print(f"plant: loop opened at t = {t_move:.3f} s (moving, u = "
          f"{np.interp(t_move, r.t, r['pid.out']):.2f}) and t = {rest.t:.3f} s (at rest); "
          f"{moving.plant.nstates} states")
    lightly = [p for p in moving.plant.poles() if p.imag > 0 and -p.real / abs(p) < 0.3]
    for p in sorted(lightly, key=abs):
        print(f"  moving: lightly damped mode {abs(p):.0f} rad/s ({abs(p) / 2 / math.pi:.1f} Hz), "
              f"damping ratio {-p.real / abs(p):.2f}")
    tuned = tune([moving, rest], args.structure, "itae", gm_min_db=args.gm, pm_min_deg=args.pm,
                 overshoot_max_pct=args.overshoot)
    after = tuned.gains
    runs = {}
    for label, g in (("before", before), ("after", after)):
        runs[label] = {"moving": analyse(moving, g), "rest": analyse(rest, g),
                       "small": verify(circuit, g, amplitude=args.small), "big": verify(circuit, g)}
    # the trap: the same tuning on the rest model alone
    naive = tune([rest], args.structure, "itae", gm_min_db=args.gm, pm_min_deg=args.pm,
                 overshoot_max_pct=args.overshoot).gains
    naive_moving, naive_small = analyse(moving, naive), verify(circuit, naive, amplitude=args.small)
    seconds = time.perf_counter() - t0

    print(f"\nspecs: GM >= {args.gm:g} dB and PM >= {args.pm:g} deg on both plants, overshoot <= "
          f"{args.overshoot:g} %, small-step ({args.small * 1e3:g} mm) 2 % settling <= "
          f"{args.settling * 1e3:g} ms, final error of the declared step <= 0.1 %\n")
    print("| gains | kp [1/m] | GM moving / rest [dB] | PM moving / rest [deg] | Ms moving | "
          "bandwidth moving [Hz] | small step rise [ms] | overshoot [%] | settling [ms] | "
          "100 mm step overshoot [%] | settling [ms] | final error [%] |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    verdict = {}
    for label in ("before", "after"):
        x = runs[label]
        print(row(f"{label}", x["moving"], x["rest"], x["small"], x["big"]))
        verdict[label] = meets([x["moving"], x["rest"]], x["small"], x["big"], spec)
    print(f"\nbefore meets the specs: {verdict['before']}; after: {verdict['after']} "
          f"({tuned.evaluations} cost evaluations; whole script {seconds:.1f} s)")
    print(f"tuned on the rest model alone: {naive}; on the moving plant GM "
          f"{naive_moving.margins.gain_margin_db:.1f} dB, small step overshoot "
          f"{naive_small.step.overshoot_pct:.1f} % (nonlinear)")
    if not args.no_plots:
        out = pathlib.Path(args.output)
        out.mkdir(parents=True, exist_ok=True)
        plots(out, moving, before, after, runs)
        print(f"wrote {out / 'bode.png'} and {out / 'steps.png'}")
    return {"before": runs["before"], "after": runs["after"], "tuning": tuned, "verdict": verdict,
            "naive": (naive, naive_moving, naive_small), "seconds": seconds}


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Sensitivity of an excavator arm position loop across the arm cylinder's
stroke, and a gain schedule (issue 7, example c).

The arm of circuits/excavator_20t.yaml is driven out at a constant valve
command through its stroke. At points along the stroke the circuit is
linearised from the arm valve command to the arm cylinder position: the
plant P(s) of a proportional position loop ``cmd = kp (x_set - x)`` that
an automatic digging controller would close. Reported per point: the
lightly damped arm mode (the oil column on the linkage inertia), the
velocity gain, the ultimate gain, the gain for a stated gain margin (the
schedule) and the margin a single fixed gain would leave. A small command
step in the nonlinear circuit checks each linear model.

    python examples/arm_loop_across_stroke.py [-o arm_loop] [--points 6] [--gm 10]
"""
from __future__ import annotations

import argparse
import copy
import math
import pathlib
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import hydrasim  # noqa: E402
from hydrasim.components.sources import Step  # noqa: E402
from hydrasim.control import PIDGains, analyse, linearise, ultimate_gain  # noqa: E402


def arm_mode(plant, f_max=20.0):
    """The least damped oscillatory mode below f_max [Hz]: (Hz, damping ratio)."""
    modes = [p for p in plant.poles() if p.imag > 1.0 and abs(p) < 2 * math.pi * f_max]
    p = min(modes, key=lambda p: -p.real / abs(p))
    return abs(p) / (2 * math.pi), -p.real / abs(p)


def small_step_check(circuit, base, t, plant, u, du, horizon):
    """NRMSE of the linear prediction of a command step du at t against the
    nonlinear circuit (its response minus the base run), over horizon [s]."""
    import control
    c = copy.deepcopy(circuit)
    c.graph.nodes["arm_cmd"]["component"] = Step("arm_cmd", {"initial": u, "final": u + du,
                                                             "time": t})
    r = hydrasim.simulate(c, t_end=t + horizon)
    k = r.t >= t
    dx = r["arm_cyl.x"][k] - np.interp(r.t[k], base.t, base["arm_cyl.x"])
    lin = np.asarray(control.step_response(plant, T=r.t[k] - t).outputs).reshape(-1) * du
    return float(np.sqrt(np.mean((dx - lin) ** 2)) / np.ptp(dx))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--circuit", default=str(ROOT / "circuits" / "excavator_20t.yaml"))
    ap.add_argument("-o", "--output", default="arm_loop", help="folder for the PNG file")
    ap.add_argument("--command", type=float, default=0.5, help="arm valve command of the sweep")
    ap.add_argument("--points", type=int, default=6, help="operating points along the stroke")
    ap.add_argument("--gm", type=float, default=10.0, help="gain margin of the schedule [dB]")
    ap.add_argument("--step", type=float, default=0.01, help="command step of the check")
    ap.add_argument("--no-plots", action="store_true")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    circuit = hydrasim.load_circuit(args.circuit)
    circuit.component("arm_cmd").values["value"] = args.command
    stroke = circuit.component("arm_cyl")["stroke"]
    base = hydrasim.simulate(circuit, t_end=circuit.settings.t_end)
    x = base["arm_cyl.x"]
    lo, hi = x[0] + 0.1 * stroke, min(x.max(), stroke) - 0.1 * stroke
    rows = []
    for xp in np.linspace(lo, hi, args.points):
        k = int(np.flatnonzero(x >= xp)[0])
        t = float(base.t[k])
        plant = linearise(base, t, ["arm_cmd.value"], ["arm_cyl.x"])
        f, zeta = arm_mode(plant)
        ku, tu = ultimate_gain(plant)
        kv = abs(plant(1j * 0.5)) * 0.5                 # (m/s) per unit command, low frequency
        rows.append({"x": float(x[k]), "t": t, "plant": plant, "f": f, "zeta": zeta, "kv": kv,
                     "ku": ku, "kp": ku / 10 ** (args.gm / 20),
                     "check": small_step_check(circuit, base, t, plant, args.command, args.step,
                                               0.3)})
    fixed = min(r["kp"] for r in rows)
    for r in rows:
        r["scheduled"] = analyse(r["plant"], PIDGains(r["kp"]))
        r["fixed"] = analyse(r["plant"], PIDGains(fixed))
    seconds = time.perf_counter() - t0

    print(f"arm driven out at command {args.command:g}; P position loop, schedule for GM "
          f"{args.gm:g} dB; check: {args.step:g} command step, 0.3 s, linear vs nonlinear\n")
    print("| arm cyl. x [mm] | arm mode [Hz] | damping | velocity gain [m/s] | K_u [1/m] | "
          "scheduled kp [1/m] | its bandwidth [Hz] | GM with kp "
          f"{fixed:.2f} [dB] | its bandwidth [Hz] | linear check NRMSE [%] |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['x'] * 1e3:.0f} | {r['f']:.2f} | {r['zeta']:.3f} | {r['kv']:.3f} | "
              f"{r['ku']:.1f} | {r['kp']:.2f} | {r['scheduled'].bandwidth / 2 / math.pi:.2f} | "
              f"{r['fixed'].margins.gain_margin_db:.1f} | "
              f"{r['fixed'].bandwidth / 2 / math.pi:.2f} | {100 * r['check']:.1f} |")
    print(f"\n{len(rows)} operating points, {seconds:.1f} s")
    if not args.no_plots:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        out = pathlib.Path(args.output)
        out.mkdir(parents=True, exist_ok=True)
        xs = [r["x"] * 1e3 for r in rows]
        fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 8))
        axes[0].plot(xs, [r["f"] for r in rows], "o-")
        axes[0].set_ylabel("arm mode [Hz]")
        ax2 = axes[0].twinx()
        ax2.plot(xs, [r["zeta"] for r in rows], "s--", color="C1")
        ax2.set_ylabel("damping ratio", color="C1")
        axes[1].plot(xs, [r["kp"] for r in rows], "o-", label=f"scheduled (GM {args.gm:g} dB)")
        axes[1].axhline(fixed, color="C1", label="fixed (worst point)")
        axes[1].set_ylabel("kp [1/m]")
        axes[1].legend()
        axes[2].plot(xs, [r["fixed"].margins.gain_margin_db for r in rows], "o-", color="C1",
                     label="fixed kp")
        axes[2].axhline(args.gm, color="k", lw=0.5)
        axes[2].set_ylabel("gain margin [dB]")
        axes[2].set_xlabel("arm cylinder position [mm]")
        axes[2].legend()
        for ax in axes:
            ax.grid(True, alpha=0.3)
        fig.tight_layout()
        fig.savefig(out / "arm_loop.png", dpi=110)
        plt.close(fig)
        print(f"wrote {out / 'arm_loop.png'}")
    return {"rows": rows, "fixed": fixed, "seconds": seconds}


if __name__ == "__main__":
    main()

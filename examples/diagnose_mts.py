#!/usr/bin/env python3
"""Run the model-improvement loop (``hydrasim.diagnose``) on the measured MTS
actuator chirps (issue 6): calibrate the loop gain on the 0 A chirp, find
the effects the servo-loop circuit lacks, validate on the 1 A chirp.

The chirps are 53 s at 1 kHz; the loop runs on 3 s windows of them (1, 8
and 17 Hz of the 0 A chirp to fit, 5 and 13 Hz of the 1 A chirp to hold
out). A window's replay starts from rest while the rig is moving, so each
window begins 0.3 s early and those first 0.3 s are not scored (the
measured channel is blanked there: missing samples count nowhere), which
keeps the start transient out of the fit and of the metrics.

    python examples/diagnose_mts.py [--data DIR] [--settle 0.3] [--no-sensor-lag]
"""
from __future__ import annotations

import argparse
import dataclasses
import pathlib
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import hydrasim  # noqa: E402
from hydrasim.calibration import fit_params  # noqa: E402
from hydrasim.calibration.fit import ReplaySet  # noqa: E402
from hydrasim.diagnose import diagnose  # noqa: E402
from hydrasim.diagnose import report  # noqa: E402
from hydrasim.diagnose.effects import candidates  # noqa: E402
from hydrasim.fielddata import read_log  # noqa: E402

DATA = ROOT.parent / "shared" / "data" / "mts-actuator"


def window(log, start: float, length: float, settle: float, scored: str = "x_meas"):
    """``length`` seconds of a log from ``start``, preceded by ``settle``
    seconds that drive the replay but are not scored."""
    m = (log.t >= start - settle) & (log.t <= start + length)
    t = log.t[m]
    cols = {k: v[m].copy() for k, v in log.columns.items()}
    cols[scored][t < start] = np.nan
    return dataclasses.replace(log, t=t - t[0], columns=cols,
                               name=f"{log.name}[{start:g}-{start + length:g} s]")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default=str(DATA))
    ap.add_argument("--circuit", default=str(ROOT / "circuits" / "mts_actuator.yaml"))
    ap.add_argument("--settle", type=float, default=0.3, help="unscored lead-in [s] (0.3)")
    ap.add_argument("--length", type=float, default=3.0, help="scored window [s] (3)")
    ap.add_argument("--no-sensor-lag", action="store_true",
                    help="leave the reading's lag out of the library (the data are unfiltered)")
    args = ap.parse_args(argv)
    data = pathlib.Path(args.data)
    if not (data / "chirp_0A.csv").exists():
        print(f"skipped: the MTS chirp logs are not in {data} (the team's ../shared folder)")
        return None
    circuit = hydrasim.load_circuit(args.circuit)
    l0, l1 = read_log(data / "chirp_0A.csv"), read_log(data / "chirp_1A.csv")
    fit = [window(l0, s, args.length, args.settle) for s in (6.0, 26.0, 46.0)]
    hold = [window(l1, s, args.length, args.settle) for s in (16.0, 36.0)]
    baseline = fit_params(circuit, {"pid.kp": (20.0, 2000.0)})
    effects = None
    if args.no_sensor_lag:
        # the data's README: "No filtering was applied" to the logged LVDT reading; an
        # engineer who takes that at its word does not offer a lag of the reading
        effects = sorted({c.effect for c in candidates(circuit)} - {"sensor_lag"})
    t0 = time.perf_counter()
    d = diagnose(circuit, fit, hold, baseline=baseline, rtol=1e-6, effects=effects)
    print(report.text(d))
    for p, v, (a, b) in zip(d.params, d.values, d.ci95):
        print(f"  {p.key} = {v:.5g} [{a:.5g} .. {b:.5g}] {p.unit}")
    print(f"\n{time.perf_counter() - t0:.0f} s")
    # the diagnosed model on the whole held-out 1 A chirp (the comparison:
    # a fitted second-order transfer function reaches NRMSE 1.7 %, R 0.9992)
    whole = {}
    for label, params, values in (("calibrated baseline", d.start_params, d.start_values),
                                  ("diagnosed", d.params, d.values)):
        rs = ReplaySet(circuit, [l1], [p.refs for p in params], ["x_meas"], None, 1e-6)
        m = rs.metrics(values)[0]
        whole[label] = m
        print(f"whole chirp_1A, {label}: R {m.r:.4f}, NRMSE {100 * m.nrmse:.2f} %, max error "
              f"{m.max_error * 1e3:.3f} mm")
    return d, whole


if __name__ == "__main__":
    main()

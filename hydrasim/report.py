"""The compare report: a metrics table (terminal and CSV), one PNG per
channel group with simulated vs measured traces and the residual beneath,
and a Markdown page tying them together. Files are written atomically; a
report never writes over an input file."""
from __future__ import annotations

import csv
import io
import math
import os

import numpy as np

from hydrasim.compare import Comparison
from hydrasim.result import atomic_write, file_sha256, guard_outputs, now_iso

SCALE = {"Pa": (1e-6, "MPa"), "m": (1e3, "mm"), "m/s": (1e3, "mm/s"), "N": (1e-3, "kN"),
         "m^3/s": (6e4, "L/min"), "rad": (180 / math.pi, "deg")}


def _fmt(v, unit=None):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    if unit in SCALE:
        k, u = SCALE[unit]
        return f"{v * k:.4g} {u}"
    return f"{v:.4g}" + (f" {unit}" if unit and unit != "1" else "")


def table(cmp: Comparison) -> str:
    """The metrics as an aligned text table."""
    head = ["channel", "phase", "R", "RMSE", "NRMSE", "max error", "at [s]", "bias"]
    rows = [head]
    for m in cmp.metrics:
        rows.append([m.channel, m.phase, "-" if math.isnan(m.r) else f"{m.r:.3f}",
                     _fmt(m.rmse, m.unit), "-" if math.isnan(m.nrmse) else f"{100 * m.nrmse:.1f} %",
                     _fmt(m.max_error, m.unit), "-" if math.isnan(m.t_max_error) else f"{m.t_max_error:.2f}",
                     _fmt(m.bias, m.unit)])
    widths = [max(len(r[i]) for r in rows) for i in range(len(head))]
    lines = ["  ".join(c.ljust(w) if i < 2 else c.rjust(w) for i, (c, w) in enumerate(zip(r, widths)))
             for r in rows]
    lines.insert(1, "-" * len(lines[0]))
    return "\n".join(lines)


def markdown_table(cmp: Comparison) -> str:
    out = ["| channel | phase | R | RMSE | NRMSE | max error | at [s] | bias |",
           "|---|---|---|---|---|---|---|---|"]
    for m in cmp.metrics:
        out.append(f"| `{m.channel}` | {m.phase} | {'-' if math.isnan(m.r) else f'{m.r:.3f}'} | "
                   f"{_fmt(m.rmse, m.unit)} | {'-' if math.isnan(m.nrmse) else f'{100 * m.nrmse:.1f} %'} | "
                   f"{_fmt(m.max_error, m.unit)} | "
                   f"{'-' if math.isnan(m.t_max_error) else f'{m.t_max_error:.2f}'} | "
                   f"{_fmt(m.bias, m.unit)} |")
    return "\n".join(out)


def groups(cmp: Comparison, spec: dict | None = None) -> dict[str, list[str]]:
    """Channel groups for the plots: from ``channels.groups`` or by the
    part of the column name before the first dot."""
    if spec:
        return {str(k): [str(c) for c in v] for k, v in spec.items()}
    out: dict[str, list[str]] = {}
    for col in cmp.simulated:
        out.setdefault(col.split(".")[0], []).append(col)
    return out


def plot_group(cmp: Comparison, name: str, cols: list[str], path: str) -> None:
    """Simulated vs measured traces of one group, the residual beneath, and a
    zoom on the window around the largest error."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    unit = cmp.units[cols[0]]
    _, u = SCALE.get(unit, (1.0, unit))
    fig, (ax, axr, axz) = plt.subplots(3, 1, figsize=(10, 8.5),
                                       gridspec_kw={"height_ratios": [3, 1.3, 2.2]})
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    t = cmp.t
    worst, t_worst = -1.0, t[len(t) // 2]
    for i, col in enumerate(cols):
        c = colors[i % len(colors)]
        kk, _ = SCALE.get(cmp.units[col], (1.0, None))
        meas, sim = cmp.measured[col] * kk, cmp.simulated[col] * kk
        res = sim - meas
        for a in (ax, axz):
            a.plot(t, meas, color=c, lw=2.4, alpha=0.35, label=f"{col} measured")
            a.plot(t, sim, color=c, lw=1.0, label=f"{col} simulated")
        axr.plot(t, res, color=c, lw=0.9)
        k = int(np.nanargmax(np.abs(res))) if np.isfinite(res).any() else 0
        span = np.nanmax(np.abs(meas)) or 1.0
        if abs(res[k]) / span > worst:
            worst, t_worst = abs(res[k]) / span, t[k]
    ax.set_ylabel(f"[{u}]")
    ax.set_title(f"{cmp.log.name}: {name}")
    ax.legend(fontsize=8, ncol=2, loc="best")
    axr.axhline(0, color="k", lw=0.6)
    axr.set_ylabel(f"sim - meas [{u}]")
    half = max(min(0.05 * (t[-1] - t[0]), 1.0), 10 * (t[1] - t[0]))
    lo, hi = max(t[0], t_worst - half), min(t[-1], t_worst + half)
    axz.set_xlim(lo, hi)
    m = (t >= lo) & (t <= hi)
    vals = np.concatenate([np.concatenate([cmp.measured[c][m], cmp.simulated[c][m]])
                           * SCALE.get(cmp.units[c], (1.0, None))[0] for c in cols])
    vals = vals[np.isfinite(vals)]
    if vals.size:
        pad = 0.05 * (vals.max() - vals.min() or 1.0)
        axz.set_ylim(vals.min() - pad, vals.max() + pad)
    axz.set_title(f"around the largest error (t = {t_worst:.2f} s)", fontsize=9)
    axz.set_ylabel(f"[{u}]")
    axz.set_xlabel("time [s]")
    for a in (ax, axr, axz):
        a.grid(alpha=0.3)
    axr.set_xlim(ax.get_xlim())
    fig.subplots_adjust(left=0.08, right=0.98, top=0.95, bottom=0.06, hspace=0.38)  # no
    # tight_layout: it measures every text box and costs a quarter second a figure
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    plt.close(fig)
    tmp = path + ".tmp"
    with open(tmp, "wb") as f:
        f.write(buf.getvalue())
    os.replace(tmp, path)


def write(cmp: Comparison, folder: str, circuit_path: str, inputs: list[str],
          group_spec: dict | None = None) -> list[str]:
    """Write metrics.csv, one PNG per group and report.md into folder."""
    import hydrasim
    folder = os.path.abspath(folder)
    names = ["metrics.csv", "report.md"] + [f"{cmp.log.name}_{g}.png" for g in
                                            groups(cmp, group_spec)]
    guard_outputs([os.path.join(folder, n) for n in names], inputs)
    os.makedirs(folder, exist_ok=True)
    written = []
    buf = io.StringIO()
    buf.write(f"# hydrasim: {hydrasim.__version__}\n# date: {now_iso()}\n"
              f"# circuit: {circuit_path}\n# circuit_sha256: {file_sha256(circuit_path, 64)}\n"
              f"# log: {cmp.log.path}\n# log_sha256: {file_sha256(cmp.log.path, 64)}\n")
    w = csv.writer(buf, lineterminator="\n")
    keys = list(cmp.metrics[0].row()) if cmp.metrics else []
    w.writerow(keys)
    for m in cmp.metrics:
        w.writerow([v if not isinstance(v, float) else f"{v:.6g}" for v in m.row().values()])
    atomic_write(os.path.join(folder, "metrics.csv"), buf.getvalue())
    written.append(os.path.join(folder, "metrics.csv"))
    pngs = []
    for name, cols in groups(cmp, group_spec).items():
        png = os.path.join(folder, f"{cmp.log.name}_{name}.png")
        plot_group(cmp, name, cols, png)
        pngs.append(os.path.basename(png))
        written.append(png)
    st = cmp.result.stats
    md = [f"# {cmp.log.name}: simulated vs measured", "",
          f"- circuit: `{circuit_path}` (sha256 {file_sha256(circuit_path)})",
          f"- log: `{cmp.log.path}` (sha256 {file_sha256(cmp.log.path)}), {len(cmp.t)} samples, "
          f"{cmp.log.duration:g} s",
          f"- hydrasim {hydrasim.__version__}, {now_iso()}; solver {st.get('solver')}, "
          f"rtol {st.get('rtol')}, {st.get('steps')} steps, solve {cmp.timing.get('solve', 0):.2f} s",
          "", "## Metrics", "",
          "R: correlation; NRMSE: RMSE / measured range; max error and when it occurs; "
          "bias: mean(simulated - measured).", "", markdown_table(cmp), ""]
    if cmp.notes:
        md += ["## Notes", ""] + [f"- {n}" for n in cmp.notes] + [""]
    md += ["## Traces", ""] + [f"![{p}]({p})" for p in pngs] + [""]
    atomic_write(os.path.join(folder, "report.md"), "\n".join(md))
    written.append(os.path.join(folder, "report.md"))
    return written



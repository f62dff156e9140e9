"""The diagnose report: text for the terminal, report.md, and a PNG per log
of each channel's residual before and after."""
from __future__ import annotations

import math
import os
import textwrap

from hydrasim.calibration.fit import ReplaySet
from hydrasim.diagnose.loop import Diagnosis


def oil_column_text(d: Diagnosis) -> list[str]:
    """The oil column measured before the loop (diagnose(oil_column=True))."""
    if d.oil_column is None:
        return []
    out = [d.oil_column.text()]
    if not d.oil_column_costs:
        return out + [""]
    fit0, fit1, hold0, hold1 = d.oil_column_costs
    hold = "" if math.isnan(hold0) else f", holdout cost {hold0:.4g} -> {hold1:.4g}"
    if d.oil_column_applied:
        out.append("  set in the circuit before the loop: " + "; ".join(d.oil_column_applied))
        out.append(f"  fit cost {fit0:.4g} -> {fit1:.4g}{hold}")
    else:
        out.append(f"  not set: it raises the cost (fit cost {fit0:.4g} -> {fit1:.4g}{hold})")
    return out + [""]


def text(d: Diagnosis) -> str:
    out = oil_column_text(d)
    for k, r in enumerate(d.rounds, 1):
        out.append(f"round {k}: evidence (share of the residual each effect removes to first "
                   "order), best first:")
        for name, s in r.evidence[:6]:
            out.append(f"    {name:32s} {s:6.3f}")
        sig = "; ".join(f"{col}: " + ", ".join(f"{n} {v:+.2f}" for n, v in r.signatures[col])
                        for col in list(r.signatures)[:3])
        out.append(f"  residual correlates with: {sig}")
        stuck = [f"{col} {a} / {b}" for col, (a, b) in r.stops.items() if a > b]
        if stuck:
            out.append("  dead stops after moving, log / model (static friction stops a "
                       "motion dead, a viscous loss never): " + ", ".join(stuck))
        branched = {b["name"] for b in r.lookahead}
        for f in r.fitted:
            vals = ", ".join(f"{v:.4g} [{a:.4g} .. {b:.4g}] {u}" for v, (a, b), u in
                             zip(f["values"], f["ci95"], f["units"]))
            verdict = "ACCEPTED" if f["name"] == r.accepted else (
                "not added this round (its branch ends higher, below)" if f["name"] in branched
                else "not added this round; fitted again in the next (a large gain the "
                "interval cannot yet tell from 'off')" if f.get("pending")
                else "not added this round (another gains more)" if f.get("kept")
                else "rejected")
            why = "" if f["significant"] else " (interval includes 'off')"
            if f.get("holdout_rise", 0.0) > d.min_gain:
                why += f" (its refit raises the holdout cost {100 * f['holdout_rise']:+.1f} %)"
            edge = [side for side in f.get("at_bound", []) if side]
            if edge:
                why += f" (at its {edge[0]} bound: it may stand in for another effect)"
            how = "AIC gain on the fit logs (the holdout is blind to it)" if f.get("blind") \
                else "holdout gain" if d.before_holdout else "AIC gain"
            if f.get("deferred"):
                why += (f" (batch {f['batch']}, fitted last: the holdout logs cannot see "
                        "it, so it may win only a round nothing they see wins)")
            elif f.get("batch", 1) > 1:
                why += (f" (batch {f['batch']}: evidence {f['evidence']:.3f}, "
                        f"{r.spread.get(f['name'], 0.0):.3f} without the log that shows it best)")
            out.append(f"  fitted {f['name']:30s} {vals}; {how} {100 * f['gain']:+.1f} %"
                       f"{why}: {verdict}")
        if r.lookahead:
            out.append("  close round: both followed one round further (holdout cost after "
                       "their next round; the lower is kept):")
            for b in r.lookahead:
                mark = "kept" if b["name"] == r.accepted else "dropped"
                out.append(f"    {b['name']:30s} (gain {100 * b['gain']:+.1f} %), then "
                           f"{b['next'] or 'nothing'}: {b['holdout_cost']:.4g}: {mark}")
        if r.accepted is None:
            out.append("  nothing improves the holdout logs enough: stop")
        out.append(f"  ({r.wall_evidence:.1f} s for the evidence, {r.wall_fits:.1f} s for "
                   "the fits)")
    out.append("")
    for name, change in d.dropped:
        out.append(f"backward step: {name} no longer significant with the later effects; "
                   f"refitted without it the holdout changes {100 * change:+.1f} %: dropped")
    out.append("effects added: " + (", ".join(d.accepted) or "none"))
    if d.faded:
        out.append("  no longer significant with the later effects in (final 95 % interval "
                   "includes 'off'): " + ", ".join(d.faded))
    out.append("")
    out.append(table(d))
    return "\n".join(out)


def table(d: Diagnosis) -> str:
    rows = [f"{'set':8s} {'log':18s} {'channel':20s} {'R before':>9s} {'R after':>8s} "
            f"{'NRMSE before':>13s} {'NRMSE after':>12s} {'max err before':>15s} "
            f"{'max err after':>14s}"]
    for label, before, after in (("fit", d.before_fit, d.after_fit),
                                 ("holdout", d.before_holdout, d.after_holdout)):
        for a, b in zip(before, after):
            rows.append(f"{label:8s} {a.phase:18s} {a.channel:20s} {a.r:9.4f} {b.r:8.4f} "
                        f"{100 * a.nrmse:12.2f}% {100 * b.nrmse:11.2f}% {a.max_error:15.4g} "
                        f"{b.max_error:14.4g}")
    return "\n".join(rows)


def before_after(d: Diagnosis, circuit, log, rtol):
    """(replay, simulated channels before, after) of ``log``: before, the
    given ``circuit`` at the start values (the report's "before" metrics);
    after, the diagnosed model: the circuit the loop ran on (with the oil
    column the diagnosis set in, if it did) at the fitted values."""
    diagnosed = d.circuit if d.circuit is not None else circuit
    runs = []
    for c, params, values in ((circuit, d.start_params, d.start_values),
                              (diagnosed, d.params, d.values)):
        rp, sim = ReplaySet(c, [log], [p.refs for p in params], None, None,
                            rtol).runs(values)[0]
        runs.append(sim)
    return rp, runs[0], runs[1]


def plots(d: Diagnosis, circuit, logs, folder: str, rtol) -> list[str]:
    """One PNG per log: every channel's residual with the given circuit and
    the diagnosed model (:func:`before_after`)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    files = []
    for log in logs:
        rp, *runs = before_after(d, circuit, log, rtol)
        cols = list(runs[0])
        fig, axes = plt.subplots(len(cols), 1, figsize=(11, 2.2 * len(cols)), sharex=True,
                                 squeeze=False)
        for ax, col in zip(axes[:, 0], cols):
            meas = rp.measured[col]
            for sim, label, color in ((runs[0], "before", "tab:red"),
                                      (runs[1], "after", "tab:blue")):
                ax.plot(rp.t, sim[col] - meas, color=color, lw=0.8, label=label)
            ax.axhline(0, color="k", lw=0.5)
            ax.set_ylabel(f"{col}\nsim - meas", fontsize=8)
            ax.legend(loc="upper right", fontsize=8)
        axes[-1, 0].set_xlabel("time [s]")
        title = (f"{log.name}: residual before / after "
                 f"({', '.join(d.accepted) or 'no effect added'})")
        lines = textwrap.wrap(title, 90)
        fig.suptitle("\n".join(lines), fontsize=10)
        fig.tight_layout(rect=(0, 0, 1, 1 - 0.012 * len(lines)))
        path = os.path.join(folder, f"residual_{log.name}.png")
        tmp = path + ".tmp.png"
        fig.savefig(tmp, dpi=110)
        plt.close(fig)
        os.replace(tmp, path)
        files.append(path)
    return files


def markdown(d: Diagnosis, circuit_path: str, logs, holdout, pngs,
             extra: list[str] | None = None) -> str:
    """The report (``extra``: further sections' lines, at the end)."""
    md = [f"# diagnose: {os.path.basename(circuit_path)}", "",
          f"- fit logs: {', '.join(lg.name for lg in logs)}",
          f"- holdout logs: {', '.join(lg.name for lg in holdout) or 'none (AIC on the fit logs)'}",
          f"- effects added: {', '.join(d.accepted) or 'none'}"
          + (f" (no longer significant with the later ones in: {', '.join(d.faded)})"
             if d.faded else ""),
          f"- {d.wall:.1f} s, {d.runs:,} simulations of one log", "",
          "## Rounds", "", "```", text(d), "```", "", "## Fitted parameters", "",
          "| parameter | value | 95 % interval | unit |", "|---|---|---|---|"]
    for p, v, (a, b) in zip(d.params, d.values, d.ci95):
        md.append(f"| `{p.key}` | {v:.5g} | {a:.5g} .. {b:.5g} | {p.unit} |")
    md += ["", "## Residuals", ""] + [f"![{os.path.basename(p)}]({os.path.basename(p)})"
                                      for p in pngs] + [""]
    return "\n".join(md + list(extra or []))

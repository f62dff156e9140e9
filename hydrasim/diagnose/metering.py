"""The valves' metering read from the logs: each open-centre section's
meter-in area over its spool travel, against the tables the circuit declares.

A section's meter-in edge (P->A with the spool at x > 0, P->B at x < 0)
passes the flow its work port's actuators take; where the log measures the
supply pressure, the work port's pressure and the actuator's travel, the
edge's effective area follows from the orifice law, whatever the load::

    x      = the log's command as the model plays it (the drive's delay and
             gain) through the spool's lag (first- or second-order, the
             section's own time constant or natural frequency)
    Q_in   = sum over the cylinders on the fed port of  A_port v    (A_A v for A, -A_B v for B)
    dp     = p_P - p_port                     (the load check, open over its small drop)
    A_eff  = Q_in / (Cd sqrt(2 dp / rho))

and the declared area is ``metering_gain`` times the section's table at x.
The rates are taken from a local quadratic over 50 ms (Savitzky-Golay).
The samples kept move the actuator (Q_in above 1 mm/s of its area), drop at
least ``min_drop`` over the edge, hold the fed port 1 MPa above the
atmosphere (below, an over-running load, the arm falling in or the boom
down, draws oil through the anti-cavitation check as well: the free-air arm-in
at 4-5 mm reads 1.8 times its table so), and compress the port's oil by less
than a quarter of Q_in (``V / beta |dp_port/dt|``, V the dead volumes, the volumes
and hoses on the port and half the chamber: an upper bound). Binned over
the table's own stroke points: per bin the samples, the median measured area
with its quartiles, the median declared area and their ratio.

Why: a circuit's metering comes from a datasheet's curves, and a machine's
valve can be cut otherwise; the digs of the field logs spend 2-5 s per
section at part stroke where the free-air logs spend under 1 s, and their
pressures cannot tell a metering error from a soil error in a replay. Read
from the logs the edge is measured apart from the load (docs/metering.md).
The work-port pressure is the
actuator's (a hose between valve and cylinder counts in the edge), the sensor
lags are not undone, and the return edge (A->T, B->T) is not read: its
downstream pressure, the return line's, is seldom logged.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hydrasim.compare import channel_map
from hydrasim.errors import Diagnostic, HydrasimError

MIN_DROP = 0.5e6          # Pa: least pressure drop over the edge for a sample to count
MIN_SPEED = 1e-3          # m/s: least actuator speed
MAX_COMPRESSION = 0.25    # the port's compression flow, at most this share of Q_in
MIN_BIN = 5               # samples a bin needs to be reported
SMOOTH = 0.05             # s: window of the local quadratic the rates are taken from
FLAG_SAMPLES = 20         # a bin this full is flagged when off its table by more than AGREE
AGREE = (0.8, 1.25)
MIN_PORT = 1.0e6          # Pa gauge: least fed-port pressure (below it an over-running
                          # load may draw oil through an anti-cavitation check as well)


@dataclass
class Bin:
    lo: float                 # spool travel [m]
    hi: float
    n: int
    measured: float           # median effective area [m^2]
    q25: float
    q75: float
    declared: float           # median declared area [m^2]
    x: float = 0.0            # median spool travel of its samples [m]
    model_n: int = 0          # the model's replay of the same logs, read the same way
    model: float = math.nan   # its median area [m^2]

    @property
    def ratio(self) -> float:
        return self.measured / self.declared if self.declared > 0 else math.inf

    @property
    def against_model(self) -> float:
        """Measured over the replay's area: the method's own bias cancels."""
        return self.measured / self.model if self.model_n >= MIN_BIN else math.nan


@dataclass
class EdgeMap:
    """One meter-in edge of one section, read from the logs."""
    valve: str
    edge: str                 # "P-A" or "P-B"
    table: tuple              # (travel [m], declared area [m^2]) over the whole stroke
    cylinders: list           # [(cylinder, port)] fed through it
    supply: str               # log column of the supply pressure
    port_pressure: str        # log column of the work port's pressure
    command: str              # log column of the section's command
    bins: list = field(default_factory=list)
    x: np.ndarray = None      # every kept sample: spool travel [m], measured and declared area
    measured: np.ndarray = None
    declared: np.ndarray = None

    @property
    def samples(self) -> int:
        return 0 if self.x is None else int(self.x.size)

    def ratio(self) -> float:
        """Median of measured over declared area over every kept sample where
        the edge is open (nan without samples)."""
        if not self.samples:
            return float("nan")
        ok = self.declared > 0
        return float(np.median(self.measured[ok] / self.declared[ok])) if ok.any() else math.nan


@dataclass
class Metering:
    edges: list               # EdgeMap
    skipped: list             # (valve, reason)

    replayed: bool = False    # the bins carry the model's replay (read_metering(against=...))

    def ratio(self, b: Bin) -> float:
        """A bin's measured area over its reference: the replay's when read
        against one, else the declared table's."""
        return b.against_model if self.replayed else b.ratio

    def full(self) -> list:
        """(edge, bin) of every bin of FLAG_SAMPLES or more samples (on the
        replay too, when read against one)."""
        return [(e, b) for e in self.edges for b in e.bins if b.n >= FLAG_SAMPLES
                and (not self.replayed or b.model_n >= FLAG_SAMPLES)]

    def off(self) -> list:
        """The bins of :meth:`full` whose :meth:`ratio` is outside AGREE."""
        return [(e, b) for e, b in self.full() if not AGREE[0] <= self.ratio(b) <= AGREE[1]]

    def text(self) -> str:
        out = []
        for e in self.edges:
            cyl = ", ".join(f"{c}.{'cap' if p == 'A' else 'rod'}" for c, p in e.cylinders)
            out.append(f"{e.valve} {e.edge} (feeds {cyl}; supply {e.supply}, port {e.port_pressure}, "
                       f"command {e.command}): {e.samples} samples")
            if not e.bins:
                out.append("  no stroke bin has samples (the edge is not read from these logs)")
                continue
            rep = self.replayed
            out.append("  | spool [mm] | samples | measured [mm^2] (quartiles) | declared [mm^2] | "
                       "ratio |" + (" model's replay [mm^2] (samples) | measured / replay |"
                                    if rep else ""))
            for b in e.bins:
                extra = (f" {b.model * 1e6:.1f} ({b.model_n}) | {b.against_model:.2f} |"
                         if rep and b.model_n >= MIN_BIN else " - | - |" if rep else "")
                out.append(f"  | {b.lo * 1e3:.1f}-{b.hi * 1e3:.1f} | {b.n} | {b.measured * 1e6:.1f} "
                           f"({b.q25 * 1e6:.1f}-{b.q75 * 1e6:.1f}) | {b.declared * 1e6:.1f} | "
                           f"{b.ratio:.2f} |" + extra)
            out.append(f"  median ratio over the samples: {e.ratio():.2f}")
        for valve, why in self.skipped:
            out.append(f"{valve}: not read ({why})")
        return "\n".join(out)


def _nodes(circuit):
    by_port = {}
    for nd in circuit.physical_nodes():
        for m in nd.members:
            by_port[m] = nd
    return by_port


def _pressure_columns(circuit, channels, by_port) -> dict:
    """node name -> the compared channel (compare.Channel) reading that
    node's pressure."""
    comps = circuit.components
    out = {}
    for c in channels:
        parts = c.trace.split(".")
        node = None
        if len(parts) == 2 and parts[1] == "p":
            node = next((nd for nd in by_port.values() if nd.name == parts[0]), None)
        elif len(parts) == 3 and parts[2] == "p":
            node = by_port.get((parts[0], parts[1]))
        elif len(parts) == 2 and parts[0] in comps and comps[parts[0]].type_name == "cylinder" \
                and parts[1] in ("p_cap", "p_rod"):
            node = by_port.get((parts[0], "A" if parts[1] == "p_cap" else "B"))
        if node is not None and node.name not in out:
            out[node.name] = c
    return out


def _travel_columns(circuit, channels, by_port) -> dict:
    """cylinder -> compared channel of its travel (its ``x``, or the
    excavator linkage's cylinder length on its rod)."""
    comps = circuit.components
    by_trace = {c.trace: c for c in channels}
    out = {}
    for name, comp in comps.items():
        if comp.type_name != "cylinder":
            continue
        if f"{name}.x" in by_trace:
            out[name] = by_trace[f"{name}.x"]
            continue
        rod = by_port.get((name, "rod"))
        for other, port in (rod.members if rod else []):
            if comps[other].type_name == "excavator_linkage" and \
                    f"{other}.{port}_length" in by_trace:
                out[name] = by_trace[f"{other}.{port}_length"]
    return out


def _reach(node, by_port, comps):
    """The hydraulic nodes joined to ``node`` through hoses (no valve between)."""
    seen, todo = {node.name: node}, [node]
    while todo:
        nd = todo.pop()
        for c, _ in nd.members:
            if comps[c].type_name != "hose":
                continue
            for p in ("A", "B"):
                other = by_port.get((c, p))
                if other is not None and other.name not in seen:
                    seen[other.name] = other
                    todo.append(other)
    return list(seen.values())


def _spool(t, cmd, valve) -> np.ndarray:
    """The spool travel [m] for the command trace (the section's lag)."""
    ref = cmd if valve["command"] == "position" else \
        np.clip(cmd, -1.0, 1.0) * valve["spool_stroke"]
    x = np.zeros_like(ref)
    wn = 2 * math.pi * valve["natural_frequency"]
    if len(t) < 2:
        return ref.copy()
    x[0] = ref[0]
    if wn <= 0:         # the command as the model plays it: linear between samples
        from hydrasim.compare import first_order_lag
        return first_order_lag(t, ref, valve["time_constant"])
    zeta, xk, vk = valve["damping"], ref[0], 0.0
    for k in range(1, len(t)):
        h = t[k] - t[k - 1]
        n = max(1, int(math.ceil(h * wn / 0.2)))
        for _ in range(n):          # semi-implicit Euler, at most 0.2 / wn a step
            vk += h / n * (wn * wn * (ref[k - 1] - xk) - 2 * zeta * wn * vk)
            xk += h / n * vk
        x[k] = xk
    return x


def _rate(t, y) -> np.ndarray:
    """dy/dt from a local quadratic over SMOOTH (Savitzky-Golay; a plain
    difference where the log is shorter than the window)."""
    from scipy.signal import savgol_filter
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
    n = int(round(SMOOTH / dt)) | 1
    if n < 5 or len(t) < n:
        return np.gradient(y, t)
    return savgol_filter(y, n, 2, deriv=1, delta=dt)


def _reading(log, c):
    y = log.column(c.column, "the metering check")
    return (np.asarray(y, float) - c.offset) / (c.gain * c.sign)


def _drive(circuit, drive, valve_name):
    """(log column, Drive) of ``drive`` that plays the section's command, or None."""
    src = circuit.signal_source().get((valve_name, "cmd"))
    if src is None:
        return None
    for col, d in drive.items():
        if d.source == src[0]:
            return col, d
    return None


def _command(log, column, drive) -> np.ndarray:
    """The command as the model plays it: the column late by the drive's
    delay and scaled by its gain."""
    t = np.asarray(log.t, float)
    y = np.asarray(log.column(column, "the metering check"), float)
    if drive.delay:
        y = np.interp(t - drive.delay, t, y)
    return drive.gain * y


def _edge_table(valve, edge, x):
    """Declared area [m^2] of ``edge`` ("P-A"/"P-B") at spool travel x."""
    xs = np.asarray(valve["stroke"], float)
    table = np.asarray(valve["area_PA" if edge == "P-A" else "area_PB"], float)
    at = x if xs[0] < 0 else np.abs(x)
    return valve["metering_gain"] * np.interp(at, xs, table)


def read_metering(circuit, logs, min_drop: float = MIN_DROP, against=None) -> Metering:
    """Every open-centre section's meter-in edges read from ``logs`` (see the
    module docstring). Sections whose supply, work-port pressure, travel or
    command the logs do not carry are listed in ``skipped`` with the reason;
    a circuit without an open-centre section, or logs none is read from, is
    refused (HydrasimError). ``against``: the model's replays of the same
    logs (:func:`replay_logs`), read the same way into each bin's ``model``:
    measured over replayed is the machine against the model with the
    method's own bias (the spool's lag, the compression left in, the
    sampling) cancelled."""
    if against is not None:
        ref = read_metering(circuit, against, min_drop)
        base = read_metering(circuit, logs, min_drop)
        model = {(e.valve, e.edge): e for e in ref.edges}
        for e in base.edges:
            r = model.get((e.valve, e.edge))
            for b in e.bins:
                if r is None or not r.samples:
                    continue
                k = (r.x >= b.lo) & (r.x <= b.hi)
                b.model_n = int(k.sum())
                if b.model_n:
                    b.model = float(np.median(r.measured[k]))
        base.replayed = True
        return base
    comps = circuit.components
    valves = [n for n, c in comps.items() if c.type_name == "open_centre_valve"]
    if not valves:
        raise HydrasimError(Diagnostic(
            f"{circuit.name}: no open_centre_valve to read the metering of",
            suggestion="the metering check reads open-centre sections (type: open_centre_valve)"))
    by_port = _nodes(circuit)
    drive, channels, ref = channel_map(circuit)
    pcol = _pressure_columns(circuit, channels, by_port)
    tcol = _travel_columns(circuit, channels, by_port)
    rho = circuit.fluid.density
    beta = circuit.fluid.bulk_modulus
    p_floor = MIN_PORT + (0.0 if ref == "gauge" else circuit.fluid.p_atm)
    edges, skipped = [], []
    for vname in valves:
        v = comps[vname]
        supply = pcol.get(by_port[(vname, "P")].name)
        played = _drive(circuit, drive, vname)
        command = played[0] if played else None
        if supply is None:
            skipped.append((vname, f"no compared channel reads its supply node "
                            f"{by_port[(vname, 'P')].name!r}"))
            continue
        if command is None:
            skipped.append((vname, "its command is not played from a log column (channels.drive)"))
            continue
        for edge, port in (("P-A", "A"), ("P-B", "B")):
            nodes = _reach(by_port[(vname, port)], by_port, comps)
            cyls = [(c, p) for nd in nodes for c, p in nd.members
                    if comps[c].type_name == "cylinder" and p in ("A", "B")]
            if not cyls:
                skipped.append((vname, f"no cylinder on its {port} port"))
                continue
            moving = [c for c, _ in cyls if c in tcol]
            if not moving:
                skipped.append((vname, f"no compared channel gives the travel of "
                                f"{', '.join(c for c, _ in cyls)}"))
                continue
            port_node = by_port[cyls[0]]
            pport = pcol.get(port_node.name)
            if pport is None:
                skipped.append((vname, f"no compared channel reads the pressure of "
                                f"{cyls[0][0]}.{cyls[0][1]}"))
                continue
            # the port's oil: dead volumes, volumes and hoses on it, half of each chamber
            vol = 0.0
            for nd in nodes:
                for c, p in nd.members:
                    comp = comps[c]
                    if comp.type_name == "volume":
                        vol += comp["volume"]
                    elif comp.type_name == "hose":
                        vol += 0.5 * math.pi * comp["diameter"] ** 2 / 4 * comp["length"]
                    elif comp.type_name == "cylinder" and p in ("A", "B"):
                        a = comp.areas()[0 if p == "A" else 1]
                        vol += comp[f"dead_volume_{p}"] + 0.5 * a * comp["stroke"]
            rows = []
            for lg in logs:
                t = np.asarray(lg.t, float)
                x = _spool(t, _command(lg, command, played[1]), v)
                speed = _rate(t, _reading(lg, tcol[moving[0]]))
                q = np.zeros_like(t)
                for c, p in cyls:
                    a_cap, a_rod, _ = comps[c].areas()
                    q += a_cap * speed if p == "A" else -a_rod * speed
                pp = _reading(lg, supply)
                pw = _reading(lg, pport)
                drop = pp - pw
                comp_flow = vol / beta * np.abs(_rate(t, pw))
                a_min = min(comps[c].areas()[0 if p == "A" else 1] for c, p in cyls)
                keep = ((x > 0) if edge == "P-A" else (x < 0)) & (q > a_min * MIN_SPEED) & \
                    (drop > min_drop) & (pw > p_floor) & (comp_flow < MAX_COMPRESSION * np.abs(q)) & \
                    np.isfinite(q) & np.isfinite(drop)
                area = q[keep] / (v["discharge_coefficient"] * np.sqrt(2 * drop[keep] / rho))
                rows.append((np.abs(x[keep]), area, _edge_table(v, edge, x[keep])))
            xt = np.linspace(0.0, v["spool_stroke"], 101)
            em = EdgeMap(vname, edge, (xt, _edge_table(v, edge, xt if edge == "P-A" else -xt)),
                         cyls, supply.column, pport.column, command)
            em.x = np.concatenate([r[0] for r in rows])
            em.measured = np.concatenate([r[1] for r in rows])
            em.declared = np.concatenate([r[2] for r in rows])
            xs = np.abs(np.asarray(v["stroke"], float))
            stops = np.unique(np.concatenate([xs, [v["spool_stroke"]]]))
            stops = stops[stops <= v["spool_stroke"] + 1e-12]
            for lo, hi in zip(stops[:-1], stops[1:]):
                k = (em.x >= lo) & ((em.x < hi) | ((hi == stops[-1]) & (em.x <= hi)))
                if k.sum() >= MIN_BIN:
                    m = em.measured[k]
                    em.bins.append(Bin(float(lo), float(hi), int(k.sum()), float(np.median(m)),
                                       float(np.percentile(m, 25)), float(np.percentile(m, 75)),
                                       float(np.median(em.declared[k])),
                                       float(np.median(em.x[k]))))
            edges.append(em)
    if not edges:
        raise HydrasimError(Diagnostic(
            "the metering of no section can be read: " +
            "; ".join(f"{v}: {why}" for v, why in skipped),
            suggestion="the check needs, per section, its command played from a log column, a "
            "compared channel on its supply node, and its cylinder's travel and pressure"))
    return Metering(edges, skipped)


def _replay(job):
    from hydrasim.compare import compare, replay_log
    circuit, log = job
    return replay_log(compare(circuit, log))


def replay_logs(circuit, logs, workers: int | None = None) -> list:
    """The circuit's replay of each log (``hydrasim compare``'s simulation) as
    a log of its own: the compared channels simulated, every other column (the
    commands) as logged. Runs in ``workers`` processes (default every core)."""
    import copy
    import os
    from concurrent.futures import ProcessPoolExecutor
    jobs = [(copy.deepcopy(circuit), lg) for lg in logs]
    workers = min(workers or os.cpu_count() or 1, len(jobs))
    if workers <= 1:
        return [_replay(j) for j in jobs]
    with ProcessPoolExecutor(workers) as pool:
        return list(pool.map(_replay, jobs))


def plot(metering: Metering, path: str) -> str:
    """A PNG: per edge, the measured areas over the spool travel (samples,
    bin medians with quartiles) and the declared table. Returns ``path``."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    edges = metering.edges
    cols = 2
    rows = int(math.ceil(len(edges) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(10, 3.2 * rows + 0.5), squeeze=False)
    for ax, e in zip(axes.ravel(), edges):
        if e.samples:
            ax.plot(e.x * 1e3, e.measured * 1e6, ".", ms=2, color="0.6", alpha=0.4,
                    label="log samples")
        ax.plot(e.table[0] * 1e3, e.table[1] * 1e6, color="C0", lw=1.5, label="declared table")
        shown = False
        for i, b in enumerate(e.bins):
            ax.errorbar(b.x * 1e3, b.measured * 1e6, yerr=[[max(b.measured - b.q25, 0) * 1e6],
                                                          [max(b.q75 - b.measured, 0) * 1e6]],
                        fmt="o", color="C3", ms=4,
                        label="bin median (quartiles)" if i == 0 else None)
            if metering.replayed and b.model_n >= MIN_BIN:
                ax.plot(b.x * 1e3, b.model * 1e6, "s", mfc="none", color="C2", ms=6,
                        label=None if shown else "model's replay, read alike")
                shown = True
        ax.set_title(f"{e.valve} {e.edge}: {e.samples} samples, median ratio {e.ratio():.2f}",
                     fontsize=9)
        ax.set_xlabel("spool travel [mm]")
        ax.set_ylabel("meter-in area [mm^2]")
        ax.legend(fontsize=7, loc="upper left")
    for ax in axes.ravel()[len(edges):]:
        ax.axis("off")
    fig.suptitle("the valves' meter-in edges read from the logs", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path

"""The oil column measured from the logs' held cylinders: a model-free
stiffness test.

Where a valve section's command has been zero for ``settle`` seconds its
cylinder's ports are shut, and the oil in each chamber is a spring. A held
cylinder that still moves (ringing after its own stop, or shaken by the
machine around it) shows that spring chamber by chamber. In each such
**window** each chamber's logged pressure is regressed on the logged
position ``x`` and velocity ``v`` (a 9-point Savitzky-Golay derivative)::

    p = p0 + k (x - x_mean) + c v

The stiffness of a shut chamber of swept volume ``V(x)`` (the ``n``
cylinders in parallel, at the window's mean position) and port volume
``V_port`` (dead volumes, hoses, volumes up to the shut valve) is
``|k| = beta n A / (V(x) + V_port)``; its compliance ``n A / |k| = (V(x) +
V_port) / beta`` is linear in ``V(x)``. The windows of all logs (different
positions, so different ``V``) give, by one linear least squares, the
**effective bulk modulus** ``beta`` (oil, hose walls and air lumped, at the
ringing's frequency) and each actuator's **port volume**.

A pure oil spring has ``c = 0``. A pressure reading that lags the true
pressure by ``tau`` reads ``p(t - tau) ~ p - tau k v``: ``c = -tau k``, the
same ``tau`` on every chamber whatever its share of hose. A loss in the oil
itself (a viscoelastic hose wall, a restriction between hose and cylinder)
shows as the opposite sign (the pressure is higher while the chamber is
compressed than while it expands), growing with the share of the chamber's
oil that sits in the port. So the apparent lag ``-c / k`` of every chamber
is regressed on that share: the intercept is the **sensor lag**, the slope
the **oil-side loss** (negative: the oil loses energy; about zero: the
ringing is lost in the mechanics, friction).

The ring-down itself (lag-corrected pressures) gives the mechanical loss:
``x'' = -w^2 (x - x_mean) - (c_v/m) v + b`` (or ``- (F/m) tanh(v / v_eps)``
instead of the viscous term, for each width v_eps of :data:`SMOOTHING`)
fitted on the samples that move, with ``m = k_piston / w^2`` from the oil
spring at the pistons ``k_piston = -d F_h / dx`` (the hydraulic force ``F_h =
n (p_cap A_cap - p_rod A_rod)`` against position over the window): the
friction at each cylinder that would lose what the ringing loses, in each
law, and its damping ratio; :meth:`OilColumn.friction_law` picks the law
whose force agrees best across the windows (other amplitudes).

:func:`measure` returns an :class:`OilColumn`; :meth:`OilColumn.changes`
lists what it would change in the circuit (``fluid.bulk_modulus``, the
``volume`` components on each port scaled to the measured port volume, the
cylinders' friction from their ring-downs, each analysed pressure channel's
``lag``) as ``(key, value, unit)`` for
:func:`hydrasim.calibration.yaml_edit.calibrated_text`, and
:func:`apply` sets them in a circuit.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.signal import savgol_filter

from hydrasim.circuit import Circuit
from hydrasim.compare import channel_map, set_reading
from hydrasim.fielddata import Log

SG_POINTS = 9          # Savitzky-Golay window [samples] of the velocity and acceleration
#: tanh widths [m/s] of the ring-down's saturating friction law (inf: viscous)
SMOOTHING = (1e-3, 2e-3, 5e-3, 1e-2, 2e-2, 5e-2, math.inf)


@dataclass
class Actuator:
    """Cylinders in parallel on one pair of nodes, as the logs see them."""
    name: str                       # the first cylinder's name
    cylinders: list[str]
    area_cap: float                 # [m^2] per cylinder
    area_rod: float
    stroke: float                   # [m]
    dead_cap: float                 # [m^3] dead volumes of all the cylinders, cap side
    dead_rod: float
    volumes_cap: dict[str, float]   # `volume` components on the cap port: name -> [m^3]
    volumes_rod: dict[str, float]
    hoses_cap: float                # [m^3] oil in `hose` components between port and valve
    hoses_rod: float
    p_cap: str                      # log columns
    p_rod: str
    position: str
    position_offset: float          # x = column - offset [m]
    command: str | None
    joint: str | None = None        # the linkage joint whose cylinder length is `position`

    @property
    def n(self) -> int:
        return len(self.cylinders)

    def declared_port(self, side: str) -> float:
        """The circuit's oil at a shut port besides the swept volume [m^3]."""
        if side == "cap":
            return self.dead_cap + sum(self.volumes_cap.values()) + self.hoses_cap
        return self.dead_rod + sum(self.volumes_rod.values()) + self.hoses_rod


@dataclass
class Chamber:
    """One chamber in one held window."""
    log: str
    actuator: str
    side: str                # cap / rod
    t0: float
    t1: float
    pressure: float          # [Pa] mean
    volume: float            # [m^3] swept volume of the n cylinders at the mean position
    area: float              # [m^2] n A
    stiffness: float         # k = dp/dx [Pa/m]
    rate: float              # c = dp/dv [Pa s/m]
    r: float                 # correlation of the fit with the pressure
    frequency: float = 0.0   # [Hz] the window's dominant motion

    @property
    def compliance(self) -> float:
        """n A / |k| [m^3/Pa]."""
        return self.area / abs(self.stiffness)

    @property
    def lag(self) -> float:
        """Apparent lag of the reading -c/k [s]."""
        return -self.rate / self.stiffness


@dataclass
class RingDown:
    """The mechanical loss of one held window's ringing (per cylinder)."""
    log: str
    actuator: str
    t0: float
    t1: float
    frequency: float         # [Hz]
    stiffness: float         # [N/m] oil spring at the pistons, all cylinders
    mass: float              # [kg] effective mass at the pistons
    damping_ratio: float     # of the viscous fit
    # the loss as a saturating friction F tanh(v / v_eps), per v_eps of
    # SMOOTHING: (v_eps [m/s], F per cylinder [N], r of the fit); v_eps = inf is
    # the viscous law (F then in N s/m)
    profile: list = field(default_factory=list)

    @property
    def viscous(self) -> float:
        """[N s/m] per cylinder: the loss as a viscous friction alone."""
        return self.profile[-1][1]

    @property
    def coulomb(self) -> float:
        """[N] per cylinder: the loss as a Coulomb friction (1 mm/s) alone."""
        return self.profile[0][1]

    @property
    def best_width(self) -> float:
        """The v_eps [m/s] whose fit follows the decay best (inf: viscous)."""
        return max(self.profile, key=lambda p: p[2])[0]


@dataclass
class OilColumn:
    """Outcome of :func:`measure`."""
    actuators: list[Actuator]
    chambers: list[Chamber]
    ring_downs: list[RingDown]
    windows: int
    bulk_modulus: float = math.nan          # [Pa]
    bulk_modulus_ci: tuple = (math.nan, math.nan)
    port_volume: dict = field(default_factory=dict)      # actuator -> [m^3]
    port_volume_ci: dict = field(default_factory=dict)
    fit_error: float = math.nan             # RMS relative error of the compliances
    lag: float = math.nan                   # [s] sensor lag: the intercept at no port
    lag_ci: tuple = (math.nan, math.nan)    # share, or (no oil-side loss) the median
                                            # with the quartiles
    oil_loss: float = math.nan              # [s] apparent lag per unit port share
    oil_loss_ci: tuple = (math.nan, math.nan)
    oil_damping: float = math.nan           # damping ratio that loss gives the ringing
    declared_bulk_modulus: float = math.nan
    notes: list = field(default_factory=list)
    # the friction in motion (an excavator's: friction_map.FrictionMap), None if
    # not measured
    motion: object = None

    @property
    def identified(self) -> bool:
        return math.isfinite(self.bulk_modulus)

    #: an oil-side loss below this damping ratio is reported as none
    NEGLIGIBLE_DAMPING = 0.005

    #: a lag whose phase at the ringing is below this [rad] is reported as none
    NEGLIGIBLE_PHASE = 0.005

    @property
    def lag_told(self) -> bool:
        """A pressure-reading lag told from none: its interval above 0 and its
        phase at the windows' median frequency above NEGLIGIBLE_PHASE."""
        if not (math.isfinite(self.lag) and self.lag_ci[0] > 0 and self.chambers):
            return False
        f = float(np.median([c.frequency for c in self.chambers]))
        return 2 * math.pi * f * self.lag >= self.NEGLIGIBLE_PHASE

    @property
    def lossless(self) -> bool:
        """No oil-side loss told from none: its interval includes 0, or the
        damping it would give the ringing is below NEGLIGIBLE_DAMPING."""
        lo, hi = self.oil_loss_ci
        return not lo < hi or lo <= 0.0 <= hi or not self.oil_damping >= self.NEGLIGIBLE_DAMPING

    def friction_law(self, actuator: str):
        """(parameters {name: value per cylinder}, why) of the friction law
        that carries an actuator's ring-down loss, or None. The law is a
        saturating friction F tanh(v / v_eps), v_eps from SMOOTHING (inf: a
        viscous friction); over two ring-downs or more the v_eps whose F
        agrees best across them (the lowest coefficient of variation: a law
        of the wrong shape reads another F at another amplitude), from one
        the v_eps whose fit follows the decay best; F is the median."""
        rds = [rd for rd in self.ring_downs if rd.actuator == actuator and rd.profile]
        if not rds:
            return None
        F = np.array([[p[1] for p in rd.profile] for rd in rds])      # window x width
        R = np.array([[p[2] for p in rd.profile] for rd in rds])
        if len(rds) >= 2:
            with np.errstate(invalid="ignore", divide="ignore"):
                cv = np.where(np.mean(F, axis=0) > 0, np.std(F, axis=0) / np.mean(F, axis=0),
                              np.inf)
            cv = np.where(np.isfinite(cv), cv, np.inf)      # a width some window cannot fit
            j = int(np.argmin(cv))
            why = (f"the F of its {len(rds)} ring-downs agrees best at this width (spread "
                   f"{100 * cv[j]:.0f} %; Coulomb at 1 mm/s {100 * cv[0]:.0f} %, viscous "
                   f"{100 * cv[-1]:.0f} %)")
        else:
            j = int(np.argmax(R[0]))
            why = f"its one ring-down's decay follows this width best (r {R[0, j]:.4f})"
        value = float(np.median(F[:, j]))
        if not value > 0:
            return None
        width = SMOOTHING[j]
        if math.isinf(width):
            return {"viscous_friction": value}, why
        return {"coulomb_friction": value, "friction_smoothing": width}, why

    def ring_down_pins(self) -> dict:
        """Per actuator the ring-down's saturating law ``(F [N], v_eps [m/s])``
        (:meth:`friction_law`, when the oil loses nothing), the friction near
        rest that the friction map's Stribeck term starts from."""
        out = {}
        for a in self.actuators:
            law = self.friction_law(a.name) if self.lossless else None
            if law is not None and "coulomb_friction" in law[0]:
                out[a.name] = (law[0]["coulomb_friction"], law[0]["friction_smoothing"])
        return out

    def changes(self, circuit: Circuit) -> list[tuple[str, float, str]]:
        """What the measurement changes in ``circuit``, as (key, value [SI],
        unit): the fluid's bulk modulus; per actuator and side the `volume`
        components on the port, scaled so that the port's oil is the measured
        volume; each cylinder's friction from its actuator's ring-downs
        (:meth:`friction_law`; when the oil loses nothing: the ringing's whole
        loss is then mechanical);
        each analysed pressure channel's lag (when :attr:`lag_told`)."""
        if not self.identified:
            return []
        out = [("fluid.bulk_modulus", self.bulk_modulus, "Pa")]
        for a in self.actuators:
            vp = self.port_volume.get(a.name)
            if vp is None:
                continue
            for side in ("cap", "rod"):
                vols = a.volumes_cap if side == "cap" else a.volumes_rod
                rest = a.declared_port(side) - sum(vols.values())
                total = sum(vols.values())
                if not vols or vp - rest <= 0:
                    continue
                for name, v in vols.items():
                    out.append((f"{name}.volume", v * (vp - rest) / total, "m^3"))
        units = {"viscous_friction": "N*s/m", "coulomb_friction": "N",
                 "static_friction": "N", "stribeck_velocity": "m/s",
                 "friction_smoothing": "m/s"}
        moving = {} if self.motion is None else {
            name: m for name, m in self.motion.motions.items() if m.told}
        for a in self.actuators:
            if a.name in moving:           # in motion and, pinned, near rest
                params = moving[a.name].law()
            else:
                law = self.friction_law(a.name) if self.lossless else None
                params = law[0] if law is not None else {}
            for name in a.cylinders:
                for param, value in params.items():
                    out.append((f"{name}.{param}", value, units[param]))
        if self.lag_told:
            declared = {c.column: c for c in channel_map(circuit)[1]}
            for a in self.actuators:
                if a.name in self.port_volume:
                    for col in (a.p_cap, a.p_rod):
                        if col in declared:
                            out.append((f"channel:{col}.lag", self.lag, "s"))
        return out

    def text(self) -> str:
        """A report an engineer reads."""
        lines = [f"oil column from {self.windows} held windows "
                 f"({len(self.chambers)} chambers, {len(self.ring_downs)} ring-downs):"]
        if not self.identified:
            lines.append("  not identified: " + ("; ".join(self.notes) or "too few windows"))
            return "\n".join(lines)
        lo, hi = self.bulk_modulus_ci
        lines.append(f"  effective bulk modulus {self.bulk_modulus / 1e9:.3f} GPa "
                     f"[{lo / 1e9:.3f} .. {hi / 1e9:.3f}] (circuit: "
                     f"{self.declared_bulk_modulus / 1e9:.3f} GPa); compliances fitted to "
                     f"{100 * self.fit_error:.1f} % RMS")
        for a in self.actuators:
            if a.name not in self.port_volume:
                continue
            lo, hi = self.port_volume_ci[a.name]
            lines.append(f"  port volume {a.name}: {1e3 * self.port_volume[a.name]:.2f} L "
                         f"[{1e3 * lo:.2f} .. {1e3 * hi:.2f}] (circuit: cap "
                         f"{1e3 * a.declared_port('cap'):.2f} L, rod "
                         f"{1e3 * a.declared_port('rod'):.2f} L)")
        lo, hi = self.lag_ci
        lossless = self.lossless
        lines.append(f"  pressure readings lag {1e3 * self.lag:.2f} ms "
                     + ("(median of the chambers, quartiles " if lossless else "[")
                     + f"{1e3 * lo:.2f} .. {1e3 * hi:.2f}" + (")" if lossless else "]")
                     + f"; oil-side loss {1e3 * self.oil_loss:+.2f} ms per unit "
                     f"port share [{1e3 * self.oil_loss_ci[0]:+.2f} .. "
                     f"{1e3 * self.oil_loss_ci[1]:+.2f}], a damping ratio of "
                     f"{self.oil_damping:.4f} "
                     + ("(none told: the ringing is lost in the mechanics)" if lossless else
                        "(the oil loses the ringing's energy: hose walls, a restriction)"))
        for rd in self.ring_downs:
            w = rd.best_width
            best = "viscous" if math.isinf(w) else f"F tanh(v / {1e3 * w:g} mm/s)"
            lines.append(f"  ring-down {rd.log} {rd.actuator} {rd.t0:.2f}-{rd.t1:.2f} s: "
                         f"{rd.frequency:.2f} Hz, damping ratio {rd.damping_ratio:.3f}: viscous "
                         f"{rd.viscous / 1e3:.1f} kN s/m or Coulomb {rd.coulomb / 1e3:.2f} kN "
                         f"per cylinder, {best} follows it best (effective mass "
                         f"{rd.mass / 1e3:.0f} t)")
        for a in self.actuators:
            law = self.friction_law(a.name)
            if law is not None:
                got = law[0]
                what = (f"viscous {got['viscous_friction'] / 1e3:.4g} kN s/m"
                        if "viscous_friction" in got else
                        f"{got['coulomb_friction'] / 1e3:.4g} kN tanh(v / "
                        f"{1e3 * got['friction_smoothing']:g} mm/s)")
                lines.append(f"  friction of {a.name} near rest: {what} per cylinder "
                             f"({law[1]})")
        if self.motion is not None:
            lines.append(self.motion.text())
        lines += [f"  note: {n}" for n in self.notes]
        return "\n".join(lines)


def actuators(circuit: Circuit) -> tuple[list[Actuator], list[str]]:
    """The circuit's cylinders grouped by their port nodes, with the log
    columns that read them; notes for cylinders the logs cannot analyse."""
    from hydrasim.diagnose.loop import _command_column
    nodes = circuit.physical_nodes()
    node_of = {m: i for i, nd in enumerate(nodes) for m in nd.members}
    comps = circuit.components
    _, chans, _ = channel_map(circuit)
    by_trace = {c.trace: c.column for c in chans if c.sign > 0}
    groups: dict[tuple[int, int], list[str]] = {}
    for name, comp in comps.items():
        if comp.type_name == "cylinder" and (name, "A") in node_of and (name, "B") in node_of:
            groups.setdefault((node_of[(name, "A")], node_of[(name, "B")]), []).append(name)
    out, notes = [], []
    for (na, nb), names in groups.items():
        c0 = comps[names[0]]
        a_cap, a_rod, _ = c0.areas()
        p_cap = next((by_trace[f"{n}.p_cap"] for n in names if f"{n}.p_cap" in by_trace), None)
        p_rod = next((by_trace[f"{n}.p_rod"] for n in names if f"{n}.p_rod" in by_trace), None)
        pos = _position(circuit, names, by_trace, node_of, nodes)
        if p_cap is None or p_rod is None or pos is None:
            notes.append(f"{names[0]}: no compared channel reads its "
                         + ("cap and rod pressure (traces CYL.p_cap, CYL.p_rod)" if pos else
                            "position (a trace CYL.x or a linkage's JOINT_cyl_length)"))
            continue
        side = {}
        for key, node in (("cap", na), ("rod", nb)):
            vols, hoses, valves = _port(circuit, node, nodes, node_of)
            side[key] = (vols, hoses, valves)
        cmd = None
        for valve in side["cap"][2] + side["rod"][2]:
            cmd = cmd or _command_column(circuit, valve)
        out.append(Actuator(
            names[0], names, a_cap, a_rod, c0["stroke"],
            sum(comps[n]["dead_volume_A"] for n in names),
            sum(comps[n]["dead_volume_B"] for n in names),
            side["cap"][0], side["rod"][0], side["cap"][1], side["rod"][1],
            p_cap, p_rod, pos[0], pos[1], cmd, pos[2]))
        if cmd is None:
            notes.append(f"{names[0]}: no logged command drives a valve on its ports "
                         "(held windows need the command)")
    return out, notes


def _position(circuit, names, by_trace, node_of, nodes):
    """(log column, offset, linkage joint or None) whose value minus offset is
    the piston position (the joint: a linkage's cylinder length reads it)."""
    for n in names:
        if f"{n}.x" in by_trace:
            return by_trace[f"{n}.x"], 0.0, None
    from hydrasim.components.linkages import JOINTS
    for n in names:
        i = node_of.get((n, "rod"))
        if i is None:
            continue
        for comp, port in nodes[i].members:
            obj = circuit.component(comp)
            if getattr(obj, "linkage", None) is not None and port.endswith("_cyl"):
                j = JOINTS.index(port[:-4])
                trace = f"{comp}.{port}_length"
                if trace in by_trace:
                    return by_trace[trace], float(obj.linkage.G[35 + j]), JOINTS[j]
    return None


def _port(circuit, node, nodes, node_of):
    """Oil at a shut port: `volume` components on it ({name: m^3}), the oil in
    `hose` components leading away from it (followed to their far node), and
    the components (valves) met on the way."""
    vols, hoses, valves = {}, 0.0, []
    seen, todo = {node}, [node]
    while todo:
        i = todo.pop()
        for comp, port in nodes[i].members:
            obj = circuit.component(comp)
            if obj.type_name == "volume":
                vols[comp] = float(obj["volume"])
            elif obj.type_name == "hose":
                hoses += float(obj["length"]) * math.pi * float(obj["diameter"]) ** 2 / 4
                other = node_of.get((comp, "B" if port == "A" else "A"))
                if other is not None and other not in seen:
                    seen.add(other)
                    todo.append(other)
            elif obj.type_name != "cylinder":
                valves.append(comp)
    return vols, hoses, valves


def held_windows(t, cmd, x, settle: float = 0.3, min_travel: float = 1e-3,
                 min_speed: float = 5e-3, v=None) -> list[np.ndarray]:
    """Index arrays of the stretches where ``cmd`` has been zero for at least
    ``settle`` [s] and the piston still moves (travel of at least ``min_travel``
    [m], speed reaching ``min_speed`` [m/s]), at least 0.3 s long."""
    dt = float(np.median(np.diff(t)))
    k = max(1, int(round(settle / dt)))
    zero = np.abs(np.nan_to_num(cmd, nan=1.0)) < 1e-6
    # zero now and over the last k samples
    run = np.convolve(zero.astype(float), np.ones(k + 1), "full")[:len(zero)]
    ok = run >= k + 1 - 1e-9
    idx = np.flatnonzero(ok)
    out = []
    if not len(idx):
        return out
    for r in np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1):
        r = r[SG_POINTS // 2: len(r) - SG_POINTS // 2]       # the filter's own edges
        if len(r) * dt < 0.3 or not np.all(np.isfinite(x[r])):
            continue
        if np.ptp(x[r]) < min_travel:
            continue
        if v is not None and np.max(np.abs(v[r])) < min_speed:
            continue
        out.append(r)
    return out


def measure(circuit: Circuit, logs: list[Log], settle: float = 0.3, min_r: float = 0.99,
            min_travel: float = 1e-3, min_speed: float = 5e-3) -> OilColumn:
    """The oil column of every analysable actuator of ``circuit`` from the
    held windows of ``logs`` (module docstring). Chambers whose fit
    correlates below ``min_r`` (a make-up valve or relief open, the port not
    shut) or whose stiffness has the wrong sign are left out."""
    acts, notes = actuators(circuit)
    chambers, rings, windows = [], [], 0
    for log in logs:
        t = np.asarray(log.t, float)
        dt = float(np.median(np.diff(t)))
        for a in acts:
            if a.command is None:
                continue
            missing = [c for c in (a.command, a.position, a.p_cap, a.p_rod) if c not in log]
            if missing:
                notes.append(f"{a.name}: log {log.name} has no column "
                             + ", ".join(map(repr, missing)))
                continue
            x = np.asarray(log.column(a.position), float) - a.position_offset
            if not np.all(np.isfinite(x)):
                continue
            v = savgol_filter(x, SG_POINTS, 3, deriv=1, delta=dt)
            acc = savgol_filter(x, SG_POINTS, 3, deriv=2, delta=dt)
            p = {"cap": np.asarray(log.column(a.p_cap), float),
                 "rod": np.asarray(log.column(a.p_rod), float)}
            for r in held_windows(t, np.asarray(log.column(a.command), float), x, settle,
                                  min_travel, min_speed, v):
                windows += 1
                xm = float(np.mean(x[r]))
                X = np.column_stack([np.ones(len(r)), x[r] - xm, v[r]])
                # the motion's dominant frequency: x'' = -w^2 (x - xm)
                dx = x[r] - xm
                w2 = max(-float(np.dot(acc[r], dx)) / float(np.dot(dx, dx)), 0.0)
                got = {}
                for side, area, vol, sign in (("cap", a.area_cap, a.area_cap * xm, -1.0),
                                              ("rod", a.area_rod,
                                               a.area_rod * (a.stroke - xm), 1.0)):
                    y = p[side][r]
                    if not np.all(np.isfinite(y)):
                        continue
                    co = np.linalg.lstsq(X, y, rcond=None)[0]
                    rr = float(np.corrcoef(X @ co, y)[0, 1]) if np.ptp(y) > 0 else 0.0
                    if rr < min_r or np.sign(co[1]) != sign:
                        continue
                    # a first-order lag tau reads a sinusoid k x as k x (1 - j w tau) /
                    # (1 + w^2 tau^2): -c/k is tau exactly, k is read 1 + (w tau)^2 low
                    tau = -float(co[2]) / float(co[1])
                    k = float(co[1]) * (1.0 + w2 * tau ** 2)
                    ch = Chamber(log.name, a.name, side, float(t[r[0]]), float(t[r[-1]]),
                                 float(np.mean(y)), a.n * vol, a.n * area, k,
                                 -tau * k, rr, math.sqrt(w2) / (2 * math.pi))
                    chambers.append(ch)
                    got[side] = ch
                if len(got) == 2:
                    rd = _ring_down(log.name, a, r, t, x, v, acc, p, got, dt)
                    if rd is not None:
                        rings.append(rd)
    oc = OilColumn(acts, chambers, rings, windows,
                   declared_bulk_modulus=float(circuit.fluid.bulk_modulus), notes=notes)
    _fit(oc)
    if oc.identified:
        from hydrasim.diagnose import friction_map as FM
        oc.motion = FM.measure(circuit, logs, acts, oc.lag if oc.lag_told else 0.0,
                               oc.ring_down_pins())
    return oc


def _ring_down(log, a, r, t, x, v, acc, p, got, dt, v_eps: float = 1e-3):
    """The mechanical loss of one window's ring-down (module docstring): the
    motion fitted with one loss law at a time, a saturating friction F
    tanh(v / v_eps) for each width of SMOOTHING, the last (inf) the viscous
    law (for a ringing sinusoid the laws' regressors are nearly collinear:
    fitted together their split is ill-posed, their sum right)."""
    tau = [got[s].lag for s in ("cap", "rod")]
    tau = float(np.median(tau)) if all(ti > 0 for ti in tau) else 0.0
    dp = {s: savgol_filter(p[s], SG_POINTS, 3, deriv=1, delta=dt) for s in p}
    f_h = a.n * ((p["cap"] + tau * dp["cap"]) * a.area_cap
                 - (p["rod"] + tau * dp["rod"]) * a.area_rod)
    k = -float(np.polyfit(x[r], f_h[r], 1)[0])
    mv = r[np.abs(v[r]) > 2 * v_eps]
    if len(mv) < 20 or not k > 0:
        return None
    profile, w2, c_m = [], math.nan, math.nan
    for width in SMOOTHING:
        loss = -v[mv] if math.isinf(width) else -np.tanh(v[mv] / width)
        X = np.column_stack([-(x[mv] - np.mean(x[r])), loss, np.ones(len(mv))])
        co = np.linalg.lstsq(X, acc[mv], rcond=None)[0]
        rr = float(np.corrcoef(X @ co, acc[mv])[0, 1])
        profile.append((width, float(co[1]) * (k / float(co[0])) / a.n if co[0] > 0 else math.nan,
                        rr))
        if math.isinf(width):             # the viscous fit: the frequency and damping
            w2, c_m = float(co[0]), float(co[1])
    if not w2 > 0 or max(p_[2] for p_ in profile) < 0.99 or \
            math.sqrt(w2) / (2 * math.pi) > 0.1 / dt:
        return None
    return RingDown(log, a.name, float(t[r[0]]), float(t[r[-1]]), math.sqrt(w2) / (2 * math.pi),
                    k, k / w2, c_m / (2 * math.sqrt(w2)), profile)


def _fit(oc: OilColumn) -> None:
    """beta and the port volumes from the compliances; the lag and the
    oil-side loss from the apparent lags (module docstring)."""
    chs = oc.chambers
    names = [a.name for a in oc.actuators if any(c.actuator == a.name for c in chs)]
    if len(chs) < 3 or len({round(c.volume, 6) for c in chs}) < 2:
        oc.notes.append(f"{len(chs)} chambers in held windows: at least 3, at two "
                        "positions, are needed")
        return
    y = np.array([c.compliance for c in chs])
    X = np.column_stack([[c.volume for c in chs]]
                        + [[float(c.actuator == n) for c in chs] for n in names])
    w = 1.0 / y                                     # relative errors
    u, cov, rel = _wls(X, y, w)
    if u is None or not u[0] > 0:
        oc.notes.append("the compliances do not grow with the chamber volume: no bulk "
                        "modulus to read")
        return
    oc.fit_error = rel
    oc.bulk_modulus = 1.0 / u[0]
    s0 = math.sqrt(cov[0, 0])
    oc.bulk_modulus_ci = (1.0 / (u[0] + 1.96 * s0), 1.0 / max(u[0] - 1.96 * s0, 1e-30))
    for i, n in enumerate(names, start=1):
        vp = u[i] / u[0]
        # delta method: d(vp) = du_i / u0 - u_i du0 / u0^2
        g = np.zeros(len(u))
        g[0], g[i] = -u[i] / u[0] ** 2, 1.0 / u[0]
        s = math.sqrt(max(float(g @ cov @ g), 0.0))
        oc.port_volume[n] = vp
        oc.port_volume_ci[n] = (vp - 1.96 * s, vp + 1.96 * s)
    share = np.array([oc.port_volume[c.actuator] / (c.volume + oc.port_volume[c.actuator])
                      for c in chs])
    lags = np.array([c.lag for c in chs])
    L = np.column_stack([np.ones(len(chs)), share])
    lu, lcov, _ = _wls(L, lags, np.ones(len(chs)), relative=False)
    if lu is not None:
        s = np.sqrt(np.maximum(np.diag(lcov), 0.0))
        oc.lag, oc.oil_loss = float(lu[0]), float(lu[1])
        oc.lag_ci = (oc.lag - 1.96 * s[0], oc.lag + 1.96 * s[0])
        oc.oil_loss_ci = (oc.oil_loss - 1.96 * s[1], oc.oil_loss + 1.96 * s[1])
        # a pressure leading the spring's by -slope*share is a loss angle w*(-slope)*share:
        # damping ratio about half of it (the loss only: a 'gain' is none)
        w = 2 * math.pi * float(np.median([c.frequency for c in chs]))
        oc.oil_damping = 0.5 * w * max(-oc.oil_loss, 0.0) * float(np.median(share))
    if lu is None or oc.lossless:
        # no loss told from none: every chamber reads the same lag; their median
        # (a chamber whose port shut late or whose make-up valve cracked reads
        # another) with the quartiles
        oc.lag = float(np.median(lags))
        oc.lag_ci = (float(np.percentile(lags, 25)), float(np.percentile(lags, 75)))


def _wls(X, y, w, relative: bool = True):
    """Weighted least squares: (coefficients, covariance, RMS relative error)."""
    A = X * w[:, None]
    b = y * w
    if np.linalg.matrix_rank(A) < X.shape[1] or len(y) <= X.shape[1]:
        return None, None, math.nan
    u, *_ = np.linalg.lstsq(A, b, rcond=None)
    res = b - A @ u
    s2 = float(res @ res) / (len(y) - X.shape[1])
    cov = s2 * np.linalg.inv(A.T @ A)
    rel = math.sqrt(float(np.mean(((X @ u - y) / y) ** 2))) if relative else math.nan
    return u, cov, rel


def apply(circuit: Circuit, oc: OilColumn) -> list[str]:
    """Set :meth:`OilColumn.changes` in ``circuit`` (in memory); returns them
    as "key: old -> new"."""
    done = []
    for key, value, _ in oc.changes(circuit):
        owner, _, name = key.rpartition(".")
        if owner == "fluid":
            old = getattr(circuit.fluid, name)
            setattr(circuit.fluid, name, value)
        elif owner.startswith("channel:"):
            old = set_reading(circuit, owner[8:], name, value)
        else:
            c = circuit.component(owner)
            old = c.values[name]
            c.values[name] = value
        done.append(f"{key}: {old:.6g} -> {value:.6g}")
    return done

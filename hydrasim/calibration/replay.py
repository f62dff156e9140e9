"""A circuit replaying one field log, prepared once and re-run with new
parameter values: the inner loop of calibration.

The circuit is copied, driven by the log (``channels.drive``), given the
log's initial values (``channels.initial``) and assembled once. A new
parameter value is written into the assembled model in place (the
component's packed parameters, or the fluid vector), so a run costs one IDA
solve; parameters that set initial states trigger a re-assembly.
"""
from __future__ import annotations

import copy
import math
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from hydrasim.assembly import assemble
from hydrasim.circuit import Circuit
from hydrasim.compare import (Channel, apply_drive, apply_initial, apply_soil, apply_terrain,
                              channel_map, first_order_lag)
from hydrasim.components.sources import Table
from hydrasim.errors import Diagnostic, HydrasimError, Location, suggest
from hydrasim.fielddata import Log
from hydrasim.units import UnitError


#: parameters of the replay itself rather than of a component
DRIVE_PARAMS = {"delay": "s", "gain": "1"}                # drive:COLUMN.delay|gain
CHANNEL_PARAMS = {"lag": "s", "offset": "any", "gain": "1"}   # channel:COLUMN.lag|offset|gain
#: runs a Replay remembers (see :meth:`Replay.run`)
MEMO = 8
MEMO_RTOL = 1e-8


@dataclass(frozen=True)
class ParamRef:
    """``component.parameter``, ``fluid.setting``, ``drive:COLUMN.delay|gain``
    (transport delay [s] and scale [1] of a driven command or load) or
    ``channel:COLUMN.lag|offset|gain`` (first-order sensor lag [s], offset
    [channel unit], gain of a compared channel)."""
    owner: str
    name: str

    @property
    def key(self) -> str:
        return f"{self.owner}.{self.name}"

    @staticmethod
    def parse(text: str, circuit: Circuit) -> "ParamRef":
        owner, _, name = str(text).strip().rpartition(".")
        if not owner:
            raise HydrasimError(f"parameter {text!r}: write component.parameter, e.g. "
                                "cyl.coulomb_friction (or fluid.bulk_modulus)")
        if owner.startswith(("drive:", "channel:")):
            kind, _, col = owner.partition(":")
            table = DRIVE_PARAMS if kind == "drive" else CHANNEL_PARAMS
            if name not in table:
                raise HydrasimError(f"parameter {text!r}: a {kind} has {', '.join(table)}"
                                    + _hint(name, table))
            ch = circuit.channels.get("drive" if kind == "drive" else "compare") or {}
            if col not in ch:
                raise HydrasimError(f"parameter {text!r}: {col!r} is not in channels."
                                    f"{'drive' if kind == 'drive' else 'compare'}"
                                    + _hint(col, list(ch)))
            return ParamRef(owner, name)
        if owner == "fluid":
            if name not in circuit.fluid.UNITS:
                raise HydrasimError(f"parameter {text!r}: the fluid has no setting {name!r}"
                                    + _hint(name, circuit.fluid.UNITS))
            return ParamRef(owner, name)
        if owner not in circuit.graph:
            raise HydrasimError(f"parameter {text!r}: no component {owner!r}"
                                + _hint(owner, list(circuit.graph.nodes)))
        comp = circuit.component(owner)
        names = [p.name for p in comp.params]
        if name not in names:
            raise HydrasimError(f"parameter {text!r}: {owner} ({comp.type_name}) has no "
                                f"parameter {name!r}" + _hint(name, names))
        if comp.param(name).kind != "float":
            raise HydrasimError(f"parameter {text!r} is not a number that can be fitted")
        fault = comp.fit_fault(name)
        if fault:
            raise HydrasimError(f"parameter {text!r}: {fault}")
        return ParamRef(owner, name)

    @property
    def virtual(self) -> bool:
        return self.owner.startswith(("drive:", "channel:"))

    @property
    def on_reading(self) -> bool:
        """A sensor's lag, offset or gain (``channel:``): it acts on the
        simulated reading, not on the circuit."""
        return self.owner.startswith("channel:")

    def unit(self, circuit: Circuit) -> str:
        if self.owner.startswith("drive:"):
            return DRIVE_PARAMS[self.name]
        if self.on_reading:
            return CHANNEL_PARAMS[self.name]
        if self.owner == "fluid":
            return circuit.fluid.UNITS[self.name]
        return circuit.component(self.owner).param(self.name).unit

    def get(self, circuit: Circuit) -> float:
        if self.virtual:           # as the circuit's channels declare it
            drive, chans, _ = channel_map(circuit)
            col = self.owner.partition(":")[2]
            if self.owner.startswith("drive:"):
                return float(getattr(drive[col], self.name))
            lag = {c.column: c.lag for c in chans}.get(col, 0.0)
            return {"lag": lag, "offset": 0.0, "gain": 1.0}[self.name]
        if self.owner == "fluid":
            return float(getattr(circuit.fluid, self.name))
        return float(circuit.component(self.owner)[self.name])

    def set(self, circuit: Circuit, value: float) -> None:
        if self.owner == "fluid":
            setattr(circuit.fluid, self.name, float(value))
        else:
            circuit.component(self.owner).values[self.name] = float(value)


def _hint(word, choices) -> str:
    s = suggest(word, choices)
    return f"; {s}" if s else ""


#: parameters that set initial states: changing one needs a new assembly
_INITIAL = ("x_init", "v_init", "p_init", "p_A_init", "p_B_init", "volume_init")


class Replay:
    """``circuit`` driven by ``log``; :meth:`run` simulates with given values
    of ``params`` and returns the compared channels on the log's time base.

    A run never changes what the replay was built from: the first value set
    on a component (or the fluid, or a driven source) replaces it in the
    replay's circuit by a copy that takes the value, and the assembled
    model's parameter arrays are kept as built. :meth:`retarget` puts all of
    it back and takes another set of parameters: the replay is then the one
    a new build would give, bit for bit, for the cost of re-packing what the
    last run changed (a build copies the circuit and assembles it, about
    30 ms on the 20 t excavator against 60-180 ms a run: a diagnosis's
    probes each name other parameters, and a pool worker keeps one replay
    per log for all of them)."""

    def __init__(self, circuit: Circuit, log: Log, params: list[ParamRef],
                 channels: list[str] | None = None, solver: str | None = None,
                 rtol: float | None = None):
        self.circuit = copy.deepcopy(circuit)
        self.log = log
        self.params = list(params)
        self.solver = solver
        self.rtol = rtol
        drive, chans, self.ref = channel_map(self.circuit)
        apply_drive(self.circuit, log, drive)
        apply_initial(self.circuit, log, self.ref)
        apply_terrain(self.circuit, log)
        apply_soil(self.circuit, log)
        if channels:
            known = {c.column: c for c in chans}
            bad = [c for c in channels if c not in known]
            if bad:
                raise HydrasimError([Diagnostic(
                    f"channel {b!r} is not in the circuit's channels.compare"
                    + _hint(b, known), Location(circuit.source)) for b in bad])
            chans = [known[c] for c in channels]
        missing = [c.column for c in chans if c.column not in log]
        if missing:
            raise HydrasimError([Diagnostic(
                f"log {log.path} has no column {m!r} (channels.compare); columns present: "
                f"{', '.join(log.columns)}", Location(log.path, 1)) for m in missing])
        self.channels: list[Channel] = chans
        self.requested = list(channels) if channels else None     # as asked (a pool's job)
        self.t = log.t - log.t[0]
        self.measured = {c.column: log.column(c.column) for c in chans}
        # where each channel was measured, and its range there (the residual's scale)
        self.measured_where = {k: np.isfinite(m) for k, m in self.measured.items()}
        self.measured_range = {k: float(np.ptp(m[self.measured_where[k]])) or 1.0
                               for k, m in self.measured.items()}
        self.nominal = np.array([p.get(self.circuit) for p in self.params])
        self.drive = drive
        self.delay = {col: d.delay for col, d in drive.items()}
        self.drive_gain = {col: d.gain for col, d in drive.items()}
        # the sensor's offset and gain act on top of the channel's declared ones
        self.sensor = declared_sensors(chans)
        self.model = assemble(self.circuit)
        self.runs = 0
        self._memo = OrderedDict()  # (rtol, values) -> (channels, result) of the last runs
        # as built: the model and its fluid and parameter vectors, the drive's and
        # the sensors' settings; the components a run replaced (their originals)
        self._built = (self.model, self.model.arrays[0].copy(), self.model.arrays[8].copy(),
                       dict(self.delay), dict(self.drive_gain),
                       {k: dict(v) for k, v in self.sensor.items()})
        self._originals: dict = {}        # component name (or "fluid") -> as built
        self._raw = None                  # (key, channels, result) of the last simulation

    def _own(self, owner: str):
        """The replay's own copy of component ``owner`` (or of the fluid),
        made the first time a run sets one of its values; the one it replaced
        is kept for :meth:`retarget`."""
        if owner == "fluid":
            if "fluid" not in self._originals:
                self._originals["fluid"] = self.circuit.fluid
                self.circuit.fluid = copy.copy(self.circuit.fluid)
            return self.circuit.fluid
        node = self.circuit.graph.nodes[owner]
        if owner not in self._originals:
            comp = node["component"]
            self._originals[owner] = comp
            node["component"] = comp = copy.copy(comp)
            comp.values = dict(comp.values)
        return node["component"]

    def retarget(self, params: list[ParamRef]) -> None:
        """Back to the replay as built, now for ``params`` (their nominal
        values read from the circuit as built): what a new ``Replay`` of the
        same circuit, log and channels would be."""
        model, fl, P, delay, gain, sensor = self._built
        for owner, comp in self._originals.items():
            if owner == "fluid":
                self.circuit.fluid = comp
            else:
                self.circuit.graph.nodes[owner]["component"] = comp
        self._originals.clear()
        self.model = model
        model.arrays[0][:] = fl
        model.arrays[8][:] = P
        self.delay, self.drive_gain = dict(delay), dict(gain)
        self.sensor = {k: dict(v) for k, v in sensor.items()}
        self.params = list(params)
        self.nominal = np.array([p.get(self.circuit) for p in self.params])
        self._memo.clear()
        self._raw = None

    # ---- parameters into the assembled model -----------------------------------------
    def _apply(self, values) -> None:
        model = self.model
        reassemble = False
        touched = set()
        delayed = set()
        for p, v in zip(self.params, values):
            if p.owner.startswith("drive:"):
                col = p.owner[6:]
                table = self.delay if p.name == "delay" else self.drive_gain
                if v != table[col]:
                    table[col] = float(v)
                    delayed.add(col)
                continue
            if p.on_reading:
                self.sensor[p.owner[8:]][p.name] = float(v)
                continue
            self._own(p.owner)
            p.set(self.circuit, v)
            touched.add(p.owner)
            reassemble |= p.name in _INITIAL
        for col in delayed:        # the driven source plays the log column late and scaled
            comp = self.drive[col].source
            y = self.log.column(col)
            ok = ~np.isnan(y)
            self._own(comp)
            self.circuit.graph.nodes[comp]["component"] = Table.from_arrays(
                comp, self.t[ok] + self.delay[col], self.drive_gain[col] * y[ok])
            touched.add(comp)
        for owner in touched - {"fluid"}:
            c = self.circuit.component(owner)
            n_states = len(c.states)
            faults = c.validate()
            # a value that switches a component's own states on or off (a
            # viscoelastic hose wall, a stick-slip law) changes the DAE's size
            reassemble |= len(c.states) != n_states
            if faults:
                raise HydrasimError(f"{owner}: {faults[0][1]} (with "
                                    + ", ".join(f"{p.key} = {v:.6g}" for p, v in
                                                zip(self.params, values)) + ")")
        if reassemble:
            self.model = assemble(self.circuit)
            return
        fl, P, poff = model.arrays[0], model.arrays[8], model.arrays[6]
        if "fluid" in touched:
            faults = self.circuit.fluid.faults()
            if faults:
                raise HydrasimError(f"fluid.{faults[0][0]}: {faults[0][1]}")
            fl[:] = self.circuit.fluid.pack()
            owners = set(model.kernel_owner)
        else:
            owners = touched
        for r, owner in enumerate(model.kernel_owner):
            if owner in owners:
                packed = [float(x) for x in self.circuit.component(owner).pack(self.circuit.fluid)]
                P[poff[r]:poff[r + 1]] = packed

    def recall(self, values) -> dict[str, np.ndarray] | None:
        """The simulated channels of a run at ``values`` (and this tolerance)
        among the last :data:`MEMO`, or None. Equal to within 1e-8 of each
        value, not equal: scipy's bounded least squares moves a point on a
        bound inside by 1e-10 of the scaled coordinate (1.2e-9 of the value
        there), which changes the simulation far below its solver error."""
        key = (self.rtol, *(float(v) for v in values))
        for old in reversed(self._memo):
            if old[0] == key[0] and len(old) == len(key) and \
                    all(abs(a - b) <= MEMO_RTOL * max(abs(a), abs(b))
                        for a, b in zip(old[1:], key[1:])):
                self._memo.move_to_end(old)
                channels, self.last_result = self._memo[old]
                return {k: v.copy() for k, v in channels.items()}
        return None

    def remember(self, values, channels: dict[str, np.ndarray], result=None) -> None:
        """Keep a run at ``values`` for :meth:`recall` (``result``: its
        :class:`Result`, None when it ran in another process)."""
        self._memo[(self.rtol, *(float(v) for v in values))] = (
            {k: v.copy() for k, v in channels.items()}, result)
        while len(self._memo) > MEMO:
            self._memo.popitem(last=False)

    def run(self, values=None, memo: bool = True) -> dict[str, np.ndarray]:
        """Simulated channels {log column: array on the log's time base}, read
        through the sensors (:meth:`simulate`, then :meth:`read`).
        Values asked again within the last :data:`MEMO` runs are not
        simulated again (:meth:`recall`): a fit asks for the same point
        several times (the residual, then the Jacobian's base point after a
        step the bounds cut to nothing, then the metrics at the optimum;
        measured on an excavator friction fit: 5 of its 12 fine-stage runs).
        ``memo=False``: simulate these values, remember nothing (a pool
        worker's replay serves many fits: a value within 1e-8 of another
        fit's would get that run, and the result would hang on which jobs the
        worker happened to run before)."""
        if values is not None and memo:
            hit = self.recall(values)
            if hit is not None:
                return hit
        out = self.read(self.simulate(values, keep=memo))
        if values is not None and memo:
            self.remember(values, out, self.last_result)
        return out

    def simulate(self, values=None, keep: bool = True) -> dict[str, np.ndarray]:
        """The compared channels of a run at ``values`` as the circuit gives
        them (each channel's declared sign, gain, offset and gauge reference),
        before the sensors' lag, offset and gain (:meth:`read`). With
        ``keep``, a run whose values differ from the last one's only in
        sensor parameters (``channel:COLUMN.lag|offset|gain``) is not
        simulated again: how a reading lags or is scaled does not change the
        circuit's solution."""
        import hydrasim
        key = None
        if values is not None:
            self._apply(values)
            key = (self.rtol, tuple(float(v) for p, v in zip(self.params, values)
                                    if not p.on_reading))
        if key is not None and self._raw is not None and self._raw[0] == key:
            self.last_result = self._raw[2]
            return self._raw[1]
        self.runs += 1
        result = hydrasim.simulate(self.model, t_end=float(self.t[-1]), output_step=self.log.dt,
                                   solver=self.solver, rtol=self.rtol)
        self.last_result = result
        raw = {}
        for c in self.channels:
            trace = result[c.trace]
            y = c.sign * c.gain * np.interp(self.t, result.t, trace) + c.offset
            if self.ref == "gauge" and result.unit(c.trace) == "Pa":
                y = y - self.circuit.fluid.p_atm
            raw[c.column] = y
        self._raw = (key, raw, result) if keep and key is not None else None
        return raw

    def read(self, raw: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """The channels of :meth:`simulate` read through this replay's sensors."""
        return read_sensors(self.t, raw, self.sensor)


def declared_sensors(channels: list[Channel]) -> dict[str, dict]:
    """Each compared channel's sensor as the circuit declares it: its lag
    [s], no offset, unit gain (a fitted offset and gain act on top of the
    channel's declared ones)."""
    return {c.column: {"lag": c.lag, "offset": 0.0, "gain": 1.0} for c in channels}


def read_sensors(t, raw: dict[str, np.ndarray], sensor: dict[str, dict]) -> dict[str, np.ndarray]:
    """Simulated channels ``raw`` (on times ``t`` [s]) as their sensors read
    them: per column a first-order lag [s], then gain and offset
    (``sensor[column]``: {"lag", "offset", "gain"})."""
    out = {}
    for col, y in raw.items():
        sn = sensor[col]
        if sn["lag"] > 0:
            y = first_order_lag(t, y, sn["lag"])
        out[col] = sn["gain"] * y + sn["offset"]
    return out


def file_values(circuit: Circuit, refs_values) -> list[tuple[str, float, str]]:
    """(key, value [SI], unit) to write into the circuit file for fitted
    ``(ParamRef, value)`` pairs: component and fluid parameters as they are, a
    drive's delay and gain, a compared channel's lag; a fitted sensor gain g
    and offset o act on the channel's declared reading, g (g0 y + o0) + o, so
    the file gets gain g g0 and offset g o0 + o."""
    _, chans, _ = channel_map(circuit)
    declared = {c.column: c for c in chans}
    out, sensor = [], {}
    for ref, v in refs_values:
        if ref.on_reading and ref.name in ("gain", "offset"):
            sensor.setdefault(ref.owner[8:], {})[ref.name] = float(v)
        else:
            out.append((ref.key, float(v), ref.unit(circuit)))
    for col, sv in sensor.items():
        c = declared[col]
        g, o = sv.get("gain", 1.0), sv.get("offset", 0.0)
        if "gain" in sv:
            out.append((f"channel:{col}.gain", g * c.gain, "1"))
        if "offset" in sv or c.offset:
            out.append((f"channel:{col}.offset", g * c.offset + o, "any"))
    return out


def parse_bounds(text: str, unit: str) -> tuple[float, float]:
    """'0..2000 N' or '0 N..2 kN' -> (lo, hi) in SI."""
    from hydrasim.units import to_si
    if ".." not in text:
        raise HydrasimError(f"bounds {text!r}: write LOW..HIGH, e.g. '0..2000 N'")
    lo, hi = (s.strip() for s in text.split("..", 1))
    tail = hi.split(maxsplit=1)[1] if len(hi.split(maxsplit=1)) == 2 else ""
    if tail and len(lo.split()) == 1:
        lo = f"{lo} {tail}"                       # '0..2000 N': the unit applies to both
    try:
        a, b = to_si(lo, unit), to_si(hi, unit)
    except UnitError as exc:
        raise HydrasimError(f"bounds {text!r}: {exc}") from None
    if not (math.isfinite(a) and math.isfinite(b) and a < b):
        raise HydrasimError(f"bounds {text!r}: need finite LOW < HIGH")
    return a, b

"""The effect library: physical effects a baseline model commonly lacks.

Each effect names the parameters that switch it on in a circuit, where it can
act (every cylinder, every pump, the fluid, every driven command, every
compared channel, ...), its value when off, a probe value (a small but
clearly present amount, used to measure how the effect would change the
traces) and the bounds of its fit. Most are options of the component
library already (Hopsan, Simscape Fluids and AMESim offer the same ones):

| effect | acts on | parameters |
|---|---|---|
| coulomb_friction | each cylinder | ``coulomb_friction`` [N] (Stribeck peak = Coulomb) |
| pressure_friction | each cylinder | ``friction_pressure`` f_p [N/Pa] (Coulomb friction + f_p (p_A + p_B), Simscape's cylinder friction) |
| viscous_friction | each cylinder | ``viscous_friction`` [N s/m] |
| internal_leakage | each cylinder | ``leakage`` [m^3/(s Pa)] across the piston |
| end_cushion | each cylinder | ``cushion_length`` [m] (its throttle ``cushion_area`` as declared: 20 mm^2 by default) |
| cushion_throttle | each cylinder with declared cushions | ``cushion_area`` C_d a [m^2] (refit of the declared throttle, the length kept) |
| pump_leakage | each fixed pump | ``leakage`` [m^3/(s Pa)] (volumetric efficiency) |
| entrained_air | the fluid | ``air_fraction`` [1] (pressure-dependent bulk modulus) |
| bulk_modulus | the fluid | ``bulk_modulus`` [Pa] (oil and hose stiffness lumped) |
| hose_compliance | all hoses (one value) | ``wall_bulk_modulus`` [Pa] |
| line_pressure_loss | all hoses (one value) | ``loss_coefficient`` zeta [1] (turbulent) |
| hose_viscoelasticity | every hose and the volumes of the cylinder and pump lines (one value) | ``viscoelastic_bulk_modulus`` [Pa] (at their declared time constant) |
| valve_dead_band | each servo valve | the four ``overlap_*`` [m] (one value) |
| valve_null_bias | each servo valve | ``null_bias`` [1] (spool offset at zero command, share of the stroke; either sign) |
| valve_metering | each open-centre valve | ``metering_gain`` [1] (scale on the metering areas) |
| valve_bypass | each open-centre valve | ``bypass_gain`` [1] (scale on the bypass area) |
| valve_leakage | each open-centre valve | ``leakage`` [m^3/(s Pa)] (spool clearance, A/B to T) |
| spool_lag | each servo valve / open-centre valve | ``natural_frequency`` [Hz] / ``time_constant`` [s] |
| relief_setting | each relief valve | ``cracking_pressure`` [Pa] (cracking offset) |
| relief_override | each relief valve | ``flow_gradient`` [m^3/(s Pa)] (pressure rise with flow) |
| relief_hysteresis | each relief valve with a poppet lag (``time_constant`` > 0) | ``hysteresis`` [Pa] (opens p_h/2 above its setting, reseats p_h/2 below; Hopsan's and AMESim's option) |
| back_pressure | the tank | ``pressure`` [Pa abs] (return-line back pressure; one declared above atmosphere is refitted either way, down to atmosphere) |
| soil_friction | each soil model | ``phi`` [rad] (internal friction angle, refit) |
| soil_tool_friction | each soil model | ``delta`` [rad] (refit) |
| soil_cohesion | each soil model | ``cohesion`` [Pa] |
| soil_density | each soil model | ``density`` [kg/m^3] (refit: wedge and payload weight) |
| soil_critical_depth | each soil model | ``critical_depth`` [m] (the wedge's depth saturates) |
| soil_surcharge | each soil model | ``surcharge`` [1] (share of the swept soil on the wedge, refit) |
| soil_rake_offset | each soil model | ``rake_offset`` [rad] (added to the tooth's inclination, refit) |
| soil_fill_relief | each soil model | ``fill_relief`` [1] (the cutting force's share lost with a full bucket, refit) |
| soil_turning | each soil model | ``rotation_damping`` [N m s/rad] (the soil's moment against the bucket's rotation) |
| command_delay | each driven command | ``drive:COLUMN.delay`` [s] (transport delay) |
| command_gain | each driven command or load | ``drive:COLUMN.gain`` [1] (its scale) |
| sensor_lag | each compared channel | ``channel:COLUMN.lag`` [s] (first-order) |
| sensor_offset | each compared channel | ``channel:COLUMN.offset`` (a sensor's output that a controller also reads: that sensor's ``offset``, inside the loop) |
| sensor_gain | each compared channel | ``channel:COLUMN.gain`` [1] (a sensor's output that a controller also reads: that sensor's ``gain``) |
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

from hydrasim.calibration.fit import FitParam
from hydrasim.calibration.replay import ParamRef
from hydrasim.circuit import Circuit
from hydrasim.compare import channel_map
from hydrasim.components.sensors import Sensor
from hydrasim.soil.estimate import OFFSET_LIMITS

ATMOSPHERE = 101325.0    # [Pa abs]: the lowest back pressure a refit may reach


@dataclass
class Candidate:
    """One effect at one place: the parameters to add and fit."""
    effect: str
    target: str
    params: list[FitParam]
    off: list[float]            # the value of each parameter with the effect absent
    probe: list[float]          # a clearly present amount, for the sensitivity probe
    physics: str

    @property
    def name(self) -> str:
        return f"{self.effect}({self.target})"


def _fp(circuit, keys, lo, hi, start):
    refs = [ParamRef.parse(k, circuit) for k in keys]
    return FitParam(refs[0], lo, hi, start, refs[0].unit(circuit), tuple(refs[1:]))


def _cylinder_groups(circuit: Circuit) -> list[list[str]]:
    """Cylinders working in parallel (the same nodes at A, B and the rod, like
    an excavator's two boom cylinders) form one group: an effect acts on
    all of them with one value."""
    node_of = {}
    for k, nd in enumerate(circuit.physical_nodes()):
        for m in nd.members:
            node_of[m] = k
    groups: dict = {}
    for name, c in circuit.components.items():
        if c.type_name == "cylinder":
            key = (node_of.get((name, "A")), node_of.get((name, "B")),
                   node_of.get((name, "rod")), round(c.areas()[0], 9))
            groups.setdefault(key, []).append(name)
    return list(groups.values())


#: [Pa] the viscoelastic wall modulus that stands for "none" (1.5e-3 of the
#: oil's compliance at 1.5 GPa)
VISCOELASTIC_OFF = 1e12


def _line_volumes(circuit: Circuit) -> list[str]:
    """Every hose, and the volumes on a cylinder's work port or a pump's
    outlet (the hoses of a mobile machine's lines, lumped)."""
    out = [n for n, c in circuit.components.items() if c.type_name == "hose"]
    for nd in circuit.physical_nodes():
        kinds = {(circuit.components[c].type_name, p) for c, p in nd.members}
        if any(t == "cylinder" and p in ("A", "B") or t == "fixed_pump" and p == "outlet"
               for t, p in kinds):
            out += [c for c, p in nd.members if circuit.components[c].type_name == "volume"]
    return sorted(set(out))


def _offered(circuit, effect, target, keys, declared, scale, lo, hi, physics) -> Candidate:
    """An effect at a place: absent (declared 0) it is offered with "off" = 0 and
    a probe of ``scale``; declared, it is offered as a refit of the declared
    value (its "off" is that value, the probe twice it): a guessed friction or
    leakage is as often the model's error as a missing one."""
    if declared > 0:
        lo, hi = min(lo, 0.5 * declared), max(hi, 10 * declared)
        return Candidate(effect, target, [_fp(circuit, keys, lo, hi, declared)], [declared],
                         [2 * declared], physics + " (the declared value refitted)")
    return Candidate(effect, target, [_fp(circuit, keys, lo, hi, scale)], [0.0], [scale],
                     physics)


def _cyl_force(c) -> float:
    """A cylinder's force scale [N]: 10 MPa on its cap area."""
    return 1e7 * c.areas()[0]


def _soil(circuit, name, c) -> list[Candidate]:
    """The soil model's own parameters: a digging machine's pressures are set
    by the soil load as much as by its hydraulics, and the soil's values are
    the least certain of a circuit (fitted on a few digs, or from a table)."""
    out = []
    for effect, p, lo, hi, probe, physics in (
            ("soil_friction", "phi", math.radians(5), math.radians(55), 1.15,
             "soil internal friction angle: the failure wedge's strength, growing "
             "with depth squared"),
            ("soil_tool_friction", "delta", math.radians(2), math.radians(40), 1.15,
             "soil-tool friction angle: the cutting force's magnitude and its "
             "direction (how much it pulls the bucket down)"),
            ("soil_density", "density", 800.0, 3000.0, 1.15,
             "soil unit mass: the wedge's weight and the load carried in the bucket")):
        v = c[p]
        out.append(Candidate(effect, name, [_fp(circuit, [f"{name}.{p}"], min(lo, v), max(hi, v),
                                                v)], [v], [probe * v],
                             physics + " (the declared value refitted)"))
    coh = c["cohesion"]
    out.append(_offered(circuit, "soil_cohesion", name, [f"{name}.cohesion"], coh, 5e3, 100.0,
                        2e5, "soil cohesion: a strength independent of depth; force from "
                        "the first centimetres"))
    dc = c["critical_depth"]
    deep = "critical depth: below it the soil flows past the blade instead of lifting a " \
        "wedge, and the force stops growing with depth squared"
    if dc > 0:
        out.append(_offered(circuit, "soil_critical_depth", name, [f"{name}.critical_depth"],
                            dc, dc, 0.2, 20.0, deep))
    else:                   # none declared: "off" is a depth far below any dig's
        out.append(Candidate("soil_critical_depth", name, [_fp(
            circuit, [f"{name}.critical_depth"], 0.2, CRITICAL_DEPTH_OFF, 1.5)],
            [CRITICAL_DEPTH_OFF], [1.5], deep))
    q = c["surcharge"]
    out.append(Candidate("soil_surcharge", name, [_fp(
        circuit, [f"{name}.surcharge"], 0.0, max(1.5, 2 * q), q)], [q], [0.5 * q if q > 0 else 0.5],
        "share of the swept soil resting on the wedge as a surcharge (the declared value "
        "refitted; the soil inside the bucket does not load the soil ahead of it)"))
    # the bounds the soil fit's offset profile walks to (a declared 85-90 deg sandy
    # loam is inside them); the probe 10 deg towards the middle of them
    r = c["rake_offset"]
    lo, hi = (math.radians(v) for v in OFFSET_LIMITS)
    out.append(Candidate("soil_rake_offset", name, [_fp(
        circuit, [f"{name}.rake_offset"], min(lo, r), max(hi, r), r)], [r],
        [r + math.radians(10) if r + math.radians(10) <= hi else r - math.radians(10)],
        "rake offset: the blade the soil sees is steeper (or flatter) than the tooth's "
        "inclination; the force's dependence on the bucket's attitude"))
    k = c["fill_relief"]
    out.append(Candidate("soil_fill_relief", name, [_fp(
        circuit, [f"{name}.fill_relief"], 0.0, 0.95, k)], [k], [k + 0.3 if k < 0.6 else 0.5 * k],
        "fill relief: the cutting force falls as the bucket comes full, "
        "1 - k (V_held / capacity)^n (the declared share refitted; n as declared)"))
    out.append(_offered(circuit, "soil_turning", name, [f"{name}.rotation_damping"],
                        c["rotation_damping"], 4e3, 10.0, 1e5,
                        "turning resistance: the soil resists the bucket's body turning in "
                        "it, a moment against the bucket's rotation rate (curl and dump in "
                        "the soil read harder than the tip force alone)"))
    return out


#: [m] the critical depth that stands for "none" in the effect library (a
#: 2 m deep cut at d_c = 20 m meets the wedge of 1.99 m)
CRITICAL_DEPTH_OFF = 20.0


def candidates(circuit: Circuit, channels: list[str] | None = None) -> list[Candidate]:
    """Every effect the circuit could be missing, at every place it could act.
    Friction, leakage, air and sensor lag the circuit already declares (a
    non-zero value) are offered as refits of the declared value; a declared dead band is not
    offered again."""
    out: list[Candidate] = []
    comps = circuit.components
    for names in _cylinder_groups(circuit):
        c = comps[names[0]]
        target = "+".join(names)
        keys = lambda p: [f"{n}.{p}" for n in names]      # noqa: E731
        f = _cyl_force(c)
        b = f / 0.5                                       # N per (m/s): f at 0.5 m/s
        k = 1e-11 * (c.areas()[0] / 5e-3)                 # scaled by size
        a_cap = c.areas()[0]             # f_p [N/Pa] = 1 % of it: 1 % of the pressure force
        for effect, p, scale, lo, hi, physics in (
                ("coulomb_friction", "coulomb_friction", 0.01 * f, 1e-4 * f, 0.3 * f,
                 "seal friction: a force step with the sign of the velocity; pressure "
                 "jumps at every reversal, stick at low speed"),
                ("pressure_friction", "friction_pressure", 0.01 * a_cap, 1e-4 * a_cap,
                 0.3 * a_cap,
                 "seals pressed by the chamber pressures: a friction step with the sign "
                 "of the velocity that grows with p_A + p_B; larger under load than in "
                 "free motion"),
                ("viscous_friction", "viscous_friction", 0.01 * b, 1e-4 * b, 0.5 * b,
                 "viscous friction: a force proportional to velocity; damps the "
                 "oil-column ringing"),
                ("internal_leakage", "leakage", k, 1e-4 * k, 100 * k,
                 "leakage across the piston: flow proportional to the chamber pressure "
                 "difference; drift under load, chamber pressures pulled together"),
                ("end_cushion", "cushion_length", 0.01, 1e-4, 0.08,
                 "end cushions: the last travel before a stop throttled; a stop is met "
                 "softly, and the other cylinders are not shaken by it")):
            cand = _offered(circuit, effect, target, keys(p), c[p], scale, lo, hi, physics)
            if effect == "end_cushion":         # a cushion at each end: under half the stroke
                top = 0.45 * c["stroke"]
                cand.params[0] = replace(cand.params[0], hi=min(cand.params[0].hi, top))
                cand.probe = [min(v, top) for v in cand.probe]
            out.append(cand)
        if c["cushion_length"] > 0:
            # declared cushions (a datasheet gives their length, seldom their
            # throttle): the throttle refitted either way, the length kept
            a = c["cushion_area"]
            out.append(Candidate("cushion_throttle", target, [_fp(
                circuit, keys("cushion_area"), 0.05 * a, 20 * a, a)], [a], [0.7 * a],
                "the end cushions' throttle other than declared: a stop met harder "
                "(smaller) or softer (larger); the declared value refitted"))
    for name, c in comps.items():
        t = c.type_name
        if t == "fixed_pump":
            q = c["displacement"] * (c["speed"] if math.isfinite(c["speed"]) else 157.0)
            k = 0.05 * q / 2e7                                # 5 % of flow at 20 MPa
            out.append(_offered(circuit, "pump_leakage", name, [f"{name}.leakage"],
                                c["leakage"], k, 1e-3 * k, 20 * k,
                                "pump volumetric loss: delivered flow falls with pressure; "
                                "slower actuators under load"))
        elif t == "servo_valve":
            stroke = c["spool_stroke"]
            keys = [f"{name}.overlap_{e}" for e in ("PA", "PB", "AT", "BT")]
            if not any(c[k.split(".")[1]] > 0 for k in keys):
                out.append(Candidate("valve_dead_band", name, [_fp(
                    circuit, keys, 0.0, 0.5 * stroke, 0.05 * stroke)], [0.0], [0.05 * stroke],
                    "spool overlap: no flow for small commands; the actuator starts late "
                    "and stops early"))
            out.append(Candidate("valve_null_bias", name, [_fp(
                circuit, [f"{name}.null_bias"], -0.2, 0.2, c["null_bias"])],
                [c["null_bias"]], [c["null_bias"] + 0.01],
                "spool off centre at zero command: an actuator that creeps with the valve "
                "shut, a position loop that holds off its set point"))
            f = c["natural_frequency"]
            out.append(Candidate("spool_lag", name, [_fp(
                circuit, [f"{name}.natural_frequency"], 0.02 * f, f, 0.5 * f)], [f], [0.5 * f],
                "slower spool: flow follows the command late and rounded"))
        elif t == "open_centre_valve":
            for effect, p, physics in (
                    ("valve_metering", "metering_gain",
                     "metering edges cut larger or smaller than the datasheet's curves: "
                     "actuator speed per command and the pressure drop across the valve "
                     "both off"),
                    ("valve_bypass", "bypass_gain",
                     "centre bypass larger or smaller than its curve: the pump pressure "
                     "a partial command builds, and the speed it gives, off; a stalled "
                     "actuator's pressure set by it")):
                g = c[p]
                out.append(Candidate(effect, name, [_fp(circuit, [f"{name}.{p}"],
                                                        min(0.2, g), max(5.0, g), g)],
                                     [g], [0.9 * g], physics))
            # 1 L/min from a work port at 10 MPa
            k = 1.0 / 60e3 / 1e7
            out.append(_offered(circuit, "valve_leakage", name, [f"{name}.leakage"],
                                c["leakage"], k, 1e-3 * k, 100 * k,
                                "spool clearance leakage from the work ports to tank: a held "
                                "load's trapped pressure drains, and its ringing is damped"))
            tau = c["time_constant"]
            out.append(Candidate("spool_lag", name, [_fp(
                circuit, [f"{name}.time_constant"], max(tau, 1e-3), max(20 * tau, 0.5),
                2 * max(tau, 1e-3))], [tau], [2 * max(tau, 1e-3)],
                "slower spool: flow follows the command late and rounded"))
        elif t == "relief_valve":
            p = c["cracking_pressure"]
            out.append(Candidate("relief_setting", name, [_fp(
                circuit, [f"{name}.cracking_pressure"], 0.7 * p, 1.3 * p, 0.95 * p)], [p],
                [0.95 * p], "relief cracks elsewhere than its setting: the pressure "
                "plateau while it blows is offset"))
            k = c["flow_gradient"]
            out.append(Candidate("relief_override", name, [_fp(
                circuit, [f"{name}.flow_gradient"], 0.01 * k, 10 * k, 0.2 * k)], [k],
                [0.2 * k], "relief override: the pressure it holds rises with the flow it "
                "passes (a stiffer spring or a smaller poppet than declared)"))
            if c["time_constant"] > 0:        # the lag is the opening's memory
                out.append(_offered(
                    circuit, "relief_hysteresis", name, [f"{name}.hysteresis"],
                    c["hysteresis"], 0.03 * p, 1e-3 * p, 0.3 * p,
                    "relief hysteresis (poppet friction): it opens above its setting and "
                    "reseats below it, and holds its opening in between; the pressure it "
                    "holds is higher while its flow grows than while it falls"))
        elif t == "tank":
            # a tank above atmosphere (declared, or fitted on other logs) is refitted
            # either way, down to atmosphere; one at (or below: a gauge model)
            # atmosphere can only rise
            p0 = c["pressure"]
            lo = ATMOSPHERE if p0 > ATMOSPHERE else p0
            out.append(Candidate("back_pressure", name, [_fp(
                circuit, [f"{name}.pressure"], lo, p0 + 2e6, p0 + 3e5)], [p0], [p0 + 3e5],
                "return-line back pressure: the low-pressure side sits above atmosphere" +
                (" (the declared value refitted)" if lo < p0 else "")))
        elif t == "fee_soil":
            out.extend(_soil(circuit, name, c))
    hoses = [n for n, c in comps.items() if c.type_name == "hose"]
    if hoses:
        out.append(Candidate("hose_compliance", "hoses", [_fp(
            circuit, [f"{h}.wall_bulk_modulus" for h in hoses], 5e7, 1e10, 3e8)],
            [comps[hoses[0]]["wall_bulk_modulus"]], [3e8],
            "softer hoses: a lower oil-column frequency and slower pressure rise"))
        zeta = comps[hoses[0]]["loss_coefficient"]
        out.append(_offered(circuit, "line_pressure_loss", "hoses",
                            [f"{h}.loss_coefficient" for h in hoses], zeta, 5.0, 0.01, 1000.0,
                            "pressure lost in the lines (fittings, bends, undersized hoses): "
                            "a drop growing with the square of the flow; slower under "
                            "high flow, chamber pressures further from the supply's"))
    lines = _line_volumes(circuit)
    if lines:
        b = comps[lines[0]]["viscoelastic_bulk_modulus"]
        declared = math.isfinite(b)
        start = b if declared else 1e9
        out.append(Candidate("hose_viscoelasticity", "lines", [_fp(
            circuit, [f"{v}.viscoelastic_bulk_modulus" for v in lines], min(5e7, b),
            max(VISCOELASTIC_OFF, 10 * start), start)], [b if declared else VISCOELASTIC_OFF],
            [0.5 * b if declared else start],
            "rubber hoses that creep: their walls expand late, soft to slow pressure changes "
            "and stiff to fast ones; damps the oil-column ringing with no loss in steady "
            "motion" + (" (the declared value refitted)" if declared else "")))
    fl = circuit.fluid
    out.append(_offered(circuit, "entrained_air", "fluid", ["fluid.air_fraction"],
                        fl.air_fraction, 0.005, 1e-4, 0.1,
                        "air in the oil: soft at low pressure, stiff at high; slow pressure "
                        "rise from low pressure, ringing lower and pressure-dependent"))
    out.append(Candidate("bulk_modulus", "fluid", [_fp(
        circuit, ["fluid.bulk_modulus"], 0.2 * fl.bulk_modulus, 1.5 * fl.bulk_modulus,
        0.7 * fl.bulk_modulus)], [fl.bulk_modulus], [0.7 * fl.bulk_modulus],
        "stiffness of oil and lines: sets the oil-column frequency and pressure rise rate"))
    ch = circuit.channels or {}
    for col in (ch.get("drive") or {}):
        out.append(Candidate("command_delay", col, [_fp(
            circuit, [f"drive:{col}.delay"], 0.0, 0.5, 0.02)], [0.0], [0.02],
            "transport delay between the logged command and the valve: everything "
            "happens late by the same time"))
        out.append(Candidate("command_gain", col, [_fp(
            circuit, [f"drive:{col}.gain"], 0.01, 100.0, 1.0)], [1.0], [1.05],
            "the logged command (or load) reaches the circuit scaled: a calibration "
            "error of the command signal, the valve's gain, or a logged force's scale"))
    _, chans, _ = channel_map(circuit)
    declared_lag = {c.column: c.lag for c in chans}
    trace_of = {c.column: c.trace for c in chans}
    for col in (channels or list(declared_lag)):
        out.append(_offered(circuit, "sensor_lag", col, [f"channel:{col}.lag"],
                            declared_lag.get(col, 0.0), 0.02, 0.0, 0.5,
                            "slow sensor or filter: the measurement is a smoothed, late copy"))
        loop = _loop_sensor(circuit, trace_of.get(col, ""))
        if loop is not None:
            # the reading a controller closes its loop on: a calibration error of
            # that sensor is inside the loop (the loop holds the reading at the
            # command and moves the machine instead), so it is fitted as the
            # sensor's own offset and gain, not as a difference of the logged copy
            sensor = circuit.component(loop)
            off0, g0 = float(sensor["offset"]), float(sensor["gain"])
            out.append(Candidate("sensor_offset", col, [_fp(
                circuit, [f"{loop}.offset"], -1e30, 1e30, off0)], [off0], [None],
                f"offset of {loop}, which the loop closes on: the machine sits off, "
                "the reading follows the command"))
            out.append(Candidate("sensor_gain", col, [_fp(
                circuit, [f"{loop}.gain"], min(0.5 * g0, 2 * g0), max(0.5 * g0, 2 * g0),
                g0)], [g0], [1.05 * g0],
                f"gain of {loop}, which the loop closes on: the loop's gain and the "
                "machine's stroke scale, the reading follows the command"))
            continue
        out.append(Candidate("sensor_offset", col, [_fp(
            circuit, [f"channel:{col}.offset"], -1e30, 1e30, 0.0)], [0.0], [None],
            "sensor offset: a constant difference"))
        out.append(Candidate("sensor_gain", col, [_fp(
            circuit, [f"channel:{col}.gain"], 0.5, 2.0, 1.0)], [1.0], [1.05],
            "sensor gain: a difference proportional to the reading"))
    return out


def _loop_sensor(circuit: Circuit, trace: str) -> str | None:
    """The sensor whose output ``trace`` (``SENSOR.out``) is, when that output
    also feeds another component (a controller's measurement): the compared
    reading is then inside a loop. None otherwise (a node's trace, a sensor
    read by nothing but the log)."""
    name, _, port = trace.partition(".")
    comp = circuit.components.get(name)
    if not isinstance(comp, Sensor) or port != "out":
        return None
    feeds = any(src == (name, "out") for src, _, _ in circuit.signals)
    return name if feeds else None

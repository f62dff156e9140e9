"""Actuator records from excavator logs, or from runs of the physical
model: per joint, the valve command, the cylinder load and the cylinder
velocity.

- command: the log's ``JOINT.cmd`` [1];
- velocity [m/s]: rate of the pin-to-pin cylinder length ``JOINT_cyl.length``
  (a Savitzky-Golay derivative over 7 samples: a central difference of a
  local quadratic, which the sensor noise of a raw difference would swamp);
- load [N]: the cylinder force from its chamber pressures,
  ``A_cap p_cap - A_rod p_rod`` (areas from the circuit's cylinder of that
  name; for the boom, one of its two cylinders).
"""
from __future__ import annotations

import numpy as np
from scipy.signal import savgol_filter

from hydrasim.circuit import Circuit
from hydrasim.components.linkages import JOINTS
from hydrasim.errors import HydrasimError
from hydrasim.fielddata import Log
from hydrasim.surrogate.net import Sequence

DERIVATIVE_WINDOW = 7      # samples


def cylinder_areas(circuit: Circuit, joint: str) -> tuple[float, float]:
    name = f"{joint}_cyl"
    comp = circuit.components.get(name)
    if comp is None or comp.type_name != "cylinder":
        raise HydrasimError(f"the circuit has no cylinder {name!r} for the {joint} "
                            "(its areas turn the log's pressures into a load)")
    a_cap, a_rod, _ = comp.areas()
    return a_cap, a_rod


def actuator_sequence(log: Log, circuit: Circuit, joint: str) -> Sequence:
    """The command, load and velocity of one joint's cylinder in a log."""
    a_cap, a_rod = cylinder_areas(circuit, joint)
    dt = log.dt
    length = log.column(f"{joint}_cyl.length")
    velocity = savgol_filter(length, DERIVATIVE_WINDOW, 2, deriv=1, delta=dt)
    load = a_cap * log.column(f"{joint}_cyl.p_cap") - a_rod * log.column(f"{joint}_cyl.p_rod")
    return Sequence(log.name, dt, np.asarray(log.column(f"{joint}.cmd"), float),
                    np.asarray(load, float), np.asarray(velocity, float))


def model_sequence(result, joint: str, linkage: str = "att", load: str = "chamber",
                   soil: str = "soil") -> Sequence:
    """The same record from a simulated excavator (``hydrasim.simulate``):
    the command that feeds ``JOINT_valve.cmd``, the load, and the cylinder
    velocity (the linkage's ``JOINT_cyl.v``), at the output step. ``load``:
    ``"chamber"`` (the chamber force, as from a log) or ``"static"`` (the
    quasi-static external load of :mod:`hydrasim.surrogate.loads`, from the
    joint angles and the soil's tip force and payload: what a forward model
    without hydraulics can give its networks)."""
    from hydrasim.surrogate.loads import cylinders_per_joint, static_loads
    circuit = result.model.circuit
    src = circuit.signal_source().get((f"{joint}_valve", "cmd"))
    if src is None:
        raise HydrasimError(f"no signal feeds {joint}_valve.cmd in circuit {circuit.name!r}")
    t = result.t
    dt = float(np.median(np.diff(t)))
    i = JOINTS.index(joint)
    if load == "chamber":
        a_cap, a_rod = cylinder_areas(circuit, joint)
        force = a_cap * result[f"{joint}_cyl.p_cap"] - a_rod * result[f"{joint}_cyl.p_rod"]
    elif load == "static":
        G = circuit.component(linkage).linkage.G
        n_cyl = cylinders_per_joint(circuit, linkage)
        q = np.column_stack([result[f"{linkage}.{j}_angle"] for j in JOINTS])
        fx, fz, payload = (result[f"{soil}.{k}"] for k in ("fx", "fz", "payload"))
        force = np.array([static_loads(G, np.ascontiguousarray(q[k]), float(fx[k]),
                                       float(fz[k]), float(payload[k]), n_cyl)[i]
                          for k in range(len(t))])
    else:
        raise ValueError(f"load must be 'chamber' or 'static', not {load!r}")
    return Sequence(f"{circuit.name} run", dt, np.asarray(result[f"{src[0]}.{src[1]}"], float),
                    np.asarray(force, float), np.asarray(result[f"{linkage}.{joint}_cyl.v"], float))

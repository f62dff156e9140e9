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
from hydrasim.errors import HydrasimError
from hydrasim.fielddata import Log
from hydrasim.surrogate.net import Sequence

JOINTS = ("boom", "arm", "bucket")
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


def model_sequence(result, joint: str, linkage: str = "att") -> Sequence:
    """The same record from a simulated excavator (``hydrasim.simulate``):
    the command that feeds ``JOINT_valve.cmd``, the cylinder's chamber force,
    and its velocity (the linkage's ``JOINT_cyl.v``), at the output step."""
    circuit = result.model.circuit
    src = circuit.signal_source().get((f"{joint}_valve", "cmd"))
    if src is None:
        raise HydrasimError(f"no signal feeds {joint}_valve.cmd in circuit {circuit.name!r}")
    a_cap, a_rod = cylinder_areas(circuit, joint)
    t = result.t
    dt = float(np.median(np.diff(t)))
    load = a_cap * result[f"{joint}_cyl.p_cap"] - a_rod * result[f"{joint}_cyl.p_rod"]
    return Sequence(f"{circuit.name} run", dt, np.asarray(result[f"{src[0]}.{src[1]}"], float),
                    np.asarray(load, float), np.asarray(result[f"{linkage}.{joint}_cyl.v"], float))

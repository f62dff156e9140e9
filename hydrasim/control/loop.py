"""Open a controller's loop in a circuit: the linear plant it sees.

The controller (a ``pid`` component) is replaced by a ``constant`` of the
same name holding its output at the operating point, and the signals into
it are removed. The rest of the circuit keeps its states (matched by name),
so the linear model from that constant's ``value`` to the signal the
controller measured is the plant ``P(s)`` of the loop::

    e = r - y_m,   u = C(s) e,   y_m = P(s) u,   L(s) = C(s) P(s)
"""
from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np

from hydrasim.assembly import assemble
from hydrasim.components.sources import Constant
from hydrasim.control.linearise import OperatingPoint, linearise_model
from hydrasim.control.tuning import PIDGains
from hydrasim.errors import HydrasimError, suggest


@dataclass
class Loop:
    """A controller's loop opened at the operating point of a result.

    ``plant``: ``control.StateSpace`` from the controller output (input
    ``<controller>:value``) to the measured signal (and any extra outputs);
    ``gains``: the controller's gains as in the circuit (``PIDGains``); ``u0``: the controller output at the operating point;
    ``measurement``, ``setpoint``: the traces feeding the controller."""
    controller: str
    plant: object
    gains: PIDGains
    u0: float
    measurement: str
    setpoint: str
    t: float


def _feeds(circuit, comp: str, port: str) -> str:
    src = circuit.signal_source().get((comp, port))
    if src is None:
        raise HydrasimError(f"controller {comp!r}: its {port!r} input is not connected")
    return f"{src[0]}.{src[1]}"


def open_loop(result, t: float, controller: str = "pid", outputs: tuple[str, ...] = ()) -> Loop:
    """The loop of ``controller`` in ``result``'s circuit, opened at time ``t``
    (see the module docstring). ``outputs``: further traces of the plant."""
    model = result.model
    circuit = model.circuit
    comps = circuit.components
    if controller not in comps or comps[controller].type_name != "pid":
        pids = [n for n, c in comps.items() if c.type_name == "pid"]
        hint = suggest(controller, pids)
        raise HydrasimError(f"{controller!r} is not a pid controller of circuit {circuit.name!r}"
                            f" (controllers: {', '.join(pids) or 'none'})"
                            + (f"; {hint}" if hint else ""))
    pid = comps[controller]
    measurement = _feeds(circuit, controller, "measurement")
    setpoint = _feeds(circuit, controller, "setpoint")
    op = OperatingPoint.from_result(result, t)
    u0 = float(np.interp(op.t, result.t, result[f"{controller}.out"]))
    opened = copy.deepcopy(circuit)
    opened.graph.nodes[controller]["component"] = Constant(controller, {"value": u0})
    opened.signals = [s for s in opened.signals if s[1][0] != controller]
    plant_model = assemble(opened)
    where = {name: j for j, name in enumerate(model.state_names)}
    keep = [where[name] for name in plant_model.state_names]
    op_open = OperatingPoint(op.t, op.y[keep].copy(), op.yp[keep].copy())
    plant = linearise_model(plant_model, op_open, [f"{controller}.value"],
                            [measurement, *outputs])
    gains = PIDGains(pid["kp"], pid["ki"], pid["kd"], pid["derivative_filter"])
    return Loop(controller, plant, gains, u0, measurement, setpoint, op.t)

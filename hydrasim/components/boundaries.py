"""Pressure and flow boundaries: tank, pressure source, flow source."""
from __future__ import annotations

from numba import njit

from hydrasim.components.base import (HYDRAULIC, SIGNAL_IN, Component, Output, Param, Port,
                                      State, register)


@njit(cache=True, inline="always")
def tank_kernel(t, y, yp, res, w, P, I):
    # the oil volume state integrates the node's net inflow: the assembler
    # does that after all flows are in (Tank.node_flow)
    w[I[0]] = P[0]


@register
class Tank(Component):
    """Reservoir at constant (absolute) pressure.

    Ports: ``port`` (hydraulic).
    States: ``volume`` [m^3], differential: oil in the tank.
    Parameters: ``pressure`` [Pa abs] (default 101325), ``volume`` [m^3]
    initial oil volume (default 0.1).
    Equations::

        p_port = pressure                   (the node is driven)
        d(volume)/dt = Q_return             (sum of flows into the node)

    Outputs: ``q_in`` [m^3/s] flow returned to the tank (negative: drawn).
    """
    type_name = "tank"
    ports = (Port("port", HYDRAULIC, "oil connection"),)
    params = (Param("pressure", "Pa", 101325.0, "tank pressure, absolute", "nonnegative"),
              Param("volume", "m^3", 0.1, "initial oil volume in the tank", "nonnegative"))
    states = (State("volume", "m^3", "diff", 1e-3, "oil volume in the tank"),)
    outputs = (Output("q_in", "m^3/s", "flow returned to the tank"),)
    drives = ("port",)
    node_flow = "port"
    kernel = tank_kernel

    def pack(self, fluid):
        return [self["pressure"]]

    def initial_states(self, fluid):
        return [self["volume"]]


@njit(cache=True, inline="always")
def pressure_source_kernel(t, y, yp, res, w, P, I):
    u = I[1]
    w[I[0]] = P[0] if u < 0 else w[u]


@register
class PressureSource(Component):
    """Ideal pressure source: holds its node at ``pressure`` or at the
    signal ``p_set`` when connected.

    Ports: ``port`` (hydraulic), ``p_set`` (signal in, Pa, optional).
    States: none. Parameters: ``pressure`` [Pa abs] (default 101325).
    Equations: ``p_port = p_set``. Outputs: ``q_in`` [m^3/s] flow into the
    source from the circuit.
    """
    type_name = "pressure_source"
    ports = (Port("port", HYDRAULIC), Port("p_set", SIGNAL_IN, "set pressure [Pa]", "pressure"))
    params = (Param("pressure", "Pa", 101325.0, "set pressure, absolute", "nonnegative"),)
    outputs = (Output("q_in", "m^3/s", "flow into the source"),)
    drives = ("port",)
    node_flow = "port"
    kernel = pressure_source_kernel

    def pack(self, fluid):
        return [self["pressure"]]


@njit(cache=True, inline="always")
def flow_source_kernel(t, y, yp, res, w, P, I):
    n = I[0]
    u = I[1]
    o = I[3]
    q = P[0] if u < 0 else w[u]
    w[n + 1] += q
    w[o] = q


@register
class FlowSource(Component):
    """Ideal flow source into its node: ``flow`` or the signal ``q_set``.

    Ports: ``port`` (hydraulic), ``q_set`` (signal in, m^3/s, optional).
    Parameters: ``flow`` [m^3/s] (default 0). Equations: ``Q_into_port = q_set``.
    Outputs: ``q`` [m^3/s].
    """
    type_name = "flow_source"
    ports = (Port("port", HYDRAULIC), Port("q_set", SIGNAL_IN, "set flow [m^3/s]", "flow"))
    params = (Param("flow", "m^3/s", 0.0, "delivered flow"),)
    outputs = (Output("q", "m^3/s", "delivered flow"),)
    kernel = flow_source_kernel

    def pack(self, fluid):
        return [self["flow"]]




@njit(cache=True, inline="always")
def plug_kernel(t, y, yp, res, w, P, I):
    pass


@register
class Plug(Component):
    """Plug: closes a hydraulic port (no flow). Use it to mark a port as
    deliberately unconnected, e.g. a locked cylinder chamber.

    Ports: ``port`` (hydraulic). States, parameters: none.
    Equations: ``Q = 0``.
    """
    type_name = "plug"
    ports = (Port("port", HYDRAULIC),)
    acts_on_ports = False
    kernel = plug_kernel

    def pack(self, fluid):
        return []

"""Volumes and hoses: the capacitance of hydraulic nodes."""
from __future__ import annotations

import math

from numba import njit

from hydrasim.components.base import HYDRAULIC, Component, Output, Param, Port, State, register


@njit(cache=True, inline="always")
def creeping_wall(y, yp, res, w, n, s, c_ve, tau):
    """The viscoelastic wall on node ``n`` (work index), its state ``s``: its
    slow expansion follows the pressure with a lag, taking oil from the node."""
    dpw = (w[n] - y[s]) / tau
    res[s] = yp[s] - dpw
    w[n + 1] -= c_ve * dpw


#: the viscoelastic wall's parameters (volume and hose)
WALL_PARAMS = (Param("viscoelastic_bulk_modulus", "Pa", float("inf"),
                     "stiffness of the wall's slow (viscoelastic) expansion (inf: none)",
                     "positive"),
               Param("viscoelastic_time_constant", "s", 0.05,
                     "time constant of the wall's slow expansion", "positive"))


def wall_states(comp, ports) -> tuple:
    """A creeping wall's own states, one per port, each starting at its
    node's initial pressure; none without a viscoelastic modulus."""
    if not math.isfinite(comp["viscoelastic_bulk_modulus"]):
        return ()
    return tuple(State(f"p_wall{suffix}", "Pa", "diff", 1e6,
                       "pressure the wall has relaxed to", from_port=port)
                 for port, suffix in ports)


@njit(cache=True, inline="always")
def volume_kernel(t, y, yp, res, w, P, I):
    n = I[0]
    w[n + 2] += P[0]
    w[n + 3] += P[1]
    w[I[2]] = w[n]
    if I[1] >= 0:
        creeping_wall(y, yp, res, w, n, I[1], P[2], P[3])


@register
class Volume(Component):
    """Lumped volume giving its node a pressure state.

    Ports: ``port`` (hydraulic; any number of connections join it).
    States: none of its own, except the wall's relaxed pressure ``p_wall``
    [Pa] with a viscoelastic wall (starts at the node's initial pressure).
    Parameters: ``volume`` V [m^3]; ``wall_bulk_modulus`` [Pa] (inf: rigid);
    ``viscoelastic_bulk_modulus`` beta_ve [Pa] (inf: none) and
    ``viscoelastic_time_constant`` tau [s] (0.05): a wall that also expands
    slowly, as a rubber hose does (the viscoelastic hose wall of Simscape's
    hydraulic chambers and pipelines): soft to slow pressure changes, stiff
    to fast ones, and dissipating the energy of a pressure oscillation near
    1/(2 pi tau) with no loss in a steady flow; ``p_init`` [Pa].
    Equations (for the node)::

        (V/beta_eff(p) + V/beta_wall) dp/dt = sum Q_in - Q_wall
        Q_wall = (V/beta_ve) dp_wall/dt,   tau dp_wall/dt = p - p_wall

    Outputs: ``p`` [Pa].
    """
    type_name = "volume"
    ports = (Port("port", HYDRAULIC),)
    params = (Param("volume", "m^3", None, "volume", "positive"),
              Param("wall_bulk_modulus", "Pa", float("inf"), "wall stiffness", "positive"),
              *WALL_PARAMS,
              Param("p_init", "Pa", float("nan"), "initial pressure"))
    outputs = (Output("p", "Pa", "pressure"),)
    capacitive = ("port",)
    kernel = volume_kernel

    def validate(self):
        self.states = wall_states(self, (("port", ""),))
        return []

    def initial_states(self, fluid) -> list[float]:
        # the node's initial pressure replaces this (State.from_port) unless it is driven
        return [fluid.p_atm] * len(self.states)

    def node_initial(self):
        return {} if math.isnan(self["p_init"]) else {"port": {"p": self["p_init"]}}

    def pack(self, fluid):
        return [self["volume"], self["volume"] / self["wall_bulk_modulus"],
                self["volume"] / self["viscoelastic_bulk_modulus"],
                self["viscoelastic_time_constant"]]


@njit(cache=True, inline="always")
def hose_kernel(t, y, yp, res, w, P, I):
    a = I[0]
    b = I[1]
    o = I[3]
    half_v, half_c, r_lam, k_turb = P[0], P[1], P[2], P[3]
    w[a + 2] += half_v
    w[b + 2] += half_v
    w[a + 3] += half_c
    w[b + 3] += half_c
    dp = w[a] - w[b]
    # dp = R q + K q|q| solved for q (the form without cancellation; K = 0 gives dp/R)
    q = 2.0 * dp / (r_lam + math.sqrt(r_lam * r_lam + 4.0 * k_turb * abs(dp)))
    w[a + 1] -= q
    w[b + 1] += q
    w[o] = q
    s = I[2]
    if s >= 0:                      # a viscoelastic wall at each end
        creeping_wall(y, yp, res, w, a, s, P[4], P[5])
        creeping_wall(y, yp, res, w, b, s + 1, P[4], P[5])


@register
class Hose(Component):
    """Hose or pipe: compliant volume split between its ends with a laminar
    resistance and a turbulent (local) pressure loss between them.

    Ports: ``A``, ``B`` (hydraulic).
    Parameters: ``length`` L [m], ``diameter`` d [m] (inner),
    ``wall_bulk_modulus`` [Pa] (hose expansion, default 1 GPa... set inf for
    steel pipe), ``viscoelastic_bulk_modulus`` [Pa] (inf: none) and
    ``viscoelastic_time_constant`` [s] (0.05): the wall's slow expansion, at
    each end as in ``volume`` (own states ``p_wall_A``, ``p_wall_B`` [Pa]),
    ``loss_coefficient`` zeta [1] (the line's local losses:
    fittings, bends, swivels, couplings, summed; default 0), ``p_init`` [Pa].
    Equations::

        V = pi d^2/4 L,   half at each end: C_end = V/2 (1/beta_eff + 1/beta_wall)
        p_A - p_B = R Q + K Q|Q|,   R = 128 mu L / (pi d^4),   mu = rho nu,
                                    K = zeta rho / (2 a^2),    a = pi d^2 / 4
        Q_AB = 2 (p_A - p_B) / (R + sqrt(R^2 + 4 K |p_A - p_B|))

    (a sharp 90 deg elbow is zeta ~ 1.2, a quick coupling 1-3, a swivel 1-2;
    zeta = 1 is the velocity head lost once).

    Outputs: ``q`` [m^3/s] (A to B).
    """
    type_name = "hose"
    ports = (Port("A", HYDRAULIC), Port("B", HYDRAULIC))
    params = (Param("length", "m", None, "length", "positive"),
              Param("diameter", "m", None, "inner diameter", "positive"),
              Param("wall_bulk_modulus", "Pa", 1e9, "hose wall stiffness (inf: a rigid pipe)",
                    "positive", no_limit=True),
              Param("loss_coefficient", "1", 0.0, "local (turbulent) loss coefficient zeta",
                    "nonnegative"),
              *WALL_PARAMS,
              Param("p_init", "Pa", float("nan"), "initial pressure"))
    outputs = (Output("q", "m^3/s", "flow A->B"),)
    capacitive = ("A", "B")
    kernel = hose_kernel

    def validate(self):
        self.states = wall_states(self, (("A", "_A"), ("B", "_B")))
        return []

    initial_states = Volume.initial_states

    def node_initial(self):
        if math.isnan(self["p_init"]):
            return {}
        return {"A": {"p": self["p_init"]}, "B": {"p": self["p_init"]}}

    def pack(self, fluid):
        area = math.pi * self["diameter"] ** 2 / 4
        vol = area * self["length"]
        mu = fluid.density * fluid.viscosity
        r = 128 * mu * self["length"] / (math.pi * self["diameter"] ** 4)
        k = self["loss_coefficient"] * fluid.density / (2 * area ** 2)
        return [vol / 2, vol / 2 / self["wall_bulk_modulus"], r, k,
                vol / 2 / self["viscoelastic_bulk_modulus"], self["viscoelastic_time_constant"]]

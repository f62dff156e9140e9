"""Where the oil and the power go: per-component port flows and power,
taken from the assembled residual itself.

Every component adds its flows into the shared node slots (hydraulic net
flow ``q_net`` [m^3/s], mechanical force sum ``F`` [N]); the recording
residual (the one the grouped Jacobian uses) gives exactly what each
component's kernel put into each node. From those parts:

- power drawn by component c from the circuit [W]::

      P_c = - sum_hydraulic_nodes p_i q_ci  -  sum_mechanical_nodes v_j F_cj

  (``q_ci``: flow c delivers into node i, ``F_cj``: force c applies to node
  j; boundaries that hold a node's pressure absorb the node's net flow).
  A passive element (orifice, valve, relief, check valve, friction) has
  ``P_c >= 0`` (it dissipates); a pump has ``P_c < 0`` (it delivers);
- the oil volume balance: a component's flows sum to zero except where it
  changes a volume (a cylinder's piston displacement, a tank's contents).

:func:`audit` integrates these over a result: the energy account [J] of a
run per component, and the balance ``delivered = dissipated + stored``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from hydrasim.assembly import Model
from hydrasim.assembly.dispatch import DRIVEN, residual_recording
from hydrasim.components.base import HYDRAULIC


@dataclass
class PortParts:
    """What each component puts into each node at every sample.

    ``flow[c]``: (n_samples, n_hyd) flow into each hydraulic node [m^3/s];
    ``force[c]``: (n_samples, n_mech) force on each mechanical node [N];
    ``power[c]``: (n_samples,) power drawn from the circuit [W];
    ``p``, ``v``: node pressures [Pa] and velocities [m/s]."""
    t: np.ndarray
    components: list[str]
    hyd_nodes: list[str]
    mech_nodes: list[str]
    flow: dict[str, np.ndarray]
    force: dict[str, np.ndarray]
    power: dict[str, np.ndarray]
    p: np.ndarray
    v: np.ndarray
    q_net: np.ndarray


@njit(cache=True)
def _record_samples(ts, ys, yps, nw, fl, hyd, mech, sout, acc, kid, poff, ioff, P, I,
                    rptr, rslot, vslot):
    """Run the recording residual at every sample: the recorded parts
    (n, len(rslot)) and the work-vector values at ``vslot`` (n, len(vslot))."""
    n = ts.shape[0]
    parts = np.empty((n, rslot.shape[0]))
    vals = np.empty((n, vslot.shape[0]))
    w = np.zeros(nw)
    res = np.empty(ys.shape[1])
    rec = np.empty(rslot.shape[0])
    for k in range(n):
        residual_recording(ts[k], ys[k], yps[k], res, w, fl, hyd, mech, sout, acc, kid, poff,
                           ioff, P, I, rptr, rslot, rec)
        parts[k, :] = rec
        for j in range(vslot.shape[0]):
            vals[k, j] = w[vslot[j]]
    return parts, vals


def port_parts(model: Model, t, y, yp) -> PortParts:
    """Per-component node flows, forces and power at the samples (t, y, y')."""
    hyd = [i for i, nd in enumerate(model.nodes) if nd.node.kind == HYDRAULIC]
    mech = [i for i, nd in enumerate(model.nodes) if nd.node.kind != HYDRAULIC]
    col = {i: k for k, i in enumerate(hyd)} | {i: k for k, i in enumerate(mech)}
    # each kernel row records the flow (hydraulic) or force (mechanical) slot of its ports
    rptr, rslot, targets = [0], [], []
    for c in model.kernel_owner:
        for _, i, _ in model.port_nodes[c]:
            b = model.nodes[i].w_base
            is_hyd = model.nodes[i].node.kind == HYDRAULIC
            rslot.append(b + 1 if is_hyd else b + 2)
            targets.append((c, is_hyd, col[i]))
        rptr.append(len(rslot))
    nodes = model.nodes
    vslot = [nodes[i].w_base for i in hyd] + [nodes[i].w_base + 1 for i in hyd] + \
        [nodes[i].w_base + 1 for i in mech]
    rec, vals = _record_samples(
        np.ascontiguousarray(t, float), np.ascontiguousarray(y, float),
        np.ascontiguousarray(yp, float), model.nw, *model.arrays,
        np.array(rptr, np.int64), np.array(rslot, np.int64), np.array(vslot, np.int64))
    nh = len(hyd)
    p, q_net, v = vals[:, :nh], vals[:, nh:2 * nh], vals[:, 2 * nh:]
    n = len(t)
    owners = list(dict.fromkeys(model.kernel_owner))
    flow = {c: np.zeros((n, nh)) for c in owners}
    force = {c: np.zeros((n, len(mech))) for c in owners}
    for m, (c, is_hyd, k) in enumerate(targets):
        (flow if is_hyd else force)[c][:, k] += rec[:, m]
    # a boundary that holds a node's pressure takes up the node's net flow
    comps = model.circuit.components
    for k, i in enumerate(hyd):
        if nodes[i].kind == DRIVEN:
            drivers = [c for c, port in nodes[i].node.members if port in comps[c].drives]
            if drivers and drivers[0] in flow:
                flow[drivers[0]][:, k] -= q_net[:, k]
    power = {c: -(np.sum(p * flow[c], axis=1) + np.sum(v * force[c], axis=1)) for c in owners}
    return PortParts(np.asarray(t), owners, [nodes[i].node.name for i in hyd],
                     [nodes[i].node.name for i in mech], flow, force, power, p, v, q_net)


@dataclass
class EnergyAccount:
    """Energy drawn by each component over a run [J] (negative: delivered)."""
    energy: dict[str, float]
    absorbed: dict[str, float]       # integral of max(P, 0)
    delivered: dict[str, float]      # integral of max(-P, 0)

    def table(self) -> str:
        rows = [f"{'component':24s} {'net [J]':>14s} {'absorbed [J]':>14s} {'delivered [J]':>14s}"]
        for c in sorted(self.energy, key=lambda c: -abs(self.energy[c])):
            rows.append(f"{c:24s} {self.energy[c]:14.6g} {self.absorbed[c]:14.6g} "
                        f"{self.delivered[c]:14.6g}")
        return "\n".join(rows)


def audit(result, model: Model | None = None) -> tuple[EnergyAccount, PortParts]:
    """Energy account of a simulated result (trapezoid rule on its grid)."""
    model = model or result.model
    parts = port_parts(model, result.t, result._y, result._yp)
    t = result.t
    e, a, d = {}, {}, {}
    for c, pw in parts.power.items():
        e[c] = float(np.trapezoid(pw, t))
        a[c] = float(np.trapezoid(np.maximum(pw, 0.0), t))
        d[c] = float(np.trapezoid(np.maximum(-pw, 0.0), t))
    return EnergyAccount(e, a, d), parts

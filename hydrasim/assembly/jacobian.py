"""The Jacobian ``dF/dy + cj dF/dy'`` of the assembled DAE, by finite
differences grouped per component.

Why not the textbook grouping (columns that share no row go in one residual
call)? A node equation sums the flows of every component at the node, so a
return line that joins every valve, relief and make-up check makes its row
meet nearly every column: the 20 t excavator needs 30 residual calls per
Jacobian for 33 states that way.

The residual is a sum of per-component parts. Node rows read the components
only through shared *slots* of the work vector: the flow sum ``S1``, the
attached volume ``S2`` and wall compliance ``S3`` of a hydraulic node; the
force sum and mass of a mechanical node. :func:`residual_recording` keeps
what each component added to those slots. Columns can then share a group
whenever no *component* reads two of them (a component's read set is its
conservative state dependency from the assembler), because each recorded
part changes with one perturbed column only. A component may declare that
an own equation reads fewer states than the whole component
(``Component.row_ports``): the linkage's joint equations each read their own
cylinder. The excavator needs 8 groups, 9 residual calls per Jacobian.

Per group, with perturbation ``h_j`` of column ``j`` (and ``cj h_j`` of its
derivative):

* a component's own state rows: ``J[r, j] = dF_r / h_j`` for the one column
  ``j`` of the group that the component reads;
* a node row ``i``: each recorded part ``m`` of a component that reads
  column ``j`` gives ``J[i, j] += f_m dS_m / h_j`` with the node equation's
  partial derivative ``f_m`` (``-1`` for a flow sum, ``compliance(p) p'``
  for the volume, ``p'`` for the wall compliance, ``-1`` / ``v'`` for the
  force sum / mass, ``+1`` where the node is algebraic);
* the node's own column ``s`` (when in the group): whatever of ``dF_i`` the
  other columns do not explain, ``J[i, s] = (dF_i - sum of their parts) / h_s``.

A group's call evaluates again only the components that read one of its
columns (their read sets again, and what their own equations read): the
work vector is the whole base evaluation's, its node values are set from
the perturbed states, and each component evaluated takes its recorded
part of the shared slots out before its kernel adds the new one (the slots
kept for that include the driven nodes' force sums, which a linkage's
dynamics reads). On the 20 t excavator the eight groups evaluate 127 of
their 336 component rows, and a Jacobian takes 38 us instead of 48.

Checked against the plain one-column-per-call finite differences on every
bundled circuit (tests/assembly/test_jacobian.py).
"""
from __future__ import annotations

import networkx as nx
import numpy as np
from numba import njit

from hydrasim.assembly.dispatch import (ALGEBRAIC, CAPACITIVE, DRIVEN, residual,
                                       residual_recording, residual_some)
from hydrasim.components.base import C_, F_, HYDRAULIC, M_, Q_, V_
from hydrasim.fluid import compliance

# how a recorded slot enters its node row (the partial derivative f_m)
F_MINUS, F_PLUS, F_COMPLIANCE_YP, F_YP = 0, 1, 2, 3

# layout of the packed plan: header of section lengths, then the sections
_SECTIONS = ("gptr", "gcols", "rptr", "rslot", "rrow", "rfac", "raux",
             "aptr", "ak", "acol", "optr", "orow", "ocol", "sptr", "srow", "scol",
             "kptr", "krow")
_NSEC = 18


class Plan:
    """Which columns share a residual call, and how each call's result is
    split into Jacobian entries (see module docstring)."""

    def __init__(self, model, partial: bool = True):
        """``partial=False``: every group's call evaluates every component
        (the reference the tests hold the partial calls to)."""
        n = model.n
        slot_row: dict[int, tuple[int, int, int]] = {}   # slot -> (row, f kind, y' index)
        self_cols: dict[int, list[int]] = {}              # node-like row -> its own columns
        acc_state = {int(a[0]): int(a[1]) for a in model.arrays[4] if a[1] >= 0}
        for info in model.nodes:
            b, iy = info.w_base, info.y_index
            if info.node.kind == HYDRAULIC:
                if info.kind == CAPACITIVE:
                    slot_row[b + Q_] = (iy, F_MINUS, -1)
                    slot_row[b + V_] = (iy, F_COMPLIANCE_YP, iy)
                    slot_row[b + C_] = (iy, F_YP, iy)
                    self_cols[iy] = [iy]
                elif info.kind == ALGEBRAIC:
                    slot_row[b + Q_] = (iy, F_PLUS, -1)
                    self_cols[iy] = [iy]
                elif b + Q_ in acc_state:         # a boundary that integrates its flow
                    s = acc_state[b + Q_]
                    slot_row[b + Q_] = (s, F_MINUS, -1)
                    self_cols[s] = [s]
            elif info.kind != DRIVEN:
                slot_row[b + F_] = (iy + 1, F_MINUS if info.kind == CAPACITIVE else F_PLUS, -1)
                if info.kind == CAPACITIVE:
                    slot_row[b + M_] = (iy + 1, F_YP, iy + 1)
                self_cols[iy] = self_cols[iy + 1] = [iy, iy + 1]
        node_rows = set(self_cols)
        reads = {c: set(r) for c, r in model.reads.items()}
        own = {c: [r for r in range(b, b + k) if r not in node_rows]
               for c, (b, k) in model.state_base.items()}

        # recorded slots of each kernel row: the node slots at its ports
        # (volume, wall compliance and mass only where the port gives the node one)
        rec, undo = [], []
        for cname in model.kernel_owner:
            slots, shared = set(), set()
            for _, i, capacitive in model.port_nodes.get(cname, []):
                b = model.nodes[i].w_base
                hydraulic = model.nodes[i].node.kind == HYDRAULIC
                slots.add(b + (Q_ if hydraulic else F_))
                if capacitive:
                    slots.update((b + V_, b + C_) if hydraulic else (b + M_,))
                shared.update((b + Q_, b + V_, b + C_) if hydraulic else (b + F_, b + M_))
            rec.append([(s, *slot_row[s]) for s in sorted(slots) if s in slot_row])
            # every slot a component may add to at its nodes (driven ones too: a
            # linkage's dynamics reads the force sums at the nodes it drives), so
            # that a component evaluated alone can take its part out first
            kept = {e[0] for e in rec[-1]}
            undo.append([(s, -1, F_MINUS, -1) for s in sorted(shared - kept)])

        # what each own equation reads (narrower than its component where declared)
        row_reads = {r: set(model.row_reads.get(r, reads[c])) for c, rows in own.items()
                     for r in rows}
        recording = {c for c, entries in zip(model.kernel_owner, rec) if entries}

        # columns read by one recorded component, one own equation or one node
        # equation must not share a group
        g = nx.Graph()
        g.add_nodes_from(range(n))
        cliques = ([sorted(reads[c]) for c in recording] + [sorted(r) for r in row_reads.values()]
                   + list(self_cols.values()))
        for cols in cliques:
            g.add_edges_from((a, c) for k, a in enumerate(cols) for c in cols[k + 1:])
        best = None
        for strategy in ("largest_first", "smallest_last", "DSATUR"):
            colour = nx.greedy_color(g, strategy=strategy)
            if best is None or max(colour.values(), default=-1) < max(best.values(), default=-1):
                best = colour
        ng = max(best.values(), default=-1) + 1
        groups = [sorted(j for j, c in best.items() if c == k) for k in range(ng)]
        self.groups = groups

        sec = {k: [] for k in _SECTIONS}
        sec["gptr"].append(0)
        sec["rptr"].append(0)
        for entries, extra in zip(rec, undo):
            for s, r, f, a in entries + extra:
                sec["rslot"].append(s)
                sec["rrow"].append(r)
                sec["rfac"].append(f)
                sec["raux"].append(a)
            sec["rptr"].append(len(sec["rslot"]))
        for key in ("aptr", "optr", "sptr", "kptr"):
            sec[key].append(0)
        owner_rows = {}
        for c, rows in own.items():
            owner_rows[c] = set().union(*(row_reads[r] for r in rows)) if rows else set()
        self.evaluated = []           # per group: the component rows evaluated again
        for G in groups:
            gs = set(G)
            sec["gcols"] += G
            sec["gptr"].append(len(sec["gcols"]))
            for k, cname in enumerate(model.kernel_owner):
                if rec[k]:
                    hit = reads[cname] & gs
                    assert len(hit) <= 1, "two columns of a group meet in one component"
                    if hit:
                        sec["ak"].append(k)
                        sec["acol"].append(hit.pop())
            sec["aptr"].append(len(sec["ak"]))
            for r, rr in row_reads.items():
                hit = rr & gs
                assert len(hit) <= 1, "two columns of a group meet in one equation"
                if hit:
                    sec["orow"].append(r)
                    sec["ocol"].append(hit.pop())
            sec["optr"].append(len(sec["orow"]))
            for r, cols in self_cols.items():
                hit = gs.intersection(cols)
                assert len(hit) <= 1, "two own columns of a node equation in one group"
                if hit:
                    sec["srow"].append(r)
                    sec["scol"].append(hit.pop())
            sec["sptr"].append(len(sec["srow"]))
            # a group's residual call evaluates again only the components that
            # read one of its columns (directly, through a signal or a driven
            # node); the others' parts of the shared slots are as they were
            again = [k for k, cname in enumerate(model.kernel_owner)
                     if not partial or (reads[cname] | owner_rows.get(cname, set())) & gs]
            self.evaluated.append(again)
            sec["krow"] += again
            sec["kptr"].append(len(sec["krow"]))
        head = [len(sec[k]) for k in _SECTIONS]
        self.packed = np.array(head + [v for k in _SECTIONS for v in sec[k]], np.int64)

    @property
    def n_groups(self) -> int:
        return len(self.groups)


def plan_for(model) -> Plan:
    """The model's Jacobian plan (built once per assembled model)."""
    plan = getattr(model, "_jacobian_plan", None)
    if plan is None:
        plan = model._jacobian_plan = Plan(model)
    return plan


@njit(cache=True)
def _section(plan, k):
    start = _NSEC
    for q in range(k):
        start += plan[q]
    return plan[start:start + plan[k]]


@njit(cache=True)
def fd_jacobian(t, y, yp, cj, JJ, w, scale, plan, fl, hyd, mech, sout, acc, kid, poff, ioff,
                P, I):
    """Dense ``JJ = dF/dy + cj dF/dy'`` at (t, y, y') by the grouped finite
    differences of :class:`Plan` (``plan`` = ``Plan.packed``)."""
    gptr, gcols = _section(plan, 0), _section(plan, 1)
    rptr, rslot, rrow, rfac, raux = (_section(plan, 2), _section(plan, 3), _section(plan, 4),
                                     _section(plan, 5), _section(plan, 6))
    aptr, ak, acol = _section(plan, 7), _section(plan, 8), _section(plan, 9)
    optr, orow, ocol = _section(plan, 10), _section(plan, 11), _section(plan, 12)
    sptr, srow, scol = _section(plan, 13), _section(plan, 14), _section(plan, 15)
    kptr, krow = _section(plan, 16), _section(plan, 17)
    n = y.shape[0]
    nrec = rslot.shape[0]
    r0 = np.empty(n)
    r1 = np.empty(n)
    rec0 = np.empty(nrec)
    rec1 = np.empty(nrec)
    fac = np.empty(nrec)
    residual_recording(t, y, yp, r0, w, fl, hyd, mech, sout, acc, kid, poff, ioff, P, I,
                       rptr, rslot, rec0)
    w0 = w.copy()
    for m in range(nrec):
        f = rfac[m]
        if rrow[m] < 0:
            fac[m] = 0.0                    # a slot kept only to take a part out
        elif f == F_MINUS:
            fac[m] = -1.0
        elif f == F_PLUS:
            fac[m] = 1.0
        elif f == F_COMPLIANCE_YP:
            fac[m] = compliance(fl, w[rslot[m] - V_]) * yp[raux[m]]
        else:
            fac[m] = yp[raux[m]]
    yy = y.copy()
    yyp = yp.copy()
    inc = np.empty(n)
    own_col = np.full(n, -1, np.int64)     # the node row's own column in this group
    rest = np.zeros(n)                      # dF of a node row not explained by other columns
    JJ[:, :] = 0.0
    for g in range(gptr.shape[0] - 1):
        for q in range(gptr[g], gptr[g + 1]):
            j = gcols[q]
            a = abs(y[j])
            h = 1.4901161193847656e-08 * (a if a > scale[j] else scale[j])
            if y[j] < 0.0:
                h = -h
            inc[j] = h
            yy[j] = y[j] + h
            yyp[j] = yp[j] + cj * h
        w[:] = w0
        residual_some(t, yy, yyp, r1, w, fl, hyd, mech, sout, acc, kid, poff, ioff, P, I,
                      krow[kptr[g]:kptr[g + 1]], rptr, rslot, rec0, rec1)
        for q in range(optr[g], optr[g + 1]):
            i = orow[q]
            JJ[i, ocol[q]] = (r1[i] - r0[i]) / inc[ocol[q]]
        for q in range(sptr[g], sptr[g + 1]):
            i = srow[q]
            own_col[i] = scol[q]
            rest[i] = r1[i] - r0[i]
        for q in range(aptr[g], aptr[g + 1]):
            k = ak[q]
            j = acol[q]
            for m in range(rptr[k], rptr[k + 1]):
                i = rrow[m]
                if i < 0:
                    continue                # not a Jacobian row
                if own_col[i] == j:
                    continue                # part of the node's own column below
                part = fac[m] * (rec1[m] - rec0[m])
                JJ[i, j] += part / inc[j]
                if own_col[i] >= 0:
                    rest[i] -= part
        for q in range(sptr[g], sptr[g + 1]):
            i = srow[q]
            JJ[i, scol[q]] += rest[i] / inc[scol[q]]
            own_col[i] = -1
        for q in range(gptr[g], gptr[g + 1]):
            j = gcols[q]
            yy[j] = y[j]
            yyp[j] = yp[j]


@njit(cache=True)
def plain_fd_jacobian(t, y, yp, cj, JJ, w, scale, fl, hyd, mech, sout, acc, kid, poff, ioff, P,
                      I):
    """Reference: one residual call per column (for the tests)."""
    n = y.shape[0]
    r0 = np.empty(n)
    r1 = np.empty(n)
    residual(t, y, yp, r0, w, fl, hyd, mech, sout, acc, kid, poff, ioff, P, I)
    yy = y.copy()
    yyp = yp.copy()
    for j in range(n):
        a = abs(y[j])
        h = 1.4901161193847656e-08 * (a if a > scale[j] else scale[j])
        if y[j] < 0.0:
            h = -h
        yy[j] = y[j] + h
        yyp[j] = yp[j] + cj * h
        residual(t, yy, yyp, r1, w, fl, hyd, mech, sout, acc, kid, poff, ioff, P, I)
        for i in range(n):
            JJ[i, j] = (r1[i] - r0[i]) / h
        yy[j] = y[j]
        yyp[j] = yp[j]

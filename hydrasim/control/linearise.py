"""Linear models of a circuit at an operating point, as python-control
state-space systems with named inputs, outputs and states.

The assembled DAE ``F(t, y, y', u) = 0`` (u: chosen scalar parameters, e.g.
a ``constant`` source's ``value`` or a ``force_source``'s ``force``) is
differentiated at ``(t0, y0, y0')`` by central differences::

    F_yp dy' + F_y dy + F_u du = 0

The states split into differential ones ``x`` (a column of ``F_yp`` that is
not zero) and algebraic ones ``z``. For an index-1 DAE the matrix
``M = [F_yp[:, x], F_y[:, z]]`` is regular and gives ``dx'`` and ``dz``::

    [dx'; dz] = -M^-1 (F_y[:, x] dx + F_u du)   ->   dx' = A dx + B du,  dz = Z_x dx + Z_u du

Outputs (any trace of the circuit: component outputs, port pressures, states)
are differentiated along consistent directions (``dy = (dx, dz)``,
``dy' = (dx', Z_x dx')``) to give ``C`` and ``D``.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np

from hydrasim.assembly import assemble
from hydrasim.errors import HydrasimError, suggest


@dataclass
class OperatingPoint:
    """Time [s], states and their derivatives (SI) of a circuit."""
    t: float
    y: np.ndarray
    yp: np.ndarray

    @classmethod
    def from_result(cls, result, t: float) -> "OperatingPoint":
        """The sample of ``result`` nearest to ``t``."""
        if result._y is None:
            raise HydrasimError("this result carries no states: linearise from a result of "
                                "hydrasim.simulate")
        k = int(np.argmin(np.abs(result.t - t)))
        return cls(float(result.t[k]), result._y[k].copy(), result._yp[k].copy())


def signal_name(name: str) -> str:
    """python-control reserves '.' for subsystem paths: ``cyl.p_cap`` is
    named ``cyl:p_cap`` in the linear system."""
    return name.replace(".", ":")


def _residual(model, op, y=None, yp=None):
    res = np.zeros(model.n)
    model.residual(op.t, op.y if y is None else y, op.yp if yp is None else yp, res)
    return res


def _with_param(circuit, ref: str, value: float):
    comp, _, name = ref.partition(".")
    c = copy.deepcopy(circuit)
    c.component(comp).values[name] = float(value)
    return assemble(c)


def _step(v: np.ndarray, scale: np.ndarray) -> np.ndarray:
    return 1e-6 * np.maximum(np.abs(v), scale)


def linearise(result, t: float, inputs: list[str], outputs: list[str], *,
              input_steps: dict | None = None):
    """``control.StateSpace`` of ``result``'s circuit at time ``t`` between
    ``inputs`` (``"component.parameter"``, scalar) and ``outputs`` (trace
    names); states named as the model's differential states, every name
    with ':' for '.' (:func:`signal_name`). See the module docstring for the
    method."""
    return linearise_model(result.model, OperatingPoint.from_result(result, t), inputs, outputs,
                           input_steps=input_steps)


def linearise_model(model, op: OperatingPoint, inputs: list[str], outputs: list[str], *,
                    input_steps: dict | None = None):
    """:func:`linearise` of an assembled ``model`` at the operating point
    ``op`` (consistent states and derivatives of that model)."""
    import control
    circuit = model.circuit
    index = model.trace_index()
    n = model.n
    scale = np.asarray(model.atol_scale, float)
    for ref in inputs:
        comp, dot, name = ref.partition(".")
        if not dot or comp not in circuit.components or name not in circuit.component(comp).values:
            raise HydrasimError(f"input {ref!r}: expected 'component.parameter' of this circuit")
        v = circuit.component(comp).values[name]
        if not np.isscalar(v):
            raise HydrasimError(f"input {ref!r} is a table, not a scalar parameter")
    for name in outputs:
        if name not in index:
            hint = suggest(name, list(index), n=5)
            raise HydrasimError(f"output {name!r} is not a trace of this circuit"
                                + (f"; {hint}" if hint else ""))
    # Jacobians of the residual
    hy, hyp = _step(op.y, scale), _step(op.yp, scale / 1e-3)
    Fy, Fyp = np.zeros((n, n)), np.zeros((n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = hy[j]
        Fy[:, j] = (_residual(model, op, op.y + e) - _residual(model, op, op.y - e)) / (2 * hy[j])
        e[j] = hyp[j]
        Fyp[:, j] = (_residual(model, op, None, op.yp + e)
                     - _residual(model, op, None, op.yp - e)) / (2 * hyp[j])
    m = len(inputs)
    Fu = np.zeros((n, m))
    du = np.zeros(m)
    shifted = []                              # the models at u +- du, for F_u and D
    for k, ref in enumerate(inputs):
        comp, _, name = ref.partition(".")
        u0 = float(circuit.component(comp).values[name])
        du[k] = (input_steps or {}).get(ref, 1e-6 * max(abs(u0), 1.0))
        up, dn = _with_param(circuit, ref, u0 + du[k]), _with_param(circuit, ref, u0 - du[k])
        shifted.append((up, dn))
        Fu[:, k] = (_residual(up, op) - _residual(dn, op)) / (2 * du[k])
    diff = np.flatnonzero(np.abs(Fyp).max(axis=0) > 0)
    alg = np.setdiff1d(np.arange(n), diff)
    M = np.column_stack([Fyp[:, diff], Fy[:, alg]])
    try:
        S = -np.linalg.solve(M, np.column_stack([Fy[:, diff], Fu]))
    except np.linalg.LinAlgError:
        raise HydrasimError(f"circuit {circuit.name!r} at t = {op.t:g} s: the algebraic "
                            "equations are singular here (not index 1); pick another time")
    nd = diff.size
    A, B = S[:nd, :nd], S[:nd, nd:]
    Zx, Zu = S[nd:, :nd], S[nd:, nd:]
    # outputs along consistent directions
    def observe(y, yp, mdl=model):
        w = mdl.observe(np.array([op.t]), y[None, :], yp[None, :])[0]
        out = np.empty(len(outputs))
        for i, name in enumerate(outputs):
            kind, col = index[name]
            out[i] = w[col] if kind == "w" else y[col]
        return out

    def direction(dx, dz, dxp):
        dy, dyp = np.zeros(n), np.zeros(n)
        dy[diff], dy[alg] = dx, dz
        dyp[diff], dyp[alg] = dxp, Zx @ dxp
        return dy, dyp

    C, D = np.zeros((len(outputs), nd)), np.zeros((len(outputs), m))
    for j in range(nd):
        h = hy[diff[j]]
        e = np.zeros(nd)
        e[j] = h
        dy, dyp = direction(e, Zx @ e, A @ e)
        C[:, j] = (observe(op.y + dy, op.yp + dyp) - observe(op.y - dy, op.yp - dyp)) / (2 * h)
    for k, (up, dn) in enumerate(shifted):
        e = np.zeros(m)
        e[k] = du[k]
        dy, dyp = direction(np.zeros(nd), Zu @ e, B @ e)
        D[:, k] = (observe(op.y + dy, op.yp + dyp, up) - observe(op.y - dy, op.yp - dyp, dn)) \
            / (2 * du[k])
    states = [signal_name(model.state_names[i]) for i in diff]
    return control.ss(A, B, C, D, inputs=[signal_name(x) for x in inputs],
                      outputs=[signal_name(x) for x in outputs], states=states,
                      name=f"{circuit.name}_at_{op.t:g}s".replace(".", "_"))  # no '.' allowed

"""The compiled residual: one numba function for every circuit.

All kernels of the library are listed here once; a circuit is a table of
(kernel id, parameter slice, index slice) rows, so no per-circuit
compilation is needed and the machine code is cached on disk.
"""
from __future__ import annotations

import numpy as np
from numba import carray, njit

from hydrasim.components.autodig import autodig_kernel
from hydrasim.components.boundaries import (flow_source_kernel, plug_kernel,
                                           pressure_source_kernel, tank_kernel)
from hydrasim.components.control import gain_kernel, integrator_kernel, pid_kernel, sum_kernel
from hydrasim.components.cylinders import cylinder_kernel
from hydrasim.components.lines import hose_kernel, volume_kernel
from hydrasim.components.linkages import linkage_dynamics_kernel, linkage_pose_kernel
from hydrasim.components.loads import (force_source_kernel, mass_kernel,
                                       rotational_friction_kernel, spring_damper_kernel)
from hydrasim.components.pumps import fixed_motor_kernel, fixed_pump_kernel
from hydrasim.components.soil import soil_kernel
from hydrasim.components.sensors import sensor_kernel
from hydrasim.components.sources import (chirp_kernel, constant_kernel, pulse_kernel, ramp_kernel,
                                         sine_kernel, step_kernel, table_kernel)
from hydrasim.components.valves import (check_valve_kernel, open_centre_kernel, orifice_kernel,
                                        relief_valve_kernel, servo_valve_kernel)
from hydrasim.fluid import compliance, physical_pressure
from hydrasim.pointers import f64_ptr, i64_ptr

#: kernel id = position in this tuple
KERNELS = (
    tank_kernel, pressure_source_kernel, flow_source_kernel,
    fixed_pump_kernel, fixed_motor_kernel,
    orifice_kernel, check_valve_kernel, relief_valve_kernel, servo_valve_kernel,
    open_centre_kernel,
    cylinder_kernel, volume_kernel, hose_kernel,
    mass_kernel, spring_damper_kernel, force_source_kernel, rotational_friction_kernel,
    pid_kernel, gain_kernel, sum_kernel, integrator_kernel,
    sensor_kernel,
    constant_kernel, step_kernel, ramp_kernel, sine_kernel, chirp_kernel, table_kernel,
    plug_kernel, pulse_kernel, linkage_pose_kernel, linkage_dynamics_kernel, soil_kernel,
    autodig_kernel,
)


def kernel_id(kernel) -> int:
    for i, k in enumerate(KERNELS):
        if k is kernel:
            return i
    raise KeyError(f"kernel {kernel} is not listed in hydrasim.assembly.dispatch.KERNELS")


@njit(cache=True)
def eval_components(t, y, yp, res, w, kid, poff, ioff, P, I, rptr, rslot, rec, rows, rec0):
    """The components' kernels in evaluation order: every row, or with
    ``rows`` not empty those rows only. With ``rptr`` not empty, ``rec[m]``
    also receives what component row ``k`` added to the shared slot
    ``rslot[m]`` (m in ``rptr[k]:rptr[k+1]``): the per-component parts of
    node flows, volumes and forces (for the Jacobian). With ``rec0`` not
    empty, ``w`` holds a whole evaluation whose parts ``rec0`` recorded: each
    row evaluated takes its old part out of the shared slots before its
    kernel adds the new one (the other rows' parts and outputs stay)."""
    record = rptr.shape[0] > 0
    undo = rec0.shape[0] > 0
    some = rows.shape[0] > 0
    p0 = np.int64(P.ctypes.data)
    i0 = np.int64(I.ctypes.data)
    for q in range(rows.shape[0] if some else kid.shape[0]):
        k = rows[q] if some else q
        if record:
            for m in range(rptr[k], rptr[k + 1]):
                if undo:
                    w[rslot[m]] -= rec0[m]
                rec[m] = w[rslot[m]]
        # the component's rows as views without a reference count (not slices:
        # hydrasim/pointers.py)
        p = carray(f64_ptr(p0 + 8 * poff[k]), (poff[k + 1] - poff[k],))
        i = carray(i64_ptr(i0 + 8 * ioff[k]), (ioff[k + 1] - ioff[k],))
        c = kid[k]
        if c == 0:
            tank_kernel(t, y, yp, res, w, p, i)
        elif c == 1:
            pressure_source_kernel(t, y, yp, res, w, p, i)
        elif c == 2:
            flow_source_kernel(t, y, yp, res, w, p, i)
        elif c == 3:
            fixed_pump_kernel(t, y, yp, res, w, p, i)
        elif c == 4:
            fixed_motor_kernel(t, y, yp, res, w, p, i)
        elif c == 5:
            orifice_kernel(t, y, yp, res, w, p, i)
        elif c == 6:
            check_valve_kernel(t, y, yp, res, w, p, i)
        elif c == 7:
            relief_valve_kernel(t, y, yp, res, w, p, i)
        elif c == 8:
            servo_valve_kernel(t, y, yp, res, w, p, i)
        elif c == 9:
            open_centre_kernel(t, y, yp, res, w, p, i)
        elif c == 10:
            cylinder_kernel(t, y, yp, res, w, p, i)
        elif c == 11:
            volume_kernel(t, y, yp, res, w, p, i)
        elif c == 12:
            hose_kernel(t, y, yp, res, w, p, i)
        elif c == 13:
            mass_kernel(t, y, yp, res, w, p, i)
        elif c == 14:
            spring_damper_kernel(t, y, yp, res, w, p, i)
        elif c == 15:
            force_source_kernel(t, y, yp, res, w, p, i)
        elif c == 16:
            rotational_friction_kernel(t, y, yp, res, w, p, i)
        elif c == 17:
            pid_kernel(t, y, yp, res, w, p, i)
        elif c == 18:
            gain_kernel(t, y, yp, res, w, p, i)
        elif c == 19:
            sum_kernel(t, y, yp, res, w, p, i)
        elif c == 20:
            integrator_kernel(t, y, yp, res, w, p, i)
        elif c == 21:
            sensor_kernel(t, y, yp, res, w, p, i)
        elif c == 22:
            constant_kernel(t, y, yp, res, w, p, i)
        elif c == 23:
            step_kernel(t, y, yp, res, w, p, i)
        elif c == 24:
            ramp_kernel(t, y, yp, res, w, p, i)
        elif c == 25:
            sine_kernel(t, y, yp, res, w, p, i)
        elif c == 26:
            chirp_kernel(t, y, yp, res, w, p, i)
        elif c == 27:
            table_kernel(t, y, yp, res, w, p, i)
        elif c == 28:
            plug_kernel(t, y, yp, res, w, p, i)
        elif c == 29:
            pulse_kernel(t, y, yp, res, w, p, i)
        elif c == 30:
            linkage_pose_kernel(t, y, yp, res, w, p, i)
        elif c == 31:
            linkage_dynamics_kernel(t, y, yp, res, w, p, i)
        elif c == 32:
            soil_kernel(t, y, yp, res, w, p, i)
        elif c == 33:
            autodig_kernel(t, y, yp, res, w, p, i)
        if record:
            for m in range(rptr[k], rptr[k + 1]):
                rec[m] = w[rslot[m]] - rec[m]


# node kinds
DRIVEN, CAPACITIVE, ALGEBRAIC = 0, 1, 2


@njit(cache=True)
def residual(t, y, yp, res, w, fl, hyd, mech, sout, acc, kid, poff, ioff, P, I):
    """F(t, y, y') of the whole circuit into ``res``; fills the work vector ``w``.

    ``hyd`` rows: (w base, y index, kind) of hydraulic nodes; ``mech`` rows the
    same for mechanical nodes (y index of x; v follows); ``sout`` rows (w slot,
    y index): signals that are a state; ``acc`` rows (w flow slot, y index or
    -1, w output slot): boundary flows reported and integrated at the end."""
    _node_values(y, w, fl, hyd, mech, sout)
    none = kid[:0]                      # no recording, every row
    eval_components(t, y, yp, res, w, kid, poff, ioff, P, I, none, none, res, none, res[:0])
    _node_rows(y, yp, res, w, fl, hyd, mech, acc)


@njit(cache=True)
def residual_recording(t, y, yp, res, w, fl, hyd, mech, sout, acc, kid, poff, ioff, P, I,
                       rptr, rslot, rec):
    """:func:`residual`, recording the components' parts of shared slots
    (see :func:`eval_components`)."""
    _node_values(y, w, fl, hyd, mech, sout)
    eval_components(t, y, yp, res, w, kid, poff, ioff, P, I, rptr, rslot, rec, kid[:0], rec[:0])
    _node_rows(y, yp, res, w, fl, hyd, mech, acc)


@njit(cache=True)
def residual_some(t, y, yp, res, w, fl, hyd, mech, sout, acc, kid, poff, ioff, P, I, rows,
                  rptr, rslot, rec0, rec):
    """:func:`residual` with only the component rows ``rows`` evaluated
    again (see :func:`eval_components`; ``w`` holds a whole evaluation, whose
    node values are set to those of ``y`` first): the node rows and these
    components' own rows of ``res`` are F(t, y, y'), the others are left as
    they were."""
    set_node_values(y, w, fl, hyd, mech, sout)
    eval_components(t, y, yp, res, w, kid, poff, ioff, P, I, rptr, rslot, rec, rows, rec0)
    _node_rows(y, yp, res, w, fl, hyd, mech, acc)


@njit(cache=True)
def _node_values(y, w, fl, hyd, mech, sout):
    """Clear the work vector; node pressures, positions, velocities and state
    signals from the state vector."""
    w[:] = 0.0
    set_node_values(y, w, fl, hyd, mech, sout)


@njit(cache=True)
def set_node_values(y, w, fl, hyd, mech, sout):
    """Node pressures, positions, velocities and state signals from the state
    vector into the work vector (its other slots as they are)."""
    for k in range(sout.shape[0]):
        w[sout[k, 0]] = y[sout[k, 1]]
    for k in range(hyd.shape[0]):
        b = hyd[k, 0]
        iy = hyd[k, 1]
        kind = hyd[k, 2]
        if kind == CAPACITIVE:
            w[b] = physical_pressure(fl, y[iy])
        elif kind == ALGEBRAIC:
            w[b] = y[iy]
    for k in range(mech.shape[0]):
        b = mech[k, 0]
        iy = mech[k, 1]
        if mech[k, 2] != DRIVEN:
            w[b] = y[iy]
            w[b + 1] = y[iy + 1]


@njit(cache=True)
def _node_rows(y, yp, res, w, fl, hyd, mech, acc):
    """Boundary flows, then the node equations (volume and force balances)."""
    for k in range(acc.shape[0]):
        q = w[acc[k, 0]]
        w[acc[k, 2]] = q
        if acc[k, 1] >= 0:
            res[acc[k, 1]] = yp[acc[k, 1]] - q
    for k in range(hyd.shape[0]):
        b = hyd[k, 0]
        iy = hyd[k, 1]
        kind = hyd[k, 2]
        if kind == CAPACITIVE:
            cap = w[b + 2] * compliance(fl, w[b]) + w[b + 3]
            res[iy] = cap * yp[iy] - w[b + 1]
        elif kind == ALGEBRAIC:
            res[iy] = w[b + 1]
    for k in range(mech.shape[0]):
        b = mech[k, 0]
        iy = mech[k, 1]
        kind = mech[k, 2]
        if kind == CAPACITIVE:
            res[iy] = yp[iy] - y[iy + 1]
            res[iy + 1] = w[b + 3] * yp[iy + 1] - w[b + 2]
        elif kind == ALGEBRAIC:
            res[iy] = yp[iy] - y[iy + 1]
            res[iy + 1] = w[b + 2]


@njit(cache=True)
def observe(ts, ys, yps, nw, fl, hyd, mech, sout, acc, kid, poff, ioff, P, I):
    """Work vectors at the saved points: one row of w per time."""
    n = ts.shape[0]
    out = np.empty((n, nw))
    res = np.empty(ys.shape[1])
    w = np.empty(nw)
    for k in range(n):
        residual(ts[k], ys[k], yps[k], res, w, fl, hyd, mech, sout, acc, kid, poff, ioff, P, I)
        out[k, :] = w
    return out

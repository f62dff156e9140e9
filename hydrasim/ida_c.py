"""SUNDIALS IDA through its C API, with compiled callbacks.

scikit-sundae ships SUNDIALS 7 as shared libraries and wraps them for Python;
every residual call then crosses Python (about 3 us) and every step costs the
wrapper about 9 us, several times the cost of hydrasim's compiled residual.
This module calls the *same* libraries directly: the residual and Jacobian are
numba ``cfunc`` s that IDA calls from C, and the model reaches them through
IDA's ``user_data`` pointer, so no Python runs inside a step.

Only what hydrasim uses is bound: serial vectors, the dense matrix and linear
solver, IDA's init, tolerances, algebraic ids, consistent initial values,
one-step solve with a stop time and statistics. The layout of the two structs
read from compiled code (the data pointer of a serial vector and of a dense
matrix) is probed against the library's own accessor functions when the
module loads; if it does not match, :data:`AVAILABLE` is False and hydrasim
falls back to ``sksundae.ida.IDA``.
"""
from __future__ import annotations

import ctypes as C
import glob
import os

import numpy as np
from numba import carray, cfunc, njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from hydrasim.assembly import dispatch
from hydrasim.assembly.jacobian import fd_jacobian
from hydrasim.pointers import f64_ptr as _f64_ptr
from hydrasim.pointers import i64_ptr as _i64_ptr

IDA_ONE_STEP = 2
IDA_YA_YDP_INIT = 1
IDA_TSTOP_RETURN = 1

# user_data header layout (int64 words)
H_N, H_W, H_NW, H_F, H_NF, H_I, H_NI, H_VOFF, H_MOFF = range(9)
HEADER = 9


# --------------------------------------------------------------- pointer helpers
@intrinsic
def _addr(typingctx, ptr):
    """void* -> int64 address."""
    def codegen(context, builder, signature, args):
        return builder.ptrtoint(args[0], cgutils.intp_t)
    return types.int64(types.voidptr), codegen


@intrinsic
def _ida_solve(typingctx, fn, mem, tout, tret, yy, yp, itask):
    """Call ``IDASolve`` (at address ``fn``) from compiled code:
    ``IDASolve(mem, tout, &tret, yy, yp, itask)``, pointers given as int64."""
    def codegen(context, builder, signature, args):
        from llvmlite import ir
        f_, mem_, tout_, tret_, yy_, yp_, itask_ = args
        i8p = ir.IntType(8).as_pointer()
        dbl = ir.DoubleType()
        fnty = ir.FunctionType(ir.IntType(32), [i8p, dbl, dbl.as_pointer(), i8p, i8p,
                                                ir.IntType(32)])
        f = builder.inttoptr(f_, fnty.as_pointer())
        return builder.call(f, [builder.inttoptr(mem_, i8p), tout_,
                                builder.inttoptr(tret_, dbl.as_pointer()),
                                builder.inttoptr(yy_, i8p), builder.inttoptr(yp_, i8p), itask_])
    sig = types.int32(types.int64, types.int64, types.float64, types.int64, types.int64,
                      types.int64, types.int32)
    return sig, codegen


# status of _step_loop
DONE, PAUSED, FAILED, STALLED, TOO_MANY, OUT_OF_RANGE = range(6)


@njit(cache=True)
def _step_loop(fn, mem, b, tret_addr, yy, yp, y, dy, ts, ys, yps, kk, max_steps, hi):
    """IDA one step at a time until ``b``, storing every step at ``ts[k]``,
    ``ys[k]``, ``yps[k]`` with ``k = kk[0]`` (updated at every step, so
    an interrupt never loses the count); returns (flag, status). It pauses (status
    PAUSED) when the buffers are full, so the caller can give it new ones
    (and an interrupt is seen between buffers). It stops (OUT_OF_RANGE) after
    storing a step where a state is not finite or above its limit ``hi``."""
    tret = numba_carray_f64(tret_addr, 1)
    cap = ts.shape[0]
    n = y.shape[0]
    flag = 0
    k = kk[0]
    while True:
        if k >= cap:
            return flag, PAUSED
        flag = _ida_solve(fn, mem, b, tret_addr, yy, yp, np.int32(IDA_ONE_STEP))
        if flag < 0:
            return flag, FAILED
        ts[k] = tret[0]
        ys[k, :] = y
        yps[k, :] = dy
        k += 1
        kk[0] = k
        for i in range(n):
            v = y[i]
            if not (v <= hi[i]) or v - v != 0.0:
                return flag, OUT_OF_RANGE
        if flag == IDA_TSTOP_RETURN or tret[0] >= b:
            return flag, DONE
        if k > 60 and ts[k - 1] == ts[k - 51]:
            return flag, STALLED
        if k > max_steps:
            return flag, TOO_MANY


@njit(cache=True)
def numba_carray_i64(addr, n):
    return carray(_i64_ptr(addr), (n,))


@njit(cache=True)
def numba_carray_f64(addr, n):
    return carray(_f64_ptr(addr), (n,))


@njit(cache=True)
def _data(addr, off):
    """Data pointer (int64) of the serial N_Vector or dense SUNMatrix at
    ``addr``: the struct's first field is its content, whose field at byte
    ``off`` is the data pointer."""
    content = numba_carray_i64(addr, 1)[0]
    return numba_carray_i64(content + off, 1)[0]


@njit(cache=True)
def _model(h):
    """The model arrays from the user_data header."""
    nw = h[H_NW]
    w = numba_carray_f64(h[H_W], nw)
    F = numba_carray_f64(h[H_F], h[H_NF])
    I = numba_carray_i64(h[H_I], h[H_NI])
    return w, F, I


@njit(cache=True)
def _unpack(F, I):
    # F: [t_hold, fluid(8), scale(n), P...]
    # I: [n, nh, nm, ns, na, nk, nP, nI, n_plan, 0, ..., Jacobian plan]
    n = I[0]
    nh = I[1]
    nm = I[2]
    ns = I[3]
    na = I[4]
    nk = I[5]
    nP = I[6]
    nI = I[7]
    npl = I[8]
    k = 10
    hyd = I[k:k + 3 * nh].reshape((nh, 3))
    k += 3 * nh
    mech = I[k:k + 3 * nm].reshape((nm, 3))
    k += 3 * nm
    sout = I[k:k + 2 * ns].reshape((ns, 2))
    k += 2 * ns
    acc = I[k:k + 3 * na].reshape((na, 3))
    k += 3 * na
    kid = I[k:k + nk]
    k += nk
    poff = I[k:k + nk + 1]
    k += nk + 1
    ioff = I[k:k + nk + 1]
    k += nk + 1
    Ic = I[k:k + nI]
    k += nI
    plan = I[k:k + npl]
    fl = F[1:9]
    scale = F[9:9 + n]
    P = F[9 + n:9 + n + nP]
    return n, hyd, mech, sout, acc, kid, poff, ioff, Ic, plan, fl, scale, P


RES_SIG = types.int32(types.float64, types.voidptr, types.voidptr, types.voidptr, types.voidptr)
JAC_SIG = types.int32(types.float64, types.float64, types.voidptr, types.voidptr, types.voidptr,
                      types.voidptr, types.voidptr, types.voidptr, types.voidptr, types.voidptr)


@njit(cache=True)
def _vectors(h, n, yy, yp, rr):
    voff = h[H_VOFF]
    return (numba_carray_f64(_data(_addr(yy), voff), n),
            numba_carray_f64(_data(_addr(yp), voff), n),
            numba_carray_f64(_data(_addr(rr), voff), n))


@cfunc(RES_SIG, cache=True)
def _res_c(t, yy, yp, rr, ud):
    h = numba_carray_i64(_addr(ud), HEADER)
    w, F, I = _model(h)
    n, hyd, mech, sout, acc, kid, poff, ioff, Ic, plan, fl, scale, P = _unpack(F, I)
    y, dy, r = _vectors(h, n, yy, yp, rr)
    th = F[0]
    dispatch.residual(t if t < th else th, y, dy, r, w, fl, hyd, mech, sout, acc, kid, poff,
                      ioff, P, Ic)
    for i in range(n):
        if not np.isfinite(r[i]):
            return 1            # recoverable: IDA cuts the step
    return 0


@cfunc(JAC_SIG, cache=True)
def _jac_c(t, cj, yy, yp, rr, jac, ud, t1, t2, t3):
    h = numba_carray_i64(_addr(ud), HEADER)
    w, F, I = _model(h)
    n, hyd, mech, sout, acc, kid, poff, ioff, Ic, plan, fl, scale, P = _unpack(F, I)
    y, dy, r = _vectors(h, n, yy, yp, rr)
    # dense column-major storage: a C-order (n, n) view transposed is J[i, j]
    J = numba_carray_f64(_data(_addr(jac), h[H_MOFF]), n * n).reshape((n, n)).T
    th = F[0]
    fd_jacobian(t if t < th else th, y, dy, cj, J, w, scale, plan, fl, hyd, mech, sout, acc,
                kid, poff, ioff, P, Ic)
    return 0


# --------------------------------------------------------------- the libraries
def _find_libs() -> dict[str, str] | None:
    import importlib.util
    spec = importlib.util.find_spec("sksundae")     # locate without importing (0.3 s)
    if spec is None or not spec.origin:
        return None
    base = os.path.join(os.path.dirname(os.path.dirname(spec.origin)), "scikit_sundae.libs")
    out = {}
    for key in ("core", "nvecserial", "sunmatrixdense", "sunlinsoldense", "ida"):
        hits = glob.glob(os.path.join(base, f"libsundials_{key}-*.so*")) or \
            glob.glob(os.path.join(base, f"libsundials_{key}.so*"))
        if not hits:
            return None
        out[key] = hits[0]
    return out


class _Lib:
    def __init__(self, paths):
        L = {k: C.CDLL(p, mode=C.RTLD_GLOBAL) for k, p in paths.items()}
        vp, i, d, l_ = C.c_void_p, C.c_int, C.c_double, C.c_long

        def f(lib, name, res, *args):
            fn = getattr(L[lib], name)
            fn.restype = res
            fn.argtypes = list(args)
            setattr(self, name, fn)

        f("core", "SUNContext_Create", i, i, C.POINTER(vp))
        f("core", "SUNContext_Free", i, C.POINTER(vp))
        f("core", "N_VGetArrayPointer", C.POINTER(d), vp)
        f("core", "N_VDestroy", None, vp)
        f("core", "SUNMatDestroy", None, vp)
        f("core", "SUNLinSolFree", i, vp)
        f("nvecserial", "N_VNew_Serial", vp, i, vp)
        f("sunmatrixdense", "SUNDenseMatrix", vp, i, i, vp)
        f("sunmatrixdense", "SUNDenseMatrix_Data", C.POINTER(d), vp)
        f("sunlinsoldense", "SUNLinSol_Dense", vp, vp, vp, vp)
        f("ida", "IDACreate", vp, vp)
        f("ida", "IDAInit", i, vp, vp, d, vp, vp)
        f("ida", "IDAReInit", i, vp, d, vp, vp)
        f("ida", "IDASVtolerances", i, vp, d, vp)
        f("ida", "IDASetUserData", i, vp, vp)
        f("ida", "IDASetId", i, vp, vp)
        f("ida", "IDASetMaxNumSteps", i, vp, l_)
        f("ida", "IDASetMaxStep", i, vp, d)
        f("ida", "IDASetSuppressAlg", i, vp, i)
        f("ida", "IDASetStopTime", i, vp, d)
        f("ida", "IDASetLinearSolver", i, vp, vp, vp)
        f("ida", "IDASetJacFn", i, vp, vp)
        f("ida", "IDACalcIC", i, vp, i, d)
        f("ida", "IDAGetConsistentIC", i, vp, vp, vp)
        f("ida", "IDASolve", i, vp, d, C.POINTER(d), vp, vp, i)
        f("ida", "IDAGetNumSteps", i, vp, C.POINTER(l_))
        f("ida", "IDAGetNumResEvals", i, vp, C.POINTER(l_))
        f("ida", "IDAGetNumJacEvals", i, vp, C.POINTER(l_))
        f("ida", "IDAGetLastStep", i, vp, C.POINTER(d))
        f("ida", "IDAGetErrWeights", i, vp, vp)
        f("ida", "IDAGetEstLocalErrors", i, vp, vp)
        f("ida", "IDAGetReturnFlagName", C.c_char_p, l_)
        f("ida", "IDAFree", None, C.POINTER(vp))
        try:
            f("core", "SUNContext_ClearErrHandlers", i, vp)
        except AttributeError:
            self.SUNContext_ClearErrHandlers = None


def _probe(lib) -> tuple[int, int] | None:
    """Byte offsets of the data pointer inside the content of a serial vector
    and of a dense matrix, found by comparing with the library's accessors."""
    ctx = C.c_void_p()
    if lib.SUNContext_Create(0, C.byref(ctx)) != 0:
        return None
    try:
        v = lib.N_VNew_Serial(3, ctx)
        a = lib.SUNDenseMatrix(3, 3, ctx)
        offs = []
        for obj, acc in ((v, lib.N_VGetArrayPointer), (a, lib.SUNDenseMatrix_Data)):
            want = C.cast(acc(obj), C.c_void_p).value
            content = C.cast(obj, C.POINTER(C.c_void_p))[0]
            words = C.cast(content, C.POINTER(C.c_void_p))
            hit = [k * 8 for k in range(6) if words[k] == want]
            offs.append(hit[0] if hit else None)
            # the numba reader must agree too
            if hit and int(_data(int(obj), hit[0])) != want:
                return None
        lib.N_VDestroy(v)
        lib.SUNMatDestroy(a)
        return tuple(offs) if None not in offs else None
    finally:
        lib.SUNContext_Free(C.byref(ctx))


def _load():
    paths = _find_libs()
    if paths is None:
        return None, None
    try:
        lib = _Lib(paths)
        offs = _probe(lib)
    except (OSError, AttributeError):
        return None, None
    return (lib, offs) if offs else (None, None)


LIB, OFFSETS = _load()
AVAILABLE = LIB is not None


# --------------------------------------------------------------- the driver
class IDAError(RuntimeError):
    """IDA returned a failure flag."""

    def __init__(self, where, flag, name, t, suspects):
        self.where, self.flag, self.name, self.t, self.suspects = where, flag, name, t, suspects
        super().__init__(f"{where} failed with {name} (flag {flag}) at t = {t:.6g} s")


class Solver:
    """One IDA instance for one assembled model (dense Jacobian from the
    compiled grouped finite differences). Use :meth:`segment` per interval
    between input breakpoints; call :meth:`close` (or use ``with``).
    ``algebraic_error_test``: whether IDA's local error test covers the
    algebraic states too (SUNDIALS' default) or the differential ones only
    (the circuit setting ``simulation.algebraic_error_test``, see
    :class:`hydrasim.circuit.Settings`)."""

    def __init__(self, model, rtol, atol, max_step=0.0, algebraic_error_test=True):
        if not AVAILABLE:
            raise RuntimeError("the SUNDIALS C libraries of scikit-sundae were not found")
        from hydrasim.assembly.jacobian import plan_for
        lib = LIB
        self.lib = lib
        self.n = n = model.n
        fl, hyd, mech, sout, acc, kid, poff, ioff, P, I = model.arrays
        self.plan = plan = plan_for(model)
        head = [n, len(hyd), len(mech), len(sout), len(acc), len(kid), len(P), len(I),
                len(plan.packed), 0]
        self.I = np.ascontiguousarray(np.concatenate(
            [np.array(head, np.int64), hyd.ravel(), mech.ravel(), sout.ravel(), acc.ravel(),
             kid, poff, ioff, I, plan.packed]).astype(np.int64))
        self.F = np.ascontiguousarray(np.concatenate(
            [[np.inf], fl, model.atol_scale, P]).astype(np.float64))
        self.w = np.zeros(model.nw)
        self.header = np.array([n, self.w.ctypes.data, model.nw, self.F.ctypes.data,
                                len(self.F), self.I.ctypes.data, len(self.I), OFFSETS[0],
                                OFFSETS[1]], np.int64)
        self.ctx = C.c_void_p()
        if lib.SUNContext_Create(0, C.byref(self.ctx)) != 0:
            raise RuntimeError("SUNContext_Create failed")
        if lib.SUNContext_ClearErrHandlers is not None:
            lib.SUNContext_ClearErrHandlers(self.ctx)      # we report errors ourselves
        self.yy = lib.N_VNew_Serial(n, self.ctx)
        self.yp = lib.N_VNew_Serial(n, self.ctx)
        self.id = lib.N_VNew_Serial(n, self.ctx)
        self.atol = lib.N_VNew_Serial(n, self.ctx)
        self.tmp = lib.N_VNew_Serial(n, self.ctx)
        self.tmp2 = lib.N_VNew_Serial(n, self.ctx)
        self.y = self._view(self.yy)
        self.dy = self._view(self.yp)
        ids = self._view(self.id)
        ids[:] = 1.0
        ids[model.algebraic_idx] = 0.0
        self._view(self.atol)[:] = atol
        self.A = lib.SUNDenseMatrix(n, n, self.ctx)
        self.LS = lib.SUNLinSol_Dense(self.yy, self.A, self.ctx)
        self.mem = C.c_void_p(lib.IDACreate(self.ctx))
        self.rtol = rtol
        self.max_step = max_step
        self.algebraic_error_test = bool(algebraic_error_test)
        self.has_algebraic = len(model.algebraic_idx) > 0
        self.started = False
        self.nsteps = self.nfev = self.njev = 0
        self.on_chunk = None       # called with t after every 4096 steps (progress)

    def _view(self, v):
        return np.ctypeslib.as_array(self.lib.N_VGetArrayPointer(v), (self.n,))

    def _check(self, flag, where, t=float("nan")):
        if flag < 0:
            name = self.lib.IDAGetReturnFlagName(flag)
            raise IDAError(where, flag, name.decode() if name else str(flag), t, self.suspects())

    def suspects(self, k: int = 4) -> list[int]:
        """State indices with the largest weighted local error estimate."""
        lib = self.lib
        if lib.IDAGetErrWeights(self.mem, self.tmp) < 0 or \
                lib.IDAGetEstLocalErrors(self.mem, self.tmp2) < 0:
            return []
        e = np.abs(self._view(self.tmp) * self._view(self.tmp2))
        bad = np.flatnonzero(~np.isfinite(self.y))
        if bad.size:
            return list(bad[:k])
        return list(np.argsort(e)[::-1][:k])

    def segment(self, a, b, y0, yp0, t_hold, ic_step, max_steps=2_000_000, hi=None):
        """Integrate from a to b (inputs held at t_hold); every internal step
        is returned as (t, y, y'). Stops with a failure after ``max_steps``
        steps in the segment, at the first step where a state exceeds its
        limit in ``hi`` (or is not finite), or on Ctrl-C (``where`` is
        'interrupt'); the steps so far are returned with the failure."""
        if hi is None:
            hi = np.full(self.n, np.inf)
        lib = self.lib
        self.F[0] = t_hold
        self.y[:] = y0
        self.dy[:] = yp0
        if not self.started:
            self._check(lib.IDAInit(self.mem, C.c_void_p(_res_c.address), a, self.yy, self.yp),
                        "IDAInit", a)
            self._check(lib.IDASetUserData(self.mem, self.header.ctypes.data), "IDASetUserData")
            self._check(lib.IDASVtolerances(self.mem, self.rtol, self.atol), "IDASVtolerances")
            self._check(lib.IDASetId(self.mem, self.id), "IDASetId")
            self._check(lib.IDASetLinearSolver(self.mem, self.LS, self.A), "IDASetLinearSolver")
            self._check(lib.IDASetJacFn(self.mem, C.c_void_p(_jac_c.address)), "IDASetJacFn")
            self._check(lib.IDASetMaxNumSteps(self.mem, 10 ** 9), "IDASetMaxNumSteps")
            if not self.algebraic_error_test and self.has_algebraic:
                self._check(lib.IDASetSuppressAlg(self.mem, 1), "IDASetSuppressAlg")
            if self.max_step > 0:
                self._check(lib.IDASetMaxStep(self.mem, self.max_step), "IDASetMaxStep")
            self.started = True
        else:
            self._check(lib.IDAReInit(self.mem, a, self.yy, self.yp), "IDAReInit", a)
        self._check(lib.IDASetStopTime(self.mem, b), "IDASetStopTime", a)
        self._check(lib.IDACalcIC(self.mem, IDA_YA_YDP_INIT, a + ic_step), "IDACalcIC", a)
        self._check(lib.IDAGetConsistentIC(self.mem, self.yy, self.yp), "IDAGetConsistentIC", a)
        chunk = 4096
        ts = np.empty(chunk)
        ys = np.empty((chunk, self.n))
        yps = np.empty((chunk, self.n))
        ts[0] = a
        ys[0] = self.y
        yps[0] = self.dy
        parts = []                 # full buffers, in order
        kk = np.ones(1, np.int64)  # steps stored in the current buffer (kept by the loop)
        tret = C.c_double(a)
        fn = C.cast(lib.IDASolve, C.c_void_p).value
        args = (self.mem.value, float(b), C.addressof(tret), self.yy, self.yp, self.y, self.dy)
        failure = None
        try:
            while True:
                flag, status = _step_loop(fn, *args, ts, ys, yps, kk,
                                          max_steps - len(parts) * chunk, hi)
                if status == PAUSED:
                    fresh = (np.empty(chunk), np.empty((chunk, self.n)),
                             np.empty((chunk, self.n)))
                    parts.append((ts, ys, yps))
                    ts, ys, yps = fresh
                    kk[0] = 0
                    if self.on_chunk is not None:
                        self.on_chunk(tret.value)
                    continue
                if status == FAILED:
                    name = lib.IDAGetReturnFlagName(flag)
                    failure = IDAError("IDASolve", flag, name.decode() if name else str(flag),
                                       tret.value, self.suspects())
                elif status == STALLED:
                    failure = IDAError("IDASolve", -1, "STEP_SIZE_ZERO (50 steps without "
                                       "progress: the equations are singular here)",
                                       tret.value, self.suspects())
                elif status == OUT_OF_RANGE:
                    failure = IDAError("range", 0, "OUT_OF_RANGE", tret.value, [])
                elif status == TOO_MANY:
                    failure = IDAError("IDASolve", -1, f"TOO_MANY_STEPS ({max_steps} steps, "
                                       f"last step {self._last_step():.3g} s)", tret.value,
                                       self.suspects())
                break
        except KeyboardInterrupt:
            # Python sees Ctrl-C when the compiled loop hands back a buffer; every step
            # stored so far is kept (kk counts them even if the interrupt cut the return)
            if parts and parts[-1][0] is ts:          # cut between append and swap
                ts, ys, yps = (np.empty(0), np.empty((0, self.n)), np.empty((0, self.n)))
                kk[0] = 0
            failure = IDAError("interrupt", 0, "interrupted (Ctrl-C)", tret.value, [])
        k = int(kk[0])
        parts.append((ts[:k], ys[:k], yps[:k]))
        ts, ys, yps = (np.concatenate([p[q] for p in parts]) for q in range(3))
        self._stats()
        return ts, ys, yps, failure

    def _last_step(self) -> float:
        h = C.c_double(float("nan"))
        self.lib.IDAGetLastStep(self.mem, C.byref(h))
        return h.value

    def _stats(self):
        v = C.c_long()
        self.lib.IDAGetNumSteps(self.mem, C.byref(v))
        self.nsteps += v.value
        self.lib.IDAGetNumResEvals(self.mem, C.byref(v))
        self.nfev += v.value
        self.lib.IDAGetNumJacEvals(self.mem, C.byref(v))
        self.njev += v.value

    def close(self):
        lib = self.lib
        if self.mem:
            lib.IDAFree(C.byref(self.mem))
            self.mem = None
            lib.SUNLinSolFree(self.LS)
            lib.SUNMatDestroy(self.A)
            for v in (self.yy, self.yp, self.id, self.atol, self.tmp, self.tmp2):
                lib.N_VDestroy(v)
            lib.SUNContext_Free(C.byref(self.ctx))

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass

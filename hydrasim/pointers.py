"""Arrays over raw memory in compiled code: an int64 address as a typed
pointer, for ``numba.carray``.

A numba array made this way carries no reference count. The residual takes
each component's parameter and index rows so (a slice of the packed numpy
arrays cost a count up and down and the slice's bounds arithmetic: 24 ns a
component in a compiled loop, a quarter of the excavator's residual there;
inside IDA's callbacks, whose arrays already carry no count, a run gained
4 %), and IDA's callbacks reach SUNDIALS' vectors and matrices so
(:mod:`hydrasim.ida_c`). Such a view must not outlive the array
or the memory it points into.
"""
from __future__ import annotations

from numba import types
from numba.extending import intrinsic


def _pointer_intrinsic(dtype):
    """An intrinsic turning an int64 address into a ``dtype*`` (for carray)."""
    ptr = types.CPointer(dtype)

    @intrinsic
    def as_ptr(typingctx, addr):
        def codegen(context, builder, signature, args):
            return builder.inttoptr(args[0], context.get_value_type(ptr))
        return ptr(types.int64), codegen
    return as_ptr


f64_ptr = _pointer_intrinsic(types.float64)
i64_ptr = _pointer_intrinsic(types.int64)

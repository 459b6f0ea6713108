"""Calls from compiled kernels into generated model functions through their addresses.

Every generated function (see :mod:`sdrekit.model.numba_codegen`) is a C callable
``void f(double *x, double *u, double *p, double *out)``. Kernels receive its address as an
integer, so one compiled kernel serves every model: a new model compiles only its own small
functions, never the Riccati solvers again.
"""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.extending import intrinsic


@intrinsic
def call_model(typingctx, address, x, u, p, out):
    """``f(x, u, p, out)`` for the generated function at ``address`` (int64); the arrays must be
    C-contiguous float64."""
    for arr in (x, u, p, out):
        if not (isinstance(arr, types.Array) and arr.dtype == types.float64
                and arr.layout == "C"):
            return None
    if not isinstance(address, types.Integer):
        return None
    sig = types.void(address, x, u, p, out)

    def codegen(context, builder, signature, args):
        dptr = ir.DoubleType().as_pointer()
        fnty = ir.FunctionType(ir.VoidType(), [dptr] * 4)
        fn = builder.inttoptr(args[0], fnty.as_pointer())
        data = [context.make_array(ty)(context, builder, val).data
                for ty, val in zip(signature.args[1:], args[1:], strict=True)]
        builder.call(fn, data)
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def call_solver(typingctx, address, ws, iws):
    """``int64 f(double *ws, int64 *iws)`` for the compiled solver at ``address`` (int64), on
    C-contiguous float64 / int64 workspace arrays (see :mod:`sdrekit._jit.core`)."""
    if not (isinstance(ws, types.Array) and ws.dtype == types.float64 and ws.layout == "C"):
        return None
    if not (isinstance(iws, types.Array) and iws.dtype == types.int64 and iws.layout == "C"):
        return None
    if not isinstance(address, types.Integer):
        return None
    sig = types.int64(address, ws, iws)

    def codegen(context, builder, signature, args):
        i64 = ir.IntType(64)
        fnty = ir.FunctionType(i64, [ir.DoubleType().as_pointer(), i64.as_pointer()])
        fn = builder.inttoptr(args[0], fnty.as_pointer())
        data = [context.make_array(ty)(context, builder, val).data
                for ty, val in zip(signature.args[1:], args[1:], strict=True)]
        return builder.call(fn, data)

    return sig, codegen


@intrinsic
def call_step(typingctx, address, state, x, u):
    """``int f(void *state, real *x, real *u)`` for a generated controller step
    (``<prefix>_step`` of :mod:`sdrekit.codegen`) at ``address``; ``state`` the bytes of its
    ``<prefix>_t``, ``x`` and ``u`` C-contiguous, both float64 (``double`` code) or both
    float32 (``float`` code)."""
    if not (isinstance(state, types.Array) and state.dtype == types.uint8
            and state.layout == "C"):
        return None
    if not all(isinstance(a, types.Array) and a.layout == "C" for a in (x, u)):
        return None
    if x.dtype != u.dtype or x.dtype not in (types.float64, types.float32):
        return None
    if not isinstance(address, types.Integer):
        return None
    sig = types.int64(address, state, x, u)

    def codegen(context, builder, signature, args):
        i32 = ir.IntType(32)
        real = (ir.DoubleType() if signature.args[2].dtype == types.float64
                else ir.FloatType()).as_pointer()
        fnty = ir.FunctionType(i32, [ir.IntType(8).as_pointer(), real, real])
        fn = builder.inttoptr(args[0], fnty.as_pointer())
        data = [context.make_array(ty)(context, builder, val).data
                for ty, val in zip(signature.args[1:], args[1:], strict=True)]
        return builder.sext(builder.call(fn, data), ir.IntType(64))

    return sig, codegen

"""A 2-D view of part of a 1-D array without ``reshape``.

``a[o:o + r * c].reshape((r, c))`` calls numba's reshape helper (tens of nanoseconds); the
kernels carve dozens of views from their scratch per Riccati solve, so :func:`matrix_view`
builds the (r, c) C-contiguous view struct directly instead.
"""

from __future__ import annotations

from numba import types
from numba.core.imputils import impl_ret_borrowed
from numba.extending import intrinsic
from numba.np.arrayobj import make_array, populate_array


@intrinsic
def matrix_view(typingctx, buf, offset, rows, cols):
    """The (rows, cols) C-contiguous view of ``buf[offset:offset + rows * cols]``; ``buf`` a
    1-D C-contiguous array (no bounds check: the caller sizes its scratch)."""
    if not (isinstance(buf, types.Array) and buf.ndim == 1 and buf.layout == "C"):
        return None
    if not all(isinstance(t, types.Integer) for t in (offset, rows, cols)):
        return None
    retty = types.Array(buf.dtype, 2, "C")
    sig = retty(buf, offset, rows, cols)

    def codegen(context, builder, signature, args):
        buf_v, off, r, c = (context.cast(builder, v, t, types.intp) if i else v
                            for i, (v, t) in enumerate(zip(args, signature.args, strict=True)))
        src = make_array(signature.args[0])(context, builder, buf_v)
        out = make_array(retty)(context, builder)
        itemsize = context.get_constant(types.intp, context.get_abi_sizeof(
            context.get_data_type(buf.dtype)))
        populate_array(out, data=builder.gep(src.data, [off]), shape=[r, c],
                       strides=[builder.mul(c, itemsize), itemsize], itemsize=itemsize,
                       meminfo=src.meminfo)
        return impl_ret_borrowed(context, builder, retty, out._getvalue())

    return sig, codegen

"""The compiled CARE solver as one C-callable function (see :mod:`.core`, :mod:`.abi`)."""

from __future__ import annotations

from numba import carray, cfunc

from .abi import SIGNATURE, block, record, scratch
from .care import care_solve
from .layout import (
    F_ITERATIONS,
    F_RESIDUAL,
    F_RTOL,
    I_ISCRATCH,
    I_IWS_SIZE,
    I_M,
    I_MAXITER,
    I_N,
    I_SIZE,
    I_WARM,
    I_WS_SIZE,
    O_A,
    O_B,
    O_K,
    O_KEPT,
    O_Q,
    O_R,
    O_X,
    O_XP,
    O_XPP,
)


@cfunc(SIGNATURE, cache=True)
def riccati_care(wsp, iwsp):
    head = carray(iwsp, (I_SIZE,))
    iws = carray(iwsp, (head[I_IWS_SIZE],))
    ws = carray(wsp, (iws[I_WS_SIZE],))
    n, m = iws[I_N], iws[I_M]
    fs, iscr = scratch(ws, iws, I_ISCRATCH)
    out = ws[F_ITERATIONS:F_RESIDUAL + 1]
    warm = iws[I_WARM]
    status = care_solve(block(ws, iws, O_A, n, n), block(ws, iws, O_B, n, m),
                        block(ws, iws, O_Q, n, n), block(ws, iws, O_R, m, m),
                        block(ws, iws, O_X, n, n), block(ws, iws, O_XP, n, n),
                        block(ws, iws, O_XPP, n, n),
                        block(ws, iws, O_K, m, n), warm, iws[I_MAXITER], ws[F_RTOL], out, fs,
                        iscr, ws[iws[O_KEPT]:iws[O_K]])
    record(iws, status, warm, out[0])
    return status

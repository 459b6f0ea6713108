"""The compiled DARE solver (discretizing ``(A, B)`` first when asked) as one C-callable
function (see :mod:`.core`, :mod:`.abi`)."""

from __future__ import annotations

from numba import carray, cfunc

from .abi import SIGNATURE, block, record, scratch
from .dare import dare_solve
from .expm import discretize
from .layout import (
    DISC_FAILED,
    F_DT,
    F_ITERATIONS,
    F_RESIDUAL,
    F_RTOL,
    I_ISCRATCH,
    I_IWS_SIZE,
    I_M,
    I_MAXITER,
    I_METHOD,
    I_N,
    I_SIZE,
    I_WARM,
    I_WS_SIZE,
    O_A,
    O_AD,
    O_B,
    O_BD,
    O_K,
    O_Q,
    O_R,
    O_X,
    O_XP,
    O_XPP,
)


@cfunc(SIGNATURE, cache=True)
def riccati_dare(wsp, iwsp):
    head = carray(iwsp, (I_SIZE,))
    iws = carray(iwsp, (head[I_IWS_SIZE],))
    ws = carray(wsp, (iws[I_WS_SIZE],))
    n, m = iws[I_N], iws[I_M]
    fs, iscr = scratch(ws, iws, I_ISCRATCH)
    out = ws[F_ITERATIONS:F_RESIDUAL + 1]
    warm = iws[I_WARM]
    Ad = block(ws, iws, O_AD, n, n)
    Bd = block(ws, iws, O_BD, n, m)
    if iws[I_METHOD] != 0:
        if not discretize(block(ws, iws, O_A, n, n), block(ws, iws, O_B, n, m), ws[F_DT],
                          iws[I_METHOD], Ad, Bd, fs, iscr):
            return DISC_FAILED
    status = dare_solve(Ad, Bd, block(ws, iws, O_Q, n, n), block(ws, iws, O_R, m, m),
                        block(ws, iws, O_X, n, n), block(ws, iws, O_XP, n, n),
                        block(ws, iws, O_XPP, n, n),
                        block(ws, iws, O_K, m, n), warm, iws[I_MAXITER], ws[F_RTOL], out, fs,
                        iscr)
    record(iws, status, warm, out[0])
    return status

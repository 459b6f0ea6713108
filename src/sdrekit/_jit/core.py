"""The compiled Riccati solver as one C-callable function, ``int64 riccati(ws, iws)``.

It discretizes ``(A, B)`` when asked, then solves the CARE (:func:`.care.care_solve`) or the
DARE (:func:`.dare.dare_solve`) on the workspace of :mod:`.layout`, warm-started from ``X``,
with every temporary taken from the workspace's scratch (no allocation per solve).
Kernels call it through its address (:func:`.pointers.call_solver`) instead of linking it in:
numba re-optimizes every linked callee in each caller, so one shared copy keeps the compile of
every kernel that solves a Riccati equation short.
"""

from __future__ import annotations

from numba import carray, cfunc, types

from .care import care_solve
from .dare import dare_solve
from .expm import discretize
from .layout import (
    DISC_FAILED,
    F_DT,
    F_ITERATIONS,
    F_RESIDUAL,
    F_RTOL,
    I_DISCRETE,
    I_ISCRATCH,
    I_ITER,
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
    O_SCRATCH,
    O_X,
    O_XP,
)
from .options import kernel, leaf
from .views import matrix_view

_SIGNATURE = types.int64(types.CPointer(types.float64), types.CPointer(types.int64))


def scratch_size(n: int, m: int) -> tuple[int, int]:
    """Float and int scratch of :func:`solve_at` (continuous or discrete)."""
    from . import care, dare, expm

    sizes = [care.scratch_size(n, m), dare.scratch_size(n, m), expm.scratch_size(n, m)]
    return max(s[0] for s in sizes), max(s[1] for s in sizes)


@leaf
def block(ws, iws, slot, r, c):
    """The (r, c) float block at offset ``iws[slot]``, as a view."""
    return matrix_view(ws, iws[slot], r, c)


@kernel
def solve_at(ws, iws):
    """Discretize if asked, solve, record iterations and residual; the solver's status."""
    n, m = iws[I_N], iws[I_M]
    Q = block(ws, iws, O_Q, n, n)
    R = block(ws, iws, O_R, m, m)
    X = block(ws, iws, O_X, n, n)
    Xp = block(ws, iws, O_XP, n, n)
    K = block(ws, iws, O_K, m, n)
    out = ws[F_ITERATIONS:F_RESIDUAL + 1]
    fs = ws[iws[O_SCRATCH]:]
    iscr = iws[iws[I_ISCRATCH]:]
    warm = iws[I_WARM]
    if iws[I_DISCRETE] != 0:
        Ad = block(ws, iws, O_AD, n, n)
        Bd = block(ws, iws, O_BD, n, m)
        if iws[I_METHOD] != 0:
            if not discretize(block(ws, iws, O_A, n, n), block(ws, iws, O_B, n, m), ws[F_DT],
                              iws[I_METHOD], Ad, Bd, fs, iscr):
                return DISC_FAILED
        status = dare_solve(Ad, Bd, Q, R, X, Xp, K, warm, iws[I_MAXITER], ws[F_RTOL], out, fs,
                            iscr)
    else:
        status = care_solve(block(ws, iws, O_A, n, n), block(ws, iws, O_B, n, m), Q, R, X, Xp,
                            K, warm, iws[I_MAXITER], ws[F_RTOL], out, fs, iscr)
    iws[I_ITER] = int(out[0])
    if status == 0:
        iws[I_WARM] = min(warm + 1, 2)  # a continued sequence: extrapolate from the next step
    elif status > 0:
        iws[I_WARM] = 1                 # a direct solve: the previous solution may be far
    return status


@cfunc(_SIGNATURE, cache=True)
def riccati(wsp, iwsp):
    head = carray(iwsp, (I_SIZE,))
    iws = carray(iwsp, (head[I_IWS_SIZE],))
    ws = carray(wsp, (iws[I_WS_SIZE],))
    return solve_at(ws, iws)

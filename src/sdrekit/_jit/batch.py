"""Riccati solutions over a stack of problems, in parallel over cores.

The stack is cut into one contiguous chunk per thread. Along a chunk each problem is
warm-started from the previous solution (when the warm gain stabilizes; otherwise the shared
solver of :mod:`.core` solves directly), so ordering neighbouring states next to each other, as
on a grid sweep, makes most solves a few Newton steps.
"""

from __future__ import annotations

from numba import njit, prange

from .layout import (
    I_ADDR_SOLVER,
    I_DISCRETE,
    I_ITER,
    I_M,
    I_N,
    I_WARM,
    O_A,
    O_AD,
    O_B,
    O_BD,
    O_K,
    O_Q,
    O_R,
    O_X,
)
from .pointers import call_solver


@njit(cache=True, parallel=True, error_model="numpy")
def riccati_batch(A, B, Q, R, X, K, status, iters, ws0, iws0, chunks, warm):
    """Solve problem ``k`` (``A[k]``, ``B[k or 0]``, ``Q[k or 0]``, ``R[k or 0]``) into ``X[k]``,
    ``K[k]``; ``status[k]`` and ``iters[k]`` as the solver reports them."""
    N = A.shape[0]
    n = iws0[I_N]
    m = iws0[I_M]
    for c in prange(chunks):
        ws = ws0.copy()
        iws = iws0.copy()
        discrete = iws[I_DISCRETE] != 0
        oa = iws[O_AD] if discrete else iws[O_A]
        ob = iws[O_BD] if discrete else iws[O_B]
        oq, orr, ox, ok = iws[O_Q], iws[O_R], iws[O_X], iws[O_K]
        iws[I_WARM] = 0
        for k in range(c * N // chunks, (c + 1) * N // chunks):
            for i in range(n):
                for j in range(n):
                    ws[oa + i * n + j] = A[k, i, j]
            kb = k if B.shape[0] > 1 else 0
            for i in range(n):
                for j in range(m):
                    ws[ob + i * m + j] = B[kb, i, j]
            kq = k if Q.shape[0] > 1 else 0
            for i in range(n):
                for j in range(n):
                    ws[oq + i * n + j] = Q[kq, i, j]
            kr = k if R.shape[0] > 1 else 0
            for i in range(m):
                for j in range(m):
                    ws[orr + i * m + j] = R[kr, i, j]
            if not warm:
                iws[I_WARM] = 0
            st = call_solver(iws[I_ADDR_SOLVER], ws, iws)
            status[k] = st
            iters[k] = iws[I_ITER]
            if st >= 0:
                for i in range(n):
                    for j in range(n):
                        X[k, i, j] = ws[ox + i * n + j]
                for i in range(m):
                    for j in range(n):
                        K[k, i, j] = ws[ok + i * n + j]

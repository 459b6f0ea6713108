"""Matrix exponential and zero-order-hold discretization for compiled kernels.

Pade approximant of degree 7 with scaling and squaring (Higham 2005, theta_7 = 0.9504): the
backward error is at unit roundoff for every norm; agreement with ``scipy.linalg.expm`` is to
rounding for the well-scaled ``A dt`` of sampled-data control.
"""

from __future__ import annotations

import math

from .linalg import copy, fill, lu_factor, lu_solve_columns, mat, matmul
from .options import kernel

_THETA7 = 0.9504178996162932
_B7 = (17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0)


@kernel
def expm(M, out, fs, iscr):
    """``out = exp(M)``; returns False when the Pade denominator is singular (never for finite
    input in exact arithmetic). Scratch: ``7 N^2`` floats, ``N`` ints."""
    N = M.shape[0]
    norm1 = 0.0
    for j in range(N):
        s = 0.0
        for i in range(N):
            s += abs(M[i, j])
        norm1 = max(norm1, s)
    s = 0
    if norm1 > _THETA7:
        s = math.ceil(math.log2(norm1 / _THETA7))
    scale = 0.5**s
    Ms, o = mat(fs, 0, N, N)
    M2, o = mat(fs, o, N, N)
    M4, o = mat(fs, o, N, N)
    M6, o = mat(fs, o, N, N)
    inner, o = mat(fs, o, N, N)
    V, o = mat(fs, o, N, N)
    U, o = mat(fs, o, N, N)
    for i in range(N):
        for j in range(N):
            Ms[i, j] = scale * M[i, j]
    matmul(Ms, Ms, M2)
    matmul(M2, M2, M4)
    matmul(M4, M2, M6)
    b = _B7
    for i in range(N):
        for j in range(N):
            inner[i, j] = b[7] * M6[i, j] + b[5] * M4[i, j] + b[3] * M2[i, j]
            V[i, j] = b[6] * M6[i, j] + b[4] * M4[i, j] + b[2] * M2[i, j]
        inner[i, i] += b[1]
        V[i, i] += b[0]
    matmul(Ms, inner, U)
    for i in range(N):
        for j in range(N):
            out[i, j] = V[i, j] + U[i, j]   # numerator, solved in place below
            V[i, j] -= U[i, j]              # denominator
    piv = iscr[:N]
    if not lu_factor(V, piv):
        return False
    lu_solve_columns(V, piv, out)
    for _ in range(s):
        matmul(out, out, M2)
        copy(M2, out)
    return True


@kernel
def discretize(A, B, dt, method, Ad, Bd, fs, iscr):
    """``Ad, Bd`` for sample time ``dt``: ``method`` 1 = Euler (``I + dt A``, ``dt B``), 2 = exact
    zero-order hold (``expm([[A, B], [0, 0]] dt)``). Returns False on failure.
    Scratch: ``9 (n + m)^2`` floats, ``n + m`` ints."""
    n, m = B.shape
    if method == 1:
        for i in range(n):
            for j in range(n):
                Ad[i, j] = dt * A[i, j] + (1.0 if i == j else 0.0)
            for j in range(m):
                Bd[i, j] = dt * B[i, j]
        return True
    N = n + m
    block, o = mat(fs, 0, N, N)
    E, o = mat(fs, o, N, N)
    fill(block, 0.0)
    for i in range(n):
        for j in range(n):
            block[i, j] = dt * A[i, j]
        for j in range(m):
            block[i, n + j] = dt * B[i, j]
    if not expm(block, E, fs[o:], iscr):
        return False
    for i in range(n):
        for j in range(n):
            Ad[i, j] = E[i, j]
        for j in range(m):
            Bd[i, j] = E[i, n + j]
    return True


def scratch_size(n: int, m: int) -> tuple[int, int]:
    """Float and int scratch that :func:`discretize` needs."""
    return 9 * (n + m) ** 2, n + m

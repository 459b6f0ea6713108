"""Small dense linear algebra written out in loops, for matrices of a few to a few hundred rows.

Calling LAPACK through numba costs more than the arithmetic at these sizes; these routines work
in place on preallocated arrays and report failure by return value instead of raising.

Temporaries come from scratch arrays owned by the caller's workspace, never from the heap: a
kernel takes the views it needs from the front of its ``fs`` (float64) and ``iscr`` (int64)
scratch with :func:`mat` and :func:`vec` and passes the rest (``fs[o:]``) on to the kernels it
calls, like a stack.
"""

from __future__ import annotations

import numpy as np

from .algorithm import CONSTANTS
from .options import kernel, leaf
from .views import matrix_view

_TINY = 1e-300
CHOLESKY_MARGIN = CONSTANTS["double"]["CHOLESKY_MARGIN"]
LU_TINY = CONSTANTS["double"]["LU_TINY"]


@leaf
def mat(fs, o, r, c):
    """The (r, c) view of scratch ``fs`` at offset ``o``, and the next free offset."""
    return matrix_view(fs, o, r, c), o + r * c


@leaf
def vec(fs, o, r):
    """The length-``r`` view of scratch ``fs`` at offset ``o``, and the next free offset."""
    return fs[o:o + r], o + r


@leaf
def max_abs(M):
    """The largest ``|M[i, j]|`` (0 for an empty matrix)."""
    scale = 0.0
    for i in range(M.shape[0]):
        row = 0.0   # one chain per row: the rows' chains overlap
        for j in range(M.shape[1]):
            row = max(row, abs(M[i, j]))
        scale = max(scale, row)
    return scale


@leaf
def pivot_rows(M, k, piv, tiny):
    """Partial pivoting at column ``k``: the row with the largest ``|M[i, k]|``, ``i >= k``,
    swapped into row ``k`` and recorded in ``piv[k]``; False when that pivot is ``<= tiny``."""
    N = M.shape[0]
    p = k
    big = abs(M[k, k])
    for i in range(k + 1, N):
        v = abs(M[i, k])
        if v > big:
            big, p = v, i
    piv[k] = p
    if big <= tiny:
        return False
    if p != k:
        for j in range(N):
            M[k, j], M[p, j] = M[p, j], M[k, j]
    return True


@kernel
def lu_factor(M, piv):
    """LU with partial pivoting of the square ``M`` in place; ``piv`` receives the row swaps.

    Returns False when a pivot is zero or below ``LU_TINY`` (1e-14) relative to the largest
    entry of the matrix: singular to working precision.
    """
    N = M.shape[0]
    scale = max_abs(M)
    if scale == 0.0:
        return False
    tiny = LU_TINY * scale
    for k in range(N):
        if not pivot_rows(M, k, piv, tiny):
            return False
        inv = 1.0 / M[k, k]
        for i in range(k + 1, N):
            f = M[i, k] * inv
            M[i, k] = f
            if f != 0.0:
                for j in range(k + 1, N):
                    M[i, j] -= f * M[k, j]
    return True


@leaf
def lu_logdet(LU):
    """``log |det M|`` from :func:`lu_factor`'s output."""
    s = 0.0
    for k in range(LU.shape[0]):
        s += np.log(abs(LU[k, k]))
    return s


@kernel
def lu_solve(LU, piv, b):
    """Solve ``M y = b`` in place on the vector ``b`` from :func:`lu_factor`'s output."""
    N = LU.shape[0]
    for k in range(N):
        p = piv[k]
        if p != k:
            b[k], b[p] = b[p], b[k]
    for i in range(N):
        s = b[i]
        for j in range(i):
            s -= LU[i, j] * b[j]
        b[i] = s
    for i in range(N - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, N):
            s -= LU[i, j] * b[j]
        b[i] = s * (1.0 / LU[i, i])   # the division leaves the chain of dependent rows


@kernel
def lu_solve_columns(LU, piv, Bm):
    """Solve ``M Y = Bm`` in place on the matrix ``Bm`` (every column)."""
    N = LU.shape[0]
    c = Bm.shape[1]
    for k in range(N):
        p = piv[k]
        if p != k:
            for j in range(c):
                Bm[k, j], Bm[p, j] = Bm[p, j], Bm[k, j]
    for i in range(N):
        for j in range(i):
            f = LU[i, j]
            if f != 0.0:
                for q in range(c):
                    Bm[i, q] -= f * Bm[j, q]
    for i in range(N - 1, -1, -1):
        for j in range(i + 1, N):
            f = LU[i, j]
            if f != 0.0:
                for q in range(c):
                    Bm[i, q] -= f * Bm[j, q]
        inv = 1.0 / LU[i, i]
        for q in range(c):
            Bm[i, q] *= inv


@kernel
def inverse(M, out, work, piv):
    """``out = M^-1`` (``work`` is overwritten); returns ``log |det M|`` (``-inf``: singular)."""
    copy(M, work)
    if not lu_factor(work, piv):
        return -np.inf
    identity(out)
    lu_solve_columns(work, piv, out)
    return lu_logdet(work)


@kernel
def invert_inplace(M, piv):
    """``M <- M^-1`` by Gauss-Jordan elimination with partial pivoting (``n^3`` flops, the LU's
    pivots and singularity rule); ``piv`` receives the row swaps. False when singular."""
    N = M.shape[0]
    scale = max_abs(M)
    if not (scale > 0.0 and np.isfinite(scale)):
        return False
    tiny = LU_TINY * scale
    for k in range(N):
        if not pivot_rows(M, k, piv, tiny):
            return False
        d = 1.0 / M[k, k]
        M[k, k] = 1.0
        for j in range(N):
            M[k, j] *= d
        for i in range(N):
            if i != k:
                f = M[i, k]
                if f != 0.0:
                    M[i, k] = 0.0
                    for j in range(N):
                        M[i, j] -= f * M[k, j]
    for k in range(N - 1, -1, -1):
        p = piv[k]
        if p != k:
            for i in range(N):
                M[i, k], M[i, p] = M[i, p], M[i, k]
    return True


@kernel
def solve_spd(S, Bm, work):
    """Solve ``S Y = Bm`` in place on ``Bm`` by Cholesky; returns False unless ``S`` is
    positive definite (``work`` receives the factor)."""
    if not cholesky(S, work):
        return False
    N = S.shape[0]
    c = Bm.shape[1]
    for q in range(c):
        for i in range(N):
            s = Bm[i, q]
            for k in range(i):
                s -= work[i, k] * Bm[k, q]
            Bm[i, q] = s / work[i, i]
        for i in range(N - 1, -1, -1):
            s = Bm[i, q]
            for k in range(i + 1, N):
                s -= work[k, i] * Bm[k, q]
            Bm[i, q] = s / work[i, i]
    return True


@kernel
def cholesky(S, L):
    """Lower Cholesky factor of the symmetric ``S`` into ``L``.

    Returns False unless every pivot exceeds ``CHOLESKY_MARGIN`` (1e-13) times the largest
    diagonal entry (times the size), i.e. unless ``S`` is positive definite with a margin above
    rounding. A True answer is a certificate of definiteness; False does not prove
    indefiniteness.
    """
    N = S.shape[0]
    dmax = 0.0
    for i in range(N):
        if S[i, i] > dmax:
            dmax = S[i, i]
    if not dmax > 0.0:
        return False
    tol = CHOLESKY_MARGIN * N * dmax
    for j in range(N):
        s = S[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > tol:
            return False
        d = np.sqrt(s)
        L[j, j] = d
        for i in range(j + 1, N):
            t = S[i, j]
            for k in range(j):
                t -= L[i, k] * L[j, k]
            L[i, j] = t / d
        for i in range(j):
            L[i, j] = 0.0
    return True


@leaf
def matmul(A, B, out):
    """``out = A @ B``."""
    n, k = A.shape
    c = B.shape[1]
    for i in range(n):
        for j in range(c):
            out[i, j] = 0.0
        for q in range(k):
            a = A[i, q]
            if a != 0.0:
                for j in range(c):
                    out[i, j] += a * B[q, j]


@leaf
def matmul_tn(A, B, out):
    """``out = A.T @ B``."""
    k, n = A.shape
    c = B.shape[1]
    for i in range(n):
        for j in range(c):
            out[i, j] = 0.0
    for q in range(k):
        for i in range(n):
            a = A[q, i]
            if a != 0.0:
                for j in range(c):
                    out[i, j] += a * B[q, j]


@leaf
def matmul_nt(A, B, out):
    """``out = A @ B.T``."""
    n, k = A.shape
    c = B.shape[0]
    for i in range(n):
        for j in range(c):
            s = 0.0
            for q in range(k):
                s += A[i, q] * B[j, q]
            out[i, j] = s


@leaf
def symmetrize(X):
    """``X <- (X + X') / 2`` in place."""
    n = X.shape[0]
    for i in range(n):
        for j in range(i + 1, n):
            v = 0.5 * (X[i, j] + X[j, i])
            X[i, j] = v
            X[j, i] = v


@leaf
def fro(X):
    """Frobenius norm."""
    s = 0.0
    r, c = X.shape
    for i in range(r):
        for j in range(c):
            s += X[i, j] * X[i, j]
    return np.sqrt(s)


@leaf
def all_finite(X):
    """True when no entry is NaN or infinite."""
    r, c = X.shape
    for i in range(r):
        for j in range(c):
            if not np.isfinite(X[i, j]):
                return False
    return True


# Element-wise helpers: explicit loops instead of array expressions and slice assignment,
# whose broadcasting and error-message machinery multiplies numba's compile time.

@leaf
def copy(src, dst):
    """``dst[:] = src`` for 2-D arrays of the same shape."""
    r, c = src.shape
    for i in range(r):
        for j in range(c):
            dst[i, j] = src[i, j]


@leaf
def fill(M, value):
    """``M[:] = value`` for a 2-D array."""
    r, c = M.shape
    for i in range(r):
        for j in range(c):
            M[i, j] = value


@leaf
def add(X, Y, alpha):
    """``X += alpha * Y`` for 2-D arrays."""
    r, c = X.shape
    for i in range(r):
        for j in range(c):
            X[i, j] += alpha * Y[i, j]


@leaf
def identity(M):
    """``M = I`` for a square array."""
    fill(M, 0.0)
    for i in range(M.shape[0]):
        M[i, i] = 1.0

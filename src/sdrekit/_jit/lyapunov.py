"""Continuous Lyapunov ``Ac' X + X Ac + W = 0`` and discrete Stein ``Ac' X Ac - X + W = 0``
equations with symmetric ``W``.

Up to ``KRONECKER_MAX_N`` states: LU of the symmetric-Kronecker form. The ``n (n + 1) / 2``
unknowns are the upper triangle of ``X``; the dense system is solved with partial pivoting,
which is backward stable in practice and needs no Schur form (numba has none). Cost
``n^6 / 24`` flops. Scratch: ``N^2 + N`` floats and ``N`` ints, ``N = n (n + 1) / 2``.

Above: ``O(n^3)`` iterations (about ``4 n^3`` flops each), for a stable ``Ac`` only (the
Newton iterations that call them start from stabilizing gains; an unstable ``Ac`` makes them
fail, as a singular Kronecker system does):
the Lyapunov equation by the matrix sign function (Roberts 1971; Benner, Quintana-Orti 1999):
``A <- (c A + A^-1 / c) / 2``, ``W <- (c W + A^-1 W A^-T / c) / 2`` from ``A = Ac'``, so that
``A -> -I`` and ``W -> 2 X`` (Frobenius-norm scaling ``c``); the Stein equation by Smith's
doubling ``W <- W + A' W A``, ``A <- A^2`` from ``A = Ac``. Scratch: ``5 n^2`` floats, ``n``
ints.
"""

from __future__ import annotations

import numpy as np

from .algorithm import CONSTANTS
from .linalg import (
    add,
    copy,
    fill,
    fro,
    invert_inplace,
    lu_factor,
    lu_solve,
    mat,
    matmul,
    matmul_tn,
    symmetrize,
    vec,
)
from .options import kernel, leaf
from .views import matrix_view

KRONECKER_MAX_N = CONSTANTS["double"]["KRONECKER_MAX_N"]
"""Largest ``n`` solved by the Kronecker LU (measured crossover, see the benchmarks)."""
_TOL = CONSTANTS["double"]["LYAPUNOV_TOL"]
_MAXITER = CONSTANTS["double"]["LYAPUNOV_MAXITER"]


@leaf
def _index(i, j, n):
    if i > j:
        i, j = j, i
    return i * n - (i * (i - 1)) // 2 + (j - i)


@leaf
def _unpack(b, X, n):
    r = 0
    for i in range(n):
        for j in range(i, n):
            X[i, j] = b[r]
            X[j, i] = b[r]
            r += 1


@kernel
def lyapunov(Ac, W, X, fs, iscr):
    """Solve ``Ac' X + X Ac = -W`` into ``X`` (Kronecker LU or the sign function by size);
    False when singular (Kronecker) or when ``Ac`` is not Hurwitz (sign function)."""
    if Ac.shape[0] <= KRONECKER_MAX_N:
        return lyapunov_kron(Ac, W, X, fs, iscr)
    return lyapunov_sign(Ac, W, X, fs, iscr)


@kernel
def stein(Ac, W, X, fs, iscr):
    """Solve ``Ac' X Ac - X = -W`` into ``X`` (Kronecker LU or Smith's doubling by size);
    False when singular (Kronecker) or when ``Ac`` is not Schur stable (doubling)."""
    if Ac.shape[0] <= KRONECKER_MAX_N:
        return stein_kron(Ac, W, X, fs, iscr)
    return stein_smith(Ac, W, X, fs, iscr)


@kernel
def lyapunov_sign(Ac, W, X, fs, iscr):
    """``Ac' X + X Ac = -W`` by the matrix sign function; ``Ac`` Hurwitz.
    Scratch: ``5 n^2`` floats, ``n`` ints."""
    n = Ac.shape[0]
    Ak, o = mat(fs, 0, n, n)
    Ai, o = mat(fs, o, n, n)
    work, o = mat(fs, o, n, n)
    T, o = mat(fs, o, n, n)
    AiT, o = mat(fs, o, n, n)
    piv = iscr[:n]
    for i in range(n):
        for j in range(n):
            Ak[i, j] = Ac[j, i]
            X[i, j] = W[i, j]
    for _ in range(_MAXITER):
        copy(Ak, Ai)
        if not invert_inplace(Ai, piv):
            return False
        c = np.sqrt(fro(Ai) / fro(Ak))
        matmul(Ai, X, T)
        for i in range(n):
            for j in range(n):
                AiT[i, j] = Ai[j, i]
        matmul(T, AiT, work)              # A^-1 W A^-T, row-oriented products (vectorized)
        symmetrize(work)
        diff = 0.0
        for i in range(n):
            for j in range(n):
                X[i, j] = 0.5 * (c * X[i, j] + work[i, j] / c)
                new = 0.5 * (c * Ak[i, j] + Ai[i, j] / c)
                d = new + (1.0 if i == j else 0.0)
                diff += d * d
                Ak[i, j] = new
        if not np.isfinite(diff):
            return False
        if diff <= _TOL * _TOL * n:   # A = -I to the tolerance: W = 2 X
            for i in range(n):
                for j in range(n):
                    X[i, j] *= 0.5
            symmetrize(X)
            return True
    return False


@kernel
def stein_smith(Ac, W, X, fs, iscr):
    """``Ac' X Ac - X = -W`` by Smith's doubling; ``Ac`` Schur stable. Scratch: ``3 n^2``."""
    n = Ac.shape[0]
    Ak, o = mat(fs, 0, n, n)
    T, o = mat(fs, o, n, n)
    U, o = mat(fs, o, n, n)
    copy(Ac, Ak)
    copy(W, X)
    for _ in range(_MAXITER):
        matmul(X, Ak, T)
        matmul_tn(Ak, T, U)               # A' X A
        add(X, U, 1.0)
        dx = fro(U)
        sx = fro(X)
        if not np.isfinite(sx):
            return False
        if dx <= _TOL * sx:
            symmetrize(X)
            return True
        matmul(Ak, Ak, T)
        copy(T, Ak)
    return False


@kernel
def lyapunov_kron(Ac, W, X, fs, iscr):
    """Solve ``Ac' X + X Ac = -W`` into ``X``; returns False when the equation is singular to
    working precision (eigenvalues of ``Ac`` with ``l_i + l_j = 0``)."""
    n = Ac.shape[0]
    N = n * (n + 1) // 2
    M, o = mat(fs, 0, N, N)
    b, o = vec(fs, o, N)
    piv = iscr[:N]
    fill(M, 0.0)
    r = 0
    for i in range(n):
        for j in range(i, n):
            b[r] = -W[i, j]
            for k in range(n):
                M[r, _index(k, j, n)] += Ac[k, i]
                M[r, _index(i, k, n)] += Ac[k, j]
            r += 1
    if not lu_factor(M, piv):
        return False
    lu_solve(M, piv, b)
    _unpack(b, X, n)
    return True


@kernel
def lyapunov_keep(Ac, W, X, fs, iscr, kept):
    """:func:`lyapunov`; when it used the Kronecker LU and ``kept`` has room (``N^2 + N + 1``),
    the factorization is copied there (factors, pivots as floats, then a flag) for
    :func:`lyapunov_kept`, usable once the caller marks it (:func:`mark_kept`)."""
    if not lyapunov(Ac, W, X, fs, iscr):
        return False
    n = Ac.shape[0]
    N = n * (n + 1) // 2
    if n <= KRONECKER_MAX_N and kept.size >= N * N + N + 1:
        for q in range(N * N):       # lyapunov_kron's M, factored in place, is at fs[0]
            kept[q] = fs[q]
        for q in range(N):
            kept[N * N + q] = iscr[q]
        kept[N * N + N] = 0.0
    return True


@leaf
def has_kept(kept, n):
    """Whether ``kept`` holds a factorization of :func:`lyapunov_keep` for ``n`` states."""
    N = n * (n + 1) // 2
    return kept.size >= N * N + N + 1 and kept[N * N + N] == 1.0


@leaf
def mark_kept(kept, n, usable):
    """Mark the kept factorization usable or stale (until the next :func:`lyapunov_keep`)."""
    N = n * (n + 1) // 2
    if kept.size >= N * N + N + 1:
        kept[N * N + N] = 1.0 if usable else 0.0


@kernel
def lyapunov_kept(kept, b, n, iscr):
    """Solve ``Ac0' X + X Ac0 = -W`` for the ``Ac0`` whose factorization :func:`lyapunov_keep`
    kept, in packed form: ``b`` holds ``-W``'s upper triangle row by row (``N`` entries) and
    receives ``X``'s (see :func:`add_packed`); False when none is kept. Scratch: ``N`` ints."""
    N = n * (n + 1) // 2
    if not has_kept(kept, n):
        return False
    piv = iscr[:N]
    for q in range(N):
        piv[q] = int(kept[N * N + q])
    lu_solve(matrix_view(kept, 0, N, N), piv, b)
    return True


@leaf
def add_packed(b, X, n):
    """``X += `` the symmetric matrix whose upper triangle is packed row by row in ``b``."""
    r = 0
    for i in range(n):
        X[i, i] += b[r]
        r += 1
        for j in range(i + 1, n):
            X[i, j] += b[r]
            X[j, i] += b[r]
            r += 1


@kernel
def stein_kron(Ac, W, X, fs, iscr):
    """Solve ``Ac' X Ac - X = -W`` into ``X``; returns False when singular to working precision
    (eigenvalues of ``Ac`` with ``l_i l_j = 1``)."""
    n = Ac.shape[0]
    N = n * (n + 1) // 2
    M, o = mat(fs, 0, N, N)
    b, o = vec(fs, o, N)
    piv = iscr[:N]
    fill(M, 0.0)
    r = 0
    for i in range(n):
        for j in range(i, n):
            b[r] = -W[i, j]
            M[r, r] -= 1.0
            for k in range(n):
                aki = Ac[k, i]
                if aki != 0.0:
                    for q in range(n):
                        M[r, _index(k, q, n)] += aki * Ac[q, j]
            r += 1
    if not lu_factor(M, piv):
        return False
    lu_solve(M, piv, b)
    _unpack(b, X, n)
    return True


def scratch_size(n: int) -> tuple[int, int]:
    """Float and int scratch of :func:`lyapunov` / :func:`stein` for ``n`` states."""
    if n <= KRONECKER_MAX_N:
        N = n * (n + 1) // 2
        return N * N + N, N
    return 5 * n * n, n

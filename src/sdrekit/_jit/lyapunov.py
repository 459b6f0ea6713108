"""Continuous Lyapunov ``Ac' X + X Ac + W = 0`` and discrete Stein ``Ac' X Ac - X + W = 0``
equations with symmetric ``W``, by LU of their symmetric-Kronecker form.

The ``n (n + 1) / 2`` unknowns are the upper triangle of ``X``; the dense system is solved with
partial pivoting, which is backward stable in practice and needs no Schur form (numba has none).
Cost ``O(n^6) / 24`` flops: negligible for n <= 6, a fraction of a millisecond at n = 12.
Scratch: ``N^2 + N`` floats and ``N`` ints, ``N = n (n + 1) / 2``.
"""

from __future__ import annotations

from .linalg import fill, lu_factor, lu_solve, mat, vec
from .options import kernel, leaf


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
def stein(Ac, W, X, fs, iscr):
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

"""Continuous algebraic Riccati equation ``A'X + XA - X G X + Q = 0``, ``G = B R^-1 B'``.

``care_solve`` tries Newton-Kleinman from a warm start (the previous solution), and when that is
not possible or fails, a direct solve by the matrix sign function of the Hamiltonian polished by
Newton steps. Every result it accepts has a relative residual below ``rtol`` (or, once the
Newton correction is at rounding level, below ``ACCEPT``) and a certificate that ``A - G X`` is
Hurwitz: Cholesky factors of ``X`` and of ``S = -(Ac'X + X Ac)`` prove it by Lyapunov's
theorem. When ``Q`` is only semidefinite, ``S`` may be singular; the certificate is then a
positive definite solution ``Y`` of ``Ac'Y + Y Ac = -I``.

Status codes (negative: nothing accepted, the caller falls back to the Schur method):
  0 warm Newton, 1 direct (sign + Newton), -1 warm gain not stabilizing, -2 no convergence,
  -3 singular Lyapunov equation, -4 no stabilization certificate, -5 R not positive definite,
  -6 direct iteration failed.
"""

from __future__ import annotations

import numpy as np

from .linalg import (
    add,
    all_finite,
    cholesky,
    copy,
    fro,
    identity,
    inverse,
    lu_factor,
    lu_solve_columns,
    matmul,
    matmul_tn,
    solve_spd,
    symmetrize,
)
from .lyapunov import lyapunov, workspace
from .options import kernel, leaf

OK_WARM, OK_DIRECT = 0, 1
NOT_STABILIZING, NO_CONVERGENCE, SINGULAR, NO_CERTIFICATE, R_NOT_PD, DIRECT_FAILED = (
    -1, -2, -3, -4, -5, -6)
ACCEPT = 1e-11
"""Largest relative residual accepted once the iteration has reached rounding level."""
STEP = 1e-8
"""A relative Newton correction below this leaves an iterate exact to rounding."""


@kernel
def input_weight(B, R, G, RinvBt):
    """``RinvBt = R^-1 B'`` and ``G = B R^-1 B'``; False when R is not positive definite."""
    n, m = B.shape
    for i in range(m):
        for j in range(n):
            RinvBt[i, j] = B[j, i]
    if not solve_spd(R, RinvBt, np.empty((m, m))):
        return False
    matmul(B, RinvBt, G)
    symmetrize(G)
    return True


@kernel
def _residual(A, G, Q, X, AtX, GX, XGX):
    """Relative CARE residual; leaves ``A'X``, ``GX``, ``XGX`` in the work arrays."""
    matmul_tn(A, X, AtX)
    matmul(G, X, GX)
    matmul(X, GX, XGX)
    n = A.shape[0]
    r = 0.0
    for i in range(n):
        for j in range(n):
            v = AtX[i, j] + AtX[j, i] - XGX[i, j] + Q[i, j]
            r += v * v
    scale = fro(Q) + 2.0 * fro(AtX) + fro(XGX)
    return np.sqrt(r) / max(scale, 1e-300)


@kernel
def _certified(A, X, AtX, GX, XGX, L, M, piv, b):
    """True when ``Ac = A - G X`` is provably Hurwitz (see the module docstring)."""
    n = A.shape[0]
    S = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            S[i, j] = 2.0 * XGX[i, j] - AtX[i, j] - AtX[j, i]
    if cholesky(X, L) and cholesky(S, L):
        return True
    Ac = np.empty((n, n))
    copy(A, Ac)
    add(Ac, GX, -1.0)
    Y = np.empty((n, n))
    identity(S)
    if not lyapunov(Ac, S, Y, M, piv, b):
        return False
    return cholesky(Y, L)


@kernel
def newton_kleinman(A, G, Q, X, maxiter, rtol, out):
    """Newton-Kleinman iterations from ``X`` (overwritten with the last iterate).

    Stops when the relative residual is below ``rtol``, or when the last correction was below
    ``STEP`` relative (quadratic convergence: the new iterate is then exact to rounding) with a
    residual below ``ACCEPT``. ``out[0]`` receives the number of Lyapunov solves and ``out[1]``
    the relative residual. A non-stabilizing start is detected at the first step when
    ``Q + X G X > 0``: the Lyapunov solution is then positive definite iff ``A - G X`` is
    Hurwitz. Returns 0 or a negative status of the module docstring.
    """
    n = A.shape[0]
    AtX = np.empty((n, n))
    GX = np.empty((n, n))
    XGX = np.empty((n, n))
    Ac = np.empty((n, n))
    W = np.empty((n, n))
    Nk = np.empty((n, n))
    L = np.empty((n, n))
    M, piv, b = workspace(n)
    res = _residual(A, G, Q, X, AtX, GX, XGX)
    step = np.inf
    it = 0
    while res > rtol and not (step <= STEP and res <= ACCEPT):
        if it >= maxiter or not np.isfinite(res):
            out[0], out[1] = it, res
            return NO_CONVERGENCE
        # correction form: Ac' N + N Ac = -Res(X), X <- X + N (accurate when N << X)
        for i in range(n):
            for j in range(n):
                Ac[i, j] = A[i, j] - GX[i, j]
                W[i, j] = AtX[i, j] + AtX[j, i] - XGX[i, j] + Q[i, j]
        symmetrize(W)
        if not lyapunov(Ac, W, Nk, M, piv, b):
            out[0], out[1] = it, res
            return SINGULAR
        add(X, Nk, 1.0)
        it += 1
        if it == 1:
            for i in range(n):
                for j in range(n):
                    W[i, j] = Q[i, j] + XGX[i, j]
            if cholesky(W, L) and not cholesky(X, L):
                out[0], out[1] = it, res
                return NOT_STABILIZING
        step = fro(Nk) / max(fro(X), 1e-300)
        res = _residual(A, G, Q, X, AtX, GX, XGX)
    out[0], out[1] = it, res
    if not np.isfinite(res):
        return NO_CONVERGENCE
    if not _certified(A, X, AtX, GX, XGX, L, M, piv, b):
        return NO_CERTIFICATE
    return 0


@kernel
def sign_care(A, G, Q, X, tol, maxiter):
    """A stabilizing ``X`` from the matrix sign of the Hamiltonian ``[[A, -G], [-Q, -A']]``
    (Roberts 1971; determinant scaling, Byers 1987). Returns False when the iteration breaks
    down (Hamiltonian eigenvalues on or near the imaginary axis)."""
    n = A.shape[0]
    n2 = 2 * n
    Z = np.empty((n2, n2))
    for i in range(n):
        for j in range(n):
            Z[i, j] = A[i, j]
            Z[i, n + j] = -G[i, j]
            Z[n + i, j] = -Q[i, j]
            Z[n + i, n + j] = -A[j, i]
    Zi = np.empty((n2, n2))
    work = np.empty((n2, n2))
    piv = np.empty(n2, dtype=np.int64)
    scaling = True
    converged = False
    for _ in range(maxiter):
        logdet = inverse(Z, Zi, work, piv)
        if logdet == -np.inf:
            return False
        c = np.exp(-logdet / n2) if scaling else 1.0
        diff = 0.0
        size = 0.0
        for i in range(n2):
            for j in range(n2):
                new = 0.5 * (c * Z[i, j] + Zi[i, j] / c)
                d = new - Z[i, j]
                diff += d * d
                size += new * new
                Z[i, j] = new
        if not np.isfinite(size):
            return False
        if diff <= 1e-4 * size:
            scaling = False
        if diff <= tol * tol * size:
            converged = True
            break
    if not converged:
        return False
    # sign(H) [I; X] = -[I; X]:  [W12; W22 + I] X = -[W11 + I; W21]  (least squares)
    Mm = np.empty((n2, n))
    Nn = np.empty((n2, n))
    for i in range(n):
        for j in range(n):
            Mm[i, j] = Z[i, n + j]
            Mm[n + i, j] = Z[n + i, n + j] + (1.0 if i == j else 0.0)
            Nn[i, j] = -(Z[i, j] + (1.0 if i == j else 0.0))
            Nn[n + i, j] = -Z[n + i, j]
    MtM = np.empty((n, n))
    matmul_tn(Mm, Mm, MtM)
    matmul_tn(Mm, Nn, X)
    pv = np.empty(n, dtype=np.int64)
    if lu_factor(MtM, pv) == -np.inf:
        return False
    lu_solve_columns(MtM, pv, X)
    symmetrize(X)
    return all_finite(X)


@leaf
def care_solve(A, B, Q, R, X, K, warm, maxiter, rtol, out):
    """Solve the CARE into ``X`` and ``K = R^-1 B'X``.

    Parameters
    ----------
    X : (n, n)
        In: the warm start when ``warm``. Out: the solution; unchanged when the status is
        negative.
    out : (2,) float array
        Lyapunov solves done and final relative residual.

    Returns
    -------
    int
        A status of the module docstring.
    """
    n, m = B.shape
    G = np.empty((n, n))
    RinvBt = np.empty((m, n))
    if not input_weight(B, R, G, RinvBt):
        return R_NOT_PD
    Xw = np.empty((n, n))
    done = 0.0
    status = NOT_STABILIZING
    for attempt in range(2):  # 0: Newton from the warm start; 1: sign function + Newton
        if attempt == 0:
            if not warm:
                continue
            copy(X, Xw)
        elif not sign_care(A, G, Q, Xw, 1e-10, 100):
            return DIRECT_FAILED
        status = newton_kleinman(A, G, Q, Xw, maxiter, rtol, out)
        out[0] += done
        done = out[0]
        if status == 0:
            status = attempt
            break
    if status < 0:
        return status
    copy(Xw, X)
    matmul(RinvBt, X, K)
    return status

"""Discrete algebraic Riccati equation ``A'XA - X - A'XB (R + B'XB)^-1 B'XA + Q = 0``.

``dare_solve`` tries Hewer's iteration (Newton for the DARE) from a warm start, and otherwise a
direct solve by the structure-preserving doubling algorithm (SDA; Chu, Fan, Lin 2005) polished
by Hewer steps. Accepted results have a relative residual below ``rtol`` and a certificate that
``A - B K`` is Schur stable: Cholesky factors of ``X`` and of ``X - Ac'X Ac`` (Stein), or a
positive definite solution of ``Ac'Y Ac - Y = -I`` when ``Q`` is only semidefinite. Status codes
as in :mod:`.care` (-6: SDA failed).
"""

from __future__ import annotations

import numpy as np

from .care import (
    ACCEPT,
    DIRECT_FAILED,
    NO_CERTIFICATE,
    NO_CONVERGENCE,
    NOT_STABILIZING,
    R_NOT_PD,
    SINGULAR,
    STEP,
    input_weight,
)
from .linalg import (
    add,
    cholesky,
    copy,
    fro,
    identity,
    inverse,
    matmul,
    matmul_nt,
    matmul_tn,
    solve_spd,
    symmetrize,
)
from .lyapunov import stein, workspace
from .options import kernel, leaf


@kernel
def _gain(A, B, R, X, K, AtXA, quad, XB, S, Lm):
    """``K = (R + B'XB)^-1 B'XA`` and the relative DARE residual pieces; False when
    ``R + B'XB`` is not positive definite."""
    n, m = B.shape
    matmul(X, B, XB)
    matmul_tn(B, XB, S)
    for i in range(m):
        for j in range(m):
            S[i, j] += R[i, j]
    XA = np.empty((n, n))
    matmul(X, A, XA)
    matmul_tn(B, XA, K)          # B'XA
    BtXA = np.empty((m, n))
    copy(K, BtXA)
    if not solve_spd(S, K, Lm):
        return False
    matmul_tn(A, XA, AtXA)
    matmul_tn(BtXA, K, quad)     # A'XB (R + B'XB)^-1 B'XA
    return True


@kernel
def _residual(Q, X, AtXA, quad):
    n = X.shape[0]
    r = 0.0
    for i in range(n):
        for j in range(n):
            v = AtXA[i, j] - X[i, j] - quad[i, j] + Q[i, j]
            r += v * v
    scale = fro(Q) + fro(AtXA) + fro(X) + fro(quad)
    return np.sqrt(r) / max(scale, 1e-300)


@kernel
def _closed_loop(A, B, K, Ac):
    n, m = B.shape
    for i in range(n):
        for j in range(n):
            s = A[i, j]
            for q in range(m):
                s -= B[i, q] * K[q, j]
            Ac[i, j] = s


@kernel
def _certified(Ac, X, L, M, piv, b):
    n = X.shape[0]
    XAc = np.empty((n, n))
    S = np.empty((n, n))
    matmul(X, Ac, XAc)
    matmul_tn(Ac, XAc, S)
    for i in range(n):
        for j in range(n):
            S[i, j] = X[i, j] - S[i, j]
    symmetrize(S)
    if cholesky(X, L) and cholesky(S, L):
        return True
    identity(XAc)
    if not stein(Ac, XAc, S, M, piv, b):
        return False
    return cholesky(S, L)


@kernel
def hewer(A, B, Q, R, X, K, maxiter, rtol, out):
    """Hewer's iterations from ``X`` (overwritten); ``K`` receives the gain of the last ``X``.

    Correction form: ``Ac' N Ac - N = -Res(X)``, ``X <- X + N`` (with the optimal gain of ``X``
    the DARE residual equals ``Ac'X Ac - X + Q + K'RK``). Stopping rule, ``out`` and the
    first-step stabilization test as :func:`~sdrekit._jit.care.newton_kleinman`.
    Returns 0 or a negative status.
    """
    n, m = B.shape
    AtXA = np.empty((n, n))
    quad = np.empty((n, n))
    XB = np.empty((n, m))
    S = np.empty((m, m))
    Lm = np.empty((m, m))
    Ac = np.empty((n, n))
    W = np.empty((n, n))
    Nk = np.empty((n, n))
    RK = np.empty((m, n))
    L = np.empty((n, n))
    M, piv, b = workspace(n)
    it = 0
    step = np.inf
    while True:
        if not _gain(A, B, R, X, K, AtXA, quad, XB, S, Lm):
            out[0], out[1] = it, np.inf
            return R_NOT_PD
        res = _residual(Q, X, AtXA, quad)
        if res <= rtol or (step <= STEP and res <= ACCEPT):
            break
        if it >= maxiter or not np.isfinite(res):
            out[0], out[1] = it, res
            return NO_CONVERGENCE
        _closed_loop(A, B, K, Ac)
        for i in range(n):
            for j in range(n):
                W[i, j] = AtXA[i, j] - X[i, j] - quad[i, j] + Q[i, j]
        symmetrize(W)
        if not stein(Ac, W, Nk, M, piv, b):
            out[0], out[1] = it, res
            return SINGULAR
        add(X, Nk, 1.0)
        it += 1
        if it == 1:
            matmul(R, K, RK)
            matmul_tn(K, RK, W)
            add(W, Q, 1.0)
            symmetrize(W)
            if cholesky(W, L) and not cholesky(X, L):
                out[0], out[1] = it, res
                return NOT_STABILIZING
        step = fro(Nk) / max(fro(X), 1e-300)
    out[0], out[1] = it, res
    _closed_loop(A, B, K, Ac)
    if not _certified(Ac, X, L, M, piv, b):
        return NO_CERTIFICATE
    return 0


@kernel
def sda_dare(A, G, Q, X, tol, maxiter):
    """The stabilizing ``X`` by structure-preserving doubling, ``G = B R^-1 B'``:
    ``A <- A (I + G H)^-1 A``, ``G <- G + A (I + G H)^-1 G A'``, ``H <- H + A' H (I + G H)^-1 A``
    with ``H -> X``. Returns False on breakdown or no convergence."""
    n = A.shape[0]
    Ak = np.empty((n, n))
    Gk = np.empty((n, n))
    copy(A, Ak)
    copy(G, Gk)
    copy(Q, X)
    Wm = np.empty((n, n))
    Wi = np.empty((n, n))
    work = np.empty((n, n))
    piv = np.empty(n, dtype=np.int64)
    T1 = np.empty((n, n))
    T2 = np.empty((n, n))
    T3 = np.empty((n, n))
    for _ in range(maxiter):
        matmul(Gk, X, Wm)
        for i in range(n):
            Wm[i, i] += 1.0
        if inverse(Wm, Wi, work, piv) == -np.inf:
            return False
        matmul(Wi, Ak, T1)            # (I + G H)^-1 A
        matmul(Ak, T1, T2)            # A_next
        matmul(Wi, Gk, T3)            # (I + G H)^-1 G
        matmul(Ak, T3, Wm)
        matmul_nt(Wm, Ak, T3)         # A (I + G H)^-1 G A'
        add(Gk, T3, 1.0)
        symmetrize(Gk)
        matmul(X, T1, Wm)             # H (I + G H)^-1 A
        matmul_tn(Ak, Wm, T3)         # A' H (I + G H)^-1 A
        copy(T2, Ak)
        add(X, T3, 1.0)
        symmetrize(X)
        dx = fro(T3)
        sx = fro(X)
        if not np.isfinite(sx):
            return False
        if dx <= tol * sx:
            return True
    return False


@leaf
def dare_solve(A, B, Q, R, X, K, warm, maxiter, rtol, out):
    """Solve the DARE into ``X`` and ``K``; warm start, ``out`` and status as
    :func:`~sdrekit._jit.care.care_solve` (0 Hewer from the warm start, 1 SDA + Hewer)."""
    n, m = B.shape
    Xw = np.empty((n, n))
    Kw = np.empty((m, n))
    G = np.empty((n, n))
    RinvBt = np.empty((m, n))
    done = 0.0
    status = NOT_STABILIZING
    for attempt in range(2):  # 0: Hewer from the warm start; 1: doubling + Hewer
        if attempt == 0:
            if not warm:
                continue
            copy(X, Xw)
        else:
            if not input_weight(B, R, G, RinvBt):
                return R_NOT_PD
            if not sda_dare(A, G, Q, Xw, 1e-12, 60):
                return DIRECT_FAILED
        status = hewer(A, B, Q, R, Xw, Kw, maxiter, rtol, out)
        out[0] += done
        done = out[0]
        if status == 0:
            status = attempt
            break
    if status < 0:
        return status
    copy(Xw, X)
    copy(Kw, K)
    return status

"""Discrete algebraic Riccati equation ``A'XA - X - A'XB (R + B'XB)^-1 B'XA + Q = 0``, by the
rules of :mod:`.algorithm` (the note shared with the generated C).

``dare_solve`` tries Hewer's iteration (Newton for the DARE) from the extrapolated and then the
last warm start (as :func:`~sdrekit._jit.care.care_solve`), and otherwise a direct solve by the
structure-preserving doubling algorithm (SDA; Chu, Fan, Lin 2005) polished by Hewer steps. Accepted
results have a relative residual below ``rtol`` and a certificate that ``A - B K`` is Schur stable:
Cholesky factors of ``X`` and of ``X - Ac'X Ac`` (Stein), or a positive definite solution of
``Ac'Y Ac - Y = -I`` when ``Q`` is only semidefinite. Status codes: :class:`~.status.Status`
(``DIRECT_FAILED``: SDA failed).
"""

from __future__ import annotations

import numpy as np

from .algorithm import CONSTANTS
from .care import (
    ACCEPT,
    DIRECT_FAILED,
    NO_CERTIFICATE,
    NO_CONVERGENCE,
    NOT_STABILIZING,
    OK_DIRECT,
    OK_WARM,
    R_NOT_PD,
    SINGULAR,
    STEP,
    extrapolate,
    input_weight,
    shift,
)
from .linalg import (
    add,
    cholesky,
    copy,
    fro,
    identity,
    inverse,
    mat,
    matmul,
    matmul_nt,
    matmul_tn,
    solve_spd,
    symmetrize,
)
from .lyapunov import scratch_size as lyapunov_scratch
from .lyapunov import stein
from .options import kernel

SDA_TOL, SDA_MAXITER = CONSTANTS["double"]["SDA_TOL"], CONSTANTS["double"]["SDA_MAXITER"]
EPS, FORWARD = CONSTANTS["double"]["EPS"], CONSTANTS["double"]["FORWARD"]
"""The forward-error test of :mod:`.algorithm`: the relative DARE residual is scaled by
``||A'XA||``, which for a strongly unstable ``A`` is orders of magnitude above ``||X||``, so a
residual at rounding level can leave ``X`` wrong in the leading digits. The last correction
measures ``cond = step / res``; an iterate is accepted only when ``cond max(res, EPS) <=
FORWARD``."""


@kernel
def _gain(A, B, R, X, K, AtXA, quad, XB, S, Lm, fs):
    """``K = (R + B'XB)^-1 B'XA`` and the relative DARE residual pieces; False when
    ``R + B'XB`` is not positive definite. Scratch: ``n^2 + m n``."""
    n, m = B.shape
    XA, o = mat(fs, 0, n, n)
    BtXA, o = mat(fs, o, m, n)
    matmul(X, B, XB)
    matmul_tn(B, XB, S)
    for i in range(m):
        for j in range(m):
            S[i, j] += R[i, j]
    matmul(X, A, XA)
    matmul_tn(B, XA, K)          # B'XA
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
def _certified(Ac, X, L, fs, iscr):
    """Scratch: ``2 n^2`` + :func:`~.lyapunov.stein`'s."""
    n = X.shape[0]
    XAc, o = mat(fs, 0, n, n)
    S, o = mat(fs, o, n, n)
    matmul(X, Ac, XAc)
    matmul_tn(Ac, XAc, S)
    for i in range(n):
        for j in range(n):
            S[i, j] = X[i, j] - S[i, j]
    symmetrize(S)
    if cholesky(X, L) and cholesky(S, L):
        return True
    identity(XAc)
    if not stein(Ac, XAc, S, fs[o:], iscr):
        return False
    return cholesky(S, L)


@kernel
def hewer(A, B, Q, R, X, K, maxiter, rtol, out, fs, iscr):
    """Hewer's iterations from ``X`` (overwritten); ``K`` receives the gain of the last ``X``.

    Correction form: ``Ac' N Ac - N = -Res(X)``, ``X <- X + N`` (with the optimal gain of ``X``
    the DARE residual equals ``Ac'X Ac - X + Q + K'RK``). Stopping rule, ``out`` and the
    first-step stabilization test as :func:`~sdrekit._jit.care.newton_kleinman`, plus the
    forward-error test (:data:`FORWARD`): at least one correction, and
    ``cond max(res, EPS) <= FORWARD``; ``NO_CONVERGENCE`` as soon as ``cond EPS > FORWARD``
    (the residual's rounding alone exceeds the tolerance: the Schur fallback is accurate).
    Returns ``OK_WARM`` or a negative status. Scratch: ``7 n^2 + 2 m n + 2 m^2`` + the callees'.
    """
    n, m = B.shape
    AtXA, o = mat(fs, 0, n, n)
    quad, o = mat(fs, o, n, n)
    Ac, o = mat(fs, o, n, n)
    W, o = mat(fs, o, n, n)
    Nk, o = mat(fs, o, n, n)
    L, o = mat(fs, o, n, n)
    XB, o = mat(fs, o, n, m)
    RK, o = mat(fs, o, m, n)
    S, o = mat(fs, o, m, m)
    Lm, o = mat(fs, o, m, m)
    rest = fs[o:]
    it = 0
    step = np.inf
    cond = np.inf
    while True:
        if not _gain(A, B, R, X, K, AtXA, quad, XB, S, Lm, rest):
            out[0], out[1] = it, np.inf
            return R_NOT_PD
        res = _residual(Q, X, AtXA, quad)
        if not np.isfinite(res):
            out[0], out[1] = it, res
            return NO_CONVERGENCE
        if ((res <= rtol or (step <= STEP and res <= ACCEPT))
                and cond * max(res, EPS) <= FORWARD):
            break
        if it >= maxiter or (it > 0 and cond * EPS > FORWARD):
            out[0], out[1] = it, res
            return NO_CONVERGENCE
        if it == 1 and cholesky(W, L) and not cholesky(X, L):  # W = Q + K0'R K0
            out[0], out[1] = it, res
            return NOT_STABILIZING
        _closed_loop(A, B, K, Ac)
        for i in range(n):
            for j in range(n):
                W[i, j] = AtXA[i, j] - X[i, j] - quad[i, j] + Q[i, j]
        symmetrize(W)
        if not stein(Ac, W, Nk, rest, iscr):
            out[0], out[1] = it, res
            return SINGULAR
        add(X, Nk, 1.0)
        it += 1
        if it == 1:
            matmul(R, K, RK)
            matmul_tn(K, RK, W)
            add(W, Q, 1.0)
            symmetrize(W)
        step = fro(Nk) / max(fro(X), 1e-300)
        cond = step / max(res, EPS)
    out[0], out[1] = it, res
    _closed_loop(A, B, K, Ac)
    if not _certified(Ac, X, L, rest, iscr):
        return NO_CERTIFICATE
    return OK_WARM


@kernel
def sda_dare(A, G, Q, X, tol, maxiter, fs, iscr):
    """The stabilizing ``X`` by structure-preserving doubling, ``G = B R^-1 B'``:
    ``A <- A (I + G H)^-1 A``, ``G <- G + A (I + G H)^-1 G A'``, ``H <- H + A' H (I + G H)^-1 A``
    with ``H -> X``. Returns False on breakdown or no convergence. Scratch: ``8 n^2``, ``n``."""
    n = A.shape[0]
    Ak, o = mat(fs, 0, n, n)
    Gk, o = mat(fs, o, n, n)
    Wm, o = mat(fs, o, n, n)
    Wi, o = mat(fs, o, n, n)
    work, o = mat(fs, o, n, n)
    T1, o = mat(fs, o, n, n)
    T2, o = mat(fs, o, n, n)
    T3, o = mat(fs, o, n, n)
    piv = iscr[:n]
    copy(A, Ak)
    copy(G, Gk)
    copy(Q, X)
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


@kernel
def dare_solve(A, B, Q, R, X, Xp, Xpp, K, warm, maxiter, rtol, out, fs, iscr):
    """Solve the DARE into ``X`` and ``K``; warm starts, ``out`` and status as
    :func:`~sdrekit._jit.care.care_solve` (0 Hewer from the warm start, 1 SDA + Hewer)."""
    n, m = B.shape
    Xw, o = mat(fs, 0, n, n)
    Kw, o = mat(fs, o, m, n)
    G, o = mat(fs, o, n, n)
    RinvBt, o = mat(fs, o, m, n)
    rest = fs[o:]
    done = 0.0
    status = NOT_STABILIZING
    # 0: Hewer from the extrapolated warm start; 1: from the warm start; 2: doubling + Hewer
    for attempt in range(3):
        if attempt == 0:
            if warm < 2:
                continue
            extrapolate(X, Xp, Xpp, warm, Xw)
        elif attempt == 1:
            if warm < 1:
                continue
            copy(X, Xw)
        else:
            if not input_weight(B, R, G, RinvBt, rest):
                return R_NOT_PD
            if not sda_dare(A, G, Q, Xw, SDA_TOL, SDA_MAXITER, rest, iscr):
                return DIRECT_FAILED
        status = hewer(A, B, Q, R, Xw, Kw, maxiter, rtol, out, rest, iscr)
        out[0] += done
        done = out[0]
        if status == OK_WARM:
            status = OK_WARM if attempt < 2 else OK_DIRECT
            break
    if status < 0:
        return status
    shift(Xw, X, Xp, Xpp)
    copy(Kw, K)
    return status


def scratch_size(n: int, m: int) -> tuple[int, int]:
    """Float and int scratch that :func:`dare_solve` needs (an upper bound)."""
    lyap_f, lyap_i = lyapunov_scratch(n)
    hewer = 7 * n * n + 2 * m * n + 2 * m * m + max(n * n + m * n, 2 * n * n + lyap_f)
    return 2 * n * n + 2 * m * n + max(m * m, 8 * n * n, hewer), max(lyap_i, n, 8)

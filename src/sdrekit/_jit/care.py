"""Continuous algebraic Riccati equation ``A'X + XA - X G X + Q = 0``, ``G = B R^-1 B'``,
by the rules of :mod:`.algorithm` (the note shared with the generated C).

``care_solve`` uses the closed form of :mod:`.care2` for two states and one input; otherwise it
finishes the extrapolation of the last solutions (``3 X - 3 Xp + Xpp``) with the kept
factorization of the last Newton step (:func:`chord_kleinman`), then tries Newton-Kleinman
from that extrapolation (one Newton step along a smooth sequence), then from the last solution,
and when neither gives a certified result, a direct solve by the matrix sign function of the
Hamiltonian polished by Newton steps. Every result it accepts has a relative residual below
``rtol`` (or, once the Newton correction is at rounding level, below ``ACCEPT``) and a
certificate that ``A - G X`` is Hurwitz: Cholesky factors of ``X`` and of
``S = -(Ac'X + X Ac)`` prove it by Lyapunov's theorem. When ``Q`` is only semidefinite, ``S``
may be singular; the certificate is then a positive definite solution ``Y`` of
``Ac'Y + Y Ac = -I``.

Status codes: :class:`~.status.Status` (WARM, DIRECT = sign + Newton, CLOSED_FORM for n = 2,
m = 1, see :mod:`.care2`; negative: nothing accepted, the caller falls back to the Schur method).
"""

from __future__ import annotations

import numpy as np

from .algorithm import CONSTANTS
from .care2 import care_closed_form_2x1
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
    mat,
    matmul,
    matmul_tn,
    solve_spd,
    symmetrize,
    vec,
)
from .lyapunov import (
    add_packed,
    has_kept,
    lyapunov,
    lyapunov_keep,
    lyapunov_kept,
    mark_kept,
)
from .lyapunov import scratch_size as lyapunov_scratch
from .options import kernel, leaf
from .status import Status

# integer constants for numba (frozen at compile time)
OK_WARM, OK_DIRECT, OK_CLOSED_FORM = int(Status.WARM), int(Status.DIRECT), int(Status.CLOSED_FORM)
NOT_STABILIZING, NO_CONVERGENCE = int(Status.NOT_STABILIZING), int(Status.NO_CONVERGENCE)
SINGULAR, NO_CERTIFICATE = int(Status.SINGULAR), int(Status.NO_CERTIFICATE)
R_NOT_PD, DIRECT_FAILED = int(Status.R_NOT_PD), int(Status.DIRECT_FAILED)
_C = CONSTANTS["double"]
ACCEPT = _C["ACCEPT"]
"""Largest relative residual accepted once the iteration has reached rounding level. Realistic
models stall below 1e-13; problems stalling above 1e-12 are ill-conditioned (||X|| >> 1), where
Newton's accuracy is limited by the residual's rounding, and go to the Schur fallback instead."""
STEP = _C["STEP"]
"""A relative Newton correction below this leaves an iterate exact to rounding."""
SIGN_TOL, SIGN_UNSCALE, SIGN_MAXITER = _C["SIGN_TOL"], _C["SIGN_UNSCALE"], _C["SIGN_MAXITER"]
CHORD_STEPS = 2
"""Corrections with a kept factorization before Newton takes over (numba only, see
:func:`chord_kleinman`)."""
CHORD_BACKOFF = 63.0
"""Most samples without a chord start after failed ones (1, 3, 7, ... doubling)."""


@kernel
def input_weight(B, R, G, RinvBt, fs):
    """``RinvBt = R^-1 B'`` and ``G = B R^-1 B'``; False when R is not positive definite.
    Scratch: ``m^2``."""
    n, m = B.shape
    for i in range(m):
        for j in range(n):
            RinvBt[i, j] = B[j, i]
    Lm, _ = mat(fs, 0, m, m)
    if not solve_spd(R, RinvBt, Lm):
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
def _certified(A, X, AtX, GX, XGX, L, fs, iscr):
    """True when ``Ac = A - G X`` is provably Hurwitz (see the module docstring).
    Scratch: ``3 n^2`` + :func:`~.lyapunov.lyapunov`'s."""
    n = A.shape[0]
    S, o = mat(fs, 0, n, n)
    for i in range(n):
        for j in range(n):
            S[i, j] = 2.0 * XGX[i, j] - AtX[i, j] - AtX[j, i]
    if cholesky(X, L) and cholesky(S, L):
        return True
    Ac, o = mat(fs, o, n, n)
    Y, o = mat(fs, o, n, n)
    copy(A, Ac)
    add(Ac, GX, -1.0)
    identity(S)
    if not lyapunov(Ac, S, Y, fs[o:], iscr):
        return False
    return cholesky(Y, L)


@kernel
def newton_kleinman(A, G, Q, X, maxiter, rtol, out, fs, iscr, kept):
    """Newton-Kleinman iterations from ``X`` (overwritten with the last iterate).

    Stops when the relative residual is below ``rtol``, or when the last correction was below
    ``STEP`` relative (quadratic convergence: the new iterate is then exact to rounding) with a
    residual below ``ACCEPT``. ``out[0]`` receives the number of Lyapunov solves and ``out[1]``
    the relative residual. A non-stabilizing start is detected before a second step when
    ``Q + X0 G X0 > 0``: the first Lyapunov solution is then positive definite iff
    ``A - G X0`` is Hurwitz (a first step that already meets the stopping rule is judged by
    the certificate alone). Returns ``OK_WARM`` or a negative status of the module docstring.
    Scratch: ``7 n^2`` + :func:`_certified`'s.
    """
    n = A.shape[0]
    AtX, o = mat(fs, 0, n, n)
    GX, o = mat(fs, o, n, n)
    XGX, o = mat(fs, o, n, n)
    Ac, o = mat(fs, o, n, n)
    W, o = mat(fs, o, n, n)
    Nk, o = mat(fs, o, n, n)
    L, o = mat(fs, o, n, n)
    rest = fs[o:]
    res = _residual(A, G, Q, X, AtX, GX, XGX)
    step = np.inf
    it = 0
    while res > rtol and not (step <= STEP and res <= ACCEPT):
        if it >= maxiter or not np.isfinite(res):
            out[0], out[1] = it, res
            return NO_CONVERGENCE
        if it == 1 and cholesky(W, L) and not cholesky(X, L):  # W = Q + X0 G X0
            out[0], out[1] = it, res
            return NOT_STABILIZING
        # correction form: Ac' N + N Ac = -Res(X), X <- X + N (accurate when N << X)
        for i in range(n):
            for j in range(n):
                Ac[i, j] = A[i, j] - GX[i, j]
                W[i, j] = AtX[i, j] + AtX[j, i] - XGX[i, j] + Q[i, j]
        symmetrize(W)
        if not lyapunov_keep(Ac, W, Nk, rest, iscr, kept):
            out[0], out[1] = it, res
            return SINGULAR
        add(X, Nk, 1.0)
        it += 1
        if it == 1:
            for i in range(n):
                for j in range(n):
                    W[i, j] = Q[i, j] + XGX[i, j]
        step = fro(Nk) / max(fro(X), 1e-300)
        res = _residual(A, G, Q, X, AtX, GX, XGX)
    out[0], out[1] = it, res
    if not np.isfinite(res):
        return NO_CONVERGENCE
    if not _certified(A, X, AtX, GX, XGX, L, rest, iscr):
        return NO_CERTIFICATE
    if it > 0:   # one correction sufficed: the next problem is close, a chord worth a try
        mark_kept(kept, n, it == 1)
    return OK_WARM


@kernel
def chord_kleinman(A, G, Q, X, kept, rtol, out, fs, iscr):
    """Newton-Kleinman corrections with the operator of an earlier step: ``Ac0' N + N Ac0 =
    -Res(X)`` solved with the factorization ``kept`` by :func:`newton_kleinman` (a chord
    method: along a sampled trajectory ``Ac0`` is one or a few samples old and the residual
    shrinks by the relative change of the operator, about 1e-3 per correction at 1 kHz, for the
    price of two triangular solves instead of building and factoring the Kronecker system).

    At most ``CHORD_STEPS`` corrections; success only when the relative residual is below
    ``rtol`` (the stopping rule's rounding-level branch assumes quadratic convergence) and with
    the certificate of :func:`newton_kleinman`. ``out`` as there. Returns ``OK_WARM`` or a
    negative status. Scratch: ``4 n^2 + n (n + 1) / 2`` + :func:`_certified`'s.
    """
    n = A.shape[0]
    AtX, o = mat(fs, 0, n, n)
    GX, o = mat(fs, o, n, n)
    XGX, o = mat(fs, o, n, n)
    L, o = mat(fs, o, n, n)
    b, o = vec(fs, o, n * (n + 1) // 2)
    rest = fs[o:]
    res = _residual(A, G, Q, X, AtX, GX, XGX)
    it = 0
    while res > rtol:
        if it >= CHORD_STEPS or not np.isfinite(res):
            out[0], out[1] = it, res
            return NO_CONVERGENCE
        r = 0
        for i in range(n):   # -Res(X), symmetrized, packed as lyapunov_kept takes it
            for j in range(i, n):
                b[r] = -(AtX[i, j] + AtX[j, i] - 0.5 * (XGX[i, j] + XGX[j, i])
                         + 0.5 * (Q[i, j] + Q[j, i]))
                r += 1
        if not lyapunov_kept(kept, b, n, iscr):
            out[0], out[1] = it, res
            return SINGULAR
        add_packed(b, X, n)
        it += 1
        res = _residual(A, G, Q, X, AtX, GX, XGX)
    out[0], out[1] = it, res
    if not _certified(A, X, AtX, GX, XGX, L, rest, iscr):
        return NO_CERTIFICATE
    return OK_WARM


@leaf
def _chord_ready(kept, n):
    """Whether to try the chord start now: a usable kept factorization and no back-off
    pending (``kept[-2]`` the back-off, ``kept[-1]`` its count-down, which runs here)."""
    N = n * (n + 1) // 2
    if kept.size < N * N + N + 3 or not has_kept(kept, n):
        return False
    if kept[-1] > 0.0:
        kept[-1] -= 1.0
        return False
    return True


@leaf
def _chord_done(kept, n, ok, corrections):
    """After a chord start: a success clears the back-off (a slow one also has the next Newton
    step factor afresh); a failure doubles it, so that a sequence the kept factorization
    cannot follow pays for a failed chord on at most a few samples in a hundred."""
    if ok:
        kept[-2] = 0.0
        if corrections >= CHORD_STEPS:
            mark_kept(kept, n, False)
    else:
        kept[-2] = min(2.0 * kept[-2] + 1.0, CHORD_BACKOFF)
        kept[-1] = kept[-2]
        mark_kept(kept, n, False)


@kernel
def sign_care(A, G, Q, X, tol, maxiter, fs, iscr):
    """A stabilizing ``X`` from the matrix sign of the Hamiltonian ``[[A, -G], [-Q, -A']]``
    (Roberts 1971; Frobenius-norm scaling, Higham 1986: square roots only, as in the C).
    Returns False when the iteration breaks down (Hamiltonian eigenvalues on or near the
    imaginary axis).
    Scratch: ``17 n^2`` floats, ``2 n`` ints."""
    n = A.shape[0]
    n2 = 2 * n
    Z, o = mat(fs, 0, n2, n2)
    Zi, o = mat(fs, o, n2, n2)
    work, o = mat(fs, o, n2, n2)
    piv = iscr[:n2]
    for i in range(n):
        for j in range(n):
            Z[i, j] = A[i, j]
            Z[i, n + j] = -G[i, j]
            Z[n + i, j] = -Q[i, j]
            Z[n + i, n + j] = -A[j, i]
    scaling = True
    converged = False
    for _ in range(maxiter):
        if inverse(Z, Zi, work, piv) == -np.inf:
            return False
        c = np.sqrt(fro(Zi) / fro(Z)) if scaling else 1.0   # norm scaling (Higham 1986)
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
        if diff <= SIGN_UNSCALE * SIGN_UNSCALE * size:
            scaling = False
        if diff <= tol * tol * size:
            converged = True
            break
    if not converged:
        return False
    # sign(H) [I; X] = -[I; X]:  [W12; W22 + I] X = -[W11 + I; W21]  (least squares)
    Mm, o = mat(fs, o, n2, n)
    Nn, o = mat(fs, o, n2, n)
    MtM, o = mat(fs, o, n, n)
    for i in range(n):
        for j in range(n):
            Mm[i, j] = Z[i, n + j]
            Mm[n + i, j] = Z[n + i, n + j] + (1.0 if i == j else 0.0)
            Nn[i, j] = -(Z[i, j] + (1.0 if i == j else 0.0))
            Nn[n + i, j] = -Z[n + i, j]
    matmul_tn(Mm, Mm, MtM)
    matmul_tn(Mm, Nn, X)
    if not lu_factor(MtM, piv):
        return False
    lu_solve_columns(MtM, piv, X)
    symmetrize(X)
    return all_finite(X)


@leaf
def extrapolate(X, Xp, Xpp, warm, Xw):
    """The next solution predicted from the last ones along a smooth sequence of problems:
    ``Xw = 3 X - 3 Xp + Xpp`` (``warm >= 3``, error third order in the step) or ``2 X - Xp``
    (``warm == 2``, second order), so that one Newton step finishes it."""
    n = X.shape[0]
    for i in range(n):
        for j in range(n):
            if warm >= 3:
                Xw[i, j] = 3.0 * (X[i, j] - Xp[i, j]) + Xpp[i, j]
            else:
                Xw[i, j] = 2.0 * X[i, j] - Xp[i, j]


@leaf
def shift(Xw, X, Xp, Xpp):
    """Accept ``Xw``: ``Xpp <- Xp <- X <- Xw``."""
    copy(Xp, Xpp)
    copy(X, Xp)
    copy(Xw, X)


@kernel
def care_solve(A, B, Q, R, X, Xp, Xpp, K, warm, maxiter, rtol, out, fs, iscr, kept):
    """Solve the CARE into ``X`` and ``K = R^-1 B'X``.

    Parameters
    ----------
    X, Xp, Xpp : (n, n)
        In: the last three solutions, the warm start when ``warm >= 1`` (``warm >= 2``: Newton
        starts from their extrapolation first, see :func:`extrapolate`). Out: the solution in
        ``X``, the older ones shifted; unchanged when the status is negative.
    out : (2,) float array
        Lyapunov solves done and final relative residual.
    kept : 1-D float array
        The last Kronecker factorization of the Newton step, kept between calls (see
        :func:`chord_kleinman`; empty: none kept).
    fs, iscr : float and int scratch (see :func:`scratch_size`).

    Returns
    -------
    int
        A status of the module docstring.
    """
    n, m = B.shape
    G, o = mat(fs, 0, n, n)
    RinvBt, o = mat(fs, o, m, n)
    Xw, o = mat(fs, o, n, n)
    rest = fs[o:]
    if not input_weight(B, R, G, RinvBt, rest):
        return R_NOT_PD
    done = 0.0
    status = NOT_STABILIZING
    if n == 2 and m == 1:
        if care_closed_form_2x1(A, B, G, Q, R, Xw, rest, iscr):
            status = newton_kleinman(A, G, Q, Xw, maxiter, rtol, out, rest, iscr, kept[:0])
            done = out[0]
            if status == OK_WARM:
                status = OK_CLOSED_FORM
    if status < 0 and warm >= 2 and _chord_ready(kept, n):
        # the extrapolated start finished with the kept factorization
        extrapolate(X, Xp, Xpp, warm, Xw)
        status = chord_kleinman(A, G, Q, Xw, kept, rtol, out, rest, iscr)
        done = out[0]
        _chord_done(kept, n, status == OK_WARM, out[0])
    if status < 0:
        # 0: Newton from the extrapolated warm start; 1: from the warm start; 2: sign + Newton
        for attempt in range(3):
            if attempt == 0:
                if warm < 2:
                    continue
                extrapolate(X, Xp, Xpp, warm, Xw)
            elif attempt == 1:
                if warm < 1:
                    continue
                copy(X, Xw)
            elif not sign_care(A, G, Q, Xw, SIGN_TOL, SIGN_MAXITER, rest, iscr):
                return DIRECT_FAILED
            status = newton_kleinman(A, G, Q, Xw, maxiter, rtol, out, rest, iscr, kept)
            out[0] += done
            done = out[0]
            if status == OK_WARM:
                status = OK_WARM if attempt < 2 else OK_DIRECT
                break
    if status < 0:
        return status
    shift(Xw, X, Xp, Xpp)
    matmul(RinvBt, X, K)
    return status


def scratch_size(n: int, m: int) -> tuple[int, int]:
    """Float and int scratch that :func:`care_solve` needs (an upper bound)."""
    lyap_f, lyap_i = lyapunov_scratch(n)
    newton = 7 * n * n + 3 * n * n + lyap_f
    sign = 17 * n * n
    closed = 48 + lyap_f
    return 2 * n * n + m * n + max(m * m, newton, sign, closed), max(lyap_i, 2 * n, 8)

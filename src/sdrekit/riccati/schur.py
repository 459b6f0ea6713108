"""Direct Riccati solvers: SciPy's Schur/QZ method behind the shared validator and checks."""

from __future__ import annotations

import warnings
from contextlib import contextmanager

import numpy as np
import scipy.linalg as sla

from ..exceptions import RiccatiError
from ._checks import (
    check_solution,
    cross_reduced,
    explain,
    reduce_descriptor,
    strictly_stable,
    validate_general,
)

__all__ = ["care", "dare", "solve_general"]


def _exact_zero(p) -> bool:
    """``Q = 0``, no cross term and a stable open loop: ``X = 0`` is the stabilizing solution."""
    if np.any(p.Q) or p.N is not None:
        return False
    if p.discrete:
        try:
            np.linalg.cholesky(p.R)
        except np.linalg.LinAlgError:
            return False
    eigs = (sla.eigvals(p.A, p.E) if p.E is not None else np.linalg.eigvals(p.A))
    return np.all(np.isfinite(eigs)) and strictly_stable(eigs, discrete=p.discrete)


def _flush(M):
    """``M`` with entries below ``eps^2 max|M|`` set to zero, for SciPy's solve only (the
    result is certified on the original data): subnormal entries otherwise overflow SciPy's
    balancing and return garbage; the change is far below rounding."""
    if M is None or not M.size:
        return M
    small = np.abs(M) < np.finfo(float).eps ** 2 * np.max(np.abs(M))
    if not np.any(small):
        return M
    out = M.copy()
    out[small] = 0
    return out


def _sda(p, maxiter: int = 60):
    """Structure-preserving doubling for a real or complex DARE without ``E`` (Chu, Fan, Lin
    2005): ``X = lim H_k``, or None when it breaks down or does not converge."""
    A, Q = cross_reduced(p.A, p.B, p.Q, p.R, p.N)
    n = A.shape[0]
    try:
        G = p.B @ np.linalg.solve(p.R, p.B.conj().T)
        H = Q.copy()
        eye = np.eye(n)
        with np.errstate(all="ignore"):
            for _ in range(maxiter):
                W = eye + G @ H
                WA = np.linalg.solve(W, A)
                WG = np.linalg.solve(W, G)
                Hn = H + A.conj().T @ H @ WA
                G = G + A @ WG @ A.conj().T
                A = A @ WA
                done = np.linalg.norm(Hn - H) <= 1e-15 * np.linalg.norm(Hn)
                H = 0.5 * (Hn + Hn.conj().T)
                if not np.all(np.isfinite(H)):
                    return None
                if done:
                    return H
    except np.linalg.LinAlgError:
        return None
    return None


@contextmanager
def _quiet():
    """SciPy's solve quietly: its ill-conditioning warnings and floating-point flags would only
    be noise, since :func:`check_solution` certifies (or refuses, saying why) every answer."""
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", sla.LinAlgWarning)
        yield


def solve_general(A, B, Q, R, N=None, E=None, *, discrete: bool, residual_tol=None):
    """Validate, solve by SciPy and certify a general problem; returns ``X, K, eigs``."""
    p = validate_general(A, B, Q, R, N, E, discrete=discrete)
    n, m = p.B.shape
    dtype = np.result_type(p.A, p.B, p.Q, p.R, *(M for M in (p.N, p.E) if M is not None))
    if _exact_zero(p):
        eigs = sla.eigvals(p.A, p.E) if p.E is not None else np.linalg.eigvals(p.A)
        return np.zeros((n, n), dtype), np.zeros((m, n), dtype), eigs
    solver = sla.solve_discrete_are if discrete else sla.solve_continuous_are
    red, back, forward = reduce_descriptor(p)
    failure = None
    try:
        with _quiet():
            X = solver(*(_flush(M) for M in (p.A, p.B, p.Q, p.R)), e=_flush(p.E),
                       s=_flush(p.N))
        Y, K, eigs = check_solution(forward(X), red.A, red.B, red.Q, red.R, discrete=discrete,
                                    residual_tol=residual_tol, N=red.N)
    except (np.linalg.LinAlgError, ValueError) as exc:
        failure = exc
    if failure is not None and p.E is not None:
        # SciPy failed on the pencil (it does for some complex descriptor problems): its solve
        # of the equivalent problem without E, certified the same way
        try:
            with _quiet():
                Y = solver(*(_flush(M) for M in (red.A, red.B, red.Q, red.R)), s=_flush(red.N))
            Y, K, eigs = check_solution(Y, red.A, red.B, red.Q, red.R, discrete=discrete,
                                        residual_tol=residual_tol, N=red.N)
            failure = None
        except (np.linalg.LinAlgError, ValueError):
            pass
    if failure is not None:
        # SciPy failed or its answer was refused: for the DARE, structure-preserving doubling,
        # certified by the same checks; otherwise say why
        Y = _sda(red) if discrete else None
        if Y is None:
            if isinstance(failure, RiccatiError) and not str(failure).endswith(
                    "(problem too ill-conditioned)"):
                raise failure
            raise RiccatiError("no stabilizing solution: " + explain(
                red.A, red.B, red.Q, red.R, red.N, discrete=discrete)) from failure
        try:
            Y, K, eigs = check_solution(Y, red.A, red.B, red.Q, red.R, discrete=True,
                                        residual_tol=residual_tol, N=red.N)
        except np.linalg.LinAlgError:
            if isinstance(failure, RiccatiError):
                raise failure from None
            raise RiccatiError("no stabilizing solution: " + explain(
                red.A, red.B, red.Q, red.R, red.N, discrete=True)) from failure
    X = back(Y)
    if p.E is not None and discrete:
        K = K @ p.E  # the reduced problem's gain acts on E x
    return X, K, eigs


def care(A, B, Q, R, *, N=None, E=None, residual_tol: float | None = None
         ) -> tuple[np.ndarray, np.ndarray]:
    """Stabilizing solution of ``A'XE + E'XA - (E'XB + N) R^-1 (B'XE + N') + Q = 0`` and gain
    ``K = R^-1 (B'XE + N')``; with the defaults ``N = 0``, ``E = I`` it is
    ``A'X + XA - XB R^-1 B'X + Q = 0``.

    Parameters
    ----------
    A : (n, n)
    B : (n, m)
    Q : (n, n) Hermitian; may be indefinite (the solution is certified stabilizing)
    R : (m, m) positive definite
    N : (n, m), optional
        Cross weight of ``2 x'N u`` in the cost (``S`` in python-control's ``care``, ``s`` in
        SciPy).
    E : (n, n), optional
        Nonsingular descriptor matrix of ``E x' = A x + B u``.
    residual_tol : float, optional
        Relative residual (or forward-error estimate) accepted, default 1e-8.

    Complex data is supported (``'`` is then the conjugate transpose).

    Returns
    -------
    X : (n, n) Hermitian solution
    K : (m, n) gain, ``u = -K x``

    Raises
    ------
    ValueError
        Naming the argument with the wrong shape or property.
    RiccatiError
        When no stabilizing solution exists (the message says why) or the result is inaccurate.
    """
    X, K, _ = solve_general(A, B, Q, R, N, E, discrete=False, residual_tol=residual_tol)
    return X, K


def dare(A, B, Q, R, *, N=None, E=None, residual_tol: float | None = None
         ) -> tuple[np.ndarray, np.ndarray]:
    """Stabilizing solution of ``A'XA - E'XE - (A'XB + N)(R + B'XB)^-1 (B'XA + N') + Q = 0``
    (with ``N = 0``, ``E = I``: ``X = A'XA - A'XB (R + B'XB)^-1 B'XA + Q``, thesis (4.7)) and
    gain ``K = (R + B'XB)^-1 (B'XA + N')``.

    ``R`` need only be Hermitian with ``R + B'XB`` positive definite at the solution. Other
    arguments, returns and errors as :func:`care`.
    """
    X, K, _ = solve_general(A, B, Q, R, N, E, discrete=True, residual_tol=residual_tol)
    return X, K

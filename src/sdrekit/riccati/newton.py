"""Warm-started Riccati solvers: Newton-Kleinman for the CARE, Hewer's iteration for the DARE.

Each solve runs compiled (:mod:`sdrekit._jit`): Newton from the warm start ``X0`` when it is
given and its gain stabilizes, otherwise a direct solve (matrix sign function for the CARE,
structure-preserving doubling for the DARE) polished by Newton steps. Every accepted result has
a small relative residual and a stabilization certificate; when none is reached the solve falls
back to SciPy's Schur method (:func:`~sdrekit.riccati.care`), which also explains a problem
that has no stabilizing solution. The path taken is reported.

Lyapunov and Stein steps use symmetric-Kronecker LU up to ``KRONECKER_MAX_N`` states and SciPy's
Bartels-Stewart solvers beyond (a Python loop, with the same checks).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ._checks import validate
from .schur import care, dare

__all__ = ["care_newton", "dare_newton", "NewtonInfo", "KRONECKER_MAX_N", "STATUS_REASONS"]

KRONECKER_MAX_N = 12
"""Largest state dimension solved by the compiled Kronecker path."""

STATUS_REASONS = {
    -1: "the warm-start gain does not stabilize and the direct solve failed",
    -2: "the Newton iteration did not converge",
    -3: "a Lyapunov step was singular",
    -4: "no stabilization certificate for the iterate",
    -5: "R (or R + B'XB) is not positive definite",
    -6: "the direct iteration broke down (Hamiltonian eigenvalues near the stability boundary)",
    -7: "the zero-order-hold discretization failed",
    -8: "A(x) or B(x) is not finite",
    -9: "x is not finite",
}
"""Why the compiled path declined, by status code."""


@dataclass(frozen=True)
class NewtonInfo:
    """How a warm-started solve went.

    Attributes
    ----------
    path : str
        ``"newton"`` / ``"hewer"`` (from the warm start), ``"sign"`` / ``"sda"`` (direct solve
        polished by Newton steps), ``"closed-form"`` (CARE with two states and one input, see
        :mod:`sdrekit._jit.care2`) or ``"schur"`` (SciPy fallback).
    iterations : int
        Lyapunov / Stein solves done.
    residual : float
        Relative residual of the accepted solution (NaN after the Schur fallback).
    reason : str
        Why the fast path was not used, when ``path == "schur"``.
    """

    path: str
    iterations: int
    residual: float
    reason: str = ""


_PATHS = {False: ("newton", "sign", "closed-form"), True: ("hewer", "sda")}


def _solve(A, B, Q, R, X0, discrete, rtol, maxiter):
    A, B, Q, R = validate(A, B, Q, R)
    n, m = B.shape
    if X0 is not None:
        X0 = np.asarray(X0, dtype=float)
        if X0.shape != (n, n):
            raise ValueError(f"X0 must be ({n}, {n}), got {X0.shape}")
    if n > KRONECKER_MAX_N:
        result = _newton_scipy(A, B, Q, R, X0, discrete, rtol, maxiter)
        if result is not None:
            return result
        reason = "the Newton iteration did not converge to a certified solution"
    else:
        from .workspace import RiccatiWorkspace

        ws = RiccatiWorkspace(n, m, dt=1.0 if discrete else None, rtol=rtol, maxiter=maxiter)
        ws.A[:], ws.B[:], ws.Q[:], ws.R[:] = A, B, Q, R
        if discrete:
            ws.Ad[:], ws.Bd[:] = A, B
            ws.iws[ws._k.I_METHOD] = 0  # the matrices are already discrete: no discretization
        if X0 is not None:
            ws.X[:] = X0
            ws.warm = True
        status = ws.step(np.zeros(n))
        if status >= 0:
            return ws.X.copy(), ws.K.copy(), NewtonInfo(_PATHS[discrete][status], ws.iterations,
                                                        ws.residual)
        reason = STATUS_REASONS.get(status, f"status {status}")
    X, K = (dare if discrete else care)(A, B, Q, R)
    return X, K, NewtonInfo("schur", 0, float("nan"), reason)


def care_newton(A, B, Q, R, X0=None, *, rtol: float = 1e-13, maxiter: int = 50):
    """Stabilizing CARE solution by Newton-Kleinman, warm-started from ``X0``.

    Parameters
    ----------
    A, B, Q, R : arrays
        As for :func:`~sdrekit.riccati.care`.
    X0 : (n, n), optional
        Warm start, typically the solution at a nearby state. Used when its gain stabilizes
        (checked); otherwise the solve is direct.
    rtol : float
        Relative residual at which the iteration stops (results stalled by rounding above it
        are accepted up to 1e-11).
    maxiter : int
        Newton steps allowed per attempt.

    Returns
    -------
    X : (n, n)
    K : (m, n), ``K = R^-1 B'X``
    info : NewtonInfo

    Raises
    ------
    RiccatiError
        From the Schur fallback, when no stabilizing solution exists (the message says why).
    """
    return _solve(A, B, Q, R, X0, False, rtol, maxiter)


def dare_newton(A, B, Q, R, X0=None, *, rtol: float = 1e-13, maxiter: int = 50):
    """Stabilizing DARE solution by Hewer's iteration, warm-started from ``X0``; the direct
    solve is structure-preserving doubling. Arguments, returns and errors as
    :func:`care_newton`, with ``K = (R + B'XB)^-1 B'XA``."""
    return _solve(A, B, Q, R, X0, True, rtol, maxiter)


def _newton_scipy(A, B, Q, R, X0, discrete, rtol, maxiter):
    """Newton / Hewer with SciPy's Bartels-Stewart Lyapunov solvers, for large ``n``; None when
    there is no usable warm start or no certified convergence."""
    if X0 is None:
        return None
    X = 0.5 * (X0 + X0.T)
    prev = np.inf
    for it in range(maxiter + 1):
        if discrete:
            K = np.linalg.solve(R + B.T @ X @ B, B.T @ X @ A)
            res = A.T @ X @ A - X - (B.T @ X @ A).T @ K + Q
            scale = (np.linalg.norm(Q) + np.linalg.norm(A.T @ X @ A) + np.linalg.norm(X)
                     + np.linalg.norm((B.T @ X @ A).T @ K))
        else:
            K = np.linalg.solve(R, B.T @ X)
            XGX = X @ B @ K
            res = A.T @ X + X @ A - XGX + Q
            scale = np.linalg.norm(Q) + 2 * np.linalg.norm(A.T @ X) + np.linalg.norm(XGX)
        rel = np.linalg.norm(res) / max(scale, 1e-300)
        if not np.isfinite(rel):
            return None
        if rel <= rtol or (it > 0 and rel <= 1e-11 and rel > 0.25 * prev):
            break
        if it == maxiter:
            return None
        prev = rel
        Ac = A - B @ K
        W = Q + K.T @ R @ K
        if discrete:
            new = sla.solve_discrete_lyapunov(Ac.T, W)
        else:
            new = sla.solve_continuous_lyapunov(Ac.T, -W)
        X = 0.5 * (new + new.T)
        if it == 0 and _is_pd(W) and not _is_pd(X):
            return None  # W > 0 but X is not: the warm gain does not stabilize
    Ac = A - B @ K
    radius = np.max(np.abs(np.linalg.eigvals(Ac))) if discrete else None
    stable = radius < 1 if discrete else np.max(np.linalg.eigvals(Ac).real) < 0
    if not stable:
        return None
    return X, K, NewtonInfo("hewer" if discrete else "newton", it, float(rel))


def _is_pd(M) -> bool:
    try:
        np.linalg.cholesky(M)
    except np.linalg.LinAlgError:
        return False
    return True

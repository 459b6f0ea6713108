"""The one validator and the post-solve checks shared by every Riccati entry point."""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from .._validation import as_matrix, as_symmetric
from ..exceptions import RiccatiError

_RESIDUAL_RTOL = 1e-8


def validate(A, B, Q, R) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Return float64 ``A (n, n), B (n, m), Q (n, n) >= 0, R (m, m) > 0`` or raise ValueError."""
    A = as_matrix("A", A)
    n = A.shape[0]
    A = as_matrix("A", A, (n, n))
    B = as_matrix("B", B, (n, None))
    m = B.shape[1]
    Q = as_symmetric("Q", Q, n, definite="semi")
    R = as_symmetric("R", R, m, definite="positive")
    return A, B, Q, R


def _rank_deficient(M: np.ndarray, n: int) -> bool:
    s = np.linalg.svd(M, compute_uv=False)
    return s.size < n or s[n - 1] <= 1e-10 * max(1.0, s[0])


def diagnose(A, B, Q, *, discrete: bool) -> str:
    """Say why no stabilizing solution exists (PBH tests), or that the solver failed."""
    n = A.shape[0]
    eye = np.eye(n)
    for lam in np.linalg.eigvals(A):
        unstable = abs(lam) >= 1 - 1e-10 if discrete else lam.real >= -1e-10
        on_boundary = abs(abs(lam) - 1) < 1e-8 if discrete else abs(lam.real) < 1e-8
        if unstable and _rank_deficient(np.hstack([A - lam * eye, B]), n):
            return (f"(A, B) is not stabilizable: the mode at eigenvalue {lam:.6g} is "
                    "unstable and uncontrollable")
        if on_boundary and _rank_deficient(np.vstack([A - lam * eye, Q]), n):
            where = "unit circle" if discrete else "imaginary axis"
            return (f"(Q, A) has an unobservable mode on the {where} at {lam:.6g}: the "
                    "Hamiltonian has eigenvalues on it")
    return "the solver did not converge to a stabilizing solution (problem too ill-conditioned)"


_STABILITY_MARGIN = 1e-8


def strictly_stable(eigs: np.ndarray, *, discrete: bool) -> bool:
    """Closed-loop eigenvalues clear of the stability boundary by a relative margin: a pole
    within 1e-8 of it means the "stabilizing" solution is numerically infinite."""
    if discrete:
        return bool(np.max(np.abs(eigs)) < 1.0 - _STABILITY_MARGIN)
    scale = max(1.0, float(np.max(np.abs(eigs))))
    return bool(np.max(eigs.real) < -_STABILITY_MARGIN * scale)


def relative_residual(X, A, B, Q, R, *, discrete: bool) -> float:
    res = residual(X, A, B, Q, R, discrete=discrete)
    XB = X @ B
    quad = XB @ np.linalg.solve(R + (B.T @ XB if discrete else 0.0), XB.T)
    lin = A.T @ X @ A if discrete else A.T @ X
    scale = np.linalg.norm(Q) + np.linalg.norm(lin) + np.linalg.norm(X) + np.linalg.norm(quad)
    return float(np.linalg.norm(res) / max(scale, 1e-300))


def gain(X, A, B, R, *, discrete: bool) -> np.ndarray:
    """``K = R^-1 B'X`` (continuous) or ``(R + B'XB)^-1 B'XA`` (discrete)."""
    if discrete:
        return np.linalg.solve(R + B.T @ X @ B, B.T @ X @ A)
    return np.linalg.solve(R, B.T @ X)


def lyapunov_update(K, A, B, Q, R, *, discrete: bool) -> tuple[np.ndarray, np.ndarray]:
    """The Newton-Kleinman (continuous) or Hewer (discrete) update for the gain ``K``: the
    solution of the closed loop's Lyapunov (Stein) equation with ``W = Q + K'RK``; returns
    ``(X, W)``."""
    Ac = A - B @ K
    W = Q + K.T @ R @ K
    if discrete:
        new = sla.solve_discrete_lyapunov(Ac.T, W)
    else:
        new = sla.solve_continuous_lyapunov(Ac.T, -W)
    return 0.5 * (new + new.T), W


def _newton_step(X, A, B, Q, R, *, discrete: bool) -> np.ndarray:
    """One Newton-Kleinman (continuous) or Hewer (discrete) step from a stabilizing X."""
    return lyapunov_update(gain(X, A, B, R, discrete=discrete), A, B, Q, R,
                           discrete=discrete)[0]


def check_solution(X, A, B, Q, R, *, discrete: bool, residual_tol: float | None = None,
                   refinements: int = 3):
    """Return ``(X, K, E)`` with X symmetrized and refined by Newton steps when its residual is
    above tolerance; raise RiccatiError unless it is finite, accurate and stabilizing."""
    tol = _RESIDUAL_RTOL if residual_tol is None else residual_tol
    X = 0.5 * (X + X.T)
    for attempt in range(refinements + 1):
        if not np.all(np.isfinite(X)):
            raise RiccatiError("no stabilizing solution: " + diagnose(A, B, Q, discrete=discrete))
        K = gain(X, A, B, R, discrete=discrete)
        closed = np.linalg.eigvals(A - B @ K)
        if not strictly_stable(closed, discrete=discrete):
            raise RiccatiError("no stabilizing solution: " + diagnose(A, B, Q, discrete=discrete))
        rel = relative_residual(X, A, B, Q, R, discrete=discrete)
        if rel <= tol:
            return X, K, closed
        if attempt < refinements:
            X = _newton_step(X, A, B, Q, R, discrete=discrete)
    raise RiccatiError(f"Riccati solution inaccurate: relative residual {rel:.2e} > {tol:.0e} "
                       f"after {refinements} Newton refinements (ill-conditioned problem)")


def residual(X, A, B, Q, R, *, discrete: bool) -> np.ndarray:
    """The Riccati residual: CARE ``A'X + XA - XB R^-1 B'X + Q`` or DARE
    ``A'XA - X - A'XB (R + B'XB)^-1 B'XA + Q``."""
    if discrete:
        BtXA = B.T @ X @ A
        return A.T @ X @ A - X - BtXA.T @ np.linalg.solve(R + B.T @ X @ B, BtXA) + Q
    XB = X @ B
    return A.T @ X + X @ A - XB @ np.linalg.solve(R, XB.T) + Q

"""The fixed-point DARE recursion of thesis (4.7), warm-started as in Appendix A."""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from .._validation import as_matrix, positive, positive_int
from ..exceptions import RiccatiError
from ._checks import gain, validate

__all__ = ["dare_fixed_point", "FixedPointInfo"]


@dataclass(frozen=True)
class FixedPointInfo:
    """How a fixed-point run ended: iterations done, last relative step, converged or not."""

    iterations: int
    step: float
    converged: bool
    spectral_radius: float = float("nan")
    """Of the closed loop ``A - B K`` with the returned gain."""
    certified: bool = False
    """The generated C's certificate: ``Ac'X Ac - X = -(Q + K'RK)`` has a solution ``X > 0``
    (Cholesky, pivots above ``CHOLESKY_MARGIN n max(diag)``), so ``Ac = A - B K`` is Schur
    stable."""

    @property
    def stabilizing(self) -> bool:
        """Whether the returned gain is certified stabilizing (the C's test, see
        :attr:`certified`) with spectral radius below 1 - 1e-8."""
        return bool(self.certified and self.spectral_radius < 1.0 - 1e-8)

    @property
    def flags(self) -> tuple[str, ...]:
        """The generated C's step flags for this run: ``NOT_CONVERGED`` (the budget ended
        before ``tol``), ``FAILED`` (the gain is not certified: the failure policy applies)."""
        return (("NOT_CONVERGED",) if not self.converged else ()) + \
            (("FAILED",) if not self.stabilizing else ())


def dare_fixed_point(A, B, Q, R, P0=None, *, iterations: int = 100, tol: float = 1e-12):
    """Iterate ``P <- Q + A'PA - A'PB (R + B'PB)^-1 B'PA`` (thesis (4.7)).

    Parameters
    ----------
    P0 : (n, n), optional
        Warm start (the previous step's P); defaults to ``Q``.
    iterations : int
        Maximum number of iterations (the thesis uses 100 at start, 20 per control step).
    tol : float
        Stop when the relative change of P falls below it.

    Returns
    -------
    P : (n, n)
    K : (m, n), ``K = (R + B'PB)^-1 B'PA``
    info : FixedPointInfo
        Not converged after ``iterations`` is reported here, not raised: the thesis's method
        deliberately runs a fixed budget. ``info.stabilizing`` says whether the gain
        stabilizes: check it before using ``K``.
    """
    A, B, Q, R = validate(A, B, Q, R)
    iterations = positive_int("iterations", iterations)
    tol = positive("tol", tol, allow_zero=True)
    P = Q.copy() if P0 is None else as_matrix("P0", P0, Q.shape)
    step = np.inf
    k = 0
    for k in range(1, iterations + 1):
        BtPA = B.T @ P @ A
        new = Q + A.T @ P @ A - BtPA.T @ np.linalg.solve(R + B.T @ P @ B, BtPA)
        new = 0.5 * (new + new.T)
        step = np.linalg.norm(new - P) / max(np.linalg.norm(new), 1e-300)
        P = new
        if not np.all(np.isfinite(P)):
            raise RiccatiError(f"fixed-point DARE recursion diverged after {k} iterations")
        if step < tol:
            break
    K = gain(P, A, B, R, discrete=True)
    Ac = A - B @ K
    eigs = np.linalg.eigvals(Ac)
    rho = float(np.max(np.abs(eigs))) if np.all(np.isfinite(eigs)) else float("inf")
    certified = bool(np.isfinite(rho)) and _stein_certified(Ac, Q + K.T @ R @ K)
    return P, K, FixedPointInfo(k, float(step), bool(step < tol), rho, certified)


def _stein_certified(Ac, W) -> bool:
    """``Ac'X Ac - X = -W`` has a solution ``X > 0`` by the margin of :mod:`sdrekit._jit.algorithm`
    (the generated C's fixed-point certificate)."""
    from scipy.linalg import LinAlgWarning, solve_discrete_lyapunov

    from .._jit.algorithm import CONSTANTS

    margin = CONSTANTS["double"]["CHOLESKY_MARGIN"]
    W = 0.5 * (W + W.T)
    try:
        with warnings.catch_warnings():  # an ill-conditioned solve is judged below
            warnings.simplefilter("ignore", LinAlgWarning)
            warnings.simplefilter("ignore", RuntimeWarning)
            X = solve_discrete_lyapunov(Ac.T, W)
    except (np.linalg.LinAlgError, ValueError):
        return False
    X = 0.5 * (X + X.T)
    if not np.all(np.isfinite(X)):
        return False
    D = X - Ac.T @ X @ Ac
    if np.linalg.norm(D - W) > 1e-8 * max(np.linalg.norm(W), 1e-300):
        # an inaccurate solve proves nothing by itself: X > 0 certifies only with the
        # X - Ac'X Ac > 0 it actually gives
        if not _cholesky_margin(0.5 * (D + D.T), margin):
            return False
    return _cholesky_margin(X, margin)


def _cholesky_margin(X, margin: float) -> bool:
    """Cholesky accepting a pivot only above ``margin n max(diag)`` (as the kernels and C)."""
    n = X.shape[0]
    floor = margin * n * max(float(np.max(np.diag(X))), 0.0)
    L = np.zeros_like(X)
    for j in range(n):
        d = X[j, j] - L[j, :j] @ L[j, :j]
        if not d > floor:
            return False
        L[j, j] = np.sqrt(d)
        L[j + 1:, j] = (X[j + 1:, j] - L[j + 1:, :j] @ L[j, :j]) / L[j, j]
    return True

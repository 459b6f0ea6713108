"""Direct Riccati solvers: SciPy's Schur/QZ method behind the shared validator."""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from ..exceptions import RiccatiError
from ._checks import check_solution, diagnose, validate

__all__ = ["care", "dare"]


def _solve(A, B, Q, R, *, discrete: bool, residual_tol: float | None):
    A, B, Q, R = validate(A, B, Q, R)
    solver = sla.solve_discrete_are if discrete else sla.solve_continuous_are
    try:
        X = solver(A, B, Q, R)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise RiccatiError("no stabilizing solution: " + diagnose(A, B, Q, discrete=discrete)) \
            from exc
    X, K, _ = check_solution(X, A, B, Q, R, discrete=discrete, residual_tol=residual_tol)
    return X, K


def care(A, B, Q, R, *, residual_tol: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Stabilizing solution of ``A'X + XA - XB R^-1 B'X + Q = 0`` and gain ``K = R^-1 B'X``.

    Returns
    -------
    X : (n, n) symmetric solution
    K : (m, n) gain, ``u = -K x``

    Raises
    ------
    ValueError
        Naming the argument with the wrong shape or property.
    RiccatiError
        When no stabilizing solution exists (the message says why) or the result is inaccurate.
    """
    return _solve(A, B, Q, R, discrete=False, residual_tol=residual_tol)


def dare(A, B, Q, R, *, residual_tol: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Stabilizing solution of ``X = A'XA - A'XB (R + B'XB)^-1 B'XA + Q`` (thesis (4.7)) and
    gain ``K = (R + B'XB)^-1 B'XA``.

    Returns and raises as :func:`care`.
    """
    return _solve(A, B, Q, R, discrete=True, residual_tol=residual_tol)

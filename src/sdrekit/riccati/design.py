"""LQR design functions with python-control's conventions: ``K, S, E`` and ``u = -K x``."""

from __future__ import annotations

import numpy as np

from .schur import care, dare

__all__ = ["lqr", "dlqr"]


def lqr(A, B, Q, R) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Continuous LQR: gain ``K``, Riccati solution ``S``, closed-loop eigenvalues ``E``.

    Minimizes ``int x'Qx + u'Ru dt`` with ``u = -K x`` (same as ``control.lqr``).
    """
    S, K = care(A, B, Q, R)
    E = np.linalg.eigvals(np.asarray(A, dtype=float) - np.asarray(B, dtype=float).reshape(
        S.shape[0], -1) @ K)
    return K, S, E


def dlqr(A, B, Q, R) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Discrete LQR for ``x[k+1] = A x[k] + B u[k]``: ``K, S, E`` as in ``control.dlqr``."""
    S, K = dare(A, B, Q, R)
    E = np.linalg.eigvals(np.asarray(A, dtype=float) - np.asarray(B, dtype=float).reshape(
        S.shape[0], -1) @ K)
    return K, S, E

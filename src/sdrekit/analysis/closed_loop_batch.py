"""Closed-loop gains and eigenvalues at many states at once, in NumPy (for surfaces and region
scans). :func:`sdrekit.riccati.care_batch` solves the same equations compiled with numba, faster
but with a compile on first use; this module needs nothing beyond NumPy.

Three methods, all returning the stabilizing gain ``K`` and closed-loop eigenvalues ``E``:

* ``"closed-form"`` (n = 2, m = 1): the closed-loop poles are the stable eigenvalues of the
  Hamiltonian ``H = [[A, -B R^-1 B'], [-Q, -A']]``, whose characteristic polynomial is
  ``s^4 - tr(H^2)/2 s^2 + det H``; the unique single-input gain placing them is Ackermann's
  ``K = [0 1] [B, AB]^-1 (A^2 + a1 A + a0 I)``. Vectorized over the batch, no eigen-solver.
* ``"hamiltonian"`` (any n, m): batched eigenvectors of ``H``, ``X = U2 U1^-1`` from the stable
  invariant subspace, ``K = R^-1 B' X``, residual checked.
* ``"loop"``: :func:`sdrekit.riccati.care` point by point (validated, Newton-refined).

Points where a vectorized method is not reliable (uncontrollable pair, Hamiltonian eigenvalues near
the imaginary axis, large residual) are re-solved by ``"loop"``; points where no stabilizing
solution exists are reported in ``ok`` with the reason, never as silent NaN.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..exceptions import RiccatiError
from ..riccati import care

__all__ = ["ClosedLoopBatch", "closed_loop_batch", "sort_eigenvalues"]

_METHODS = ("auto", "closed-form", "hamiltonian", "loop")


@dataclass(frozen=True)
class ClosedLoopBatch:
    """Gains and closed-loop eigenvalues at N states.

    Attributes
    ----------
    K : (N, m, n); NaN where ``ok`` is False
    E : (N, n) complex closed-loop eigenvalues, sorted by :func:`sort_eigenvalues`
    ok : (N,) bool
    method : (N,) str, which method produced each point (``"closed-form"``, ``"hamiltonian"``,
        ``"loop"``, or ``"failed"``)
    reasons : dict index -> message for the failed points
    """

    K: np.ndarray
    E: np.ndarray
    ok: np.ndarray
    method: np.ndarray
    reasons: dict

    @property
    def det(self) -> np.ndarray:
        """``det(A - BK)`` = product of the closed-loop eigenvalues."""
        return np.prod(self.E, axis=1).real


def _broadcast(name, M, N, shape):
    M = np.asarray(M, dtype=float)
    if M.shape == shape:
        return np.broadcast_to(M, (N, *shape))
    if M.shape == (N, *shape):
        return M
    raise ValueError(f"{name} must be {shape} or ({N}, {shape[0]}, {shape[1]}), got {M.shape}")


def sort_eigenvalues(E: np.ndarray) -> np.ndarray:
    """Sort each row by increasing real part (as MATLAB's ``eig`` orders a symmetric matrix, the
    thesis's "first" and "second" eigenvalue), a conjugate pair as ``a + bi, a - bi``; real
    parts equal to 9 significant digits count as ties."""
    E = np.asarray(E)
    re = E.real
    scale = np.maximum(np.abs(re).max(axis=1, keepdims=True), 1e-300)
    order = np.lexsort((-E.imag, np.round(re / scale, 9)), axis=-1)
    return np.take_along_axis(E, order, axis=1)


def _closed_form(A, B, Q, Rinv):
    """n = 2, m = 1. Returns K (N,1,2), E (N,2), reliable mask."""
    N = A.shape[0]
    G = B @ Rinv @ np.swapaxes(B, 1, 2)
    H = np.zeros((N, 4, 4))
    H[:, :2, :2], H[:, :2, 2:] = A, -G
    H[:, 2:, :2], H[:, 2:, 2:] = -Q, -np.swapaxes(A, 1, 2)
    c2 = -0.5 * np.einsum("nij,nji->n", H, H)
    c0 = np.linalg.det(H)
    disc = np.sqrt((c2 * c2 - 4.0 * c0).astype(complex))
    sign = np.where((np.conj(c2) * disc).real >= 0, 1.0, -1.0)
    big = -0.5 * (c2 + sign * disc)
    with np.errstate(divide="ignore", invalid="ignore"):
        z1 = big
        z2 = np.where(big != 0, c0 / big, 0.0)
    lam = -np.sqrt(np.stack([z1, z2], axis=1))          # stable square roots
    a1 = -(lam[:, 0] + lam[:, 1]).real
    a0 = (lam[:, 0] * lam[:, 1]).real
    b = B[:, :, 0]
    Ab = np.einsum("nij,nj->ni", A, b)
    detC = b[:, 0] * Ab[:, 1] - Ab[:, 0] * b[:, 1]
    scale = np.maximum(np.abs(b).max(axis=1) * np.abs(Ab).max(axis=1), np.finfo(float).tiny)
    with np.errstate(divide="ignore", invalid="ignore"):
        last = np.stack([-b[:, 1], b[:, 0]], axis=1) / detC[:, None]   # [0 1] C^-1
        phi = A @ A + a1[:, None, None] * A + a0[:, None, None] * np.eye(2)
        K = np.einsum("ni,nij->nj", last, phi)[:, None, :]
    scale_h = np.maximum(np.abs(H).max(axis=(1, 2)), 1.0)
    reliable = (np.abs(detC) > 1e-9 * scale) & np.all(lam.real < -1e-9 * scale_h[:, None], axis=1)
    reliable &= np.all(np.isfinite(K), axis=(1, 2))
    return K, sort_eigenvalues(lam), reliable


def _hamiltonian(A, B, Q, Rinv):
    N, n, _ = A.shape
    G = B @ Rinv @ np.swapaxes(B, 1, 2)
    H = np.zeros((N, 2 * n, 2 * n))
    H[:, :n, :n], H[:, :n, n:] = A, -G
    H[:, n:, :n], H[:, n:, n:] = -Q, -np.swapaxes(A, 1, 2)
    w, V = np.linalg.eig(H)
    order = np.argsort(w.real, axis=1, kind="stable")
    ws = np.take_along_axis(w, order, axis=1)
    Vs = np.take_along_axis(V, order[:, None, :], axis=2)[:, :, :n]
    U1, U2 = Vs[:, :n, :], Vs[:, n:, :]
    scale_h = np.maximum(np.abs(H).max(axis=(1, 2)), 1.0)
    reliable = (ws[:, n - 1].real < -1e-9 * scale_h) & (ws[:, n].real > 1e-9 * scale_h)
    cond = np.linalg.cond(U1)
    reliable &= np.isfinite(cond) & (cond < 1e10)
    U1 = np.where(reliable[:, None, None], U1, np.eye(n))
    X = np.linalg.solve(np.swapaxes(U1, 1, 2), np.swapaxes(U2, 1, 2))
    X = np.swapaxes(X, 1, 2).real
    X = 0.5 * (X + np.swapaxes(X, 1, 2))
    K = Rinv @ np.swapaxes(B, 1, 2) @ X
    res = (np.swapaxes(A, 1, 2) @ X + X @ A - X @ G @ X + Q)
    scale = (np.linalg.norm(Q, axis=(1, 2)) + 2 * np.linalg.norm(A, axis=(1, 2))
             * np.linalg.norm(X, axis=(1, 2)) + np.linalg.norm(X @ G @ X, axis=(1, 2)))
    reliable &= np.linalg.norm(res, axis=(1, 2)) <= 1e-8 * np.maximum(scale, 1e-300)
    E = np.linalg.eigvals(A - B @ K)
    return K, sort_eigenvalues(E), reliable


def closed_loop_batch(A, B, Q, R, *, method: str = "auto") -> ClosedLoopBatch:
    """Solve the CARE at every point of a batch.

    Parameters
    ----------
    A : (N, n, n); B : (N, n, m)
    Q : (n, n) or (N, n, n), positive semidefinite
    R : (m, m) or (N, m, m), positive definite
    method : {"auto", "closed-form", "hamiltonian", "loop"}
        ``"auto"`` is ``"closed-form"`` for n = 2, m = 1 and ``"hamiltonian"`` otherwise.

    Returns
    -------
    ClosedLoopBatch
    """
    if method not in _METHODS:
        raise ValueError(f"method must be one of {_METHODS}, got {method!r}")
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    if A.ndim != 3 or A.shape[1] != A.shape[2]:
        raise ValueError(f"A must be (N, n, n), got {A.shape}")
    N, n, _ = A.shape
    if B.ndim != 3 or B.shape[:2] != (N, n):
        raise ValueError(f"B must be ({N}, {n}, m), got {B.shape}")
    m = B.shape[2]
    Q = _broadcast("Q", Q, N, (n, n))
    R = _broadcast("R", np.atleast_2d(R) if np.ndim(R) < 2 else R, N, (m, m))
    if method == "auto":
        method = "closed-form" if (n, m) == (2, 1) else "hamiltonian"
    if method == "closed-form" and (n, m) != (2, 1):
        raise ValueError(f"method='closed-form' is for n = 2, m = 1; got n = {n}, m = {m}")
    K = np.full((N, m, n), np.nan)
    E = np.full((N, n), np.nan + 0j)
    used = np.full(N, "failed", dtype=object)
    finite = (np.all(np.isfinite(A), axis=(1, 2)) & np.all(np.isfinite(B), axis=(1, 2))
              & np.all(np.isfinite(Q), axis=(1, 2)))
    todo = np.ones(N, dtype=bool)
    if method != "loop":
        with np.errstate(all="ignore"):
            Rinv = np.linalg.inv(R)
            solver = _closed_form if method == "closed-form" else _hamiltonian
            Kv, Ev, good = solver(A, B, Q, Rinv)
        good &= finite
        K[good], E[good], used[good] = Kv[good], Ev[good], method
        todo = ~good
    reasons = {}
    for i in np.flatnonzero(todo):
        if not finite[i]:
            reasons[int(i)] = "A(x), B(x) or Q(x) is not finite"
            continue
        try:
            _X, Ki = care(A[i], B[i], Q[i], R[i])
        except (RiccatiError, ValueError) as exc:
            reasons[int(i)] = str(exc)
            continue
        K[i] = Ki
        E[i] = sort_eigenvalues(np.linalg.eigvals(A[i] - B[i] @ Ki)[None, :])[0]
        used[i] = "loop"
    return ClosedLoopBatch(K, E, used != "failed", used, reasons)

"""The one validator and the post-solve checks shared by every Riccati entry point.

The general problems carry a cross term ``N`` and a descriptor matrix ``E`` (python-control's
``care(A, B, Q, R, S, E)``; ``s`` and ``e`` in SciPy):

- CARE ``A'XE + E'XA - (E'XB + N) R^-1 (B'XE + N') + Q = 0``, gain ``K = R^-1 (B'XE + N')``;
- DARE ``A'XA - E'XE - (A'XB + N) (R + B'XB)^-1 (B'XA + N') + Q = 0``,
  gain ``K = (R + B'XB)^-1 (B'XA + N')``;

closed loop ``E x' = (A - B K) x``. A nonsingular ``E`` is removed before checking
(:func:`reduce_descriptor`); the cross term is kept in every formula here. ``'`` is the conjugate
transpose: complex data is supported by the direct solvers.
"""

from __future__ import annotations

import itertools
import warnings
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .._validation import as_matrix, as_symmetric
from ..exceptions import RiccatiError

_RESIDUAL_RTOL = 1e-8
_EPS = np.finfo(float).eps


def _h(M: np.ndarray) -> np.ndarray:
    return M.conj().T


def _column(B, n: int):
    """A 1-D ``B`` of length ``n`` is the single input's column (as ``care_batch`` takes it)."""
    if np.ndim(B) == 1 and np.shape(B)[0] == n and n > 1:
        return np.reshape(B, (n, 1))
    return B


def validate(A, B, Q, R) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Return float64 ``A (n, n), B (n, m), Q (n, n) >= 0, R (m, m) > 0`` or raise ValueError.

    The form the compiled (real, certified) solvers need; complex data is rejected.
    """
    A = as_matrix("A", A)
    n = A.shape[0]
    A = as_matrix("A", A, (n, n))
    B = as_matrix("B", _column(B, n), (n, None))
    m = B.shape[1]
    Q = _weight("Q", Q, n, "semi")
    R = _weight("R", R, m, "positive")
    return A, B, Q, R


_VALIDATED: dict = {}   # (name, definite, shape, raw bytes) -> the validated weight (read-only)
_VALIDATED_MAX = 64


def _weight(name: str, value, size: int, definite: str) -> np.ndarray:
    """:func:`~sdrekit._validation.as_symmetric`, remembered by the exact bytes of the float64
    input: a loop passing the same Q and R at every step validates them (symmetry, definiteness)
    once; any other value, or a changed one, is validated in full. Returns a fresh copy."""
    try:
        arr = None if np.iscomplexobj(value) else np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        arr = None
    if arr is not None and arr.shape == () and size == 1:
        arr = arr.reshape(1, 1)
    if arr is None or arr.shape != (size, size):
        return as_symmetric(name, value, size, definite=definite)
    key = (name, definite, size, arr.tobytes())
    done = _VALIDATED.get(key)
    if done is None:
        done = as_symmetric(name, arr, size, definite=definite)
        done.setflags(write=False)
        if len(_VALIDATED) >= _VALIDATED_MAX:
            _VALIDATED.clear()
        _VALIDATED[key] = done
    return done.copy()


@dataclass(frozen=True)
class Problem:
    """A validated general Riccati problem (``N`` and ``E`` None when absent)."""

    A: np.ndarray
    B: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    N: np.ndarray | None
    E: np.ndarray | None
    discrete: bool


def validate_general(A, B, Q, R, N=None, E=None, *, discrete: bool) -> Problem:
    """Validate a general problem for the direct solvers: real or complex data; ``Q``
    Hermitian (possibly indefinite: the solution is certified afterwards); ``R`` positive
    definite for the CARE, Hermitian for the DARE (``R + B'XB > 0`` is checked on the
    solution); ``N`` (n, m); ``E`` (n, n) nonsingular."""
    A = as_matrix("A", A, complex_ok=True)
    n = A.shape[0]
    A = as_matrix("A", A, (n, n), complex_ok=True)
    B = as_matrix("B", _column(B, n), (n, None), complex_ok=True)
    m = B.shape[1]
    Q = as_symmetric("Q", Q, n, definite="none", complex_ok=True)
    R = as_symmetric("R", R, m, definite="none" if discrete else "positive", complex_ok=True)
    if N is not None:
        N = as_matrix("N", N, (n, m), complex_ok=True)
        if not np.any(N):
            N = None
    if E is not None:
        E = as_matrix("E", E, (n, n), complex_ok=True)
        s = np.linalg.svd(E, compute_uv=False)
        if s[-1] <= 1e3 * _EPS * n * s[0]:
            raise ValueError(f"E must be nonsingular, its condition number is "
                             f"{s[0] / max(s[-1], 1e-300):.3g} (a singular descriptor system "
                             "has no Riccati solution of this form)")
        if np.array_equal(E, np.eye(n)):
            E = None
    return Problem(A, B, Q, R, N, E, discrete)


def reduce_descriptor(p: Problem):
    """The equivalent problem without ``E``, the map of its solution back to ``X`` and the
    map of ``X`` to it.

    Continuous: ``E^-1 A, E^-1 B`` with ``Y = E'XE`` (``Q, R, N`` unchanged). Discrete:
    ``A E^-1`` with ``E^-' Q E^-1`` and ``E^-' N`` (``X`` unchanged). Both keep the gain.
    """
    if p.E is None:
        return p, (lambda Y: Y), (lambda X: X)
    E = p.E
    if p.discrete:
        Ei = np.linalg.inv(E)
        A = p.A @ Ei
        Q = _h(Ei) @ p.Q @ Ei
        Q = 0.5 * (Q + _h(Q))
        N = None if p.N is None else _h(Ei) @ p.N
        red = Problem(A, p.B, Q, p.R, N, None, True)
        return red, (lambda Y: Y), (lambda X: X)
    lu = sla.lu_factor(E)
    red = Problem(sla.lu_solve(lu, p.A), sla.lu_solve(lu, p.B), p.Q, p.R, p.N, None, False)

    def back(Y):
        Z = np.linalg.solve(_h(E), Y)          # E^-' Y
        X = _h(np.linalg.solve(_h(E), _h(Z)))  # E^-' Y E^-1
        return 0.5 * (X + _h(X))

    return red, back, (lambda X: _h(E) @ X @ E)


def cross_reduced(A, B, Q, R, N):
    """``(A - B R^-1 N', Q - N R^-1 N')``: the problem without its cross term (same solution
    for the CARE and the DARE); ``(A, Q)`` when ``N`` is None or ``R`` is singular."""
    if N is None:
        return A, Q
    try:
        RiN = np.linalg.solve(R, _h(N))
    except np.linalg.LinAlgError:
        return A, Q
    Qr = Q - N @ RiN
    return A - B @ RiN, 0.5 * (Qr + _h(Qr))


def _rank_deficient(M: np.ndarray, n: int) -> bool:
    s = np.linalg.svd(M, compute_uv=False)
    return s.size < n or s[n - 1] <= 1e-10 * s[0]


def _balanced(A, B, Q):
    """Scale ``A``, ``B``, ``Q`` to unit norm for the PBH tests: a pair scaled by a huge or tiny
    factor is as controllable as the unscaled one."""
    a = np.linalg.norm(A, 2) or 1.0
    b = np.linalg.norm(B, 2) or 1.0
    q = np.linalg.norm(Q, 2) or 1.0
    return A / a, B / b, Q / q, a


def diagnose(A, B, Q, *, discrete: bool) -> str:
    """Say why no stabilizing solution exists (PBH tests, scale-invariant), or that the
    solver failed."""
    n = A.shape[0]
    eye = np.eye(n)
    As, Bs, Qs, a = _balanced(A, B, Q)
    for lam in np.linalg.eigvals(A):
        unstable = abs(lam) >= 1 - 1e-10 if discrete else lam.real >= -1e-10 * a
        on_boundary = abs(abs(lam) - 1) < 1e-8 if discrete else abs(lam.real) < 1e-8 * a
        if unstable and _rank_deficient(np.hstack([As - lam / a * eye, Bs]), n):
            return (f"(A, B) is not stabilizable: the mode at eigenvalue {lam:.6g} is "
                    "unstable and uncontrollable")
        if on_boundary and _rank_deficient(np.vstack([As - lam / a * eye, Qs]), n):
            where = "unit circle" if discrete else "imaginary axis"
            return (f"(Q, A) has an unobservable mode on the {where} at {lam:.6g}: the "
                    "Hamiltonian has eigenvalues on it")
    return "the solver did not converge to a stabilizing solution (problem too ill-conditioned)"


_STABILITY_MARGIN = 1e-8


def strictly_stable(eigs: np.ndarray, *, discrete: bool) -> bool:
    """Closed-loop eigenvalues clear of the stability boundary by a relative margin: a pole
    within 1e-8 of it means the "stabilizing" solution is numerically infinite."""
    if not eigs.size:
        return True
    if discrete:
        return bool(np.max(np.abs(eigs)) < 1.0 - _STABILITY_MARGIN)
    scale = max(1.0, float(np.max(np.abs(eigs))))
    return bool(np.max(eigs.real) < -_STABILITY_MARGIN * scale)


def _terms(X, A, B, Q, R, N, discrete):
    """The residual's parts: (linear part, quadratic part, residual)."""
    if discrete:
        XB = X @ B
        F = _h(A) @ XB if N is None else _h(A) @ XB + N
        quad = F @ np.linalg.solve(R + _h(B) @ XB, _h(F))
        lin = _h(A) @ X @ A - X
    else:
        F = X @ B if N is None else X @ B + N
        quad = F @ np.linalg.solve(R, _h(F))
        lin = _h(A) @ X + X @ A
    return lin, quad, lin - quad + Q


def relative_residual(X, A, B, Q, R, *, discrete: bool, N=None) -> float:
    lin, quad, res = _terms(X, A, B, Q, R, N, discrete)
    scale = np.linalg.norm(Q) + np.linalg.norm(lin) + np.linalg.norm(X) + np.linalg.norm(quad)
    return float(np.linalg.norm(res) / max(scale, 1e-300))


def gain(X, A, B, R, *, discrete: bool, N=None) -> np.ndarray:
    """``K = R^-1 (B'X + N')`` (continuous) or ``(R + B'XB)^-1 (B'XA + N')`` (discrete)."""
    try:
        if discrete:
            rhs = _h(B) @ X @ A
            return np.linalg.solve(R + _h(B) @ X @ B, rhs if N is None else rhs + _h(N))
        rhs = _h(B) @ X
        return np.linalg.solve(R, rhs if N is None else rhs + _h(N))
    except np.linalg.LinAlgError as exc:
        what = "R + B'XB" if discrete else "R"
        raise RiccatiError(f"no gain: {what} is singular at this X ({exc})") from None


@contextmanager
def _quiet_lyapunov():
    """SciPy's Lyapunov solvers warn when the equation is ill-conditioned (and perturb it when
    two eigenvalues of the closed loop nearly cancel); every caller here judges the result by
    its own residual and stability checks, so the warnings would only reach the user as noise."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message='Input "a" has an eigenvalue pair',
                                category=RuntimeWarning)
        warnings.simplefilter("ignore", sla.LinAlgWarning)
        yield


def lyapunov_update(K, A, B, Q, R, *, discrete: bool, N=None) -> tuple[np.ndarray, np.ndarray]:
    """The Newton-Kleinman (continuous) or Hewer (discrete) update for the gain ``K``: the
    solution of the closed loop's Lyapunov (Stein) equation with ``W = [I; -K]' [Q N; N' R]
    [I; -K]``; returns ``(X, W)``."""
    Ac = A - B @ K
    W = Q + _h(K) @ R @ K
    if N is not None:
        NK = N @ K
        W = W - NK - _h(NK)
    try:
        with _quiet_lyapunov():
            if discrete:
                new = sla.solve_discrete_lyapunov(_h(Ac), W)
            else:
                new = sla.solve_continuous_lyapunov(_h(Ac), -W)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise RiccatiError(f"the closed loop's Lyapunov equation is singular ({exc})") from None
    return 0.5 * (new + _h(new)), W


def _newton_step(X, A, B, Q, R, *, discrete: bool, N=None) -> np.ndarray:
    """One Newton-Kleinman (continuous) or Hewer (discrete) step from a stabilizing X."""
    return lyapunov_update(gain(X, A, B, R, discrete=discrete, N=N), A, B, Q, R,
                           discrete=discrete, N=N)[0]


@dataclass
class _Iterate:
    X: np.ndarray
    K: np.ndarray
    closed: np.ndarray
    rel: float
    scale: float  # norm of the residual's terms
    est: float = np.inf  # the Newton correction from X, relative: its linearized error
    floor: float = np.inf  # rounding level of that correction: ||Omega^-1|| eps scale / ||X||

    @property
    def error(self) -> float:
        """Forward-error estimate: the Newton correction, but never below its rounding."""
        return max(self.est, self.floor)


def _closed_loop(X, K, A, B, R, N, discrete) -> np.ndarray:
    """Eigenvalues of ``A - B K``. Discrete: as ``(I + B R^-1 B' X)^-1 (A - B R^-1 N')``,
    the same matrix without the cancellation of two huge terms (a discretized model with
    ``|Ad|`` of 1e23 and a gain that nearly cancels it)."""
    if discrete:
        try:
            G = B @ np.linalg.solve(R, _h(B))
            Ar = A if N is None else A - B @ np.linalg.solve(R, _h(N))
            return np.linalg.eigvals(np.linalg.solve(np.eye(A.shape[0]) + G @ X, Ar))
        except np.linalg.LinAlgError:
            pass  # singular R (allowed by the DARE): the direct form
    return np.linalg.eigvals(A - B @ K)


def _iterate(X, A, B, Q, R, N, discrete) -> _Iterate | None:
    """X with its gain, closed loop and residual; None when not finite or not stabilizing."""
    if not np.all(np.isfinite(X)):
        return None
    if discrete:
        M = R + _h(B) @ X @ B
        try:
            np.linalg.cholesky(0.5 * (M + _h(M)))
        except np.linalg.LinAlgError:
            return None
    K = gain(X, A, B, R, discrete=discrete, N=N)
    closed = _closed_loop(X, K, A, B, R, N, discrete)
    if not (np.all(np.isfinite(closed)) and strictly_stable(closed, discrete=discrete)):
        return None
    lin, quad, res = _terms(X, A, B, Q, R, N, discrete)
    norms = np.linalg.norm(Q) + np.linalg.norm(lin) + np.linalg.norm(X) + np.linalg.norm(quad)
    return _Iterate(X, K, closed, float(np.linalg.norm(res) / max(norms, 1e-300)), float(norms))


def _inverse_norm(it: _Iterate, A, B, discrete, rng) -> float:
    """``||Omega^-1||`` of the closed loop's Lyapunov (Stein) operator, estimated by one solve
    with a random symmetric right-hand side of unit norm."""
    Ac = A - B @ it.K
    Z = rng.standard_normal(A.shape)
    Z = (Z + Z.T) / np.linalg.norm(Z + Z.T)
    with _quiet_lyapunov():
        if discrete:
            Y = sla.solve_discrete_lyapunov(_h(Ac), Z)
        else:
            Y = sla.solve_continuous_lyapunov(_h(Ac), -Z)
    return float(np.linalg.norm(Y))


def _newton_chain(first: _Iterate, A, B, Q, R, N, discrete, steps) -> list[_Iterate]:
    """Newton steps from ``first``, each iterate given its correction and rounding level."""
    chain = [first]
    rng = np.random.default_rng(0)
    for _ in range(steps + 1):
        cur = chain[-1]
        try:
            new = _newton_step(cur.X, A, B, Q, R, discrete=discrete, N=N)
            size = max(np.linalg.norm(cur.X), 1e-300)
            cur.est = float(np.linalg.norm(new - cur.X) / size)
            cur.floor = X_EPS_FACTOR * _EPS * _inverse_norm(cur, A, B, discrete, rng) \
                * cur.scale / size
        except (np.linalg.LinAlgError, ValueError):
            break
        if len(chain) > steps or not np.isfinite(cur.est):
            break
        nxt = _iterate(new, A, B, Q, R, N, discrete)
        if nxt is None:
            break
        chain.append(nxt)
    return chain


def explain(A, B, Q, R, N, *, discrete: bool) -> str:
    """Why a problem has no (computable) stabilizing solution: the PBH tests of
    :func:`diagnose` on the problem without its cross term, else Hamiltonian (symplectic
    pencil) eigenvalues on the stability boundary, which an indefinite cost can produce."""
    Ar, Qr = cross_reduced(A, B, Q, R, N)
    reason = diagnose(Ar, B, Qr, discrete=discrete)
    if not reason.startswith("the solver"):
        return reason
    n = A.shape[0]
    try:
        G = B @ np.linalg.solve(R, _h(B))
        if discrete:
            eye, zero = np.eye(n), np.zeros((n, n))
            lam = sla.eigvals(np.block([[Ar, zero], [-Qr, eye]]),
                              np.block([[eye, G], [zero, _h(Ar)]]))
            lam = lam[np.isfinite(lam)]
            gap = np.abs(np.abs(lam) - 1.0)
            where, tol = "unit circle", 1e-7
        else:
            lam = np.linalg.eigvals(np.block([[Ar, -G], [-Qr, -_h(Ar)]]))
            gap = np.abs(lam.real)
            where, tol = "imaginary axis", 1e-7 * max(1.0, float(np.max(np.abs(lam))))
    except (np.linalg.LinAlgError, ValueError):
        return reason
    if gap.size and np.min(gap) < tol:
        k = int(np.argmin(gap))
        definite = np.linalg.eigvalsh(Qr)[0] >= -1e-12 * max(1.0, np.max(np.abs(Qr)))
        cause = "" if definite else " (the cost [Q N; N' R] is indefinite)"
        return (f"the Hamiltonian has an eigenvalue on the {where} at {lam[k]:.6g}{cause}: "
                "no stabilizing solution exists")
    return reason


def _why_rejected(X, A, B, Q, R, N, discrete) -> str:
    """Why the solver's X was not accepted: no solution exists (PBH), or its closed loop is
    within the stability margin (the stabilizing solution is numerically ill-defined)."""
    reason = explain(A, B, Q, R, N, discrete=discrete)
    if not reason.startswith("the solver") or not np.all(np.isfinite(X)):
        return reason
    try:
        eigs = np.linalg.eigvals(A - B @ gain(X, A, B, R, discrete=discrete, N=N))
    except (np.linalg.LinAlgError, ValueError):
        return reason
    if not np.all(np.isfinite(eigs)):
        return reason
    if discrete:
        gap = 1.0 - float(np.max(np.abs(eigs)))
        where = "unit circle"
    else:
        gap = -float(np.max(eigs.real)) / max(1.0, float(np.max(np.abs(eigs))))
        where = "imaginary axis"
    if abs(gap) < 1e-6:
        return (f"the closed loop of the computed solution has a pole {gap:.2g} (relative) from "
                f"the {where}, inside the margin {_STABILITY_MARGIN:.0e}: the Hamiltonian has "
                "eigenvalues (numerically) on it, so the stabilizing solution is ill-defined")
    return reason


X_EPS_FACTOR = 10.0
_CONTRACTION = 0.25


def check_solution(X, A, B, Q, R, *, discrete: bool, residual_tol: float | None = None,
                   refinements: int = 3, N=None):
    """Return ``(X, K, E)`` with X symmetrized, raising RiccatiError unless it is finite,
    accurate and stabilizing.

    A solution above the residual tolerance is refined by Newton steps, and a refinement is
    kept only when it provably improves: a smaller residual, a Newton correction that
    contracts (by 4, the sign of Newton's convergence region) and a smaller forward-error
    estimate (the next Newton correction, the linearized error, but never below its rounding
    level ``||Omega^-1|| eps ||terms||``, with ``||Omega^-1||`` of the closed loop's Lyapunov
    operator estimated by one solve). The result is accepted when its residual or its error
    estimate is below ``residual_tol``; otherwise RiccatiError says neither is trustworthy.
    """
    tol = _RESIDUAL_RTOL if residual_tol is None else residual_tol
    X = 0.5 * (X + _h(X))
    first = _iterate(X, A, B, Q, R, N, discrete)
    if first is None:
        raise RiccatiError("no stabilizing solution: " + _why_rejected(X, A, B, Q, R, N,
                                                                       discrete))
    if first.rel <= tol:
        return first.X, first.K, first.closed
    chain = _newton_chain(first, A, B, Q, R, N, discrete, refinements)
    best = chain[0]
    for prev, it in itertools.pairwise(chain):
        if prev is not best:
            break  # improvements must chain from the accepted iterate
        if (it.rel < best.rel and it.est <= _CONTRACTION * prev.est
                and it.error < best.error):
            best = it
    if best.rel <= tol or best.error <= tol:
        return best.X, best.K, best.closed
    raise RiccatiError(f"Riccati solution inaccurate: relative residual {best.rel:.2e} > "
                       f"{tol:.0e} and forward-error estimate {best.error:.2e}; no Newton "
                       "refinement provably improved it (ill-conditioned problem)")


def residual(X, A, B, Q, R, *, discrete: bool, N=None, E=None) -> np.ndarray:
    """The Riccati residual: CARE ``A'XE + E'XA - (E'XB + N) R^-1 (B'XE + N') + Q`` or DARE
    ``A'XA - E'XE - (A'XB + N) (R + B'XB)^-1 (B'XA + N') + Q`` (``E = I``, ``N = 0`` by
    default)."""
    X = np.asarray(X)
    A, B, Q, R = (np.atleast_2d(np.asarray(M)) for M in (A, B, Q, R))
    B = B.reshape(A.shape[0], -1)
    if E is None:
        return _terms(X, A, B, Q, R, N, discrete)[2]
    E = np.asarray(E)
    if discrete:
        XB = X @ B
        F = _h(A) @ XB if N is None else _h(A) @ XB + N
        return (_h(A) @ X @ A - _h(E) @ X @ E
                - F @ np.linalg.solve(R + _h(B) @ XB, _h(F)) + Q)
    F = _h(E) @ X @ B if N is None else _h(E) @ X @ B + N
    return _h(A) @ X @ E + _h(E) @ X @ A - F @ np.linalg.solve(R, _h(F)) + Q

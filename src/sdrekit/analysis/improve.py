"""The iterative procedure of thesis §3.2 that proposes better parametrizations.

1. Find the coefficient to change from the eigenvalues of ``A(x)`` over a set of states: the one
   nearest zero.
2. Choose the column of ``A`` that most influences it: by eigenvalue sensitivity
   ``|d lambda / d A_ij| = |w_i v_j|`` (left/right eigenvectors), or by the thesis's first
   hypothesis, the column whose norm is closest in order of magnitude to the eigenvalue.
3. Insert zero-sum terms ``+ alpha(x) beta(x) - alpha(x) beta(x)`` (3.5), one in that column at the
   most sensitive rows, the other in a different column.
4. Evaluate each proposal with an objective and keep the best; repeat.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import sympy as sp

from .._validation import as_matrix
from ..exceptions import RiccatiError
from ..model.factorize import Candidate, Provenance, ZeroSum, zero_sum_parts
from .pointwise import controllability

__all__ = ["improve", "Improvement", "Proposal", "cost_objective", "control_gap_objective"]


@dataclass(frozen=True)
class Proposal:
    """A zero-sum modification, the resulting SDC and its objective value (lower is better)."""

    sdc: Candidate
    zero_sum: ZeroSum
    score: float


@dataclass(frozen=True)
class Improvement:
    """The outcome of :func:`improve`.

    Attributes
    ----------
    start, best : SDC
    start_score, best_score : float
    steps : tuple of Proposal
        The accepted modifications, in order.
    tried : tuple of Proposal
        Every evaluated proposal.
    targets : tuple of dict
        Per iteration: the eigenvalue nearest zero, where, and the columns and rows chosen.
    """

    start: object
    start_score: float
    best: object
    best_score: float
    steps: tuple
    tried: tuple
    targets: tuple


def _objective(objective, points):
    if callable(objective):
        return objective
    if objective == "eigenvalues":
        def eig_distance(sdc):
            eig = np.linalg.eigvals(sdc.A_batch(points))
            return -float(np.min(np.abs(eig)))
        return eig_distance
    if objective == "margin":
        def margin(sdc):
            return -float(np.median(controllability(sdc, points).margin))
        return margin
    raise ValueError(f"objective must be 'eigenvalues', 'margin' or a callable, got {objective!r}")


def _target(sdc, points, column: str):
    """Eigenvalue nearest zero over the points, and columns / rows ordered by influence."""
    A = sdc.A_batch(points)
    w, V = np.linalg.eig(A)
    k, e = np.unravel_index(np.argmin(np.abs(w)), w.shape)
    lam, Ak, Vk = w[k, e], A[k], V[k]
    n = A.shape[1]
    sens = None
    if column == "sensitivity" and np.linalg.cond(Vk) < 1e8:
        W = np.linalg.inv(Vk)
        sens = np.abs(np.outer(W[e, :], Vk[:, e]))          # |d lambda / d A_ij|
        col_score = sens.sum(axis=0)
        cols = list(np.argsort(-col_score, kind="stable"))
    else:
        norms = np.linalg.norm(Ak, axis=0)
        gap = np.abs(np.log10(np.maximum(norms, 1e-300)) - np.log10(max(abs(lam), 1e-300)))
        cols = list(np.argsort(gap, kind="stable"))
    rows_for = {}
    for j in cols:
        rows_for[j] = (list(np.argsort(-sens[:, j], kind="stable")) if sens is not None
                       else list(range(n)))
    info = {"eigenvalue": complex(lam), "at": points[k].tolist(),
            "columns": [int(j) for j in cols], "rule": column if sens is not None else "norm"}
    return cols, rows_for, info


def _monomials(states, degree: int):
    out = [sp.Integer(1)]
    for d in range(1, degree + 1):
        out += [sp.Mul(*c) for c in itertools.combinations_with_replacement(states, d)]
    return out


def _propose(sdc, zs: ZeroSum, k: int):
    system = sdc.system
    A = sp.Matrix(sdc.A_expr)
    for row, col, coeff in zero_sum_parts(zs, system.states, {}):
        A[row, col] += coeff
    prov = Provenance("zero-sum", zero_sums=(zs,),
                      note=f"from {sdc.name}: {zs.describe(system.states)}")
    return Candidate(system, A, name=f"{sdc.name}+z{k}", provenance=prov)


def improve(sdc, *, points, objective="eigenvalues", iterations: int = 2, degree: int = 1,
            weights: Sequence = (1, -1), column: str = "sensitivity", max_columns: int = 2,
            tol: float = 1e-9) -> Improvement:
    """Propose better parametrizations by inserting zero-sum terms (thesis §3.2 procedure).

    Parameters
    ----------
    sdc : SDC
        The starting parametrization.
    points : (N, n) states
        Where the eigenvalues (step 1) and, for the built-in objectives, the score are evaluated.
    objective : "eigenvalues", "margin" or callable ``sdc -> float``
        Lower is better. ``"eigenvalues"``: minus the smallest ``|lambda(A(x))|`` over the points
        (move eigenvalues away from zero, the thesis's aim); ``"margin"``: minus the median
        controllability margin; see also :func:`cost_objective`, :func:`control_gap_objective`.
    iterations : int
        Maximum number of accepted modifications.
    degree : int
        ``alpha(x) beta(x) = x_j x_k m(x)`` with ``m`` a monomial of degree ``<= degree``.
    weights : sequence of numbers
        Scales tried for each term (the sign decides which column gets ``+``).
    column : {"sensitivity", "norm"}
        Step 2's rule.
    max_columns : int
        Try the best-ranked columns in turn until one gives an improvement.

    Returns
    -------
    Improvement
    """
    if column not in ("sensitivity", "norm"):
        raise ValueError(f"column must be 'sensitivity' or 'norm', got {column!r}")
    points = as_matrix("points", np.atleast_2d(points), (None, sdc.n))
    score = _objective(objective, points)
    states = sdc.system.states
    current, current_score = sdc, _safe(score, sdc)
    start_score = current_score
    steps, tried, targets = [], [], []
    counter = itertools.count(1)
    for _ in range(iterations):
        cols, rows_for, info = _target(current, points, column)
        targets.append(info)
        best = None
        for j in cols[:max_columns]:
            for row in rows_for[j]:
                for k in range(len(states)):
                    if k == j:
                        continue
                    for mono in _monomials(states, degree):
                        for w in weights:
                            zs = ZeroSum(int(row), states[j] * states[k] * mono, int(j), int(k),
                                         sp.sympify(w))
                            prop = _propose(current, zs, next(counter))
                            p = Proposal(prop, zs, _safe(score, prop))
                            tried.append(p)
                            if best is None or p.score < best.score:
                                best = p
            if best is not None and best.score < current_score - tol:
                break
        if best is None or not best.score < current_score - tol:
            break
        steps.append(best)
        current, current_score = best.sdc, best.score
    return Improvement(sdc, start_score, current, current_score, tuple(steps), tuple(tried),
                       tuple(targets))


def _safe(score, sdc) -> float:
    try:
        value = float(score(sdc))
    except (RiccatiError, np.linalg.LinAlgError):
        return float("inf")
    return value if np.isfinite(value) else float("inf")


def cost_objective(Q, R, initial_states, *, t_final: float = 10.0,
                   optimal_cost: Callable | None = None, **simulate_kw) -> Callable:
    """Objective: mean closed-loop SDRE cost from ``initial_states`` (divided by the optimum
    ``V(x0)`` when given); ``inf`` when a run fails."""
    from .ranking import _run_with_cost

    x0s = [np.asarray(x, dtype=float) for x in initial_states]

    def objective(sdc) -> float:
        vals = []
        for x0 in x0s:
            cost, why = _run_with_cost(sdc, Q, R, x0, t_final, None, 201, Q, R, simulate_kw)
            if why:
                return float("inf")
            vals.append(cost / optimal_cost(x0) if optimal_cost else cost)
        return float(np.mean(vals))

    return objective


def control_gap_objective(Q, R, law: Callable, points) -> Callable:
    """Objective: mean of ``|u_SDRE(x) - u_ref(x)|^2 / (1 + |u_ref(x)|^2)`` over ``points``, for a
    reference law such as the HJB optimum (cheap: one Riccati solve per point, no simulation)."""
    from ..controllers import SDRE

    pts = np.atleast_2d(np.asarray(points, dtype=float))
    ref = np.array([np.atleast_1d(law(x)) for x in pts])

    def objective(sdc) -> float:
        ctrl = SDRE(sdc, Q, R)
        u = np.array([ctrl(x) for x in pts])
        return float(np.mean(np.sum((u - ref) ** 2, axis=1) / (1.0 + np.sum(ref**2, axis=1))))

    return objective

"""Nonlinear reachability through Lie brackets and what the parametrization does to it
(thesis §3.3, (3.14)-(3.20)).

``R = {g, [f, g], ...}`` does not depend on the SDC form, but its split along the columns
``a_i`` of ``A(x)`` does (3.20)::

    [f, g] = [A(x) x, g] = sum_i [a_i, g] x_i - sum_i a_i L_g(x_i)
           = J_g sum_i a_i x_i - (sum_i J_(a_i) x_i) g - sum_i a_i g_i

and the Jacobian identity (3.19) ``J(x) = (dA/dx) x + A(x)`` shows the term a linearization drops.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from ..model.verify import verify_identity

__all__ = ["lie_bracket", "lie_derivative", "reachability", "ReachabilitySet",
           "bracket_decomposition", "BracketDecomposition", "jacobian_identity",
           "JacobianIdentity"]


def _tidy(expr):
    expr = sp.sympify(expr)
    if sp.count_ops(expr) < 80:
        return sp.factor(sp.cancel(expr))
    return sp.cancel(expr)


def _tidy_matrix(M) -> sp.ImmutableMatrix:
    return sp.ImmutableMatrix(sp.Matrix(M).applyfunc(_tidy))


def lie_bracket(f, g, states) -> sp.ImmutableMatrix:
    """``[f, g] = (dg/dx) f - (df/dx) g`` (thesis (3.15)) for column vector fields."""
    x = sp.Matrix(states)
    f, g = sp.Matrix(f), sp.Matrix(g)
    return sp.ImmutableMatrix(g.jacobian(x) * f - f.jacobian(x) * g)


def lie_derivative(h, g, states) -> sp.Expr:
    """``L_g h = (dh/dx) g`` of a scalar ``h``."""
    x = sp.Matrix(states)
    return (sp.Matrix([h]).jacobian(x) * sp.Matrix(g))[0, 0]


@dataclass(frozen=True)
class ReachabilitySet:
    """``{g_j, ad_f g_j, ad_f^2 g_j, ...}`` (thesis (3.14)) as the columns of ``matrix``.

    Attributes
    ----------
    vectors : tuple of (label, column)
    matrix : sympy matrix (n, len(vectors))
    """

    system: object
    vectors: tuple
    matrix: sp.ImmutableMatrix

    def rank_at(self, points, *, rtol: float = 1e-9) -> np.ndarray:
        """Numeric rank of ``matrix`` at each state of ``points`` (N, n)."""
        from ..model.compile import CompiledMatrix

        sysm = self.system
        M = CompiledMatrix(self.matrix, sysm.states, sysm.parameters, name="reachability")
        vals = M.batch(np.atleast_2d(points))
        sigma = np.linalg.svd(vals, compute_uv=False)
        return np.sum(sigma > rtol * np.maximum(sigma[:, :1], np.finfo(float).tiny), axis=1)


def reachability(system, *, depth: int = 1) -> ReachabilitySet:
    """The Lie-bracket reachability set of ``system`` up to ``depth`` brackets with ``f``.

    ``depth=1`` gives ``R = {g, [f, g]}`` of (3.14); for Erdem's (3.6) the thesis's
    ``[[0, -2 x1^2 x2], [x1, x1 x2^2]]`` (§3.3.1).
    """
    if depth < 0:
        raise ValueError(f"depth must be >= 0, got {depth}")
    vectors = []
    for j in range(system.m):
        v = sp.Matrix(system.g[:, j])
        label = f"g{j + 1}" if system.m > 1 else "g"
        vectors.append((label, _tidy_matrix(v)))
        for _k in range(1, depth + 1):
            v = lie_bracket(system.f, v, system.states)
            label = f"[f, {label}]"
            vectors.append((label, _tidy_matrix(v)))
    matrix = sp.ImmutableMatrix(sp.Matrix.hstack(*[v for _, v in vectors]))
    return ReachabilitySet(system, tuple(vectors), matrix)


@dataclass(frozen=True)
class BracketDecomposition:
    """The per-column terms of (3.20) for one input column ``g``.

    Attributes
    ----------
    columns : tuple of sympy vectors
        ``a_i``, the columns of ``A(x)``.
    brackets : tuple of sympy vectors
        ``[a_i, g] = J_g a_i - J_(a_i) g``; the thesis prints ``[a_i; g] x_i`` as this vector
        times ``x_i``.
    bracket_terms : tuple of sympy vectors
        ``[a_i, g] x_i``.
    lie_terms : tuple of sympy vectors
        ``a_i L_g(x_i) = a_i g_i``.
    lie_sum : sympy vector
        ``sum_i a_i L_g(x_i)`` (the thesis's third line).
    jacobian_form : tuple of three sympy vectors
        ``J_g sum_i a_i x_i``, ``(sum_i J_(a_i) x_i) g``, ``sum_i a_i g_i`` (second line of (3.20)).
    total : sympy vector
        ``sum_i [a_i, g] x_i - lie_sum``.
    bracket : sympy vector
        ``[f, g]`` computed from ``f``.
    verification : str
        How ``total == bracket`` (and the Jacobian form's sum) was shown.
    """

    sdc: object
    input: int
    columns: tuple
    brackets: tuple
    bracket_terms: tuple
    lie_terms: tuple
    lie_sum: sp.ImmutableMatrix
    jacobian_form: tuple
    total: sp.ImmutableMatrix
    bracket: sp.ImmutableMatrix
    verification: str


def bracket_decomposition(sdc, input: int = 0) -> BracketDecomposition:
    """Split ``[A(x) x, g]`` along the columns of ``A(x)`` (thesis (3.17)-(3.20)).

    The pieces depend on the parametrization, their sum does not: it is checked against
    ``[f, g]`` (symbolically when possible), and raises
    :class:`~sdrekit.SDCMismatchError` if it were not equal.

    Parameters
    ----------
    sdc : SDC
    input : int
        Which column of ``B(x) = g(x)``.
    """
    system = sdc.system
    if not 0 <= input < system.m:
        raise ValueError(f"input must be in [0, {system.m}), got {input}")
    states = system.states
    x = sp.Matrix(states)
    A = sp.Matrix(sdc.A_expr)
    g = sp.Matrix(sdc.B_expr[:, input])
    Jg = g.jacobian(x)
    cols, brackets, bterms, lterms = [], [], [], []
    for i, xi in enumerate(states):
        a = A[:, i]
        br = Jg * a - a.jacobian(x) * g
        cols.append(_tidy_matrix(a))
        brackets.append(_tidy_matrix(br))
        bterms.append(_tidy_matrix(br * xi))
        lterms.append(_tidy_matrix(a * lie_derivative(xi, g, states)))
    lie_sum = _tidy_matrix(sum((sp.Matrix(t) for t in lterms), sp.zeros(system.n, 1)))
    total = _tidy_matrix(sum((sp.Matrix(t) for t in bterms), sp.zeros(system.n, 1))
                         - sp.Matrix(lie_sum))
    jac_A_x = sum((A[:, i].jacobian(x) * xi for i, xi in enumerate(states)),
                  sp.zeros(system.n, system.n))
    jform = (_tidy_matrix(Jg * (A * x)), _tidy_matrix(jac_A_x * g), lie_sum)
    bracket = _tidy_matrix(lie_bracket(system.f, g, states))
    check = dict(states=states, parameters=system.parameters)
    how = verify_identity(total, bracket, lhs_label="sum [a_i, g] x_i - sum a_i L_g(x_i)",
                          rhs_label="[f, g]", **check)
    how_j = verify_identity(sp.Matrix(jform[0]) - sp.Matrix(jform[1]) - sp.Matrix(jform[2]),
                            bracket, lhs_label="J_g A x - (dA/dx x) g - A g",
                            rhs_label="[f, g]", **check)
    verification = "symbolic" if how == how_j == "symbolic" else "numeric"
    return BracketDecomposition(sdc, input, tuple(cols), tuple(brackets), tuple(bterms),
                                tuple(lterms), lie_sum, jform, total, bracket, verification)


@dataclass(frozen=True)
class JacobianIdentity:
    """``J(x) = (dA/dx) x + A(x)`` (thesis (3.19)).

    Attributes
    ----------
    jacobian : df/dx
    correction : (dA/dx) x, the matrix whose column j is ``(dA/dx_j) x``: what a linearization
        with ``A(x)`` in place of ``J(x)`` leaves out
    A : A(x)
    verification : str
    """

    sdc: object
    jacobian: sp.ImmutableMatrix
    correction: sp.ImmutableMatrix
    A: sp.ImmutableMatrix
    verification: str

    def error_at(self, x) -> float:
        """``||(dA/dx) x||_2 / ||J||_2`` at a state: the relative size of the term that
        ``A(x)`` misses as a linearization."""
        from ..model.compile import CompiledMatrix

        sysm = self.sdc.system
        corr = CompiledMatrix(self.correction, sysm.states, sysm.parameters)(x)
        jac = CompiledMatrix(self.jacobian, sysm.states, sysm.parameters)(x)
        return float(np.linalg.norm(corr, 2) / max(np.linalg.norm(jac, 2), 1e-300))


def jacobian_identity(sdc) -> JacobianIdentity:
    """Compute and check (3.19) ``J(x) = (dA/dx) x + A(x)`` for ``sdc``."""
    system = sdc.system
    x = sp.Matrix(system.states)
    A = sp.Matrix(sdc.A_expr)
    J = system.f.jacobian(x)
    corr = sp.Matrix.hstack(*[A.diff(xj) * x for xj in system.states])
    how = verify_identity(corr + A, J, lhs_label="(dA/dx) x + A(x)", rhs_label="J(x)",
                          states=system.states, parameters=system.parameters)
    return JacobianIdentity(sdc, sp.ImmutableMatrix(J), _tidy_matrix(corr),
                            sp.ImmutableMatrix(A), how)

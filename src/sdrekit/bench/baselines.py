"""The same SDRE step without sdrekit's fast path: SymPy lambdify + SciPy, and python-control.

These are what a user writes by hand: evaluate ``A(x)``, ``B(x)`` with lambdified NumPy
functions, solve the CARE with ``scipy.linalg.solve_continuous_are`` (or ``control.lqr``, which
uses slycot when it is installed), form ``u = -K x``.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import sympy as sp

__all__ = ["lambdify_step", "control_step", "control_available"]


def _lambdified(sdc):
    # the printed expressions, as a user would lambdify them (sin(q)/q is NaN at exactly q = 0,
    # which the benchmark states avoid); CSE as in sdrekit's own NumPy backend
    states = sdc.system.states
    n, m = sdc.n, sdc.m
    values = sdc.system.parameters  # physical parameters at their values, as a user would
    fA = sp.lambdify(states, sdc.A_expr.subs(values), modules="numpy", cse=True)
    fB = sp.lambdify(states, sdc.B_expr.subs(values), modules="numpy", cse=True)
    return (lambda x: np.asarray(fA(*x), dtype=float).reshape(n, n),
            lambda x: np.asarray(fB(*x), dtype=float).reshape(n, m))


def lambdify_step(sdc, Q, R):
    """``x -> u`` by lambdify + ``scipy.linalg.solve_continuous_are``."""
    A, B = _lambdified(sdc)
    Q = np.asarray(Q, dtype=float)
    R = np.atleast_2d(np.asarray(R, dtype=float))

    def step(x):
        Bx = B(x)
        P = sla.solve_continuous_are(A(x), Bx, Q, R)
        return -np.linalg.solve(R, Bx.T @ P) @ x

    return step


def control_available() -> str:
    """``"slycot"``, ``"scipy"`` (python-control without slycot) or ``""`` (not installed)."""
    try:
        import control  # noqa: F401
    except ImportError:
        return ""
    try:
        import slycot  # noqa: F401
    except ImportError:
        return "scipy"
    return "slycot"


def control_step(sdc, Q, R):
    """``x -> u`` by lambdify + ``control.lqr``."""
    import control

    A, B = _lambdified(sdc)
    Q = np.asarray(Q, dtype=float)
    R = np.atleast_2d(np.asarray(R, dtype=float))

    def step(x):
        K, _, _ = control.lqr(A(x), B(x), Q, R)
        return -np.asarray(K) @ x

    return step

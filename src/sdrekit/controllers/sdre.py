"""The State-Dependent Riccati Equation controller (thesis ch. 4)."""

from __future__ import annotations

import numpy as np

from .._validation import as_vector
from ..exceptions import RiccatiError
from ..model.discretize import discretize
from ..riccati import care, dare, dare_fixed_point
from .base import FAILURE_POLICIES, Controller, StepInfo
from .weights import Weight

__all__ = ["SDRE"]

_SOLVERS = ("schur", "fixed-point")


class SDRE(Controller):
    """Frozen-in-time SDRE: at each state solve the Riccati equation of ``(A(x), B(x))``;
    ``u = -K(x) x``.

    Parameters
    ----------
    sdc : SDC or any object with ``A(x)``, ``B(x)``, ``n``, ``m``
    Q, R : array, callable ``x -> array``, or :class:`InverseGramian`
        Weights of ``int x'Q(x)x + u'R(x)u dt`` (thesis (3.4)).
    dt : float, optional
        Sample time. When given, the SDC is discretized at each state (``discretization``) and the
        DARE is solved; otherwise the CARE.
    discretization : {"zoh", "euler"}
        ``"euler"`` is the thesis's ``Ad = I + dt A`` (4.18).
    solver : {"schur", "fixed-point"}
        ``"schur"``: SciPy's direct solver, checked. ``"fixed-point"`` (discrete only): the
        warm-started recursion (4.7), ``iterations[0]`` at the first call and ``iterations[1]`` at
        each later one (Appendix A: 100 and 20); its convergence is reported in ``last.message``.
    saturation : float or (low, high), optional
        Input bounds.
    on_failure : {"raise", "hold", "zero"}
        When no stabilizing solution exists at ``x``: raise :class:`RiccatiError` naming ``x``,
        hold the last good gain, or apply ``u = 0``. The event is recorded in ``last`` and counted
        in ``failures``.
    params : mapping, optional
        Parameter values passed to the SDC.
    """

    def __init__(self, sdc, Q, R, *, dt: float | None = None, discretization: str = "zoh",
                 solver: str = "schur", iterations: tuple[int, int] = (100, 20),
                 saturation=None, on_failure: str = "raise", params=None):
        super().__init__(sdc.n, sdc.m, saturation=saturation)
        if solver not in _SOLVERS:
            raise ValueError(f"solver must be one of {_SOLVERS}, got {solver!r}")
        if solver == "fixed-point" and dt is None:
            raise ValueError("solver='fixed-point' is the discrete recursion (4.7): pass dt")
        if on_failure not in FAILURE_POLICIES:
            raise ValueError(f"on_failure must be one of {FAILURE_POLICIES}, got {on_failure!r}")
        if dt is not None and not dt > 0:
            raise ValueError(f"dt must be positive, got {dt}")
        self.sdc = sdc
        self.Q = Weight("Q", Q, sdc.n, definite="semi")
        self.R = Weight("R", R, sdc.m, definite="positive")
        self.dt = dt
        self.discretization = discretization
        self.solver = solver
        self.iterations = tuple(int(i) for i in iterations)
        self.on_failure = on_failure
        self.params = params
        self.failures = 0
        self._good: tuple | None = None
        self._warm: np.ndarray | None = None

    def reset(self) -> None:
        super().reset()
        self.failures = 0
        self._good = None
        self._warm = None

    def _matrices(self, x):
        A = self.sdc.A(x, self.params)
        B = self.sdc.B(x, self.params)
        Q, R = self.Q(x, A), self.R(x, A)
        if self.dt is None:
            return A, B, Q, R
        Ad, Bd = discretize(A, B, self.dt, self.discretization)
        return Ad, Bd, Q, R

    def _solve(self, x):
        """``(K, S, E, path, message)`` at ``x``; raises LinAlgError on failure."""
        A, B, Q, R = self._matrices(x)
        message = ""
        if self.dt is None:
            S, K = care(A, B, Q, R)
        elif self.solver == "schur":
            S, K = dare(A, B, Q, R)
        else:
            budget = self.iterations[0] if self._warm is None else self.iterations[1]
            S, K, info = dare_fixed_point(A, B, Q, R, self._warm, iterations=budget)
            self._warm = S
            if not info.converged:
                message = f"fixed-point: {info.iterations} iterations, last step {info.step:.1e}"
        return K, S, np.linalg.eigvals(A - B @ K), self.solver if self.dt else "schur", message

    def _apply_policy(self, x, exc: Exception):
        self.failures += 1
        where = f"SDRE at x = {np.array2string(x, precision=6)}: {exc}"
        if self.on_failure == "hold":
            if self._good is not None:
                K, S, E = self._good
                return K, S, E, "held", where
            where += " (on_failure='hold' but there is no good gain to hold yet)"
        if self.on_failure == "zero":
            return np.zeros((self.m, self.n)), None, None, "zero", where
        raise RiccatiError(where) from exc

    def solution(self, x):
        """``(K, S, E, status, path, message)`` at ``x`` under the failure policy."""
        try:
            K, S, E, path, message = self._solve(x)
        except np.linalg.LinAlgError as exc:
            K, S, E, status, message = self._apply_policy(x, exc)
            return K, S, E, status, "policy", message
        self._good = (K, S, E)
        return K, S, E, "ok", path, message

    def gain(self, x):
        """``(K, S, E)`` at ``x``: gain, Riccati solution, closed-loop eigenvalues (thesis
        (4.8)); under ``on_failure="zero"`` a failed point gives ``K = 0`` and ``S = E = None``."""
        K, S, E, *_ = self.solution(as_vector("x", x, self.n))
        return K, S, E

    def _control(self, x):
        K, _, _, status, path, message = self.solution(x)
        return -K @ x, StepInfo(status, K, path, message)

"""The finite-horizon SDRE for terminal-time maneuvers.

For the cost ``x(T)' F x(T) + int_t^T x'Q x + u'R u dt``, at each time ``t`` and state ``x`` the
SDC is frozen at ``(A(x), B(x))`` and the Riccati differential equation is solved backward over
the time to go ``T - t`` from ``S(T) = F``; ``u = -R^-1 B(x)' S(t; x) x``. This is the
"Finite-SDRE" of Heydari and Balakrishnan (Optimal Control Applications and Methods, 2013), with
the frozen RDE solved in closed form from the CARE solution and one Lyapunov equation as Khamis
and Naidu do (International Journal of Aerospace Engineering, 2014, after Nguyen and Gajic, IEEE
TAC 55(1), 2010; :func:`~sdrekit.riccati.rde.rde_lyapunov`), falling back to integrating
:func:`~sdrekit.riccati.rde` when that form is singular. As ``T - t`` grows, ``S -> P`` of the
CARE and the controller becomes the infinite-horizon SDRE.
"""

from __future__ import annotations

import numpy as np

from .._validation import as_symmetric
from ..exceptions import RiccatiError
from ..model.weights import Weight
from ..riccati import care
from ..riccati.rde import rde, rde_lyapunov
from .base import Controller, StepInfo

__all__ = ["FiniteHorizonSDRE"]


class FiniteHorizonSDRE(Controller):
    """Finite-horizon SDRE (module docstring) for the horizon ``[0, t_final]``.

    Parameters
    ----------
    sdc : SDC, CompiledSDC or any object with ``A(x)``, ``B(x)``, ``n``, ``m``
    Q, R : arrays, callables ``x -> array``, SymPy matrices in the states or InverseGramian
    F : (n, n) array
        Terminal weight, symmetric positive semidefinite.
    t_final : float
        The final time ``T``; after it the terminal gain ``R^-1 B' F`` is held.
    saturation, params : as for :class:`~sdrekit.SDRE`.

    Notes
    -----
    The controller depends on time: :func:`~sdrekit.simulate` calls :meth:`at_time` before
    every evaluation; call it yourself when using the controller directly.
    """

    def __init__(self, sdc, Q, R, F, t_final: float, *, saturation=None, params=None):
        super().__init__(sdc.n, sdc.m, saturation=saturation)
        if not (np.isfinite(t_final) and t_final > 0):
            raise ValueError(f"t_final must be positive and finite, got {t_final}")
        self.sdc = sdc
        system = getattr(sdc, "system", None)  # expression weights are in its states
        self.Q = Weight("Q", Q, sdc.n, definite="semi", system=system, params=params)
        self.R = Weight("R", R, sdc.m, definite="positive", system=system, params=params)
        self.F = as_symmetric("F", F, sdc.n, definite="semi")
        self.t_final = float(t_final)
        self.params = params
        self.t = 0.0

    def at_time(self, t: float) -> None:
        """Set the current time (the time to go is ``t_final - t``)."""
        self.t = float(t)

    def riccati(self, x):
        """``(S, A, B, R, path)`` at state ``x`` and the current time."""
        A = self.sdc.A(x, self.params)
        B = self.sdc.B(x, self.params)
        Q, R = self.Q(x, A), self.R(x, A)
        tau = self.t_final - self.t
        if tau <= 0:
            return self.F, A, B, R, "terminal"
        try:
            P, _ = care(A, B, Q, R)
        except (RiccatiError, np.linalg.LinAlgError):
            P = None
        S = None if P is None else rde_lyapunov(A, B, Q, R, self.F, tau, P)
        if S is not None:
            return S, A, B, R, "lyapunov"
        _, S = rde(A, B, Q, R, self.F, tau, t_eval=[0.0])
        return S[0], A, B, R, "rde"

    def _control(self, x):
        S, _A, B, R, path = self.riccati(x)
        K = np.linalg.solve(R, B.T @ S)
        return -K @ x, StepInfo("ok", K, path)

    def gain(self, x):
        """``(K, S, E)`` at ``x`` and the current time."""
        S, A, B, R, _ = self.riccati(np.asarray(x, dtype=float))
        K = np.linalg.solve(R, B.T @ S)
        return K, S, np.linalg.eigvals(A - B @ K)

    def reset(self) -> None:
        super().reset()
        self.t = 0.0

    def __repr__(self) -> str:
        name = getattr(getattr(self.sdc, "system", None), "name", "model")
        return f"FiniteHorizonSDRE({name!r}, t_final={self.t_final}, t={self.t:g})"

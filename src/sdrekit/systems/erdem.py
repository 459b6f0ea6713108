"""Erdem's two-state example, thesis (3.6)-(3.10), with its HJB optimum."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
import sympy as sp

from ..model import SDC, System
from ._case import CaseStudy

__all__ = ["erdem", "ErdemCase"]


@dataclass(frozen=True, eq=False)
class ErdemCase(CaseStudy):
    """Erdem's system with the optimum of ``int x'Qx + u'Ru dt`` for ``Q = 2 I, R = 0.5``:
    ``V(x) = x1^2 + x2^2`` and ``u* = -2 x1 x2`` (thesis §3.3.1, ref. [8])."""

    Q_opt: np.ndarray = field(default_factory=lambda: 2.0 * np.eye(2))
    R_opt: float = 0.5

    @staticmethod
    def optimal_control(x) -> np.ndarray:
        """The HJB optimum ``u* = -2 x1 x2``."""
        x = np.asarray(x, dtype=float)
        return np.array([-2.0 * x[0] * x[1]])

    @staticmethod
    def optimal_gain(x) -> np.ndarray:
        """``K = -du*/dx = [2 x2, 2 x1]``, whose closed loop gives (4.10) and (4.13)."""
        x = np.asarray(x, dtype=float)
        return np.array([[2.0 * x[1], 2.0 * x[0]]])

    @staticmethod
    def optimal_cost(x0) -> float:
        """The value function ``V(x0) = x1^2 + x2^2``."""
        x0 = np.asarray(x0, dtype=float)
        return float(x0 @ x0)


@lru_cache(maxsize=1)
def erdem() -> ErdemCase:
    """Erdem's system (3.6) with the parametrizations A1 (3.7), A2 (3.8), A3 (3.9) and B (3.10).

    ``.sdc`` is A2, the form used for (4.8)-(4.13).
    """
    x1, x2, u = sp.symbols("x1 x2 u")
    system = System(states=[x1, x2], inputs=[u], f=[-x1 + x1 * x2**2, -x2], g=[[0], [x1]],
                    name="erdem")
    forms = {
        "A1": [[-1 + x2**2, 0], [0, -1]],
        "A2": [[-1, x1 * x2], [0, -1]],
        "A3": [[-1, x1 * x2], [-x1 * x2, -1 + x1**2]],
    }
    sdcs = {key: SDC(system, A, name=key) for key, A in forms.items()}
    return ErdemCase("erdem", system, sdcs["A2"], sdcs,
                     "Erdem's example, thesis (3.6)-(3.10)")

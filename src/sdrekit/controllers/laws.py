"""Closed-form feedback laws, such as an HJB optimum, behind the controller protocol."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .base import Controller, StepInfo

__all__ = ["FeedbackLaw"]


class FeedbackLaw(Controller):
    """A given ``u = law(x)``.

    Parameters
    ----------
    law : callable ``x (n,) -> u`` (scalar or (m,))
    n, m : int
        State and input sizes.
    model : SDC, optional
        With a model, :meth:`gain` also returns the eigenvalues of ``A(x) - B(x) K(x)``, where
        ``K = -du/dx`` (thesis (4.10)).
    jacobian : callable ``x -> (m, n)``, optional
        ``du/dx``; central differences when omitted.
    """

    def __init__(self, law: Callable, n: int, m: int = 1, *, model=None,
                 jacobian: Callable | None = None, name: str = "law", saturation=None):
        super().__init__(n, m, saturation=saturation)
        self.law, self.model, self.jacobian, self.name = law, model, jacobian, name

    def _eval(self, x) -> np.ndarray:
        u = np.atleast_1d(np.asarray(self.law(x), dtype=float)).reshape(-1)
        if u.shape != (self.m,):
            raise ValueError(f"{self.name}: law(x) must give {self.m} inputs, got shape {u.shape}")
        return u

    def gain(self, x):
        """``(K, None, E)`` with ``K = -du/dx`` at ``x``; ``E`` needs ``model``."""
        x = np.asarray(x, dtype=float)
        if self.jacobian is not None:
            J = np.asarray(self.jacobian(x), dtype=float).reshape(self.m, self.n)
        else:
            J = np.empty((self.m, self.n))
            for j in range(self.n):
                h = 1e-6 * max(1.0, abs(x[j]))
                e = np.zeros(self.n)
                e[j] = h
                J[:, j] = (self._eval(x + e) - self._eval(x - e)) / (2 * h)
        K = -J
        E = None
        if self.model is not None:
            E = np.linalg.eigvals(self.model.A(x) - self.model.B(x) @ K)
        return K, None, E

    def _control(self, x):
        return self._eval(x), StepInfo("ok", None, "law")

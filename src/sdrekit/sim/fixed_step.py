"""Advancing the plant over one sample of a sampled-data loop: adaptive (SciPy ``solve_ivp``)
or fixed-step RK4, compiled on a compiled model.

A stepper has ``advance(x, u, t) -> (x_next, diverged)`` and ``moments() -> (int x x' dt,
int u u' dt)`` accumulated over the run.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

__all__ = ["IVPStepper", "RK4Stepper", "make_stepper"]

INTEGRATORS = ("solve_ivp", "rk4")


class IVPStepper:
    """One ``solve_ivp`` call per sample on the state augmented with its second moments."""

    def __init__(self, model, n, m, dt, params, limit, rtol, atol, method):
        self.model, self.n, self.m, self.dt, self.params, self.limit = (model, n, m, dt, params,
                                                                        limit)
        self.rtol, self.atol, self.method = rtol, atol, method
        self.Mx, self.Mu = np.zeros((n, n)), np.zeros((m, m))

    def advance(self, x, u, t):
        n, m, model, params = self.n, self.m, self.model, self.params

        def rhs(t, z):
            xs = z[:n]
            return np.concatenate([model.rhs(xs, u, params=params), np.outer(xs, xs).ravel(),
                                   np.outer(u, u).ravel()])

        sol = solve_ivp(rhs, (t, t + self.dt), np.concatenate([x, np.zeros(n * n + m * m)]),
                        method=self.method, rtol=self.rtol, atol=self.atol)
        z = sol.y[:, -1]
        x = z[:n]
        self.Mx = self.Mx + z[n:n + n * n].reshape(n, n)
        self.Mu = self.Mu + z[n + n * n:].reshape(m, m)
        diverged = not np.all(np.isfinite(x)) or np.max(np.abs(x)) > self.limit
        return x, diverged

    def moments(self):
        return 0.5 * (self.Mx + self.Mx.T), 0.5 * (self.Mu + self.Mu.T)


class RK4Stepper:
    """Classic RK4 at the fixed step ``dt / substeps``, the input held over the sample.

    On a compiled model (:class:`~sdrekit.model.compiled.CompiledSDC`) each sample is one
    compiled call on the System's ``f(x) + g(x) u``; otherwise the same scheme runs in Python on
    ``model.rhs``.
    """

    def __init__(self, model, n, m, dt, params, limit, substeps):
        if int(substeps) != substeps or substeps < 1:
            raise ValueError(f"substeps must be a positive integer, got {substeps}")
        self.n, self.m, self.model, self.params = n, m, model, params
        self.h = dt / int(substeps)
        self.substeps = int(substeps)
        self.limit = limit
        self.compiled = "rhs" in getattr(model, "addresses", {})
        if self.compiled:
            from .._jit import rk4 as k

            p = model.param_vector(params)
            offp = k.F_HEADER
            offx = offp + max(1, p.size)
            offu = offx + n * n
            ws = np.zeros(offu + m * m + 5 * n)
            ws[k.F_H], ws[k.F_LIMIT] = self.h, limit
            ws[offp:offp + p.size] = p
            iws = np.array([model.addresses["rhs"], n, m, p.size, self.substeps, offp, offx,
                            offu], dtype=np.int64)
            self._ws, self._iws, self._kernel = ws, iws, k.rk4
            self.Mx = ws[offx:offx + n * n].reshape(n, n)
            self.Mu = ws[offu:offu + m * m].reshape(m, m)
        else:
            self.Mx, self.Mu = np.zeros((n, n)), np.zeros((m, m))

    def advance(self, x, u, t):
        x = np.array(x, dtype=float)  # a new array per sample: trajectories keep references
        if self.compiled:
            u = np.ascontiguousarray(u, dtype=float)
            return x, bool(self._kernel(x, u, self._ws, self._iws))
        f = lambda z: self.model.rhs(z, u, params=self.params)  # noqa: E731
        h = self.h
        for _ in range(self.substeps):
            k1 = f(x)
            z2 = x + 0.5 * h * k1
            k2 = f(z2)
            z3 = x + 0.5 * h * k2
            k3 = f(z3)
            z4 = x + h * k3
            k4 = f(z4)
            self.Mx += h / 6 * (np.outer(x, x) + 2 * np.outer(z2, z2) + 2 * np.outer(z3, z3)
                                + np.outer(z4, z4))
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            if not np.all(np.isfinite(x)) or np.max(np.abs(x)) > self.limit:
                return x, True
        self.Mu += h * self.substeps * np.outer(u, u)
        return x, False

    def moments(self):
        return 0.5 * (self.Mx + self.Mx.T), 0.5 * (self.Mu + self.Mu.T)


def make_stepper(integrator, model, n, m, dt, params, limit, *, rtol, atol, method, substeps):
    """The stepper for ``integrator`` (``"solve_ivp"`` or ``"rk4"``)."""
    if integrator == "solve_ivp":
        if substeps != 1:
            raise ValueError("substeps applies to integrator='rk4'")
        return IVPStepper(model, n, m, dt, params, limit, rtol, atol, method)
    if integrator == "rk4":
        if not hasattr(model, "addresses") and hasattr(model, "compiled"):
            model = model.compiled("numba")  # an SDC: its compiled System right-hand side
        return RK4Stepper(model, n, m, dt, params, limit, substeps)
    raise ValueError(f"integrator must be one of {INTEGRATORS}, got {integrator!r}")

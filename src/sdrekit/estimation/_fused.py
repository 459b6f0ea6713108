"""The compiled step of :class:`~sdrekit.estimation.SDCKalmanFilter` on a compiled model."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["FusedKalmanStep"]

_METHODS = {"euler": 1, "zoh": 2}


class FusedKalmanStep:
    """Workspace of the compiled SDC Kalman filter step (:mod:`sdrekit._jit.kalman`).

    Attributes
    ----------
    x, P, L : ndarray views
        The estimate, its covariance and the last Kalman gain, updated in place by each step.
    """

    def __init__(self, model, dt, discretization, params, Qd, Rv):
        from .._jit import kalman as k

        n, m, p = model.n, model.m, model.p
        par = model.param_vector(params)
        shapes = k.block_shapes(n, m, p, par.size)
        iws = np.zeros(k.K_SIZE + n + m, dtype=np.int64)
        offset = k.F_HEADER
        for slot, name in enumerate(k.BLOCKS):
            iws[k.K_OFF + slot] = offset
            offset += max(1, math.prod(shapes[name]))
        ws = np.zeros(offset)
        views = {}
        for slot, name in enumerate(k.BLOCKS):
            o = int(iws[k.K_OFF + slot])
            views[name] = ws[o:o + math.prod(shapes[name])].reshape(shapes[name])
        iws[k.K_N], iws[k.K_M], iws[k.K_P], iws[k.K_NP] = n, m, p, par.size
        iws[k.K_METHOD] = _METHODS[discretization]
        iws[k.K_ADDR_A] = model.addresses["A"]
        iws[k.K_ADDR_B] = model.addresses["B"]
        iws[k.K_ADDR_C] = model.addresses["C"]
        ws[k.F_DT] = dt
        views["p"][:], views["Qd"][:], views["Rv"][:] = par, Qd, Rv
        self.x, self.P, self.L = views["x"], views["P"], views["L"]
        self.ws, self.iws, self.kernel = ws, iws, k.kf_step
        self._has_u = k.K_HAS_U
        self._no_u = np.zeros(m)
        self.m, self.p = m, p

    def __call__(self, y, u) -> int:
        """One predict + update; the status (0: done; negative: nothing changed)."""
        y = np.ascontiguousarray(np.atleast_1d(np.asarray(y, dtype=float)))
        if y.shape != (self.p,):
            raise ValueError(f"y must have shape ({self.p},), got {y.shape}")
        if u is None:
            self.iws[self._has_u] = 0
            u = self._no_u
        else:
            self.iws[self._has_u] = 1
            u = np.ascontiguousarray(np.atleast_1d(np.asarray(u, dtype=float)))
            if u.shape != (self.m,):
                raise ValueError(f"u must have shape ({self.m},), got {u.shape}")
        return self.kernel(y, u, self.ws, self.iws)

"""Discrete Kalman filters: pure ``predict`` / ``update`` step functions, a thin stateful class,
and the SDC Kalman filter whose matrices are evaluated at the current estimate (thesis ch. 5)."""

from __future__ import annotations

import numpy as np

from .._blas import guarded
from .._jit.status import Status
from .._validation import as_matrix, as_symmetric, as_vector, positive
from ..model.discretize import discretize
from ..model.weights import Weight
from ..riccati import dare

__all__ = ["KalmanFilter", "SDCKalmanFilter", "dlqe", "predict", "update"]


def predict(x, P, F, Qd, Bu=None) -> tuple[np.ndarray, np.ndarray]:
    """Time update: ``x <- F x + Bu``, ``P <- F P F' + Qd``.

    Parameters
    ----------
    x : (n,) estimate; P : (n, n) covariance; F : (n, n) transition; Qd : (n, n) process noise.
    Bu : (n,), optional
        The input's contribution ``B u`` over the step.
    """
    x = F @ x if Bu is None else F @ x + Bu
    P = F @ P @ F.T + Qd
    return x, 0.5 * (P + P.T)


def update(x, P, y, C, Rv) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Measurement update in Joseph form, ``P <- (I - L C) P (I - L C)' + L Rv L'``.

    ``C`` is the output matrix (``y = C x + v``). ``Rv = 0`` is allowed while the innovation
    covariance ``C P C' + Rv`` is positive definite.

    Returns
    -------
    x, P, L : updated estimate, covariance and the Kalman gain (n, p).

    Raises
    ------
    numpy.linalg.LinAlgError
        When ``C P C' + Rv`` is singular (no information to weigh the measurement).
    """
    Sinn = C @ P @ C.T + Rv
    try:
        c = np.linalg.cholesky(0.5 * (Sinn + Sinn.T))
    except np.linalg.LinAlgError:
        raise np.linalg.LinAlgError("innovation covariance C P C' + Rv is not positive definite "
                                    f"(eigenvalues {np.linalg.eigvalsh(Sinn)})") from None
    PCt = P @ C.T
    L = np.linalg.solve(c.T, np.linalg.solve(c, PCt.T)).T
    x = x + L @ (y - C @ x)
    ILC = np.eye(P.shape[0]) - L @ C
    P = ILC @ P @ ILC.T + L @ Rv @ L.T
    return x, 0.5 * (P + P.T), L


def filter_gain(P, C, RN) -> np.ndarray:
    """The steady-state filter (measurement-update) gain ``P C' (C P C' + RN)^-1`` from the
    a-priori covariance ``P`` of :func:`dlqe` (thesis (5.7): ``x(k|k) = (I - L C) x(k|k-1) +
    L y(k)``); :func:`dlqe`'s own ``L`` is the predictor gain ``A`` times this one."""
    P = as_matrix("P", P)
    C = as_matrix("C", C, (None, P.shape[0]))
    return P @ C.T @ np.linalg.inv(C @ P @ C.T + np.atleast_2d(RN))


def dlqe(A, G, C, QN, RN) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Steady-state discrete Kalman predictor, python-control's ``control.dlqe``: ``L, P, E``.

    ``P`` is the a-priori covariance, the stabilizing solution of the filter DARE of
    ``(A', C')`` with process noise ``G QN G'``; ``L = A P C' (C P C' + RN)^-1`` is the
    predictor gain of ``x(k+1|k) = A x(k|k-1) + L (y(k) - C x(k|k-1))`` and ``E`` the
    eigenvalues of ``A - L C``. The filter (measurement-update) gain of :func:`update` at steady
    state is :func:`filter_gain` ``P C' (C P C' + RN)^-1`` (``= A^-1 L`` when ``A`` is
    invertible).
    """
    A = as_matrix("A", A)
    C = as_matrix("C", C, (None, A.shape[0]))
    G = as_matrix("G", G, (A.shape[0], None))
    P, _ = dare(A.T, C.T, G @ np.atleast_2d(QN) @ G.T, RN)
    L = A @ filter_gain(P, C, RN)
    return L, P, np.linalg.eigvals(A - L @ C)


@guarded  # BLAS on one thread inside the loop only (sdrekit._blas)
def _run(filt, ys, us):
    ys = np.asarray(ys, dtype=float)
    ys = ys.reshape(ys.shape[0], -1) if ys.ndim else ys.reshape(1, 1)
    if us is not None:
        us = np.asarray(us, dtype=float).reshape(ys.shape[0], -1)
    out = np.empty((ys.shape[0], filt.x.size))
    for k, y in enumerate(ys):
        out[k] = filt.step(y, None if us is None else us[k])
    return out


class KalmanFilter:
    """A linear discrete Kalman filter holding its estimate; ``step(y, u)`` = predict + update.

    Parameters
    ----------
    F, C : (n, n), (p, n) transition and output matrices (``y = C x + v``)
    Qd, Rv : process and measurement noise covariances (``Rv`` may be 0)
    x0, P0 : initial estimate and covariance
    G : (n, m), optional
        Input matrix of the discrete model (``x <- F x + G u``).
    """

    def __init__(self, F, C, Qd, Rv, x0, P0, *, G=None):
        self.F = as_matrix("F", F)
        n = self.F.shape[0]
        self.F = as_matrix("F", F, (n, n))
        self.C = as_matrix("C", C, (None, n))
        p = self.C.shape[0]
        self.Qd = as_symmetric("Qd", Qd, n, definite="semi")
        self.Rv = as_symmetric("Rv", Rv, p, definite="semi")
        self.G = None if G is None else as_matrix("G", G, (n, None))
        self._x0 = as_vector("x0", x0, n)
        self._P0 = as_symmetric("P0", P0, n, definite="semi")
        self.reset()

    def reset(self) -> None:
        """Back to ``x0``, ``P0``."""
        self.x, self.P = self._x0.copy(), self._P0.copy()

    def predict(self, u=None) -> np.ndarray:
        if u is not None and self.G is not None:
            u = as_vector("u", u, self.G.shape[1])
        Bu = None if u is None or self.G is None else self.G @ u
        self.x, self.P = predict(self.x, self.P, self.F, self.Qd, Bu)
        return self.x

    def update(self, y) -> np.ndarray:
        """Measurement update; a NaN/inf or wrong-length ``y`` raises ValueError (a missing
        sample is skipped by calling :meth:`predict` alone)."""
        y = as_vector("y", y, self.C.shape[0])
        self.x, self.P, self.L = update(self.x, self.P, y, self.C, self.Rv)
        return self.x

    def step(self, y, u=None) -> np.ndarray:
        """Predict with ``u`` then update with ``y``; returns the new estimate."""
        self.predict(u)
        return self.update(y)

    def run(self, ys, us=None) -> np.ndarray:
        """:meth:`step` through measurements ``ys`` (N, p) or (N,), with inputs ``us`` (N, m);
        returns the estimates (N, n). Continues from the current state (``reset()`` first for a
        fresh run)."""
        return _run(self, ys, us)


class SDCKalmanFilter:
    """The SDC Kalman filter: ``A(x)``, ``B(x)``, ``C(x)`` evaluated at the current estimate and
    discretized with ``dt`` at every step (thesis ch. 5).

    On a compiled model (``sdc.compiled()``) with a constant ``Qd`` each step is one compiled
    call (:mod:`sdrekit._jit.kalman`); a step it declines (a singular innovation covariance) is
    redone here, which raises the same error as the Python path.

    Parameters
    ----------
    sdc : SDC (or CompiledSDC) with ``C``
    dt : float
        Sample time.
    Qd : array, callable ``x -> array``, SymPy matrix in the states or
        :class:`~sdrekit.InverseGramian`
        Process noise (``InverseGramian`` gives the thesis's ``Qa`` (5.12) for a zero-row A).
    Rv : array
        Measurement noise (0 allowed, see :func:`update`).
    x0, P0 : initial estimate and covariance.
    discretization : {"zoh", "euler"}
        ``"zoh"`` (default, as :class:`~sdrekit.SDRE` and :class:`~sdrekit.LQR`) or the
        thesis's ``"euler"``, ``Ad = I + dt A`` (the generated C supports only ``"euler"``).

    Attributes
    ----------
    x, P, L : the estimate, its covariance and the last Kalman gain (copies).
    fused : bool
        Whether steps run compiled.
    """

    def __init__(self, sdc, dt: float, Qd, Rv, x0, P0, *, discretization: str = "zoh",
                 params=None):
        dt = positive("dt", dt)
        if discretization not in ("zoh", "euler"):
            raise ValueError(f"discretization must be 'zoh' or 'euler', got {discretization!r}")
        self.sdc, self.dt, self.discretization, self.params = sdc, dt, discretization, params
        n = sdc.n
        self.Qd = Weight("Qd", Qd, n, definite="semi", system=getattr(sdc, "system", None),
                         params=params)
        self.Rv = as_symmetric("Rv", Rv, sdc.p, definite="semi")
        self._x0 = as_vector("x0", x0, n)
        self._P0 = as_symmetric("P0", P0, n, definite="semi")
        self._fused = None
        if (getattr(sdc, "backend", None) == "numba" and self.Qd.constant is not None
                and "C" in sdc.addresses):
            from ._fused import FusedKalmanStep

            self._fused = FusedKalmanStep(sdc, dt, discretization, params, self.Qd.constant,
                                          self.Rv)
        self._L = None
        self.reset()

    @property
    def fused(self) -> bool:
        return self._fused is not None

    @property
    def x0(self) -> np.ndarray:
        """The initial estimate that :meth:`reset` returns to."""
        return self._x0.copy()

    @property
    def P0(self) -> np.ndarray:
        """The initial covariance that :meth:`reset` returns to."""
        return self._P0.copy()

    @property
    def x(self) -> np.ndarray:
        return self._x.copy()

    @x.setter
    def x(self, value) -> None:
        if self._fused is None:
            self._x = np.asarray(value, dtype=float)
        else:
            self._fused.x[:] = value
            self._x = self._fused.x

    @property
    def P(self) -> np.ndarray:
        return self._P.copy()

    @P.setter
    def P(self, value) -> None:
        if self._fused is None:
            self._P = np.asarray(value, dtype=float)
        else:
            self._fused.P[:] = value
            self._P = self._fused.P

    @property
    def L(self):
        return None if self._L is None else self._L.copy()

    @L.setter
    def L(self, value) -> None:
        if self._fused is None:
            self._L = value
        else:
            self._fused.L[:] = value
            self._L = self._fused.L

    def reset(self) -> None:
        self.x, self.P = self._x0.copy(), self._P0.copy()
        self._L = None

    def step(self, y, u=None) -> np.ndarray:
        """One predict + update at the current estimate; returns the new estimate.

        ``y`` must be finite with ``p`` entries and ``u`` have ``m`` (ValueError otherwise:
        a NaN measurement raises rather than making the estimate NaN forever)."""
        y = as_vector("y", y, self.sdc.p)
        if u is not None:
            u = as_vector("u", u, self.sdc.m)
        fused = self._fused
        if fused is not None and Status(fused(y, u)).accepted:
            self._L = fused.L
            return fused.x.copy()
        x = self.x
        A = self.sdc.A(x, self.params)
        B = self.sdc.B(x, self.params)
        F, G = discretize(A, B, self.dt, self.discretization)
        Bu = None if u is None else G @ np.atleast_1d(u)
        x, P = predict(x, self.P, F, self.Qd(x, A), Bu)
        C = self.sdc.C(x, self.params)
        self.x, self.P, self.L = update(x, P, np.atleast_1d(y), C, self.Rv)
        return self.x

    def run(self, ys, us=None) -> np.ndarray:
        """:meth:`step` through measurements ``ys`` (N, p) or (N,), with inputs ``us`` (N, m);
        returns the estimates (N, n). Continues from the current state (``reset()`` first for a
        fresh run)."""
        return _run(self, ys, us)


"""Closed-loop simulation: continuous (controller at every RHS call) or sampled-data (ZOH)."""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from .._validation import as_vector
from ..exceptions import RiccatiError
from .trajectory import Trajectory, _info_or_default

__all__ = ["simulate"]


def _names(model):
    system = getattr(model, "system", model)
    states = tuple(str(s) for s in getattr(system, "states", ()))
    inputs = tuple(str(s) for s in getattr(system, "inputs", ()))
    return states, inputs


def simulate(model, controller, x0, t_final: float, *, dt: float | None = None,
             n_points: int = 501, rtol: float = 1e-8, atol: float = 1e-10,
             method: str = "RK45", divergence_bound: float = 1e6, params=None,
             progress: bool = False, label: str = "") -> Trajectory:
    """Simulate ``xdot = f(x) + g(x) u`` under ``u = controller(x)``.

    Parameters
    ----------
    model : System, SDC or any object with ``rhs(x, u, params=...)``
        The plant.
    controller : Controller
        Called with the state; its ``last`` step information is recorded per sample.
    x0 : (n,) initial state
    t_final : float
        Horizon in seconds.
    dt : float, optional
        Sample time of a sampled-data loop with zero-order hold. Without it the loop is
        continuous: the controller is evaluated at every right-hand-side call of the integrator
        and the trajectory is reported at ``n_points`` equally spaced times.
    rtol, atol, method : integrator settings of :func:`scipy.integrate.solve_ivp`.
    divergence_bound : float
        Stop, with ``status="diverged"``, when ``max |x|`` exceeds this bound times
        ``max(1, max |x0|)``.
    progress : bool
        Show a progress bar for sampled-data runs.

    Returns
    -------
    Trajectory
    """
    x0 = as_vector("x0", x0)
    if not t_final > 0:
        raise ValueError(f"t_final must be positive, got {t_final}")
    if getattr(controller, "n", x0.size) != x0.size:
        raise ValueError(f"x0 has {x0.size} states but the controller expects {controller.n}")
    limit = divergence_bound * max(1.0, float(np.max(np.abs(x0))))
    states, inputs = _names(model)
    controller.reset()
    if dt is None:
        return _continuous(model, controller, x0, t_final, n_points, rtol, atol, method, limit,
                           params, states, inputs, label)
    return _sampled(model, controller, x0, t_final, dt, rtol, atol, method, limit, params,
                    states, inputs, progress, label)


def _control_at(controller, x, t):
    try:
        return controller(x)
    except RiccatiError as exc:
        raise RiccatiError(f"at t = {t:.6g} s: {exc}") from exc


def _augmented(model, n, params, control):
    """RHS of ``(x, int x x', int u u')`` so that costs are exact for any Q, R."""
    def rhs(t, z):
        x = z[:n]
        u = control(t, x)
        return np.concatenate([model.rhs(x, u, params=params), np.outer(x, x).ravel(),
                               np.outer(u, u).ravel()])

    return rhs


def _split(z, n, m):
    return z[:n], (z[n:n + n * n].reshape(n, n), z[n + n * n:].reshape(m, m))


def _continuous(model, controller, x0, t_final, n_points, rtol, atol, method, limit, params,
                states, inputs, label):
    n, m = x0.size, controller.m

    def escape(t, z):
        return limit - np.max(np.abs(z[:n]))

    escape.terminal = True
    t_eval = np.linspace(0.0, t_final, n_points)
    rhs = _augmented(model, n, params, lambda t, x: _control_at(controller, x, t))
    z0 = np.concatenate([x0, np.zeros(n * n + m * m)])
    sol = solve_ivp(rhs, (0.0, t_final), z0, method=method, t_eval=t_eval, rtol=rtol,
                    atol=atol, events=escape)
    if sol.status == -1:
        raise RuntimeError(f"integration failed: {sol.message}")
    status = "diverged" if sol.t_events[0].size else "ok"
    message = f"|x| exceeded {limit:.3g} at t = {sol.t_events[0][0]:.4g} s" \
        if status == "diverged" else ""
    end = sol.y_events[0][0] if status == "diverged" else sol.y[:, -1]
    _, moments = _split(end, n, m)
    controller.reset()
    xs = sol.y[:n].T.copy()
    us, infos = [], []
    for t, x in zip(sol.t, xs):
        us.append(_control_at(controller, x, t))
        infos.append(_info_or_default(controller))
    return Trajectory(sol.t, xs, np.array(us).reshape(len(us), -1), tuple(infos), False,
                      status, message, states, inputs, label, moments)


def _sampled(model, controller, x0, t_final, dt, rtol, atol, method, limit, params, states,
             inputs, progress, label):
    if not dt > 0:
        raise ValueError(f"dt must be positive, got {dt}")
    steps = int(round(t_final / dt))
    if steps < 1:
        raise ValueError(f"t_final {t_final} is shorter than one sample dt = {dt}")
    ts, xs, us, infos = [0.0], [x0], [], []
    status, message = "ok", ""
    bar = _progress(steps, progress, label or "simulating")
    n, m = x0.size, controller.m
    x = x0
    Mx, Mu = np.zeros((n, n)), np.zeros((m, m))
    for k in range(steps):
        u = _control_at(controller, x, k * dt)
        us.append(u)
        infos.append(_info_or_default(controller))
        rhs = _augmented(model, n, params, lambda t, z, u=u: u)
        sol = solve_ivp(rhs, (k * dt, (k + 1) * dt), np.concatenate([x, np.zeros(n * n + m * m)]),
                        method=method, rtol=rtol, atol=atol)
        x, (dMx, dMu) = _split(sol.y[:, -1], n, m)
        Mx, Mu = Mx + dMx, Mu + dMu
        ts.append((k + 1) * dt)
        xs.append(x)
        if bar is not None:
            bar.update(1)
        if not np.all(np.isfinite(x)) or np.max(np.abs(x)) > limit:
            status, message = "diverged", f"|x| exceeded {limit:.3g} at t = {(k + 1) * dt:.4g} s"
            break
    if bar is not None:
        bar.close()
    if status == "ok":
        us.append(_control_at(controller, x, steps * dt))
        infos.append(_info_or_default(controller))
    else:  # no control is computed at a diverged state: the last input is shown held
        us.append(us[-1])
        infos.append(infos[-1])
    return Trajectory(np.array(ts), np.array(xs), np.array(us).reshape(len(us), -1),
                      tuple(infos), True, status, message, states, inputs, label,
                      (0.5 * (Mx + Mx.T), 0.5 * (Mu + Mu.T)))


class _Bar:
    def __init__(self, total, description):
        from rich.progress import Progress

        self._progress = Progress(transient=True)
        self._progress.start()
        self._task = self._progress.add_task(description, total=total)

    def update(self, k):
        self._progress.update(self._task, advance=k)

    def close(self):
        self._progress.stop()


def _progress(total, enabled, description):
    return _Bar(total, description) if enabled else None

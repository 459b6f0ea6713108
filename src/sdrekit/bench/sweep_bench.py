"""Sweep benchmarks (issue 13): the batched closed-loop kernel against a Python loop over the
fused single step, a region-of-attraction map, and Dask workers, all in one process.

``sdrekit bench`` runs :func:`sweep_rates`; ``benchmarks/bench_sweep.py`` also runs the full
121 x 121 map and the Dask comparison.
"""

from __future__ import annotations

import time

import numpy as np

from ..controllers import SDRE
from ..sim.sweep import sweep
from .models import cartpole

__all__ = ["sweep_rates", "batched_rate", "c_controller", "python_loop_rate",
           "roa_map_seconds", "dask_speedup"]

DT = 1e-3  # RK4 at 1 kHz, the controller at every sample
CARTPOLE_Q = np.diag([1e3, 1.0, 5e3, 1e2])  # Appendix A


def _controller(fast):
    return SDRE(fast, CARTPOLE_Q, 1.0, saturation=12.0)


def _starts(N, seed=0):
    # recoverable starts: every trajectory runs the whole horizon (band=None)
    return np.random.default_rng(seed).uniform([-0.05, -0.05, -0.15, -0.3],
                                               [0.05, 0.05, 0.15, 0.3], (N, 4))


_C_CONTROLLERS: dict = {}


def c_controller(fast):
    """The generated C form of :func:`_controller` (double), built once per process."""
    if "cartpole" not in _C_CONTROLLERS:
        import tempfile

        from ..codegen import CController, generate_c

        work = tempfile.mkdtemp(prefix="sdrekit-bench-c-")
        _C_CONTROLLERS["cartpole"] = CController(generate_c(_controller(fast), work,
                                                            prefix="bench_cartpole"))
    return _C_CONTROLLERS["cartpole"]


def batched_rate(N: int = 64, seconds: float = 2.0, *, generated: bool = False) -> float:
    """SDRE closed-loop steps per second of :func:`~sdrekit.sweep` (all numba threads), with the
    fused compiled step or (``generated``) the generated C controller of the same design."""
    fast = cartpole().compiled()
    ctrl = c_controller(fast) if generated else _controller(fast)
    X0 = _starts(N)
    sweep(fast, ctrl, X0[:2], t_final=0.01, dt=DT, band=None, progress=False)  # warm-up
    t0 = time.perf_counter()
    ds = sweep(fast, ctrl, X0, t_final=seconds, dt=DT, band=None, progress=False,
               chunk_size=N)
    wall = time.perf_counter() - t0
    steps = round(seconds / DT) * N
    if not (ds.status == "completed").all():
        raise RuntimeError("benchmark trajectories did not all run to the horizon")
    return steps / wall


def python_loop_rate(seconds: float = 2.0, trajectories: int = 8) -> float:
    """Steps per second of a Python loop over the fused SDRE step and the compiled RK4 sample
    (what a user would write around ``ctrl.fused`` without the batch kernel), on the first
    ``trajectories`` starts of :func:`batched_rate` over the same horizon."""
    from ..sim.fixed_step import RK4Stepper

    fast = cartpole().compiled()
    ctrl = _controller(fast)
    stepper = RK4Stepper(fast, 4, 1, DT, None, 1e9, 1)
    fused = ctrl.fused
    kernel, ws, iws, u_view = fused.kernel, fused.ws, fused.iws, fused.u
    steps = round(seconds / DT)
    starts = _starts(64)[:trajectories]
    x = starts[0].copy()
    for _ in range(20):  # warm-up: the first calls load the kernels from the disk cache
        kernel(x.copy(), ws, iws)
        stepper.advance(x, u_view.copy(), 0.0)
    t0 = time.perf_counter()
    for x0 in starts:
        ctrl.reset()
        x = x0.copy()
        for _ in range(steps):
            # a declined compiled solve: the controller's own exact fallback, as in simulate
            u = u_view.copy() if kernel(x, ws, iws) >= 0 else ctrl(x)
            x, _ = stepper.advance(x, u, 0.0)
    return steps * len(starts) / (time.perf_counter() - t0)


def roa_map_seconds(num: int = 121, t_final: float = 10.0, *, client=None,
                    controller=None) -> tuple[float, float]:
    """Wall time of a ``num x num`` cart-pole map in (phi0, w0) at 1 kHz (+-30 deg, +-3 rad/s,
    +-12 V, stop when |phi| > 90 deg) and the converged share."""
    from ..analysis import region_of_attraction

    fast = cartpole().compiled()
    ctrl = controller if controller is not None else _controller(fast)
    grid = {"phi": np.radians(np.linspace(-30, 30, num)), "w": np.linspace(-3, 3, num)}
    t0 = time.perf_counter()
    roa = region_of_attraction(fast, ctrl, grid, t_final=t_final, dt=DT,
                               band={"phi": 1e-3, "w": 1e-2}, dwell=0.5,
                               bounds={"phi": np.pi / 2}, client=client, progress=False)
    return time.perf_counter() - t0, roa.fraction


def _warm_worker() -> None:
    """Load the serial kernel and the compiled model in this (worker) process."""
    from ..sim.batch_loop import make_plan, run_chunk

    fast = cartpole().compiled()
    inf = np.full(4, np.inf)
    plan = make_plan(fast.sdc, _controller(fast), dt=DT, steps=10, substeps=1,
                     divergence_bound=1e6, band=inf, dwell=-1, bounds=inf)
    run_chunk(plan, _starts(2), np.tile(fast.param_vector(), (2, 1)), parallel=False)


def dask_speedup(N: int = 384, seconds: float = 4.0, rounds: int = 3
                 ) -> tuple[float, float, float]:
    """Wall times of one sweep on a LocalCluster of 1 and of 2 worker processes (one thread
    each), best of ``rounds`` runs taken in turns on the two live clusters (a shared machine's
    speed drifts within a minute), and their ratio."""
    from contextlib import ExitStack

    from distributed import Client, LocalCluster

    fast = cartpole().compiled()
    ctrl = _controller(fast)
    X0 = _starts(N, seed=1)
    with ExitStack() as stack:
        clients = []
        for workers in (1, 2):
            cluster = stack.enter_context(LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True,
                dashboard_address=":0"))  # own port each: no clash
            client = stack.enter_context(Client(cluster))
            client.run(_warm_worker)  # every worker loads the kernels and the model
            sweep(fast, ctrl, X0[:workers * 2], t_final=0.01, dt=DT, band=None,
                  client=client, chunk_size=1, progress=False)
            clients.append(client)
        walls = [np.inf, np.inf]
        for _ in range(rounds):
            for k, client in enumerate(clients):
                t0 = time.perf_counter()
                sweep(fast, ctrl, X0, t_final=seconds, dt=DT, band=None, client=client,
                      progress=False)  # tasks of about a second
                walls[k] = min(walls[k], time.perf_counter() - t0)
    return walls[0], walls[1], walls[0] / walls[1]


def sweep_rates(*, quick: bool = False, rounds: int = 5,
                generated: bool = True) -> tuple[float, float, float]:
    """``(batched, batched_c, python_loop)`` SDRE closed-loop steps per second (the batched
    kernel with the fused compiled step, with the generated C controller -- nan when
    ``generated`` is False -- and the Python loop), each the best of ``rounds`` measurements
    taken in turns in one run."""
    seconds = 0.2 if quick else 2.0
    N = 8 if quick else 64
    loop = rate = rate_c = 0.0
    for _ in range(rounds):
        loop = max(loop, python_loop_rate(seconds, 2 if quick else 8))
        rate = max(rate, batched_rate(N, seconds))
        if generated:
            rate_c = max(rate_c, batched_rate(N, seconds, generated=True))
    return rate, rate_c if generated else float("nan"), loop

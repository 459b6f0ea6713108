"""The batched closed loop: a picklable plan of a sweep and the engine that runs chunks of it.

:func:`make_plan` turns a plant and a controller template into a :class:`Plan` (plain data: the
symbolic model, gains, weights, loop settings), which travels to Dask workers; :func:`run_chunk`
rebuilds the compiled pieces in the process it runs in and advances a chunk of trajectories with
:mod:`sdrekit._jit.closed_loop`. A step the compiled Riccati solve declines is solved exactly
(Schur) here, with the controller's failure policy, exactly as the controller would in
:func:`~sdrekit.simulate`. A generated C controller travels as its sources and the bytes of a
reset state; each process builds the library once and the kernel calls its step.
"""

from __future__ import annotations

import hashlib
import math
import weakref
from dataclasses import dataclass, field

import numpy as np

from ..controllers import LQR, METSDRE, SDRE
from ..controllers.met_sdre import StateBound
from ..exceptions import RiccatiError

__all__ = ["Plan", "make_plan", "run_chunk", "unbatchable", "STATUS_NAMES"]

STATUS_NAMES = ("running", "completed", "converged", "diverged", "outside", "pending", "failed")
"""Trajectory status by kernel code (:mod:`sdrekit._jit.closed_loop`)."""
_KINDS = {"lqr": 0, "sdre": 1, "met-sdre": 2, "c": 3, "c-float": 4}


def _plain(sdc):
    """The symbolic SDC behind ``sdc``: it pickles without its compiled form (cloudpickle, as Dask
    uses; see ``SDC.__getstate__``)."""
    return getattr(sdc, "sdc", sdc)


_COMPILED: dict = {}
"""Compiled SDCs of this process by source key: a worker builds each model once, whatever the
plans that use it (building one hashes its SymPy expressions, a fraction of a second)."""


def _compiled(sdc, key: str):
    """The compiled form of a plain SDC in this process, leaving ``sdc`` itself picklable."""
    fast = _COMPILED.get(key)
    if fast is None:
        fast = _COMPILED[key] = _plain(sdc).compiled("numba")
    return fast


def unbatchable(controller) -> str:
    """Why ``controller`` cannot run in the batched kernel ("" when it can)."""
    kinds = (LQR, METSDRE, SDRE)
    if getattr(controller, "batch_step", None) is not None:   # a generated C controller
        return ""
    if type(controller) not in kinds:  # a subclass may change the law: not assumed
        return (f"{type(controller).__name__} is not one of LQR, SDRE, METSDRE or a generated "
                "C controller (the controllers the batched kernel implements)")
    if type(controller) is LQR:
        return ""
    if type(controller) is METSDRE:
        if not isinstance(controller.zone, StateBound):
            return (f"METSDRE with zone {controller.zone!r}: only a StateBound zone "
                    "(|x[index]| < bound) is batched")
        return unbatchable(controller.sdre)
    if controller.fused is not None:
        return ""
    from ..controllers.fused import fused_unavailable

    why = fused_unavailable(controller.sdc, controller.Q, controller.R)
    if not why:
        why = f"solver={controller.solver!r} (the batched kernel runs the fused step of " \
              "solver='auto' or 'newton')"
    return f"SDRE in mode {controller.mode!r}: {why}"


@dataclass(frozen=True, eq=False)
class Plan:
    """Everything a chunk of a sweep needs, as plain picklable data."""

    plant: object                 # symbolic SDC whose System right-hand side is the plant
    kind: str
    n: int
    m: int
    dt: float
    steps: int
    substeps: int
    divergence_bound: float
    band: np.ndarray              # (n,) absolute band; inf where unchecked
    dwell: int                    # samples inside the band to converge; -1: never
    bounds: np.ndarray            # (n,) absolute bounds; inf where unbounded
    gain: np.ndarray = field(default_factory=lambda: np.zeros(0))
    x_eq: np.ndarray = field(default_factory=lambda: np.zeros(0))
    u_eq: np.ndarray = field(default_factory=lambda: np.zeros(0))
    saturation: tuple | None = None
    zone: tuple = (0, 0.0)        # MET-SDRE: (index, bound)
    sdre: dict | None = None      # SDRE: sdc, Q, R, dt, discretization, params, on_failure
    c_step: dict | None = None    # generated C: CController.batch_step()
    model_keys: tuple = ()        # source keys of the plant's and the SDRE's generated code

    def key(self) -> str:
        """A hash of the plan (model expressions, controller data, loop settings)."""
        h = hashlib.sha256(repr(self.model_keys).encode())
        h.update(repr((self.kind, self.n, self.m, self.dt, self.steps, self.substeps,
                       self.divergence_bound, self.dwell, self.zone)).encode())
        for a in (self.band, self.bounds, self.gain, self.x_eq, self.u_eq,
                  *(self.saturation or ())):
            h.update(np.ascontiguousarray(a, dtype=float).tobytes())
        if self.sdre is not None:
            s = self.sdre
            h.update(repr((s["dt"], s["discretization"], s["on_failure"], s["rtol"],
                           s["maxiter"],
                           sorted((str(k), float(v)) for k, v in (s["params"] or {}).items()))
                          ).encode())
            Q = s["Q"]
            h.update(Q.tobytes() if isinstance(Q, np.ndarray) else repr(Q).encode())
            h.update(np.ascontiguousarray(s["R"]).tobytes())
        if self.c_step is not None:
            c = self.c_step
            h.update((c["c_source"] + c["h_source"] + c["prefix"]).encode() + c["state"])
        return h.hexdigest()


def _source_key(compiled) -> str:
    """The generated-code key of a compiled SDC (its module is named after it)."""
    return compiled.module.__name__.removeprefix("_sdrekit_sdc_")


def make_plan(plant_sdc, controller, *, dt, steps, substeps, divergence_bound, band, dwell,
              bounds) -> Plan:
    """The :class:`Plan` of ``controller`` (validated by the caller) on ``plant_sdc``; the
    compiled pieces of this process are kept for it (:func:`run_chunk`)."""
    plant_fast = plant_sdc.compiled("numba")
    inner = controller.sdre if isinstance(controller, METSDRE) else controller
    model = getattr(inner, "sdc", None) if isinstance(inner, SDRE) else None
    keys = (_source_key(plant_fast),) + ((_source_key(model),) if model is not None else ())
    plan = _make_plan(plant_sdc, controller, keys, dt=dt, steps=steps, substeps=substeps,
                      divergence_bound=divergence_bound, band=band, dwell=dwell, bounds=bounds)
    _ENGINES[plan] = _Engine(plan, plant=plant_fast, model=model)
    return plan


def _make_plan(plant_sdc, controller, keys, *, dt, steps, substeps, divergence_bound, band,
               dwell, bounds) -> Plan:
    n, m = controller.n, controller.m
    common = dict(plant=_plain(plant_sdc), model_keys=keys, n=n, m=m, dt=float(dt),
                  steps=int(steps), substeps=int(substeps),
                  divergence_bound=float(divergence_bound), band=band, dwell=int(dwell),
                  bounds=bounds, saturation=controller.saturation)
    if getattr(controller, "batch_step", None) is not None:
        spec = controller.batch_step()
        return Plan(kind="c" if spec["real"] == "double" else "c-float", c_step=spec, **common)
    if isinstance(controller, LQR):
        return Plan(kind="lqr", gain=controller.K.ravel().copy(), x_eq=controller.x_eq.copy(),
                    u_eq=controller.u_eq.copy(), **common)
    inner = controller.sdre if isinstance(controller, METSDRE) else controller
    from .._jit.layout import F_RTOL, I_MAXITER

    Q, R = (W.constant.copy() if W.constant is not None else W.expr if W.expr is not None
            else W.spec for W in (inner.Q, inner.R))  # expressions, or the Gramian
    sdre = dict(sdc=_plain(inner.sdc), Q=Q, R=R,
                dt=inner.dt, discretization=inner.discretization, params=inner.params,
                on_failure=inner.on_failure, saturation=inner.saturation,
                rtol=float(inner.fused.ws[F_RTOL]), maxiter=int(inner.fused.iws[I_MAXITER]))
    if isinstance(controller, METSDRE):
        return Plan(kind="met-sdre", gain=controller.K0.ravel().copy(), x_eq=np.zeros(n),
                    u_eq=np.zeros(m), zone=(int(controller.zone.index),
                                            float(controller.zone.bound)), sdre=sdre, **common)
    return Plan(kind="sdre", gain=np.zeros(m * n), x_eq=np.zeros(n), u_eq=np.zeros(m),
                sdre=sdre, **common)


_ENGINES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
"""The compiled pieces of each live plan in this process (a cache; plans are immutable)."""


class _Engine:
    """The compiled pieces of a plan in this process."""

    def __init__(self, plan: Plan, *, plant=None, model=None):
        from .._jit import rk4 as r

        self.plan = plan
        n, m = plan.n, plan.m
        self.plant = plant if plant is not None else _compiled(plan.plant, plan.model_keys[0])
        npar = len(plan.plant.system.parameters)
        self.off_p = r.F_HEADER
        self.off_x = self.off_p + max(1, npar)
        self.off_u = self.off_x + n * n
        self.rws_size = self.off_u + m * m + 5 * n
        self.riws = np.array([self.plant.addresses["rhs"], n, m, npar, plan.substeps,
                              self.off_p, self.off_x, self.off_u], dtype=np.int64)
        self.fused = None
        self.c_address = 0   # of the generated step, built in this process
        if plan.c_step is not None:
            c = plan.c_step
            self.c_address = c["load"](c["c_source"], c["h_source"], c["prefix"], c["name"])
        if plan.sdre is not None:
            from ..controllers.fused import FusedSDREStep

            s = plan.sdre
            model = model if model is not None else _compiled(s["sdc"], plan.model_keys[-1])
            self.fused = FusedSDREStep(model, s["Q"], s["R"], dt=s["dt"],
                                       discretization=s["discretization"], params=s["params"],
                                       saturation=s["saturation"], rtol=s["rtol"],
                                       maxiter=s["maxiter"])
            self.fused.reset()
        self._schur = None
        self.loaded = set()   # kernels called once here: parallel True / False

    def schur(self) -> SDRE:
        """The exact controller of a declined step (Schur, failures raised)."""
        if self._schur is None:
            s = self.plan.sdre
            self._schur = SDRE(self.fused.model, s["Q"], s["R"], dt=s["dt"],
                               discretization=s["discretization"], solver="schur",
                               params=s["params"])
        return self._schur


_LINE = 64
"""Bytes per cache line."""


def cache_rows(N: int, width: int, dtype=np.float64) -> np.ndarray:
    """Zeros of shape ``(N, w)``, ``w >= width``, each row starting on its own cache line (the
    rows of different trajectories, written by different threads, then share no line)."""
    size = np.dtype(dtype).itemsize
    w = -(-width * size // _LINE) * _LINE // size
    buf = np.zeros(N * w + _LINE // size, dtype=dtype)
    skip = (-buf.ctypes.data % _LINE) // size
    return buf[skip:skip + N * w].reshape(N, w)


def _kernel_arrays(engine: _Engine, X0, P):
    from .._jit import closed_loop as k

    plan = engine.plan
    N, n, m = X0.shape[0], plan.n, plan.m
    X = np.ascontiguousarray(X0, dtype=float).copy()
    if engine.fused is not None:
        ws, iws = engine.fused.ws, engine.fused.iws
        WS, IWS = cache_rows(N, ws.size), cache_rows(N, iws.size, np.int64)
        WS[:, :ws.size] = ws
        IWS[:, :iws.size] = iws
    else:
        WS, IWS = np.zeros((N, 1)), np.zeros((N, 1), dtype=np.int64)
    state = plan.c_step["state"] if plan.c_step is not None else b"\0"
    CS = cache_rows(N, len(state), np.uint8)
    CS[:, :len(state)] = np.frombuffer(state, dtype=np.uint8)
    RWS = cache_rows(N, engine.rws_size)
    h = plan.dt / plan.substeps
    RWS[:, 0] = h
    RWS[:, 1] = plan.divergence_bound * np.maximum(1.0, np.max(np.abs(X), axis=1))
    RWS[:, engine.off_p:engine.off_p + P.shape[1]] = P
    T = np.zeros((N, k.T_SIZE), dtype=np.int64)
    T[:, k.T_ENTER] = -1
    return X, np.zeros((N, m)), WS, IWS, RWS, CS, T, np.zeros((N, m)), np.zeros((N, m * n))


def prepare(plan: Plan, *, parallel: bool = True) -> _Engine:
    """The compiled pieces of ``plan`` in this process (built once: on a Dask worker at its first
    task) with the kernel loaded by a call on no trajectories, so that timing a chunk afterwards
    times its trajectories alone."""
    engine = _ENGINES.get(plan)
    if engine is None:
        engine = _ENGINES[plan] = _Engine(plan)
    if parallel not in engine.loaded:
        arrays = _kernel_arrays(engine, np.zeros((1, plan.n)), np.zeros((1, 0)))
        _launch(engine, arrays, np.zeros(0, dtype=np.int64), parallel)
        engine.loaded.add(parallel)
    return engine


def _launch(engine, arrays, active, parallel):
    """Advance the trajectories ``active`` of the kernel ``arrays`` until each stops."""
    import numba

    from .._jit import closed_loop as k

    plan = engine.plan
    X, U, WS, IWS, RWS, CS, T, MAXU, KHOLD = arrays
    m = plan.m
    lo, hi = plan.saturation if plan.saturation is not None else (np.zeros(m), np.zeros(m))
    kernel = k.closed_loop if parallel else k.closed_loop_serial
    zone_index, zone_bound = plan.zone
    # trajectories stop at very different times (neighbours on a grid alike): hand them to the
    # threads one at a time instead of in one contiguous block each
    with numba.parallel_chunksize(1):
        kernel(X, U, WS, IWS, RWS, engine.riws, CS, engine.c_address, T, MAXU, KHOLD, active,
               _KINDS[plan.kind], plan.gain, plan.x_eq, plan.u_eq, lo, hi,
               int(plan.saturation is not None), zone_index, zone_bound, plan.band, plan.dwell,
               plan.steps, plan.bounds)
    return lo, hi


def run_chunk(plan: Plan, X0: np.ndarray, P: np.ndarray, *, parallel: bool = True) -> dict:
    """Run trajectories from the rows of ``X0`` (N, n) with plant parameter vectors ``P`` (N, np);
    the per-trajectory results (see :func:`sdrekit.sweep`) as arrays."""
    from .._jit import closed_loop as k

    engine = prepare(plan, parallel=parallel)
    arrays = _kernel_arrays(engine, X0, P)
    X, U, WS, IWS, RWS, _, T, MAXU, KHOLD = arrays
    n, m = plan.n, plan.m
    failure = [""] * X.shape[0]
    active = np.arange(X.shape[0], dtype=np.int64)
    while active.size:
        lo, hi = _launch(engine, arrays, active, parallel)
        active = np.flatnonzero(T[:, k.T_STATUS] == k.PENDING).astype(np.int64)
        for i in active:
            _declined(engine, i, X[i], U[i], WS[i], IWS[i], T[i], KHOLD[i], lo, hi, failure)
        active = active[T[active, k.T_STATUS] == k.RUNNING]
    Mx = RWS[:, engine.off_x:engine.off_x + n * n].reshape(-1, n, n)
    Mu = RWS[:, engine.off_u:engine.off_u + m * m].reshape(-1, m, m)
    return {"code": T[:, k.T_STATUS].copy(), "step": T[:, k.T_STEP].copy(),
            "enter": T[:, k.T_ENTER].copy(), "samples": T[:, k.T_SAMPLES].copy(),
            "saturated": T[:, k.T_SATURATED].copy(), "zone": T[:, k.T_ZONE].copy(),
            "sdre": T[:, k.T_SDRE].copy(), "failures": T[:, k.T_FAILURES].copy(),
            "max_abs_u": MAXU, "final_state": X, "Mx": 0.5 * (Mx + Mx.transpose(0, 2, 1)),
            "Mu": 0.5 * (Mu + Mu.transpose(0, 2, 1)), "failure": np.array(failure, dtype=object)}


def _declined(engine, i, x, u, ws, iws, t, khold, lo, hi, failure):
    """The step the compiled solve declined at ``x``: an exact Schur solve seeding the warm
    start, or the SDRE's failure policy -- what :class:`~sdrekit.SDRE` does in simulate."""
    from .._jit import closed_loop as k
    from .._jit import layout as L

    plan = engine.plan
    n, m = plan.n, plan.m
    when = f"at t = {t[k.T_STEP] * plan.dt:.6g} s"
    t[k.T_STATUS] = k.RUNNING
    try:
        K, S, _ = engine.schur().gain(x)
    except (RiccatiError, ValueError) as exc:
        t[k.T_FAILURES] += 1
        policy = plan.sdre["on_failure"]
        if policy == "hold" and t[k.T_GOOD]:
            K = khold.reshape(m, n).copy()
        elif policy == "zero":
            K = np.zeros((m, n))
        else:
            failure[i] = f"{when}: {exc}"
            t[k.T_STATUS] = k.FAILED
            return
    else:
        ox, ok = iws[L.O_X], iws[L.O_K]
        ws[ox:ox + n * n] = S.ravel()
        ws[ok:ok + m * n] = K.ravel()
        iws[L.I_WARM] = 1
        khold[:] = K.ravel()
        t[k.T_GOOD] = 1
        t[k.T_SDRE] += 1
    v = -K @ x
    sat = 0
    if plan.saturation is not None:
        clipped = np.clip(v, lo, hi)
        sat = int(np.any(clipped != v))
        v = clipped
    u[:] = v
    t[k.T_LASTSAT] = sat
    t[k.T_UREADY] = 1


def check_batchable(controller) -> None:
    """Raise ``TypeError`` naming why ``controller`` cannot be batched."""
    why = unbatchable(controller)
    if why:
        raise TypeError(f"controller cannot be batched: {why}; pass fallback=True to run "
                              "a (much slower) per-trajectory loop of simulate instead")


def chunk_bounds(N: int, size: int) -> list[tuple[int, int]]:
    """``[(start, stop), ...]`` cutting ``range(N)`` into pieces of at most ``size``."""
    size = max(1, int(size))
    return [(a, min(N, a + size)) for a in range(0, N, size)] if N else []


def steps_of(t_final: float, dt: float) -> int:
    """Samples of the horizon, as :func:`~sdrekit.simulate` counts them."""
    return round(t_final / dt) if math.isfinite(t_final / dt) else 0

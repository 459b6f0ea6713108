"""Many closed loops at once: regions of attraction, Monte Carlo over parameters, comparisons.

:func:`sweep` runs the sampled-data loop of ``simulate(..., integrator="rk4")`` from every row
of ``initial_states`` in the batched compiled kernel (:mod:`sdrekit._jit.closed_loop`), on every
core of this machine or, with ``client=``, on a Dask cluster, and returns one
:class:`xarray.Dataset` with a row per trajectory. Each trajectory is independent (its own warm
start, counters and moments), so the numbers do not depend on chunking, backend or worker count.
xarray, zarr and dask are imported only here (``pip install sdrekit[sweep]``).
"""

from __future__ import annotations

import hashlib
import json
import os
import time
import warnings
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from .._validation import as_symmetric, as_vector
from .batch_loop import (
    check_batchable,
    chunk_bounds,
    make_plan,
    prepare,
    run_chunk,
    steps_of,
    unbatchable,
)
from .sweep_results import DIMS, Progress, Results

__all__ = ["sweep", "SWEEP_STATUS"]

SWEEP_STATUS = ("completed", "converged", "diverged", "outside", "failed")
"""Values of the ``status`` variable: the horizon reached without converging; inside ``band``
for ``dwell`` seconds; ``|x|`` passed ``divergence_bound``; a state left ``bounds``; a Riccati
failure under ``on_failure="raise"`` (the reason is in ``failure``)."""
_TASK_SECONDS = 1.0
_TASKS_PER_THREAD = 4


def _state_names(model, n):
    system = getattr(model, "system", model)
    names = tuple(str(s) for s in getattr(system, "states", ()))
    return names if len(names) == n else tuple(f"x{i + 1}" for i in range(n))


def _input_names(model, m):
    system = getattr(model, "system", model)
    names = tuple(str(s) for s in getattr(system, "inputs", ()))
    return names if len(names) == m else tuple(f"u{i + 1}" for i in range(m))


def _controller_sdc(controller):
    inner = getattr(controller, "sdre", controller)
    return getattr(inner, "sdc", None)


def _plant(model, controller):
    """The symbolic SDC whose compiled right-hand side is the plant."""
    if hasattr(model, "addresses") and hasattr(model, "sdc"):
        return model.sdc
    if hasattr(model, "compiled") and hasattr(model, "system"):
        return model
    sdc = _controller_sdc(controller)
    if sdc is not None and getattr(sdc, "system", None) is model:
        return getattr(sdc, "sdc", sdc)
    raise TypeError(f"model must be an SDC (or sdc.compiled()) whose System is the plant, got "
                    f"{type(model).__name__}: the batched kernel integrates the compiled "
                    "f(x) + g(x) u of an SDC (a System is accepted when the controller's SDC is "
                    "of that System)")


def _per_state(name, value, states, default):
    """A (n,) array from a scalar, a sequence or a {state: value} mapping."""
    n = len(states)
    if value is None:
        return np.full(n, default)
    if isinstance(value, Mapping):
        out = np.full(n, default)
        for key, v in value.items():
            if str(key) not in states:
                raise ValueError(f"{name}: unknown state {key!r}; the states are {list(states)}")
            out[states.index(str(key))] = float(v)
        return out
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        return np.full(n, float(arr))
    return as_vector(name, arr, n)


def _initial_states(initial_states, n, states):
    try:
        X0 = np.asarray(initial_states, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"initial_states must be a numeric (N, {n}) array, got "
                         f"{type(initial_states).__name__}") from exc
    if X0.ndim != 2 or X0.shape[1] != n:
        raise ValueError(f"initial_states must have shape (N, {n}) (one row per trajectory, "
                         f"columns {list(states)}), got {X0.shape}")
    if X0.shape[0] == 0:
        raise ValueError(f"initial_states is empty: shape {X0.shape}, at least one row needed")
    bad = np.argwhere(~np.isfinite(X0))
    if bad.size:
        i, j = bad[0]
        raise ValueError(f"initial_states must be finite, row {i} has {states[j]} = {X0[i, j]}")
    return np.ascontiguousarray(X0)


def _parameters(plant, params, N):
    """Names and the (N, n_params) plant parameter vectors of each trajectory."""
    system = plant.system
    names = tuple(str(p) for p in system.parameters)
    defaults = dict(zip(names, system.parameters.values(), strict=True))
    if params is not None and not isinstance(params, Mapping):
        raise TypeError(f"params must be a mapping of parameter name to values, got "
                        f"{type(params).__name__}")
    P = np.empty((N, len(names)))
    given = []
    for key, value in (params or {}).items():
        if str(key) not in names:
            raise ValueError(f"params: unknown parameter {key!r}; {plant.name} has {list(names)}")
        v = np.asarray(value, dtype=float)
        if v.ndim > 1 or (v.ndim == 1 and v.size != N):
            raise ValueError(f"params[{key!r}] must be a scalar or have one value per trajectory "
                             f"({N}), got shape {v.shape}")
        if not np.all(np.isfinite(v)):
            raise ValueError(f"params[{key!r}] must be finite")
        P[:, names.index(str(key))] = v
        given.append(str(key))
    missing = [k for k, v in defaults.items() if v is None and k not in given]
    if missing:
        raise ValueError(f"params: {missing} have no value in {system.name}; pass them")
    for j, k in enumerate(names):
        if k not in given:
            P[:, j] = float(defaults[k])
    return names, np.ascontiguousarray(P), tuple(given)


def _weights(weights, controller, n, m):
    if weights is None:
        c_step = getattr(controller, "batch_step", None)   # a generated C controller
        if c_step is not None:
            return c_step()["weights"]
        inner = getattr(controller, "sdre", controller)
        Q, R = getattr(inner, "Q", None), getattr(inner, "R", None)
        if getattr(Q, "constant", None) is None or getattr(R, "constant", None) is None:
            return None
        return Q.constant, R.constant
    try:
        Q, R = weights
    except (TypeError, ValueError):
        raise ValueError(f"weights must be a (Q, R) pair, got {weights!r}") from None
    return as_symmetric("Q", Q, n, definite="semi"), as_symmetric("R", R, m, definite="semi")


def _connect(client, timeout):
    """A ``distributed.Client`` from a Client or a scheduler address."""
    if client is None or not isinstance(client, (str, os.PathLike)):
        return client, False
    from distributed import Client

    try:
        return Client(str(client), timeout=timeout), True
    except (OSError, TimeoutError) as exc:
        raise ConnectionError(f"client: could not reach the Dask scheduler at {client!r} within "
                              f"{timeout:g} s ({exc}); nothing was computed and no store was "
                              "changed") from exc


def sweep(model, controller, initial_states, *, t_final: float, dt: float, params=None,
          band=1e-3, dwell: float = 0.5, bounds=None, divergence_bound: float = 1e6,
          substeps: int = 1, weights=None, optimal_cost=None, client=None, out=None,
          progress: bool = True, chunk_size: int | None = None, fallback: bool = False,
          connect_timeout: float = 10.0):
    """Closed loops from many initial states (and parameter samples), in one compiled batch.

    Each trajectory is the loop of ``simulate(model, controller, x0, t_final, dt=dt,
    integrator="rk4", substeps=substeps, params=...)`` (the same numbers, to rounding), stopped
    early once it has converged, diverged or left ``bounds``.

    Parameters
    ----------
    model : SDC, CompiledSDC or System
        The plant (its compiled ``f(x) + g(x) u``; a System when the controller's SDC is of it).
    controller : LQR, SDRE, METSDRE or a generated C controller
        A template: every trajectory starts from its reset state (own warm start and failure
        count); the template itself is not changed. An SDRE must run its fused compiled step
        (compiled model, constant ``Q``, ``R``); METSDRE needs a :class:`StateBound` zone; a
        :class:`~sdrekit.codegen.CController` (double or float) runs its ``<prefix>_step`` in
        the kernel on each trajectory's copy of the C state, as in ``simulate``.
    initial_states : (N, n) array
    t_final, dt : horizon and sample time [s]; the input is held over each sample.
    params : mapping of parameter name to a scalar or an (N,) array, optional
        Plant parameter values per trajectory (Monte Carlo: see :func:`sample_parameters`); the
        controller keeps its own (its design model).
    band : float, (n,) array, mapping {state: tolerance} or None
        Converged once ``|x_j| <= band_j`` for every state for ``dwell`` seconds (states left out
        of a mapping are not checked; about an LQR's ``x_eq``); None: run every trajectory to
        ``t_final``.
    dwell : float
        Seconds inside ``band``.
    bounds : mapping {state: bound} or (n,) array, optional
        A trajectory stops with status ``"outside"`` when ``|x_j| > bound_j`` after a sample
        (e.g. ``{"phi": pi / 2}``: the pendulum fell).
    divergence_bound : float
        As in :func:`~sdrekit.simulate`: ``"diverged"`` past this times ``max(1, max |x0|)``.
    substeps : int
        RK4 steps per sample.
    weights : (Q, R), optional
        Weights of ``cost = int x'Qx + u'Ru dt`` up to the exit time; default the controller's.
    optimal_cost : callable ``x0 -> V(x0)``, optional
        The optimal cost when known (e.g. an HJB solution); adds ``cost_ratio = cost / V``.
    client : distributed.Client or str, optional
        Run on a Dask cluster (a Client or a scheduler address) in tasks of about a second.
        Default: this machine, all cores.
    out : path, optional
        A Zarr store: each finished chunk is written as it arrives; calling again with the same
        arguments resumes from what was saved. A store written by other arguments is refused.
    progress : bool
        A progress bar (count, elapsed, ETA).
    chunk_size : int, optional
        Trajectories per chunk (default: about one second of work each).
    fallback : bool
        When the controller cannot be batched, run a per-trajectory loop of ``simulate`` (with
        a warning) instead of raising ``TypeError``.
    connect_timeout : float
        Seconds to reach a scheduler given by address.

    Returns
    -------
    xarray.Dataset
        Dimension ``trajectory`` (and ``state``, ``input``, ``parameter``); coordinates
        ``initial_state`` and ``parameter_value``; variables ``status`` (see
        :data:`SWEEP_STATUS`), ``converged``, ``settling_time`` (entry into the band for good;
        inf when not converged), ``final_time``, ``final_state``, ``cost`` (and ``cost_ratio``),
        ``max_abs_u``, ``saturated_fraction`` (of the samples), ``zone_fraction`` (MET-SDRE
        samples answered by the LQR gain), ``failures`` (failure-policy applications) and
        ``failure`` (the reason of a ``"failed"`` trajectory).
    """
    if not (np.isscalar(t_final) and t_final > 0):
        raise ValueError(f"t_final must be positive, got {t_final!r}")
    if not (np.isscalar(dt) and dt > 0):
        raise ValueError(f"dt must be positive, got {dt!r}")
    steps = steps_of(t_final, dt)
    if steps < 1:
        raise ValueError(f"t_final {t_final} is shorter than one sample dt = {dt}")
    if int(substeps) != substeps or substeps < 1:
        raise ValueError(f"substeps must be a positive integer, got {substeps}")
    if not divergence_bound > 0:
        raise ValueError(f"divergence_bound must be positive, got {divergence_bound}")
    n, m = getattr(controller, "n", None), getattr(controller, "m", None)
    if n is None or m is None or not callable(controller):
        raise TypeError(f"controller must be a sdrekit controller, got {type(controller).__name__}")
    why = unbatchable(controller)
    if why and not fallback:
        check_batchable(controller)
    plant = _plant(model, controller) if not why else None
    if plant is not None and plant.n != n:
        raise ValueError(f"the model has {plant.n} states but the controller expects {n}")
    states = _state_names(plant if plant is not None else model, n)
    inputs = _input_names(plant if plant is not None else model, m)
    X0 = _initial_states(initial_states, n, states)
    N = X0.shape[0]
    if band is not None and not dwell >= 0:
        raise ValueError(f"dwell must be non-negative, got {dwell}")
    band_v = _per_state("band", band, states, np.inf) if band is not None else np.full(n, np.inf)
    if np.any(band_v < 0):
        raise ValueError(f"band must be non-negative, got {band_v}")
    dwell_steps = -1 if band is None else int(np.ceil(dwell / dt - 1e-9))
    bounds_v = _per_state("bounds", bounds, states, np.inf)
    W = _weights(weights, controller, n, m)
    if optimal_cost is not None and not callable(optimal_cost):
        raise TypeError(f"optimal_cost must be a callable x0 -> V(x0), got {optimal_cost!r}")
    if out is not None and client is not None and not isinstance(out, (str, os.PathLike)):
        raise TypeError(f"out must be a path, got {out!r}")
    if chunk_size is not None and (int(chunk_size) != chunk_size or chunk_size < 1):
        raise ValueError(f"chunk_size must be a positive integer, got {chunk_size!r}")
    if why:
        if out is not None or client is not None:
            raise ValueError(f"out= and client= need a batched controller; this one is not "
                             f"({why})")
        warnings.warn(f"controller cannot be batched ({why}): running a per-trajectory loop of "
                      "simulate instead (fallback=True)", RuntimeWarning, stacklevel=2)
        from .sweep_loop import loop_sweep

        return loop_sweep(model, controller, X0, params, t_final=t_final, dt=dt, steps=steps,
                          substeps=substeps, divergence_bound=divergence_bound, band=band_v,
                          dwell=dwell_steps, bounds=bounds_v, weights=W,
                          optimal_cost=optimal_cost, states=states, inputs=inputs,
                          progress=progress)
    pnames, P, given = _parameters(plant, params, N)
    plan = make_plan(plant, controller, dt=dt, steps=steps, substeps=substeps,
                     divergence_bound=divergence_bound, band=band_v, dwell=dwell_steps,
                     bounds=bounds_v)
    key = _sweep_key(plan, X0, P, W, optimal_cost is not None)
    meta = dict(controller=plan.kind, model=plant.name, system=plant.system.name, N=int(N),
                t_final=float(t_final), dt=float(dt), substeps=int(substeps),
                band=band_v.tolist() if band is not None else None, dwell=float(dwell),
                bounds=bounds_v.tolist(), divergence_bound=float(divergence_bound),
                parameters=list(given), key=key)
    V = None
    if optimal_cost is not None:
        V = np.array([float(optimal_cost(x)) for x in X0])
    context = dict(states=states, inputs=inputs, pnames=pnames if given else (), X0=X0, P=P,
                   given=given, dt=dt, W=W, V=V, meta=meta)
    dask_client, owned = _connect(client, connect_timeout)
    try:
        store = _Store(out, context) if out is not None else None
        todo = store.todo() if store is not None else np.ones(N, dtype=bool)
        results = Results(context)
        runner = _DaskRunner(dask_client, plan) if dask_client is not None else _LocalRunner(plan)
        _execute(runner, X0, P, todo, chunk_size, progress, results, store)
    finally:
        if owned:
            dask_client.close()
    return store.load() if store is not None else results.dataset()


def _sweep_key(plan, X0, P, W, with_v) -> str:
    h = hashlib.sha256(plan.key().encode())
    for a in (X0, P, *(W or ())):
        h.update(np.ascontiguousarray(a, dtype=float).tobytes())
    h.update(b"V" if with_v else b"-")
    return h.hexdigest()[:32]


# -- execution ----------------------------------------------------------------------------------
class _LocalRunner:
    """Chunks on this machine's numba threads."""

    def __init__(self, plan):
        import numba

        self.plan = plan
        self.threads = numba.get_num_threads()

    def pilot(self, todo):
        """The first piece to run, whose cost sizes the rest: two trajectories per thread."""
        return _pieces(todo, 2 * self.threads, int(np.flatnonzero(todo)[0]))[:1]

    def target_chunk(self, seconds_per_trajectory, remaining):
        """Trajectories per chunk: about ``_TASK_SECONDS`` of all threads' work."""
        return int(np.clip(_TASK_SECONDS * self.threads / seconds_per_trajectory, self.threads,
                           8192))

    def map(self, X0, P, pieces):
        """``(a, b, results, thread-seconds)`` per piece, in order."""
        prepare(self.plan)
        for a, b in pieces:
            t0 = time.perf_counter()
            res = run_chunk(self.plan, X0[a:b], P[a:b])
            yield a, b, res, (time.perf_counter() - t0) * self.threads


def _task(plan, X0, P, a, b):
    prepare(plan, parallel=False)   # a fresh worker builds the model here, outside the timing
    t0 = time.perf_counter()
    res = run_chunk(plan, X0, P, parallel=False)
    return a, b, res, time.perf_counter() - t0


class _DaskRunner:
    """Chunks as tasks on a Dask cluster, each on one worker thread."""

    def __init__(self, client, plan):
        self.client, self.plan = client, plan
        self._scattered = None

    def threads(self) -> int:
        """Worker threads now (an adaptive cluster's workers may join late)."""
        return max(1, sum(self.client.nthreads().values()))

    def pilot(self, todo):
        """A task of two trajectories for each worker thread: timed where the sweep runs."""
        return _pieces(todo, 2, int(np.flatnonzero(todo)[0]))[:self.threads()]

    def target_chunk(self, seconds_per_trajectory, remaining):
        """Trajectories per task: about ``_TASK_SECONDS`` of one worker thread's work, and no
        more than a quarter of an even share per thread, so that the last tasks balance."""
        share = int(np.ceil(remaining / (_TASKS_PER_THREAD * self.threads())))
        return int(np.clip(min(_TASK_SECONDS / seconds_per_trajectory, share), 1, 8192))

    def map(self, X0, P, pieces):
        """``(a, b, results, seconds)`` per task, as they finish."""
        from distributed import as_completed

        if self._scattered is None:
            self._scattered = self.client.scatter(self.plan, broadcast=True, hash=False)
        futures = [self.client.submit(_task, self._scattered, X0[a:b], P[a:b], a, b,
                                      pure=False) for a, b in pieces]
        try:
            for future in as_completed(futures):
                yield future.result()
        finally:
            for future in futures:
                future.cancel()


def _pieces(todo, size, start=0):
    """Contiguous ranges of at most ``size`` over the rows still to do (from ``start``)."""
    out = []
    idx = np.flatnonzero(todo[start:]) + start
    if idx.size == 0:
        return out
    breaks = np.flatnonzero(np.diff(idx) != 1) + 1
    for run in np.split(idx, breaks):
        out += [(int(run[0]) + a, int(run[0]) + b) for a, b in chunk_bounds(run.size, size)]
    return out


def _execute(runner, X0, P, todo, chunk_size, progress, results, store):
    total = int(todo.sum())
    bar = Progress(total, progress, len(todo) - total)
    try:
        if total == 0:
            return
        if chunk_size is None:
            # pilot pieces measure one thread's seconds per trajectory; their results are kept
            pilot = runner.pilot(todo)
            spent = count = 0
            for a, b, res, seconds in runner.map(X0, P, pilot):
                _done(results, store, bar, a, b, res)
                spent, count = spent + seconds, count + b - a
            todo = todo.copy()
            for a, b in pilot:
                todo[a:b] = False
            chunk_size = runner.target_chunk(max(spent / count, 1e-6), int(todo.sum()))
        for a, b, res, _ in runner.map(X0, P, _pieces(todo, int(chunk_size))):
            _done(results, store, bar, a, b, res)
    finally:
        bar.close()


def _done(results, store, bar, a, b, res):
    part = results.fill(a, b, res)
    if store is not None:
        store.write(a, b, part)
    bar.update(b - a)


# -- the Zarr store -------------------------------------------------------------------------------
class _Store:
    """A Zarr store holding a sweep; ``done`` marks the trajectories already written."""

    def __init__(self, path, context):
        self.path = Path(path)
        self.c = context
        self.meta = context["meta"]
        if self.path.exists():
            self._check()
        else:
            self._create()

    def _check(self):
        import xarray as xr

        try:
            ds = xr.open_zarr(self.path, consolidated=False)
        except Exception as exc:
            raise ValueError(f"out={str(self.path)!r} exists but is not a sweep store "
                             f"({type(exc).__name__}: {exc}); choose another path") from exc
        old = dict(ds.attrs)
        if old.get("key") != self.meta["key"]:
            new = {k: json.dumps(v) if isinstance(v, (list, dict)) or v is None else v
                   for k, v in self.meta.items()}
            diff = [k for k in new if k != "key" and str(old.get(k)) != str(new[k])]
            what = ", ".join(f"{k}: stored {old.get(k)!r}, now {new[k]!r}" for k in diff) or \
                "the initial states, parameter samples, model or controller data differ"
            raise ValueError(f"out={str(self.path)!r} holds a sweep with different arguments "
                             f"({what}); refusing to mix them: use another path, or delete the "
                             "store to start over")
        self._done = ds["done"].values.copy()

    def _create(self):
        N = self.c["X0"].shape[0]
        empty = Results(self.c)
        ds = empty.dataset(done=np.zeros(N, dtype=bool))
        size = min(N, 4096)
        encoding = {k: {"chunks": (size, *ds[k].shape[1:])} for k in ds.data_vars}
        ds.to_zarr(self.path, mode="w-", zarr_format=2, consolidated=False, encoding=encoding)
        self._done = np.zeros(N, dtype=bool)

    def todo(self) -> np.ndarray:
        return ~self._done

    def write(self, a, b, part):
        import xarray as xr

        data = {k: (DIMS.get(k, ("trajectory",)), v) for k, v in part.items()}
        xr.Dataset(data).to_zarr(self.path, region={"trajectory": slice(a, b)},
                                 consolidated=False)
        # written last: an interrupted write leaves these rows to do
        xr.Dataset({"done": (("trajectory",), np.ones(b - a, dtype=bool))}).to_zarr(
            self.path, region={"trajectory": slice(a, b)}, consolidated=False)
        self._done[a:b] = True

    def load(self):
        import xarray as xr

        ds = xr.open_zarr(self.path, consolidated=False).load()
        return ds.drop_vars("done")

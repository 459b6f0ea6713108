"""Many sampled-data closed loops advanced together: the batched kernel behind ``sdrekit.sweep``.

Each trajectory runs the loop of ``simulate(..., dt=dt, integrator="rk4")``: at sample ``k`` the
control ``u_k`` (LQR, the fused SDRE step of :mod:`.sdre`, MET-SDRE: the LQR gain inside the
zone ``|x[zone_index]| < zone_bound``, the SDRE step outside, or a generated C controller's
``<prefix>_step`` on the trajectory's own copy of its state, row ``i`` of ``CS``), saturation,
then the plant over one sample by :mod:`.rk4`, which also integrates the cost moments. A
trajectory stops on its own:

- ``CONVERGED``: ``|x_j - x_eq_j| <= band_j`` for all ``j`` over ``dwell`` samples (``dwell <
  0``: never; ``x_eq`` is the LQR's operating point, the origin otherwise);
- ``COMPLETED``: the horizon of ``steps`` samples is reached;
- ``DIVERGED``: RK4 left ``|x_i| <= limit`` or the state stopped being finite;
- ``OUTSIDE``: after a sample, some ``|x_j| > bounds_j``;
- ``PENDING``: the compiled Riccati solve declined (the status is kept in ``T_CODE``). The
  caller solves that step exactly in Python, writes ``u`` (and the warm start), sets
  ``T_UREADY`` and runs the kernel again: every trajectory resumes where it stopped.

Every per-trajectory quantity lives in row ``i`` of the arrays (state, input, the SDRE workspace
with its warm start, the RK4 workspace with its moments, counters), so trajectories never
interact: results do not depend on how the batch is split or on the number of threads. The
caller pads the workspace rows to whole cache lines (:func:`sdrekit.sim.batch_loop.cache_rows`)
and the small rows are worked on in private copies, so that threads never write to a shared
cache line.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .layout import I_SATURATED, O_K, O_U
from .pointers import call_step
from .rk4 import rk4
from .sdre import sdre_step

# controller kinds (C_STEP_FLOAT: generated float code, states and inputs rounded to float32
# around the call, as ``CController`` does)
LQR, SDRE, MET, C_STEP, C_STEP_FLOAT = 0, 1, 2, 3, 4
# flags a generated step returns (``sdrekit.codegen.layout.STATUS_FLAGS``, checked by the tests)
C_FAILED, C_LINEAR_ZONE, C_SATURATED = 4, 8, 16
# per-trajectory counters, columns of ``T``
(T_STEP, T_STATUS, T_ENTER, T_SAMPLES, T_SATURATED, T_ZONE, T_SDRE, T_CODE, T_UREADY,
 T_LASTSAT, T_GOOD, T_FAILURES) = range(12)
T_SIZE = 12
# trajectory status
RUNNING, COMPLETED, CONVERGED, DIVERGED, OUTSIDE, PENDING, FAILED = range(7)


@njit(cache=True, error_model="numpy", nogil=True)
def _advance(x, u, ws, iws, rws, riws, cs, c_step, t, maxu, khold, kind, gain, x_eq, u_eq, lo,
             hi, saturate, zone_index, zone_bound, band, dwell, steps, bounds):
    """:func:`_run` on private copies of the trajectory's small rows (state, input, counters,
    peak input, held gain): neighbouring rows share cache lines, and two threads writing them
    at every sample would keep moving those lines between the cores."""
    xl, ul, tl, ml, kl = x.copy(), u.copy(), t.copy(), maxu.copy(), khold.copy()
    _run(xl, ul, ws, iws, rws, riws, cs, c_step, tl, ml, kl, kind, gain, x_eq, u_eq, lo, hi,
         saturate, zone_index, zone_bound, band, dwell, steps, bounds)
    x[:] = xl
    u[:] = ul
    t[:] = tl
    maxu[:] = ml
    khold[:] = kl


@njit(cache=True, error_model="numpy", nogil=True)
def _run(x, u, ws, iws, rws, riws, cs, c_step, t, maxu, khold, kind, gain, x_eq, u_eq, lo, hi,
         saturate, zone_index, zone_bound, band, dwell, steps, bounds):
    """Run one trajectory from its counters until it stops; see the module docstring."""
    n = x.size
    m = u.size
    xf = np.empty(n if kind == C_STEP_FLOAT else 0, dtype=np.float32)
    uf = np.empty(m if kind == C_STEP_FLOAT else 0, dtype=np.float32)
    while True:
        k = t[T_STEP]
        if dwell >= 0:
            inside = True
            for j in range(n):
                if not abs(x[j] - x_eq[j]) <= band[j]:
                    inside = False
                    break
            if inside:
                if t[T_ENTER] < 0:
                    t[T_ENTER] = k
                if k - t[T_ENTER] >= dwell:
                    t[T_STATUS] = CONVERGED
                    return
            else:
                t[T_ENTER] = -1
        if t[T_UREADY] == 0:
            sat = 0
            if kind >= C_STEP:  # the step saturates itself
                if kind == C_STEP:
                    flags = call_step(c_step, cs, x, u)
                else:
                    for j in range(n):
                        xf[j] = x[j]
                    flags = call_step(c_step, cs, xf, uf)
                    for i in range(m):
                        u[i] = uf[i]
                if flags & C_LINEAR_ZONE:
                    t[T_ZONE] += 1
                else:
                    t[T_SDRE] += 1
                if flags & C_FAILED:
                    t[T_FAILURES] += 1
                sat = 1 if flags & C_SATURATED else 0
            elif kind == LQR or (kind == MET and abs(x[zone_index]) < zone_bound):
                for i in range(m):
                    s = 0.0
                    for j in range(n):
                        s += gain[i * n + j] * (x[j] - x_eq[j])
                    u[i] = u_eq[i] - s
                if kind == MET:
                    t[T_ZONE] += 1
            else:
                status = sdre_step(x, ws, iws)
                if status < 0:
                    t[T_CODE] = status
                    t[T_STATUS] = PENDING
                    return
                t[T_SDRE] += 1
                t[T_GOOD] = 1
                ok = iws[O_K]
                for i in range(m * n):
                    khold[i] = ws[ok + i]
                if kind == SDRE:
                    ou = iws[O_U]
                    for i in range(m):
                        u[i] = ws[ou + i]
                    sat = iws[I_SATURATED]
                else:
                    for i in range(m):
                        s = 0.0
                        for j in range(n):
                            s -= khold[i * n + j] * x[j]
                        u[i] = s
            if saturate != 0 and (kind == LQR or kind == MET):
                for i in range(m):
                    if u[i] < lo[i]:
                        u[i] = lo[i]
                        sat = 1
                    elif u[i] > hi[i]:
                        u[i] = hi[i]
                        sat = 1
            t[T_LASTSAT] = sat
        t[T_UREADY] = 0
        t[T_SAMPLES] += 1
        t[T_SATURATED] += t[T_LASTSAT]
        for i in range(m):
            a = abs(u[i])
            if a > maxu[i]:
                maxu[i] = a
        if k >= steps:
            t[T_STATUS] = COMPLETED
            return
        t[T_STEP] = k + 1
        if rk4(x, u, rws, riws) != 0:
            # as simulate: the diverged state is a last sample, the input held
            t[T_SAMPLES] += 1
            t[T_SATURATED] += t[T_LASTSAT]
            t[T_STATUS] = DIVERGED
            return
        for j in range(n):
            if abs(x[j]) > bounds[j]:
                t[T_STATUS] = OUTSIDE
                return


@njit(cache=True, parallel=True, error_model="numpy")
def closed_loop(X, U, WS, IWS, RWS, riws, CS, c_step, T, MAXU, KHOLD, active, kind, gain, x_eq,
                u_eq, lo, hi, saturate, zone_index, zone_bound, band, dwell, steps, bounds):
    """Advance the trajectories ``active`` (row indices), in parallel over them (``CS``,
    ``c_step``: the C states and the step's address of kind ``C_STEP``; unused otherwise)."""
    for c in prange(active.size):
        i = active[c]
        _advance(X[i], U[i], WS[i], IWS[i], RWS[i], riws, CS[i], c_step, T[i], MAXU[i],
                 KHOLD[i], kind, gain, x_eq, u_eq, lo, hi, saturate, zone_index, zone_bound,
                 band, dwell, steps, bounds)


@njit(cache=True, error_model="numpy", nogil=True)
def closed_loop_serial(X, U, WS, IWS, RWS, riws, CS, c_step, T, MAXU, KHOLD, active, kind, gain,
                       x_eq, u_eq, lo, hi, saturate, zone_index, zone_bound, band, dwell, steps,
                       bounds):
    """:func:`closed_loop` on the calling thread only (for a worker that runs several tasks
    at once on its own threads)."""
    for c in range(active.size):
        i = active[c]
        _advance(X[i], U[i], WS[i], IWS[i], RWS[i], riws, CS[i], c_step, T[i], MAXU[i],
                 KHOLD[i], kind, gain, x_eq, u_eq, lo, hi, saturate, zone_index, zone_bound,
                 band, dwell, steps, bounds)

"""The compiled Riccati solvers as C-callable functions, ``int64 f(double *ws, int64 *iws)``:
:mod:`.core_care` (CARE) and :mod:`.core_dare` (discretization when asked, then the DARE).

They solve on the workspace of :mod:`.layout`, warm-started from ``X`` (and ``Xp``), with every
temporary taken from the workspace's scratch (no allocation per solve). Kernels call them
through their addresses (:func:`.pointers.call_solver`) instead of linking them in: numba
re-optimizes every linked callee in each caller, so one shared copy keeps the compile of every
kernel that solves a Riccati equation short; and a program that only needs the CARE never
compiles the DARE solver.
"""

from __future__ import annotations

from numba import types

from .layout import I_ITER, I_WARM, O_SCRATCH
from .options import leaf
from .views import matrix_view

SIGNATURE = types.int64(types.CPointer(types.float64), types.CPointer(types.int64))


def scratch_size(n: int, m: int) -> tuple[int, int]:
    """Float and int scratch of both solvers (continuous or discrete)."""
    from . import care, dare, expm

    sizes = [care.scratch_size(n, m), dare.scratch_size(n, m), expm.scratch_size(n, m)]
    return max(s[0] for s in sizes), max(s[1] for s in sizes)


def solver_address(discrete: bool) -> int:
    """The address of the CARE or DARE solver (compiling or loading it on first use)."""
    if discrete:
        from .core_dare import riccati_dare

        return riccati_dare.address
    from .core_care import riccati_care

    return riccati_care.address


@leaf
def block(ws, iws, slot, r, c):
    """The (r, c) float block at offset ``iws[slot]``, as a view."""
    return matrix_view(ws, iws[slot], r, c)


@leaf
def scratch(ws, iws, iscratch_slot):
    """The float and int scratch of the workspace."""
    return ws[iws[O_SCRATCH]:], iws[iws[iscratch_slot]:]


@leaf
def record(iws, status, warm, iterations):
    """Store the iteration count and the warm-start level after a solve."""
    iws[I_ITER] = int(iterations)
    if status == 0:
        iws[I_WARM] = min(warm + 1, 2)  # a continued sequence: extrapolate from the next step
    elif status > 0:
        iws[I_WARM] = 1                 # a direct solve: the previous solution may be far

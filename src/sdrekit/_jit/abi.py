"""What the C-callable solvers of :mod:`.core_care` and :mod:`.core_dare` share: their signature
``int64 f(double *ws, int64 *iws)`` and the views and bookkeeping on the workspace of
:mod:`.layout` (a leaf: it imports none of the solvers, so :mod:`.core` can import them)."""

from __future__ import annotations

from numba import types

from .layout import I_ITER, I_WARM, O_SCRATCH
from .options import leaf
from .status import Status
from .views import matrix_view

SIGNATURE = types.int64(types.CPointer(types.float64), types.CPointer(types.int64))
_WARM = int(Status.WARM)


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
    if status == _WARM:
        iws[I_WARM] = min(warm + 1, 3)  # a continued sequence: extrapolate from the next step
    elif status > _WARM:
        iws[I_WARM] = 1                 # a direct solve: the previous solution may be far

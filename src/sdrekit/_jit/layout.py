"""Slots of the flat workspace shared by the compiled solver, the SDRE step and the batch
kernel (pure Python: importing it does not import numba).

``iws`` (int64) holds sizes, settings, addresses, outputs and the offsets of the float blocks;
``ws`` (float64) holds scalar settings in its header and then the blocks of :data:`BLOCKS`.
Changing a slot here needs the numba caches of :mod:`sdrekit._jit` cleared (numba tracks each
kernel's own source file only).
"""

from __future__ import annotations

from .algorithm import CONSTANTS
from .status import Status

# int slots
I_N, I_M, I_NP, I_WS_SIZE = 0, 1, 2, 3
I_DISCRETE, I_METHOD = 4, 5            # METHOD: 0 Ad, Bd given; 1 Euler; 2 zero-order hold
I_EVAL, I_ADDR_A, I_ADDR_B, I_ADDR_SOLVER = 6, 7, 8, 9
I_WARM, I_MAXITER, I_SATURATE = 10, 11, 12  # WARM: solutions kept (0; 1 X; 2 X, Xp; 3 X, Xp, Xpp)
I_ITER, I_SATURATED = 13, 14           # outputs
I_IWS_SIZE, I_ISCRATCH = 15, 16        # total length of iws, offset of its int scratch
I_QMODE = 17                           # 0: Q given; 1: Q(x) = inverse Gramian of A(x) (5.12)
                                       # 2: Q(x) generated (I_ADDR_Q)
I_ZONE, I_ZONE_INDEX = 18, 19          # MET-SDRE zone: 0 none, 1 |x[I_ZONE_INDEX]| < bound
I_OFF = 20                             # offsets of the float blocks, in BLOCKS order
BLOCKS = ("p", "Q", "R", "lo", "hi", "X", "Xp", "Xpp", "kept", "K", "u", "A", "B", "Ad", "Bd",
          "K0", "scratch")
(O_P, O_Q, O_R, O_LO, O_HI, O_X, O_XP, O_XPP, O_KEPT, O_K, O_U, O_A, O_B, O_AD, O_BD, O_K0,
 O_SCRATCH) = range(I_OFF, I_OFF + len(BLOCKS))
I_SIZE = I_OFF + len(BLOCKS)           # the weight slots follow, then the int scratch
# state-dependent weights of the SDRE step (read by it alone, so no other kernel's cache goes
# stale): QMODE 2 is Q(x) from the generated function at I_ADDR_Q; RMODE 1, R(x) from I_ADDR_R
I_ADDR_Q, I_ADDR_R, I_RMODE = I_SIZE, I_SIZE + 1, I_SIZE + 2
I_WEIGHT_SLOTS = 3

# float slots
F_DT, F_RTOL, F_ITERATIONS, F_RESIDUAL, F_FILL = 0, 1, 2, 3, 4  # FILL: Gramian fill
F_ZONE_BOUND = 5                       # MET-SDRE zone bound
F_HEADER = 6

# status codes beyond those of the Riccati solvers, as numba constants (see status.py)
DISC_FAILED = int(Status.DISC_FAILED)
MODEL_NOT_FINITE = int(Status.MODEL_NOT_FINITE)
X_NOT_FINITE = int(Status.X_NOT_FINITE)
WEIGHT_FAILED = int(Status.WEIGHT_FAILED)
LINEAR_ZONE = int(Status.LINEAR_ZONE)


def kept_size(n: int) -> int:
    """Length of the ``kept`` block: the last Kronecker LU of the CARE's Newton step (its
    ``N^2`` factors, ``N`` pivots and a validity flag, ``N = n (n + 1) / 2``) and the chord
    start's back-off and count-down (see :func:`sdrekit._jit.care.chord_kleinman`); empty above
    ``KRONECKER_MAX_N``."""
    N = n * (n + 1) // 2
    return N * N + N + 3 if n <= CONSTANTS["double"]["KRONECKER_MAX_N"] else 0


def block_shapes(n: int, m: int, n_params: int, scratch: int) -> dict:
    """Shape of each float block of :data:`BLOCKS`."""
    return {"p": (n_params,), "Q": (n, n), "R": (m, m), "lo": (m,), "hi": (m,), "X": (n, n),
            "Xp": (n, n), "Xpp": (n, n), "kept": (kept_size(n),), "K": (m, n), "u": (m,),
            "A": (n, n), "B": (n, m), "Ad": (n, n), "Bd": (n, m), "K0": (m, n),
            "scratch": (scratch,)}

"""The memory layout of the generated ``<prefix>_t`` struct: one list of fields, from which both
the C header and the ctypes mirror used by the tests are written."""

from __future__ import annotations

from dataclasses import dataclass

from .._jit.algorithm import CONSTANTS
from .spec import Design

__all__ = ["Field", "fields", "STATUS_FLAGS", "active_flags"]

# status flag name -> (bit, meaning), per design kind
STATUS_FLAGS = {
    "controller": {
        "COLD_START": (1, "no warm start gave a certified solution: solved directly (matrix "
                          "sign / doubling; fixed point: unused)"),
        "NOT_CONVERGED": (2, "budget exhausted before the tolerance: last certified iterate "
                             "used"),
        "FAILED": (4, "no certified solution at x: the fallback (README) is applied and "
                      "the warm start kept"),
        "LINEAR_ZONE": (8, "MET-SDRE: x in the linear zone, gain K_ZONE, nothing solved"),
        "SATURATED": (16, "an input was clipped to its bound"),
    },
    "observer": {
        "NO_UPDATE": (1, "H P- H' + Rv not positive definite: update skipped, x = x-"),
        "QD_HELD": (2, "the inverse Gramian Qd(x) does not exist at x: previous Qd used"),
    },
}


@dataclass(frozen=True)
class Field:
    """A struct member: ``ctype`` is ``"real"``, ``"int"`` or ``"ulong"``; ``count`` 1 is a
    scalar."""

    name: str
    ctype: str
    count: int
    doc: str
    scratch: bool = False


def fields(design: Design) -> list[Field]:
    """The members of ``<prefix>_t`` for ``design``, in declaration order."""
    n, m, p = design.n, design.m, design.p
    ns = n * (n + 1) // 2
    gramian = design.Q is None
    if design.kind == "sdc-kf":
        out = [Field("x", "real", n, "the estimate x[k|k]"),
               Field("P", "real", n * n, "its covariance P[k|k]"),
               Field("L", "real", n * p, "the last Kalman gain (N x NY)"),
               Field("innovation", "real", p, "the last innovation y - H x-"),
               Field("status", "int", 1, "flags of the last step"),
               Field("steps", "ulong", 1, "steps since reset"),
               Field("skipped", "ulong", 1, "steps whose update was skipped")]
        scratch = [("f", n * n), ("xp", n), ("pp", n * n), ("h", p * n),
                   ("t", n * max(n, p)), ("s", p * p)]
        if m:
            scratch.insert(1, ("g", n * m))
        if gramian:
            out.insert(4, Field("qd", "real", n * n, "the last good inverse-Gramian Qd(x)"))
            scratch.append(("gw", 2 * n * n + n))
        return out + [Field(name, "real", count, "", scratch=True) for name, count in scratch]
    if design.method == "fixed-point":
        out = [Field("P", "real", n * n, "Riccati solution of the last good step (the warm "
                                         "start)"),
               Field("K", "real", m * n, "the last good gain (M x N), held on failure"),
               Field("status", "int", 1, "flags of the last step"),
               Field("iterations", "int", 1, "fixed-point iterations in the last step"),
               Field("started", "int", 1, "1 once a step has solved (selects the fixed-point "
                                          "budget)")]
        scratch = [("a", n * n), ("b", n * m), ("ac", n * n), ("w", n * n), ("pn", n * n),
                   ("pw", n * n), ("kw", m * n), ("chk", n * n), ("sys", ns * ns), ("rhs", ns),
                   ("pb", n * m), ("gm", m * m), ("btpa", m * n)]
    else:
        out = [Field("P", "real", n * n, "Riccati solution of the last good step (the warm "
                                         "start)"),
               Field("Pp", "real", n * n, "the solution before it (extrapolated warm start)"),
               Field("Ppp", "real", n * n, "the solution before Pp"),
               Field("K", "real", m * n, "the last good gain (M x N), held on failure"),
               Field("status", "int", 1, "flags of the last step"),
               Field("solve", "int", 1, "SOLVE_* status of the last Riccati solve"),
               Field("iterations", "int", 1, "Lyapunov solves in the last step"),
               Field("warm", "int", 1, "the last solutions along the run (0: none, P is "
                                       "P_INIT; 1: P; 2: P, Pp; 3: P, Pp, Ppp)")]
        scratch = [("a", n * n), ("b", n * m), ("g", n * n), ("xw", n * n), ("xc", n * n),
                   ("atx", n * n), ("gx", n * n), ("xgx", n * n), ("ac", n * n), ("w", n * n),
                   ("nk", n * n), ("chk", n * n), ("kw", m * n)]
        if n > CONSTANTS["double"]["KRONECKER_MAX_N"]:   # O(n^3) sign / Smith iterations
            scratch += [("sys", 5 * n * n), ("rhs", 1)]
        else:                                            # the symmetric Kronecker system
            scratch += [("sys", ns * ns), ("rhs", ns)]
        if design.discrete:
            scratch += [("pb", n * m), ("gm", m * m), ("btpa", m * n), ("sda", 7 * n * n)]
        else:
            scratch += [("hz", 4 * n * n), ("hzi", 4 * n * n), ("hzw", 4 * n * n),
                        ("ls1", n * n), ("ls2", n * n)]
    out += [Field("steps", "ulong", 1, "steps since reset"),
            Field("failures", "ulong", 1, "steps with the FAILED flag since reset"),
            Field("zone_steps", "ulong", 1, "MET-SDRE steps in the linear zone since reset")]
    if gramian:
        scratch += [("q", n * n), ("gw", 2 * n * n + n)]
    return out + [Field(name, "real", count, "", scratch=True) for name, count in scratch]


def active_flags(design: Design) -> dict:
    """The status flags the generated step can return: name -> (bit, meaning)."""
    kind = "observer" if design.kind == "sdc-kf" else "controller"
    skip = set()
    if design.zone is None:
        skip.add("LINEAR_ZONE")
    if design.saturation is None:
        skip.add("SATURATED")
    if design.Q is not None:
        skip.add("QD_HELD")
    return {k: v for k, v in STATUS_FLAGS[kind].items() if k not in skip}

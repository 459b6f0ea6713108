"""Per-call timing: every call timed on its own, statistics over the calls.

The garbage collector is paused while timing; the first call (warm-up, cold caches, a cold
Riccati start) is left out of the statistics and reported on its own.
"""

from __future__ import annotations

import gc
import time
from dataclasses import dataclass

import numpy as np

__all__ = ["Timing", "time_calls", "time_block"]


@dataclass(frozen=True)
class Timing:
    """Per-call statistics in microseconds."""

    median: float
    p99: float
    worst: float
    first: float
    calls: int

    @classmethod
    def from_ns(cls, ns: np.ndarray, first_ns: float) -> Timing:
        us = np.asarray(ns, dtype=float) / 1e3
        return cls(float(np.median(us)), float(np.percentile(us, 99)), float(us.max()),
                   first_ns / 1e3, int(us.size))


def time_calls(fn, inputs, *, rounds: int = 1) -> Timing:
    """Time ``fn(x)`` for each ``x`` of ``inputs`` (in order, ``rounds`` times)."""
    clock = time.perf_counter_ns
    t0 = clock()
    fn(inputs[0])
    first = clock() - t0
    out = np.empty(rounds * len(inputs), dtype=np.int64)
    k = 0
    enabled = gc.isenabled()
    gc.disable()
    try:
        for _ in range(rounds):
            for x in inputs:
                t0 = clock()
                fn(x)
                out[k] = clock() - t0
                k += 1
    finally:
        if enabled:
            gc.enable()
    return Timing.from_ns(out, first)


def time_block(fn, *, repeats: int = 3) -> float:
    """Best wall time in seconds of ``fn()`` over ``repeats`` runs."""
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best

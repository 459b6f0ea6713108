"""Figures of merit of a weight estimate (thesis §5.1.2): the time to enter and stay inside a
tolerance band around the true weight, the overshoot, and the final error."""

from __future__ import annotations

from dataclasses import dataclass
from itertools import pairwise

import numpy as np

from .._validation import as_vector

__all__ = ["WeighingMetrics", "band_entry_time", "cycle_amplitude", "cycle_frequency",
           "final_error", "overshoot", "weighing_metrics"]


def _series(t, estimate):
    t = as_vector("t", t)
    est = np.asarray(estimate, dtype=float).reshape(-1)
    if est.shape != t.shape:
        raise ValueError(f"estimate must have the shape of t {t.shape}, got {est.shape}")
    if t.size and np.any(np.diff(t) <= 0):
        raise ValueError("t must be strictly increasing")
    return t, est


def _check_target(target: float) -> float:
    target = float(target)
    if not target > 0:
        raise ValueError(f"target must be a positive weight, got {target}")
    return target


def band_entry_time(t, estimate, target: float, band: float = 0.04, *,
                    t_start: float = 0.0, min_hold: float = 0.0) -> float:
    """Time after ``t_start`` from which the estimate stays within ``+-band * target``.

    Parameters
    ----------
    t, estimate : (N,) sample times and estimates
    target : float
        The true weight (> 0).
    band : float
        Relative half-width (thesis: 4 %).
    t_start : float
        Time origin, e.g. the first impact of the product.
    min_hold : float
        The estimate must be seen inside the band for at least this long before the record
        ends; an entry closer to the end counts as not settled.

    Returns
    -------
    float
        Seconds after ``t_start``; ``inf`` when the estimate does not settle within the record
        (the last sample is outside the band, or the final stay is shorter than ``min_hold``).
        NaN samples count as outside.
    """
    t, est = _series(t, estimate)
    target = _check_target(target)
    if not band > 0:
        raise ValueError(f"band must be positive, got {band}")
    keep = t >= t_start
    if not np.any(keep):
        raise ValueError(f"no sample at or after t_start = {t_start}")
    tt, ee = t[keep], est[keep]
    inside = np.abs(ee - target) <= band * target
    outside = np.flatnonzero(~inside)
    if outside.size == 0:
        return 0.0
    if outside[-1] == tt.size - 1:
        return float("inf")
    entry = tt[outside[-1] + 1]
    if tt[-1] - entry < min_hold:
        return float("inf")
    return float(entry - t_start)


def overshoot(t, estimate, target: float, *, t_start: float = 0.0) -> float:
    """``max(estimate - target) / target`` after ``t_start``, 0 when never above the target."""
    t, est = _series(t, estimate)
    target = _check_target(target)
    ee = est[t >= t_start]
    if ee.size == 0:
        raise ValueError(f"no sample at or after t_start = {t_start}")
    return float(max(0.0, np.nanmax(ee) - target) / target)


def final_error(t, estimate, target: float, *, window: float = 0.1) -> tuple[float, float]:
    """Relative mean error and relative standard deviation over the last ``window`` seconds."""
    t, est = _series(t, estimate)
    target = _check_target(target)
    tail = est[t >= t[-1] - window]
    return float((np.mean(tail) - target) / target), float(np.std(tail) / target)


@dataclass(frozen=True)
class WeighingMetrics:
    """The figures of merit of one estimate.

    Attributes
    ----------
    band_entry : float
        Seconds after the impact to enter and stay in the band (``inf``: never).
    overshoot : float
        Relative overshoot (0.25 = 25 %).
    final_error, final_std : float
        Relative mean error and spread over the final window.
    """

    band_entry: float
    overshoot: float
    final_error: float
    final_std: float


def weighing_metrics(t, estimate, target: float, *, t_start: float = 0.0, band: float = 0.04,
                     window: float = 0.1, min_hold: float = 0.0) -> WeighingMetrics:
    """All figures of merit at once (see :func:`band_entry_time`, :func:`overshoot`,
    :func:`final_error`)."""
    err, std = final_error(t, estimate, target, window=window)
    return WeighingMetrics(band_entry_time(t, estimate, target, band, t_start=t_start,
                                           min_hold=min_hold),
                           overshoot(t, estimate, target, t_start=t_start), err, std)


def cycle_frequency(t, x) -> tuple[np.ndarray, np.ndarray]:
    """Frequency of an oscillation from its upward zero crossings (linearly interpolated).

    Returns
    -------
    t_mid, f : (K,) the middle of each cycle and its frequency [Hz]; empty with < 2 crossings.
    """
    t, x = _series(t, x)
    k = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
    tc = t[k] - x[k] * (t[k + 1] - t[k]) / (x[k + 1] - x[k])
    if tc.size < 2:
        return np.empty(0), np.empty(0)
    return 0.5 * (tc[1:] + tc[:-1]), 1.0 / np.diff(tc)


def cycle_amplitude(t, x) -> tuple[np.ndarray, np.ndarray]:
    """Amplitude of each cycle: half the peak-to-peak between successive upward zero crossings.

    Returns
    -------
    t_mid, a : (K,) the middle of each cycle and its amplitude.
    """
    t, x = _series(t, x)
    k = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
    if k.size < 2:
        return np.empty(0), np.empty(0)
    amp = np.array([0.5 * (x[a:b + 1].max() - x[a:b + 1].min()) for a, b in pairwise(k)])
    return 0.5 * (t[k[1:]] + t[k[:-1]]), amp

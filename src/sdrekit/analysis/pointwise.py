"""Pointwise controllability and observability of an SDC over a region (thesis §3.3, [2]).

At each state the pair ``(A(x), B(x))`` is tested like a linear system: the rank of
``[B, AB, ..., A^(n-1) B]`` and, as a margin, its singular values. The margin reported is the
inverse condition number ``sigma_min / sigma_max`` (0 where the rank drops, 1 for a perfectly
conditioned matrix), which does not depend on the scale of ``B``; ``sigma_min`` is kept too.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validation import as_matrix

__all__ = ["PointwiseRank", "controllability", "observability", "region"]


def region(bounds, num=21) -> np.ndarray:
    """A grid of states, (N, n), over ``bounds = [(low, high), ...]`` with ``num`` points per axis
    (an int or one per axis)."""
    bounds = np.asarray(bounds, dtype=float)
    if bounds.ndim != 2 or bounds.shape[1] != 2:
        raise ValueError(f"bounds must be a sequence of (low, high) pairs, got shape "
                         f"{bounds.shape}")
    if np.any(bounds[:, 0] >= bounds[:, 1]):
        raise ValueError(f"bounds: every low must be below its high, got {bounds.tolist()}")
    nums = np.broadcast_to(np.asarray(num, dtype=int), (bounds.shape[0],))
    if np.any(nums < 1):
        raise ValueError(f"num must be positive, got {num}")
    axes = [np.linspace(lo, hi, k) for (lo, hi), k in zip(bounds, nums, strict=False)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(axes))


@dataclass(frozen=True)
class PointwiseRank:
    """Rank and margin of the pointwise controllability (or observability) matrix.

    Attributes
    ----------
    points : (N, n) states
    rank : (N,) int
    sigma : (N, n) singular values, largest first
    n : int
        Full rank.
    kind : str
        ``"controllability"`` or ``"observability"``.
    """

    points: np.ndarray
    rank: np.ndarray
    sigma: np.ndarray
    n: int
    kind: str

    @property
    def sigma_min(self) -> np.ndarray:
        return self.sigma[:, -1]

    @property
    def margin(self) -> np.ndarray:
        """``sigma_min / sigma_max`` per point (0 where rank is deficient)."""
        top = self.sigma[:, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            out = np.where(top > 0, self.sigma[:, -1] / top, 0.0)
        return np.where(self.rank < self.n, 0.0, out)

    @property
    def condition(self) -> np.ndarray:
        """``sigma_max / sigma_min`` per point (inf where rank is deficient)."""
        m = self.margin
        with np.errstate(divide="ignore"):
            return np.where(m > 0, 1.0 / m, np.inf)

    @property
    def full(self) -> np.ndarray:
        """Mask of the points with full rank."""
        return self.rank == self.n

    @property
    def deficient(self) -> np.ndarray:
        """The states (K, n) where the rank drops."""
        return self.points[~self.full]

    @property
    def fraction_full(self) -> float:
        return float(np.mean(self.full))

    def summary(self) -> dict:
        """Fraction of full-rank points and the minimum / median margin."""
        m = self.margin
        return {"kind": self.kind, "points": len(m), "fraction_full": self.fraction_full,
                "margin_min": float(np.min(m)), "margin_median": float(np.median(m)),
                "rank_min": int(np.min(self.rank))}


def _rank(M: np.ndarray, n: int, rtol: float):
    sigma = np.linalg.svd(M, compute_uv=False)
    top = sigma[:, :1]
    tol = rtol * np.maximum(top, np.finfo(float).tiny)
    rank = np.sum(sigma > tol, axis=1)
    return rank, sigma[:, :n]


def _points(points, n: int) -> np.ndarray:
    X = as_matrix("points", np.atleast_2d(points), (None, n))
    return X


def controllability(sdc, points, *, rtol: float = 1e-9, params=None) -> PointwiseRank:
    """Pointwise controllability of ``(A(x), B(x))`` at each state of ``points`` (N, n).

    Parameters
    ----------
    sdc : SDC (anything with ``A_batch``, ``B_batch`` and ``n``)
    points : (N, n) array, e.g. from :func:`region`
    rtol : float
        A singular value below ``rtol * sigma_max`` counts as zero.

    Returns
    -------
    PointwiseRank
    """
    X = _points(points, sdc.n)
    A = sdc.A_batch(X, params)
    B = sdc.B_batch(X, params)
    blocks = [B]
    for _ in range(sdc.n - 1):
        blocks.append(A @ blocks[-1])
    M = np.concatenate(blocks, axis=2)
    rank, sigma = _rank(M, sdc.n, rtol)
    return PointwiseRank(X, rank, sigma, sdc.n, "controllability")


def observability(sdc, points, *, rtol: float = 1e-9, params=None) -> PointwiseRank:
    """Pointwise observability of ``(A(x), C(x))``: rank of ``[C; CA; ...; CA^(n-1)]``.

    The SDC needs ``C`` (``SDC(..., C=...)``).
    """
    X = _points(points, sdc.n)
    A = sdc.A_batch(X, params)
    C = sdc.C_batch(X, params)
    blocks = [C]
    for _ in range(sdc.n - 1):
        blocks.append(blocks[-1] @ A)
    M = np.concatenate(blocks, axis=1)
    rank, sigma = _rank(M, sdc.n, rtol)
    return PointwiseRank(X, rank, sigma, sdc.n, "observability")

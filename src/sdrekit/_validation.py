"""The one place that checks shapes, symmetry, definiteness and finiteness of user input."""

from __future__ import annotations

import numpy as np

__all__ = [
    "as_matrix",
    "as_vector",
    "as_symmetric",
    "check_finite",
]

_SYM_RTOL = 1e-10


def check_finite(name: str, value: np.ndarray) -> np.ndarray:
    """Raise ``ValueError`` naming ``name`` when ``value`` holds NaN or inf."""
    if not np.all(np.isfinite(value)):
        bad = np.argwhere(~np.isfinite(np.atleast_1d(value)))[0]
        found = np.atleast_1d(value)[tuple(bad)]
        raise ValueError(f"{name} must be finite, found {found} at index {tuple(bad)}")
    return value


def as_matrix(name: str, value, shape: tuple[int | None, int | None] | None = None) -> np.ndarray:
    """Return ``value`` as a finite float64 2-D array of the expected ``shape``.

    A ``None`` in ``shape`` accepts any size along that axis; a scalar is promoted to (1, 1).
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a numeric matrix, got {value!r}") from exc
    if arr.ndim == 0:
        arr = arr.reshape(1, 1)
    if arr.ndim == 1 and shape is not None and shape[1] == 1:
        arr = arr.reshape(-1, 1)
    if arr.ndim != 2:
        raise ValueError(f"{name} must be 2-D, got an array of shape {arr.shape}")
    if shape is not None:
        for axis, expected in enumerate(shape):
            if expected is not None and arr.shape[axis] != expected:
                want = tuple("any" if s is None else s for s in shape)
                raise ValueError(f"{name} must be {want}, got {arr.shape}".replace("'", ""))
    return check_finite(name, arr)


def as_vector(name: str, value, size: int | None = None) -> np.ndarray:
    """Return ``value`` as a finite float64 1-D array of length ``size``."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a numeric vector, got {value!r}") from exc
    if arr.ndim > 1:
        raise ValueError(f"{name} must be a vector, got an array of shape {arr.shape}")
    arr = arr.reshape(-1)
    if size is not None and arr.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},), got {arr.shape}")
    return check_finite(name, arr)


def as_symmetric(
    name: str, value, size: int, *, definite: str = "semi"
) -> np.ndarray:
    """Return a finite, symmetric ``(size, size)`` weight, symmetrized, checked for definiteness.

    Parameters
    ----------
    definite : {"semi", "positive"}
        ``"semi"`` requires positive semidefinite, ``"positive"`` positive definite;
        both use a tolerance relative to the largest entry.
    """
    arr = as_matrix(name, value, (size, size))
    scale = max(1.0, float(np.max(np.abs(arr))))
    if not np.allclose(arr, arr.T, rtol=0.0, atol=_SYM_RTOL * scale):
        raise ValueError(f"{name} must be symmetric, got max |{name} - {name}.T| = "
                         f"{np.max(np.abs(arr - arr.T)):.3g}")
    arr = 0.5 * (arr + arr.T)
    eig_min = float(np.linalg.eigvalsh(arr)[0])
    tol = 1e-12 * scale * size
    if definite == "positive" and eig_min <= tol:
        raise ValueError(f"{name} must be positive definite, smallest eigenvalue is {eig_min:.3g}")
    if definite == "semi" and eig_min < -tol:
        raise ValueError(f"{name} must be positive semidefinite, smallest eigenvalue is "
                         f"{eig_min:.3g}")
    return arr

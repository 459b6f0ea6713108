"""Evaluate a generated model function from Python, at one point or along a batch."""

from __future__ import annotations

from .options import entry
from .pointers import call_model


@entry
def evaluate(address, x, u, p, out):
    """``out = f(x, u, p)`` for the generated function at ``address``."""
    call_model(address, x, u, p, out)


@entry
def evaluate_batch(address, X, U, p, out):
    """``out[k] = f(X[k], U[k], p)`` for each row (``U`` may have a single row, broadcast)."""
    single = U.shape[0] == 1
    for k in range(X.shape[0]):
        call_model(address, X[k], U[0] if single else U[k], p, out[k])

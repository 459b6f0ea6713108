"""Compile options shared by the kernels.

``kernel``: internal functions, never called from Python. No CPython or C wrappers and NumPy's
error model (no exception paths for division by zero; results are checked for finiteness
instead): less code for numba to generate and LLVM to optimize, so a cold compile is shorter.
``leaf``: small helpers (the same options: LLVM inlines them when it optimizes the linked
module; asking numba to inline them multiplies compile time). ``entry``: called from Python.
"""

from __future__ import annotations

from numba import njit

kernel = njit(cache=True, error_model="numpy", no_cpython_wrapper=True, no_cfunc_wrapper=True)
leaf = kernel
entry = njit(cache=True, error_model="numpy")

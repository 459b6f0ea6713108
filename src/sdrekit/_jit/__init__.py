"""Numba kernels behind sdrekit's compiled fast path.

Importing anything here imports numba, so the rest of the package imports these modules lazily,
inside the functions that need them: ``import sdrekit`` stays fast and numba-free. Every kernel is
``@njit(cache=True)``: after the first run its machine code is loaded from disk.

Modules
-------
linalg      small dense LU, inverse, Cholesky test, matrix products into preallocated arrays
lyapunov    continuous Lyapunov and discrete Stein equations by symmetric-Kronecker LU
care        Newton-Kleinman with warm start, matrix-sign direct solve, stabilization certificate
dare        Hewer's iteration with warm start, structure-preserving doubling, certificate
expm        matrix exponential (Pade 7, scaling and squaring) and zero-order-hold discretization
sdre        one SDRE step on evaluated matrices: discretize, solve, gain, input, saturation
kalman      one predict + update step of the SDC Kalman filter
batch       Riccati solutions over stacks of matrices, parallel over cores
special     removable-singularity functions (sin(a)/a, ...) exact at a = 0
"""

"""Fixed-step RK4 of a generated plant right-hand side over one sample, input held (ZOH).

``rk4(x, u, ws, iws)`` advances ``x`` in place by ``substeps`` classic Runge-Kutta steps of size
``h``, and adds to the moment blocks ``Mx += int x x' dt`` (the same RK4 quadrature on the stage
states) and ``Mu += h substeps u u'``, so closed-loop costs come out of the run for any weights.
Returns 1 when the state stops being finite or leaves ``|x_i| <= limit`` (the sample is then
incomplete), else 0.

Layout: ``iws = [address, n, m, n_params, substeps, off_p, off_Mx, off_Mu]``,
``ws = [h, limit, p, Mx, Mu, 5 n scratch]``.
"""

from __future__ import annotations

from .options import entry
from .pointers import call_model

R_ADDR, R_N, R_M, R_NP, R_SUBSTEPS, R_OFF_P, R_OFF_MX, R_OFF_MU = range(8)
R_SIZE = 8
F_H, F_LIMIT, F_HEADER = 0, 1, 2


@entry
def rk4(x, u, ws, iws):
    """Advance ``x`` over one sample; see the module docstring."""
    n, m, npar = iws[R_N], iws[R_M], iws[R_NP]
    address = iws[R_ADDR]
    h = ws[F_H]
    limit = ws[F_LIMIT]
    p = ws[iws[R_OFF_P]:iws[R_OFF_P] + npar]
    Mx = ws[iws[R_OFF_MX]:iws[R_OFF_MX] + n * n]
    Mu = ws[iws[R_OFF_MU]:iws[R_OFF_MU] + m * m]
    o = iws[R_OFF_MU] + m * m       # five stage vectors follow the moments
    k1 = ws[o:o + n]
    k2 = ws[o + n:o + 2 * n]
    k3 = ws[o + 2 * n:o + 3 * n]
    k4 = ws[o + 3 * n:o + 4 * n]
    z = ws[o + 4 * n:o + 5 * n]
    for _ in range(iws[R_SUBSTEPS]):
        call_model(address, x, u, p, k1)
        for i in range(n):
            z[i] = x[i] + 0.5 * h * k1[i]
        for i in range(n):
            for j in range(n):
                Mx[i * n + j] += h / 6.0 * x[i] * x[j] + h / 3.0 * z[i] * z[j]
        call_model(address, z, u, p, k2)
        for i in range(n):
            z[i] = x[i] + 0.5 * h * k2[i]
        for i in range(n):
            for j in range(n):
                Mx[i * n + j] += h / 3.0 * z[i] * z[j]
        call_model(address, z, u, p, k3)
        for i in range(n):
            z[i] = x[i] + h * k3[i]
        for i in range(n):
            for j in range(n):
                Mx[i * n + j] += h / 6.0 * z[i] * z[j]
        call_model(address, z, u, p, k4)
        bad = False
        for i in range(n):
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            if not (abs(x[i]) <= limit):
                bad = True
        if bad:
            return 1
    T = h * iws[R_SUBSTEPS]
    for i in range(m):
        for j in range(m):
            Mu[i * m + j] += T * u[i] * u[j]
    return 0

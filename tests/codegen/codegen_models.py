"""Thesis models for the codegen tests (from ``sdrekit.systems``) and random SDC systems."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import sympy as sp

import sdrekit as sk
import sdrekit.systems

# thesis Appendix A (on the 4 mechanical states) and §4.3
CARTPOLE_Q = np.diag([1e3, 1.0, 5e3, 1e2])
CARTPOLE_R = 1.0
CARTPOLE_DT = 0.02
CARTPOLE_SATURATION = 12.0  # +-12 V
# thesis (5.11), §5.1.2
LOAD_CELL = {"M": 2.022, "c": 34.5714, "k": 9068.8, "g": 9.81}
LOAD_CELL_DT = 0.005
LOAD_CELL_QD = np.diag([1e-5, 1e-2, 1.0])


def cartpole_sdc():
    """The cart-pole (4.14)-(4.16) with Tables 4.1-4.2."""
    return sk.systems.cartpole().sdc


def load_cell_sdc():
    """The load cell with the weight as third state, thesis (5.11): no input, C = [k/g, 0, 0]."""
    return sk.systems.load_cell().augmented


def load_cell_measurements(weight=0.05, steps=400, seed=3, noise=2e-4):
    """Samples of the load-cell signal (k/g) y for a product of ``weight`` kg landing on the
    cell at rest (an impact speed of 0.3 m/s), Euler at a fine step, with seeded noise."""
    p = LOAD_CELL
    rng = np.random.default_rng(seed)
    sub = 50
    h = LOAD_CELL_DT / sub
    y, v = 0.0, -0.3 * weight / (weight + p["M"])
    out = []
    for _ in range(steps):
        for _ in range(sub):
            acc = (-p["k"] * y - p["c"] * v + p["g"] * weight) / (weight + p["M"])
            y, v = y + h * v, v + h * acc
        out.append(p["k"] / p["g"] * y + noise * rng.standard_normal())
    return np.array(out)


def random_sdc(n: int, m: int, seed: int):
    """A random SDC system with trigonometric, polynomial and ``sin(x)/x`` entries, controllable
    near the origin; ``f = A(x) x`` so the factorization holds by construction."""
    rng = np.random.default_rng(seed)
    xs = sp.symbols(f"x1:{n + 1}")
    while True:  # well controllable at the origin, so that the SDRE loop settles
        A0 = rng.normal(0.0, 0.5, (n, n))
        A0 -= (np.linalg.eigvals(A0).real.max() - 0.5) * np.eye(n)  # mildly unstable
        B0 = rng.normal(0.0, 1.0, (n, m)).round(3)
        ctrb = np.hstack([np.linalg.matrix_power(A0, k) @ B0 for k in range(n)])
        if np.linalg.cond(ctrb) < 30.0:
            break
    A = sp.Matrix(A0.round(3))
    for _ in range(2 * n):
        i, j, k = rng.integers(0, n, 3)
        c = round(float(rng.normal(0.0, 0.3)), 3)
        term = rng.integers(0, 4)
        A[i, j] += c * [sp.sin(xs[k]), xs[j] * sp.cos(xs[k]), sp.sin(xs[k]) / xs[k],
                        sp.cos(xs[k])][term]
    B = sp.Matrix(B0)
    B[0, 0] += 0.2 * sp.cos(xs[-1])
    u = sp.symbols(f"u1:{m + 1}")
    f = list(A * sp.Matrix(xs))
    system = sk.System(list(xs), list(u), f, B, name=f"random{n}x{m}s{seed}")
    return sk.SDC(system, A, B, name="random")


class MET(SimpleNamespace):
    """The duck-typed MET-SDRE the generator accepts (``.sdre``, ``.K0``, ``.zone``), with the
    Python reference of thesis fig 4.13: the LQR gain inside the zone, the SDRE outside."""

    def __init__(self, sdre, K0, zone):
        super().__init__(sdre=sdre, K0=np.asarray(K0, dtype=float), zone=zone, n=sdre.n,
                         m=sdre.m, saturation=sdre.saturation, last=None)

    def inside(self, x) -> bool:
        if hasattr(self.zone, "index"):
            return bool(abs(x[self.zone.index]) < self.zone.bound)
        A0 = self.sdre.sdc.A(np.zeros(self.n), self.sdre.params)
        return bool(np.linalg.norm(self.sdre.sdc.A(x, self.sdre.params) - A0, self.zone.ord)
                    <= self.zone.bound)

    def reset(self):
        self.sdre.reset()

    def __call__(self, x):
        x = np.asarray(x, dtype=float)
        if not self.inside(x):
            return self.sdre(x)
        u = -self.K0 @ x
        return u if self.saturation is None else np.clip(u, *self.saturation)


def state_bound(index: int, bound: float):
    """A zone ``|x[index]| < bound`` with the attributes of ``StateBound``."""
    return SimpleNamespace(index=index, bound=bound)


def deviation_bound(bound: float, ord="fro"):
    """A zone ``||A(x) - A(0)|| <= bound`` with the attributes of ``DeviationBound``."""
    return SimpleNamespace(bound=bound, ord=ord)


TOL = {"double": 1e-9, "float": 2e-4}
"""Agreement required between the generated C and the Python reference (issue 7). In float the
Newton step stops at a relative residual of ``ACCEPT = 5e-4`` once its correction is below
``STEP = 2e-4`` (``sdrekit._jit.algorithm``), which leaves the gain about 1e-4 from the double
solution: the start decides which iterate is accepted (the random n = 5 closed loop: 8.5e-5
from ``2 P - Pp``, 1.06e-4 from ``3 P - 3 Pp + Ppp``)."""


def rel_err(a, b) -> float:
    """``max |a - b| / max |b|``: the error relative to the sequence's scale."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))

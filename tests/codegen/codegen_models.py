"""Thesis models for the codegen tests, defined here while ``sdrekit.systems`` has no cart-pole
or load cell in this tree (they are preferred when present), and random SDC systems."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import sympy as sp

import sdrekit as sk
import sdrekit.systems

# thesis Table 4.1 (cart, pendulum) and Table 4.2 (motor HN-GH35GMA)
TABLE_4_1 = {"M": 2.683, "m": 0.062, "L": 0.303, "b": 0.15, "J_p": 0.0019874, "g": 9.8065,
             "R_r": 0.0605}
TABLE_4_2 = {"K_t": 0.3152, "K_e": 0.4090, "R_a": 7.49, "B_m": 0.007, "J": 0.0018}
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
    """The cart-pole (4.14) with the motor force (4.15), SDC form (4.16), Tables 4.1-4.2.

    A first-order motor on Table 4.2 gives ``beta = J K_p / (tau_p R_r) = K_t / (R_a R_r)`` and
    ``gamma = J / (tau_p R_r^2) = (R_a B_m + K_t K_e) / (R_a R_r^2)`` (SPEC §4).
    """
    if hasattr(sk.systems, "cartpole"):
        return sk.systems.cartpole().sdc
    P = {k: sp.Symbol(k, positive=True) for k in {**TABLE_4_1, **TABLE_4_2}}
    M, m, L, b, Jp, g, Rr = (P[k] for k in ("M", "m", "L", "b", "J_p", "g", "R_r"))
    Kt, Ke, Ra, Bm = (P[k] for k in ("K_t", "K_e", "R_a", "B_m"))
    beta = Kt / (Ra * Rr)
    gamma = (Ra * Bm + Kt * Ke) / (Ra * Rr**2)
    x, v, phi, w, E = sp.symbols("x v phi w E")
    s3, c3 = sp.sin(phi), sp.cos(phi)
    inertia, mass = Jp + m * L**2, M + m
    eta = inertia * mass - m**2 * L**2 * c3**2                      # eta_nl of (4.16)
    force = -(b + gamma) * v + m * L * w**2 * s3
    f = [v, (inertia * force - m**2 * L**2 * g * s3 * c3) / eta,
         w, (mass * m * g * L * s3 - m * L * c3 * force) / eta]
    gcol = [[0], [inertia * beta / eta], [0], [-m * L * c3 * beta / eta]]
    A = [[0, 1, 0, 0],
         [0, -(b + gamma) * inertia / eta, -s3 * c3 * m**2 * L**2 * g / (phi * eta),
          m * L * s3 * w * inertia / eta],
         [0, 0, 0, 1],
         [0, m * L * (b + gamma) * c3 / eta, m * g * L * s3 * mass / (phi * eta),
          -m**2 * L**2 * s3 * c3 * w / eta]]
    values = {**TABLE_4_1, **TABLE_4_2}
    system = sk.System([x, v, phi, w], [E], f, gcol, h=[x, phi], outputs=("x", "phi"),
                       parameters={P[k]: values[k] for k in P}, name="cartpole")
    return sk.SDC(system, A, C=[[1, 0, 0, 0], [0, 0, 1, 0]], name="(4.16)")


def load_cell_sdc():
    """The load cell with the weight as third state, thesis (5.11): no input, C = [k/g, 0, 0]."""
    yv, v, w = sp.symbols("y v w")
    M, c, k, g = (sp.Symbol(s, positive=True) for s in ("M", "c", "k", "g"))
    system = sk.System([yv, v, w], [], [v, (-k * yv - c * v + g * w) / (w + M), 0],
                       sp.zeros(3, 0), h=[k / g * yv], outputs=("signal",),
                       parameters={M: LOAD_CELL["M"], c: LOAD_CELL["c"], k: LOAD_CELL["k"],
                                   g: LOAD_CELL["g"]}, name="load_cell")
    A = [[0, 1, 0], [-k / (w + M), -c / (w + M), g / (w + M)], [0, 0, 0]]
    return sk.SDC(system, A, C=[[k / g, 0, 0]], name="(5.11)")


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


TOL = {"double": 1e-9, "float": 1e-4}
"""Agreement required between the generated C and the Python reference (issue 7)."""


def rel_err(a, b) -> float:
    """``max |a - b| / max |b|``: the error relative to the sequence's scale."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))

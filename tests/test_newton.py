"""Warm-started Newton (CARE) and Hewer (DARE) solvers equal SciPy's to 1e-9 relative."""

import numpy as np
import pytest
import scipy.linalg as sla

import sdrekit as sk
from sdrekit.bench.models import cartpole, pendulum_chain
from sdrekit.riccati import care_newton, dare_newton
from sdrekit.riccati.newton import COMPILED_MAX_N

RTOL = 1e-9


def rel(X, Y):
    return np.linalg.norm(X - Y) / np.linalg.norm(Y)


def random_problem(rng, n, m, discrete=False):
    """A random, moderately conditioned problem (scaled so that ||A|| ~ 1)."""
    A = rng.normal(size=(n, n)) / np.sqrt(n)
    if discrete:
        A *= rng.uniform(0.5, 1.3) / max(1e-3, np.max(np.abs(np.linalg.eigvals(A))))
    B = rng.normal(size=(n, m))
    Q = np.diag(rng.uniform(0.1, 3.0, n))
    R = np.diag(rng.uniform(0.1, 3.0, m))
    return A, B, Q, R


@pytest.mark.parametrize("discrete", [False, True], ids=["care", "dare"])
def test_random_problems_cold_and_warm(discrete):
    rng = np.random.default_rng(7)
    scipy_solve = sla.solve_discrete_are if discrete else sla.solve_continuous_are
    solve = dare_newton if discrete else care_newton
    for n in (1, 2, 3, 4, 5, 6, 8):
        for m in (1, 2, 3):
            if m > n:
                continue
            A, B, Q, R = random_problem(rng, n, m, discrete)
            ref = scipy_solve(A, B, Q, R)
            X, K, info = solve(A, B, Q, R)
            assert rel(X, ref) < RTOL, (n, m, info)
            closed = not discrete and (n, m) == (2, 1)  # CARE closed form, see care2.py
            assert info.path == ("sda" if discrete else "closed-form" if closed else "sign")
            Kref = np.linalg.solve(R + B.T @ ref @ B, B.T @ ref @ A) if discrete else \
                np.linalg.solve(R, B.T @ ref)
            assert rel(K, Kref) < RTOL
            # a nearby problem from the previous solution: the warm path
            A2 = A + 1e-3 * rng.normal(size=(n, n))
            X2, _, info2 = solve(A2, B, Q, R, X)
            assert rel(X2, scipy_solve(A2, B, Q, R)) < RTOL
            assert info2.path == ("hewer" if discrete else "closed-form" if closed else "newton")
            assert info2.iterations <= 6 and info2.residual < 1e-12  # quadratic from ~1e-2


def test_thesis_values_erdem(erdem_case):
    # thesis (4.8): A2, Q = 10 I, R = 1 at x = (2, 2)
    sdc = erdem_case["A2"]
    x = np.array([2.0, 2.0])
    X, _, _ = care_newton(sdc.A(x), sdc.B(x), 10 * np.eye(2), 1.0)
    np.testing.assert_allclose(X, [[2.6372, 1.0869], [1.0869, 1.9263]], atol=1e-4)
    # A3 with Q = 2 I, R = 0.5 has P = I everywhere (thesis §3.3.1)
    for x in ([1.5, -2.0], [0.0, 0.0], [3.0, 1.0]):
        A3 = erdem_case["A3"]
        X, _, _ = care_newton(A3.A(x), A3.B(x), 2 * np.eye(2), 0.5, X)
        np.testing.assert_allclose(X, np.eye(2), atol=1e-12)


@pytest.mark.parametrize("sdc", [cartpole(), cartpole(True), pendulum_chain()],
                         ids=["cartpole4", "cartpole5", "chain12"])
def test_models_along_a_state_path(sdc):
    n, m = sdc.n, sdc.m
    Q, R = np.eye(n), np.eye(m)
    X = None
    for s in np.linspace(0.0, 0.6, 7):
        x = np.full(n, 0.1)
        x[2 if n < 12 else 0] = s
        A, B = sdc.A(x), sdc.B(x)
        X, _, info = care_newton(A, B, Q, R, X)
        assert rel(X, sla.solve_continuous_are(A, B, Q, R)) < RTOL
        Ad, Bd = sk.discretize(A, B, 0.01)
        Xd, _, _ = dare_newton(Ad, Bd, Q, R)
        assert rel(Xd, sla.solve_discrete_are(Ad, Bd, Q, R)) < RTOL
    assert info.path == "newton"


def test_warm_gain_that_does_not_stabilize_falls_back_to_the_direct_solve():
    # a jump: the solution for a = -10 gives a tiny gain, which cannot stabilize a = +10
    X0, _, _ = care_newton([[-10.0]], [[1.0]], [[1.0]], [[1.0]])
    X, _, info = care_newton([[10.0]], [[1.0]], [[1.0]], [[1.0]], X0)
    assert info.path == "sign"
    assert X[0, 0] == pytest.approx(10 + np.sqrt(101), rel=1e-14)  # 2aX - X^2 + 1 = 0
    Xd0, _, _ = dare_newton([[0.1]], [[1.0]], [[1.0]], [[1.0]])
    Xd, _, infod = dare_newton([[3.0]], [[1.0]], [[1.0]], [[1.0]], Xd0)
    assert infod.path == "sda"
    assert rel(Xd, sla.solve_discrete_are([[3.0]], [[1.0]], [[1.0]], [[1.0]])) < RTOL


def test_semidefinite_Q_is_certified():
    # Q = diag(1, 0, 0): the Lyapunov certificate of (A - G X) needs the fallback test
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-2.0, -0.5, 0.3]])
    B = np.array([[0.0], [0.0], [1.0]])
    Q = np.diag([1.0, 0.0, 0.0])
    X, _, info = care_newton(A, B, Q, 1.0)
    assert info.path == "sign" and rel(X, sla.solve_continuous_are(A, B, Q, 1.0)) < RTOL
    X2, _, info2 = care_newton(A + 0.01, B, Q, 1.0, X)
    assert info2.path == "newton"
    assert rel(X2, sla.solve_continuous_are(A + 0.01, B, Q, 1.0)) < RTOL
    # and the two-state closed form
    A2, B2, Q2 = A[1:, 1:], B[1:], np.diag([1.0, 0.0])
    X3, _, info3 = care_newton(A2, B2, Q2, 1.0)
    assert info3.path == "closed-form"
    assert rel(X3, sla.solve_continuous_are(A2, B2, Q2, 1.0)) < RTOL


def test_large_n_uses_scipy_lyapunov_and_schur():
    rng = np.random.default_rng(2)
    n = COMPILED_MAX_N + 2
    A, B, Q, R = random_problem(rng, n, 3)
    A -= (np.max(np.linalg.eigvals(A).real) - 0.5) * np.eye(n)  # well conditioned at this size
    X, _, info = care_newton(A, B, Q, R)
    assert info.path == "schur"
    X2, _, info2 = care_newton(A + 1e-3, B, Q, R, X)
    assert info2.path == "newton"
    assert rel(X2, sla.solve_continuous_are(A + 1e-3, B, Q, R)) < RTOL


def test_no_stabilizing_solution_is_explained(erdem_case):
    # thesis §3.3.1: A1 is not stabilizable at x = (1, 1)
    A1 = erdem_case["A1"]
    x = [1.0, 1.0]
    with pytest.raises(sk.RiccatiError, match="not stabilizable"):
        care_newton(A1.A(x), A1.B(x), np.eye(2), 1.0)
    with pytest.raises(ValueError, match=r"X0 must be \(2, 2\)"):
        care_newton(np.eye(2), np.ones((2, 1)), np.eye(2), 1.0, np.eye(3))
    with pytest.raises(ValueError, match="R must be positive definite"):
        care_newton(np.eye(2), np.ones((2, 1)), np.eye(2), 0.0)


def test_reusable_solver_keeps_and_resets_its_warm_start(erdem_case):
    from sdrekit.riccati import NewtonSolver

    sdc = cartpole()
    solver = NewtonSolver(4, 1)
    assert solver.warm is None
    Q = np.diag([10.0, 1.0, 50.0, 1.0])
    paths = []
    for s in np.linspace(0.1, 0.2, 6):
        x = np.array([0.0, 0.0, s, 0.0])
        X, _, info = solver.solve(sdc.A(x), sdc.B(x), Q, 1.0)
        paths.append(info.path)
        assert rel(X, sla.solve_continuous_are(sdc.A(x), sdc.B(x), Q, [[1.0]])) < RTOL
    assert paths[0] == "sign" and set(paths[1:]) == {"newton"}
    np.testing.assert_allclose(solver.warm, X)
    solver.reset()
    assert solver.warm is None
    with pytest.raises(ValueError, match=r"B must be \(4, 1\)"):
        solver.solve(np.eye(4), np.ones((4, 2)), np.eye(4), np.eye(2))
    # the controller's Python-evaluated Newton path holds one, visibly
    ctrl = sk.SDRE(erdem_case["A3"], 2 * np.eye(2), 0.5, solver="newton")
    ctrl([1.0, 2.0])
    np.testing.assert_allclose(ctrl.warm, np.eye(2), atol=1e-12)
    ctrl.reset()
    assert ctrl.warm is None


@pytest.mark.parametrize("discrete", [False, True], ids=["care", "dare"])
def test_every_fast_result_equals_scipy(discrete):
    # 300 seeded random problems, n <= 8: whatever the compiled path accepts is SciPy's solution
    rng = np.random.default_rng(2024)
    scipy_solve = sla.solve_discrete_are if discrete else sla.solve_continuous_are
    solve = dare_newton if discrete else care_newton
    fast = 0
    for _ in range(300):
        n = int(rng.integers(1, 9))
        m = int(rng.integers(1, min(n, 3) + 1))
        A, B, Q, R = random_problem(rng, n, m, discrete)
        X, _, info = solve(A, B, Q, R)
        assert rel(X, scipy_solve(A, B, Q, R)) < RTOL, (n, m, info)
        fast += info.path != "schur"
    assert fast >= 280  # the Schur fallback is for the ill-conditioned few


def test_smooth_random_sequences_through_the_kept_factorization():
    """Random problems drifting by 1e-4 per step (a 1 kHz loop), n <= 6: the chord start with
    the last Newton step's kept LU accepts only what SciPy confirms, and finishes many steps
    (the factorization then stays as it was)."""
    from sdrekit.riccati import NewtonSolver

    rng = np.random.default_rng(31)
    finished = total = 0
    for n in (2, 3, 4, 5, 6):
        m = 1 + n // 3
        A0, B0, Q, R = random_problem(rng, n, m)
        dA, dB = rng.normal(size=(n, n)), rng.normal(size=(n, m))
        solver = NewtonSolver(n, m)
        N = n * (n + 1) // 2
        lu = solver._work.kept[:N * N + N + 1]   # factors, pivots, flag (then the back-off)
        for k in range(120):
            t = 1e-4 * k
            A, B = A0 + t * dA, B0 + t * dB
            before = lu.copy()
            X, _, info = solver.solve(A, B, Q, R)
            assert rel(X, sla.solve_continuous_are(A, B, Q, R)) < 1e-11, (n, k, info)
            total += 1
            finished += bool(before[-1] == 1.0 and np.array_equal(before, lu))
        if n == 5:   # a sequence the kept LU cannot follow: the back-off skips the chord
            assert solver._work.kept[-2] > 0
    assert finished > 0.3 * total

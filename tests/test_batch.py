"""Batched Riccati solves equal the loop of single solves."""

import numpy as np
import pytest
import scipy.linalg as sla

import sdrekit as sk
from sdrekit.bench.models import cartpole
from sdrekit.riccati import care, care_batch, dare, dare_batch


def test_random_stack_equals_loop():
    # independent problems: warm starts mostly fail their check, the direct solve takes over
    rng = np.random.default_rng(11)
    N, n, m = 40, 3, 2
    A = rng.normal(size=(N, n, n))
    B = rng.normal(size=(N, n, m))
    Q, R = np.eye(n), 0.5 * np.eye(m)
    X, K, paths = care_batch(A, B, Q, R, full_output=True)
    for k in range(N):
        Xk, Kk = care(A[k], B[k], Q, R)
        np.testing.assert_allclose(X[k], Xk, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(K[k], Kk, rtol=1e-9, atol=1e-12)
    assert set(paths) <= {"newton", "sign", "schur"}
    X1, _ = care_batch(A, B, Q, R, warm_start=False, threads=1)
    np.testing.assert_allclose(X1, X, rtol=1e-11, atol=1e-13)


def test_grid_of_states_warm_starts_along_the_stack():
    sdc = cartpole()
    phis = np.linspace(-0.5, 0.5, 41)
    states = np.zeros((phis.size, 4))
    states[:, 2] = phis
    A, B = sdc.A_batch(states), sdc.B_batch(states)
    Q, R = np.diag([10.0, 1.0, 50.0, 1.0]), 1.0
    X, _, paths = care_batch(A, B, Q, R, full_output=True, threads=2)
    assert list(paths).count("newton") >= phis.size - 2  # one cold start per chunk
    for k in range(0, phis.size, 8):
        np.testing.assert_allclose(X[k], sla.solve_continuous_are(A[k], B[k], Q, [[R]]),
                                   rtol=1e-9)
    ctrl = sk.SDRE(sdc.compiled(), Q, R)
    Kb, _, Eb = ctrl.gain_batch(states)
    for k in (0, 17, 40):
        K1, _, E1 = sk.SDRE(sdc, Q, R, solver="schur").gain(states[k])
        np.testing.assert_allclose(Kb[k], K1, rtol=1e-9)
        np.testing.assert_allclose(np.sort_complex(Eb[k]), np.sort_complex(E1), rtol=1e-8)


def test_dare_stack_with_per_problem_weights():
    rng = np.random.default_rng(5)
    N, n, m = 12, 4, 1
    A = rng.normal(size=(N, n, n)) * 0.4
    B = rng.normal(size=(N, n, m))
    Q = np.stack([np.diag(rng.uniform(0.5, 2.0, n)) for _ in range(N)])
    R = rng.uniform(0.5, 2.0, (N, 1, 1))
    X, K = dare_batch(A, B, Q, R)
    for k in range(N):
        Xk, Kk = dare(A[k], B[k], Q[k], R[k])
        np.testing.assert_allclose(X[k], Xk, rtol=1e-9)
        np.testing.assert_allclose(K[k], Kk, rtol=1e-9)


def test_sampled_sdre_gain_batch(erdem_case):
    ctrl = sk.SDRE(erdem_case["A2"].compiled(), 10 * np.eye(2), 1.0, dt=0.05)
    states = np.random.default_rng(0).uniform(-3, 3, (30, 2))
    _, S, _ = ctrl.gain_batch(states)
    ref = sk.SDRE(erdem_case["A2"], 10 * np.eye(2), 1.0, dt=0.05, solver="schur")
    for k in range(0, 30, 7):
        _, S1, _ = ref.gain(states[k])
        np.testing.assert_allclose(S[k], S1, rtol=1e-9)


def test_failures_raise_with_the_index_or_give_nan(erdem_case):
    A1 = erdem_case["A1"]  # uncontrollable; stabilizable only while -1 + x2^2 < 0
    states = np.array([[1.0, 0.5], [1.0, 2.0], [1.0, 0.2]])
    A, B = A1.A_batch(states), A1.B_batch(states)
    with pytest.raises(sk.RiccatiError, match=r"problem 1 of the stack: .*not stabilizable") as e:
        care_batch(A, B, np.eye(2), 1.0)
    assert e.value.index == 1
    X, _, paths = care_batch(A, B, np.eye(2), 1.0, on_failure="nan", full_output=True)
    assert np.isnan(X[1]).all() and np.isfinite(X[[0, 2]]).all() and paths[1] == "failed"
    ctrl = sk.SDRE(A1.compiled(), np.eye(2), 1.0)
    with pytest.raises(sk.RiccatiError, match=r"SDRE at x = \[1. 2.\]"):
        ctrl.gain_batch(states)
    Kb, _, Eb = ctrl.gain_batch(states, on_failure="nan")
    assert np.isnan(Kb[1]).all() and np.isnan(Eb[1]).all() and np.isfinite(Kb[0]).all()


def test_shapes_are_checked():
    with pytest.raises(ValueError, match=r"A must be a stack \(N, n, n\)"):
        care_batch(np.eye(2), np.ones((2, 1)), np.eye(2), 1.0)
    with pytest.raises(ValueError, match=r"Q must be \(2, 2\) or \(3, 2, 2\)"):
        care_batch(np.zeros((3, 2, 2)), np.ones((2, 1)), np.eye(3), 1.0)
    with pytest.raises(ValueError, match=r"R\[0\] must be positive definite"):
        care_batch(np.zeros((3, 2, 2)), np.ones((2, 1)), np.eye(2), -1.0)
    with pytest.raises(ValueError, match="on_failure must be 'raise' or 'nan'"):
        care_batch(np.zeros((3, 2, 2)), np.ones((2, 1)), np.eye(2), 1.0, on_failure="skip")


def test_gain_batch_on_a_numeric_model(erdem_case):
    A2 = erdem_case["A2"]
    numeric = sk.NumericSDC(A2.A, A2.B, 2, 1)
    states = np.array([[2.0, 2.0], [1.0, -1.0]])
    _, S, _ = sk.SDRE(numeric, 10 * np.eye(2), 1.0).gain_batch(states)
    np.testing.assert_allclose(S[0], [[2.6372, 1.0869], [1.0869, 1.9263]], atol=1e-4)  # (4.8)

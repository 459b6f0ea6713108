"""Kalman filters: step functions, classes, closed-form cases, Rv = 0, the SDC filter."""

import numpy as np
import pytest
import scipy.linalg as sla
import sympy as sp

import sdrekit as sk
from sdrekit.estimation import KalmanFilter, SDCKalmanFilter, dlqe, predict, update

DT = 0.1
F_CV = np.array([[1.0, DT], [0.0, 1.0]])          # constant-velocity model
G_CV = np.array([[0.5 * DT**2], [DT]])
C_CV = np.array([[1.0, 0.0]])


def _cv_measurements(n=300, seed=0):
    rng = np.random.default_rng(seed)
    x, ys = np.array([0.0, 1.0]), []
    for _ in range(n):
        x = F_CV @ x + G_CV[:, 0] * 0.3 * rng.standard_normal()
        ys.append(x[0] + 0.5 * rng.standard_normal())
    return np.array(ys)


def test_class_equals_step_functions():
    ys = _cv_measurements(50)
    us = np.linspace(-1, 1, 50)
    Qd, Rv = 0.09 * G_CV @ G_CV.T, np.array([[0.25]])
    kf = KalmanFilter(F_CV, C_CV, Qd, Rv, [0.0, 0.0], np.eye(2), G=G_CV)
    x, P = np.zeros(2), np.eye(2)
    for y, u in zip(ys, us, strict=True):
        x, P = predict(x, P, F_CV, Qd, G_CV @ [u])
        x, P, L = update(x, P, np.array([y]), C_CV, Rv)
        np.testing.assert_allclose(kf.step(y, u), x, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(kf.P, P, rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(kf.L, L, rtol=1e-13)
    kf.reset()
    np.testing.assert_allclose(kf.run(ys, us)[-1], x, rtol=1e-13)


def test_constant_velocity_filter_converges_to_dlqe_gain():
    qn, rn = 0.09, 0.25
    kf = KalmanFilter(F_CV, C_CV, qn * G_CV @ G_CV.T, rn, [0.0, 0.0], 10.0 * np.eye(2))
    kf.run(_cv_measurements(400))
    L, P, E = dlqe(F_CV, G_CV, C_CV, qn, rn)
    # dlqe's L is the predictor gain A P C'(CPC'+R)^-1 (control.dlqe's convention); the
    # filter's measurement-update gain converges to P C'(CPC'+R)^-1 = A^-1 L
    Lf = np.linalg.solve(F_CV, L)
    np.testing.assert_allclose(kf.L, Lf, rtol=1e-9)
    # P of dlqe is the a-priori covariance: it solves the filter DARE
    Pref = sla.solve_discrete_are(F_CV.T, C_CV.T, qn * G_CV @ G_CV.T, np.array([[rn]]))
    np.testing.assert_allclose(P, Pref, rtol=1e-9)
    np.testing.assert_allclose(kf.P, P - Lf @ C_CV @ P, rtol=1e-8)
    assert np.all(np.abs(E) < 1)


@pytest.mark.parametrize("seed", range(4))
def test_dlqe_is_python_controls(seed):
    # reference: python-control 0.10's control.dlqe (predictor gain A P C'(C P C' + R)^-1,
    # a-priori P, eigenvalues of A - L C), on random stable and unstable systems
    control = pytest.importorskip("control")
    rng = np.random.default_rng(seed)
    n, m, p = 2 + seed, 1 + seed % 2, 1 + seed // 2
    A = rng.normal(size=(n, n))
    G = rng.normal(size=(n, m))
    C = rng.normal(size=(p, n))
    QN = np.diag(rng.uniform(0.5, 2.0, m))
    RN = np.diag(rng.uniform(0.5, 2.0, p))
    L, P, E = dlqe(A, G, C, QN, RN)
    Lc, Pc, Ec = control.dlqe(A, G, C, QN, RN)
    np.testing.assert_allclose(L, Lc, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(P, Pc, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(np.sort_complex(E), np.sort_complex(Ec), rtol=1e-8, atol=1e-10)


def test_scalar_constant_is_the_weighted_mean():
    # x' = x, Q = 0: the KF is the recursive weighted mean, P_k = p0 r / (r + k p0)
    p0, r, x0 = 4.0, 0.5, 1.0
    ys = np.random.default_rng(3).normal(2.0, np.sqrt(r), 25)
    kf = KalmanFilter([[1.0]], [[1.0]], [[0.0]], [[r]], [x0], [[p0]])
    est = kf.run(ys)[:, 0]
    k = np.arange(1, ys.size + 1)
    expected = (x0 / p0 + np.cumsum(ys) / r) / (1 / p0 + k / r)
    np.testing.assert_allclose(est, expected, rtol=1e-12)
    assert kf.P[0, 0] == pytest.approx(p0 * r / (r + ys.size * p0), rel=1e-12)


def test_joseph_form_equals_standard_form_with_optimal_gain():
    rng = np.random.default_rng(1)
    A = rng.standard_normal((3, 3))
    P = A @ A.T + np.eye(3)
    H, R = rng.standard_normal((2, 3)), np.diag([0.3, 0.7])
    _, Pj, L = update(np.zeros(3), P, np.zeros(2), H, R)
    np.testing.assert_allclose(Pj, P - L @ H @ P, rtol=1e-10, atol=1e-12)


def test_zero_measurement_noise_is_allowed_when_hph_positive():
    P = np.diag([2.0, 1.0])
    x, P1, _ = update(np.array([0.0, 0.0]), P, np.array([3.0]), C_CV, np.zeros((1, 1)))
    assert x[0] == pytest.approx(3.0)             # Rv = 0: the measured component is exact
    assert P1[0, 0] == pytest.approx(0.0, abs=1e-14)


def test_singular_innovation_covariance_raises():
    with pytest.raises(np.linalg.LinAlgError, match="innovation covariance"):
        update(np.zeros(2), np.diag([0.0, 1.0]), np.array([1.0]), C_CV, np.zeros((1, 1)))


def test_kalman_filter_checks_shapes():
    with pytest.raises(ValueError, match=r"C must be \(any, 2\)"):
        KalmanFilter(F_CV, [[1.0, 0.0, 0.0]], np.eye(2), 1.0, [0, 0], np.eye(2))
    with pytest.raises(ValueError, match="Qd must be positive semidefinite"):
        KalmanFilter(F_CV, C_CV, -np.eye(2), 1.0, [0, 0], np.eye(2))


def _linear_sdc():
    import sympy as sp

    x1, x2, u = sp.symbols("x1 x2 u")
    system = sk.System([x1, x2], [u], [x2, -4 * x1 - 0.4 * x2], [[0], [1]], h=[x1])
    return sk.SDC(system, [[0, 1], [-4, -0.4]], C=[[1, 0]])


def test_sdc_filter_with_constant_model_equals_linear_filter():
    sdc = _linear_sdc()
    F, G = sk.discretize(sdc.A([0, 0]), sdc.B([0, 0]), 0.05, "zoh")
    Q, R = 1e-3 * np.eye(2), 0.01
    ys = np.sin(np.arange(60) * 0.2)
    us = np.cos(np.arange(60) * 0.1)
    a = SDCKalmanFilter(sdc, 0.05, Q, R, [0.1, 0.0], np.eye(2), discretization="zoh").run(ys, us)
    b = KalmanFilter(F, [[1.0, 0.0]], Q, R, [0.1, 0.0], np.eye(2), G=G).run(ys, us)
    np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-12)


def test_sdc_filter_rejects_nonpositive_dt():
    with pytest.raises(ValueError, match="dt must be positive"):
        SDCKalmanFilter(_linear_sdc(), 0.0, np.eye(2), 1.0, [0, 0], np.eye(2))


def test_sdc_filter_takes_a_sympy_process_noise_in_the_states():
    sdc = _linear_sdc()
    x1, _ = sdc.system.states
    ys = np.sin(np.arange(40) * 0.2)
    us = np.cos(np.arange(40) * 0.1)
    expr = SDCKalmanFilter(sdc, 0.05, sp.diag(1e-3 * (1 + x1**2), 1e-3), 0.01, [0.1, 0.0],
                           np.eye(2)).run(ys, us)
    func = SDCKalmanFilter(sdc, 0.05, lambda x: np.diag([1e-3 * (1 + x[0]**2), 1e-3]), 0.01,
                           [0.1, 0.0], np.eye(2)).run(ys, us)
    np.testing.assert_allclose(expr, func, rtol=1e-12, atol=1e-15)

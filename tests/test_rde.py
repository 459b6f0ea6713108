"""The Riccati differential equation and the finite-horizon SDRE."""

import numpy as np
import pytest
import sympy as sp

import sdrekit as sk
from sdrekit.riccati.rde import rde_lyapunov


def _scalar_closed_form(a, b, q, r, f, tau):
    """s(tau) of s' = q + 2 a s - (b^2/r) s^2, s(0) = f (separation of variables; Anderson and
    Moore 1990, §2.3): the roots s+- = (a +- sqrt(a^2 + beta q))/beta."""
    beta = b * b / r
    lam = np.sqrt(a * a + beta * q)
    sp_, sm = (a + lam) / beta, (a - lam) / beta
    e = np.exp(-2 * lam * tau)
    return (sp_ * (f - sm) - sm * (f - sp_) * e) / ((f - sm) - (f - sp_) * e)


@pytest.mark.parametrize("a, b, q, r, f", [(0.7, 1.3, 2.0, 0.5, 3.0), (-1.0, 1.0, 1.0, 1.0, 0.0),
                                           (2.0, 0.5, 0.0, 1.0, 10.0)])
def test_scalar_closed_form(a, b, q, r, f):
    t, S = sk.riccati.rde([[a]], [[b]], [[q]], [[r]], [[f]], 2.0)
    assert np.allclose(S[:, 0, 0], _scalar_closed_form(a, b, q, r, f, 2.0 - t), rtol=1e-9,
                       atol=1e-10)
    assert S[-1, 0, 0] == pytest.approx(f)


def test_converges_to_care_and_matches_the_lyapunov_form():
    rng = np.random.default_rng(7)
    A, B = rng.normal(size=(3, 3)), rng.normal(size=(3, 2))
    Q, R, F = np.eye(3), np.diag([1.0, 2.0]), 5 * np.eye(3)
    P, _ = sk.riccati.care(A, B, Q, R)
    t, S = sk.riccati.rde(A, B, Q, R, F, 30.0, t_eval=[0.0, 15.0, 29.0, 30.0])
    assert np.abs(S[0] - P).max() < 1e-8
    assert np.allclose(S, np.transpose(S, (0, 2, 1)))
    for k in range(4):
        closed = rde_lyapunov(A, B, Q, R, F, 30.0 - t[k], P)
        assert closed is not None
        assert np.abs(closed - S[k]).max() < 1e-8 * (1 + np.abs(S[k]).max())


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("tau", [0.05, 1.0, 4.0, 40.0])
def test_lyapunov_form_is_the_integration_at_short_and_long_horizons(seed, tau):
    # random systems, F = 0 and F > 0; the closed form must exist and equal the integrated RDE
    rng = np.random.default_rng(seed)
    n, m = rng.integers(1, 5), rng.integers(1, 3)
    A, B = rng.normal(size=(n, n)), rng.normal(size=(n, m))
    M = rng.normal(size=(n, n))
    Q, R, F = np.eye(n) * rng.uniform(0.1, 10), np.eye(m), (seed % 2) * M @ M.T
    _, S = sk.riccati.rde(A, B, Q, R, F, tau, t_eval=[0.0])
    closed = rde_lyapunov(A, B, Q, R, F, tau)
    assert closed is not None
    assert np.abs(closed - S[0]).max() < 1e-7 * (1 + np.abs(S[0]).max())


def test_long_horizon_is_not_the_infinite_horizon_answer():
    # review repro: double integrator, Q = diag(0.1, 30), F = 0, T = 12: the slow mode is not
    # converged at t = 0; the old closed form returned the CARE gain [0.316, 5.53]
    x1, x2, u = sp.symbols("x1 x2 u")
    sdc = sk.SDC(sk.System([x1, x2], [u], [x2, 0], [0, 1], name="double integrator"),
                 [[0, 1], [0, 0]])
    Q, R, F = np.diag([0.1, 30.0]), np.eye(1), np.zeros((2, 2))
    ctrl = sk.FiniteHorizonSDRE(sdc, Q, R, F, 12.0)
    ctrl.at_time(0.0)
    K, S_ctrl, _ = ctrl.gain([0.0, 0.0])
    _, S = sk.riccati.rde(sdc.A([0, 0]), sdc.B([0, 0]), Q, R, F, 12.0, t_eval=[0.0])
    assert np.abs(S_ctrl - S[0]).max() < 1e-8 * np.abs(S[0]).max()
    assert K[0, 0] == pytest.approx(0.18753, abs=1e-4)          # rde, not sqrt(0.1) = 0.316


def test_time_varying_matrices():
    # A(t) = a(t) scalar with q = 0, b = 0: s' = 2 a(t) s backward, s = f exp(2 int a)
    t, S = sk.riccati.rde(lambda t: [[np.cos(t)]], [[0.0]], [[0.0]], [[1.0]], [[2.0]], 1.5)
    expected = 2.0 * np.exp(2 * (np.sin(1.5) - np.sin(t)))
    assert np.allclose(S[:, 0, 0], expected, rtol=1e-8)


def test_errors_name_the_argument():
    A, B, Q, R = np.eye(2), np.ones((2, 1)), np.eye(2), np.eye(1)
    with pytest.raises(ValueError, match="F must be positive semidefinite"):
        sk.riccati.rde(A, B, Q, R, np.diag([1.0, -1.0]), 1.0)
    with pytest.raises(ValueError, match="F must be symmetric"):
        sk.riccati.rde(A, B, Q, R, [[1.0, 1.0], [0.0, 1.0]], 1.0)
    with pytest.raises(ValueError, match=r"F must be \(2, 2\)"):
        sk.riccati.rde(A, B, Q, R, np.eye(3), 1.0)
    with pytest.raises(ValueError, match="t_eval must lie in"):
        sk.riccati.rde(A, B, Q, R, np.eye(2), 1.0, t_eval=[2.0])
    with pytest.raises(ValueError, match="t_final must be positive"):
        sk.riccati.rde(A, B, Q, R, np.eye(2), 0.0)


@pytest.fixture(scope="module")
def inverted_pendulum():
    th, w, tau = sp.symbols("theta omega tau")
    plant = sk.System([th, w], [tau], [w, 9.81 * sp.sin(th) - 0.5 * w], [0, 1],
                      name="inverted pendulum")
    return sk.SDC(plant, [[0, 1], [9.81 * sp.sin(th) / th, -0.5]])


def test_finite_horizon_sdre_is_the_lqr_rde_on_a_linear_model():
    x1, x2, u = sp.symbols("x1 x2 u")
    lin = sk.System([x1, x2], [u], [x2, 2 * x1 - x2], [0, 1], name="linear")
    sdc = sk.SDC(lin, [[0, 1], [2, -1]])
    F, Q, R = np.diag([50.0, 5.0]), np.eye(2), np.eye(1)
    ctrl = sk.FiniteHorizonSDRE(sdc, Q, R, F, 2.0)
    t, S = sk.riccati.rde(sdc.A([0, 0]), sdc.B([0, 0]), Q, R, F, 2.0, t_eval=[0, 1.0, 1.9])
    for tk, Sk in zip(t, S, strict=True):
        ctrl.at_time(tk)
        _, S_ctrl, _ = ctrl.gain([0.3, -0.1])
        assert np.abs(S_ctrl - Sk).max() < 1e-8 * np.abs(Sk).max()
    with pytest.raises(ValueError, match="F must be positive semidefinite"):
        sk.FiniteHorizonSDRE(sdc, Q, R, -F, 2.0)


def test_maneuver_reaches_the_origin_at_the_final_time(inverted_pendulum):
    # from 60 deg to upright in T = 2 s, heavy terminal weight: the finite-horizon law ends
    # much closer than the infinite-horizon SDRE with the same Q, R
    Q, R, F = np.eye(2), 0.1 * np.eye(1), np.diag([1e3, 1e2])
    x0 = [np.radians(60.0), 0.0]
    fh = sk.simulate(inverted_pendulum, sk.FiniteHorizonSDRE(inverted_pendulum, Q, R, F, 2.0),
                     x0, 2.0, dt=0.01)
    inf = sk.simulate(inverted_pendulum, sk.SDRE(inverted_pendulum, Q, R), x0, 2.0, dt=0.01)
    end_fh, end_inf = np.abs(fh.x[-1]).max(), np.abs(inf.x[-1]).max()
    assert end_fh < 2e-3
    assert end_fh < 0.1 * end_inf
    assert {i.path for i in fh.info} <= {"lyapunov", "rde", "terminal"}


def test_sympy_weights_in_the_states_equal_the_callable(inverted_pendulum):
    # a weight written as expressions in the System's states (as sk.SDRE accepts them)
    th, _ = inverted_pendulum.system.states
    expr = sk.FiniteHorizonSDRE(inverted_pendulum, sp.diag(1 + th**2, 1), 0.1, np.eye(2), 2.0)
    func = sk.FiniteHorizonSDRE(inverted_pendulum, lambda x: np.diag([1 + x[0]**2, 1.0]), 0.1,
                                np.eye(2), 2.0)
    for c in (expr, func):
        c.at_time(0.5)
    K_expr, S_expr, _ = expr.gain([0.7, -0.2])
    K_func, S_func, _ = func.gain([0.7, -0.2])
    np.testing.assert_allclose(S_expr, S_func, rtol=1e-12)
    np.testing.assert_allclose(K_expr, K_func, rtol=1e-12)
    with pytest.raises(ValueError, match="may depend only on the states"):
        sk.FiniteHorizonSDRE(inverted_pendulum, sp.diag(sp.Symbol("z"), 1), 0.1, np.eye(2), 2.0)

"""Fixed-step RK4 sampled-data simulation equals the adaptive one within tolerance."""

import numpy as np
import pytest
import sympy as sp

import sdrekit as sk
from sdrekit.bench.models import cartpole

x1, x2, u = sp.symbols("x1 x2 u")


def test_rk4_matches_solve_ivp_on_the_cartpole():
    sdc = cartpole()
    fast = sdc.compiled()
    Q, R = np.diag([1e3, 1.0, 5e3, 1e2]), 1.0
    x0 = [0.0, 0.0, np.deg2rad(8), 0.0]
    ref = sk.simulate(sdc, sk.SDRE(sdc, Q, R, dt=0.01), x0, 1.5, dt=0.01)
    for substeps in (1, 4):
        run = sk.simulate(fast, sk.SDRE(fast, Q, R, dt=0.01), x0, 1.5, dt=0.01,
                          integrator="rk4", substeps=substeps)
        np.testing.assert_allclose(run.t, ref.t)
        np.testing.assert_allclose(run.x, ref.x, atol=2e-6)
        np.testing.assert_allclose(run.u, ref.u, atol=2e-4)
        assert run.cost(Q, R) == pytest.approx(ref.cost(Q, R), rel=1e-5)


def test_plain_sdc_and_system_models_use_rk4_too(erdem_case):
    A3 = erdem_case["A3"]
    ctrl = sk.SDRE(A3, 2 * np.eye(2), 0.5)
    ref = sk.simulate(A3, ctrl, [2.0, 2.0], 3.0, dt=0.01)
    compiled = sk.simulate(A3, ctrl, [2.0, 2.0], 3.0, dt=0.01, integrator="rk4")  # compiles
    python = sk.simulate(A3.system, ctrl, [2.0, 2.0], 3.0, dt=0.01, integrator="rk4")
    np.testing.assert_allclose(compiled.x, ref.x, atol=2e-6)  # RK4 at h = 0.01 vs rtol 1e-8
    np.testing.assert_allclose(python.x, compiled.x, rtol=1e-12, atol=1e-13)
    assert python.cost(2 * np.eye(2), 0.5) == pytest.approx(compiled.cost(2 * np.eye(2), 0.5),
                                                            rel=1e-12)


def test_lqr_divergence_and_errors():
    system = sk.System([x1, x2], [u], [x2, x1 - 0.5 * x2], [[0], [1]])
    sdc = sk.SDC(system, [[0, 1], [1, -0.5]])
    lqr = sk.LQR.from_system(system, np.eye(2), 1.0, dt=0.01)
    ok = sk.simulate(sdc.compiled(), lqr, [1.0, 0.0], 15.0, dt=0.01, integrator="rk4")
    assert ok.status == "ok" and np.max(np.abs(ok.x[-1])) < 1e-3
    assert ok.cost(np.eye(2), 1.0) == pytest.approx(
        sk.simulate(system, lqr, [1.0, 0.0], 15.0, dt=0.01).cost(np.eye(2), 1.0), rel=1e-6)
    zero = sk.FeedbackLaw(lambda x: 0.0, 2, 1)
    bad = sk.simulate(sdc.compiled(), zero, [1.0, 0.0], 100.0, dt=0.01, integrator="rk4",
                      divergence_bound=1e3)
    assert bad.status == "diverged" and "exceeded" in bad.message
    with pytest.raises(ValueError, match="is for sampled-data loops: pass dt"):
        sk.simulate(sdc, zero, [1.0, 0.0], 1.0, integrator="rk4")
    with pytest.raises(ValueError, match="integrator must be one of"):
        sk.simulate(sdc, zero, [1.0, 0.0], 1.0, dt=0.1, integrator="euler")
    with pytest.raises(ValueError, match="substeps must be a positive integer"):
        sk.simulate(sdc, zero, [1.0, 0.0], 1.0, dt=0.1, integrator="rk4", substeps=0)

"""The compiled SDC Kalman filter step equals the Python one."""

import numpy as np
import pytest

import sdrekit as sk
from sdrekit.bench.models import cartpole


@pytest.mark.parametrize("disc", ["euler", "zoh"])
@pytest.mark.parametrize("with_input", [True, False])
def test_fused_equals_python_over_a_run(disc, with_input):
    sdc = cartpole()
    # Appendix A: Qf = 1e-6 I, Rf = diag(2.4655e-6, 6.4831e-9) (4-state part)
    args = (0.02, 1e-6 * np.eye(4), np.diag([2.4655e-6, 6.4831e-9]), np.zeros(4),
            1e-2 * np.eye(4))
    slow = sk.estimation.SDCKalmanFilter(sdc, *args, discretization=disc)
    fast = sk.estimation.SDCKalmanFilter(sdc.compiled(), *args, discretization=disc)
    assert fast.fused and not slow.fused
    rng = np.random.default_rng(4)
    for k in range(60):
        y = np.array([0.01 * np.sin(0.1 * k), 0.1 * np.cos(0.2 * k)]) + 1e-3 * rng.normal(size=2)
        u = np.array([np.sin(0.05 * k)]) if with_input else None
        np.testing.assert_allclose(fast.step(y, u), slow.step(y, u), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(fast.P, slow.P, rtol=1e-9, atol=1e-16)
    np.testing.assert_allclose(fast.L, slow.L, rtol=1e-9, atol=1e-14)
    fast.reset()
    np.testing.assert_array_equal(fast.x, np.zeros(4))


def test_declined_step_raises_as_the_python_path():
    sdc = cartpole().compiled()
    kf = sk.estimation.SDCKalmanFilter(sdc, 0.02, np.zeros((4, 4)), np.zeros((2, 2)),
                                       np.zeros(4), np.zeros((4, 4)))
    with pytest.raises(np.linalg.LinAlgError, match="innovation covariance"):
        kf.step([0.0, 0.0])
    with pytest.raises(ValueError, match=r"y must have shape \(2,\)"):
        kf.step([0.0, 0.0, 0.0])

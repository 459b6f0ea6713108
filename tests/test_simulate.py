import numpy as np
import pytest
import sympy as sp

import sdrekit as sk

x1, x2, u = sp.symbols("x1 x2 u")
Q_OPT, R_OPT = 2 * np.eye(2), 0.5


def test_A3_cost_equals_the_optimum(erdem_case):
    # thesis §4.2: from (5, 5) the optimal cost is V(x0) = 50
    traj = sk.simulate(erdem_case["A3"], sk.SDRE(erdem_case["A3"], Q_OPT, R_OPT), [5.0, 5.0], 10.0)
    assert traj.status == "ok"
    assert traj.cost(Q_OPT, R_OPT) == pytest.approx(50.0, rel=1e-3)
    law = sk.FeedbackLaw(erdem_case.optimal_control, 2, 1)
    assert sk.simulate(erdem_case.system, law, [5.0, 5.0], 10.0).cost(Q_OPT, R_OPT) == \
        pytest.approx(50.0, rel=1e-4)


def test_A2_cost_is_suboptimal(erdem_case):
    traj = sk.simulate(erdem_case["A2"], sk.SDRE(erdem_case["A2"], Q_OPT, R_OPT), [5.0, 5.0], 10.0)
    assert traj.cost(Q_OPT, R_OPT) / 50.0 > 1.02


def test_lqr_cost_equals_x0_S_x0():
    # closed form: the infinite-horizon LQR cost is x0' S x0
    system = sk.System([x1, x2], [u], [x2, x1 - 0.5 * x2], [[0], [1]])
    ctrl = sk.LQR.from_system(system, np.diag([2.0, 1.0]), 0.3)
    x0 = np.array([1.0, -0.5])
    traj = sk.simulate(system, ctrl, x0, 30.0)
    assert traj.cost(np.diag([2.0, 1.0]), 0.3) == pytest.approx(x0 @ ctrl.S @ x0, rel=1e-6)
    # the Simpson fallback on the samples agrees
    bare = sk.Trajectory(traj.t, traj.x, traj.u)
    assert bare.cost(np.diag([2.0, 1.0]), 0.3) == pytest.approx(x0 @ ctrl.S @ x0, rel=1e-3)


def test_sampled_data_dlqr_matches_continuous_for_small_dt():
    system = sk.System([x1, x2], [u], [x2, x1 - 0.5 * x2], [[0], [1]])
    Q, R = np.diag([2.0, 1.0]), 0.3
    x0 = [1.0, -0.5]
    cont = sk.simulate(system, sk.LQR.from_system(system, Q, R), x0, 10.0)
    dt = 0.001
    samp = sk.simulate(system, sk.LQR.from_system(system, Q, R, dt=dt), x0, 10.0, dt=dt)
    assert samp.sampled and samp.t[1] == pytest.approx(dt)
    assert samp.cost(Q, R) == pytest.approx(cont.cost(Q, R), rel=2e-3)
    np.testing.assert_allclose(samp.x[-1], 0.0, atol=1e-3)


def test_diagnostics_settling_and_export(erdem_case, tmp_path):
    traj = sk.simulate(erdem_case["A2"], sk.SDRE(erdem_case["A2"], Q_OPT, R_OPT), [2.0, 2.0],
                       8.0, n_points=201)
    assert traj.gains.shape == (201, 1, 2)
    assert set(traj.step_status) == {"ok"}
    ts = traj.settling_time(0.02)
    err = np.max(np.abs(traj.x), axis=1)
    assert np.all(err[traj.t >= ts] <= 0.02 * 2.0)
    assert err[traj.t < ts][-1] > 0.04
    assert traj.settling_time(tolerance=1e-12) == float("inf")
    frame = traj.to_frame()
    assert list(frame.columns) == ["t", "x1", "x2", "u", "status", "saturated"]
    path = traj.to_csv(tmp_path / "traj.csv")
    assert path.read_text().splitlines()[0] == "t,x1,x2,u,status,saturated"


def test_divergence_stops_the_run():
    system = sk.System([x1], [u], [x1], [[1]])
    zero = sk.FeedbackLaw(lambda x: 0.0, 1, 1)
    traj = sk.simulate(system, zero, [1.0], 100.0, divergence_bound=1e3)
    assert traj.status == "diverged" and "exceeded" in traj.message
    assert traj.t[-1] < 100.0
    samp = sk.simulate(system, zero, [1.0], 100.0, dt=0.1, divergence_bound=1e3)
    assert samp.status == "diverged" and samp.t[-1] < 100.0


def test_riccati_failure_in_the_loop_names_the_time(erdem_case):
    ctrl = sk.SDRE(erdem_case["A1"], np.eye(2), 1.0)
    with pytest.raises(sk.RiccatiError, match=r"at t = 0 s: SDRE at x"):
        sk.simulate(erdem_case["A1"], ctrl, [1.0, 1.0], 1.0)


def test_observer_sensor_actuator_hooks(erdem_case):
    rng = np.random.default_rng(0)
    kf = sk.estimation.KalmanFilter(np.eye(2), np.eye(2), 1e-4 * np.eye(2), 1e-4 * np.eye(2),
                                    [2.0, 2.0], np.eye(2))
    ctrl = sk.SDRE(erdem_case["A3"], Q_OPT, R_OPT, dt=0.01)
    traj = sk.simulate(erdem_case["A3"], ctrl, [2.0, 2.0], 2.0, dt=0.01,
                       sensor=lambda t, x: x + 0.01 * rng.standard_normal(2), observer=kf,
                       actuator=lambda v: np.clip(v, -3.0, 3.0))
    assert traj.extras["estimates"].shape == traj.x.shape
    assert traj.extras["measurements"].shape == traj.x.shape
    assert np.max(np.abs(traj.u)) <= 3.0
    assert np.max(np.abs(traj.x[-1])) < 0.5
    with pytest.raises(ValueError, match="observer needs a sensor"):
        sk.simulate(erdem_case["A3"], ctrl, [2.0, 2.0], 1.0, dt=0.01, observer=kf)
    with pytest.raises(ValueError, match="need a sampled-data loop"):
        sk.simulate(erdem_case["A3"], ctrl, [2.0, 2.0], 1.0, observer=kf)


def test_input_errors(erdem_case):
    ctrl = sk.SDRE(erdem_case["A3"], Q_OPT, R_OPT)
    with pytest.raises(ValueError, match="x0 has 3 states but the controller expects 2"):
        sk.simulate(erdem_case["A3"], ctrl, [1.0, 2.0, 3.0], 1.0)
    with pytest.raises(ValueError, match="t_final must be positive"):
        sk.simulate(erdem_case["A3"], ctrl, [1.0, 2.0], 0.0)
    with pytest.raises(ValueError, match="x0 must be finite"):
        sk.simulate(erdem_case["A3"], ctrl, [np.nan, 2.0], 1.0)


def test_wall_clock_budget_stops_the_run(erdem_case):
    ctrl = sk.SDRE(erdem_case["A2"], Q_OPT, R_OPT)
    traj = sk.simulate(erdem_case["A2"], ctrl, [5.0, 5.0], 10.0, max_seconds=1e-6)
    assert traj.status == "timeout" and "max_seconds" in traj.message
    assert traj.t[-1] < 10.0 and np.all(np.isfinite(traj.x))
    samp = sk.simulate(erdem_case["A2"], sk.SDRE(erdem_case["A2"], Q_OPT, R_OPT, dt=0.01),
                       [5.0, 5.0], 10.0, dt=0.01, max_seconds=1e-6)
    assert samp.status == "timeout" and samp.t[-1] < 10.0
    with pytest.raises(ValueError, match="max_seconds must be positive"):
        sk.simulate(erdem_case["A2"], ctrl, [5.0, 5.0], 1.0, max_seconds=0.0)

"""The fused (compiled) SDRE step equals SDRE(solver="schur") and keeps its warm start visibly."""

import numpy as np
import pytest

import sdrekit as sk
from sdrekit._jit.status import Status
from sdrekit.bench.models import cartpole, pendulum_chain
from sdrekit.riccati._checks import relative_residual

Q4, R4 = np.diag([1e3, 1.0, 5e3, 1e2]), 1.0  # Appendix A weights (4-state part)


@pytest.fixture(scope="module")
def cart():
    sdc = cartpole()
    return sdc, sdc.compiled()


@pytest.mark.parametrize("dt, disc", [(None, "zoh"), (0.02, "zoh"), (0.02, "euler")],
                         ids=["care", "dare-zoh", "dare-euler"])
def test_fused_equals_schur_along_a_closed_loop_trajectory(cart, dt, disc):
    sdc, fast = cart
    ctrl = sk.SDRE(fast, Q4, R4, dt=dt, discretization=disc, saturation=12.0)
    assert ctrl.mode == "fused"
    ref = sk.SDRE(sdc, Q4, R4, dt=dt, discretization=disc, solver="schur", saturation=12.0)
    traj = sk.simulate(fast, ctrl, [0.0, 0.0, np.deg2rad(6), 0.0], 2.0, dt=0.02,
                       integrator="rk4")
    assert traj.status == "ok" and abs(traj.x[-1, 2]) < 0.05
    paths = [info.path for info in traj.info]
    assert paths[0] in ("sign", "sda") and set(paths[1:]) == {"hewer" if dt else "newton"}
    for x, u, info in zip(traj.x, traj.u, traj.info, strict=True):
        np.testing.assert_allclose(u, ref(x), rtol=1e-9, atol=1e-9)
        K, _, _ = ref.gain(x)
        np.testing.assert_allclose(info.K, K, rtol=1e-9, atol=1e-12)
    assert traj.saturated.any()  # 12 V is reached from 6 degrees


def test_kept_factorization_finishes_most_samples_at_1khz(cart):
    """The chord start (the last Newton step's Kronecker LU, kept in the workspace) is exact to
    the same tolerance as a fresh Newton step, and at 1 kHz it finishes most samples."""
    sdc, fast = cart
    ctrl = sk.SDRE(fast, Q4, R4, saturation=12.0)
    ref = sk.SDRE(sdc, Q4, R4, solver="schur", saturation=12.0)
    xs = sk.simulate(fast, ctrl, [0.0, 0.0, np.deg2rad(8), 0.0], 0.6, dt=1e-3,
                     integrator="rk4").x
    ctrl.reset()
    lu = ctrl.fused.work.kept[:10 * 10 + 10 + 1]   # N = 10: factors, pivots, flag
    reused = 0
    for x in xs:
        before = lu.copy()
        u = ctrl(x)
        reused += bool(before[-1] == 1.0 and np.array_equal(before, lu))
        assert ctrl.last.path in ("sign", "newton")
        np.testing.assert_allclose(u, ref(x), rtol=1e-9, atol=1e-9)
    assert reused > 0.3 * len(xs)   # 1 chord correction, the factorization untouched


def test_warm_start_is_kept_reset_and_seedable(cart):
    _, fast = cart
    ctrl = sk.SDRE(fast, Q4, R4)
    assert ctrl.warm is None
    x = np.array([0.1, 0.0, 0.2, 0.0])
    ctrl(x)
    assert ctrl.last.path == "sign"
    _, S, _ = ctrl.gain(x)
    np.testing.assert_allclose(ctrl.warm, S)
    ctrl(x + 1e-3)
    assert ctrl.last.path == "newton"
    ctrl.reset()
    assert ctrl.warm is None and ctrl.failures == 0
    ctrl(x)
    assert ctrl.last.path == "sign"
    # seeding, e.g. with an LQR solution when a switching controller leaves its linear zone
    lqr = sk.LQR(fast.A(np.zeros(4)), fast.B(np.zeros(4)), Q4, R4)
    ctrl.reset()
    ctrl.warm = lqr.S
    ctrl(np.array([0.0, 0.0, 0.05, 0.0]))
    assert ctrl.last.path == "newton"
    with pytest.raises(ValueError, match=r"warm start must be \(4, 4\)"):
        ctrl.warm = np.eye(3)


def test_a_jump_the_warm_gain_cannot_follow(cart):
    sdc, fast = cart
    ctrl = sk.SDRE(fast, Q4, R4)
    ref = sk.SDRE(sdc, Q4, R4, solver="schur")
    x = np.array([0.0, 0.0, 0.3, 0.0])
    ctrl(x)
    ctrl.warm = 1e-3 * np.eye(4)  # the gain of this warm start cannot hold the pendulum up
    np.testing.assert_allclose(ctrl(x), ref(x), rtol=1e-10)
    assert ctrl.last.path == "sign"
    ctrl(x + 1e-5)
    ctrl(x + 2e-5)
    np.testing.assert_allclose(ctrl(x + 3e-5), ref(x + 3e-5), rtol=1e-10)
    # the start 3 X - 3 Xp + Xpp from the last three solutions is already exact to rtol here
    assert ctrl.last.path == "newton" and ctrl.fused.work.iterations == 0


def test_failure_policies_in_the_fused_path(erdem_case):
    A1 = erdem_case["A1"].compiled()
    with pytest.raises(sk.RiccatiError, match=r"SDRE at x = \[1. 1.\]: .*not stabilizable"):
        sk.SDRE(A1, np.eye(2), 1.0)([1.0, 1.0])
    hold = sk.SDRE(A1, np.eye(2), 1.0, on_failure="hold")
    K_good, _, _ = hold.gain([1.0, 0.5])
    u = hold([1.0, 2.0])
    assert hold.last.status == "held" and hold.failures == 1
    np.testing.assert_allclose(u, -K_good @ [1.0, 2.0])
    zero = sk.SDRE(A1, np.eye(2), 1.0, on_failure="zero")
    np.testing.assert_array_equal(zero([1.0, 1.0]), [0.0])
    assert zero.last.status == "zero" and "compiled" not in zero.last.message
    with pytest.raises(ValueError, match="x must be finite"):
        zero([np.nan, 1.0])
    with pytest.raises(ValueError, match=r"x must have shape \(2,\)"):
        zero([1.0, 2.0, 3.0])


def test_modes(erdem_case):
    A2 = erdem_case["A2"]
    from sdrekit.controllers.warmup import warmup

    warmup()  # the kernels are built: auto on a plain SDC is the compiled Newton path
    assert sk.SDRE(A2, np.eye(2), 1.0).mode == "newton"
    assert sk.SDRE(A2, np.eye(2), 1.0, solver="schur").mode == "schur"
    assert sk.SDRE(A2, np.eye(2), 1.0, solver="newton").mode == "newton"
    state_q = sk.SDRE(A2.compiled(), lambda x: np.diag(1 + x**2), 1.0)
    assert state_q.mode == "newton" and state_q.fused is None
    ref = sk.SDRE(A2, lambda x: np.diag(1 + x**2), 1.0, solver="schur")
    for x in ([2.0, 2.0], [2.1, 1.9], [-1.0, 0.5]):
        np.testing.assert_allclose(state_q(x), ref(x), rtol=1e-10)
    assert state_q.last.path == "closed-form"  # two states, one input
    with pytest.raises(ValueError, match="solver must be one of"):
        sk.SDRE(A2, np.eye(2), 1.0, solver="kleinman")


def test_twelve_states():
    sdc = pendulum_chain()
    fast = sk.SDRE(sdc.compiled(), np.eye(12), np.eye(3))
    ref = sk.SDRE(sdc, np.eye(12), np.eye(3), solver="schur")
    assert fast.mode == "fused"
    x = np.zeros(12)
    for k in range(4):
        x[:6] = 0.1 * (k + 1) * np.cos(np.arange(6))
        np.testing.assert_allclose(fast(x), ref(x), rtol=1e-9, atol=1e-12)


def test_inverse_gramian_is_fused(erdem_case):
    # thesis (4.9): A2 with Q(x) = (A'A)^-1, R = 1 at x = (2, 2)
    A2 = erdem_case["A2"]
    fast = sk.SDRE(A2.compiled(), sk.InverseGramian(), 1.0)
    assert fast.mode == "fused"
    _, S, _ = fast.gain([2.0, 2.0])
    np.testing.assert_allclose(S, [[2.7066, 1.7020], [1.7020, 1.6778]], atol=1e-4)
    ref = sk.SDRE(A2, sk.InverseGramian(), 1.0, solver="schur")
    traj = sk.simulate(A2.compiled(), fast, [2.0, 2.0], 3.0, dt=0.01)
    assert traj.status == "ok"
    for x in traj.x[::20]:
        np.testing.assert_allclose(fast.gain(x)[1], ref.gain(x)[1], rtol=1e-9, atol=1e-12)
    # where A(x) is singular the weight does not exist: the step declines, Python's policy
    import sympy as sp

    z, v = sp.symbols("z v")
    scalar = sk.SDC(sk.System([z], [v], [z**2], [[1]], name="square"), [[z]]).compiled()
    ctrl = sk.SDRE(scalar, sk.InverseGramian(), 1.0, on_failure="zero")
    assert ctrl.mode == "fused"
    assert ctrl.fused(np.array([0.0])) == Status.WEIGHT_FAILED
    np.testing.assert_allclose(ctrl(np.array([0.0])), [0.0])
    assert ctrl.last.status == "zero"
    np.testing.assert_allclose(ctrl(np.array([0.5])), sk.SDRE(
        scalar, sk.InverseGramian(), 1.0, solver="schur")(np.array([0.5])), rtol=1e-12)


def test_inverse_gramian_kernel_has_the_block_form():
    # (5.12): the zero rows of A get `fill`, the rest the inverse Gramian of the sub-matrix
    from numba import njit

    from sdrekit._jit.sdre import inverse_gramian

    @njit
    def run(A, Q, fill, fs, iscr):
        return inverse_gramian(A, Q, fill, fs, iscr)

    rng = np.random.default_rng(0)
    A = rng.normal(size=(4, 4))
    A[2] = 0.0
    Q = np.zeros((4, 4))
    assert run(A, Q, 3.0, np.zeros(16), np.zeros(8, dtype=np.int64))
    np.testing.assert_allclose(Q, sk.InverseGramian(fill=3.0)(A), rtol=1e-12, atol=1e-14)
    assert not run(np.zeros((3, 3)), np.zeros((3, 3)), 1.0, np.zeros(9),
                   np.zeros(6, dtype=np.int64))


def test_auto_on_a_plain_sdc_is_newton_and_agrees_with_schur(erdem_case):
    # the issue-16 default: warm-started certified Newton on the NumPy-evaluated model, the
    # same answers as Schur along Erdem's closed loop (thesis §4.2: x0 = (5, 5), Q = 2 I, R = .5)
    from sdrekit.controllers.warmup import warmup

    warmup()
    for form in ("A2", "A3"):
        sdc = erdem_case[form]
        auto = sk.SDRE(sdc, 2 * np.eye(2), 0.5)
        ref = sk.SDRE(sdc, 2 * np.eye(2), 0.5, solver="schur")
        traj = sk.simulate(sdc, auto, [5.0, 5.0], 10.0)
        assert auto.mode == "newton" and traj.status == "ok"
        for x in traj.x[::10]:
            np.testing.assert_allclose(auto(x), ref(x), rtol=1e-10, atol=1e-10)
            S, S_ref = auto.gain(x)[1], ref.gain(x)[1]
            if np.abs(S - S_ref).max() > 1e-10 * np.abs(S).max():
                # near x2 = 0 the pair is nearly decoupled and Schur itself is off by up to
                # 1e-8; there the Newton answer must be the more accurate one
                A, B, Q, R = auto.matrices(x)
                res = relative_residual(S, A, B, Q, R, discrete=False)
                assert res < min(1e-12, relative_residual(S_ref, A, B, Q, R, discrete=False))
        assert auto.last.path in ("newton", "closed-form", "sign")
        cost = sk.simulate(sdc, ref, [5.0, 5.0], 10.0).cost(Q=2 * np.eye(2), R=0.5)
        assert traj.cost(Q=2 * np.eye(2), R=0.5) == pytest.approx(cost, rel=1e-9)


def test_auto_serves_with_schur_while_the_kernels_are_not_built(erdem_case, monkeypatch,
                                                                tmp_path):
    # a fresh install: no kernel marker in the cache, background build switched off
    import sdrekit.controllers.warmup as w

    monkeypatch.setenv("SDREKIT_CACHE_DIR", str(tmp_path))
    monkeypatch.setenv("SDREKIT_BACKGROUND_WARMUP", "0")
    monkeypatch.setitem(w._state, "ready", set())
    monkeypatch.setitem(w._state, "started", False)
    assert not w.kernels_ready()
    ctrl = sk.SDRE(erdem_case["A2"], 2 * np.eye(2), 0.5)
    assert ctrl.mode == "schur" and not w._state["started"]
    assert w.warmup() >= 0 and w.kernels_ready()
    assert (tmp_path / "kernels").is_dir()
    assert sk.SDRE(erdem_case["A2"], 2 * np.eye(2), 0.5).mode == "newton"

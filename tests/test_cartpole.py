"""The cart-pole case study: thesis (4.14)-(4.19), Tables 4.1-4.2 and Appendix A."""

import warnings

import numpy as np
import pytest
import scipy.linalg as sla
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

import sdrekit as sk
from sdrekit.systems.cartpole import (
    APPENDIX_A_AD,
    APPENDIX_A_BD,
    TABLE_4_1,
    TABLE_4_2,
    motor_constants,
)

DT = 0.02  # thesis §4.3: Ts = 0.02 s


@pytest.fixture(scope="module")
def case():
    return sk.systems.cartpole()


def test_parameters_are_the_thesis_tables(case):
    values = {str(k): v for k, v in case.system.parameters.items()}
    # thesis Table 4.1
    assert values["M"] == 2.683 and values["m"] == 0.062 and values["L"] == 0.303
    assert values["b"] == 0.15 and values["J_p"] == 0.0019874 and values["g"] == 9.8065
    assert values["R_r"] == 0.0605
    # thesis Table 4.2 (K_t as printed)
    assert values["K_t"] == 0.3152 and values["K_e"] == 0.4090 and values["R_a"] == 7.49
    assert values["B_m"] == 0.007 and values["J"] == 0.0018
    assert TABLE_4_1["M_R"] == 0.127 and TABLE_4_2["tau_stall"] == 0.44


def test_motor_constants_match_appendix_a_motor_state(case):
    k = case.constants
    # SPEC §4 from Table 4.2: tau_p ~ 0.074 s, K_p ~ 1.74 rad/(V s)
    assert k["tau_p"] == pytest.approx(0.0743, abs=5e-4)
    assert k["K_p"] == pytest.approx(1.738, abs=5e-3)
    # (4.15) is the DC-motor force at wheel speed x'/R_r: beta = K_t/(R_a R_r)
    assert k["beta"] == pytest.approx(0.3152 / (7.49 * 0.0605), rel=1e-12)
    # thesis Appendix A: motor pole 0.72899729 and gain 0.4734146341 at Ts = 0.02 (Euler)
    Ad, Bd = case.discrete_model(DT, "euler", motor=True)
    assert Ad[4, 4] == pytest.approx(0.72899729, abs=5e-3)
    assert Bd[4, 0] == pytest.approx(0.4734146341, abs=1e-2)
    assert motor_constants({"J": 2 * 0.0018})["tau_p"] == pytest.approx(2 * k["tau_p"])


def test_printed_sdc_form_is_verified(case):
    # thesis (4.16) as printed satisfies A(x) x = f(x) and C x = h(x)
    assert case.sdc.verification == {"A": "symbolic", "C": "symbolic"}
    assert case.motor_sdc.verification["A"] == "symbolic"
    np.testing.assert_array_equal(case.sdc.C(np.zeros(4)), [[1, 0, 0, 0], [0, 0, 1, 0]])


def test_a_sign_error_in_the_sdc_form_is_rejected(case):
    A = sp.Matrix(case.sdc.A_expr)
    A[1, 2] = -A[1, 2]   # a23 with the wrong sign
    with pytest.raises(sk.SDCMismatchError, match=r"rows \[1\]"):
        sk.SDC(case.system, A)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-3.0, 3.0), min_size=5, max_size=5), st.floats(-12.0, 12.0))
def test_sdc_reproduces_the_model_at_random_states(xs, u):
    case = sk.systems.cartpole()
    for sdc, x in ((case.sdc, np.array(xs[:4])), (case.motor_sdc, np.array(xs))):
        expected = sdc.system.rhs(x, [u])
        np.testing.assert_allclose(sdc.rhs(x, [u]), expected, rtol=1e-10, atol=1e-12)


def test_sdc_is_finite_and_exact_at_the_upright(case):
    A0 = case.sdc.A(np.zeros(4))
    # sin(x3)/x3 at its limit: a43 = m g L (M + m) / eta(0)
    M, m, L, g, Jp = 2.683, 0.062, 0.303, 9.8065, 0.0019874
    eta0 = (Jp + m * L**2) * (M + m) - (m * L) ** 2
    assert A0[3, 2] == pytest.approx(m * g * L * (M + m) / eta0, rel=1e-12)
    A_near = case.sdc.A(np.array([0.0, 0.0, 1e-7, 0.0]))
    np.testing.assert_allclose(A_near, A0, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("motor", [False, True])
def test_linearization_417_is_the_jacobian_of_414(case, motor):
    A, B = case.linear_model(motor=motor)                 # built from (4.17) as printed
    system, sdc = (case.motor_system, case.motor_sdc) if motor else (case.system, case.sdc)
    J, G = system.linearize()                             # SymPy Jacobian of (4.14)
    np.testing.assert_allclose(A, J, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(B, G, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(sdc.A(np.zeros(system.n)), J, rtol=1e-12, atol=1e-12)


def test_euler_model_has_the_structure_of_419(case):
    A, B = case.linear_model()
    Ad, Bd = case.discrete_model(DT, "euler")
    # thesis (4.19): rows [1, dT, 0, 0], [0, 1 + dT a22, dT a23, 0], [0, 0, 1, dT],
    # [0, dT a42, dT a43, 1]; Bd = dT [0, b21, 0, b41]
    expected = np.array([[1, DT, 0, 0],
                         [0, 1 + DT * A[1, 1], DT * A[1, 2], 0],
                         [0, 0, 1, DT],
                         [0, DT * A[3, 1], DT * A[3, 2], 1]])
    np.testing.assert_allclose(Ad, expected, atol=1e-15)
    np.testing.assert_allclose(Bd[:, 0], DT * np.array([0, B[1, 0], 0, B[3, 0]]), atol=1e-15)
    assert Bd[1, 0] > 0 > Bd[3, 0]   # b21 > 0, b41 < 0 in (4.16)


def test_zoh_model_is_exact_and_close_to_euler(case):
    A, _B = case.linear_model()
    Ad, _Bd = case.discrete_model(DT, "zoh")
    np.testing.assert_allclose(Ad, sla.expm(A * DT), rtol=1e-12, atol=1e-14)
    Ae, _ = case.discrete_model(DT, "euler")
    assert 0 < np.max(np.abs(Ad - Ae)) < DT**2 * np.max(np.abs(A @ A))


def test_outputs_are_position_and_angle(case):
    x = np.array([0.3, -1.0, 0.1, 2.0])
    np.testing.assert_allclose(case.system.output(x), [0.3, 0.1])
    np.testing.assert_allclose(case.C @ x, [0.3, 0.1])
    assert case.system.outputs == ("x", "phi")
    assert case.output_matrix(motor=True).shape == (2, 5)


def test_upright_is_unstable_open_loop(case):
    A, _ = case.linear_model()
    assert np.max(np.linalg.eigvals(A).real) == pytest.approx(4.925, abs=1e-3)


def test_motor_model_conserves_a_momentum_whatever_the_input(case):
    system = case.motor_system
    x, v, phi, w, omega = system.states
    P = {str(k): k for k in system.parameters}
    invariant = ((P["M"] + P["m"]) * v + P["m"] * P["L"] * sp.cos(phi) * w
                 - P["J"] / P["R_r"] * omega + P["b"] * x)
    (E,) = system.inputs
    rhs = system.f + system.g * sp.Matrix([E])
    rate = sum(sp.diff(invariant, s) * rhs[i] for i, s in enumerate(system.states))
    assert sp.simplify(rate) == 0


def _uncontrollable_eigenvalues(A, B):
    """PBH: eigenvalues whose left eigenvector w has w'B = 0."""
    eigvals, left = np.linalg.eig(A.T)
    return [lam.real for lam, w in zip(eigvals, left.T, strict=False)
            if abs(w.conj() @ B[:, 0]) <= 1e-9 * np.linalg.norm(w) * np.linalg.norm(B)]


def test_motor_model_is_not_stabilizable_four_state_model_is(case):
    Ad5, Bd5 = case.discrete_model(DT, "euler", motor=True)
    assert _uncontrollable_eigenvalues(Ad5, Bd5) == pytest.approx([1.0], abs=1e-12)
    # thesis Appendix A's printed Ad, Bd have the same uncontrollable eigenvalue 1
    assert _uncontrollable_eigenvalues(APPENDIX_A_AD, APPENDIX_A_BD) == pytest.approx([1.0],
                                                                                     abs=1e-9)
    assert _uncontrollable_eigenvalues(*case.discrete_model(DT, "euler")) == []
    with pytest.raises(sk.RiccatiError, match="not stabilizable"):
        sk.LQR.from_system(case.motor_system, np.diag([1e3, 1, 5e3, 1e2, 1e2]), 1.0, dt=DT)


def test_linear_zone_is_four_degrees_on_phi(case):
    zone = case.linear_zone()
    assert zone(np.array([0.0, 0.0, np.radians(3.9), 0.0]))
    assert not zone(np.array([0.0, 0.0, -np.radians(4.1), 0.0]))


def test_dead_zone():
    dz = sk.DeadZone(4.0)
    np.testing.assert_array_equal(dz([3.9]), [0.0])
    np.testing.assert_array_equal(dz([-5.0]), [-5.0])
    np.testing.assert_array_equal(sk.DeadZone(4.0, shifted=True)([6.0, -3.0, -7.0]),
                                  [2.0, 0.0, -3.0])
    with pytest.raises(ValueError, match="width must be non-negative"):
        sk.DeadZone(-1.0)


@pytest.mark.parametrize("discretization", ["euler", "zoh"])
def test_lqr_and_sdre_agree_near_the_origin(case, discretization):
    Q, R = np.diag([1e3, 1.0, 5e3, 1e2]), 1.0       # thesis Appendix A (four states)
    lqr = sk.LQR.from_system(case.system, Q, R, dt=DT, discretization=discretization)
    exact = sk.SDRE(case.sdc, Q, R, dt=DT, discretization=discretization)
    np.testing.assert_allclose(exact.gain(np.zeros(4))[0], lqr.K, rtol=1e-9)
    small = np.array([1e-3, -1e-3, np.radians(0.05), 1e-3])
    np.testing.assert_allclose(exact.gain(small)[0], lqr.K, rtol=1e-5)
    far = np.array([0.0, 0.0, np.radians(20.0), 0.0])
    assert np.max(np.abs(exact.gain(far)[0] - lqr.K) / np.abs(lqr.K)) > 1e-2
    # the warm-started recursion of Appendix A (100 iterations, then 20 per step)
    recursion = sk.SDRE(case.sdc, Q, R, dt=DT, discretization=discretization,
                        solver="fixed-point")
    K = recursion.gain(np.zeros(4))[0]
    for _ in range(30):
        K = recursion.gain(small)[0]
    np.testing.assert_allclose(K, lqr.K, rtol=1e-4)


def test_near_the_horizontal_the_exact_sdre_fails_clearly_and_quietly(case):
    # at phi = -pi/2 the input no longer reaches the pendulum: the Schur solution there is
    # inaccurate, which must be a RiccatiError and not SciPy's "eigenvalue pair" warning from
    # the refinement's Lyapunov solves (seen in the 121 x 121 region-of-attraction map)
    ctrl = sk.SDRE(case.sdc, np.diag([1e3, 1.0, 5e3, 1e2]), 1.0, solver="schur")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(sk.RiccatiError, match="inaccurate"):
            ctrl.gain([-0.19368405, -0.80222436, -1.57078758, -6.14869926])


def test_appendix_a_fixed_point_is_not_certified_and_says_nothing_else():
    # the printed model's uncontrollable eigenvalue 1 makes the Stein certificate's equation
    # singular to working precision: not certified, and no SciPy warning on the way
    from sdrekit.riccati.fixed_point import dare_fixed_point
    from sdrekit.studies.cartpole import Q_APPENDIX_A

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _, _, info = dare_fixed_point(APPENDIX_A_AD, APPENDIX_A_BD, Q_APPENDIX_A, 1.0, np.eye(5),
                                      iterations=100)
    assert not info.certified and info.spectral_radius < 1.0

"""Generated SDRE steps against sdrekit's Python SDRE: thesis values and closed-loop runs."""

import numpy as np
import pytest
from codegen_models import (
    CARTPOLE_DT,
    CARTPOLE_Q,
    CARTPOLE_R,
    CARTPOLE_SATURATION,
    TOL,
    random_sdc,
    rel_err,
)

import sdrekit as sk
from sdrekit import codegen
from sdrekit._jit.status import Status

METHODS = {
    "newton-kleinman": {},
    "hewer": {"dt": CARTPOLE_DT, "discretization": "euler"},
    "fixed-point": {"dt": CARTPOLE_DT, "discretization": "euler", "solver": "fixed-point"},
}
X0_10_DEG = np.array([0.0, 0.0, np.radians(10.0), 0.0])


@pytest.fixture(scope="module", params=[(m, r) for m in METHODS for r in ("double", "float")],
                ids=lambda p: f"{p[0]}-{p[1]}")
def cartpole_twin(request, cartpole, codegen_dir):
    method, real = request.param
    py = sk.SDRE(cartpole, CARTPOLE_Q, CARTPOLE_R, saturation=CARTPOLE_SATURATION,
                 **METHODS[method])
    gen = codegen.generate_c(py, codegen_dir / f"cartpole-{method}-{real}", real=real)
    assert gen.design.method == method
    return real, py, codegen.CController(gen)


def test_cartpole_closed_loop_matches_python(cartpole, cartpole_twin):
    # thesis §4.3, fig 4.12: from 10 deg the SDRE (Q, R of Appendix A, +-12 V) stabilizes it
    real, py, c = cartpole_twin
    ref = sk.simulate(cartpole, py, X0_10_DEG, 3.0, dt=CARTPOLE_DT)
    run = sk.simulate(cartpole, c, X0_10_DEG, 3.0, dt=CARTPOLE_DT)
    assert ref.status == run.status == "ok"
    assert rel_err(run.u, ref.u) <= TOL[real]
    assert rel_err(run.x, ref.x) <= TOL[real]
    assert abs(ref.x[-1, 2]) < np.radians(1.0)
    assert any(info.saturated for info in run.info)  # the +-12 V bound is active at the start
    assert all(info.status == "ok" for info in run.info)


def test_cartpole_gain_and_riccati_solution(cartpole_twin):
    real, py, c = cartpole_twin
    x = np.array([0.1, -0.2, np.radians(15.0), 0.3])
    py.reset()
    c.reset()
    K_py, S_py, _ = py.gain(x)
    K_c, S_c, E_c = c.gain(x)
    if py.solver != "fixed-point":  # a converged Newton/Hewer equals the Schur solution
        assert rel_err(S_c, S_py) <= TOL[real]
    assert rel_err(K_c, K_py) <= TOL[real]
    bound = 0.0 if py.dt is None else 1.0
    metric = (lambda e: e.real) if py.dt is None else np.abs
    assert np.all(metric(E_c) < bound)


def test_iterations_stay_within_the_budget(cartpole, cartpole_twin):
    _, py, c = cartpole_twin
    c.reset()
    budget = c.generated.budget
    worst = budget.get("max_iterations_first", budget["max_iterations"])
    counts = []
    for x in sk.simulate(cartpole, py, X0_10_DEG, 1.0, dt=CARTPOLE_DT).x:
        c(x)
        counts.append(c.iterations)
    assert counts[0] >= 1 and max(counts) <= worst
    if py.solver == "fixed-point":  # Appendix A's budgets: 100 at the first step, then 20
        assert counts[0] == 100 and max(counts[1:]) <= 20


@pytest.fixture(scope="module")
def erdem():
    import sdrekit.systems

    return sdrekit.systems.erdem()


@pytest.mark.parametrize("weight, P_thesis, eig_thesis", [
    ("10I", [[2.6372, 1.0869], [1.0869, 1.9263]], -4.8526 + 1.5962j),    # thesis (4.8)
    ("gramian", [[2.7066, 1.7020], [1.7020, 1.6778]], -4.3556 + 3.9964j),  # thesis (4.9)
])
def test_erdem_thesis_riccati_values_from_c(erdem, codegen_dir, weight, P_thesis, eig_thesis):
    Q = 10 * np.eye(2) if weight == "10I" else sk.InverseGramian()
    py = sk.SDRE(erdem["A2"], Q, 1.0)
    c = codegen.CController(codegen.generate_c(py, codegen_dir / f"erdem-{weight}"))
    _, S, E = c.gain([2.0, 2.0])
    np.testing.assert_allclose(S, P_thesis, atol=1e-4)
    assert max(E, key=lambda z: z.imag) == pytest.approx(eig_thesis, abs=1e-3)
    assert rel_err(S, py.gain([2.0, 2.0])[1]) <= 1e-12


@pytest.mark.parametrize("real", ["double", "float"])
def test_erdem_A3_recovers_the_hjb_optimum_in_c(erdem, codegen_dir, real):
    # thesis §3.3.1: A3 with Q = 2 I, R = 0.5 gives u* = -2 x1 x2 along a closed loop
    py = sk.SDRE(erdem["A3"], 2 * np.eye(2), 0.5)
    c = codegen.CController(codegen.generate_c(py, codegen_dir / f"erdem-A3-{real}", real=real))
    run = sk.simulate(erdem["A3"], c, [2.0, 2.0], 4.0, dt=0.01)
    optimum = -2 * run.x[:, 0] * run.x[:, 1]
    assert rel_err(run.u[:, 0], optimum) <= TOL[real]
    assert rel_err(run.u, sk.simulate(erdem["A3"], py, [2.0, 2.0], 4.0, dt=0.01).u) <= TOL[real]


@pytest.mark.parametrize("n, m, seed, method, real", [
    (3, 1, 22, "newton-kleinman", "double"),
    (4, 2, 20, "hewer", "double"),
    (5, 1, 20, "newton-kleinman", "float"),
    (5, 2, 24, "hewer", "float"),
])
def test_random_sdc_closed_loop_matches_python(codegen_dir, n, m, seed, method, real):
    sdc = random_sdc(n, m, seed)
    rng = np.random.default_rng(seed)
    Q = np.diag(rng.uniform(5.0, 50.0, n))
    R = np.diag(rng.uniform(0.1, 1.0, m))
    py = sk.SDRE(sdc, Q, R, **({"dt": 0.02, "discretization": "euler"} if method == "hewer"
                              else {}))
    gen = codegen.generate_c(py, codegen_dir / f"random-{n}-{m}-{seed}", real=real)
    c = codegen.CController(gen)
    x0 = rng.uniform(-0.5, 0.5, n)
    ref = sk.simulate(sdc, py, x0, 2.0, dt=0.02)
    run = sk.simulate(sdc, c, x0, 2.0, dt=0.02)
    assert ref.status == run.status == "ok"
    assert np.linalg.norm(ref.x[-1]) < np.linalg.norm(x0)
    assert rel_err(run.u, ref.u) <= TOL[real]


def _scalar(a_of_x, name):
    import sympy as sp

    x, u = sp.symbols("x u")
    system = sk.System([x], [u], [a_of_x(x) * x], [[1]], name=name)
    return sk.SDC(system, [[a_of_x(x)]])


def test_cold_start_when_the_warm_start_does_not_stabilize(codegen_dir):
    # a(x) = -5 + 10 x^2: P(0) = 0.099 gives K = 0.099, which does not stabilize a(1) = 5
    sdc = _scalar(lambda x: -5 + 10 * x**2, "scalar")
    py = sk.SDRE(sdc, 1.0, 1.0)
    gen = codegen.generate_c(py, codegen_dir / "cold", cold_start=[1.0])
    c = codegen.CController(gen)
    seen = []
    # P_INIT (the LQR design at 1) starts the first step but is no solution of the sequence:
    # at x = 1 the starts are extrapolated from, and equal to, the solutions near 0
    for x in ([0.0], [1e-3], [1.0], [0.5], [0.0]):
        assert c(x) == pytest.approx(py(x), rel=1e-12, abs=1e-15)
        seen.append(c.flags(c.status))
    assert seen[2] == ["COLD_START"] and seen[3] == [] and seen[1] == []


def _uncontrollable_at_zero():
    import sympy as sp

    x1, x2, u = sp.symbols("x1 x2 u")
    # x1 is unstable and, at x2 = 0, not controllable: no stabilizing CARE solution there
    system = sk.System([x1, x2], [u], [x1, -x2], [[x2], [1]], name="pinned")
    return sk.SDC(system, [[1, 0], [0, -1]])


@pytest.mark.parametrize("policy", ["hold", "zero", "raise"])
def test_fallback_when_no_stabilizing_solution_exists(codegen_dir, policy):
    sdc = _uncontrollable_at_zero()
    py = sk.SDRE(sdc, np.eye(2), 1.0, on_failure=policy)
    gen = codegen.generate_c(py, codegen_dir / f"fallback-{policy}", cold_start=[0.0, 1.0])
    c = codegen.CController(gen)
    good = np.array([1.0, 0.5])
    c(good)
    py(good)
    K_good = c.K.copy()
    bad = np.array([0.8, 0.0])
    u = c(bad)
    assert c.flags(c.status) == ["COLD_START", "FAILED"]
    assert c.state.failures == 1
    np.testing.assert_allclose(c.K, K_good)  # the good gain and warm start are kept
    if policy == "raise":
        with pytest.raises(sk.RiccatiError, match="not stabilizable"):
            py(bad)
        np.testing.assert_allclose(u, -K_good @ bad, rtol=1e-12)
        assert any("cannot raise" in note for note in gen.design.notes)
    else:
        np.testing.assert_allclose(u, py(bad), rtol=1e-12, atol=0)
        assert c.last.status == py.last.status == ("held" if policy == "hold" else "zero")
    np.testing.assert_allclose(c(good), sk.SDRE(sdc, np.eye(2), 1.0)(good), rtol=1e-10)


def test_exhausted_warm_budget_goes_to_the_direct_solve(cartpole, codegen_dir):
    py = sk.SDRE(cartpole, CARTPOLE_Q, CARTPOLE_R)
    gen = codegen.generate_c(py, codegen_dir / "budget1", max_iterations=1)
    c = codegen.CController(gen)
    x = np.array([0.2, 0.0, np.radians(25.0), -0.5])
    c(x)
    # one correction from the warm start P_INIT does not meet the residual test; the matrix sign
    # function and one correction do (the rules of sdrekit._jit.algorithm)
    assert c.flags(c.status) == ["COLD_START"] and c.iterations == 2
    assert c.solve_status == Status.DIRECT and c.path == "sign"
    assert rel_err(c.K, py.gain(x)[0]) < 1e-9

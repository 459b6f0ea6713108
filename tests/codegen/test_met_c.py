"""Generated MET-SDRE (thesis §4.3, fig 4.13) against a Python reference built from the LQR gain
and sdrekit's SDRE."""

import numpy as np
import pytest
from codegen_models import (
    CARTPOLE_DT,
    CARTPOLE_Q,
    CARTPOLE_R,
    CARTPOLE_SATURATION,
    MET,
    TOL,
    deviation_bound,
    rel_err,
    state_bound,
)

import sdrekit as sk
from sdrekit import codegen

ZONE = np.radians(4.0)  # thesis fig 4.13: the linear zone |phi| < 4 deg


def _thesis_sdre(cartpole):
    # Appendix A: Euler model, fixed-point recursion (4.7) with 100 / 20 iterations, +-12 V
    return sk.SDRE(cartpole, CARTPOLE_Q, CARTPOLE_R, dt=CARTPOLE_DT, discretization="euler",
                   solver="fixed-point", saturation=CARTPOLE_SATURATION)


@pytest.fixture(scope="module", params=["double", "float"])
def cartpole_met(request, cartpole, cartpole_lqr_gain, codegen_dir):
    met = MET(_thesis_sdre(cartpole), cartpole_lqr_gain, state_bound(2, ZONE))
    gen = codegen.generate_c(met, codegen_dir / f"met-{request.param}", real=request.param)
    assert gen.design.kind == "met-sdre" and "LINEAR_ZONE" in gen.flags
    return request.param, met, codegen.CController(gen)


def test_cartpole_met_sdre_closed_loop_matches_python(cartpole, cartpole_met):
    real, met, c = cartpole_met
    x0 = np.array([0.0, 0.0, np.radians(10.0), 0.0])
    ref = sk.simulate(cartpole, met, x0, 3.0, dt=CARTPOLE_DT)
    run = sk.simulate(cartpole, c, x0, 3.0, dt=CARTPOLE_DT)
    assert ref.status == run.status == "ok"
    assert rel_err(run.u, ref.u) <= TOL[real]
    inside = np.array([met.inside(x) for x in ref.x])
    in_zone = np.array([info.path == "lqr-zone" for info in run.info])
    np.testing.assert_array_equal(in_zone, inside)
    assert 0 < inside.sum() < inside.size  # both branches ran
    assert c.state.zone_steps == inside.sum()
    assert c.state.steps == inside.size


def test_zone_gain_is_applied_without_solving(cartpole_met, cartpole_lqr_gain):
    _, _, c = cartpole_met
    c.reset()
    x = np.array([0.05, 0.1, np.radians(3.9), -0.2])
    u = c(x)
    assert c.flags(c.status) == ["LINEAR_ZONE"] and c.iterations == 0
    assert u == pytest.approx(-cartpole_lqr_gain @ x, rel=1e-6)
    c(np.array([0.05, 0.1, np.radians(4.1), -0.2]))
    assert "LINEAR_ZONE" not in c.flags(c.status) and c.iterations == 100


@pytest.mark.parametrize("order", ["fro", np.inf, 1])
def test_deviation_zone_on_erdem(codegen_dir, order):
    import sdrekit.systems

    sdc = sdrekit.systems.erdem()["A2"]
    sdre = sk.SDRE(sdc, 10 * np.eye(2), 1.0)
    K0 = sdre.gain(np.zeros(2))[0]
    met = MET(sdre, K0, deviation_bound(0.5, order))
    c = codegen.CController(codegen.generate_c(met, codegen_dir / f"met-erdem-{order}"))
    ref = sk.simulate(sdc, met, [1.5, 1.5], 3.0, dt=0.01)
    run = sk.simulate(sdc, c, [1.5, 1.5], 3.0, dt=0.01)
    assert rel_err(run.u, ref.u) <= TOL["double"]
    inside = [met.inside(x) for x in ref.x]
    assert 0 < sum(inside) < len(inside)
    assert [info.path == "lqr-zone" for info in run.info] == inside


def test_sdrekit_metsdre_generates_and_matches(cartpole, codegen_dir):
    met = sk.METSDRE(_thesis_sdre(cartpole))
    c = codegen.CController(codegen.generate_c(met, codegen_dir / "metsdre"))
    x0 = np.array([0.0, 0.0, np.radians(10.0), 0.0])
    ref = sk.simulate(cartpole, met, x0, 2.0, dt=CARTPOLE_DT)
    run = sk.simulate(cartpole, c, x0, 2.0, dt=CARTPOLE_DT)
    assert rel_err(run.u, ref.u) <= TOL["double"]

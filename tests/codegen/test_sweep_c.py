"""sk.sweep of a generated C controller: each trajectory calls ``<prefix>_step`` on its own copy
of the C state inside the batched kernel, and gives what simulate gives with that controller."""

import numpy as np
import pytest
from _sweep_cases import DT, T_FINAL
from _sweep_cases import Q_CP as Q
from _sweep_cases import starts as _states

import sdrekit as sk
from sdrekit._jit import closed_loop as k
from sdrekit.codegen import CController, generate_c
from sdrekit.codegen.layout import STATUS_FLAGS
from sdrekit.sim import sweep

pytest.importorskip("xarray")

@pytest.fixture(scope="module")
def c_controllers(cp, tmp_path_factory):
    case, cs = cp
    out = tmp_path_factory.mktemp("sweep_c")
    designs = {
        "care": sk.SDRE(cs, Q, 1.0, saturation=12.0),
        "dare": sk.SDRE(cs, Q, 1.0, dt=0.02, discretization="euler", solver="schur",
                        saturation=12.0),
        "met": sk.METSDRE(sk.SDRE(cs, Q, 1.0, dt=0.02, discretization="euler", solver="schur",
                                  saturation=12.0), zone=case.linear_zone(4.0)),
    }
    return {name: CController(generate_c(ctrl, out / name, prefix=f"cp_{name}"))
            for name, ctrl in designs.items()}


def test_flag_bits_are_the_generated_ones():
    flags = STATUS_FLAGS["controller"]
    assert (k.C_FAILED, k.C_LINEAR_ZONE, k.C_SATURATED) == (
        flags["FAILED"][0], flags["LINEAR_ZONE"][0], flags["SATURATED"][0])


@pytest.mark.parametrize("name", ["care", "dare", "met"])
def test_equals_a_loop_of_simulate_with_the_c_controller(cp, c_controllers, name):
    case, _ = cp
    ctrl = c_controllers[name]
    X0 = _states()
    ds = sweep(case.sdc, ctrl, X0, t_final=T_FINAL, dt=DT, band=None, progress=False)
    assert ds.attrs["controller"] == "c"
    for i, x0 in enumerate(X0):
        traj = sk.simulate(case.sdc, ctrl, x0, T_FINAL, dt=DT, integrator="rk4")
        assert ds.status.values[i] == "completed" and traj.status == "ok"
        # the same C code on the same inputs: the same numbers
        np.testing.assert_array_equal(ds.final_state.values[i], traj.x[-1])
        assert ds.cost.values[i] == pytest.approx(traj.cost(Q, 1.0), rel=1e-12)  # the design's
        assert ds.max_abs_u.values[i, 0] == np.max(np.abs(traj.u))
        assert ds.saturated_fraction.values[i] == pytest.approx(traj.saturated.mean())
        assert ds.failures.values[i] == 0
    assert ds.saturated_fraction.values[1] > 0
    if name == "met":
        assert 0 < ds.zone_fraction.values[0] <= 1 and ds.zone_fraction.values[3] < 1
    else:
        assert np.all(ds.zone_fraction.values == 0)


@pytest.mark.parametrize("real", ["double", "float"])
@pytest.mark.parametrize("name", ["erdem-A3", "mass-chain-8"])
def test_systems_it_was_not_tuned_on(tmp_path, name, real):
    """Erdem's A3 (the closed-form CARE of two states) and an 8-state mass chain (Hewer's DARE
    at 50 Hz): the batch gives what simulate gives with the generated controller."""
    from sdrekit.bench.models import mass_chain

    rng = np.random.default_rng(3)
    if name == "erdem-A3":
        sdc, design = sk.systems.erdem()["A3"], dict(Q=2 * np.eye(2), R=0.5)
        X0 = rng.uniform(-3, 3, (5, 2))
    else:
        sdc = mass_chain(4)
        design = dict(Q=np.eye(8), R=np.eye(2), dt=0.02, discretization="euler",
                      solver="schur")
        X0 = rng.uniform(-0.5, 0.5, (3, 8))
    ctrl = CController(generate_c(sk.SDRE(sdc, **design), tmp_path, real=real))
    ds = sweep(sdc, ctrl, X0, t_final=2.0, dt=0.01, band=None, progress=False)
    for i, x0 in enumerate(X0):
        traj = sk.simulate(sdc, ctrl, x0, 2.0, dt=0.01, integrator="rk4")
        np.testing.assert_array_equal(ds.final_state.values[i], traj.x[-1])
    assert (ds.status.values == "completed").all() and ds.failures.values.sum() == 0


def test_the_template_is_left_alone_and_results_do_not_depend_on_chunking(cp, c_controllers):
    case, _ = cp
    ctrl = c_controllers["care"]
    ctrl.reset()
    before = bytes(ctrl.state)
    X0 = np.random.default_rng(5).uniform([-0.1, -0.1, -0.3, -1.0], [0.1, 0.1, 0.3, 1.0],
                                          (9, 4))
    kw = dict(t_final=1.0, dt=DT, band={"phi": 1e-3, "w": 1e-2}, dwell=0.2,
              bounds={"phi": np.pi / 2}, progress=False)
    one = sweep(case.sdc, ctrl, X0, chunk_size=1, **kw)
    whole = sweep(case.sdc, ctrl, X0[::-1], **kw)
    assert bytes(ctrl.state) == before
    for var in ("status", "final_state", "settling_time", "cost", "max_abs_u"):
        np.testing.assert_array_equal(one[var].values, whole[var].values[::-1])


def test_close_to_the_compiled_python_controller(cp, c_controllers):
    case, cs = cp
    X0 = _states()[:3]
    c = sweep(case.sdc, c_controllers["care"], X0, t_final=T_FINAL, dt=DT, band=None,
              progress=False)
    py = sweep(case.sdc, sk.SDRE(cs, Q, 1.0, saturation=12.0), X0, t_final=T_FINAL, dt=DT,
               band=None, progress=False)
    np.testing.assert_allclose(c.final_state.values, py.final_state.values, rtol=0, atol=1e-9)


def test_the_plan_travels_and_rebuilds_the_step(cp, c_controllers):
    """What a Dask worker receives: a cloudpickled plan, whose engine is built anew from it
    (the library itself from its sources in a fresh process: the LocalCluster test)."""
    cloudpickle = pytest.importorskip("cloudpickle")
    from sdrekit.sim.batch_loop import _ENGINES, make_plan, run_chunk

    case, _ = cp
    inf = np.full(4, np.inf)
    plan = make_plan(case.sdc, c_controllers["care"], dt=DT, steps=50, substeps=1,
                     divergence_bound=1e6, band=inf, dwell=-1, bounds=inf)
    copy = cloudpickle.loads(cloudpickle.dumps(plan))
    assert copy.key() == plan.key() and copy not in _ENGINES
    X0 = _states()[:2]
    P = np.tile(case.sdc.compiled().param_vector(), (2, 1))
    a, b = run_chunk(plan, X0, P), run_chunk(copy, X0, P)
    np.testing.assert_array_equal(a["final_state"], b["final_state"])


def test_the_step_library_is_cached_and_cleared_with_the_cache(cp, tmp_path, monkeypatch):
    from importlib import import_module

    from sdrekit.model import compiled as cmod

    b = import_module("sdrekit.codegen.build")   # the module (the package exports build())

    monkeypatch.setenv("SDREKIT_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setattr(cmod, "_fallback", None)
    monkeypatch.setattr(b, "_STEPS", {})
    _, cs = cp
    ctrl = CController(generate_c(sk.SDRE(cs, Q, 1.0), tmp_path / "g", prefix="cp_cached"))
    spec = ctrl.batch_step()
    address = b.load_step(spec["c_source"], spec["h_source"], spec["prefix"], spec["name"])
    libs = list((tmp_path / "cache" / cmod.C_STEPS).glob("libcp_cached-*.so"))
    assert address and len(libs) == 1
    assert b.load_step(spec["c_source"], spec["h_source"], spec["prefix"], spec["name"]) \
        == address   # built once per process
    assert cmod.clear_cache() >= 1 and not libs[0].exists()


def test_a_float_controller_as_in_simulate(cp, tmp_path):
    """States and inputs are rounded to float32 around each call, as CController does."""
    case, cs = cp
    ctrl = CController(generate_c(sk.SDRE(cs, Q, 1.0, saturation=12.0), tmp_path,
                                  real="float", prefix="cp_float"))
    X0 = _states()[:3]
    ds = sweep(case.sdc, ctrl, X0, t_final=T_FINAL, dt=DT, band=None, progress=False)
    assert ds.attrs["controller"] == "c-float"
    for i, x0 in enumerate(X0):
        traj = sk.simulate(case.sdc, ctrl, x0, T_FINAL, dt=DT, integrator="rk4")
        np.testing.assert_array_equal(ds.final_state.values[i], traj.x[-1])
        assert ds.max_abs_u.values[i, 0] == np.max(np.abs(traj.u))

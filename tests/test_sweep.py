"""sk.sweep: the batched closed loop equals a loop of simulate; bad input; the Zarr store."""

import numpy as np
import pytest
import sympy as sp
from _sweep_cases import DT, Q_CP, T_FINAL
from _sweep_cases import starts as _states
from hypothesis import given, settings
from hypothesis import strategies as st

import sdrekit as sk
from sdrekit.sim import sample_parameters, sweep

pytest.importorskip("xarray")
pytest.importorskip("zarr")

@pytest.fixture(scope="module")
def controllers(cp):
    case, cs = cp
    sdre_d = sk.SDRE(cs, Q_CP, 1.0, dt=0.02, discretization="euler", saturation=12.0)
    return {
        "lqr": sk.LQR(*case.linear_model(), Q_CP, 1.0, saturation=12.0),
        "sdre-care": sk.SDRE(cs, Q_CP, 1.0, saturation=12.0),
        "sdre-dare": sdre_d,
        "met-sdre": sk.METSDRE(sk.SDRE(cs, Q_CP, 1.0, dt=0.02, discretization="euler",
                                       saturation=12.0), zone=case.linear_zone(4.0)),
    }


@pytest.mark.parametrize("name", ["lqr", "sdre-care", "sdre-dare", "met-sdre"])
def test_equals_a_loop_of_simulate(cp, controllers, name):
    case, _ = cp
    ctrl = controllers[name]
    X0 = _states()
    ds = sweep(case.sdc, ctrl, X0, t_final=T_FINAL, dt=DT, band=None, weights=(Q_CP, 1.0),
               progress=False)
    for i, x0 in enumerate(X0):
        traj = sk.simulate(case.sdc, ctrl, x0, T_FINAL, dt=DT, integrator="rk4")
        assert ds.status.values[i] == "completed" and traj.status == "ok"
        np.testing.assert_allclose(ds.final_state.values[i], traj.x[-1], rtol=0, atol=1e-9)
        assert ds.cost.values[i] == pytest.approx(traj.cost(Q_CP, 1.0), rel=1e-9)
        assert ds.max_abs_u.values[i, 0] == pytest.approx(np.max(np.abs(traj.u)), abs=1e-9)
        assert ds.saturated_fraction.values[i] == pytest.approx(traj.saturated.mean())
        assert ds.final_time.values[i] == pytest.approx(traj.t[-1])
    if name == "met-sdre":
        assert 0 < ds.zone_fraction.values[0] <= 1 and ds.zone_fraction.values[3] < 1


def test_early_exit_on_convergence(cp, controllers):
    case, _ = cp
    ctrl = controllers["sdre-dare"]
    x0 = np.array([0.0, 0.0, 0.1, 0.0])
    band = {"phi": 1e-3, "w": 1e-2}
    ds = sweep(case.sdc, ctrl, [x0], t_final=6.0, dt=DT, band=band, dwell=0.5, progress=False)
    traj = sk.simulate(case.sdc, ctrl, x0, 6.0, dt=DT, integrator="rk4")
    inside = (np.abs(traj.x[:, 2]) <= 1e-3) & (np.abs(traj.x[:, 3]) <= 1e-2)
    # the entry into the band that lasts 0.5 s (100 samples)
    runs = [k for k in range(len(inside) - 100) if inside[k:k + 101].all()
            and (k == 0 or not inside[k - 1])]
    assert ds.status.item() == "converged" and bool(ds.converged.item())
    assert ds.settling_time.item() == pytest.approx(traj.t[runs[0]])
    k_exit = runs[0] + 100
    assert ds.final_time.item() == pytest.approx(traj.t[k_exit])
    np.testing.assert_allclose(ds.final_state.values[0], traj.x[k_exit], atol=1e-12)


def test_bounds_and_divergence(cp, controllers):
    case, _ = cp
    X0 = np.array([[0.0, 0.0, 0.6, 2.0], [0.0, 0.0, 0.05, 0.0]])
    ds = sweep(case.sdc, controllers["lqr"], X0, t_final=4.0, dt=DT, bounds={"phi": np.pi / 2},
               progress=False)
    assert list(ds.status.values) == ["outside", "converged"]
    assert abs(ds.final_state.values[0, 2]) > np.pi / 2
    tight = sweep(case.sdc, controllers["lqr"], X0[:1], t_final=4.0, dt=DT,
                  divergence_bound=1.5, band=None, progress=False)
    traj = sk.simulate(case.sdc, controllers["lqr"], X0[0], 4.0, dt=DT, integrator="rk4",
                       divergence_bound=1.5)
    assert tight.status.item() == "diverged" and traj.status == "diverged"
    assert tight.final_time.item() == pytest.approx(traj.t[-1])
    np.testing.assert_allclose(tight.final_state.values[0], traj.x[-1], atol=1e-9)
    assert tight.saturated_fraction.item() == pytest.approx(traj.saturated.mean())


def test_parameter_samples_reach_the_plant_only(cp, controllers):
    case, _ = cp
    ctrl = controllers["sdre-dare"]
    params = sample_parameters({"m": ("uniform", 0.05, 0.08), "L": ("normal", 0.303, 0.01)}, 3,
                               seed=7)
    again = sample_parameters({"m": ("uniform", 0.05, 0.08), "L": ("normal", 0.303, 0.01)}, 3,
                              seed=7)
    np.testing.assert_array_equal(params["m"], again["m"])
    X0 = np.tile([0.0, 0.0, 0.1, 0.0], (3, 1))
    ds = sweep(case.sdc, ctrl, X0, t_final=T_FINAL, dt=DT, params=params, band=None,
               progress=False)
    assert list(ds.parameter.values) == ["m", "L"]
    np.testing.assert_array_equal(ds.parameter_value.sel(parameter="m").values, params["m"])
    for i in range(3):
        p = {"m": params["m"][i], "L": params["L"][i]}
        traj = sk.simulate(case.sdc, ctrl, X0[i], T_FINAL, dt=DT, integrator="rk4", params=p)
        np.testing.assert_allclose(ds.final_state.values[i], traj.x[-1], atol=1e-9)
    assert np.ptp(ds.final_state.values[:, 0]) > 1e-6  # the samples changed the plant


def test_results_do_not_depend_on_chunking(cp, controllers):
    case, _ = cp
    X0 = np.random.default_rng(3).uniform([-0.2, -0.2, -0.3, -0.5], [0.2, 0.2, 0.3, 0.5], (9, 4))
    kw = dict(t_final=T_FINAL, dt=DT, progress=False)
    a = sweep(case.sdc, controllers["met-sdre"], X0, chunk_size=1, **kw)
    b = sweep(case.sdc, controllers["met-sdre"], X0, chunk_size=4, **kw)
    c = sweep(case.system, controllers["met-sdre"], X0, **kw)  # a System: the SDC's plant
    for other in (b, c):
        for var in a.data_vars:
            np.testing.assert_array_equal(a[var].values, other[var].values)


def test_erdem_cost_ratio_against_the_hjb_optimum(erdem_case):
    # thesis §3.3.1: Q = 2 I, R = 0.5 has V(x) = x1^2 + x2^2; A3 recovers u* = -2 x1 x2
    cs = erdem_case["A3"].compiled()
    ctrl = sk.SDRE(cs, 2.0 * np.eye(2), 0.5)
    X0 = np.array([[2.0, 2.0], [1.0, -1.5]])
    ds = sweep(cs, ctrl, X0, t_final=12.0, dt=1e-3, band=1e-3, dwell=0.1,
               optimal_cost=erdem_case.optimal_cost, progress=False)
    assert ds.converged.all()
    np.testing.assert_allclose(ds.cost_ratio.values, 1.0, atol=1e-4)
    # A1 leaves x1 uncontrollable where 1 - x2^2 < 0: no stabilizing solution at (2, 2)
    a1 = erdem_case["A1"].compiled()
    bad = sweep(a1, sk.SDRE(a1, 2.0 * np.eye(2), 0.5), X0[:1], t_final=1.0, dt=1e-3,
                progress=False)
    assert bad.status.item() == "failed" and "no stabilizing" in bad.failure.item().lower()


def _unstabilizable():
    # B(x) = 0 at x1 = -1/2 while A = [[0, 1], [1, 0]] is unstable: no stabilizing solution there
    x1, x2, u = sp.symbols("x1 x2 u")
    system = sk.System([x1, x2], [u], [x2, x1], [[0], [x1 + sp.Rational(1, 2)]], name="blind")
    return sk.SDC(system, [[0, 1], [1, 0]]).compiled()


@pytest.mark.parametrize("policy", ["zero", "raise"])
def test_failure_policy_as_in_simulate(policy):
    cs = _unstabilizable()
    ctrl = sk.SDRE(cs, np.eye(2), 1.0, on_failure=policy)
    X0 = np.array([[-0.5, 0.0], [-0.5, 0.3]])
    ds = sweep(cs, ctrl, X0, t_final=1.0, dt=0.01, band=None, progress=False)
    if policy == "raise":
        assert list(ds.status.values) == ["failed", "failed"]
        assert "at t = 0 s" in ds.failure.values[0] and "x = [-0.5" in ds.failure.values[0]
        with pytest.raises(sk.RiccatiError):
            sk.simulate(cs, ctrl, X0[1], 1.0, dt=0.01, integrator="rk4")
        return
    assert ds.failures.values[0] > 0 and ds.failures.values[1] == 1
    for i, x0 in enumerate(X0):
        traj = sk.simulate(cs, ctrl, x0, 1.0, dt=0.01, integrator="rk4")
        np.testing.assert_allclose(ds.final_state.values[i], traj.x[-1], atol=1e-9)


# -- bad input -------------------------------------------------------------------------------
def test_bad_initial_states(cp, controllers):
    case, _ = cp
    ctrl = controllers["lqr"]
    kw = dict(t_final=1.0, dt=DT, progress=False)
    with pytest.raises(ValueError, match=r"initial_states is empty: shape \(0, 4\)"):
        sweep(case.sdc, ctrl, np.zeros((0, 4)), **kw)
    with pytest.raises(ValueError, match=r"shape \(N, 4\).*got \(4,\)"):
        sweep(case.sdc, ctrl, np.zeros(4), **kw)
    with pytest.raises(ValueError, match=r"shape \(N, 4\).*got \(2, 3\)"):
        sweep(case.sdc, ctrl, np.zeros((2, 3)), **kw)
    with pytest.raises(ValueError, match="row 1 has phi = nan"):
        sweep(case.sdc, ctrl, [[0, 0, 0, 0], [0, 0, np.nan, 0]], **kw)
    with pytest.raises(ValueError, match=r"band: unknown state 'phidot'.*'x', 'v', 'phi', 'w'"):
        sweep(case.sdc, ctrl, np.zeros((1, 4)), band={"phidot": 1e-3}, **kw)
    with pytest.raises(ValueError, match="params: unknown parameter 'mass'"):
        sweep(case.sdc, ctrl, np.zeros((1, 4)), params={"mass": 1.0}, **kw)
    with pytest.raises(ValueError, match=r"params\['m'\] must be a scalar or have one value per "
                                         r"trajectory \(1\), got shape \(2,\)"):
        sweep(case.sdc, ctrl, np.zeros((1, 4)), params={"m": [1.0, 2.0]}, **kw)
    with pytest.raises(ValueError, match=r"t_final 0.001 is shorter than one sample"):
        sweep(case.sdc, ctrl, np.zeros((1, 4)), t_final=1e-3, dt=0.01)


def test_unbatchable_controller_names_why_and_falls_back_only_when_asked(cp, controllers):
    case, cs = cp
    lqr = controllers["lqr"]
    law = sk.FeedbackLaw(lambda x: -lqr.K @ x, 4, 1, saturation=12.0)
    X0 = _states()[:2]
    kw = dict(t_final=T_FINAL, dt=DT, progress=False, weights=(Q_CP, 1.0))
    with pytest.raises(TypeError, match=r"FeedbackLaw is not one of LQR, SDRE, METSDRE.*"
                                        r"fallback=True"):
        sweep(case.sdc, law, X0, **kw)
    with pytest.raises(TypeError, match=r"SDRE in mode '\w+': the model is not compiled"):
        sweep(case.sdc, sk.SDRE(case.sdc, Q_CP, 1.0), X0, **kw)
    with pytest.raises(TypeError, match="SDRE in mode 'fixed-point'"):
        sweep(case.sdc, sk.SDRE(cs, Q_CP, 1.0, dt=0.02, solver="fixed-point"), X0, **kw)
    with pytest.warns(RuntimeWarning, match="per-trajectory loop"):
        slow = sweep(case.sdc, law, X0, fallback=True, **kw)
    fast = sweep(case.sdc, lqr, X0, **kw)
    assert list(slow.status.values) == list(fast.status.values)
    np.testing.assert_allclose(slow.final_state.values, fast.final_state.values, atol=1e-9)
    np.testing.assert_allclose(slow.settling_time.values, fast.settling_time.values)


def test_unreachable_scheduler_fails_fast_and_leaves_no_store(cp, controllers, tmp_path):
    pytest.importorskip("distributed")
    case, _ = cp
    out = tmp_path / "never.zarr"
    with pytest.raises(ConnectionError, match=r"could not reach the Dask scheduler at "
                                              r"'tcp://127.0.0.1:9'.*nothing was computed"):
        sweep(case.sdc, controllers["lqr"], np.zeros((2, 4)), t_final=1.0, dt=DT,
              client="tcp://127.0.0.1:9", connect_timeout=1.0, out=out, progress=False)
    assert not out.exists()


# -- the Zarr store --------------------------------------------------------------------------
def test_store_resumes_after_an_interruption(cp, controllers, tmp_path, monkeypatch):
    import importlib

    sweep_module = importlib.import_module("sdrekit.sim.sweep")  # the module, not the function
    case, _ = cp
    X0 = np.random.default_rng(5).uniform([-0.1, 0, -0.3, -0.5], [0.1, 0, 0.3, 0.5], (10, 4))
    kw = dict(t_final=T_FINAL, dt=DT, chunk_size=3, progress=False)
    ctrl = controllers["sdre-dare"]
    whole = sweep(case.sdc, ctrl, X0, **kw)
    out = tmp_path / "roa.zarr"
    real, calls = sweep_module._done, []

    def interrupted(results, store, bar, a, b, res):
        if len(calls) == 2:
            raise KeyboardInterrupt
        calls.append((a, b))
        real(results, store, bar, a, b, res)

    monkeypatch.setattr(sweep_module, "_done", interrupted)
    with pytest.raises(KeyboardInterrupt):
        sweep(case.sdc, ctrl, X0, out=out, **kw)
    monkeypatch.setattr(sweep_module, "_done", real)
    import xarray as xr

    partial = xr.open_zarr(out, consolidated=False)
    assert int(partial.done.sum()) == 6
    resumed = sweep(case.sdc, ctrl, X0, out=out, **kw)
    for var in whole.data_vars:
        np.testing.assert_array_equal(whole[var].values, resumed[var].values)
    np.testing.assert_array_equal(whole.initial_state.values, resumed.initial_state.values)
    # a finished store answers without computing again
    monkeypatch.setattr(sweep_module, "_done", interrupted)
    calls[:] = [(0, 0), (0, 0)]
    again = sweep(case.sdc, ctrl, X0, out=out, **kw)
    np.testing.assert_array_equal(again.cost.values, whole.cost.values)


def test_store_refuses_other_arguments(cp, controllers, tmp_path):
    case, _ = cp
    X0 = np.zeros((2, 4))
    out = tmp_path / "s.zarr"
    sweep(case.sdc, controllers["lqr"], X0, t_final=0.5, dt=DT, out=out, progress=False)
    with pytest.raises(ValueError, match=r"different arguments \(t_final: stored 0.5, now 1.0\)"
                                         ".*refusing to mix"):
        sweep(case.sdc, controllers["lqr"], X0, t_final=1.0, dt=DT, out=out, progress=False)
    with pytest.raises(ValueError, match="controller: stored 'lqr', now 'sdre'"):
        sweep(case.sdc, controllers["sdre-dare"], X0, t_final=0.5, dt=DT, out=out,
              progress=False)
    with pytest.raises(ValueError, match="initial states, parameter samples"):
        sweep(case.sdc, controllers["lqr"], X0 + 0.01, t_final=0.5, dt=DT, out=out,
              progress=False)


# -- regions of attraction and the best blend ------------------------------------------------
def test_region_of_attraction_grid_and_figure(cp, controllers):
    case, _ = cp
    phi = np.radians([-20.0, 0.0, 20.0])
    w = np.array([-1.0, 0.0, 1.0, 2.0])
    roa = sk.analysis.region_of_attraction(
        case.sdc, controllers["lqr"], {"phi": phi, "w": w}, fixed={"x": 0.05}, t_final=4.0,
        dt=0.01, band={"phi": 0.01, "w": 0.05}, bounds={"phi": np.pi / 2}, progress=False)
    assert roa.data.converged.dims == ("phi", "w") and roa.data.converged.shape == (3, 4)
    start = roa.data.initial_state.sel(phi=phi[2], w=2.0).values
    np.testing.assert_array_equal(start, [0.05, 0.0, phi[2], 2.0])
    # the grid point equals the same start swept alone
    one = sweep(case.sdc, controllers["lqr"], [start], t_final=4.0, dt=0.01,
                band={"phi": 0.01, "w": 0.05}, bounds={"phi": np.pi / 2}, progress=False)
    assert roa.data.status.sel(phi=phi[2], w=2.0).item() == one.status.item()
    assert bool(roa.data.converged.sel(phi=0.0, w=0.0))
    assert not roa.data.converged.sel(phi=phi[2], w=2.0)  # leaning and falling further
    fig = roa.figure(scale={"phi": 180 / np.pi})
    assert fig.axes[0].get_xlabel().startswith("phi")
    with pytest.raises(ValueError, match=r"grid: unknown state 'phidot'"):
        sk.analysis.region_of_attraction(case.sdc, controllers["lqr"], {"phidot": w},
                                         t_final=1.0, dt=0.01)
    with pytest.raises(ValueError, match=r"both in grid and fixed"):
        sk.analysis.region_of_attraction(case.sdc, controllers["lqr"], {"w": w},
                                         fixed={"w": 0.0}, t_final=1.0, dt=0.01)


def test_simplex_lattice():
    L = sk.analysis.simplex_lattice(3, 4)
    assert L.shape == (15, 3)  # C(4 + 2, 2)
    np.testing.assert_allclose(L.sum(axis=1), 1.0)
    assert L.min() >= 0


def test_best_blend_on_erdem_prefers_the_optimal_a3(erdem_case):
    # Q = 2 I, R = 0.5: A3's SDRE is the HJB optimum (J / V = 1), thesis §4.2; A2 is close
    region = {"x1": [-1.5, 1.0, 2.0], "x2": [-1.0, 1.5, 2.0]}
    found = sk.analysis.best_blend([erdem_case["A2"], erdem_case["A3"]], region,
                                   Q=2 * np.eye(2), R=0.5, t_final=12.0, dt=0.01, divisions=4,
                                   optimal_cost=erdem_case.optimal_cost, band=1e-3, dwell=0.1)
    np.testing.assert_allclose(found.best_alpha, [0.0, 1.0])
    assert found.failed.max() == 0
    assert found.scores[0] == pytest.approx(1.0, abs=1e-3)  # alpha = (0, 1) is the first row
    assert np.all(np.diff(found.scores) > 0)  # monotone away from A3 on this region
    np.testing.assert_allclose(found.best.A(np.array([2.0, 2.0])),
                               erdem_case["A3"].A(np.array([2.0, 2.0])))
    headers, rows = found.table()
    assert headers[-2] == "mean J / V" and rows[0][1] == 1.0


def test_cli_sweep_writes_the_store_and_the_map(tmp_path):
    from typer.testing import CliRunner

    from sdrekit.cli import app

    out = tmp_path / "roa.zarr"
    args = ["sweep", "cartpole", "--controller", "lqr", "--grid", "phi=-20:20:3:deg", "--grid",
            "w=-1:1:3", "--t-final", "2", "--dt", "0.01", "--bound", "phi=1.5708",
            "--out", str(out)]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    assert "9 trajectories" in result.output and (tmp_path / "roa.png").exists()
    import xarray as xr

    ds = xr.open_zarr(out, consolidated=False)
    assert bool(ds.done.all()) and ds.attrs["controller"] == "lqr"
    bad = CliRunner().invoke(app, [*args[:5], "phidot=-3:3:5", *args[6:]])
    assert bad.exit_code == 2 and "unknown state 'phidot'" in bad.output
    no_c = CliRunner().invoke(app, [*args, "--generated", "float"])
    assert no_c.exit_code == 2 and "an LQR has no Riccati step" in no_c.output


@pytest.mark.slow
def test_cli_sweep_of_the_generated_float_controller(tmp_path):
    from typer.testing import CliRunner

    from sdrekit.cli import app

    out = tmp_path / "roa.zarr"
    result = CliRunner().invoke(app, [
        "sweep", "cartpole", "--grid", "phi=-20:20:3:deg", "--grid", "w=-1:1:3", "--t-final",
        "2", "--dt", "0.01", "--generated", "float", "--out", str(out)])
    assert result.exit_code == 0, result.output
    import xarray as xr

    assert xr.open_zarr(out, consolidated=False).attrs["controller"] == "c-float"
    assert (tmp_path / "roa_c_float" / "README.md").exists()


def test_rank_parametrizations_on_the_sweep_engine(erdem_case):
    # thesis §3.3.1 / §4.2 with Q = 2 I, R = 0.5: A3 is the optimum, A1 fails at (2, 2)
    x0s = [(2.0, 2.0), (1.0, -1.5)]
    swept = sk.rank_parametrizations([erdem_case[k] for k in ("A1", "A2", "A3")], Q=2 * np.eye(2),
                                     R=0.5, initial_states=x0s, t_final=10.0, dt=0.01,
                                     optimal_cost=erdem_case.optimal_cost, num=3, engine="sweep")
    assert swept.names == ["A3", "A2", "A1"]
    assert swept["A1"].failures and "failed" in swept["A1"].failures[0]
    a3 = erdem_case["A3"].compiled()
    for x0, cost in zip(x0s, swept["A3"].costs, strict=True):
        traj = sk.simulate(a3, sk.SDRE(a3, 2 * np.eye(2), 0.5), x0, 10.0, dt=0.01,
                           integrator="rk4")
        assert cost == pytest.approx(traj.cost(2 * np.eye(2), 0.5), rel=1e-9)
    with pytest.raises(ValueError, match="engine='sweep' runs sampled-data loops: pass dt"):
        sk.rank_parametrizations([erdem_case["A2"]], Q=np.eye(2), R=1.0, initial_states=x0s,
                                 engine="sweep")


def test_declined_steps_are_solved_exactly_as_in_simulate(cp):
    # no Newton iteration allowed: the compiled path declines, every step is then
    # solved by Schur and seeds the warm start, in the sweep as in the controller
    from sdrekit._jit.layout import I_MAXITER

    case, cs = cp
    ctrl = sk.SDRE(cs, Q_CP, 1.0, saturation=12.0)
    ctrl.fused.iws[I_MAXITER] = 0
    X0 = _states()[:3]
    ds = sweep(case.sdc, ctrl, X0, t_final=0.5, dt=DT, band=None, progress=False)
    declined = 0
    for i, x0 in enumerate(X0):
        traj = sk.simulate(case.sdc, ctrl, x0, 0.5, dt=DT, integrator="rk4")
        declined += sum(info.path == "schur" for info in traj.info)
        np.testing.assert_allclose(ds.final_state.values[i], traj.x[-1], atol=1e-9)
        assert ds.max_abs_u.values[i, 0] == pytest.approx(np.max(np.abs(traj.u)), abs=1e-9)
    assert declined > 0 and ds.failures.sum() == 0


@settings(max_examples=3, deadline=None)
@given(perm_seed=st.integers(0, 2**16), chunk=st.integers(1, 7))
def test_trajectories_are_independent_of_order_and_chunking(perm_seed, chunk):
    # each row is its own closed loop: permuting the rows permutes the results, bit for bit
    case = sk.systems.cartpole()
    cs = case.sdc.compiled()
    ctrl = sk.METSDRE(sk.SDRE(cs, Q_CP, 1.0, saturation=12.0), zone=case.linear_zone(4.0))
    X0 = np.random.default_rng(2).uniform(-0.3, 0.3, (7, 4))
    perm = np.random.default_rng(perm_seed).permutation(7)
    kw = dict(t_final=0.2, dt=0.01, progress=False)
    a = sweep(case.sdc, ctrl, X0, chunk_size=7, **kw)
    b = sweep(case.sdc, ctrl, X0[perm], chunk_size=chunk, **kw)
    for var in ("final_state", "cost", "status", "max_abs_u", "zone_fraction"):
        np.testing.assert_array_equal(a[var].values[perm], b[var].values)


def test_sample_parameters():
    from scipy import stats

    p = sample_parameters({"m": ("uniform", 1.0, 2.0), "L": ("lognormal", 0.3, 0.0),
                           "k": stats.norm(5.0, 0.1), "c": ("normal", 1.0, 0.0)}, 500, seed=3)
    assert p["m"].min() >= 1.0 and p["m"].max() < 2.0 and abs(p["m"].mean() - 1.5) < 0.05
    np.testing.assert_array_equal(p["L"], 0.3)      # sigma = 0: the median itself
    np.testing.assert_array_equal(p["c"], 1.0)
    assert abs(p["k"].mean() - 5.0) < 0.02
    with pytest.raises(ValueError, match=r"distributions\['m'\]: low 2.0 must be below high 1.0"):
        sample_parameters({"m": ("uniform", 2.0, 1.0)}, 3, seed=0)
    with pytest.raises(ValueError, match=r"distributions\['m'\] must be one of"):
        sample_parameters({"m": ("beta", 2.0, 1.0)}, 3, seed=0)
    with pytest.raises(ValueError, match="size must be a positive integer"):
        sample_parameters({"m": ("uniform", 0.0, 1.0)}, 0, seed=0)


def test_a_setpoint_sdre_is_not_batched(cp):
    # a setpoint SDRE acts on the error dynamics: the batched kernel's law would be wrong
    case, cs = cp
    servo = sk.SDRE(cs, Q_CP, 1.0, x_ref=[0.1, 0.0, 0.0, 0.0])
    with pytest.raises(TypeError, match=r"SetpointSDRE is not one of LQR, SDRE, METSDRE"):
        sweep(case.sdc, servo, np.zeros((1, 4)), t_final=0.1, dt=DT)


def test_inverse_gramian_weight_equals_simulate(erdem_case):
    # thesis (4.9): A2 with Q = (A'A)^-1, R = 1, the weight computed inside the fused step
    a2 = erdem_case["A2"].compiled()
    ctrl = sk.SDRE(a2, sk.InverseGramian(), 1.0)
    assert ctrl.mode == "fused"
    X0 = np.array([[2.0, 2.0], [-1.0, 0.5]])
    ds = sweep(a2, ctrl, X0, t_final=2.0, dt=0.01, band=None, weights=(np.eye(2), 1.0),
               progress=False)
    for i, x0 in enumerate(X0):
        traj = sk.simulate(a2, ctrl, x0, 2.0, dt=0.01, integrator="rk4")
        np.testing.assert_allclose(ds.final_state.values[i], traj.x[-1], atol=1e-9)
        assert ds.cost.values[i] == pytest.approx(traj.cost(np.eye(2), 1.0), rel=1e-9)


@pytest.mark.parametrize("width, dtype", [(1, np.float64), (12, np.int64), (442, np.float64)])
def test_workspace_rows_start_on_their_own_cache_line(width, dtype):
    from sdrekit.sim.batch_loop import cache_rows

    W = cache_rows(5, width, dtype)
    assert W.shape[0] == 5 and W.shape[1] >= width and W.flags.c_contiguous
    assert not W.any() and W.dtype == dtype
    assert all(W[i].ctypes.data % 64 == 0 for i in range(5))

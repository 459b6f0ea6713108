"""sk.sweep on a real Dask cluster: two local worker processes give the local results."""

import shutil

import numpy as np
import pytest

import sdrekit as sk
from sdrekit.sim import sweep

distributed = pytest.importorskip("distributed")
pytest.importorskip("xarray")


@pytest.mark.slow
def test_two_worker_processes_equal_the_local_backend(tmp_path):
    case = sk.systems.cartpole()
    cs = case.sdc.compiled()
    Q = np.diag([1e3, 1.0, 5e3, 1e2])
    ctrl = sk.METSDRE(sk.SDRE(cs, Q, 1.0, dt=0.02, discretization="euler", saturation=12.0),
                      zone=case.linear_zone(4.0))
    c_ctrl = None
    if shutil.which("gcc"):
        from sdrekit.codegen import CController, generate_c

        c_ctrl = CController(generate_c(ctrl, tmp_path / "c", prefix="cp_met"))
    X0 = np.random.default_rng(11).uniform([-0.1, -0.1, -0.35, -1.0], [0.1, 0.1, 0.35, 1.0],
                                           (24, 4))
    kw = dict(t_final=2.0, dt=0.005, bounds={"phi": np.pi / 2}, band={"phi": 0.01, "w": 0.05},
              progress=False)
    local = sweep(case.sdc, ctrl, X0, **kw)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        remote = sweep(case.sdc, ctrl, X0, client=client, chunk_size=5,
                       out=tmp_path / "d.zarr", **kw)
        by_address = sweep(case.sdc, ctrl, X0[:6], client=cluster.scheduler_address,
                           chunk_size=2, **kw)
        with distributed.get_task_stream(client) as tasks:   # default chunking: balanced
            balanced = sweep(case.sdc, ctrl, X0, client=client, **kw)
        if c_ctrl is not None:   # a generated C controller: each worker builds its step
            c_local = sweep(case.sdc, c_ctrl, X0, **kw)
            c_remote = sweep(case.sdc, c_ctrl, X0, client=client, chunk_size=5, **kw)
    # a pilot task of 2 trajectories per worker thread, then the other 20 in tasks of at most a
    # quarter of an even share per thread (3 trajectories: 7 tasks), on both workers
    assert len(tasks.data) == 2 + 7 and len({t["worker"] for t in tasks.data}) == 2
    assert set(local.status.values) >= {"converged", "outside"}
    for var in local.data_vars:
        np.testing.assert_array_equal(local[var].values, remote[var].values)
        np.testing.assert_array_equal(local[var].values[:6], by_address[var].values)
        np.testing.assert_array_equal(local[var].values, balanced[var].values)
        if c_ctrl is not None:
            np.testing.assert_array_equal(c_local[var].values, c_remote[var].values)

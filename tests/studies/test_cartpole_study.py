"""The cart-pole study (thesis §4.3, Table 4.3) on the nonlinear plant, in its fast mode."""

import numpy as np
import pytest

from sdrekit.studies import cartpole as study
from sdrekit.studies import run_study


@pytest.fixture(scope="module")
def ctrls():
    return study.controllers(horizon=10)


def test_every_controller_balances_the_nonlinear_plant_from_6_degrees(ctrls):
    # thesis §4.3, figs 4.9-4.11: from 6 deg and 0 cm all controllers balance
    loop = study.Loop(t_final=5.0)
    for name, ctrl in ctrls.items():
        traj = study.closed_loop(ctrl, 6.0, loop, label=name)
        assert study.stabilized(traj), name
        assert np.max(np.abs(traj.u)) <= study.U_MAX
        assert traj.extras["estimates"].shape == traj.x.shape
        assert np.max(np.abs(traj.extras["estimates"][:, 2] - traj.x[:, 2])) < np.radians(0.1)


def test_the_input_bound_limits_every_controller(ctrls):
    bound = study.recoverable_angle()
    assert bound == pytest.approx(11.84, abs=0.01)
    assert study.recoverable_angle(6.0) == pytest.approx(bound / 2)
    lost = study.closed_loop(ctrls["LQR"], 13.0, study.Loop(t_final=4.0))
    assert not study.stabilized(lost)
    lo, hi, outcome = study.threshold(ctrls["LQR"], study.Loop(t_final=6.0),
                                      grid=(6.0, 10.0, 14.0), resolution=1.0)
    assert 10.0 <= lo < bound < 14.0 and hi - lo <= 1.0 and outcome[6.0]


def test_timing_table_times_every_task_on_the_same_samples(ctrls):
    times, reference = study.timing_table(ctrls, study.Loop(t_final=1.0), repeat=1)
    assert set(times) == {"Kalman filter", *study.NAMES}
    for tt in times.values():
        assert tt.samples.shape == (len(reference.t),)
        assert 0 < tt.best <= tt.median <= tt.worst


def test_fast_study_writes_its_report(tmp_path):
    report = run_study("cartpole", tmp_path, fast=True)
    text = (tmp_path / "cartpole" / "report.md").read_text()
    ok, total = report.passed
    assert total == 3 and ok == total
    for row in ("| LQR |", "| MPC |", "| SDRE (fixed point) |", "| MET-SDRE |", "Table 4.3",
                "not stabilizable"):
        assert row in text
    assert len(report.figures) >= 9 and all(p.exists() for p in report.figures)

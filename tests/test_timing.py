"""Per-task timing replay (sdrekit.sim.timing): what is called, in which order; no timed asserts."""

import numpy as np
import pytest

from sdrekit.controllers import FeedbackLaw
from sdrekit.sim.timing import time_task


class _Recorder:
    """An observer that returns its measurement padded with the previous input."""

    def __init__(self):
        self.calls, self.resets = [], 0

    def reset(self):
        self.resets += 1

    def step(self, y, u):
        self.calls.append((float(y[0]), float(u[0])))
        return np.array([y[0], u[0]])


def test_controller_sees_the_states_in_order_primed_once_per_replay():
    seen = []
    law = FeedbackLaw(lambda x: seen.append(float(x[0])) or 0.0, n=2)
    states = np.array([[1.0, 0.0], [2.0, 0.0], [3.0, 0.0]])
    times = time_task(law, states, repeat=2)
    assert seen == [1.0, 1.0, 2.0, 3.0] * 2
    assert times.samples.shape == (3,) and np.all(times.samples > 0)
    assert times.best <= times.median <= times.worst
    seen.clear()
    time_task(law, states, repeat=1, prime=False)
    assert seen == [1.0, 2.0, 3.0]


def test_observer_replays_recorded_measurements_and_previous_inputs():
    observer = _Recorder()
    law = FeedbackLaw(lambda x: 0.0, n=2)
    y = np.array([[10.0], [20.0], [30.0]])
    u = np.array([[1.0], [2.0], [3.0]])
    time_task(law, measurements=y, inputs=u, observer=observer, repeat=1, prime=False)
    assert observer.calls == [(10.0, 0.0), (20.0, 1.0), (30.0, 2.0)]
    observer.calls.clear()
    time_task(None, measurements=y, inputs=u, observer=observer, repeat=2)
    assert len(observer.calls) == 6 and observer.resets >= 3


def test_bad_arguments():
    law = FeedbackLaw(lambda x: 0.0, n=1)
    with pytest.raises(ValueError, match="repeat must be at least 1"):
        time_task(law, [[0.0]], repeat=0)
    with pytest.raises(ValueError, match="give a controller, an observer or both"):
        time_task(None, [[0.0]])
    with pytest.raises(ValueError, match="states is required"):
        time_task(law)
    with pytest.raises(ValueError, match="needs the recorded measurements and inputs"):
        time_task(law, observer=_Recorder())
    with pytest.raises(ValueError, match="the trajectory is empty"):
        time_task(law, np.zeros((0, 1)))

"""Per-call timing of a control task replayed on a recorded trajectory (thesis Table 4.3).

Every controller is timed on the same sequence of states (or measurements), in order, so warm
starts behave as in the closed loop. Times are machine- and load-dependent: compare them as
ratios to a baseline timed in the same process, never against fixed numbers.
"""

from __future__ import annotations

import gc
import time
from dataclasses import dataclass

import numpy as np

__all__ = ["TaskTimes", "time_task"]


@dataclass(frozen=True)
class TaskTimes:
    """Seconds per control task, one entry per replayed sample.

    Attributes
    ----------
    samples : (N,) array
        Each sample's time, the minimum over the repetitions (which removes most scheduling
        noise but keeps what is intrinsic to the step, e.g. a longer Riccati solve).
    label : str
    """

    samples: np.ndarray
    label: str = ""

    @property
    def best(self) -> float:
        return float(np.min(self.samples))

    @property
    def median(self) -> float:
        return float(np.median(self.samples))

    @property
    def worst(self) -> float:
        return float(np.max(self.samples))

    def ms(self) -> tuple[float, float, float]:
        """``(best, median, worst)`` in milliseconds."""
        return 1e3 * self.best, 1e3 * self.median, 1e3 * self.worst


def time_task(controller, states=None, *, measurements=None, inputs=None, observer=None,
              repeat: int = 3, prime: bool = True, label: str = "") -> TaskTimes:
    """Time ``controller`` (and ``observer``) at each sample of a recorded trajectory.

    Parameters
    ----------
    controller : Controller or None
        Reset before each repetition; ``None`` times the observer alone.
    states : (N, n) array, optional
        The states the controller sees (e.g. ``Trajectory.extras["estimates"]``). Without an
        observer this is required.
    measurements, inputs : (N, p) and (N, m) arrays, optional (with ``observer``)
        The task is then ``x_hat = observer.step(y[k], u[k-1])`` followed by
        ``controller(x_hat)``, with the recorded inputs (zero before the first), so that every
        controller sees the same estimates.
    observer : object with ``step(y, u)`` and ``reset()``, optional
    repeat : int
        Replays; each sample keeps its fastest.
    prime : bool
        Call the controller once on the first state before timing, as Appendix A runs its
        initial 100 Riccati iterations before the control loop.

    Returns
    -------
    TaskTimes
    """
    if repeat < 1:
        raise ValueError(f"repeat must be at least 1, got {repeat}")
    if controller is None and observer is None:
        raise ValueError("nothing to time: give a controller, an observer or both")
    if observer is None:
        if states is None:
            raise ValueError("states is required without an observer")
        states = np.asarray(states, dtype=float)
        count = states.shape[0]
    else:
        if measurements is None or inputs is None:
            raise ValueError("an observer needs the recorded measurements and inputs")
        measurements = np.asarray(measurements, dtype=float)
        inputs = np.asarray(inputs, dtype=float).reshape(len(measurements), -1)
        count = measurements.shape[0]
        previous = np.vstack([np.zeros((1, inputs.shape[1])), inputs[:-1]])
    if count < 1:
        raise ValueError("nothing to time: the trajectory is empty")
    best = np.full(count, np.inf)
    clock = time.perf_counter
    enabled = gc.isenabled()
    gc.disable()
    try:
        for _ in range(repeat):
            if controller is not None:
                controller.reset()
            if observer is not None:
                observer.reset()
            if prime and controller is not None:
                if observer is None:
                    controller(states[0])
                else:
                    controller(observer.step(measurements[0], previous[0]))
                    observer.reset()
            for k in range(count):
                start = clock()
                if observer is None:
                    controller(states[k])
                elif controller is None:
                    observer.step(measurements[k], previous[k])
                else:
                    controller(observer.step(measurements[k], previous[k]))
                best[k] = min(best[k], clock() - start)
    finally:
        if enabled:
            gc.enable()
    return TaskTimes(best, label)

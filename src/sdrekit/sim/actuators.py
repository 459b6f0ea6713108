"""Actuator nonlinearities for the ``actuator`` hook of :func:`~sdrekit.simulate`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["DeadZone"]


@dataclass(frozen=True)
class DeadZone:
    """A motor dead zone: no output while ``|u| < width``.

    Parameters
    ----------
    width : float
        Half-width of the dead band (thesis §4.3: about 4 V for the cart's motors).
    shifted : bool
        ``False`` (default): ``u`` passes unchanged once ``|u| >= width`` (a threshold, as for a
        motor that starts only above a voltage). ``True``: the classic shifted dead zone
        ``u - width sign(u)`` outside the band (the form sketched in Appendix A's code).
    """

    width: float
    shifted: bool = False

    def __post_init__(self):
        if not self.width >= 0:
            raise ValueError(f"width must be non-negative, got {self.width}")

    def __call__(self, u) -> np.ndarray:
        u = np.atleast_1d(np.asarray(u, dtype=float))
        inside = np.abs(u) < self.width
        out = u - self.width * np.sign(u) if self.shifted else u.copy()
        out[inside] = 0.0
        return out

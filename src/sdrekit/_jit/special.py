"""The removable-singularity functions of :mod:`sdrekit.model.singular` for compiled code:
the same Taylor series below ``|a| < 1e-4``, so values equal the limit with no approximation
zone (and agree with the NumPy backend to rounding)."""

from __future__ import annotations

import math

from .options import leaf

_SERIES_BELOW = 1e-4


@leaf
def sinc(a):
    if abs(a) < _SERIES_BELOW:
        return 1.0 - a * a / 6.0 + a**4 / 120.0
    return math.sin(a) / a


@leaf
def sinhc(a):
    if abs(a) < _SERIES_BELOW:
        return 1.0 + a * a / 6.0 + a**4 / 120.0
    return math.sinh(a) / a


@leaf
def tanc(a):
    if abs(a) < _SERIES_BELOW:
        return 1.0 + a * a / 3.0 + 2.0 * a**4 / 15.0
    return math.tan(a) / a


@leaf
def exprel(a):
    if abs(a) < _SERIES_BELOW:
        return 1.0 + a / 2.0 + a * a / 6.0 + a**3 / 24.0
    return math.expm1(a) / a


@leaf
def log1pc(a):
    if abs(a) < _SERIES_BELOW:
        return 1.0 - a / 2.0 + a * a / 3.0 - a**3 / 4.0
    return math.log1p(a) / a

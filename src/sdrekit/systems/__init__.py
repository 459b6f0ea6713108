"""The thesis's case studies, each a :class:`CaseStudy` with ``.system`` and ``.sdc``."""

from ._case import CaseStudy
from .double_pendulum import DoublePendulumCase, double_pendulum
from .erdem import ErdemCase, erdem

__all__ = ["CaseStudy", "ErdemCase", "erdem", "DoublePendulumCase", "double_pendulum"]

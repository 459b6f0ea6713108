"""The thesis's case studies, each a :class:`CaseStudy` with ``.system`` and ``.sdc``."""

from ._case import CaseStudy
from .cartpole import CartPoleCase, cartpole
from .erdem import ErdemCase, erdem

__all__ = ["CartPoleCase", "CaseStudy", "ErdemCase", "cartpole", "erdem"]

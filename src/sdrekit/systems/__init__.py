"""The thesis's case studies, each a :class:`CaseStudy` with ``.system`` and ``.sdc``."""

from ._case import CaseStudy
from .cartpole import CartPoleCase, cartpole
from .double_pendulum import DoublePendulumCase, double_pendulum
from .erdem import ErdemCase, erdem
from .load_cell import LoadCellCase, load_cell
from .vibratory_feeder import BangOff, FeederCase, vibratory_feeder

__all__ = ["BangOff", "CartPoleCase", "CaseStudy", "DoublePendulumCase", "ErdemCase",
           "FeederCase", "LoadCellCase", "cartpole", "double_pendulum", "erdem", "load_cell",
           "vibratory_feeder"]

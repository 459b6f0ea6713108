"""Controllers sharing one protocol: ``ctrl(x) -> u``, ``ctrl.gain(x) -> (K, S, E)``."""

from .base import Controller, StepInfo
from .laws import FeedbackLaw
from .lqr import LQR
from .met_sdre import METSDRE
from .sdre import SDRE
from .weights import InverseGramian

__all__ = ["LQR", "METSDRE", "SDRE", "Controller", "FeedbackLaw", "InverseGramian", "StepInfo"]

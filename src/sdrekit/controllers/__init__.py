"""Controllers sharing one protocol: ``ctrl(x) -> u``, ``ctrl.gain(x) -> (K, S, E)``."""

from .base import Controller, StepInfo
from .laws import FeedbackLaw
from .lqr import LQR
from .sdre import SDRE
from .weights import InverseGramian

__all__ = ["Controller", "StepInfo", "LQR", "SDRE", "FeedbackLaw", "InverseGramian"]

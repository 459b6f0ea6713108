"""sdrekit: State-Dependent Riccati Equation control and SDC filtering, verified end to end."""

from . import codegen, estimation, riccati
from .controllers import LQR, SDRE, Controller, FeedbackLaw, InverseGramian, StepInfo
from .exceptions import ModelError, RiccatiError, SDCMismatchError
from .model import SDC, NumericSDC, System
from .model.discretize import discretize
from .riccati import dlqr, lqr
from .sim import Trajectory, simulate

__all__ = [
    "System", "SDC", "NumericSDC", "discretize",
    "riccati", "lqr", "dlqr", "estimation", "codegen",
    "Controller", "StepInfo", "LQR", "SDRE", "FeedbackLaw", "InverseGramian",
    "simulate", "Trajectory",
    "ModelError", "SDCMismatchError", "RiccatiError",
]
__version__ = "0.1.0"

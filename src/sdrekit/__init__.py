"""sdrekit: State-Dependent Riccati Equation control and SDC filtering, verified end to end."""

from . import analysis, riccati
from .analysis import rank_parametrizations
from .controllers import LQR, SDRE, Controller, FeedbackLaw, InverseGramian, StepInfo
from .exceptions import ModelError, RiccatiError, SDCMismatchError
from .model import SDC, NumericSDC, System
from .model.blend import blend
from .model.discretize import discretize
from .model.factorize import Candidate, ZeroSum, factorize
from .riccati import dlqr, lqr
from .sim import Trajectory, simulate

__all__ = [
    "System", "SDC", "NumericSDC", "discretize",
    "factorize", "Candidate", "ZeroSum", "blend", "rank_parametrizations", "analysis",
    "riccati", "lqr", "dlqr",
    "Controller", "StepInfo", "LQR", "SDRE", "FeedbackLaw", "InverseGramian",
    "simulate", "Trajectory",
    "ModelError", "SDCMismatchError", "RiccatiError",
]
__version__ = "0.1.0"

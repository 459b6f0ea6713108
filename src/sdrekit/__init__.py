"""sdrekit: State-Dependent Riccati Equation control and SDC filtering, verified end to end."""

from . import estimation, riccati, systems
from .controllers import LQR, METSDRE, MPC, SDRE, Controller, FeedbackLaw, InverseGramian, StepInfo
from .exceptions import ModelError, RiccatiError, SDCMismatchError
from .model import SDC, NumericSDC, System
from .model.discretize import discretize
from .riccati import dlqr, lqr
from .sim import Trajectory, simulate
from .sim.actuators import DeadZone

__all__ = [
    "LQR", "METSDRE", "MPC", "SDC", "SDRE",
    "Controller", "DeadZone", "FeedbackLaw", "InverseGramian", "ModelError", "NumericSDC",
    "RiccatiError", "SDCMismatchError", "StepInfo", "System", "Trajectory",
    "discretize", "dlqr", "estimation", "lqr", "riccati", "simulate", "systems",
]
__version__ = "0.1.0"

"""Closed-loop simulation and trajectories."""

from .simulate import simulate
from .trajectory import Trajectory

__all__ = ["simulate", "Trajectory"]

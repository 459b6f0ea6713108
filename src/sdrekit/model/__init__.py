"""Models: systems, SDC factorizations and their compiled numeric forms."""

from .compile import CompiledMatrix
from .sdc import SDC, NumericSDC
from .system import System

__all__ = ["System", "SDC", "NumericSDC", "CompiledMatrix"]

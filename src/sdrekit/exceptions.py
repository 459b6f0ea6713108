"""The few error types sdrekit raises."""

from numpy.linalg import LinAlgError

__all__ = ["ModelError", "SDCMismatchError", "RiccatiError", "ControllerError"]


class ModelError(ValueError):
    """A System or SDC definition is malformed (dimensions, symbols, affinity)."""


class SDCMismatchError(ModelError):
    """An SDC factorization does not reproduce the system: A(x) x != f(x) or C(x) x != h(x)."""


class RiccatiError(LinAlgError):
    """A Riccati equation has no stabilizing solution, or the solver failed to find it."""


class ControllerError(RuntimeError):
    """A controller cannot produce an input at a state under its failure policy (e.g. an MPC
    whose QP solver returned no usable solution)."""

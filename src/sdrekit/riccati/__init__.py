"""Riccati solvers: CARE and DARE (SciPy's Schur method, validated), the fixed-point DARE
recursion of thesis (4.7), and LQR design."""

from ._checks import residual
from .design import dlqr, lqr
from .fixed_point import FixedPointInfo, dare_fixed_point
from .schur import care, dare

__all__ = ["care", "dare", "dare_fixed_point", "FixedPointInfo", "lqr", "dlqr", "residual"]

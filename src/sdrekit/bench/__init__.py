"""Benchmarks of the compiled fast path (``sdrekit bench``); see :func:`run_bench`."""

from .suite import BenchResult, Row, Target, run_bench
from .table import render

__all__ = ["run_bench", "render", "BenchResult", "Row", "Target"]

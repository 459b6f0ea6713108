"""SymPy expressions of the states as C99: common subexpressions, exact removable singularities,
``double`` or ``float`` arithmetic."""

from __future__ import annotations

import sympy as sp
from sympy.codegen.ast import float32, float64, real
from sympy.printing.c import C99CodePrinter

from ..model.singular import desingularize

__all__ = ["CPrinter", "REMOVABLE_C", "matrix_code", "prepare"]

# name in the generated C -> (SymPy function name, C body for |a| >= the series threshold,
# Taylor series below it). The series are those of sdrekit.model.singular.NUMPY_FUNCTIONS, so
# C and Python agree to the last bits near 0 as well.
REMOVABLE_C = {
    "sdc_sinc": ("Sinc", "R_SIN(a) / a", "1 - a2 / 6 + a2 * a2 / 120",
                 "sin(a)/a"),
    "sdc_sinhc": ("Sinhc", "R_SINH(a) / a", "1 + a2 / 6 + a2 * a2 / 120",
                  "sinh(a)/a"),
    "sdc_tanc": ("Tanc", "R_TAN(a) / a", "1 + a2 / 3 + 2 * a2 * a2 / 15",
                 "tan(a)/a"),
    "sdc_exprel": ("Exprel", "R_EXPM1(a) / a", "1 + a / 2 + a2 / 6 + a2 * a / 24",
                   "(exp(a) - 1)/a"),
    "sdc_log1pc": ("Log1pc", "R_LOG1P(a) / a", "1 - a / 2 + a2 / 3 - a2 * a / 4",
                   "log(1 + a)/a"),
}
_BY_SYMPY = {sym: c for c, (sym, *_rest) in REMOVABLE_C.items()}
_MAX_MUL_POWER = 8


class CPrinter(C99CodePrinter):
    """C99 printer for one real type.

    Floats print as the shortest decimal that round-trips (``repr``), with an ``F`` suffix for
    ``float``; small integer powers print as products; ``Sinc`` and its relatives print as the
    generated ``sdc_sinc(...)`` helpers.
    """

    def __init__(self, real_type: str):
        if real_type not in ("double", "float"):
            raise ValueError(f"real must be 'double' or 'float', got {real_type!r}")
        self.real_type = real_type
        alias = float32 if real_type == "float" else float64
        super().__init__({"type_aliases": {real: alias}, "user_functions": dict(_BY_SYMPY)})

    def _print_Float(self, expr):
        text = repr(float(expr))
        if "e" not in text and "." not in text and "inf" not in text and "nan" not in text:
            text += ".0"
        return text + ("F" if self.real_type == "float" else "")

    def _print_Pow(self, expr):
        base, exp = expr.as_base_exp()
        if exp.is_Integer and 0 < abs(int(exp)) <= _MAX_MUL_POWER:
            factor = self.parenthesize(base, 100)  # atom or parenthesized
            product = "*".join([factor] * abs(int(exp)))
            if exp > 0:
                return product if int(exp) == 1 else f"({product})"
            one = "1.0F" if self.real_type == "float" else "1.0"
            return f"({one}/({product}))"
        return super()._print_Pow(expr)


def prepare(expr, states, substitutions: dict) -> sp.Expr:
    """Desingularize ``expr`` in ``states`` (as :class:`~sdrekit.model.compile.CompiledMatrix`
    does), then substitute parameter values."""
    safe = desingularize(sp.sympify(expr), states)
    return safe.subs(substitutions) if substitutions else safe


def matrix_code(blocks: list[tuple[str, sp.Matrix]], states, printer: CPrinter,
                *, indent: str = "    ") -> tuple[list[str], set[str], int]:
    """C statements assigning the row-major entries of several matrices, sharing common
    subexpressions.

    Parameters
    ----------
    blocks : list of ``(c_array_name, matrix)``
        E.g. ``[("A", A), ("B", B)]``; the expressions are already prepared.
    states : sequence of sympy.Symbol
        Printed as ``x[i]``.

    Returns
    -------
    lines : list of str
    helpers : set of str
        The ``sdc_*`` helpers the code calls.
    ops : int
        Arithmetic operations and function calls in the code (SymPy ``count_ops``).
    """
    to_x = {s: sp.Symbol(f"x[{i}]") for i, s in enumerate(states)}
    exprs = []
    for _name, mat in blocks:
        exprs.extend(sp.sympify(e).subs(to_x) for e in mat)
    temps = sp.numbered_symbols("t")
    replacements, reduced = sp.cse(exprs, symbols=temps, optimizations="basic")
    lines = []
    helpers: set[str] = set()
    ops = sum(int(sp.count_ops(e)) for _s, e in replacements) + sum(
        int(sp.count_ops(e)) for e in reduced)

    def emit(e) -> str:
        for f in e.atoms(sp.Function):
            name = _BY_SYMPY.get(type(f).__name__)
            if name:
                helpers.add(name)
        return printer.doprint(e)

    for sym, e in replacements:
        lines.append(f"{indent}const real {sym} = {emit(e)};")
    k = 0
    for name, mat in blocks:
        rows, cols = mat.shape
        for i in range(rows):
            for j in range(cols):
                value = emit(reduced[k]) if reduced[k] != 0 else "0"
                lines.append(f"{indent}{name}[{i * cols + j}] = {value};"
                             f"{'' if cols == 1 and rows == 1 else f'  /* ({i}, {j}) */'}")
                k += 1
    return lines, helpers, ops

"""Removable singularities evaluated at their exact limit.

``sin(a)/a`` and its relatives are rewritten into functions (``Sinc``, ...) whose numeric
implementation switches to a Taylor series below ``|a| < 1e-4``; the truncated terms are below
1e-24 relative there, so the value equals the limit to machine precision with no approximation
zone. Rational functions of the states are cancelled first, so ``(x1**2 - x2**2)/(x1 - x2)``
becomes ``x1 + x2``.
"""

from __future__ import annotations

import numpy as np
import sympy as sp

__all__ = ["Sinc", "Sinhc", "Tanc", "Exprel", "Log1pc", "desingularize", "NUMPY_FUNCTIONS"]

_SERIES_BELOW = 1e-4


class _Removable(sp.Function):
    """A function ``F(a) = num(a)/a`` with a removable singularity at ``a = 0``."""

    nargs = 1
    limit_at_zero = sp.Integer(1)
    numerator: staticmethod  # a -> the numerator expression, set by each subclass

    @classmethod
    def eval(cls, a):
        if a.is_zero:
            return cls.limit_at_zero

    def _eval_rewrite_as_elementary(self, a, **kwargs):
        return self.numerator(a) / a

    def elementary(self):
        """The expression written with elementary functions (singular at 0)."""
        return self.numerator(self.args[0]) / self.args[0]

    def fdiff(self, argindex=1):
        return sp.diff(self.elementary(), self.args[0])

    def _eval_is_real(self):
        return self.args[0].is_real


class Sinc(_Removable):
    """``sin(a)/a``, equal to 1 at ``a = 0``."""

    numerator = staticmethod(sp.sin)


class Sinhc(_Removable):
    """``sinh(a)/a``, equal to 1 at ``a = 0``."""

    numerator = staticmethod(sp.sinh)


class Tanc(_Removable):
    """``tan(a)/a``, equal to 1 at ``a = 0``."""

    numerator = staticmethod(sp.tan)


class Exprel(_Removable):
    """``(exp(a) - 1)/a``, equal to 1 at ``a = 0``."""

    numerator = staticmethod(lambda a: sp.exp(a) - 1)


class Log1pc(_Removable):
    """``log(1 + a)/a``, equal to 1 at ``a = 0``."""

    numerator = staticmethod(lambda a: sp.log(1 + a))


def _series(num, series):
    def impl(a):
        a = np.asarray(a, dtype=float)
        small = np.abs(a) < _SERIES_BELOW
        safe = np.where(small, 1.0, a)
        out = np.where(small, series(a), num(safe) / safe)
        return out if out.ndim else float(out)

    return impl


NUMPY_FUNCTIONS = {
    "Sinc": _series(np.sin, lambda a: 1.0 - a * a / 6.0 + a**4 / 120.0),
    "Sinhc": _series(np.sinh, lambda a: 1.0 + a * a / 6.0 + a**4 / 120.0),
    "Tanc": _series(np.tan, lambda a: 1.0 + a * a / 3.0 + 2.0 * a**4 / 15.0),
    "Exprel": _series(np.expm1, lambda a: 1.0 + a / 2.0 + a * a / 6.0 + a**3 / 24.0),
    "Log1pc": _series(np.log1p, lambda a: 1.0 - a / 2.0 + a * a / 3.0 - a**3 / 4.0),
}
"""NumPy implementations used by :func:`sympy.lambdify` for the functions above."""


def _numerator_argument(base):
    """``(F, a)`` when ``base`` is the numerator of ``F(a) = base / a``, else ``None``."""
    if isinstance(base, sp.sin):
        return Sinc, base.args[0]
    if isinstance(base, sp.sinh):
        return Sinhc, base.args[0]
    if isinstance(base, sp.tan):
        return Tanc, base.args[0]
    if isinstance(base, sp.log):
        return Log1pc, sp.expand(base.args[0] - 1)
    if base.is_Add and len(base.args) == 2 and sp.Integer(-1) in base.args:
        other = base.args[0] if base.args[1] == -1 else base.args[1]
        if isinstance(other, sp.exp):
            return Exprel, other.args[0]
    return None


def _half_angle(expr):
    """Rewrite ``1 - cos(a)`` as ``2 sin(a/2)**2`` so that ``(1 - cos a)/a**2`` can pair."""
    def is_one_minus_cos(e):
        if not e.is_Add or len(e.args) != 2:
            return False
        terms = set(e.args)
        return any(isinstance(-t, sp.cos) and sp.Integer(1) in terms for t in terms) or any(
            isinstance(t, sp.cos) and sp.Integer(-1) in terms for t in terms)

    def rewrite(e):
        cos_term = next(t for t in e.args if isinstance(t, sp.cos) or isinstance(-t, sp.cos))
        sign = 1 if isinstance(-cos_term, sp.cos) else -1
        arg = (-cos_term if sign == 1 else cos_term).args[0]
        return sign * 2 * sp.sin(arg / 2) ** 2

    return expr.replace(is_one_minus_cos, rewrite)


def _pair_mul(expr: sp.Mul, states: set) -> sp.Expr:
    powers = {b: sp.sympify(e) for b, e in expr.as_powers_dict().items()}
    changed = True
    while changed:
        changed = False
        dens = [(b, -e) for b, e in powers.items() if e.is_Integer and e < 0]
        for base, exp_ in list(powers.items()):
            if not (exp_.is_Integer and exp_ > 0):
                continue
            match = _numerator_argument(base)
            if match is None:
                continue
            func, arg = match
            for den, k in dens:
                ratio = sp.cancel(arg / den)
                # F(a)/den = ratio * F(a)/a, exact whenever ratio = a/den is a polynomial in the
                # states (a constant, or e.g. x2 for sin(x1*x2)/x1)
                if ratio != 0 and (not (ratio.free_symbols & states)
                                   or ratio.is_polynomial(*states)):
                    j = min(int(exp_), int(k))
                    powers[base] = exp_ - j
                    powers[den] = -(k - j)
                    factor = ratio * func(arg)
                    powers[factor] = powers.get(factor, sp.Integer(0)) + j
                    changed = True
                    break
            if changed:
                break
    return sp.Mul(*[b**e for b, e in powers.items() if e != 0])


def desingularize(expr: sp.Expr, states) -> sp.Expr:
    """Rewrite ``expr`` so that its removable singularities evaluate at their exact limit.

    Parameters
    ----------
    expr : sympy expression
    states : sequence of sympy.Symbol
        Rational functions in these symbols are cancelled.
    """
    expr = sp.sympify(expr)
    if expr.free_symbols and expr.is_rational_function(*states):
        return sp.cancel(expr)
    expr = _half_angle(expr)

    state_set = set(states)

    def walk(e):
        if e.is_Atom:
            return e
        e = e.func(*[walk(a) for a in e.args])
        return _pair_mul(e, state_set) if e.is_Mul else e

    return walk(expr)

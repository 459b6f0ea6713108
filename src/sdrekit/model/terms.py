"""The additive terms of ``f_i(x)`` and the ways each can be written ``c(x) x_j`` (thesis §3.2).

Every term of a row is a product. Its factors that vanish at the origin are what a column of
``A(x)`` can be built from:

* a state ``x_j`` (rule 1, powers ``x^n = x^(n-1) x``, and rule 2, the choice of factor in a
  product of states);
* ``sin(a)``, ``sinh(a)``, ``tan(a)``, ``log(1 + a)``, ``exp(a) - 1`` of a polynomial ``a`` with
  ``a(0) = 0`` (rules 3 and 4, the notable limit ``sin(a)/a -> 1``): ``sin(a) = [sin(a)/a] a`` and
  ``a`` is split over the columns of its states;
* a polynomial factor vanishing at 0, split monomial by monomial.

Terms with no vanishing factor (``cos(x1) - 1``, ``1/(1 + x1) - 1``, ...) are first combined:
``cos(a) = 1 - 2 sin(a/2)^2``, ``cosh(a) = 1 + 2 sinh(a/2)^2`` and ``exp(a) = 1 + (exp(a) - 1)``
turn them into vanishing terms, rational leftovers are put over a common denominator, and only
what still resists is split by difference quotients along the coordinate axes.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import sympy as sp

from ..exceptions import ModelError

__all__ = ["Part", "Choice", "Term", "split_row", "polynomial_splits", "at_origin",
           "expand_numerators"]

_LIMIT_FUNCTIONS = (sp.sin, sp.sinh, sp.tan)


@dataclass(frozen=True)
class Part:
    """``coeff`` is added to column ``column`` of the row."""

    column: int
    coeff: sp.Expr


@dataclass(frozen=True)
class Choice:
    """One way to write a term as ``sum_j c_j(x) x_j``.

    Attributes
    ----------
    rule : str
        ``"linear"``, ``"power"``, ``"product"``, ``"notable limit"``, ``"distributed"`` or
        ``"difference quotient"`` (the §3.2 rule that was used).
    parts : tuple of Part
    note : str
        Readable account, e.g. ``"x1*x2**2 = (x1*x2)*x2 [product: factor x2]"``.
    """

    rule: str
    parts: tuple
    note: str

    @property
    def columns(self) -> tuple[int, ...]:
        return tuple(sorted({p.column for p in self.parts}))


@dataclass(frozen=True)
class Term:
    """An additive term of row ``row`` of ``f`` and its possible column assignments (the first
    is the default)."""

    row: int
    expr: sp.Expr
    choices: tuple


@dataclass
class _Context:
    states: tuple
    aux_origin: Mapping = field(default_factory=dict)   # coefficient symbols -> value at 0
    placeholders: dict = field(default_factory=dict)    # Dummy -> (numerator, argument)
    max_choices: int = 8

    @property
    def index(self) -> dict:
        return {s: i for i, s in enumerate(self.states)}


def at_origin(expr, states, aux_origin: Mapping | None = None) -> sp.Expr:
    """``expr`` with every state set to 0 (and auxiliary symbols to their origin values)."""
    subs = {s: sp.Integer(0) for s in states}
    subs.update(aux_origin or {})
    return sp.sympify(expr).xreplace(subs)


def expand_numerators(expr, *, trig: bool = False) -> sp.Expr:
    """Expand the numerator of every additive term, keeping its denominator as written.

    With ``trig=True`` the numerators' sines and cosines of sums and multiples are expanded into
    products of single-angle functions first (``cos(q1 - q2) sin(q2) = cos q1 cos q2 sin q2 +
    sin q1 sin^2 q2``), which opens more column choices.
    """
    out = []
    for term in sp.Add.make_args(sp.sympify(expr)):
        num, den = sp.fraction(term)
        if trig:
            num = sp.expand_trig(num)
        expanded = sp.expand(num, power_exp=False, log=False)
        out.extend(t / den for t in sp.Add.make_args(expanded))
    return sp.Add(*out)


def _is_zero(value: sp.Expr) -> bool:
    if value == 0:
        return True
    if value.has(sp.nan, sp.zoo, sp.oo, -sp.oo):
        return False
    return sp.simplify(value) == 0


def _vanishing_polynomial(expr, ctx: _Context) -> bool:
    """A polynomial in the states, with coefficients free of states, vanishing at the origin."""
    states = ctx.states
    return (bool(expr.free_symbols & set(states)) and expr.is_polynomial(*states)
            and _is_zero(at_origin(expr, states, ctx.aux_origin)))


def _expm1_argument(expr):
    """``a`` when ``expr`` is ``exp(a) - 1``."""
    if expr.is_Add and len(expr.args) == 2 and sp.Integer(-1) in expr.args:
        other = expr.args[0] if expr.args[1] == -1 else expr.args[1]
        if isinstance(other, sp.exp):
            return other.args[0]
    return None


def _limit_form(base, ctx: _Context):
    """``(numerator, argument, label)`` when ``base`` is ``F(a) = [F(a)/a] a`` with a notable
    limit, ``a`` a polynomial of the states vanishing at 0."""
    if base in ctx.placeholders:
        num, arg = ctx.placeholders[base]
        return num, arg, f"({num})/({arg})"
    if isinstance(base, _LIMIT_FUNCTIONS):
        arg = base.args[0]
        if _vanishing_polynomial(arg, ctx):
            return base, arg, f"{base.func.__name__}(a)/a with a = {arg}"
        return None
    if isinstance(base, sp.log):
        arg = sp.expand(base.args[0] - 1)
        if _vanishing_polynomial(arg, ctx):
            return base, arg, f"log(1 + a)/a with a = {arg}"
        return None
    if base.is_Add:
        arg = _expm1_argument(base)
        if arg is not None and _vanishing_polynomial(arg, ctx):
            return base, arg, f"(exp(a) - 1)/a with a = {arg}"
    return None


def _classify(factor, ctx: _Context):
    """``(kind, base, multiplicity)`` of one factor of a product term; kind is ``"state"``,
    ``"limit"``, ``"poly"``, ``"sum"`` (another vanishing sum) or ``"coeff"``."""
    base, exp_ = factor.as_base_exp()
    states = set(ctx.states)
    if not (exp_.is_Integer and exp_ > 0):
        return "coeff", factor, 1
    k = int(exp_)
    if base in states:
        return "state", base, k
    if _limit_form(base, ctx) is not None:
        return "limit", base, k
    if base.is_Add and base.free_symbols & states:
        if base.is_polynomial(*ctx.states) and _vanishing_polynomial(base, ctx):
            return "poly", base, k
        if _is_zero(at_origin(base, ctx.states, ctx.aux_origin)):
            return "sum", base, k
    return "coeff", factor, 1


def polynomial_splits(poly, states, *, limit: int = 8):
    """Ways to write a polynomial ``p`` with ``p(0) = 0`` as ``sum_j c_j x_j``.

    Each monomial goes to the column of one of its states; the first split puts every monomial in
    the column of its lowest-index state. Returns up to ``limit`` lists of ``(column, c_j)``.
    """
    index = {s: i for i, s in enumerate(states)}
    options = []
    for mono in sp.Add.make_args(sp.expand(poly)):
        powers = mono.as_powers_dict()
        cols = sorted(index[s] for s in powers if s in index)
        if not cols:
            raise ModelError(f"the polynomial {poly} has a monomial {mono} free of the states")
        options.append([(j, sp.cancel(mono / states[j])) for j in cols])
    splits = []
    for combo in itertools.product(*options):
        splits.append(_merge(combo))
        if len(splits) >= limit:
            break
    return splits


def _merge(pairs):
    out: dict[int, sp.Expr] = {}
    for j, c in pairs:
        out[j] = out.get(j, sp.Integer(0)) + c
    return sorted(out.items())


def _label(expr) -> str:
    return sp.sstr(expr)


def _term_choices(term, row: int, ctx: _Context, depth: int) -> tuple | None:
    """The choices of one product term, or ``None`` when no factor vanishes at the origin."""
    factors = [_classify(f, ctx) for f in sp.Mul.make_args(term)]
    vanishing = [(kind, base, k) for kind, base, k in factors if kind != "coeff"]
    if not vanishing:
        return None
    coeff = sp.Mul(*[base for kind, base, _ in factors if kind == "coeff"])
    _check_finite_coefficient(coeff, term, row, ctx)
    term = _restore(term, ctx)  # for the notes
    order = {"state": 0, "limit": 1, "poly": 2, "sum": 3}
    idx = ctx.index

    def sort_key(item):  # states before limits; the lowest power first (x1*x2**2 -> x1)
        kind, base, k = item
        first = min((idx[s] for s in base.free_symbols if s in idx), default=len(idx))
        return order[kind], k, first, sp.default_sort_key(base)

    vanishing.sort(key=sort_key)
    only_state = len(vanishing) == 1 and vanishing[0][0] == "state"
    choices = []
    for pos, (kind, base, k) in enumerate(vanishing):
        rest = coeff * base ** (k - 1) * sp.Mul(
            *[b**m for p, (_, b, m) in enumerate(vanishing) if p != pos])
        if kind == "state":
            rule = ("linear" if k == 1 else "power") if only_state else "product"
            note = f"{_label(term)} = ({_label(rest)})*{base} [{rule}: factor {base}]"
            choices.append(Choice(rule, (Part(idx[base], rest),), note))
        elif kind == "limit":
            num, arg, form = _limit_form(base, ctx)
            ratio = sp.Mul(num, sp.Pow(arg, -1))
            for split in polynomial_splits(arg, ctx.states, limit=ctx.max_choices):
                parts = tuple(Part(j, rest * ratio * c) for j, c in split)
                cols = ", ".join(str(ctx.states[j]) for j, _ in split)
                note = (f"{_label(term)}: {_label(num)} = [({_label(num)})/({_label(arg)})]*"
                        f"({_label(arg)}) [notable limit {form}; columns {cols}]")
                choices.append(Choice("notable limit", parts, note))
        elif kind == "poly":
            for split in polynomial_splits(base, ctx.states, limit=ctx.max_choices):
                parts = tuple(Part(j, rest * c) for j, c in split)
                cols = ", ".join(str(ctx.states[j]) for j, _ in split)
                note = (f"{_label(term)}: factor {_label(base)} split over columns {cols} "
                        "[distributed]")
                choices.append(Choice("distributed", parts, note))
        else:  # another vanishing sum: split it as a row of its own
            if depth >= 2:
                continue
            inner = split_row(base, ctx.states, row=row, _ctx=ctx, _depth=depth + 1)
            for combo in itertools.islice(
                    itertools.product(*[t.choices for t in inner]), ctx.max_choices):
                pairs = [(p.column, rest * p.coeff) for ch in combo for p in ch.parts]
                parts = tuple(Part(j, c) for j, c in _merge(pairs))
                note = (f"{_label(term)}: factor {_label(base)} split as "
                        + "; ".join(ch.note for ch in combo) + " [distributed]")
                choices.append(Choice("distributed", parts, note))
        if len(choices) >= ctx.max_choices:
            break
    return tuple(choices[:ctx.max_choices]) or None


def _check_finite_coefficient(coeff, term, row: int, ctx: _Context) -> None:
    from .singular import desingularize

    value = at_origin(desingularize(_restore(coeff, ctx), ctx.states), ctx.states, ctx.aux_origin)
    if value.has(sp.nan, sp.zoo, sp.oo, -sp.oo):
        raise ModelError(f"f[{row}]: the term {_restore(term, ctx)} is singular at the origin "
                         f"(its factor {_restore(coeff, ctx)} is {value} there)")


def _rewrite_nonvanishing(expr, ctx: _Context):
    """``cos(a) -> 1 - 2 sin(a/2)^2``, ``cosh(a) -> 1 + 2 sinh(a/2)^2``, ``exp(a) -> 1 + E``
    (``E`` a placeholder for ``exp(a) - 1``) for every ``a`` vanishing at the origin."""
    def vanishing_arg(e):
        return _vanishing_polynomial(e.args[0], ctx)

    expr = expr.replace(lambda e: isinstance(e, sp.cos) and vanishing_arg(e),
                        lambda e: 1 - 2 * sp.sin(e.args[0] / 2) ** 2)
    expr = expr.replace(lambda e: isinstance(e, sp.cosh) and vanishing_arg(e),
                        lambda e: 1 + 2 * sp.sinh(e.args[0] / 2) ** 2)

    def placeholder(e):
        arg = e.args[0]
        for dummy, (_num, a) in ctx.placeholders.items():
            if a == arg:
                return 1 + dummy
        dummy = sp.Dummy(f"E{len(ctx.placeholders)}")
        ctx.placeholders[dummy] = (sp.Add(sp.exp(arg), -1), arg)
        return 1 + dummy

    return expr.replace(lambda e: isinstance(e, sp.exp) and vanishing_arg(e), placeholder)


def _difference_quotients(expr, row: int, ctx: _Context) -> list[Term]:
    """``r(x) = sum_j [r(x_1..x_j, 0..) - r(x_1..x_(j-1), 0..)]``, column ``j`` getting the
    bracket divided by ``x_j``: always exact, finite only when the quotient's singularity is
    removable (checked by the caller)."""
    terms = []
    states = ctx.states
    prev = at_origin(expr, states, {})
    for j, xj in enumerate(states):
        keep = {s: sp.Integer(0) for s in states[j + 1:]}
        cur = expr.xreplace(keep)
        diff = sp.factor(sp.cancel(cur - prev)) if (cur - prev) != 0 else sp.Integer(0)
        prev = cur
        if diff == 0:
            continue
        coeff = sp.cancel(diff / xj) if diff.is_rational_function(*states) else diff / xj
        note = (f"{_label(diff)} = [({_label(diff)})/{xj}]*{xj} "
                "[difference quotient along the axes]")
        terms.append(Term(row, diff, (Choice("difference quotient", (Part(j, coeff),), note),)))
    return terms


def _remainder_terms(rest: Sequence, row: int, ctx: _Context, depth: int) -> list[Term]:
    total = sp.Add(*rest)
    if total == 0:
        return []
    value = at_origin(total, ctx.states, ctx.aux_origin)
    if not _is_zero(value):
        raise ModelError(
            f"f[{row}] is {value} at the origin: an SDC form A(x) x needs f(0) = 0 (move the "
            "equilibrium to the origin first)")
    terms, leftover = [], []
    rewritten = expand_numerators(_rewrite_nonvanishing(total, ctx))
    for t in sp.Add.make_args(rewritten):
        choices = _term_choices(t, row, ctx, depth)
        if choices is None:
            leftover.append(t)
        else:
            terms.append(Term(row, _restore(t, ctx), choices))
    left = sp.Add(*leftover)
    if left == 0:
        return terms
    combined = sp.factor(sp.together(left))
    choices = _term_choices(combined, row, ctx, depth + 1) if combined != 0 else ()
    if choices:
        return [*terms, Term(row, _restore(combined, ctx), choices)]
    if combined == 0:
        return terms
    return terms + _difference_quotients(_restore(combined, ctx), row, ctx)


def _restore(expr, ctx: _Context):
    """Replace the ``exp(a) - 1`` placeholders by their expressions."""
    if not ctx.placeholders:
        return expr
    return expr.xreplace({d: num for d, (num, _) in ctx.placeholders.items()})


def split_row(expr, states, *, row: int = 0, aux_origin: Mapping | None = None,
              max_choices: int = 8, _ctx: _Context | None = None, _depth: int = 0) -> list[Term]:
    """Split ``f_i`` into terms, each with its column choices (thesis §3.2 rules 1-4).

    Parameters
    ----------
    expr : sympy expression
        The row ``f_i(x)``.
    states : sequence of sympy.Symbol
    row : int
        Index recorded in the terms.
    aux_origin : mapping, optional
        Non-state symbols standing for functions of the state (such as ``c = cos q`` after a
        change of variables) and their values at the origin.
    max_choices : int
        At most this many choices per term.

    Returns
    -------
    list of Term
        Their choices' parts sum to ``expr`` exactly, whichever choice is taken for each term.
    """
    ctx = _ctx or _Context(tuple(states), dict(aux_origin or {}), {}, max_choices)
    expr = expand_numerators(expr)
    terms, rest = [], []
    for t in sp.Add.make_args(expr):
        if t == 0:
            continue
        choices = _term_choices(t, row, ctx, _depth)
        if choices is None:
            rest.append(t)
        else:
            terms.append(Term(row, t, choices))
    terms += _remainder_terms(rest, row, ctx, _depth)
    if ctx.placeholders and _ctx is None:
        terms = [_restore_term(t, ctx) for t in terms]
    return terms


def _restore_term(term: Term, ctx: _Context) -> Term:
    choices = tuple(Choice(c.rule, tuple(Part(p.column, _restore(p.coeff, ctx)) for p in c.parts),
                           c.note) for c in term.choices)
    return Term(term.row, _restore(term.expr, ctx), choices)

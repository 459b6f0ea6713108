"""Render a :class:`~sdrekit.bench.suite.BenchResult` as rich tables."""

from __future__ import annotations

from rich.table import Table

__all__ = ["render"]


def _fmt(v: float, unit: str) -> str:
    if unit == "1/s":
        return f"{v:,.0f}/s"
    if unit == "s":
        return f"{v:.3f} s"
    return f"{v:.1f}" if v >= 10 else f"{v:.2f}"


def render(result) -> list[Table]:
    """A table of the measurements (per-call times in microseconds) and one of the targets."""
    rows = Table(title="sdrekit bench (per-call times in us; ratio = baseline / this)",
                 show_lines=False)
    for col, justify in (("group", "left"), ("what", "left"), ("n", "right"),
                         ("median", "right"), ("p99", "right"), ("worst", "right"),
                         ("value", "right"), ("ratio", "right"), ("note", "left")):
        rows.add_column(col, justify=justify)
    last = None
    for r in result.rows:
        group = r.group if r.group != last else ""
        last = r.group
        t = r.timing
        rows.add_row(group, r.name, str(r.n),
                     _fmt(t.median, "us") if t else "", _fmt(t.p99, "us") if t else "",
                     _fmt(t.worst, "us") if t else "",
                     _fmt(r.value, r.unit) if r.value is not None else "",
                     f"{r.ratio:.1f}x" if r.ratio else "", r.note)
    targets = Table(title="done-means targets")
    for col in ("target", "measured", "asked", "met"):
        targets.add_column(col)
    for t in result.targets:
        sign = t.sign
        targets.add_row(t.name, _fmt(t.measured, t.unit) + (" x" if t.unit == "x" else
                                                             (" us" if t.unit == "us" else "")),
                        f"{sign} {_fmt(t.limit, t.unit)}" + (" x" if t.unit == "x" else
                                                              (" us" if t.unit == "us" else "")),
                        "[green]yes[/green]" if t.met else "[red]no[/red]")
    return [rows, targets]

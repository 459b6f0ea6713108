"""A small report builder: Markdown text, tables, thesis-vs-measured comparisons, PNG figures."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["Comparison", "Report"]


def _fmt(value) -> str:
    if isinstance(value, str):
        return value
    if isinstance(value, (complex, np.complexfloating)):
        sign = "+" if value.imag >= 0 else "-"
        return f"{value.real:.4f} {sign} {abs(value.imag):.4f}i"
    if isinstance(value, (float, np.floating)):
        if value == 0 or 1e-3 <= abs(value) < 1e5:
            return f"{value:.4f}"
        return f"{value:.4g}"
    return str(value)


@dataclass(frozen=True)
class Comparison:
    """One reproduced number: the thesis's value, the measured one and the allowed difference."""

    quantity: str
    thesis: complex | float
    measured: complex | float
    tolerance: float
    source: str = ""

    @property
    def difference(self) -> float:
        return float(abs(complex(self.measured) - complex(self.thesis)))

    @property
    def ok(self) -> bool:
        return bool(np.isfinite(self.difference) and self.difference <= self.tolerance)


class Report:
    """Collects the parts of a study's report and writes ``report.md`` beside its figures."""

    def __init__(self, title: str, out_dir):
        self.title = title
        self.out_dir = Path(out_dir)
        self.parts: list[str] = [f"# {title}\n"]
        self.comparisons: list[Comparison] = []
        self.figures: list[Path] = []

    def section(self, title: str) -> None:
        self.parts.append(f"\n## {title}\n")

    def text(self, markdown: str) -> None:
        self.parts.append(markdown.strip() + "\n")

    def table(self, headers, rows) -> None:
        lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
        lines += ["| " + " | ".join(_fmt(v) for v in row) + " |" for row in rows]
        self.parts.append("\n".join(lines) + "\n")

    def compare(self, comparisons) -> None:
        """A thesis-vs-measured table; the rows are kept for :attr:`passed`."""
        comparisons = list(comparisons)
        self.comparisons += comparisons
        self.table(["quantity", "source", "thesis", "measured", "|diff|", "ok"],
                   [(c.quantity, c.source, c.thesis, c.measured, f"{c.difference:.2e}",
                     "yes" if c.ok else "**NO**") for c in comparisons])

    def figure(self, fig, name: str, caption: str) -> Path:
        """Save a matplotlib figure as ``name.png`` and reference it."""
        import matplotlib.pyplot as plt

        self.out_dir.mkdir(parents=True, exist_ok=True)
        path = self.out_dir / f"{name}.png"
        fig.savefig(path, dpi=110, bbox_inches="tight")
        plt.close(fig)
        self.figures.append(path)
        self.parts.append(f"\n![{caption}]({path.name})\n\n*{caption}*\n")
        return path

    @property
    def passed(self) -> tuple[int, int]:
        """``(matching, total)`` thesis comparisons."""
        return sum(c.ok for c in self.comparisons), len(self.comparisons)

    def write(self) -> Path:
        self.out_dir.mkdir(parents=True, exist_ok=True)
        path = self.out_dir / "report.md"
        ok, total = self.passed
        summary = f"\n**{ok} of {total} thesis values reproduced within tolerance.**\n"
        path.write_text("\n".join([*self.parts[:1], summary, *self.parts[1:]]))
        return path

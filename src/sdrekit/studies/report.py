"""A small report builder: Markdown text, tables, thesis-vs-measured comparisons, thesis claims
with a status, PNG figures.

Every table goes through :func:`markdown_table`, which escapes the characters that would break a
GitHub-flavoured Markdown table (``|`` in ``|x|``, newlines), so each table renders.
"""

from __future__ import annotations

import enum
import json
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["Status", "Comparison", "Finding", "Report", "markdown_table", "status_counts",
           "headline"]


class Status(str, enum.Enum):
    """What became of one thesis claim."""

    #: the measured value or conclusion agrees with the thesis
    MATCH = "matches"
    #: it differs, without showing the thesis wrong (platform, ambiguous wording, holds in part)
    DIFFERS = "differs"
    #: the toolkit shows the thesis wrong (an erratum or an inconsistency)
    REFUTED = "refuted"
    #: attempted and not reproduced, where the thesis's evidence is an experiment
    NOT_REPRODUCED = "not reproduced"
    #: not checked (at most a plot)
    NOT_COVERED = "not covered"


#: order of the headline and of the consolidated table's counts
STATUS_ORDER = (Status.MATCH, Status.DIFFERS, Status.REFUTED, Status.NOT_REPRODUCED,
                Status.NOT_COVERED)


def _fmt(value) -> str:
    if isinstance(value, str):
        return value
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, (complex, np.complexfloating)):
        sign = "+" if value.imag >= 0 else "-"
        return f"{value.real:.4f} {sign} {abs(value.imag):.4f}i"
    if isinstance(value, (float, np.floating)):
        if not np.isfinite(value):
            return "inf" if value > 0 else ("-inf" if value < 0 else "nan")
        if value == 0 or 1e-3 <= abs(value) < 1e5:
            return f"{value:.4f}"
        return f"{value:.4g}"
    if isinstance(value, Status):
        return value.value
    return str(value)


def _cell(value) -> str:
    """One table cell: formatted, on one line, with ``|`` escaped."""
    text = " ".join(_fmt(value).split())
    return text.replace("\\|", "|").replace("|", "\\|")


def markdown_table(headers: Sequence, rows: Iterable[Sequence]) -> str:
    """A GitHub-flavoured Markdown table; every row must have ``len(headers)`` cells."""
    headers = [_cell(h) for h in headers]
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    for k, row in enumerate(rows):
        cells = [_cell(v) for v in row]
        if len(cells) != len(headers):
            raise ValueError(f"table row {k} has {len(cells)} cells, the header {len(headers)}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


@dataclass(frozen=True)
class Comparison:
    """One reproduced number: the thesis's value, the measured one and the allowed difference.

    ``status`` is :attr:`Status.MATCH` within ``tolerance`` and :attr:`Status.DIFFERS` beyond it,
    unless it is given (e.g. :attr:`Status.REFUTED` when the difference is a thesis erratum, with
    the ``reason``). ``simulated`` marks a value that comes from a simulator the thesis did not
    use (its assumptions are in the report next to it).
    """

    quantity: str
    thesis: complex | float
    measured: complex | float
    tolerance: float
    source: str = ""
    status: Status | None = field(default=None, kw_only=True)
    reason: str = field(default="", kw_only=True)
    simulated: bool = field(default=False, kw_only=True)

    def __post_init__(self):
        if self.status is None:
            object.__setattr__(self, "status", Status.MATCH if self.ok else Status.DIFFERS)
        else:
            object.__setattr__(self, "status", Status(self.status))

    @property
    def difference(self) -> float:
        return float(abs(complex(self.measured) - complex(self.thesis)))

    @property
    def ok(self) -> bool:
        """Within tolerance."""
        return bool(np.isfinite(self.difference) and self.difference <= self.tolerance)


@dataclass(frozen=True)
class Finding:
    """The measured outcome of one thesis claim of :data:`sdrekit.studies.claims.CLAIMS`."""

    key: str
    measured: str
    status: Status
    reason: str
    simulated: bool = False
    study: str = ""

    def to_dict(self) -> dict:
        return {"key": self.key, "measured": self.measured, "status": self.status.value,
                "reason": self.reason, "simulated": self.simulated, "study": self.study}


def status_counts(statuses: Iterable[Status]) -> dict[Status, int]:
    counts = dict.fromkeys(STATUS_ORDER, 0)
    for s in statuses:
        counts[Status(s)] += 1
    return counts


def headline(counts: dict[Status, int]) -> str:
    """``"12 claims: 8 match, 1 differs, 2 refuted, 1 not reproduced, 0 not covered"``."""
    total = sum(counts.values())
    parts = [f"{counts[Status.MATCH]} match", f"{counts[Status.DIFFERS]} differ",
             f"{counts[Status.REFUTED]} refuted (thesis erratum shown)",
             f"{counts[Status.NOT_REPRODUCED]} not reproduced",
             f"{counts[Status.NOT_COVERED]} not covered"]
    return f"{total} thesis claims: " + ", ".join(parts)


class Report:
    """Collects the parts of a study's report and writes ``report.md`` beside its figures.

    Parameters
    ----------
    title : str
    out_dir : path
    name : str
        The study's registry name (claims of the catalogue assigned to it and not measured are
        counted as not covered).
    """

    def __init__(self, title: str, out_dir: str | PathLike, *, name: str = ""):
        self.title = title
        self.name = name
        self.out_dir = Path(out_dir)
        self.parts: list[str] = [f"# {title}\n"]
        self.comparisons: list[Comparison] = []
        self.findings: dict[str, Finding] = {}
        self.figures: list[Path] = []
        self.tables: list[tuple[list[str], list[list[str]]]] = []

    def section(self, title: str) -> None:
        self.parts.append(f"\n## {title}\n")

    def lacks(self, module: str, extra: str, title: str) -> bool:
        """True, after a section ``title`` saying so, when the optional ``module`` (of the
        ``extra`` install) is missing; the caller then skips its section."""
        try:
            __import__(module)
        except ImportError:
            self.section(title)
            self.text(f"Skipped: needs the {extra} extra (`pip install sdrekit[{extra}]`).")
            return True
        return False

    def text(self, markdown: str) -> None:
        self.parts.append(markdown.strip() + "\n")

    def assumptions(self, items: Sequence[tuple[str, str]]) -> None:
        """A boxed list of what the next results rest on (not from the thesis unless said)."""
        lines = ["> **Assumptions** (not from the thesis unless stated):"]
        lines += [f"> - {name}: {value}" for name, value in items]
        self.parts.append("\n".join(lines) + "\n")

    def table(self, headers: Sequence, rows: Iterable[Sequence]) -> None:
        rows = [list(r) for r in rows]
        self.parts.append(markdown_table(headers, rows))
        self.tables.append(([_cell(h) for h in headers], [[_cell(v) for v in r] for r in rows]))

    def compare(self, comparisons: Iterable[Comparison]) -> None:
        """A thesis-vs-measured table; the rows are kept in :attr:`comparisons`."""
        comparisons = list(comparisons)
        self.comparisons += comparisons
        self.table(["quantity", "source", "thesis", "measured", "abs. difference", "status"],
                   [(c.quantity + (" (simulated)" if c.simulated else ""), c.source, c.thesis,
                     c.measured, f"{c.difference:.2e}",
                     c.status.value if c.status is Status.MATCH else f"**{c.status.value}**"
                     + (f": {c.reason}" if c.reason else ""))
                    for c in comparisons])

    def claim(self, key: str, measured: str, status: Status | None = None, reason: str = "",
              *, evidence: Sequence[Comparison] = (), simulated: bool = False) -> Finding:
        """Record the outcome of the catalogued thesis claim ``key``.

        Without ``status`` it follows the ``evidence``: every comparison matches -> matches;
        otherwise the first non-matching status.
        """
        from .claims import CLAIMS

        if key not in CLAIMS:
            raise KeyError(f"unknown thesis claim {key!r}; see sdrekit.studies.claims.CLAIMS")
        if status is None:
            if not evidence:
                raise ValueError(f"claim {key!r}: give a status or the evidence")
            bad = [c.status for c in evidence if c.status is not Status.MATCH]
            status = bad[0] if bad else Status.MATCH
        simulated = simulated or any(c.simulated for c in evidence)
        finding = Finding(key, measured, Status(status), reason, simulated, self.name)
        self.findings[key] = finding
        return finding

    def figure(self, fig: Figure, name: str, caption: str) -> Path:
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
        """``(within tolerance, total)`` numeric comparisons."""
        return sum(c.ok for c in self.comparisons), len(self.comparisons)

    def claim_rows(self) -> list[tuple]:
        """``(claim spec, finding or None)`` for every catalogued claim of this study."""
        from .claims import CLAIMS

        rows = [(spec, self.findings.get(key)) for key, spec in CLAIMS.items()
                if spec.study == self.name or key in self.findings]
        return rows

    def counts(self) -> dict[Status, int]:
        return status_counts(f.status if f else Status.NOT_COVERED for _, f in self.claim_rows())

    def _claims_part(self) -> str:
        rows = self.claim_rows()
        if not rows:
            return ""
        table = markdown_table(
            ["where", "claim", "thesis", "measured", "status", "reason"],
            [(s.place, s.claim, s.thesis, (f.measured + (" (simulated)" if f.simulated else ""))
              if f else "-", f.status.value if f else Status.NOT_COVERED.value,
              f.reason if f else s.uncovered) for s, f in rows])
        return "\n## Thesis claims checked by this study\n\n" + table

    def write(self) -> Path:
        self.out_dir.mkdir(parents=True, exist_ok=True)
        path = self.out_dir / "report.md"
        ok, total = self.passed
        summary = (f"\n**{headline(self.counts())}.** Numeric values compared: {total}, "
                   f"{ok} within tolerance (table status `matches`).\n")
        path.write_text("\n".join([*self.parts[:1], summary, self._claims_part(),
                                   *self.parts[1:]]))
        (self.out_dir / "claims.json").write_text(json.dumps(
            [f.to_dict() for f in self.findings.values()], indent=1))
        return path

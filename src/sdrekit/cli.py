"""The ``sdrekit`` command line."""

from __future__ import annotations

import time
from pathlib import Path

import typer
from rich.console import Console

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="sdrekit: SDC models, SDRE control, thesis reproductions.")
console = Console()


@app.command("list")
def list_studies() -> None:
    """List the studies that `sdrekit reproduce` can run."""
    from .studies import studies

    for name, study in sorted(studies().items()):
        console.print(f"[bold]{name}[/bold]  {study.title}")


@app.command()
def reproduce(
    name: str = typer.Argument(..., help="A study name (see `sdrekit list`) or 'all'."),
    out: Path = typer.Option(Path("report"), "--out", "-o", help="Output directory."),
    fast: bool = typer.Option(False, "--fast", help="Shorter runs (for smoke tests)."),
) -> None:
    """Reproduce a thesis study: writes OUT/NAME/report.md and its PNG figures."""
    from .studies import studies

    available = studies()
    names = sorted(available) if name == "all" else [name]
    unknown = [n for n in names if n not in available]
    if unknown:
        console.print(f"[red]unknown study {unknown[0]!r}[/red]; available: "
                      f"{', '.join(sorted(available))} or 'all'")
        raise typer.Exit(2)
    from threadpoolctl import threadpool_limits

    # SDRE work is many small matrices: threaded BLAS only adds contention there
    with threadpool_limits(limits=1):
        _run_all(names, out, fast)


def _run_all(names, out, fast) -> None:
    from .studies import run_study

    failed = 0
    for study in names:
        start = time.perf_counter()
        with console.status(f"running {study} ..."):
            report = run_study(study, out, fast=fast)
        ok, total = report.passed
        failed += total - ok
        colour = "green" if ok == total else "yellow"
        console.print(f"[{colour}]{study}[/{colour}]: {ok}/{total} thesis values reproduced, "
                      f"{len(report.figures)} figures, {time.perf_counter() - start:.1f} s -> "
                      f"{report.out_dir / 'report.md'}")
    if failed:
        console.print(f"[yellow]{failed} thesis values differ beyond tolerance (see the reports)")


@app.command()
def bench(
    quick: bool = typer.Option(False, "--quick", help="Small sizes (a smoke test, not figures)."),
    cold: bool = typer.Option(True, "--cold/--no-cold", help="Measure the cold start too."),
    json_out: Path = typer.Option(None, "--json", help="Also write the results as JSON."),
) -> None:
    """Time the compiled fast path against SciPy and python-control, all in this process."""
    from threadpoolctl import threadpool_limits

    from .bench import render, run_bench
    from .bench.suite import load_average, timestamp

    wide = Console(width=max(console.width, 170))
    wide.print(f"sdrekit bench, {timestamp()}, load average {load_average()}")
    with threadpool_limits(limits=1):  # small matrices: threaded BLAS only adds contention
        with wide.status("benchmarking ...") as status:
            result = run_bench(quick=quick, cold=cold,
                               progress=lambda msg: status.update(f"benchmarking: {msg}"))
    for table in render(result):
        wide.print(table)
    for note in result.notes:
        wide.print(note)
    wide.print(f"load average after: {load_average()}")
    if json_out is not None:
        json_out.write_text(result.to_json())
        wide.print(f"written {json_out}")

"""The ``sdrekit`` command line.

User errors (a bad name, number, option combination or output path) print one line on stderr
and exit with code 2, before any computing starts. A command added here reports them with
:func:`fail` and checks an output directory with :func:`output_dir`; long loops can use
:func:`progress` (a bar with count and ETA).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import NoReturn

import typer
from rich.console import Console

__all__ = ["app", "fail", "output_dir", "normalize", "progress"]

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="sdrekit: SDC models, SDRE control, thesis reproductions.")
# soft_wrap: long paths stay on one line when the output is redirected
console = Console(soft_wrap=True)
err_console = Console(stderr=True, soft_wrap=True)


def fail(message: str) -> NoReturn:
    """Print ``error: message`` on stderr (one line) and exit with code 2."""
    from rich.markup import escape

    err_console.print(f"[red]error:[/red] {escape(' '.join(str(message).split()))}",
                      markup=True, highlight=False)
    raise typer.Exit(2)


def normalize(name: str, *, sep: str) -> str:
    """``double_pendulum`` and ``double-pendulum`` are the same name: join words with ``sep``."""
    return name.strip().lower().replace("-", sep).replace("_", sep)


def output_dir(path: Path, *, option: str = "--out") -> Path:
    """Check, before computing, that ``path`` is or can become a writable directory (it is
    created; a probe file is written and removed)."""
    import tempfile

    path = Path(path)
    if path.exists() and not path.is_dir():
        fail(f"{option} {path}: exists and is not a directory")
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as exc:
        fail(f"{option} {path}: not a writable directory ({exc.strerror or exc})")
    return path


def _version(value: bool) -> None:
    if value:
        from ._version import __version__

        console.print(f"sdrekit {__version__}", highlight=False)
        raise typer.Exit()


@app.callback()
def _root(version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                       help="Print the version and exit.")) -> None:
    """sdrekit: SDC models, SDRE control, thesis reproductions."""


def progress(items: Iterable, total: int, description: str, run: Callable, *,
             label: Callable | None = None):
    """Run ``run(item, bar)`` for each item under a progress bar with count and ETA (``bar``
    is the rich ``Progress``; print through ``bar.console``); ``label(item)`` names the item
    shown (default ``str(item)``)."""
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    columns = (TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
               TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn())
    results = []
    with Progress(*columns, console=console, transient=False) as progress:
        task = progress.add_task(description, total=total)
        for item in items:
            progress.update(task, description=f"{description} "
                                              f"{label(item) if label else item}")
            results.append(run(item, progress))
            progress.advance(task)
        progress.update(task, description=description)
    return results


@app.command("list")
def list_studies() -> None:
    """List the studies that `sdrekit reproduce` can run."""
    from .studies import studies

    table = sorted(studies().items())
    width = max(len(name) for name, _ in table)
    for name, study in table:
        console.print(f"{name:<{width}}  {study.title}", highlight=False, markup=False)


@app.command()
def reproduce(
    name: str = typer.Argument(..., help="A study name (see `sdrekit list`) or 'all'."),
    out: Path = typer.Option(Path("report"), "--out", "-o", help="Output directory."),
    fast: bool = typer.Option(False, "--fast", help="Shorter runs (for smoke tests)."),
    jobs: int = typer.Option(0, "--jobs", "-j",
                             help="Studies run at once, each in its own process (0: one per "
                                  "core). The reports do not depend on it."),
) -> None:
    """Reproduce a thesis study: writes OUT/NAME/report.md and its PNG figures; with 'all'
    also OUT/index.md and OUT/index.html, every thesis claim with its status."""
    import os

    from .studies import studies

    available = studies()
    key = normalize(name, sep="-")
    if key != "all" and key not in available:
        fail(f"unknown study {name!r}; available: {', '.join(sorted(available))} or 'all'")
    if jobs < 0:
        fail(f"--jobs must be 0 (one per core) or a positive number, got {jobs}")
    output_dir(out)
    names = sorted(available) if key == "all" else [key]
    jobs = min(len(names), jobs if jobs > 0 else (os.cpu_count() or 1))
    os.environ.setdefault("MPLBACKEND", "Agg")   # figures go to files (workers inherit it)
    import matplotlib

    matplotlib.use("Agg")
    reports = _run_parallel(names, out, fast, jobs) if jobs > 1 else _run_all(names, out, fast)
    if key == "all":
        from .studies.index import write_index

        md, page = write_index(reports, out)
        console.print(f"consolidated claims: {md} and {page}", highlight=False)


def _one_study(study: str, out, fast: bool):
    """Run one study (also in a worker process); ``(report, seconds, cpu seconds)``."""
    from threadpoolctl import threadpool_limits

    from .studies import run_study

    start, cpu = time.perf_counter(), time.process_time()
    # SDRE work is many small matrices: threaded BLAS only adds contention there
    with threadpool_limits(limits=1):
        report = run_study(study, out, fast=fast)
    return report, time.perf_counter() - start, time.process_time() - cpu


def _print_study(report, seconds: float, cpu: float, to=None) -> None:
    from .studies.report import headline

    (to or console).print(f"{report.name}: {headline(report.counts())}; "
                          f"{len(report.figures)} figures, {seconds:.1f} s ({cpu:.1f} s CPU) -> "
                          f"{report.out_dir / 'report.md'}", highlight=False)


def _run_all(names, out, fast) -> list:
    def run(study, bar):
        report, seconds, cpu = _one_study(study, out, fast)
        _print_study(report, seconds, cpu, bar.console)
        return report

    return progress(names, len(names), "reproduce", run)


def _run_parallel(names, out, fast, jobs) -> list:
    """The studies in ``jobs`` worker processes (each single-threaded BLAS), in name order in
    the result, under one progress bar."""
    import multiprocessing
    import os
    from concurrent.futures import ProcessPoolExecutor, as_completed

    from .controllers.warmup import kernels_ready, start_background_warmup

    if not kernels_ready():
        start_background_warmup()  # once, here, not in every worker
    os.environ["SDREKIT_BACKGROUND_WARMUP"] = "0"
    done = {}
    with ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = {pool.submit(_one_study, study, out, fast): study for study in names}

        def collect(future, bar):
            report, seconds, cpu = future.result()
            _print_study(report, seconds, cpu, bar.console)
            done[report.name] = report

        progress(as_completed(futures), len(names), f"reproduce ({jobs} at a time)",
                 collect, label=lambda future: f"({futures[future]} done)")
    return [done[n] for n in names]


def _diag(text: str | None, size: int, default: float, name: str):
    import numpy as np

    if text is None:
        return default * np.eye(size)
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        fail(f"{name} must be comma-separated numbers, got {text!r}")
    if len(values) == 1:
        values = values * size
    if len(values) != size:
        fail(f"{name} needs {size} values (or one), got {len(values)}")
    if not all(np.isfinite(values)):
        fail(f"{name} must be finite, got {text!r}")
    return np.diag(values)


def _case_study(name: str):
    import sdrekit.systems as systems

    factories = {n: getattr(systems, n) for n in systems.CASES}
    key = normalize(name, sep="_")
    if key not in factories:
        fail(f"unknown system {name!r}; available: "
             f"{', '.join(sorted(n.replace('_', '-') for n in factories))}")
    return factories[key]()


_KINDS = ("sdre", "met-sdre", "kf")
_SOLVERS = ("newton", "fixed-point")
_REALS = ("double", "float")


def _check_choice(option: str, value: str, choices) -> str:
    if value not in choices:
        fail(f"{option} must be one of {', '.join(choices)}, got {value!r}")
    return value


@app.command("codegen")
def codegen_command(
    system: str = typer.Argument(..., help="A case study of sdrekit.systems: cartpole, "
                                           "double-pendulum, erdem, load-cell, "
                                           "vibratory-feeder."),
    out: Path = typer.Option(Path("codegen"), "--out", "-o", help="Output directory."),
    kind: str = typer.Option("sdre", "--kind", help="sdre, met-sdre or kf."),
    form: str = typer.Option(None, "--form", help="Parametrization name (default: the case's)."),
    q: str = typer.Option(None, "--q", help="Diagonal of Q (Qd for kf), comma-separated; "
                                            "default identity."),
    r: str = typer.Option(None, "--r", help="Diagonal of R (Rv for kf); default identity "
                                            "(0 for kf)."),
    dt: float = typer.Option(None, "--dt", help="Sample time: a discrete SDRE (Euler), required "
                                                "for kf."),
    solver: str = typer.Option("newton", "--solver", help="newton (Newton-Kleinman or Hewer) "
                                                          "or fixed-point (thesis (4.7))."),
    saturation: float = typer.Option(None, "--saturation", help="Input bound |u| <= value."),
    zone_state: str = typer.Option(None, "--zone-state", help="MET-SDRE: the state of the "
                                                              "linear zone |x_i| < bound."),
    zone_bound: float = typer.Option(None, "--zone-bound", help="MET-SDRE: the bound."),
    real: str = typer.Option("double", "--real", help="double or float."),
    prefix: str = typer.Option(None, "--prefix", help="Prefix of the C names."),
    check: bool = typer.Option(False, "--check", help="Compile it with gcc -Wall -Wextra "
                                                      "-std=c99 -pedantic -Werror (in a "
                                                      "temporary directory)."),
) -> None:
    """Generate the embedded C library of an SDRE, MET-SDRE or SDC Kalman filter."""
    import numpy as np

    _check_choice("--kind", kind, _KINDS)
    _check_choice("--solver", solver, _SOLVERS)
    _check_choice("--real", real, _REALS)
    for option, value in (("--dt", dt), ("--saturation", saturation),
                          ("--zone-bound", zone_bound)):
        if value is not None and not (np.isfinite(value) and value > 0):
            fail(f"{option} must be a positive number, got {value}")
    if prefix is not None and not prefix.isidentifier():
        fail(f"--prefix must be a C identifier, got {prefix!r}")
    output_dir(out)
    case = _case_study(system)
    if form is not None and form not in case.parametrizations:
        fail(f"{case.name} has parametrizations {', '.join(case.parametrizations)}; "
             f"--form {form!r} is not one of them")
    sdc = case.sdc if form is None else case[form]
    names = [str(s) for s in sdc.system.states]
    if kind == "kf":
        if dt is None:
            fail("--kind kf needs --dt (the filter's sample time)")
        if sdc.p == 0:
            fail(f"{case.name} has no outputs (no C matrix): a Kalman filter needs a measured "
                 "output; use --kind sdre")
    elif kind == "met-sdre" and (zone_state not in names or zone_bound is None):
        fail(f"--kind met-sdre needs --zone-state (one of {', '.join(names)}) and --zone-bound")
    elif sdc.m == 0:
        fail(f"{case.name} has no inputs: an SDRE needs one; use --kind kf")
    _structurally_possible(case.name, sdc, kind)
    obj = _design(kind, sdc, q=q, r=r, dt=dt, solver=solver, saturation=saturation,
                  zone=(names.index(zone_state), zone_bound) if kind == "met-sdre" else None)
    from . import codegen

    try:
        gen = codegen.generate_c(obj, out, real=real, prefix=prefix)
    except (TypeError, ValueError) as exc:
        fail(str(exc))
    console.print(f"{gen.c_path}, {gen.h_path}, {gen.readme_path}: {gen.design.method}, "
                  f"worst case ~{gen.budget['worst_case_ops']} multiply-adds per step",
                  highlight=False)
    if check:
        import tempfile

        from .codegen.build import build

        with tempfile.TemporaryDirectory(prefix="sdrekit-check-") as tmp:
            with console.status("compiling ..."):
                try:
                    build(gen, out=Path(tmp))
                except RuntimeError as exc:
                    fail(f"the generated C does not compile: {str(exc).splitlines()[0]}")
        console.print("[green]compiled with -Wall -Wextra -std=c99 -pedantic -Werror[/green] "
                      "(no build files left)")


def _structurally_possible(name: str, sdc, kind: str, *, samples: int = 64) -> None:
    """Refuse a design that cannot work anywhere: an SDRE on a pair (A(x), B(x)) that is
    uncontrollable, or a filter on a pair (A(x), C(x)) that is unobservable, at every one of
    ``samples`` seeded states in [-1, 1]^n (e.g. Erdem's A1, where A1 B = -B)."""
    import numpy as np

    from .analysis import controllability, observability

    X = np.random.default_rng(0).uniform(-1.0, 1.0, (samples, sdc.n))
    test, pair, what = ((observability, "(A(x), C(x))", "observable") if kind == "kf" else
                        (controllability, "(A(x), B(x))", "controllable"))
    result = test(sdc, X)
    if not np.any(result.rank == sdc.n):
        fail(f"{name} {sdc.name}: {pair} is not {what} at any of {samples} sampled states in "
             f"[-1, 1]^{sdc.n} (rank at most {int(np.max(result.rank))} < {sdc.n}); "
             f"{'a Kalman filter' if kind == 'kf' else 'an SDRE'} cannot work with it")


def _design(kind, sdc, *, q, r, dt, solver, saturation, zone):
    """The Python object codegen translates; a rejected option is a user error."""
    import numpy as np

    from .controllers import SDRE
    from .estimation import SDCKalmanFilter
    from .exceptions import ModelError, RiccatiError

    try:
        if kind == "kf":
            return SDCKalmanFilter(sdc, dt, _diag(q, sdc.n, 1.0, "--q"),
                                   _diag(r, sdc.p, 0.0, "--r"), np.zeros(sdc.n), np.eye(sdc.n),
                                   discretization="euler")
        obj = SDRE(sdc, _diag(q, sdc.n, 1.0, "--q"), _diag(r, sdc.m, 1.0, "--r"), dt=dt,
                   discretization="euler", solver="schur" if solver == "newton" else solver,
                   saturation=saturation)
        if kind == "met-sdre":
            from .controllers import METSDRE
            from .controllers.met_sdre import StateBound

            obj = METSDRE(obj, zone=StateBound(*zone))
        return obj
    except (ValueError, KeyError, ModelError, RiccatiError) as exc:
        fail(str(exc).strip("'\""))


@app.command()
def warmup() -> None:
    """Build the compiled Riccati kernels now (once per install; solver="auto" uses them)."""
    from .controllers.warmup import warmup as build

    with console.status("compiling the Riccati kernels (numba, once per install) ...") as status:
        seconds = build(say=lambda msg: status.update(msg))
    console.print(f"[green]compiled Riccati kernels ready ({seconds:.1f} s); solver='auto' "
                  "now uses them on every model[/green]")


@app.command()
def bench(
    quick: bool = typer.Option(False, "--quick", help="Small sizes (a smoke test, not figures)."),
    cold: bool = typer.Option(True, "--cold/--no-cold", help="Measure the cold start too."),
    json_out: Path = typer.Option(None, "--json", help="Also write the results as JSON."),
    plot: Path = typer.Option(None, "--plot", help="Write the per-n log-log plot (PNG)."),
    scaling: bool = typer.Option(True, "--scaling/--no-scaling",
                                 help="The per-n rows, n = 2..64 (compiles one model per n)."),
) -> None:
    """Time the compiled fast path against SciPy and python-control, all in this process."""
    if json_out is not None:
        if json_out.is_dir():
            fail(f"--json {json_out}: is a directory")
        output_dir(json_out.parent, option="--json")
    from threadpoolctl import threadpool_limits

    from .bench import render, run_bench
    from .bench.suite import load_average, timestamp

    wide = Console(width=max(console.width, 170), soft_wrap=True)
    wide.print(f"sdrekit bench, {timestamp()}, load average {load_average()}")
    with threadpool_limits(limits=1):  # small matrices: threaded BLAS only adds contention
        with wide.status("benchmarking ...") as status:
            result = run_bench(quick=quick, cold=cold, scaling=scaling,
                               progress=lambda msg: status.update(f"benchmarking: {msg}"))
    tables = render(result)
    wide.print(tables[0])
    wide.print(_goals_table(result, quick))
    for note in result.notes:
        wide.print(note)
    wide.print(f"load average after: {load_average()}")
    if json_out is not None:
        json_out.write_text(result.to_json())
        wide.print(f"written {json_out}")
    if plot is not None and result.scaling:
        from .bench.scaling import scaling_plot

        scaling_plot(result.scaling, plot)
        wide.print(f"written {plot}")


def _goals_table(result, quick: bool):
    """The speed goals in a user's words: what it means, what this machine did, the goal."""
    from rich.table import Table

    unit = {"us": " us per step", "x": " x faster", "1/s": " solves per second", "s": " s"}
    title = ("speed goals of the compiled path (on this machine)" +
             (" - quick mode: sizes too small to judge, run without --quick" if quick else ""))
    table = Table(title=title)
    for col in ("what", "measured", "goal", "reached"):
        table.add_column(col)
    words = (("n=2", "2-state (Erdem)"), ("n=4", "4-state (cart-pole)"),
             ("n=5", "5-state (cart-pole + motor)"), ("public API, median", "median"),
             ("batch CARE", "Riccati solves in a batch,"), (" vs ", " against "))
    for t in result.targets:
        better = t.sign
        what = t.name
        for old, new in words:
            what = what.replace(old, new)
        table.add_row(what, f"{t.measured:.3g}{unit.get(t.unit, ' ' + t.unit)}",
                      f"{better} {t.limit:g}{unit.get(t.unit, ' ' + t.unit)}",
                      ("yes" if t.met else "no") if not quick else
                      ("yes" if t.met else "no (quick mode)"))
    return table


# --- pil (processor-in-the-loop, issue 15) -----------------------------------------------------
def _pil_setup(system: str, controller: str, rate: float | None, x0_text: str | None):
    """``(model, controller, kwargs, labels, note)`` of one ``sdrekit pil`` run."""
    import numpy as np

    from .controllers import METSDRE, SDRE

    if controller not in ("sdre", "met-sdre", "kf"):
        fail(f"--controller must be sdre, met-sdre or kf, got {controller!r}")
    system = normalize(system, sep="_")
    case = _case_study(system)
    states = [str(s) for s in case.system.states]
    if controller == "kf":
        if system != "load_cell":
            fail("--controller kf runs the load-cell SDC-KF of Appendix C on a simulated "
                 "acquisition: use SYSTEM load_cell (or load-cell)")
        from .systems.acquisition import LoadCellSimulator
        from .systems.weighing import weight_filter

        fs = rate or 1.0 / case.Ts
        acq = LoadCellSimulator(fs=fs).run(0.05, seed=0)
        kf = weight_filter("Qa", Ts=1.0 / fs)
        return (case.augmented, kf, {"measurements": acq.signal, "dt": 1.0 / fs},
                [str(s) for s in case.augmented.system.states],
                f"SDC-KF Qa (5.12) at {fs:g} Hz on a simulated 50 g drop (LoadCellSimulator, "
                "seed 0)")
    if system == "cartpole":
        rate = rate or 50.0
        dt = 1.0 / rate
        solver = "fixed-point" if dt >= 0.02 else "schur"
        sdre = SDRE(case.sdc, np.diag([1e3, 1.0, 5e3, 1e2]), 1.0, dt=dt,
                    discretization="euler", solver=solver, saturation=12.0)
        x0 = np.array([0.0, 0.0, np.radians(10.0), 0.0])
        note = (f"thesis §4.3 / Appendix A: Q = diag(1e3, 1, 5e3, 1e2), R = 1, Euler, +-12 V, "
                f"{'fixed-point recursion (4.7)' if solver == 'fixed-point' else 'DARE (Hewer)'}"
                f" at {rate:g} Hz")
        zone = case.linear_zone()
    else:
        rate = rate or 100.0
        dt = 1.0 / rate
        n, m = case.sdc.n, case.sdc.m
        sdre = SDRE(case.sdc, np.eye(n), np.eye(m), dt=dt, discretization="euler")
        x0, zone = None, None
        note = f"Q = I, R = I, Euler DARE at {rate:g} Hz"
    if x0_text is not None:
        try:
            x0 = np.array([float(v) for v in x0_text.split(",")])
        except ValueError:
            fail(f"--x0 must be comma-separated numbers, got {x0_text!r}")
        if len(x0) != len(states):
            fail(f"--x0 needs {len(states)} values ({', '.join(states)}), got {len(x0)}")
    if x0 is None:
        fail(f"{system} needs --x0 ({len(states)} values: {', '.join(states)})")
    ctl = sdre if controller == "sdre" else (METSDRE(sdre, zone=zone) if zone is not None
                                             else METSDRE(sdre))
    return case.sdc, ctl, {"x0": x0, "dt": dt}, states, note


@app.command("pil")
def pil_command(
    system: str = typer.Argument(..., help="cartpole (sdre, met-sdre), load_cell (kf), or another "
                                 "case study of sdrekit.systems (sdre, met-sdre with --x0)."),
    controller: str = typer.Option("sdre", "--controller", help="sdre, met-sdre or kf."),
    real: str = typer.Option("float", "--real", help="float or double (the generated step)."),
    rate: float = typer.Option(None, "--rate", help="Sample rate [Hz]; default the thesis's "
                               "(cart-pole 50 Hz, load cell 200 Hz)."),
    t_final: float = typer.Option(10.0, "--t-final", help="Horizon of a closed loop [s]."),
    x0: str = typer.Option(None, "--x0", help="Initial state, comma-separated (default for the "
                           "cart-pole: 10 deg)."),
    out: Path = typer.Option(Path("pil"), "--out", "-o", help="Report directory."),
) -> None:
    """Run a generated controller with its plant on an emulated Cortex-M4F (QEMU mps2-an386);
    compare with Python and report instructions per step, code size and stack."""
    from .codegen import pil
    from .codegen.pil_report import write_report
    from .codegen.target import TargetError

    _check_choice("--real", real, ("float", "double"))
    if rate is not None and not (rate > 0 and rate < float("inf")):
        fail(f"--rate must be a positive number, got {rate}")
    if not (t_final > 0 and t_final < float("inf")):
        fail(f"--t-final must be a positive number, got {t_final}")
    output_dir(out)
    model, ctl, kwargs, _labels, note = _pil_setup(system, controller, rate, x0)
    console.print(f"{system} {controller} ({real}): {note}")
    try:
        with console.status("building and running on the emulated Cortex-M4F ..."):
            if controller == "kf":
                run = pil(model, ctl, real=real, out_dir=out / "build", **kwargs)
            else:
                run = pil(model, ctl, kwargs["x0"], t_final, kwargs["dt"], real=real,
                          out_dir=out / "build")
    except (TargetError, ValueError, TypeError) as exc:
        fail(str(exc))
    console.print(run.summary(), markup=False, highlight=False)
    report = write_report([run], out, title=f"Processor-in-the-loop: {system} {controller} "
                          f"({real})")
    console.print(f"report: {report}")
    if not run.matches:
        raise typer.Exit(1)

# -- sdrekit cache (trust lane; self-contained) -----------------------------------------------
cache_app = typer.Typer(add_completion=False, no_args_is_help=True,
                        help="The disk cache of generated model code.")
app.add_typer(cache_app, name="cache")


@cache_app.command("info")
def cache_info_command() -> None:
    """Where the cache is, how many files and bytes it holds."""
    from .model.compiled import cache_info

    info = cache_info()
    typer.echo(f"path:    {info['path']}\nsources: {info['sources']}\nfiles:   {info['files']}\n"
               f"bytes:   {info['bytes']}")


@cache_app.command("clear")
def cache_clear_command() -> None:
    """Delete every generated model source and its compiled code."""
    from .model.compiled import cache_dir, clear_cache

    removed = clear_cache()
    typer.echo(f"removed {removed} files from {cache_dir() / 'numba'}")


# -- sdrekit sweep (regions of attraction) -------------------------------------------------------
_SWEEP_DEFAULTS = {  # the thesis's weights and bound where a case has them (Appendix A)
    "cartpole": dict(q="1e3,1,5e3,1e2", r="1", saturation=12.0, bound=("phi=1.5707963",)),
}


def _grid_option(text: str):
    """``NAME=LOW:HIGH:NUM[:deg]`` -> (name, values in the state's units)."""
    import numpy as np

    name, sep, spec = text.partition("=")
    parts = spec.split(":")
    if not sep or len(parts) not in (3, 4) or (len(parts) == 4 and parts[3] != "deg"):
        raise typer.BadParameter(f"--grid must be NAME=LOW:HIGH:NUM or NAME=LOW:HIGH:NUM:deg, "
                                 f"got {text!r}")
    try:
        low, high, num = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise typer.BadParameter(f"--grid {text!r}: LOW, HIGH must be numbers and NUM an "
                                 "integer") from None
    if num < 1:
        raise typer.BadParameter(f"--grid {text!r}: NUM must be at least 1")
    values = np.linspace(low, high, num)
    return name.strip(), (np.radians(values) if len(parts) == 4 else values), len(parts) == 4


def _pairs(options, what):
    out = {}
    for text in options or ():
        name, sep, value = text.partition("=")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            raise typer.BadParameter(f"{what} must be NAME=VALUE, got {text!r}") from None
        if not sep:
            raise typer.BadParameter(f"{what} must be NAME=VALUE, got {text!r}")
    return out


def _generated_controller(ctrl, real: str, out: Path):
    """The generated C form of ``ctrl`` in ``real``, its sources beside the store."""
    from .codegen import CController, generate_c

    why = ""
    if real not in ("double", "float"):
        why = f"--generated must be double or float, got {real!r}"
    elif not hasattr(ctrl, "sdc") and not hasattr(ctrl, "sdre"):
        why = "--generated needs --controller sdre or met-sdre (an LQR has no Riccati step)"
    if not why:
        try:
            return CController(generate_c(ctrl, out.with_name(f"{out.stem}_c_{real}"),
                                          real=real))
        except (RuntimeError, ValueError, TypeError, OSError) as exc:
            why = f"--generated: {exc}"
    console.print(f"[red]{why}[/red]")
    raise typer.Exit(2)


@app.command("sweep")
def sweep_command(
    system: str = typer.Argument(..., help="A case study of sdrekit.systems, e.g. 'cartpole'."),
    controller: str = typer.Option("sdre", "--controller", help="sdre, lqr or met-sdre."),
    grid: list[str] = typer.Option(..., "--grid", help="NAME=LOW:HIGH:NUM[:deg], repeatable: "
                                   "the gridded initial states (':deg': values in degrees)."),
    fixed: list[str] = typer.Option(None, "--fixed", help="NAME=VALUE: another state's initial "
                                    "value (default 0)."),
    t_final: float = typer.Option(10.0, "--t-final", help="Horizon [s]."),
    dt: float = typer.Option(0.001, "--dt", help="Sample time of the loop [s] (RK4 plant)."),
    form: str = typer.Option(None, "--form", help="Parametrization name (default: the case's)."),
    q: str = typer.Option(None, "--q", help="Diagonal of Q (default: the case's, or identity)."),
    r: str = typer.Option(None, "--r", help="Diagonal of R (default: the case's, or identity)."),
    saturation: float = typer.Option(None, "--saturation", help="Input bound |u| <= value "
                                     "(default: the case's, e.g. 12 V for the cart-pole)."),
    band: float = typer.Option(1e-2, "--band", help="Converged: every |x_i| <= band ..."),
    dwell: float = typer.Option(0.5, "--dwell", help="... for this many seconds."),
    bound: list[str] = typer.Option(None, "--bound", help="NAME=VALUE: stop a trajectory once "
                                    "|x_NAME| > VALUE (default: the case's, e.g. phi=pi/2 for "
                                    "the cart-pole: the pendulum fell)."),
    out: Path = typer.Option(Path("roa.zarr"), "--out", "-o", help="Zarr store (a rerun "
                             "resumes); the map is written beside it as .png."),
    scheduler: str = typer.Option(None, "--scheduler", help="Dask scheduler address (default: "
                                  "all cores of this machine)."),
    generated: str = typer.Option(None, "--generated", help="double or float: sweep the "
                                  "generated C code of the SDRE / MET-SDRE design (built with "
                                  "gcc) instead of its Python step."),
) -> None:
    """Region of attraction of a case study's closed loop on a grid of initial states."""
    import numpy as np

    from .analysis import region_of_attraction
    from .controllers import LQR, METSDRE, SDRE

    case = _case_study(system)
    sdc = case.sdc if form is None else case[form]
    defaults = _SWEEP_DEFAULTS.get(system, {})
    Q = _diag(q or defaults.get("q"), sdc.n, 1.0, "--q")
    R = _diag(r or defaults.get("r"), sdc.m, 1.0, "--r")
    sat = saturation if saturation is not None else defaults.get("saturation")
    compiled = sdc.compiled()
    if controller == "lqr":
        ctrl = LQR.from_system(sdc.system, Q, R, saturation=sat)
    elif controller in ("sdre", "met-sdre"):
        ctrl = SDRE(compiled, Q, R, saturation=sat)
        if controller == "met-sdre":
            try:
                ctrl = METSDRE(ctrl)
            except ValueError as exc:
                raise typer.BadParameter(str(exc)) from None
    else:
        raise typer.BadParameter(f"--controller must be sdre, lqr or met-sdre, got "
                                 f"{controller!r}")
    if generated is not None:
        ctrl = _generated_controller(ctrl, generated, out)
    axes, degrees = {}, {}
    for text in grid:
        name, values, deg = _grid_option(text)
        axes[name] = values
        degrees[name] = deg
        unit = "deg" if deg else "in the state's units (append :deg for degrees)"
        shown = np.degrees(values) if deg else values
        console.print(f"{name}: {values.size} values from {shown[0]:g} to {shown[-1]:g} {unit}")
    start = time.perf_counter()
    try:
        roa = region_of_attraction(compiled, ctrl, axes, fixed=_pairs(fixed, "--fixed"),
                                   t_final=t_final, dt=dt, band=band, dwell=dwell,
                                   bounds=_pairs(bound or defaults.get("bound"), "--bound") or None,
                                   out=out,
                                   client=scheduler)
    except (TypeError, ValueError, ConnectionError) as exc:
        console.print(f"[red]{exc}[/red]")
        raise typer.Exit(2) from exc
    elapsed = time.perf_counter() - start
    n = int(roa.data.converged.size)
    console.print(f"{n} trajectories, {100 * roa.fraction:.1f} % converged, {elapsed:.1f} s -> "
                  f"{out}")
    if len(axes) == 2:
        fig = roa.figure(scale={k: 180 / np.pi for k, d in degrees.items() if d},
                         labels={k: f"{k} [deg]" for k, d in degrees.items() if d},
                         title=f"{system}, {controller}"
                               f"{f' (generated C, {generated})' if generated else ''}: "
                               f"{100 * roa.fraction:.1f} % of the grid converged")
        png = out.with_suffix(".png")
        fig.savefig(png, dpi=120, bbox_inches="tight")
        console.print(f"map -> {png}")

"""Execution time and instruction counts of generated steps, beside the Python reference.

Timing runs in C (``clock_gettime`` around a pass over a recorded closed-loop trajectory), so no
ctypes overhead is counted; each figure is the median over passes, and the Python step is timed
in the same process on the same inputs, so the ratio is what to read on a noisy machine.
Instruction counts come from ``valgrind --tool=callgrind``, one dump per step.
"""

from __future__ import annotations

import ctypes
import re
import shutil
import subprocess
import tempfile
import time
from importlib import resources
from pathlib import Path

import numpy as np

from .build import GCC_FLAGS, build
from .generate import GeneratedC

__all__ = ["time_c_steps", "time_python_steps", "callgrind_steps", "bench_case", "bench_rows",
           "format_rows"]


def _driver(gen: GeneratedC, workdir: Path) -> Path:
    d, p, pu = gen.design, gen.prefix, gen.prefix.upper()
    text = resources.files("sdrekit.codegen").joinpath("templates", "bench_driver.c").read_text()
    if gen.is_observer:
        step = (f"    int flags = {p}_step(&bench_state, v, NULL);\n"
                f"    out[0] = bench_state.x[{pu}_N - 1];\n    return flags;")
        fields = {"BENCH_STEP": step, "BENCH_IN": f"{pu}_NY", "BENCH_OUT": "1",
                  "BENCH_ITERS": "1"}
        if d.m:
            raise ValueError("the benchmark feeds measurements only: use a filter without input")
    else:
        fields = {"BENCH_STEP": f"    return {p}_step(&bench_state, v, out);",
                  "BENCH_IN": f"{pu}_N", "BENCH_OUT": f"{pu}_M",
                  "BENCH_ITERS": "bench_state.iterations"}
    for key, value in fields.items():
        text = text.replace(f"@{key}@", value)
    path = workdir / f"{p}_bench.c"
    path.write_text(text.replace("@P@", p).replace("@PU@", pu))
    return path


def _np_real(gen):
    return np.float64 if gen.real == "double" else np.float32


def time_c_steps(gen: GeneratedC, inputs, *, repeats: int = 200, workdir=None) -> dict:
    """Time ``<prefix>_step`` over ``inputs`` (states, or measurements for a filter).

    Returns
    -------
    dict
        ``ns_median`` and ``ns_min`` per step (over passes), ``iterations`` and ``flags`` per
        step (from an untimed pass).
    """
    work = Path(workdir or tempfile.mkdtemp(prefix="sdrekit-bench-"))
    work.mkdir(parents=True, exist_ok=True)
    so = build(gen, out=work, extra_sources=[_driver(gen, work)], name=f"{gen.prefix}_bench")
    lib = ctypes.CDLL(str(so))
    real = ctypes.c_double if gen.real == "double" else ctypes.c_float
    fn = lib[f"{gen.prefix}_bench"]
    fn.restype = ctypes.c_double
    fn.argtypes = [ctypes.POINTER(real), ctypes.c_int, ctypes.c_int,
                   ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_int),
                   ctypes.POINTER(ctypes.c_int)]
    data = np.ascontiguousarray(inputs, dtype=_np_real(gen))
    count = data.shape[0]
    out = np.zeros(repeats)
    iters = np.zeros(count, dtype=np.intc)
    flags = np.zeros(count, dtype=np.intc)
    fn(data.ctypes.data_as(ctypes.POINTER(real)), count, repeats,
       out.ctypes.data_as(ctypes.POINTER(ctypes.c_double)),
       iters.ctypes.data_as(ctypes.POINTER(ctypes.c_int)),
       flags.ctypes.data_as(ctypes.POINTER(ctypes.c_int)))
    return {"ns_median": float(np.median(out)), "ns_min": float(out.min()),
            "iterations": iters.astype(int), "flags": flags.astype(int)}


def time_python_steps(obj, inputs, *, repeats: int = 5, observer: bool = False) -> dict:
    """Median and minimum seconds per step of the Python ``obj`` over ``inputs`` (from reset)."""
    per_pass = []
    for _ in range(repeats):
        obj.reset()
        start = time.perf_counter()
        for v in inputs:
            obj.step(v) if observer else obj(v)
        per_pass.append((time.perf_counter() - start) / len(inputs))
    return {"s_median": float(np.median(per_pass)), "s_min": float(np.min(per_pass))}


def callgrind_steps(gen: GeneratedC, inputs, *, workdir=None) -> np.ndarray | None:
    """Instructions executed by each ``<prefix>_step`` call (callgrind, ``-O2``), or ``None``
    when valgrind is not installed."""
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        return None
    work = Path(workdir or tempfile.mkdtemp(prefix="sdrekit-cg-"))
    work.mkdir(parents=True, exist_ok=True)
    exe = work / f"{gen.prefix}_cg"
    cmd = ["gcc", *GCC_FLAGS[:1], "-g", "-std=c99", f"-I{gen.out_dir}", "-o", str(exe),
           str(gen.c_path), str(_driver(gen, work)), "-lm"]
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    data = np.ascontiguousarray(inputs, dtype=_np_real(gen))
    blob = work / "inputs.bin"
    blob.write_bytes(np.array([data.shape[0]], dtype=np.intc).tobytes() + data.tobytes())
    out = work / "cg.out"
    subprocess.run([valgrind, "--tool=callgrind", f"--callgrind-out-file={out}",
                    f"--toggle-collect={gen.prefix}_step", f"--dump-after={gen.prefix}_step",
                    str(exe), str(blob)], check=True, capture_output=True, text=True)
    counts = []
    for dump in sorted(work.glob("cg.out.*"), key=lambda p: int(p.suffix[1:] or 0)):
        match = re.search(r"^summary:\s+(\d+)", dump.read_text(), re.M)
        if match and int(match.group(1)) > 0:
            counts.append(int(match.group(1)))
    return np.array(counts[:data.shape[0]])


def bench_case(label: str, gen: GeneratedC, reference, inputs, *, repeats: int = 200,
               python_repeats: int = 3, instructions: bool = True) -> dict:
    """One benchmark row: C and Python time per step, their ratio, iterations, instructions.

    Parameters
    ----------
    gen : GeneratedC
        The generated library of ``reference``.
    reference : Controller or SDCKalmanFilter
        The Python implementation, timed on the same ``inputs``.
    """
    c = time_c_steps(gen, inputs, repeats=repeats)
    py = time_python_steps(reference, inputs, repeats=python_repeats,
                           observer=gen.is_observer)
    row = {"case": label, "n": gen.design.n, "method": gen.design.method, "real": gen.real,
           "c_us": c["ns_median"] / 1e3, "python_us": py["s_median"] * 1e6,
           "speedup": py["s_median"] * 1e9 / c["ns_median"],
           "iter_mean": float(np.mean(c["iterations"])), "iter_max": int(c["iterations"].max()),
           "iter_budget": int(gen.budget.get("max_iterations_first",
                                             gen.budget["max_iterations"])),
           "steps": len(inputs)}
    if instructions:
        ir = callgrind_steps(gen, inputs)
        if ir is not None and ir.size == len(inputs):
            row["ir_mean"] = float(ir.mean())
            row["ir_max"] = int(ir.max())
            its = c["iterations"]
            if np.ptp(its) > 0:
                slope, base = np.polyfit(its, ir, 1)
                row["ir_budget"] = int(base + slope * row["iter_budget"])
            else:
                row["ir_budget"] = int(ir.max())
    return row


def bench_rows(cases, *, reals=("double", "float"), repeats: int = 200,
               instructions: bool = True, workdir=None) -> list[dict]:
    """Generate, compile and benchmark each case in each arithmetic (for ``sdrekit bench``).

    Parameters
    ----------
    cases : iterable of ``(label, reference, inputs)`` or ``(label, reference, inputs, options)``
        A Python controller or SDC Kalman filter, the states (or measurements) to step through,
        typically a closed-loop trajectory of the reference, and keyword options of
        :func:`~sdrekit.codegen.generate_c` (e.g. ``tol`` to force the full budget).
    """
    from .generate import generate_c

    root = Path(workdir or tempfile.mkdtemp(prefix="sdrekit-bench-"))
    rows = []
    for k, (label, reference, inputs, *options) in enumerate(cases):
        for real in reals:
            slug = re.sub(r"[^A-Za-z0-9]+", "_", f"{k}_{label}_{real}").strip("_").lower()
            gen = generate_c(reference, root / slug, real=real, prefix=f"b_{slug}",
                             **(options[0] if options else {}))
            rows.append(bench_case(label, gen, reference, inputs, repeats=repeats,
                                   instructions=instructions))
    return rows


def format_rows(rows: list[dict]) -> str:
    """A Markdown table of :func:`bench_case` rows."""
    head = ("| case | n | method | real | C us/step | Python us/step | Python/C | iterations "
            "mean / max / budget | instructions mean / max / at budget |")
    lines = [head, "|" + "---|" * 9]
    for r in rows:
        ir = (f"{r['ir_mean']:.0f} / {r['ir_max']} / {r['ir_budget']}" if "ir_mean" in r
              else "n/a")
        lines.append(f"| {r['case']} | {r['n']} | {r['method']} | {r['real']} | "
                     f"{r['c_us']:.3f} | {r['python_us']:.1f} | {r['speedup']:.0f} | "
                     f"{r['iter_mean']:.2f} / {r['iter_max']} / {r['iter_budget']} | {ir} |")
    return "\n".join(lines)

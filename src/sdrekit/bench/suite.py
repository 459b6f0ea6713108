"""The benchmark suite behind ``sdrekit bench``: per-step times, batch throughput, a long
simulation and the cold start, each beside its baseline, all measured in one process.

Machines running these are often shared: absolute figures move with the load, ratios against
the baselines of the same run much less.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from ..controllers import LQR, METSDRE, SDRE
from ..estimation import SDCKalmanFilter
from ..riccati import care_batch
from ..sim import simulate
from .baselines import control_available, control_step, lambdify_step
from .models import cartpole, pendulum_chain
from .timing import Timing, time_block, time_calls

__all__ = ["Row", "Target", "BenchResult", "run_bench", "CARTPOLE_Q"]

CARTPOLE_Q = np.diag([1e3, 1.0, 5e3, 1e2])
"""Appendix A's state weights (the four mechanical states); R = 1."""


@dataclass(frozen=True)
class Row:
    """One measurement: per-call ``timing`` (us) or a ``value`` in ``unit``; ``ratio`` is the
    baseline's time (or this row's throughput) over this row's, when there is a baseline."""

    group: str
    name: str
    n: int
    timing: Timing | None = None
    value: float | None = None
    unit: str = "us"
    ratio: float | None = None
    baseline: str = ""
    note: str = ""


@dataclass(frozen=True)
class Target:
    """A done-means figure: what was measured against what was asked."""

    name: str
    measured: float
    limit: float
    unit: str
    met: bool

    @property
    def sign(self) -> str:
        """``">="`` for a speed-up or a rate (asked at least ``limit``), else ``"<="``."""
        return ">=" if self.unit in ("x", "1/s", "steps/s") else "<="


@dataclass
class BenchResult:
    rows: list = field(default_factory=list)
    targets: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    scaling: dict = field(default_factory=dict)

    def add(self, *rows):
        self.rows.extend(rows)
        return rows[0] if len(rows) == 1 else rows

    def find(self, group, name) -> Row:
        return next(r for r in self.rows if r.group == group and r.name == name)

    def to_json(self) -> str:
        def enc(o):
            if isinstance(o, (Row, Target, Timing)):
                return o.__dict__
            raise TypeError(type(o))

        return json.dumps({"rows": self.rows, "targets": self.targets, "notes": self.notes,
                           "scaling": self.scaling}, default=enc, indent=1)


def _closed_loop_states(fast, Q, R, x0, seconds, dt):
    ctrl = SDRE(fast, Q, R, saturation=12.0)
    traj = simulate(fast, ctrl, x0, seconds, dt=dt, integrator="rk4")
    return [np.ascontiguousarray(x) for x in traj.x], traj


def _ratio(base: Row, row: Row) -> Row:
    return Row(row.group, row.name, row.n, row.timing, row.value, row.unit,
               base.timing.median / row.timing.median, base.name, row.note)


def _per_step(result, group, sdc, Q, R, states, *, slow_states, kf=False, extras=True):
    n = sdc.n
    fast = sdc.compiled()
    rows = {}
    control = control_available()

    def add(name, fn, inputs=states, rounds=1, note=""):
        rows[name] = Row(group, name, n, time_calls(fn, inputs, rounds=rounds), note=note)

    add("lambdify + SciPy CARE", lambdify_step(sdc, Q, R), slow_states)
    if control:
        add(f"lambdify + control.lqr ({control})", control_step(sdc, Q, R), slow_states)
    add("SDRE schur (NumPy model)", SDRE(sdc, Q, R, solver="schur"), slow_states)
    if extras:
        add("SDRE newton (NumPy model)", SDRE(sdc, Q, R, solver="newton"), slow_states,
            note="Python-evaluated A(x), B(x); compiled warm Newton")
    fused = SDRE(fast, Q, R)
    add("SDRE fused CARE (auto)", fused, note="one compiled call per step")
    if extras:
        add("SDRE fused DARE zoh 1 kHz (auto)", SDRE(fast, Q, R, dt=1e-3),
            note="Hewer from the previous step")
        x0 = np.zeros(n)
        add("LQR", LQR(fast.A(x0), fast.B(x0), Q, R))
        add("MET-SDRE (LQR inside |phi| < 4 deg)", METSDRE(SDRE(fast, Q, R)),
            note="sk.METSDRE on the fused SDRE")
        c_row = _generated_c(group, sdc, Q, R, states)
        if c_row is not None:
            rows[c_row.name] = c_row
        # the thesis's rate (Appendix A, Ts = 0.02 s): at 1 kHz the recursion's 100 + 20
        # iterations do not converge and the (checked) step fails
        fp = SDRE(sdc, Q, R, dt=0.02, solver="fixed-point",
                  fixed_point_maxiter=(100, 20))
        exact = SDRE(fast, Q, R, dt=0.02)
        errs = []
        for x in slow_states:
            fp(x)
            _, S_fp, _ = fp.gain(x)
            _, S_ex, _ = exact.gain(x)
            errs.append(np.linalg.norm(S_fp - S_ex) / np.linalg.norm(S_ex))
        fp.reset()
        add("SDRE fixed-point DARE at 50 Hz, 20 it/step (4.7)", fp, slow_states,
            note=f"error in P: median {np.median(errs):.1e}, p90 {np.percentile(errs, 90):.1e}")
    if kf:
        H_states = states
        args = (1e-3, 1e-6 * np.eye(n), np.diag([2.4655e-6, 6.4831e-9]), np.zeros(n),
                1e-4 * np.eye(n))
        ys = [np.array([x[0], x[2]]) for x in H_states]
        u = np.array([0.5])
        kf_fast = SDCKalmanFilter(fast, *args, discretization="euler")
        kf_slow = SDCKalmanFilter(sdc, *args, discretization="euler")
        rows["SDC-KF step fused"] = Row(group, "SDC-KF step fused", n,
                                        time_calls(lambda y: kf_fast.step(y, u), ys))
        rows["SDC-KF step (NumPy model)"] = Row(group, "SDC-KF step (NumPy model)", n,
                                                time_calls(lambda y: kf_slow.step(y, u),
                                                           ys[:len(slow_states)]))
    base = rows["lambdify + SciPy CARE"]
    for name, row in rows.items():
        if name == base.name:
            result.add(row)
        elif row.timing is None:  # the generated C, timed inside C
            result.add(Row(row.group, row.name, row.n, None, row.value, row.unit,
                           base.timing.median / row.value, base.name, row.note))
        elif name.startswith("SDC-KF step fused"):
            result.add(_ratio(rows["SDC-KF step (NumPy model)"], row))
        elif name.startswith("SDC-KF"):
            result.add(row)
        else:
            result.add(_ratio(base, row))
    return rows


def _generated_c(group, sdc, Q, R, states):
    """The generated C SDRE step (sk.codegen, Newton-Kleinman), timed inside C on the same
    states; None when no C compiler is on the PATH."""
    import shutil

    if shutil.which("gcc") is None and shutil.which("cc") is None:
        return None
    import tempfile

    from ..codegen import generate_c
    from ..codegen.bench import time_c_steps

    with tempfile.TemporaryDirectory(prefix="sdrekit-bench-c-") as work:
        gen = generate_c(SDRE(sdc, Q, R), f"{work}/src", prefix="bench_sdre")
        timed = time_c_steps(gen, np.array(states), repeats=50, workdir=f"{work}/build")
    its = timed["iterations"]
    return Row(group, "generated C SDRE step (double, gcc -O2)", sdc.n,
               value=timed["ns_median"] / 1e3, unit="us",
               note=f"Newton iterations per step: mean {its.mean():.1f}, max {its.max()}")


def _grid(sdc, index_a, index_b, span_a, span_b, N):
    side = int(np.sqrt(N))
    a = np.linspace(-span_a, span_a, side)
    b = np.linspace(-span_b, span_b, side)
    states = np.zeros((side * side, sdc.n))
    k = 0
    for i, va in enumerate(a):
        for vb in (b if i % 2 == 0 else b[::-1]):  # a snake: neighbours stay neighbours
            states[k, index_a], states[k, index_b] = va, vb
            k += 1
    return states


def _batch(result, label, sdc, Q, R, states, loop_count):
    import scipy.linalg as sla

    fast = sdc.compiled()
    A, B = fast.A_batch(states), fast.B_batch(states)
    care_batch(A[:100], B[:100], Q, R)  # warm-up
    seconds = time_block(lambda: care_batch(A, B, Q, R), repeats=2)
    rate = A.shape[0] / seconds
    R2 = np.atleast_2d(R)
    loop = time_block(lambda: [sla.solve_continuous_are(A[k], B[k], Q, R2)
                               for k in range(loop_count)], repeats=1) / loop_count
    paths = care_batch(A, B, Q, R).path
    names, counts = np.unique(paths.astype(str), return_counts=True)
    share = ", ".join(f"{100 * c / paths.size:.0f}% {p}" for p, c in zip(names, counts,
                                                                        strict=True))
    result.add(Row("batch", f"SciPy CARE loop {label}", sdc.n, value=1 / loop, unit="1/s"))
    result.add(Row("batch", f"care_batch {label}", sdc.n, value=rate, unit="1/s",
                   ratio=rate * loop, baseline=f"SciPy CARE loop {label}",
                   note=f"N = {A.shape[0]}: {share}"))
    ctrl = SDRE(fast, Q, R)
    seconds = time_block(lambda: ctrl.gain_batch(states), repeats=1)
    result.add(Row("batch", f"SDRE.gain_batch {label}", sdc.n, value=A.shape[0] / seconds,
                   unit="1/s", note="model evaluation + solve + eigenvalues"))
    return rate


def _simulation(result, fast, seconds):
    x0 = [0.0, 0.0, np.deg2rad(6), 0.0]
    ctrl = SDRE(fast, CARTPOLE_Q, 1.0, saturation=12.0)
    simulate(fast, ctrl, x0, 0.05, dt=1e-3, integrator="rk4")  # warm-up
    wall = time_block(lambda: simulate(fast, ctrl, x0, seconds, dt=1e-3, integrator="rk4"),
                      repeats=2)
    short = 0.1
    slow = time_block(lambda: simulate(fast.sdc, SDRE(fast.sdc, CARTPOLE_Q, 1.0, saturation=12.0,
                                                      solver="schur"), x0, short, dt=1e-3),
                      repeats=1) * seconds / short
    result.add(Row("simulation", "solve_ivp + SDRE schur (scaled from 0.1 s)", 4, value=slow,
                   unit="s"))
    result.add(Row("simulation", f"{seconds:g} s at 1 kHz: fused SDRE + compiled RK4", 4,
                   value=wall, unit="s", ratio=slow / wall,
                   baseline="solve_ivp + SDRE schur (scaled from 0.1 s)"))
    return wall


_COLD = """
import json, time
t0 = time.perf_counter()
import numpy as np
import sdrekit as sk
t1 = time.perf_counter()
from sdrekit.bench.models import cartpole
sdc = cartpole()
t2 = time.perf_counter()
ctrl = sk.SDRE(sdc.compiled(), np.diag([1e3, 1.0, 5e3, 1e2]), 1.0)
u = ctrl(np.array([0.0, 0.0, 0.1, 0.0]))
t3 = time.perf_counter()
print(json.dumps({"import": t1 - t0, "model": t2 - t1, "first": t3 - t2}))
"""


def _cold_start(result):
    src = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([src, os.environ.get("PYTHONPATH", "")])}
    runs = []
    for _ in range(2):  # the first run may fill the disk cache
        out = subprocess.run([sys.executable, "-c", _COLD], capture_output=True, text=True,
                             env=env, check=True)
        runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
    t = runs[-1]
    result.add(Row("cold start", "import sdrekit", 4, value=t["import"], unit="s"))
    result.add(Row("cold start", "cart-pole System + SDC (SymPy, verification)", 4,
                   value=t["model"], unit="s"))
    result.add(Row("cold start", "first compiled call (load cache, workspace, step)", 4,
                   value=t["first"], unit="s"))
    return t["import"] + t["first"], t


def _plain_path(result, quick: bool):
    """The default a new user meets: ``sk.SDRE(sdc, Q, R)`` on a plain (NumPy-evaluated) SDC,
    per step and over a 10 s simulation, beside the same controller with ``solver="schur"``
    (the default before issue 16). Returns the per-step speed-ups at n = 2 and n = 4."""
    from ..systems import erdem

    e = erdem()["A2"]
    c4 = cartpole()
    cases = ((e, 2 * np.eye(2), 0.5, [5.0, 5.0], None),             # thesis §4.2, Erdem A2
             (c4, CARTPOLE_Q, 1.0, [0.0, 0.0, np.deg2rad(6), 0.0], 0.01))
    seconds = 2.0 if quick else 10.0
    speedups = {}
    for sdc, Q, R, x0, dt in cases:
        n, group = sdc.n, f"plain SDC n={sdc.n}"
        slow, ref = _timed_simulation(sdc, Q, R, x0, seconds, dt, "schur")
        states = [np.ascontiguousarray(x) for x in ref.x[:: 2 if quick else 1]][:400]
        auto = SDRE(sdc, Q, R)
        base = Row(group, "SDRE schur (NumPy model)", n, time_calls(
            SDRE(sdc, Q, R, solver="schur"), states))
        row = Row(group, f"SDRE default ({auto.mode})", n, time_calls(auto, states),
                  note="sk.SDRE(sdc, Q, R) on a plain SDC")
        result.add(base, _ratio(base, row))
        speedups[n] = base.timing.median / row.timing.median
        how = "solve_ivp" if dt is None else f"solve_ivp per {dt * 1e3:g} ms sample"
        fast, traj = _timed_simulation(sdc, Q, R, x0, seconds, dt, "auto")
        if not np.isclose(traj.cost(Q, R), ref.cost(Q, R), rtol=1e-8):
            raise AssertionError(f"{group}: the default's cost {traj.cost(Q, R)} differs from "
                                 f"Schur's {ref.cost(Q, R)}")
        name = f"{seconds:g} s simulation ({how}): SDRE schur"
        result.add(Row(group, name, n, value=slow, unit="s"))
        result.add(Row(group, f"{seconds:g} s simulation ({how}): SDRE default", n, value=fast,
                       unit="s", ratio=slow / fast, baseline=name))
    return speedups


def _timed_simulation(sdc, Q, R, x0, seconds, dt, solver):
    ctrl = SDRE(sdc, Q, R, solver=solver)
    t0 = time.perf_counter()
    traj = simulate(sdc, ctrl, x0, seconds, dt=dt)
    return time.perf_counter() - t0, traj


_QUICKSTART = """
import time
t0 = time.perf_counter()
import numpy as np, sympy as sp, sdrekit as sk

x1, x2, u = sp.symbols("x1 x2 u")
plant = sk.System(states=[x1, x2], inputs=[u],
                  f=[-x1 + x1*x2**2, -x2], g=[[0], [x1]], name="erdem")
sdc = sk.SDC(plant, A=[[-1, x1*x2], [0, -1]])
ctrl = sk.SDRE(sdc, Q=10*np.eye(2), R=1.0)
K, S, E = ctrl.gain([2.0, 2.0])
traj = sk.simulate(sdc, ctrl, x0=[5.0, 5.0], t_final=10.0)
cost = traj.cost(Q=2*np.eye(2), R=0.5)
print(time.perf_counter() - t0, cost, ctrl.mode)
"""


def _quick_start_once(env) -> tuple[float, str]:
    out = subprocess.run([sys.executable, "-c", _QUICKSTART], capture_output=True, text=True,
                         env=env, check=True)
    wall, _, mode = out.stdout.split()
    return float(wall), mode


_SPIN = "while True:\n    pass\n"


def _quick_start(result, *, busy: int = 4, repeats: int = 2):
    """The README quick start end to end in a fresh process (warm caches, the user's default
    BLAS threads: no OPENBLAS_NUM_THREADS), quiet and beside ``busy`` spinning processes that
    are started and stopped here. Returns ``(quiet, busy)`` seconds (best of ``repeats``)."""
    src = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    env = {k: v for k, v in os.environ.items()
           if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}
    env["PYTHONPATH"] = os.pathsep.join(p for p in (src, os.environ.get("PYTHONPATH")) if p)
    _, mode = _quick_start_once(env)  # fills the disk caches
    quiet = min(_quick_start_once(env)[0] for _ in range(repeats))
    spinners = [subprocess.Popen([sys.executable, "-c", _SPIN], stdin=subprocess.DEVNULL)
                for _ in range(busy)]
    try:
        time.sleep(0.5)
        loaded = min(_quick_start_once(env)[0] for _ in range(repeats))
    finally:
        for p in spinners:
            p.kill()
        for p in spinners:
            p.wait()
    name = "README quick start, fresh process, warm caches"
    result.add(Row("quick start", name, 2, value=quiet, unit="s", note=f"SDRE mode {mode}"))
    result.add(Row("quick start", f"the same beside {busy} busy processes", 2, value=loaded,
                   unit="s", note=f"{loaded / quiet:.2f}x its quiet time"))
    return quiet, loaded


def run_bench(*, quick: bool = False, cold: bool = True, progress=None,
              scaling: bool = True) -> BenchResult:
    """Run the suite; ``quick`` shrinks every size (for smoke tests); ``scaling`` adds the
    per-n rows of :mod:`.scaling` (their table is kept in ``result.scaling``)."""
    say = progress or (lambda msg: None)
    result = BenchResult()
    result.notes.append(f"threads: numba {_numba_threads()}, BLAS limited by the caller; "
                        f"python-control: {control_available() or 'not installed'}")
    Q4, R = CARTPOLE_Q, 1.0
    sdc4 = cartpole()
    fast4 = sdc4.compiled()
    say("closed-loop states (cart-pole, 1 kHz)")
    states, _ = _closed_loop_states(fast4, Q4, R, [0.0, 0.0, np.deg2rad(6), 0.0],
                                    0.2 if quick else 2.0, 1e-3)
    slow = states[:: 10 if not quick else 20][:200]
    say("per-step n = 4")
    rows4 = _per_step(result, "step n=4 cart-pole", sdc4, Q4, R, states, slow_states=slow,
                      kf=True)
    say("per-step n = 5")
    sdc5 = cartpole(True)
    Q5 = np.diag([1e3, 1.0, 5e3, 1e2, 1e2])  # Appendix A, 5-state model
    states5, _ = _closed_loop_states(sdc5.compiled(), Q5, R, [0.0, 0.0, np.deg2rad(6), 0.0, 0.0],
                                     0.2 if quick else 2.0, 1e-3)
    rows5 = _per_step(result, "step n=5 cart-pole+motor", sdc5, Q5, R, states5,
                      slow_states=states5[::10][:200], kf=False, extras=False)
    say("per-step n = 12")
    sdc12 = pendulum_chain()
    x12 = np.zeros(12)
    x12[:6] = 0.2 * np.cos(np.arange(6))
    states12, _ = _closed_loop_states(sdc12.compiled(), np.eye(12), np.eye(3), x12,
                                      0.05 if quick else 0.3, 1e-3)
    _per_step(result, "step n=12 pendulum chain", sdc12, np.eye(12), np.eye(3), states12,
              slow_states=states12[::5][:60], extras=False)
    if scaling:
        from .scaling import QUICK_SIZES, SIZES, scaling_rows

        table = scaling_rows(result, Row, QUICK_SIZES if quick else SIZES,
                             steps=20 if quick else 60, progress=say)
        result.scaling = table
        T = result.targets
        for n, e in table.items():
            if "control" in e and n <= 64:
                need = 5.0 if n <= 32 else 2.0
                got = e["control"] / e["fused"]
                T.append(Target(f"fused step n={n} vs lambdify + control", got, need, "x",
                                got >= need))
            T.append(Target(f"fused step n={n} accuracy vs SciPy", e["error"], 1e-9, "rel",
                            e["error"] <= 1e-9))
        if 12 in table:
            T.append(Target("fused step n=12", table[12]["fused"], 25.0, "us",
                            table[12]["fused"] <= 25.0))
    say("fused Q(x)")
    _weights_rows(result)
    say("batch")
    e = _erdem()
    rate2 = _batch(result, "n=2 (Erdem A2 grid)", e, 10 * np.eye(2), 1.0,
                   _grid(e, 0, 1, 3.0, 3.0, 10_000 if quick else 250_000), 200)
    rate4 = _batch(result, "n=4 (cart-pole grid)", sdc4, Q4, R,
                   _grid(sdc4, 2, 3, 0.6, 2.0, 5_000 if quick else 100_000), 200)
    say("simulation")
    sim = _simulation(result, fast4, 1.0 if quick else 10.0)
    say("plain SDC default path")
    plain = _plain_path(result, quick)
    step4 = rows4["SDRE fused CARE (auto)"].timing.median
    ratio4 = rows4["lambdify + SciPy CARE"].timing.median / step4
    step5 = rows5["SDRE fused CARE (auto)"].timing.median
    T = result.targets
    T.append(Target("SDRE step n=4, public API, median", step4, 6.0, "us", step4 <= 6.0))
    T.append(Target("SDRE step n=4 vs lambdify + SciPy", ratio4, 80.0, "x", ratio4 >= 80.0))
    T.append(Target("SDRE step n=5, public API, median", step5, 8.0, "us", step5 <= 8.0))
    c_name = "generated C SDRE step (double, gcc -O2)"
    if c_name in rows4:
        c_step = rows4[c_name].value
        T.append(Target("generated C SDRE step n=4", c_step, 2.0, "us", c_step <= 2.0))
    T.append(Target("batch CARE n=2", rate2, 1e6, "1/s", rate2 >= 1e6))
    T.append(Target("batch CARE n=4", rate4, 3e5, "1/s", rate4 >= 3e5))
    if not quick:
        T.append(Target("10 s cart-pole SDRE at 1 kHz", sim, 0.2, "s", sim < 0.2))
    for n, speedup in plain.items():
        T.append(Target(f"default plain-SDC SDRE step n={n} vs schur", speedup, 10.0, "x",
                        speedup >= 10.0))
    try:
        import xarray  # noqa: F401  (the sweep extra)
    except ImportError:
        result.notes.append("sweep rows skipped: pip install sdrekit[sweep]")
    else:
        say("sweep")
        from .sweep_bench import sweep_rates

        gcc = shutil.which("gcc") is not None
        rate, rate_c, loop = sweep_rates(quick=quick, generated=gcc)
        base = "Python loop: fused SDRE step + compiled RK4 sample"
        result.add(Row("sweep", base, 4, value=loop, unit="steps/s"),
                   Row("sweep", "sk.sweep batched closed loop (all numba threads)", 4,
                       value=rate, unit="steps/s", ratio=rate / loop, baseline=base))
        kernels = [("fused numba step", rate)]
        if gcc:
            result.add(Row("sweep", "sk.sweep batched, generated C controller (same design)", 4,
                           value=rate_c, unit="steps/s", ratio=rate_c / loop, baseline=base))
            kernels.append(("generated C step", rate_c))
        else:
            result.notes.append("generated-C sweep rows skipped: no gcc")
        for label, r in kernels:
            result.targets += [
                Target(f"batched cart-pole SDRE closed loop, {label}", r, 1e6, "steps/s",
                       r >= 1e6),
                Target(f"batched ({label}) vs Python loop over the fused step", r / loop, 4.0,
                       "x", r / loop >= 4.0)]
    if cold:
        say("cold start")
        total, _ = _cold_start(result)
        T.append(Target("cold start: import + first compiled call", total, 2.0, "s",
                        total < 2.0))
        say("quick start, quiet and beside four busy processes")
        quiet, loaded = _quick_start(result, repeats=1 if quick else 2)
        T.append(Target("README quick start, warm caches", quiet, 2.0, "s", quiet <= 2.0))
        T.append(Target("quick start beside 4 busy processes / quiet", loaded / quiet, 2.5,
                        "x slower", loaded / quiet <= 2.5))
    return result


def _weights_rows(result):
    """The fused step with state-dependent weights beside constant weights, on Erdem's A2
    (n = 2) along a closed loop from (2, 2): the inverse-Gramian Q(x) (thesis §4.2), and
    ``Q = diag(x1^2, x2^2) + 1e-3 I`` (figs 3.2-3.10) as SymPy expressions compiled with the
    model, against the same weight as a Python callable (compiled Newton, not fused)."""
    import sympy as sp

    from ..model.weights import InverseGramian

    sdc = _erdem()
    fast = sdc.compiled()
    traj = simulate(fast, SDRE(fast, 10 * np.eye(2), 1.0), [2.0, 2.0], 2.0, dt=1e-3)
    states = [np.ascontiguousarray(x) for x in traj.x]
    group = "step n=2 Erdem A2: state-dependent Q"
    const = result.add(Row(group, "SDRE fused, Q = 10 I", 2,
                           time_calls(SDRE(fast, 10 * np.eye(2), 1.0), states)))
    gram = time_calls(SDRE(fast, InverseGramian(), 1.0), states)
    ratio = gram.median / const.timing.median
    result.add(Row(group, "SDRE fused, Q(x) = (A'A)^-1 (in the compiled step)", 2, gram,
                   ratio=const.timing.median / gram.median, baseline=const.name,
                   note="inverse Gramian computed inside the compiled call"))
    result.targets.append(Target("fused Q(x) step / constant-weight step", ratio, 1.5, "x",
                                 ratio <= 1.5))
    x1, x2 = sdc.system.states
    expr = time_calls(SDRE(fast, sp.diag(x1**2 + 1e-3, x2**2 + 1e-3), 1.0), states)
    callable_q = time_calls(SDRE(fast, lambda x: np.diag(x**2 + 1e-3), 1.0), states)
    ratio = expr.median / const.timing.median
    result.add(Row(group, "SDRE fused, Q = diag(x1^2, x2^2) + eps I (SymPy, compiled)", 2,
                   expr, ratio=const.timing.median / expr.median, baseline=const.name,
                   note="weight generated with the model, checked inside the compiled call"),
               Row(group, "SDRE compiled Newton, same Q as a Python callable", 2, callable_q,
                   ratio=const.timing.median / callable_q.median, baseline=const.name,
                   note="not fused: the weight leaves the compiled step"))
    result.targets.append(Target("fused SymPy Q(x) step / constant-weight step", ratio, 1.5,
                                 "x", ratio <= 1.5))


def _erdem():
    from ..systems import erdem

    return erdem()["A2"]


def _numba_threads() -> int:
    import numba

    return numba.get_num_threads()


def load_average() -> str:
    try:
        return " ".join(f"{v:.2f}" for v in os.getloadavg())
    except OSError:  # pragma: no cover - not on every platform
        return "n/a"


def timestamp() -> str:
    return time.strftime("%Y-%m-%d %H:%M:%S")

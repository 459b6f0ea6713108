"""The README.md written beside a generated library: call sequence, equations, flags, budget."""

from __future__ import annotations

import numpy as np

from .._version import __version__
from .layout import active_flags

__all__ = ["readme", "struct_bytes"]


_EQUATIONS = {
    "newton-kleinman": """At the frozen state x the CARE `Res(P) = A'P + PA - P G P + Q = 0`,
`G = B R^-1 B'`, is solved by Newton-Kleinman in correction form, by the same rules as sdrekit's
compiled step (`sdrekit._jit.algorithm`):

    (A - G P)' N + N (A - G P) = -Res(P),   P <- P + N

until the relative residual is below NEWTON_TOL (or below NEWTON_ACCEPT once the correction is
below NEWTON_STEP: the rounding level), at most NEWTON_MAX_ITER corrections per start. Starts:
`3 P - 3 Pp + Ppp` (the last three solutions extrapolated; `2 P - Pp` while only two exist), the
last P, then a direct solve by the matrix
sign function of the Hamiltonian (flag COLD_START); for N = 2, M = 1 the closed form first. Each
Lyapunov equation is the N(N+1)/2 symmetric Kronecker system, LU with partial pivoting. The
result is certified (valid for Q >= 0): `P > 0` and `-(Ac'P + P Ac) > 0` by Cholesky, or the
solution of `Ac'Y + Y Ac = -I` is `> 0`, prove `Ac = A - B K` Hurwitz. Then `u = -K x`,
`K = R^-1 B'P`.""",
    "hewer": """The model is discretized by Euler, `Ad = I + DT A(x)`, `Bd = DT B(x)` (thesis
(4.18)-(4.19)), and the DARE `Res(P) = Ad'P Ad - P - Ad'P Bd (R + Bd'P Bd)^-1 Bd'P Ad + Q = 0`
solved by Hewer's method in correction form, by the same rules as sdrekit's compiled step
(`sdrekit._jit.algorithm`):

    Ac' N Ac - N = -Res(P),   Ac = Ad - Bd K(P),   P <- P + N
    K(P) = (R + Bd'P Bd)^-1 Bd'P Ad

until the relative residual is below NEWTON_TOL (or below NEWTON_ACCEPT once the correction is
below NEWTON_STEP) and, after at least one correction, the estimated relative forward error
`cond max(res, EPS)` is below FORWARD (`cond` = relative correction / relative residual of the
last correction: the residual's scale `||Ad'P Ad||` can be far above `||P||`), at most
NEWTON_MAX_ITER corrections per start. Starts: `3 P - 3 Pp + Ppp` (or `2 P - Pp`), the last P,
then structure-preserving doubling (flag COLD_START). Each Stein equation is the N(N+1)/2
symmetric Kronecker system. Certificate (Q >= 0): `P > 0` and `P - Ac'P Ac > 0`, or the solution
of `Ac'Y Ac - Y = -I` is `> 0`. Then `u = -K x`.""",
    "fixed-point": """The model is discretized by Euler, `Ad = I + DT A(x)`, `Bd = DT B(x)` (thesis
(4.18)-(4.19)), and the DARE approached by the thesis's recursion (4.7), warm-started from the
previous P (Q at init), with the fixed budgets of Appendix A:

    P <- Q + Ad'P Ad - Ad'P Bd (R + Bd'P Bd)^-1 Bd'P Ad
    K  = (R + Bd'P Bd)^-1 Bd'P Ad

The gain is used when `P > 0` and `P - Ac'P Ac > 0` (`Ac = Ad - Bd K`; both by Cholesky), which
prove `Ac` Schur stable. Then `u = -K x`.""",
    "kalman": """At the current estimate x, with `F = I + DT A(x)`, `G = DT B(x)` (Euler, as the
thesis) and `H = C(x-)`:

    x- = F x + G u,          P- = F P F' + Qd
    S  = H P- H' + Rv,       L  = P- H' S^-1           (Cholesky of S)
    x  = x- + L (y - H x-),  P  = (I - L H) P- (I - L H)' + L Rv L'   (Joseph form)""",
}


_MET = """
MET-SDRE (thesis 4.3, fig 4.13): inside the linear zone the embedded gain `K_ZONE` is applied
and nothing is solved; outside it the SDRE step above runs.
"""


def struct_bytes(fields, real: str, *, long_bytes: int = 8) -> int:
    """``sizeof(<prefix>_t)`` on a target with ``long_bytes``-byte ``unsigned long``."""
    size = {"real": 8 if real == "double" else 4, "int": 4, "ulong": long_bytes}
    offset = 0
    align = 1
    for f in fields:
        s = size[f.ctype]
        align = max(align, s)
        offset = -(-offset // s) * s + s * f.count
    return -(-offset // align) * align


def _matrix(values) -> str:
    arr = np.atleast_2d(np.asarray(values, dtype=float))
    return "`" + "; ".join(", ".join(f"{v:.6g}" for v in row) for row in arr) + "`"


def _budget_table(gen) -> str:
    b, d = gen.budget, gen.design
    rows = [("SDC evaluation A(x), B(x)", f"{b['sdc_ops']} operations (SymPy count after CSE)")]
    if b.get("gramian_ops"):
        rows.append(("inverse Gramian weight", f"~{b['gramian_ops']} multiply-adds"))
    if d.kind == "sdc-kf":
        rows.append(("predict + update", f"~{b['ops_per_iteration']} multiply-adds, no iteration"))
    else:
        label = {"newton-kleinman": "Lyapunov solves per step", "hewer": "Stein solves per step",
                 "fixed-point": "iterations of (4.7) per step"}[d.method]
        if d.method == "fixed-point":
            rows.append((label, f"first step {b['max_iterations_first']}, then "
                                f"{b['max_iterations']} (FP_ITER_FIRST, FP_ITER_STEP)"))
        else:
            rows.append((label, f"at most {b['max_iterations']}: NEWTON_MAX_ITER = "
                                f"{d.max_iterations} per start, three starts"))
        rows.append(("one iteration", f"~{b['ops_per_iteration']} multiply-adds"))
        if "zone_ops" in b:
            rows.append(("step inside the MET-SDRE zone", f"~{b['zone_ops']} operations"))
    rows.append(("worst-case step", f"~{b['worst_case_ops']} multiply-adds"))
    return "| | |\n|---|---|\n" + "\n".join(f"| {a} | {v} |" for a, v in rows)


def _constants(gen) -> str:
    d = gen.design
    lines = []
    if d.kind == "sdc-kf":
        lines.append(f"- `DT` = {d.dt} s; `Qd` = " + (_matrix(d.Q) if d.Q is not None else
                     f"inverse Gramian (thesis (5.12)), fill {d.gramian_fill}"))
        lines.append(f"- `Rv` = {_matrix(d.Rv)}; `X0` = {_matrix(d.x0)}; `P0` = {_matrix(d.P0)}")
        return "\n".join(lines)
    lines.append("- `Q` = " + (_matrix(d.Q) if d.Q is not None else
                                f"inverse Gramian `(A(x)'A(x))^-1` (thesis 4.2), fill "
                                f"{d.gramian_fill}"))
    lines.append(f"- `R` = {_matrix(d.R)}" + (f"; `DT` = {d.dt} s" if d.dt else ""))
    lines.append(f"- `K_COLD` = {_matrix(d.K_cold)} (the LQR design at the cold-start state)")
    if d.zone is not None:
        if d.zone.kind == "state":
            name = d.sdc.system.states[d.zone.index]
            zone = f"`|{name}| < {d.zone.bound:.6g}`"
        else:
            zone = f"`||A(x) - A(0)||_{d.zone.ord} <= {d.zone.bound:.6g}`"
        lines.append(f"- linear zone {zone}, gain `K_ZONE` = {_matrix(d.K_zone)}")
    if d.saturation is not None:
        lo, hi = d.saturation
        lines.append(f"- input bounds `U_MIN` = {_matrix(lo)}, `U_MAX` = {_matrix(hi)}")
    return "\n".join(lines)


def readme(gen, title: str) -> str:
    """The README text of a :class:`~sdrekit.codegen.GeneratedC`."""
    d, p, pu = gen.design, gen.prefix, gen.prefix.upper()
    system = d.sdc.system
    kind = "observer" if d.kind == "sdc-kf" else "controller"
    size = struct_bytes(gen.fields, gen.real, long_bytes=4)
    if kind == "controller":
        call = f"""```c
#include "{p}.h"

static {p}_t ctrl;                       /* all memory: {size} bytes on a 32-bit target */

void setup(void) {{ {p}_init(&ctrl); }}    /* once */

void control_task(void)                  /* every sample */
{{
    {p}_real x[{pu}_N];                 /* measured or estimated state */
    {p}_real u[{pu}_M];
    /* ... fill x ... */
    int status = {p}_step(&ctrl, x, u);  /* u = -K(x) x */
    if (status & {pu}_FAILED) {{ /* fallback gain applied; see below */ }}
    /* ... apply u ... */
}}
```
`{p}_reset(&ctrl)` forgets the warm start (for example after the plant was stopped).
`ctrl.K`, `ctrl.P` and `ctrl.iterations` hold the last gain, Riccati solution and work."""
        fallback = ("holds the last good gain (`ctrl.K`, which starts as `K_COLD`)"
                    if d.on_failure == "hold" else "applies `u = 0`")
        policy = f"""## Fallback
A step without a certified solution (no start converges to a certified P and no iterate is
certified, a singular Lyapunov system, or a weight that does not exist at x) returns
`{pu}_FAILED` and the controller {fallback}; the warm start P is kept for the next step.
`ctrl.solve` holds the `{pu}_SOLVE_*` status of the last solve (the codes of sdrekit's Status).
"""
        if d.method == "fixed-point":
            policy += ("With the fixed-point recursion a finite budget is normal operation: "
                       f"`{pu}_NOT_CONVERGED` only says that FP_TOL was not reached.\n")
        else:
            policy += (f"When every start runs out of budget, the last certified iterate is used "
                       f"and `{pu}_NOT_CONVERGED` is set.\n")
    else:
        u_arg = "u" if d.m else "NULL"
        call = f"""```c
#include "{p}.h"

static {p}_t kf;                         /* all memory: {size} bytes on a 32-bit target */

void setup(void) {{ {p}_init(&kf); }}      /* x = X0, P = P0 */

void sample_task(void)                   /* every DT = {d.dt} s */
{{
    {p}_real y[{pu}_NY];                /* the measurement */
    /* ... read y ... */
    {p}_step(&kf, y, {u_arg});         /* estimate in kf.x, covariance kf.P */
}}
```"""
        policy = ""
    flags = "\n".join(f"| `{pu}_{name}` | {bit} | {doc} |"
                      for name, (bit, doc) in active_flags(d).items())
    notes = "\n".join(f"- {note}" for note in d.notes)
    states = ", ".join(map(str, system.states))
    inputs = ", ".join(map(str, system.inputs)) or "none"
    return f"""# {p}: {title}

Generated by sdrekit {__version__} from the model `{system.name}` (SDC `{d.sdc.name}`),
states ({states}), inputs ({inputs}), arithmetic `{gen.real}`.
Do not edit: change the model or the design in Python and regenerate.

- `{p}.h`, `{p}.c`: C99, no dynamic memory, only libm, every buffer in `{p}_t`, every loop
  bounded at generation time. Matrices are row-major.
- Build: `cc -O2 -std=c99 -Wall -Wextra -pedantic -c {p}.c` (link with `-lm`); it also builds
  freestanding, e.g. `arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb -ffreestanding -c {p}.c`.

## Call sequence
{call}

## What a step computes
{_EQUATIONS[d.method]}
{_MET if d.kind == "met-sdre" else ""}
## Status flags (bitwise OR, returned by `{p}_step`)
| flag | bit | meaning |
|---|---|---|
| `{pu}_OK` | 0 | |
{flags}

{policy}
## Worst-case budget
{_budget_table(gen)}

## Embedded constants
{_constants(gen)}
{chr(10) + "## Notes" + chr(10) + notes + chr(10) if notes else ""}
## Verification
sdrekit's tests compile this code with `gcc -O2 -Wall -Wextra -std=c99 -pedantic -Werror` and
compare its steps with the Python reference on closed-loop trajectories (to 1e-9 in double,
1e-4 relative in float).

## On a microcontroller (processor-in-the-loop)
`sdrekit.codegen.pil(model, controller, x0, t_final, dt, real="{gen.real}")` (or `sdrekit pil
SYSTEM --controller ... --real {gen.real}`) builds this library with `arm-none-eabi-gcc
-mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard` (newlib) into a firmware for QEMU's
`mps2-an386` (Cortex-M4F) together with the plant (`f + g u`, RK4, double), runs the closed loop
under `qemu-system-arm` and compares it with Python. It reports the instructions per step
(median, worst; exact to one SysTick tick of 40 instructions under `-icount`), `.text/.data/.bss`
and the stack (painted, and `-fstack-usage`). Needs the Debian packages `gcc-arm-none-eabi
libnewlib-arm-none-eabi qemu-system-arm`.
"""

"""``generate_c``: write the C library (``<prefix>.c``, ``<prefix>.h``, ``README.md``) of an
SDRE, MET-SDRE or SDC Kalman filter."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from .budget import budget
from .layout import active_flags, fields
from .printer import REMOVABLE_C, CPrinter, matrix_code, prepare
from .readme import readme
from .spec import Design, check_prefix, default_prefix, resolve

__all__ = ["generate_c", "GeneratedC"]


def _version() -> str:
    from .. import __version__

    return __version__


# R_ABS is a macro rather than fabs: with -ffreestanding gcc does not inline library calls
_ABS = "((v) < 0 ? -(v) : (v))"
_MATH = {
    "double": {"ABS(v)": _ABS, "SQRT": "sqrt", "SIN": "sin", "SINH": "sinh", "TAN": "tan",
               "EXPM1": "expm1", "LOG1P": "log1p", "EPS": "DBL_EPSILON", "MAX": "DBL_MAX",
               "MIN": "DBL_MIN"},
    "float": {"ABS(v)": _ABS, "SQRT": "sqrtf", "SIN": "sinf", "SINH": "sinhf", "TAN": "tanf",
              "EXPM1": "expm1f", "LOG1P": "log1pf", "EPS": "FLT_EPSILON", "MAX": "FLT_MAX",
              "MIN": "FLT_MIN"},
}
_SERIES_BELOW = "1e-4"  # as sdrekit.model.singular


@dataclass(frozen=True, eq=False)
class GeneratedC:
    """A generated library on disk.

    Attributes
    ----------
    out_dir, c_path, h_path, readme_path : Path
    prefix : str
        Prefix of every public C name (``<prefix>_step``, ``<prefix>_t``, ``<PREFIX>_N``).
    real : {"double", "float"}
    design : Design
        What was generated (kind, method, sizes, embedded constants).
    fields : list of Field
        The members of ``<prefix>_t``, in order.
    flags : dict
        Status flag name -> bit.
    budget : dict
        Worst-case iteration counts and operation estimates (also in the README).
    """

    out_dir: Path
    prefix: str
    real: str
    design: Design
    fields: list = field(default_factory=list)
    flags: dict = field(default_factory=dict)
    budget: dict = field(default_factory=dict)

    @property
    def c_path(self) -> Path:
        return self.out_dir / f"{self.prefix}.c"

    @property
    def h_path(self) -> Path:
        return self.out_dir / f"{self.prefix}.h"

    @property
    def readme_path(self) -> Path:
        return self.out_dir / "README.md"

    @property
    def is_observer(self) -> bool:
        return self.design.kind == "sdc-kf"


def _template(name: str) -> str:
    return resources.files("sdrekit.codegen").joinpath("templates", name).read_text()


def _requires(text: str) -> list[str]:
    match = re.match(r"/\* requires:([^*]*)\*/\n", text)
    return match.group(1).split() if match else []


def _strip_requires(text: str) -> str:
    return re.sub(r"\A/\* requires:[^*]*\*/\n", "", text)


def _kernels(roots: list[str]) -> str:
    """The template files ``roots`` and everything they require, dependencies first."""
    files = {"sym_index": "k_sym_index.c", "lu": "k_lu.c", "chol": "k_chol.c",
             "lyap_c": "k_lyap_c.c", "lyap_d": "k_lyap_d.c", "gramian": "k_gramian.c",
             "apply": "k_apply.c", "care_parts": "k_care_parts.c",
             "dare_parts": "k_dare_parts.c", "chol_solve": "k_chol_solve.c", "pd": "k_pd.c",
             "lyap_rhs": "k_lyap_rhs.c"}
    order: list[str] = []

    def visit(name: str):
        if name in order:
            return
        text = _template(files.get(name, name))
        for dep in _requires(text):
            visit(dep)
        order.append(name)

    for root in roots:
        visit(root)
    return "\n".join(_strip_requires(_template(files.get(k, k))) for k in order)


class _Numbers:
    """Numeric literals of one real type."""

    def __init__(self, real: str):
        self.real = real
        self.suffix = "F" if real == "float" else ""
        self.info = np.finfo(np.float32 if real == "float" else np.float64)

    def __call__(self, value: float, name: str = "a constant") -> str:
        value = float(value)
        if not np.isfinite(value):
            raise ValueError(f"cannot embed the non-finite {name} {value}")
        if value != 0 and not self.info.tiny <= abs(value) <= self.info.max:
            raise ValueError(f"{name} = {value:g} is outside the normal range of {self.real} "
                             f"({self.info.tiny:.3g} to {self.info.max:.3g})")
        text = repr(value)
        if "e" not in text and "." not in text:
            text += ".0"
        return text + self.suffix

    def array(self, name: str, values, doc: str, dims: str) -> str:
        """``static const real NAME[dims]``, one matrix row per line."""
        values = np.atleast_1d(np.asarray(values, dtype=float))
        width = values.shape[1] if values.ndim == 2 else 6
        flat = [self(v, name) for v in values.ravel()]
        rows = [", ".join(flat[i:i + width]) for i in range(0, len(flat), width)]
        body = ",\n    ".join(rows)
        return f"/* {doc} */\nstatic const real {name}[{dims}] = {{\n    {body}\n}};\n"


def _sdc_code(design: Design, prefix: str, printer: CPrinter) -> tuple[str, set, int]:
    sdc, subs = design.sdc, design.substitutions
    states = list(sdc.system.states)
    A = sdc.A_expr.applyfunc(lambda e: prepare(e, states, subs))
    B = sdc.B_expr.applyfunc(lambda e: prepare(e, states, subs))
    names = ", ".join(str(s) for s in states)
    blocks = [("A", A)] + ([("B", B)] if design.m else [])
    lines, helpers, ops = matrix_code(blocks, states, printer)
    args = "const real x[N], real A[N * N]" + (", real B[N * M]" if design.m else "")
    doc = (f"/* The SDC form at x = ({names}):  A(x) x = f(x),  B(x) = g(x)  (thesis (3.2)).\n"
           f" * Model: {sdc.system.name}, parametrization {sdc.name}.\n"
           " * Removable singularities evaluate at their exact limit (sdc_* helpers). */\n")
    code = doc + f"void {prefix}_sdc({args})\n{{\n" + "\n".join(lines) + "\n}\n"
    if design.kind == "sdc-kf":
        C = sdc.C_expr.applyfunc(lambda e: prepare(e, states, subs))
        c_lines, c_helpers, c_ops = matrix_code([("C", C)], states, printer)
        helpers |= c_helpers
        ops += c_ops
        unused = "" if any("x[" in ln for ln in c_lines) else "    (void)x;\n"
        code += ("\n/* The output map at x:  C(x) x = h(x). */\n"
                 f"void {prefix}_sdc_C(const real x[N], real C[NY * N])\n{{\n{unused}"
                 + "\n".join(c_lines) + "\n}\n")
    if not any("x[" in ln for ln in lines):
        code = code.replace("\n{\n", "\n{\n    (void)x;\n", 1)
    return code, helpers, ops


def _helpers_code(helpers: set) -> str:
    out = []
    for name in sorted(helpers):
        _sym, body, series, formula = REMOVABLE_C[name]
        out.append(
            f"/* {formula}, exact at a = 0: below |a| < {_SERIES_BELOW} its Taylor series, whose "
            "truncation error is below 1e-24 relative there */\n"
            f"static real {name}(real a)\n{{\n"
            f"    if (R_ABS(a) < (real){_SERIES_BELOW}) {{\n"
            "        const real a2 = a * a;\n"
            f"        return {series};\n    }}\n"
            f"    return {body};\n}}\n")
    return "\n".join(out)


def _sidx(n: int) -> str:
    table = np.zeros((n, n), dtype=int)
    k = 0
    for i in range(n):
        for j in range(i, n):
            table[i, j] = table[j, i] = k
            k += 1
    return ",\n".join("    {" + ", ".join(str(v) for v in row) + "}" for row in table)


def _constants(design: Design, num: _Numbers) -> str:
    d = design
    parts = []
    if d.kind == "sdc-kf":
        parts.append(f"#define DT ((real){num(d.dt)})  /* sample time [s] */\n")
        if d.Q is not None:
            parts.append(num.array("QD", d.Q, "process noise Qd (N x N)", "N * N"))
        else:
            parts.append(f"#define GRAMIAN_FILL ((real){num(d.gramian_fill)})  /* Qd of the "
                         "zero-row states, thesis (5.12) */\n")
        parts.append(num.array("RV", d.Rv, "measurement noise Rv (NY x NY)", "NY * NY"))
        parts.append(num.array("X0", d.x0, "initial estimate x0", "N"))
        parts.append(num.array("P0", d.P0, "initial covariance P0 (N x N)", "N * N"))
        return "\n".join(parts)
    if d.Q is not None:
        parts.append(num.array("Q_W", d.Q, "state weight Q (N x N) of the cost x'Qx + u'Ru",
                               "N * N"))
    else:
        parts.append(f"#define GRAMIAN_FILL ((real){num(d.gramian_fill)})  /* Q of the zero-row "
                     "states, thesis (5.12) */\n")
    parts.append(num.array("R_W", d.R, "input weight R (M x M)", "M * M"))
    if d.method == "newton-kleinman":
        parts.append(num.array("R_INV", np.linalg.inv(d.R), "R^-1 (M x M)", "M * M"))
    origin = "the LQR design at the cold-start state (the origin unless chosen)"
    parts.append(num.array("K_COLD", d.K_cold, f"cold-start gain (M x N): {origin}; stabilizing "
                           "there, used at init and when a warm start fails", "M * N"))
    p_doc = ("P at init and reset: Q, where the recursion (4.7) starts" if d.method ==
             "fixed-point" else "P at init and reset: the cold-start Riccati solution")
    parts.append(num.array("P_INIT", d.P_init, p_doc + " (N x N)", "N * N"))
    if d.on_failure == "zero":
        parts.append("/* fallback gain when no certified solution exists: u = 0 */\n"
                     "static const real ZERO_GAIN[M * N] = {0};\n")
    if d.saturation is not None:
        lo, hi = d.saturation
        parts.append(num.array("U_MIN", lo, "lower input bounds", "M"))
        parts.append(num.array("U_MAX", hi, "upper input bounds", "M"))
    defines = []
    if d.dt is not None:
        defines.append(f"#define DT ((real){num(d.dt)})  /* sample time [s] */")
    if d.method == "fixed-point":
        first, later = d.fp_iterations
        defines += [f"#define FP_ITER_FIRST {first}  /* iterations of (4.7) at the first step */",
                    f"#define FP_ITER_STEP {later}   /* iterations of (4.7) at each later step */",
                    f"#define FP_TOL ((real){num(d.fp_tol)})  /* early stop on the relative "
                    "change of P */"]
    else:
        solve = "Lyapunov" if d.method == "newton-kleinman" else "Stein"
        defines += [f"#define NEWTON_MAX_ITER {d.max_iterations}  /* {solve} solves per attempt; "
                    "at most 2 attempts (warm, cold) per step */",
                    f"#define NEWTON_TOL ((real){num(d.tol, 'tol')})  /* stop when "
                    "||P_k+1 - P_k||_F <= NEWTON_TOL ||P_k+1||_F */",
                    f"#define NEWTON_STALL ((real){num(100 * d.tol, '100 tol')})  /* or when "
                    "below this "
                    "the change no longer halves */"]
    if d.zone is not None:
        parts.append(num.array("K_ZONE", d.K_zone, "MET-SDRE gain inside the linear zone "
                               "(M x N): the LQR gain", "M * N"))
        if d.zone.kind == "state":
            name = str(d.sdc.system.states[d.zone.index])
            defines += [f"#define ZONE_STATE {d.zone.index}  /* the state {name} */",
                        f"#define ZONE_BOUND ((real){num(d.zone.bound)})"]
        else:
            parts.append(num.array("A_ZERO", d.zone.A0, "A(0), the linearization", "N * N"))
            defines.append(f"#define ZONE_BOUND ((real){num(d.zone.bound)})")
    return "\n".join(defines) + "\n\n" + "\n".join(parts)


_ZONE_NORMS = {
    "fro": ("Frobenius", "    for (i = 0; i < N * N; ++i) {\n"
                         "        const real e = s->a[i] - A_ZERO[i];\n"
                         "        d += e * e;\n    }\n    (void)j;\n"
                         "    return R_SQRT(d) <= ZONE_BOUND;"),
    "inf": ("inf (largest row sum)",
            "    for (i = 0; i < N; ++i) {\n        real r = 0;\n"
            "        for (j = 0; j < N; ++j) {\n"
            "            r += R_ABS(s->a[i * N + j] - A_ZERO[i * N + j]);\n"
            "        }\n        d = r > d ? r : d;\n    }\n"
            "    return d <= ZONE_BOUND;"),
    "1": ("1 (largest column sum)",
          "    for (j = 0; j < N; ++j) {\n        real c = 0;\n"
          "        for (i = 0; i < N; ++i) {\n"
          "            c += R_ABS(s->a[i * N + j] - A_ZERO[i * N + j]);\n"
          "        }\n        d = c > d ? c : d;\n    }\n"
          "    return d <= ZONE_BOUND;"),
}


def _q_setup(design: Design, pu: str) -> str:
    if design.Q is not None:
        return ("    const real *q = Q_W;\n"
                "    {PREFIX}_sdc(x, s->a, s->b);                 /* A(x), B(x) */")
    return ("    const real *q = s->q;\n"
            "    {PREFIX}_sdc(x, s->a, s->b);                 /* A(x), B(x) */\n"
            "    if (!inverse_gramian(s->a, s->q, s->gw)) {    /* Q(x) = (A'A)^-1, thesis 4.2 */\n"
            "        ++s->failures;\n"
            f"        return {pu}_FAILED;\n    }}")


def _step_body(design: Design, pu: str) -> str:
    if design.on_failure == "zero":
        solve = ("status = sdre_solve(s, x);\n"
                 f"k = (status & {pu}_FAILED) ? ZERO_GAIN : s->K;   /* on failure u = 0 */")
    else:
        solve = ("status = sdre_solve(s, x);\n"
                 "k = s->K;   /* the new gain, or on FAILED the last good gain, held */")
    if design.zone is None:
        return "\n".join("    " + ln for ln in solve.splitlines())
    inner = "\n".join("        " + ln for ln in solve.splitlines())
    return ("    if (in_linear_zone(s, x)) {\n        ++s->zone_steps;\n"
            f"        status = {pu}_LINEAR_ZONE;\n        k = K_ZONE;\n    }} else {{\n"
            f"{inner}\n    }}")


def _kf_parts(design: Design, pu: str) -> dict:
    m = design.m
    model = "    {PREFIX}_sdc(s->x, F" + (", s->g" if m else "") + ");   /* F <- A(x)" + \
        (", g <- B(x)" if m else "") + " */\n"
    if design.Q is None:
        model += ("    if (!inverse_gramian(F, s->qd, s->gt)) {   /* Qd(x) = (A'A)^-1, (5.12) */\n"
                  f"        flags |= {pu}_QD_HELD;\n    }}\n").replace("s->gt", "s->gw")
    inp = ""
    if m:
        inp = ("    if (u) {                     /* + G u with G = DT B(x) */\n"
               "        for (i = 0; i < N; ++i) {\n"
               "            for (l = 0; l < M; ++l) {\n"
               "                s->xp[i] += (DT * s->g[i * M + l]) * u[l];\n"
               "            }\n        }\n    }\n")
    else:
        inp = "    (void)u;                     /* the model has no input */\n"
    joseph = ""
    if np.any(design.Rv != 0):
        joseph = ("            for (l = 0; l < NY; ++l) {\n"
                  "                int c;\n"
                  "                for (c = 0; c < NY; ++c) {\n"
                  "                    v += L[i * NY + l] * RV[l * NY + c] * L[j * NY + c];\n"
                  "                }\n            }\n")
    reset_qd = ""
    if design.Q is None:
        b_arg = ", s->g" if m else ""
        reset_qd = ("    {PREFIX}_sdc(X0, s->f" + b_arg + ");   /* first Qd: at x0, or fill */\n"
                    "    if (!inverse_gramian(s->f, s->qd, s->gw)) {\n"
                    "        for (i = 0; i < N * N; ++i) {\n"
                    "            s->qd[i] = (i % (N + 1) == 0) ? GRAMIAN_FILL : 0;\n"
                    "        }\n    }\n")
    return {"KF_RESET_QD": reset_qd,
            "KF_MODEL": model.rstrip("\n"), "KF_INPUT": inp.rstrip("\n"), "KF_JOSEPH_RV": joseph,
            "QD_ENTRY": "QD[i * N + j]" if design.Q is not None else "s->qd[i * N + j]"}


def _struct(design: Design, prefix: str, pu: str) -> str:
    ctypes_c = {"real": f"{prefix}_real", "int": "int", "ulong": "unsigned long"}
    lines = []
    scratch_started = False
    for f in fields(design):
        if f.scratch and not scratch_started:
            lines.append("    /* scratch: no meaning between calls */")
            scratch_started = True
        dims = f"[{f.count}]" if f.ctype == "real" else ""
        doc = f"  /* {f.doc} */" if f.doc else ""
        lines.append(f"    {ctypes_c[f.ctype]} {f.name}{dims};{doc}")
    return "typedef struct {\n" + "\n".join(lines) + f"\n}} {prefix}_t;"


def _header(design: Design, prefix: str, pu: str, real: str, title: str) -> str:
    d = design
    states = ", ".join(str(s) for s in d.sdc.system.states)
    sizes = [f"#define {pu}_N {d.n}  /* states: {states} */"]
    if d.m or d.kind != "sdc-kf":
        inputs = ", ".join(str(s) for s in d.sdc.system.inputs)
        sizes.append(f"#define {pu}_M {d.m}  /* inputs: {inputs} */")
    if d.kind == "sdc-kf":
        sizes.append(f"#define {pu}_NY {d.p}  /* measurements */")
    kind = "observer" if d.kind == "sdc-kf" else "controller"
    flags = [f"#define {pu}_OK 0"]
    for name, (bit, doc) in active_flags(d).items():
        flags.append(f"#define {pu}_{name} {bit}  /* {doc} */")
    r = f"{prefix}_real"
    if kind == "controller":
        protos = [
            f"/* Call once before the first step: zeroes all of *s, then {prefix}_reset. */",
            f"void {prefix}_init({prefix}_t *s);",
            "/* Forget the warm start: P = P_INIT, held gain = K_COLD, counters zeroed. */",
            f"void {prefix}_reset({prefix}_t *s);",
            "/* One control step at the state x: writes u = -K(x) x, returns status flags. */",
            f"int {prefix}_step({prefix}_t *s, const {r} x[{pu}_N], {r} u[{pu}_M]);",
            "/* The SDC matrices at x: A (N x N) and B (N x M), row-major. */",
            f"void {prefix}_sdc(const {r} x[{pu}_N], {r} A[{pu}_N * {pu}_N], "
            f"{r} B[{pu}_N * {pu}_M]);"]
    else:
        b_arg = f", {r} B[{pu}_N * {pu}_M]" if d.m else ""
        protos = [
            f"/* Call once before the first step: zeroes all of *s, then {prefix}_reset. */",
            f"void {prefix}_init({prefix}_t *s);",
            "/* Back to the initial estimate x0 and covariance P0; counters zeroed. */",
            f"void {prefix}_reset({prefix}_t *s);",
            "/* One predict + update with the measurement y and the input u applied over the last",
            " * sample (NULL: none); the estimate is in s->x. Returns status flags. */",
            f"int {prefix}_step({prefix}_t *s, const {r} y[{pu}_NY], const {r} *u);",
            "/* The SDC matrices at x (row-major). */",
            f"void {prefix}_sdc(const {r} x[{pu}_N], {r} A[{pu}_N * {pu}_N]{b_arg});",
            f"void {prefix}_sdc_C(const {r} x[{pu}_N], {r} C[{pu}_NY * {pu}_N]);"]
    return (f"/* {prefix}.h -- {title}\n *\n * Generated by sdrekit {_version()}. See README.md "
            "for the call sequence and the worst-case budget.\n"
            " * Matrices are row-major; all memory is in the struct (declare it static). */\n"
            f"#ifndef {pu}_H\n#define {pu}_H\n\n#ifdef __cplusplus\nextern \"C\" {{\n#endif\n\n"
            f"typedef {real} {prefix}_real;\n\n" + "\n".join(sizes) + "\n\n/* status flags "
            "returned by step (bitwise OR) */\n" + "\n".join(flags) + "\n\n"
            + _struct(d, prefix, pu) + "\n\n" + "\n".join(protos)
            + "\n\n#ifdef __cplusplus\n}\n#endif\n\n#endif\n")


def title_of(design: Design) -> str:
    """A one-line description of the generated library."""
    what = {"newton-kleinman": "SDRE controller (CARE, Newton-Kleinman)",
            "hewer": "discrete SDRE controller (DARE, Hewer)",
            "fixed-point": "discrete SDRE controller (DARE, fixed-point recursion (4.7))",
            "kalman": "SDC Kalman filter (Euler, Joseph form)"}[design.method]
    if design.kind == "met-sdre":
        what = "MET-SDRE: " + what
    return f"{what} for {design.sdc.system.name}:{design.sdc.name}"


def _banner(title: str) -> str:
    return f"/* ==== {title} ".ljust(96, "=") + " */\n"


def _source(design: Design, prefix: str, pu: str, real: str, title: str) -> str:
    printer = CPrinter(real)
    num = _Numbers(real)
    sdc_code, helpers, sdc_ops = _sdc_code(design, prefix, printer)
    math = "\n".join(f"#define R_{k} {v}" for k, v in _MATH[real].items())
    sizes = [f"#define M {pu}_M   /* inputs */"] if design.m or design.kind != "sdc-kf" else []
    if design.kind == "sdc-kf":
        sizes.append(f"#define NY {pu}_NY /* measurements */")
    source_of = (f"{design.sdc.system.name} (states {', '.join(map(str, design.sdc.system.states))}"
                 f"), SDC {design.sdc.name}")
    prelude = (_template("prelude.c").replace("@LOCAL_SIZES@", "\n".join(sizes))
               .replace("@MATH_MACROS@", math).replace("@TITLE@", title)
               .replace("@SOURCE@", source_of).replace("@VERSION@", _version()))
    gramian = design.Q is None
    if design.kind == "sdc-kf":
        roots = (["gramian"] if gramian else []) + ["api_kf.c"]
        body = _kernels(roots)
        for key, value in _kf_parts(design, pu).items():
            body = body.replace(f"@{key}@", value)
    else:
        solver = {"newton-kleinman": "solve_newton_kleinman.c", "hewer": "solve_hewer.c",
                  "fixed-point": "solve_fixed_point.c"}[design.method]
        roots = (["gramian"] if gramian else []) + ["apply", solver]
        if design.zone is not None:
            roots.append("zone_state.c" if design.zone.kind == "state" else "zone_deviation.c")
        roots.append("api_sdre.c")
        body = _kernels(roots)
        body = body.replace("@Q_SETUP@", _q_setup(design, pu))
        body = body.replace("@STEP_BODY@", _step_body(design, pu))
        if design.zone is not None and design.zone.kind == "deviation":
            norm_name, norm_code = _ZONE_NORMS[design.zone.ord]
            body = body.replace("@ZONE_NORM_NAME@", norm_name).replace("@ZONE_NORM@", norm_code)
        if design.saturation is not None:
            body = body.replace("@SAT_DOC@", ", clipped to [U_MIN, U_MAX]").replace(
                "@SATURATE@", "        if (v > U_MAX[i]) {\n            v = U_MAX[i];\n"
                f"            flags = {pu}_SATURATED;\n        }} else if (v < U_MIN[i]) {{\n"
                f"            v = U_MIN[i];\n            flags = {pu}_SATURATED;\n        }}\n")
        else:
            body = body.replace("@SAT_DOC@", "").replace("@SATURATE@", "")
    body = body.replace("@SIDX@", _sidx(design.n))
    sections = [prelude,
                _banner("design constants") + _constants(design, num),
                _banner("removable singularities") + _helpers_code(helpers) if helpers else "",
                _banner("SDC model") + sdc_code,
                _banner("linear algebra and the step") + body]
    text = "\n".join(s for s in sections if s)
    return text.replace("{PREFIX}", prefix).replace("@P@", prefix).replace("@PU@", pu), sdc_ops


def generate_c(obj, out_dir, *, real: str = "double", prefix: str | None = None,
               max_iterations: int | None = None, tol: float | None = None,
               cold_start=None) -> GeneratedC:
    """Write a self-contained C99 library implementing ``obj``'s step.

    Parameters
    ----------
    obj : SDRE, MET-SDRE or SDCKalmanFilter
        The Python reference. An :class:`~sdrekit.SDRE` gives Newton-Kleinman on the CARE
        (``dt=None``), Hewer's method on the DARE (``dt``, ``solver="schur"``) or the thesis's
        fixed-point recursion (4.7) (``solver="fixed-point"``, with its budgets). A MET-SDRE is
        any object with ``.sdre``, ``.K0`` (or ``.lqr_gain``) and a ``.zone`` that is a
        ``StateBound`` (``.index``, ``.bound``) or a ``DeviationBound`` (``.bound``, ``.ord``).
        Weights must be constant or :class:`~sdrekit.InverseGramian`; discrete models and the
        filter use Euler, ``Ad = I + dt A``.
    out_dir : path
        Created if needed; receives ``<prefix>.c``, ``<prefix>.h`` and ``README.md``.
    real : {"double", "float"}
        Arithmetic of the generated code.
    prefix : str, optional
        Prefix of the public C names; default ``<system>_<sdre|met|kf>``.
    max_iterations : int, optional
        Newton-Kleinman/Hewer solves per attempt (default 20; two attempts at most per step).
    tol : float, optional
        Their stopping tolerance on the relative change of P (default 1e-10 for double, 1e-5
        for float).
    cold_start : (n,) array, optional
        The state whose LQR design seeds the iterations at init (default the origin).

    Returns
    -------
    GeneratedC

    Raises
    ------
    TypeError
        ``obj`` is not a supported controller or observer.
    ValueError
        An option the C cannot implement, named (state-dependent callable weights, ZOH, ...).
    """
    design = resolve(obj, real=real, max_iterations=max_iterations, tol=tol,
                     cold_start=cold_start)
    prefix = check_prefix(default_prefix(obj) if prefix is None else prefix)
    pu = prefix.upper()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    title = title_of(design)
    source, sdc_ops = _source(design, prefix, pu, real, title)
    header = _header(design, prefix, pu, real, title)
    leftover = re.findall(r"@[A-Z_]+@", source + header)
    if leftover:
        raise RuntimeError(f"internal error: unfilled template fields {sorted(set(leftover))}")
    flags = {name: bit for name, (bit, _doc) in active_flags(design).items()}
    info = budget(design, sdc_ops)
    result = GeneratedC(out_dir=out, prefix=prefix, real=real, design=design,
                        fields=list(fields(design)), flags=flags, budget=info)
    result.c_path.write_text(source)
    result.h_path.write_text(header)
    result.readme_path.write_text(readme(result, title))
    return result


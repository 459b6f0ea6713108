"""``generate_c``: write the C library (``<prefix>.c``, ``<prefix>.h``, ``README.md``) of an
SDRE, MET-SDRE or SDC Kalman filter."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from .._version import __version__
from .budget import budget
from .fragments import (
    ZONE_NORMS,
    Numbers,
    constants,
    helpers_code,
    kf_parts,
    q_setup,
    sdc_code,
    step_body,
    sym_index,
)
from .header import header
from .layout import active_flags, fields
from .printer import CPrinter
from .readme import readme
from .spec import Design, check_prefix, default_prefix, resolve

__all__ = ["generate_c", "GeneratedC"]



# R_ABS is a macro rather than fabs: with -ffreestanding gcc does not inline library calls
_ABS = "((v) < 0 ? -(v) : (v))"
_MATH = {
    "double": {"ABS(v)": _ABS, "SQRT": "sqrt", "SIN": "sin", "SINH": "sinh", "TAN": "tan",
               "EXPM1": "expm1", "LOG1P": "log1p",
               "EPS": "DBL_EPSILON", "MAX": "DBL_MAX", "MIN": "DBL_MIN"},
    "float": {"ABS(v)": _ABS, "SQRT": "sqrtf", "SIN": "sinf", "SINH": "sinhf", "TAN": "tanf",
              "EXPM1": "expm1f", "LOG1P": "log1pf",
              "EPS": "FLT_EPSILON", "MAX": "FLT_MAX", "MIN": "FLT_MIN"},
}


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


_CLOSED_FORM_CALL = """    if (care_closed_form(s, q, s->xw)) {   /* N = 2, M = 1: closed form */
        status = newton_kleinman(s, q, s->xw, &candidate);
        if (status == @PU@_SOLVE_WARM) {
            status = @PU@_SOLVE_CLOSED_FORM;
        }
    }"""
_RESET = {True: "    s->started = 0;",
          False: "    for (i = 0; i < N * N; ++i) {\n        s->Pp[i] = P_INIT[i];\n"
                 "        s->Ppp[i] = P_INIT[i];\n    }\n"
                 "    s->solve = 0;\n    s->warm = 0;"}


def _template(name: str) -> str:
    return resources.files("sdrekit.codegen").joinpath("templates", name).read_text()


def _requires(text: str) -> list[str]:
    match = re.match(r"/\* requires:([^*]*)\*/\n", text)
    return match.group(1).split() if match else []


def _strip_requires(text: str) -> str:
    return re.sub(r"\A/\* requires:[^*]*\*/\n", "", text)


def large_lyapunov(design: Design) -> bool:
    """Whether the Lyapunov / Stein solves are the O(n^3) iterations (the rule of
    :mod:`sdrekit._jit.algorithm`: above ``KRONECKER_MAX_N``; Newton-Kleinman and Hewer)."""
    from .._jit.algorithm import CONSTANTS

    return (design.method in ("newton-kleinman", "hewer")
            and design.n > CONSTANTS["double"]["KRONECKER_MAX_N"])


def _kernels(roots: list[str], large: bool = False) -> str:
    """The template files ``roots`` and everything they require, dependencies first."""
    files = {"sym_index": "k_sym_index.c", "lu": "k_lu.c", "chol": "k_chol.c",
             "lyap_c": "k_lyap_c.c", "lyap_d": "k_lyap_d.c", "gramian": "k_gramian.c",
             "apply": "k_apply.c", "care_parts": "k_care_parts.c",
             "dare_parts": "k_dare_parts.c", "chol_solve": "k_chol_solve.c", "pd": "k_pd.c",
             "lyap_rhs": "k_lyap_rhs.c", "gj": "k_gj.c", "newton": "k_newton.c",
             "care2": "k_care2.c", "copy": "k_copy.c"}
    if large:
        files.update(lyap_c="k_lyap_c_sign.c", lyap_d="k_lyap_d_smith.c")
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


def _source(design: Design, prefix: str, pu: str, real: str, title: str) -> tuple[str, int]:
    """The .c text and the operation count of its SDC functions."""
    printer = CPrinter(real)
    num = Numbers(real)
    model_code, helpers, sdc_ops = sdc_code(design, prefix, printer)
    math = "\n".join(f"#define R_{k} {v}" for k, v in _MATH[real].items())
    sizes = [f"#define M {pu}_M   /* inputs */"] if design.m or design.kind != "sdc-kf" else []
    if design.kind == "sdc-kf":
        sizes.append(f"#define NY {pu}_NY /* measurements */")
    source_of = (f"{design.sdc.system.name} (states {', '.join(map(str, design.sdc.system.states))}"
                 f"), SDC {design.sdc.name}")
    prelude = (_template("prelude.c").replace("@LOCAL_SIZES@", "\n".join(sizes))
               .replace("@MATH_MACROS@", math).replace("@TITLE@", title)
               .replace("@SOURCE@", source_of).replace("@VERSION@", __version__))
    gramian = design.Q is None
    if design.kind == "sdc-kf":
        roots = (["gramian"] if gramian else []) + ["api_kf.c"]
        body = _kernels(roots)
        for key, value in kf_parts(design, pu).items():
            body = body.replace(f"@{key}@", value)
    else:
        solver = {"newton-kleinman": "solve_newton_kleinman.c", "hewer": "solve_hewer.c",
                  "fixed-point": "solve_fixed_point.c"}[design.method]
        closed_form = design.method == "newton-kleinman" and (design.n, design.m) == (2, 1)
        roots = (["gramian"] if gramian else []) + ["apply"] + (["care2"] if closed_form
                                                                else []) + [solver]
        if design.zone is not None:
            roots.append("zone_state.c" if design.zone.kind == "state" else "zone_deviation.c")
        roots.append("api_sdre.c")
        body = _kernels(roots, large_lyapunov(design))
        body = body.replace("@Q_SETUP@", q_setup(design, pu))
        body = body.replace("@STEP_BODY@", step_body(design, pu))
        body = body.replace("@CLOSED_FORM_CALL@", _CLOSED_FORM_CALL if closed_form else "")
        body = body.replace("@RESET_SOLVER@", _RESET[design.method == "fixed-point"])
        if design.zone is not None and design.zone.kind == "deviation":
            norm_name, norm_code = ZONE_NORMS[design.zone.ord]
            body = body.replace("@ZONE_NORM_NAME@", norm_name).replace("@ZONE_NORM@", norm_code)
        if design.saturation is not None:
            body = body.replace("@SAT_DOC@", ", clipped to [U_MIN, U_MAX]").replace(
                "@SATURATE@", "        if (v > U_MAX[i]) {\n            v = U_MAX[i];\n"
                f"            flags = {pu}_SATURATED;\n        }} else if (v < U_MIN[i]) {{\n"
                f"            v = U_MIN[i];\n            flags = {pu}_SATURATED;\n        }}\n")
        else:
            body = body.replace("@SAT_DOC@", "").replace("@SATURATE@", "")
    body = body.replace("@SIDX@", sym_index(design.n))
    sections = [prelude,
                _banner("design constants") + constants(design, num),
                _banner("removable singularities") + helpers_code(helpers) if helpers else "",
                _banner("SDC model") + model_code,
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
        Newton-Kleinman/Hewer corrections per start (default 20; three starts at most per
        step, see :mod:`sdrekit._jit.algorithm`, the rules the compiled Python step follows).
    tol : float, optional
        Their stopping tolerance on the relative Riccati residual (default 1e-13 for double,
        1e-5 for float: the compiled Python step's).
    cold_start : (n,) array, optional
        The state whose LQR design gives the warm start at init and the gain held until the
        first solve (default the origin).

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
    head = header(design, prefix, pu, real, title)
    leftover = re.findall(r"@[A-Z_]+@", source + head)
    if leftover:
        raise RuntimeError(f"internal error: unfilled template fields {sorted(set(leftover))}")
    flags = {name: bit for name, (bit, _doc) in active_flags(design).items()}
    info = budget(design, sdc_ops)
    result = GeneratedC(out_dir=out, prefix=prefix, real=real, design=design,
                        fields=list(fields(design)), flags=flags, budget=info)
    result.c_path.write_text(source)
    result.h_path.write_text(head)
    result.readme_path.write_text(readme(result, title))
    return result


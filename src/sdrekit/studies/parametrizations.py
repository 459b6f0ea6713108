"""Automatic SDC parametrizations on Erdem's system (thesis §3.2-3.4, figs 3.2-3.10): enumeration,
the §3.3.1 reachability decomposition, the Jacobian identity, surfaces, ranking, the iterative
procedure and the convex combination."""

from __future__ import annotations

import time

import numpy as np
import sympy as sp

from ..analysis import (
    bracket_decomposition,
    closed_loop,
    control_gap_objective,
    improve,
    jacobian_identity,
    open_loop,
    plane,
    rank_parametrizations,
    reachability,
    region,
)
from ..analysis.figures import surface_figure
from ..analysis.surfaces import VectorizedWeight
from ..model.blend import blend
from ..model.factorize import equivalent, factorize
from ..systems import erdem
from . import register
from .report import Comparison

_x1, _x2 = sp.symbols("x1 x2")
# thesis §3.3.1: R = {g, [f, g]} for (3.6), and per parametrization the vectors [a1; g], [a2; g]
# (each printed times x_i) and a1 L_g(x1) + a2 L_g(x2)
THESIS_R = sp.Matrix([[0, -2 * _x1**2 * _x2], [_x1, _x1 * _x2**2]])
THESIS_TERMS = {
    "A1": {"[a1; g]": [-2 * _x1 * _x2, _x2**2 - 1], "[a2; g]": [0, 0],
           "a1 Lg(x1) + a2 Lg(x2)": [0, -_x1]},
    "A2": {"[a1; g]": [0, -1], "[a2; g]": [-_x1**2, _x1 * _x2],
           "a1 Lg(x1) + a2 Lg(x2)": [_x1**2 * _x2, -_x1]},
    "A3": {"[a1; g]": [0, _x1**2 - 1], "[a2; g]": [-_x1**2, _x1 * _x2],
           "a1 Lg(x1) + a2 Lg(x2)": [_x1**2 * _x2, _x1 * (_x1**2 - 1)]},
}
_PROBE = (1.3, -0.7)            # where the symbolic terms are also compared as numbers
_COLORS = {"A1": "tab:green", "A2": "tab:red", "A3": "tab:blue"}
_Q_COLORS = {"Q = 10 (all entries)": "tab:green", "Q = diag(x1^2, x2^2)": "magenta",
             "Q = 2 I": "tab:blue"}


def _q_strategies():
    return {
        "Q = 10 (all entries)": 10.0 * np.ones((2, 2)),
        "Q = diag(x1^2, x2^2)": VectorizedWeight(
            lambda X: np.einsum("ni,ij->nij", X**2, np.eye(2)), name="diag(x1^2, x2^2)"),
        "Q = 2 I": 2.0 * np.eye(2),
    }


def _value(expr, point) -> float:
    return float(sp.sympify(expr).subs({_x1: point[0], _x2: point[1]}))


def _matches(case, candidates):
    out = {}
    for key in ("A1", "A2", "A3"):
        hit = next((c for c in candidates if equivalent(c, case[key], case.system.states)), None)
        out[key] = hit
    return out


def _enumeration(report, case):
    report.section("Enumeration of parametrizations (§3.2)")
    start = time.perf_counter()
    cands = factorize(case.system)
    elapsed = time.perf_counter() - start
    found = _matches(case, cands)
    report.text(
        f"`sk.factorize(erdem.system)` returned {len(cands)} distinct verified candidates in "
        f"{elapsed:.2f} s (budget 32; rules: powers, choice of factor, zero-sum cross terms (3.5) "
        "of degree <= 3 in each row). The thesis's forms are among them:")
    rows = []
    for key, hit in found.items():
        rows.append((key, "(3." + {"A1": "7", "A2": "8", "A3": "9"}[key] + ")",
                     hit.name if hit else "not found",
                     sp.sstr(hit.A_expr.tolist()) if hit else "",
                     hit.verification["A"] if hit else ""))
    report.table(["thesis form", "eq.", "candidate", "A(x)", "A(x)x = f(x) shown"], rows)
    if found["A3"] is not None:
        report.text("How the A3 candidate was built:\n\n```\n" + found["A3"].describe() + "\n```")
    report.compare([Comparison(f"{k} among factorize's candidates (1 = found)", 1.0,
                               float(v is not None), 0.0, eq)
                    for (k, v), eq in zip(found.items(), ("(3.7)", "(3.8)", "(3.9)"),
                                          strict=True)])
    return cands, found


def _decomposition(report, case):
    report.section("Reachability and its decomposition along the columns of A (§3.3.1)")
    R = reachability(case.system).matrix
    same = sp.simplify(R - THESIS_R) == sp.zeros(2)
    report.text(f"R = {{g, [f, g]}} = {sp.sstr(R.tolist())} (thesis: "
                f"{sp.sstr(THESIS_R.tolist())}); equal: {same}.")
    rows, comps = [], []
    for col in range(2):
        for i in range(2):
            comps.append(Comparison(f"R[{i}, {col}] at x = {_PROBE}",
                                    _value(THESIS_R[i, col], _PROBE), _value(R[i, col], _PROBE),
                                    1e-12, "§3.3.1"))
    for key, terms in THESIS_TERMS.items():
        d = bracket_decomposition(case[key])
        measured = {"[a1; g]": d.brackets[0], "[a2; g]": d.brackets[1],
                    "a1 Lg(x1) + a2 Lg(x2)": d.lie_sum}
        for label, thesis in terms.items():
            got = list(measured[label])
            same = all(sp.expand(a - b) == 0 for a, b in zip(got, thesis, strict=True))
            rows.append((key, label, sp.sstr(thesis), sp.sstr(got), "yes" if same else "**NO**"))
            for i in range(2):
                comps.append(Comparison(f"{key} {label}[{i}] at x = {_PROBE}",
                                        _value(thesis[i], _PROBE), _value(got[i], _PROBE),
                                        1e-12, "§3.3.1"))
        rows.append((key, "sum: [a1;g]x1 + [a2;g]x2 - sum a_i Lg(x_i)",
                     sp.sstr(list(THESIS_R[:, 1])),
                     sp.sstr(list(d.total)), d.verification))
    report.table(["A", "term", "thesis", "computed", "symbolically equal"], rows)
    report.compare(comps)
    report.text("The pieces differ between A1, A2 and A3 while their sum is the second column of R "
                "for each (checked symbolically against [f, g] computed from f). A1's [a2; g] "
                "vanishes, the term the thesis links to A1's failure.")


def _jacobian(report, case):
    report.section("Jacobian identity (3.19) J = (dA/dx) x + A")
    rows = []
    for key in ("A1", "A2", "A3"):
        ji = jacobian_identity(case[key])
        rows.append((key, sp.sstr(ji.correction.tolist()), ji.verification,
                     ji.error_at(np.array([2.0, 2.0]))))
    report.table(["A", "(dA/dx) x: what A misses as a linearization", "J = (dA/dx) x + A shown",
                  "||(dA/dx) x|| / ||J|| at (2, 2)"], rows)


def _surfaces(report, case, fast: bool):
    report.section("Determinant and eigenvalue surfaces (figs 3.2-3.10)")
    num = 41 if fast else 101
    pts, mesh = plane([(-3, 3), (-3, 3)], num)
    shape = mesh[0].shape
    opens = {k: open_loop(case[k], pts) for k in ("A1", "A2", "A3")}
    clip = (-30, 30)
    report.text(
        f"Grid {num} x {num} on [-3, 3]^2. Eigenvalues are ordered by increasing real part (as "
        "MATLAB orders a symmetric matrix's), lambda1 first; surfaces show real parts and are "
        f"clipped to {list(clip)} for display (they run to +-infinity).")
    specs = [("fig3_2_det_A", "det A(x)", lambda s: s.det, "3.2"),
             ("fig3_3_eig1_A", "Re lambda1(A(x))", lambda s: s.eig[:, 0].real, "3.3"),
             ("fig3_4_eig2_A", "Re lambda2(A(x))", lambda s: s.eig[:, 1].real, "3.4")]
    for name, zlabel, get, no in specs:
        fig = surface_figure(mesh, [(k, s.on(shape, get(s)), _COLORS[k]) for k, s in opens.items()],
                             title=f"{zlabel}: A1 green, A2 red, A3 blue (thesis fig {no})",
                             zlabel=zlabel, clip=clip)
        report.figure(fig, name, f"{zlabel} for A1, A2, A3 over the state grid (thesis fig {no})")
    at = np.array([[2.0, 2.0]])
    eig22 = {k: open_loop(case[k], at).eig[0] for k in opens}
    report.text(
        "Checks of the thesis's reading: det A2 = 1 and lambda1(A1) = -1 everywhere (figs 3.2, "
        "3.3, where A1 and A2 overlap). At (2, 2) the thesis says at least one eigenvalue is "
        "positive for all three forms; measured: " + "; ".join(
            f"{k}: {', '.join(f'{z.real:.3g}{z.imag:+.3g}i' for z in v)}" for k, v in eig22.items())
        + ". This holds for A1 and A3 but not for A2, whose eigenvalues are -1, -1 at every state.")
    report.compare([
        Comparison("det A2 over the grid (fig 3.2), value farthest from 1", 1.0,
                   float(opens["A2"].det[np.argmax(np.abs(opens["A2"].det - 1))]), 1e-12,
                   "§3.4.1"),
        Comparison("lambda1(A1) over the grid (fig 3.3), value farthest from -1", -1.0,
                   float(opens["A1"].eig[np.argmax(np.abs(opens["A1"].eig[:, 0] + 1)), 0].real),
                   1e-12, "§3.4.1"),
    ])
    R = 0.5
    timings = {}
    for key, nos in (("A2", ("3.5", "3.6", "3.7")), ("A3", ("3.8", "3.9", "3.10"))):
        closed = {}
        for label, Q in _q_strategies().items():
            start = time.perf_counter()
            closed[label] = closed_loop(case[key], Q, R, pts)
            timings[(key, label)] = time.perf_counter() - start
        failed = {lab: int(np.sum(~s.ok)) for lab, s in closed.items()}
        for (name, zlabel, get), no in zip(
                [("det", "det(A - BK)", lambda s: s.det),
                 ("eig1", "Re lambda1(A - BK)", lambda s: s.eig[:, 0].real),
                 ("eig2", "Re lambda2(A - BK)", lambda s: s.eig[:, 1].real)], nos, strict=True):
            fig = surface_figure(
                mesh, [(lab, s.on(shape, get(s)), _Q_COLORS[lab]) for lab, s in closed.items()],
                title=f"{zlabel} with {key}, R = {R} (thesis fig {no})", zlabel=zlabel,
                clip=(-60, 60) if name != "det" else (-50, 400))
            report.figure(fig, f"fig{no.replace('.', '_')}_{name}_{key}_closed_loop",
                          f"{zlabel} of the SDRE closed loop with {key}: Q = 10 (all entries) "
                          f"green, Q = diag(x1^2, x2^2) magenta, Q = 2 I blue (thesis fig {no})")
        report.text(f"{key}: points without a stabilizing Riccati solution: {failed}.")
    report.text(f"The thesis does not state R for these figures; R = {R} (the weight of the HJB "
                "optimum) is used.")
    pts200, _ = plane([(-3, 3), (-3, 3)], 200)
    rows = []
    for key in ("A2", "A3"):
        t0 = time.perf_counter()
        open_loop(case[key], pts200)
        t_open = time.perf_counter() - t0
        t0 = time.perf_counter()
        closed_loop(case[key], 2.0 * np.eye(2), R, pts200)
        t_closed = time.perf_counter() - t0
        rows.append((key, f"{1e3 * t_open:.1f} ms", f"{1e3 * t_closed:.1f} ms"))
    report.text("Cost of a 200 x 200 surface on this machine (closed loop: vectorized closed-form "
                "CARE for n = 2, m = 1; see benchmarks/bench_surfaces.py for the other methods):")
    report.table(["A", "open loop (det, eig)", "closed loop (CARE at 40 000 states)"], rows)


def _ranking(report, case, cands, found, fast: bool):
    report.section("Ranking the candidates (Q = 2 I, R = 0.5, against the HJB optimum)")
    chosen = {f"{k} = {v.name}": v for k, v in found.items() if v is not None}
    extra = [c for c in cands if c not in chosen.values()][: (1 if fast else 6)]
    for c in extra:
        chosen[c.name] = c
    x0s = [(2.0, 2.0)] if fast else [(2.0, 2.0), (5.0, 5.0)]
    ranking = rank_parametrizations(list(chosen.values()), Q=2.0 * np.eye(2), R=0.5,
                                    initial_states=x0s, t_final=10.0,
                                    optimal_cost=case.optimal_cost, region=[(-3, 3), (-3, 3)],
                                    names=list(chosen))
    headers, rows = ranking.table()
    report.table(headers, rows)
    report.text(
        "Order: a candidate whose SDRE fails from an initial state ranks last; then mean J / V "
        "(V(x0) = x1^2 + x2^2 is the optimal cost); ties by median controllability margin "
        "(sigma_min / sigma_max of [B, AB] over [-3, 3]^2). A1 is uncontrollable everywhere "
        "(A1 B = -B). Other candidates:\n\n" + "\n".join(
            f"- {c.name}: A = {sp.sstr(c.A_expr.tolist())}" for c in extra))
    pos = {n.split(" =")[0]: i for i, n in enumerate(ranking.names)}
    order_ok = pos.get("A3", 99) < pos.get("A2", 99) < pos.get("A1", 99)
    a3 = ranking[next(n for n in ranking.names if n.startswith("A3"))]
    report.compare([
        Comparison("rank order A3 > A2 > A1 (1 = yes)", 1.0, float(order_ok), 0.0, "§3.4"),
        Comparison("mean J / V of A3 (behaves like the optimum)", 1.0, a3.ratio, 1e-3, "§3.4"),
    ])


def _iterative(report, case):
    report.section("The iterative procedure of §3.2, started from A2")
    pts = region([(-3, 3), (-3, 3)], 7)
    objective = control_gap_objective(2.0 * np.eye(2), 0.5, case.optimal_control, pts)
    result = improve(case["A2"], points=region([(-3, 3), (-3, 3)], 11), objective=objective)
    rows = [(k + 1, t["eigenvalue"], str(np.round(t["at"], 3).tolist()), t["rule"],
             ", ".join(str(case.system.states[j]) for j in t["columns"]))
            for k, t in enumerate(result.targets)]
    report.table(["iteration", "eigenvalue nearest 0", "at x", "column rule",
                  "columns by influence"], rows)
    steps = "; ".join(p.zero_sum.describe(case.system.states) for p in result.steps) or "none"
    is_a3 = equivalent(result.best, case["A3"], case.system.states)
    report.text(
        f"Objective: mean squared gap between the SDRE input and u* = -2 x1 x2 at 49 states "
        f"(Q = 2 I, R = 0.5). {len(result.tried)} zero-sum proposals evaluated; accepted: {steps}. "
        f"Objective {result.start_score:.4g} -> {result.best_score:.3g}; the result "
        f"A = {sp.sstr(result.best.A_expr.tolist())} {'is' if is_a3 else 'is not'} Erdem's A3.")
    report.compare([Comparison("procedure from A2 reaches A3 (1 = yes)", 1.0, float(is_a3), 0.0,
                               "(3.9)")])


def _blend(report, case, fast: bool):
    report.section("Convex combination A(alpha) = (1 - alpha) A2 + alpha A3 (Topputo [26])")
    from ..controllers import SDRE
    from ..sim import simulate

    alphas = (0.5,) if fast else (0.0, 0.25, 0.5, 0.75, 1.0)
    rows = []
    for a in alphas:
        sdc = blend([case["A2"], case["A3"]], [1 - sp.Rational(a), sp.Rational(a)])
        traj = simulate(sdc, SDRE(sdc, 2.0 * np.eye(2), 0.5), (2.0, 2.0), 10.0)
        J = traj.cost(2.0 * np.eye(2), 0.5)
        rows.append((a, sp.sstr(sdc.A_expr.tolist()), J, J / case.optimal_cost((2.0, 2.0))))
    report.table(["alpha", "A(alpha)", "J from (2, 2)", "J / V"], rows)


@register("parametrizations",
          "SDC parametrizations: enumeration, reachability, surfaces, ranking (thesis ch. 3)")
def run(report, *, fast: bool = False) -> None:
    case = erdem()
    report.text("Erdem's system (3.6): x1' = -x1 + x1 x2^2, x2' = -x2 + x1 u, B = [0, x1]' (3.10).")
    cands, found = _enumeration(report, case)
    _decomposition(report, case)
    _jacobian(report, case)
    _surfaces(report, case, fast)
    _ranking(report, case, cands, found, fast)
    _iterative(report, case)
    _blend(report, case, fast)

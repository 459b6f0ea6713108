"""Erdem's system: J / V over a region of initial states for A1, A2, A3 and the best constant
blend of them (thesis §4.2 and ref. [26]), with Q = 2 I, R = 0.5, whose optimum is
``V(x) = x1^2 + x2^2`` -- the thesis compares two initial states; this covers a grid."""

from __future__ import annotations

import numpy as np

from ..analysis import best_blend, region_of_attraction
from ..controllers import SDRE
from ..systems import erdem

Q, R = 2.0 * np.eye(2), 0.5
DT = 0.005           # sampled at 200 Hz; the plant by RK4
T_FINAL = 15.0
BAND, DWELL = 1e-3, 0.1


def _grid(num):
    return {"x1": np.linspace(-3.0, 3.0, num), "x2": np.linspace(-3.0, 3.0, num)}


def maps(num: int, *, divisions: int = 4, search_num: int = 5) -> tuple[dict, object]:
    """``({name: RegionOfAttraction}, BlendSearch)`` for A1, A2, A3 and their best blend (the
    blend searched on a ``search_num`` grid with a ``1 / divisions`` alpha lattice)."""
    case = erdem()
    forms = {k: case[k] for k in ("A1", "A2", "A3")}
    kw = dict(t_final=T_FINAL, dt=DT, band=BAND, dwell=DWELL,
              optimal_cost=case.optimal_cost, progress=False)
    search = best_blend(list(forms.values()), _grid(search_num), Q=Q, R=R,
                        divisions=divisions, **kw)
    forms["best blend"] = search.best
    out = {}
    for name, sdc in forms.items():
        fast = sdc.compiled()
        out[name] = region_of_attraction(fast, SDRE(fast, Q, R), _grid(num), **kw)
    return out, search


def section(report, *, fast: bool = False) -> None:
    """The report section (coarse grids: 9 x 9 with ``fast``, else 15 x 15)."""
    if report.lacks("xarray", "sweep", "J / V over a region"):
        return
    import matplotlib.pyplot as plt

    num = 9 if fast else 15
    found, search = maps(num, divisions=2 if fast else 4, search_num=3 if fast else 5)
    report.section("J / V over a region: A1, A2, A3 and the best blend (ref. [26])")
    rows = []
    for name, roa in found.items():
        d = roa.data
        conv = d.converged.values
        ratio = d.cost_ratio.values[conv]
        ratio = ratio[np.isfinite(ratio)]  # V = 0 at the origin
        rows.append((name, f"{100 * conv.mean():.1f} %",
                     float(np.mean(ratio)) if ratio.size else float("nan"),
                     float(np.max(ratio)) if ratio.size else float("nan")))
    report.table(["SDC", "grid converged", "mean J / V", "max J / V"], rows)
    alpha = ", ".join(f"{a:g} {n}" for a, n in zip(search.best_alpha, search.names,
                                                   strict=True))
    report.text(
        f"A {num} x {num} grid of x0 in [-3, 3]^2 (coarse, to keep `reproduce all` short), the "
        f"SDRE with Q = 2 I, R = 0.5 sampled at {DT} s for up to {T_FINAL:g} s (converged: "
        f"|x| <= {BAND:g} for {DWELL} s), J against the optimum V(x0) = x1^2 + x2^2. A1 has no "
        "stabilizing Riccati solution wherever x2^2 > 1 (x1 uncontrollable and unstable "
        "there), so its runs fail. The best constant blend on a lattice of step "
        f"1/{len(np.unique(search.alphas)) - 1} (searched on a coarser grid) is alpha = "
        f"({alpha}): A3, whose SDRE is the HJB optimum, is not improved on.")
    fig, axes = plt.subplots(1, len(found), figsize=(3.6 * len(found), 3.4), sharey=True)
    for ax, (name, roa) in zip(np.atleast_1d(axes), found.items(), strict=True):
        roa.figure("cost_ratio", ax=ax, title=f"{name}: J / V")
    fig.tight_layout()
    report.figure(fig, "erdem_cost_ratio_maps", "J / V over x0 in [-3, 3]^2 for A1, A2, A3 and "
                  "the best blend (blank: not converged)")

"""Cart-pole recovery regions (thesis §4.3, fig 4.12): from which (phi0, w0) LQR, SDRE and
MET-SDRE bring the pendulum back with |E| <= 12 V, on a grid swept by :func:`sdrekit.sweep`.

The single line of initial angles from rest behind "beyond about 10 deg only SDRE still works"
(cartpole study, Kalman filter and noise) becomes a map over the initial angle and rate with full
state feedback, at the thesis's 20 ms sample time, the plant integrated by RK4 at 1 kHz.
"""

from __future__ import annotations

import numpy as np

from ..analysis import region_of_attraction
from ..controllers import LQR, METSDRE, SDRE
from ..systems import cartpole

DT = 0.02            # thesis §4.3 / Appendix A
SUBSTEPS = 20        # RK4 at 1 kHz
Q = np.diag([1e3, 1.0, 5e3, 1e2])   # Appendix A
U_MAX = 12.0
BAND = {"x": 0.05, "v": 0.05, "phi": np.radians(0.5), "w": 0.05}
DWELL = 1.0


def controllers() -> dict:
    """LQR on the Euler model (4.18)-(4.19), SDRE on (4.16) (Euler, the exact DARE by the fused
    step) and MET-SDRE (zone |phi| < 4 deg) around that SDRE; all +-12 V."""
    case = cartpole()
    fast = case.sdc.compiled()
    Ad, Bd = case.discrete_model(DT, "euler")

    def sdre():
        return SDRE(fast, Q, 1.0, dt=DT, discretization="euler", saturation=U_MAX)

    return {"LQR": LQR(Ad, Bd, Q, 1.0, dt=DT, saturation=U_MAX), "SDRE": sdre(),
            "MET-SDRE": METSDRE(sdre(), zone=case.linear_zone(4.0))}


def generated_float(sdre, workdir) -> object | None:
    """The SDRE's generated C code in single precision (what a Cortex-M4F runs), built with gcc;
    None without gcc."""
    import shutil

    if shutil.which("gcc") is None:
        return None
    from ..codegen import CController, generate_c

    return CController(generate_c(sdre, workdir, real="float", prefix="cartpole_roa_f"))


def maps(num: int, t_final: float = 10.0, *, workdir=None) -> dict:
    """The recovery region of each controller on a ``num x num`` grid, phi0 in +-30 deg and w0
    in +-3 rad/s (x0 = v0 = 0); with ``workdir`` also of the SDRE's generated float C code."""
    case = cartpole()
    grid = {"phi": np.radians(np.linspace(-30.0, 30.0, num)), "w": np.linspace(-3.0, 3.0, num)}
    found = controllers()
    if workdir is not None:
        c = generated_float(found["SDRE"], workdir)
        if c is not None:
            found["SDRE, C float"] = c
    return {name: region_of_attraction(case.sdc, ctrl, grid, t_final=t_final, dt=DT,
                                       substeps=SUBSTEPS, band=BAND, dwell=DWELL,
                                       bounds={"phi": np.pi / 2}, weights=(Q, np.eye(1)),
                                       progress=False)
            for name, ctrl in found.items()}


def largest_from_rest(roa) -> float:
    """The largest phi0 >= 0 [deg] of the contiguous recovered range from rest (w0 = 0)."""
    line = roa.data.converged.sel(w=0.0, method="nearest")
    phi = np.degrees(line.phi.values)
    order = np.argsort(phi)
    best = float("nan")
    for k in order[phi[order] >= -1e-9]:
        if not line.values[k]:
            break
        best = float(phi[k])
    return best


def section(report, *, fast: bool = False) -> None:
    """The report section (coarse grid: 11 x 11 with ``fast``, else 21 x 21)."""
    if report.lacks("xarray", "sweep", "Recovery regions (fig 4.12 as a map)"):
        return
    import tempfile

    import matplotlib.pyplot as plt

    num = 11 if fast else 21
    with tempfile.TemporaryDirectory(prefix="sdrekit-roa-c-") as work:
        found = maps(num, workdir=work)
    c_float = found.get("SDRE, C float")
    report.section("Recovery regions in (phi0, w0) (fig 4.12 as a map)")
    rows = []
    common = np.logical_and.reduce([r.data.converged.values for r in found.values()])
    for name, roa in found.items():
        conv = roa.data.converged.values
        rows.append((name, f"{100 * conv.mean():.1f} %", largest_from_rest(roa),
                     float(np.median(roa.data.settling_time.values[conv])) if conv.any()
                     else float("nan"),
                     float(np.mean(roa.data.cost.values[common])) if common.any()
                     else float("nan")))
    report.table(["controller", "grid recovered", "largest phi0 from rest [deg]",
                  "median settling [s]", "mean J where all recover"], rows)
    step = 60.0 / (num - 1)
    report.text(
        f"A {num} x {num} grid (a coarse one, to keep `reproduce all` short; "
        "`sdrekit sweep cartpole` draws the 121 x 121 map) of initial angle phi0 in +-30 deg "
        f"(step {step:.1f} deg) and rate w0 in +-3 rad/s, cart at rest at the origin; full state "
        f"feedback at Ts = {DT} s, the plant by RK4 at 1 kHz, |E| <= {U_MAX:g} V. Recovered: "
        "inside |x|, |v| <= 0.05, |phi| <= 0.5 deg, |w| <= 0.05 for 1 s within 10 s; a run stops "
        "once |phi| > 90 deg. The line sweep above (from rest, through the Kalman filter, with "
        "noise) corresponds to the w0 = 0 row; here the angle from rest is resolved to the grid "
        "step. "
        "The regions coincide to within a grid step: at +-12 V the actuator, not the control "
        "law, bounds what can be recovered (the bound of the unstable mode, see above); the "
        "laws differ in cost J (Q of Appendix A, R = 1) over the states all of them recover.")
    if c_float is not None:
        same = int((c_float.data.converged.values == found["SDRE"].data.converged.values).sum())
        report.text(
            "\"SDRE, C float\" is the SDRE's generated C code in single precision (what the "
            "Cortex-M4F of `sdrekit pil` runs), swept in the same batched kernel, its states and "
            f"inputs rounded to float32 at each call: it agrees with the double SDRE on {same} "
            f"of the {c_float.data.converged.size} initial states.")
    else:
        report.text("(The SDRE's generated float C code is not mapped: no gcc.)")
    fig, axes = plt.subplots(1, len(found), figsize=(4.2 * len(found), 3.8), sharey=True)
    for ax, (name, roa) in zip(np.atleast_1d(axes), found.items(), strict=True):
        roa.figure(ax=ax, scale={"phi": 180 / np.pi}, labels={"phi": "phi0 [deg]",
                                                               "w": "w0 [rad/s]"},
                   title=f"{name}: {100 * roa.fraction:.1f} %")
    fig.tight_layout()
    report.figure(fig, "roa_phi_w", "Recovered initial states (green) with +-12 V: LQR, SDRE, "
                  "MET-SDRE" + (", the SDRE's float C code" if c_float is not None else ""))

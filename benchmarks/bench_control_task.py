"""Time per control task of LQR, MPC, SDRE and MET-SDRE on the cart-pole (thesis Table 4.3).

Every controller is replayed on the same recorded run (the fixed-point SDRE from 6 deg, with
noise and the Kalman filter); each sample keeps its fastest replay. Times are printed as
milliseconds and as ratios to the LQR measured in the same process, beside the thesis's XMOS
figures. Run from the repository root:

    PYTHONPATH=src python benchmarks/bench_control_task.py [--repeat 20] [--seconds 10]
"""

from __future__ import annotations

import argparse

import numpy as np

from sdrekit.sim.timing import time_task
from sdrekit.studies import cartpole as study


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=20, help="replays per controller")
    parser.add_argument("--seconds", type=float, default=10.0, help="length of the recorded run")
    parser.add_argument("--horizon", type=int, default=20, help="MPC horizon [samples]")
    args = parser.parse_args(argv)

    ctrls = study.controllers(horizon=args.horizon)
    loop = study.Loop(t_final=args.seconds)
    times, reference = study.timing_table(ctrls, loop, repeat=args.repeat)
    laws = {name: time_task(ctrl, reference.extras["estimates"], repeat=args.repeat)
            for name, ctrl in ctrls.items()}
    base, base_law = times["LQR"], laws["LQR"]
    lqr_thesis = study.THESIS_TIMES["LQR"]
    print(f"{len(reference.t)} samples, fastest of {args.repeat} replays; task = Kalman step + "
          "control law")
    header = (f"{'task':<20}{'best':>8}{'median':>8}{'worst':>8}{'med/LQR':>9}"
              f"{'law med':>9}{'law/LQR':>9}   thesis best/worst (ratio to LQR)")
    print(header)
    print("-" * len(header))
    for name, tt in times.items():
        best, median, worst = tt.ms()
        law = laws.get(name)
        law_cols = (f"{1e3 * law.median:>9.3f}{law.median / base_law.median:>9.2f}"
                    if law is not None else f"{'-':>9}{'-':>9}")
        thesis = study.THESIS_TIMES.get(study.THESIS_ROW.get(name, ""))
        thesis_col = ("" if thesis is None else
                      f"   {thesis[0]:.2f}/{thesis[1]:.2f} ms "
                      f"({thesis[0] / lqr_thesis[0]:.2f}/{thesis[1] / lqr_thesis[1]:.2f})")
        print(f"{name:<20}{best:>8.3f}{median:>8.3f}{worst:>8.3f}"
              f"{tt.median / base.median:>9.2f}{law_cols}{thesis_col}")
    met = ctrls["MET-SDRE"]
    inside = np.mean([met.inside(x) for x in reference.extras["estimates"]])
    print(f"(ms; MET-SDRE in its |phi| < 4 deg zone on {100 * inside:.0f} % of the samples)")


if __name__ == "__main__":
    main()

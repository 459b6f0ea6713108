"""Sweep benchmarks of issue 13, all in one process: batched SDRE closed-loop steps/s (with the
fused numba step and with the generated C controller of the same design) against a Python loop
over the fused step, the 121 x 121 cart-pole region-of-attraction map, and two Dask
worker processes against one.

Run from the repository root: ``python benchmarks/bench_sweep.py [--quick]`` (the full map takes
minutes on a 2-core machine).
"""

import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from sdrekit.bench import sweep_bench as sb
from sdrekit.bench.suite import load_average

if __name__ == "__main__":
    quick = "--quick" in sys.argv
    print(f"load average before: {load_average()}, cores: {os.cpu_count()}")
    import numba

    threads = numba.get_num_threads()
    seconds, N = (0.2, 8) if quick else (2.0, 64)
    loop, rate, one, rate_c, one_c = 0.0, 0.0, 0.0, 0.0, 0.0
    for _ in range(5):  # in turns, best of each: the machine's speed drifts within a minute
        loop = max(loop, sb.python_loop_rate(seconds, 2 if quick else 8))
        rate = max(rate, sb.batched_rate(N, seconds))
        rate_c = max(rate_c, sb.batched_rate(N, seconds, generated=True))
        numba.set_num_threads(1)
        one = max(one, sb.batched_rate(N, seconds))
        one_c = max(one_c, sb.batched_rate(N, seconds, generated=True))
        numba.set_num_threads(threads)
    print(f"Python loop over the fused step: {loop:,.0f} steps/s")
    for label, r2, r1 in (("fused numba step", rate, one), ("generated C step", rate_c, one_c)):
        print(f"batched sk.sweep, {label}, {threads} threads: {r2:,.0f} steps/s "
              f"({r2 / loop:.1f}x; target 1,000,000 and 4x); 1 thread: {r1:,.0f} "
              f"({r1 / loop:.1f}x)")
    num = 21 if quick else 121
    wall, share = sb.roa_map_seconds(num, 2.0 if quick else 10.0)
    print(f"{num} x {num} map: {wall:.1f} s, {100 * share:.1f} % converged (target < 180 s "
          "for 121 x 121)")
    one, two, ratio = sb.dask_speedup(16 if quick else 384, 0.2 if quick else 4.0)
    print(f"Dask LocalCluster: 1 worker {one:.2f} s, 2 workers {two:.2f} s: {ratio:.2f}x "
          "(target 1.6x)")
    print(f"load average after: {load_average()}")

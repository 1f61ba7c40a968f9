"""Planner time per path sample at 1e3, 1e4, 1e5 samples, and the fitted exponent.

Whole pipeline (resampling, redundancy QP, TOPP-RA, Ruckig, report) on seed 000 Table 7 circles
for suspended7 at 1 mm spacing; run on one core: ``taskset -c 0 python -m benchmarks.bench_planner``.
Target (issue): <= 0.5 ms per sample, exponent between 0.9 and 1.1.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import time  # noqa: E402

import numpy as np  # noqa: E402

import robots  # noqa: E402
from planner.path import SprayPath, patterns  # noqa: E402
from planner.pipeline import PlanOptions, plan  # noqa: E402


def run(sizes: tuple[int, ...] = (1, 4, 40)) -> list[dict]:
    """Plan k circle strokes (the first size uses a 160 mm circle, ~1e3 samples)."""
    robot = robots.load("suspended7")
    circle = patterns.circle()
    plan(circle, robot, PlanOptions(speed=0.2))  # warm-up: imports and caches
    small = patterns.circle(start=(-0.75, -0.16, -1.4), radius=0.16)
    rows = []
    for i, k in enumerate(sizes):
        base = small if i == 0 else circle
        path = SprayPath(tuple(base.strokes) * k, "circles")
        t0 = time.perf_counter()
        result = plan(path, robot, PlanOptions(speed=0.2))
        wall = time.perf_counter() - t0
        n = result.report["path_samples"]
        rows.append(
            {
                "samples": n,
                "seconds": wall,
                "ms_per_sample": 1000 * wall / n,
                "feasible": result.feasible,
            }
        )
    return rows


def main() -> int:
    rows = run()
    for r in rows:
        print(
            f"{r['samples']:7d} samples  {r['seconds']:7.2f} s  {r['ms_per_sample']:.3f} ms/sample"
            f"  feasible={r['feasible']}"
        )
    x = np.log([r["samples"] for r in rows])
    y = np.log([r["seconds"] for r in rows])
    print(f"fitted exponent {np.polyfit(x, y, 1)[0]:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

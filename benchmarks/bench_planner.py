"""Planner time per path sample on corner-rich paths and circles, the scaling exponent, long strokes.

Whole pipeline (resampling, redundancy QP, TOPP-RA, Ruckig, report) on suspended7, default
backend, one core: ``taskset -c 0 python -m benchmarks.bench_planner [--quick]``.

- the corner-rich cases of the suite (:data:`benchmarks.cases.CORNER_CASES`: the sharp 500 mm
  rectangle and the 600 x 400 mm serpentine as single strokes at 300 mm/s, the shell raster);
- the scaling runs (:func:`benchmarks.scaling.run_scaling`: copies of a 1 m circle and of a 1 m
  sharp square, 1e3 / 1e4 / 1e5 samples, --quick without 1e5) and the 1 m vs 10 m helix.

Targets (issue 17, :mod:`benchmarks.targets`): <= 0.3 ms per sample on the worst of them,
exponent between 0.9 and 1.1, the 10 m helix within 1.5x the 1 m one's time per sample.
Timings are wall clock and the best of repeated runs; the CPU time is printed beside the corner
cases so that a loaded machine shows as wall >> CPU.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import time  # noqa: E402

import robots  # noqa: E402
from benchmarks.cases import CORNER_CASES, build_case  # noqa: E402
from benchmarks.scaling import run_scaling  # noqa: E402
from benchmarks.targets import (  # noqa: E402
    TARGET_LONG_STROKE_RATIO,
    TARGET_MS_PER_SAMPLE,
    targets,
)
from planner.pipeline import PlanOptions, plan  # noqa: E402

#: Runs per corner-rich case; the fastest is kept (other load on a shared machine).
REPEATS = 3


def run_corner_cases(repeats: int = REPEATS) -> list[dict]:
    """Plan each corner-rich case whole (every stroke in one plan); best wall and CPU time."""
    rows = []
    for name in CORNER_CASES:
        case = build_case(name)
        robot = robots.load(case.robot)
        opts = PlanOptions(speed=case.speed)
        plan(case.path, robot, opts)  # warm-up: imports and caches
        best = (float("inf"), float("inf"))
        for _ in range(repeats):
            t0, c0 = time.perf_counter(), time.process_time()
            result = plan(case.path, robot, opts)
            best = min(best, (time.perf_counter() - t0, time.process_time() - c0))
        n = result.report["path_samples"]
        rows.append(
            {
                "case": name,
                "strokes": len(case.path.strokes),
                "samples": n,
                "seconds": best[0],
                "cpu_seconds": best[1],
                "ms_per_sample": 1000 * best[0] / n,
                "feasible": result.feasible,
            }
        )
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.bench_planner")
    ap.add_argument("--quick", action="store_true", help="scaling without the 1e5 runs")
    args = ap.parse_args(argv)
    print(f"load average {os.getloadavg()[0]:.2f} (1 min) on {os.cpu_count()} CPUs")
    corner = run_corner_cases()
    for r in corner:
        print(
            f"{r['case']:20s} {r['strokes']:3d} strokes {r['samples']:6d} samples "
            f"{r['seconds']:6.2f} s (CPU {r['cpu_seconds']:.2f} s)  {r['ms_per_sample']:.3f} "
            f"ms/sample  feasible={r['feasible']}"
        )
    sc = run_scaling(quick=args.quick)
    for sh in sc["shapes"]:
        for x in sh["points"]:
            print(
                f"{sh['shape']:7s} x{x['copies']:<4d} {x['samples']:7d} samples "
                f"{x['planning_time_s']:7.2f} s  {x['time_per_sample_ms']:.3f} ms/sample"
            )
        print(f"{sh['shape']:7s} fitted exponent {sh['exponent']:.3f}")
    for x in sc["long_strokes"]["points"]:
        print(
            f"helix {x['length_m']:4.0f} m {x['samples']:7d} samples {x['planning_time_s']:7.2f} s"
            f"  {x['time_per_sample_ms']:.3f} ms/sample"
        )
    print(
        f"long stroke ratio {sc['long_strokes']['ratio']:.2f} "
        f"(target <= {TARGET_LONG_STROKE_RATIO:g}); per-sample target {TARGET_MS_PER_SAMPLE:g} ms"
    )
    worst = max(corner, key=lambda r: r["ms_per_sample"])
    met = "met " if worst["ms_per_sample"] <= TARGET_MS_PER_SAMPLE else "MISS"
    print(
        f"  {met} planner time per sample, worst corner-rich case ({worst['case']}): "
        f"{worst['ms_per_sample']:.3f} (<= {TARGET_MS_PER_SAMPLE:g} ms)"
    )
    for t in targets({"rows": [], "ik_speed": [], "scaling": sc}):
        print(
            f"  {'met ' if t['met'] else 'MISS'} {t['name']}: {t['measured']:.3f} ({t['required']})"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Does the plan hold the spray speed?  Issue 12's rows: every redundancy method side by side.

``python -m benchmarks.bench_speed [--quick | --suite] [--cases NAME ...] [--methods NAME ...]``

For each case (the corner-rich ones of :data:`benchmarks.cases.CORNER_CASES` - the sharp
500 x 500 mm rectangle and the 600 x 400 mm serpentine as single strokes at 300 mm/s, the shell
raster - and the seeds' cases) and each method of ``planner.redundancy.METHODS`` the whole path
is planned with the default options (``min_speed_ratio`` 0.95, corners sized within 20 mm) and
the row gives: feasible, the lowest spray speed ratio of the timed plan (also of a plan refused
for it), the largest indicator, the largest corner deviation from the user's polyline (mm), the
redundancy stage's time and the whole plan's time (s) and its time per 1,000 path samples.

Targets (issue 12): speed ratio >= 0.95 on the rectangle and the serpentine (or an exit-1 plan
that says why); the ``speed`` method's ratio >= qp's and its largest indicator <= qp's + 0.02 on
every case; <= 2 s of solve time per 1,000 samples.  ``--quick`` runs the rectangle and the
circle of seed 000 only; ``--suite`` adds the rest of the suite's cases (random strokes on every
bundled robot, seed 001's, the URDF arm).  Times are wall (``redundancy``, ``plan``) and the
plan's CPU time (``time.process_time``) beside it, as the machine may be shared; the whole
plan's CPU time per 1,000 samples bounds the solve's from above.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import time  # noqa: E402

import robots  # noqa: E402
from benchmarks.cases import CORNER_CASES, build_case, case_names  # noqa: E402
from planner.pipeline import PlanOptions, plan  # noqa: E402
from planner.redundancy import METHODS, RedundancyOptions  # noqa: E402

#: The cases of the table (issue 12 names the rectangle and the serpentine), then the rest of
#: the suite's cases (``--suite``).
CASES = (*CORNER_CASES, "s000-rectangle", "s000-circle", "s002-puma-rail", "s002-rv2fb-rail")
SUITE_CASES = (*CASES, *(n for n in case_names() if n not in CASES))
QUICK_CASES = ("corners-rectangle", "s000-circle")


def row(case_name: str, method: str, quick: bool = False) -> dict:
    """Plan one case with one method; the issue's figures of the result."""
    case = build_case(case_name, quick=quick)
    robot = robots.load(case.robot)
    opts = PlanOptions(speed=case.speed, redundancy=RedundancyOptions(method=method))
    t0, c0 = time.perf_counter(), time.process_time()
    result = plan(case.path, robot, opts)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    rep = result.report
    corners = [
        c["deviation_mm"]
        for st in rep["strokes"]
        for c in st.get("corners") or []
        if c.get("deviation_mm") is not None
    ]
    solve = sum(float(st["redundancy_stats"].get("time_s", 0.0)) for st in rep["strokes"])
    samples = int(rep.get("path_samples") or 0)
    return {
        "case": case_name,
        "method": method,
        "feasible": bool(result.feasible),
        "min_speed_ratio": rep.get("min_speed_ratio"),
        "max_indicator": rep.get("max_indicator"),
        "max_corner_deviation_mm": max(corners) if corners else 0.0,
        "redundancy_time_s": solve,
        "plan_time_s": wall,
        "plan_cpu_s": cpu,
        "samples": samples,
        "solve_s_per_1000": 1000.0 * solve / samples if samples else None,
        "plan_cpu_s_per_1000": 1000.0 * cpu / samples if samples else None,
        "failure": (rep.get("failure") or [{}])[0].get("reason", "")[:160],
    }


def _f(v, spec: str = ".3f") -> str:
    return "-" if v is None else format(v, spec)


def markdown(rows: list[dict]) -> str:
    """The table of the closing note and the README."""
    lines = [
        "| case | method | feasible | min speed ratio | max indicator | corner dev [mm] "
        "| redundancy [s] | plan [s] | plan CPU [s] | solve s / 1000 samples "
        "| plan CPU s / 1000 samples |",
        "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r['case']} | {r['method']} | {'yes' if r['feasible'] else 'no'} "
            f"| {_f(r['min_speed_ratio'])} | {_f(r['max_indicator'])} "
            f"| {_f(r['max_corner_deviation_mm'], '.1f')} | {_f(r['redundancy_time_s'], '.2f')} "
            f"| {_f(r['plan_time_s'], '.2f')} | {_f(r['plan_cpu_s'], '.2f')} "
            f"| {_f(r['solve_s_per_1000'], '.2f')} | {_f(r['plan_cpu_s_per_1000'], '.2f')} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="two short cases only")
    ap.add_argument("--suite", action="store_true", help="every case of the suite as well")
    ap.add_argument("--cases", nargs="*", help=f"case names (default: {', '.join(CASES)})")
    ap.add_argument("--methods", nargs="*", help=f"methods (default: {', '.join(METHODS)})")
    args = ap.parse_args(argv)
    cases = args.cases or (QUICK_CASES if args.quick else SUITE_CASES if args.suite else CASES)
    rows = []
    for name in cases:
        for method in args.methods or list(METHODS):
            rows.append(row(name, method, args.quick))
            r = rows[-1]
            print(
                f"{name} {method}: feasible {r['feasible']}, ratio {_f(r['min_speed_ratio'])}, "
                f"J {_f(r['max_indicator'])}, plan {r['plan_time_s']:.1f} s",
                flush=True,
            )
    print(markdown(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

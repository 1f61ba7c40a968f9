"""The benchmark suite: closed-form IK vs redundancy QP vs relay vs numerical IK (``cli.py bench``).

Run from the repository root::

    python cli.py bench [--quick] [--cases NAME ...] [--workers N] [-o DIR]

What it measures
----------------
Cases (:mod:`benchmarks.cases`, fixed seeds): seed 000 Table 7 shapes on ``suspended7``, seed 002
Sec. 5/6-style paths on ``puma-rail`` and ``rv2fb-rail``, seeded random strokes on every robot, the
shell raster, seed 001's line and circle on ``spray6``.  Methods on every case:

``fixed``
    closed-form IK with the redundancy held (rail at its home, or the best arm angle at the start);
``relay``
    seed 002 Fig. 5;
``qp-<backend>``
    the redundancy QP with each installed backend (:func:`solvers.qp.available_backends`);
``numik``
    numerical IK (:func:`robots.numik.ik_from`, damped least squares on pinocchio) following the
    path sample by sample from the previous solution, started from the ``fixed`` method's first
    solution; the rail is locked at that value like ``fixed`` (the arm angle of an SRS arm cannot
    be locked: DLS moves it freely along its minimum-norm steps).

On robots without redundancy (``spray6``) relay and QP are the closed form itself.

Every stroke is planned on its own (``planner.pipeline.plan`` of a one-stroke path: the redundancy
is resolved per stroke anyway), so that planning time per sample has a median and a worst value
over strokes; each stroke is planned twice per method and the less disturbed run's time kept
(:data:`benchmarks.measure.PLAN_REPEATS`), after a warm-up of every method
(:func:`benchmarks.measure.warm_up`: imports and compiled kernels load outside the timed runs).  Metrics per case and method (rows of the JSON, see :func:`aggregate`):
completion (share of samples with a joint solution on the method's configuration), followed
(share before the first failure), largest and mean indicator, smallest distance to a joint limit,
peak joint speed and acceleration needed at the commanded TCP speed from the joint path q(s)
(``|dq/ds| v`` and ``|d2q/ds2| v^2``, as shares of the limits), joint path length, jumps (branch
flips or singular passages), largest TCP deviation, planning time per sample, and the feasible
constant spray speed (``min_speed_ratio`` of the plan report).

Besides: closed-form vs numerical IK samples per second on the same poses, planner scaling against
1e3, 1e4, 1e5 path samples with the fitted exponent, and the controllers (MDC, PID, dual loop with
feedforward) on the seed trajectories next to the seeds' own numbers.

Results: ``benchmarks/results/<date>-<commit>.json`` (or ``-o DIR``), a Markdown table and PNG
plots beside it.  Timings are wall clock, one thread per worker process, and depend on the machine
and its load: nothing here asserts on them.

Modules, one concept each: :mod:`benchmarks.tasks` (units of work, worker processes),
:mod:`benchmarks.measure` (per-case planning and IK timing), :mod:`benchmarks.metrics` and
:mod:`benchmarks.aggregate` (per-stroke records, rows), :mod:`benchmarks.scaling`,
:mod:`benchmarks.controllers`, :mod:`benchmarks.targets`, :mod:`benchmarks.report` (Markdown,
JSON) and :mod:`benchmarks.plots` (PNG).  This module runs them and re-exports their public names.
"""

from __future__ import annotations

import datetime
import sys
from pathlib import Path
from typing import Any

from benchmarks.aggregate import ROW_KEYS, aggregate
from benchmarks.cases import SEED, case_names
from benchmarks.controllers import SEED000_TABLE8, SEED001_TABLES, SOURCE_OURS, run_controllers
from benchmarks.measure import (
    CF_REPEATS,
    NUMIK_MAX_ITER,
    PLAN_REPEATS,
    evaluate_case,
    follow_numik,
    methods,
)
from benchmarks.metrics import count_jumps, first_bad, joint_path_metrics
from benchmarks.plots import plot
from benchmarks.provenance import checkout_commit, machine_info
from benchmarks.report import RESULTS_DIR, markdown, write
from benchmarks.scaling import (
    SCALING_REPEATS,
    SCALING_SIZES,
    SCALING_SIZES_QUICK,
    fit_exponent,
    run_scaling,
)
from benchmarks.targets import TARGET_EXPONENT, TARGET_IK_RATIO, TARGET_MS_PER_SAMPLE, targets
from benchmarks.tasks import EXTRA_TASKS, execute, task_list, worker_count
from robots.errors import InputError


def run(
    quick: bool = False,
    cases: list[str] | None = None,
    workers: int | None = None,
    progress: bool = True,
) -> dict:
    """Run the suite and return the JSON-ready result (see the module docstring)."""
    tasks = task_list(cases)
    workers = worker_count(workers, quick, len(tasks))
    results, wall = execute(tasks, quick, workers, progress)
    case_info, rows, ik = _collect_cases(results)
    result = {
        "benchmark": "suite",
        "date": datetime.date.today().isoformat(),
        "commit": checkout_commit(),
        "machine": machine_info(),
        "settings": {
            "quick": bool(quick),
            "tasks": tasks,
            "workers": workers,
            "seed": SEED,
            "methods": methods(quick),
            "threads_per_worker": 1 if workers > 1 else None,
            "numik_max_iter": NUMIK_MAX_ITER,
            "plan_repeats": PLAN_REPEATS,
        },
        "cases": case_info,
        "rows": rows,
        "ik_speed": ik,
        "scaling": results["scaling"][0] if "scaling" in results else None,
        "controllers": _collect_controllers(results),
        "tracking_sweep": results["controllers-sweep"][0]
        if "controllers-sweep" in results
        else None,
        "wall_time_s": wall,
    }
    result["targets"] = targets(result)
    return result


def _collect_cases(results: dict[str, tuple[Any, float]]) -> tuple[list, list, list]:
    """Case descriptions, rows and IK speed entries of the case tasks, in case order."""
    case_info, rows, ik = [], [], []
    for name in case_names():
        if name in results:
            out, dt = results[name]
            case_info.append(dict(out["case"], wall_time_s=dt))
            rows += out["rows"]
            if out["ik_speed"] is not None:
                ik.append(dict(out["ik_speed"], case=name, robot=out["case"]["robot"]))
    return case_info, rows, ik


def _collect_controllers(results: dict[str, tuple[Any, float]]) -> list[dict] | None:
    """The controller rows, seed 000 first; None when no controller task ran."""
    controllers = None
    if any(t.startswith("controllers-") for t in results):
        controllers = []
        for key in ("controllers-s000", "controllers-s001"):
            if key in results:
                controllers += results[key][0]
    return controllers


def main_bench(args: Any) -> int:
    """``cli.py bench``: run, write, print the Markdown; 0 (a report, even when a target is missed).

    Parameters
    ----------
    args
        ``quick`` (bool), ``cases`` (list of names or None), ``workers`` (int or None),
        ``outdir`` (str or None).

    Raises
    ------
    InputError
        Unknown case names, bad worker count, an output path that is not a directory.
    """
    cases = getattr(args, "cases", None)
    quick = bool(getattr(args, "quick", False))
    workers = getattr(args, "workers", None)
    outdir = getattr(args, "outdir", None)
    if outdir is not None and Path(outdir).exists() and not Path(outdir).is_dir():
        raise InputError("exists and is not a directory", source=str(outdir))
    task_list(cases)  # bad names are bad input before any work
    result = run(quick=quick, cases=cases, workers=workers, progress=True)
    paths = write(result, outdir)
    print(markdown(result))
    print(
        f"written: {paths['json']}, {paths['markdown'].name}, "
        + ", ".join(p.name for p in paths["plots"])
    )
    return 0


__all__ = [
    "methods",
    "evaluate_case",
    "run",
    "run_scaling",
    "run_controllers",
    "targets",
    "markdown",
    "plot",
    "write",
    "main_bench",
    "joint_path_metrics",
    "aggregate",
    "count_jumps",
    "first_bad",
    "fit_exponent",
    "follow_numik",
    "ROW_KEYS",
    "RESULTS_DIR",
    "EXTRA_TASKS",
    "SCALING_SIZES",
    "SCALING_SIZES_QUICK",
    "SCALING_REPEATS",
    "NUMIK_MAX_ITER",
    "CF_REPEATS",
    "TARGET_IK_RATIO",
    "TARGET_MS_PER_SAMPLE",
    "TARGET_EXPONENT",
    "SEED000_TABLE8",
    "SEED001_TABLES",
    "SOURCE_OURS",
]

if __name__ == "__main__":  # pragma: no cover - the CLI is the entry point
    import argparse

    ap = argparse.ArgumentParser(prog="python -m benchmarks.suite")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--cases", nargs="*")
    ap.add_argument("--workers", type=int)
    ap.add_argument("-o", "--outdir")
    sys.exit(main_bench(ap.parse_args()))

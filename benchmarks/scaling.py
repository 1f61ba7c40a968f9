"""Planner time against the number of path samples, and the fitted power law.

In: the sizes (copies of a 1000-sample circle, :func:`benchmarks.cases.scaling_path`).  Out: the
best planning time per size and the exponent k of ``t = c n^k``.
"""

from __future__ import annotations

import math

import numpy as np

import robots
from benchmarks.cases import scaling_path
from planner.pipeline import PlanOptions, plan
from robots.errors import InputError

#: Path samples of the scaling runs (copies of a 1000-sample stroke).
SCALING_SIZES = (1_000, 10_000, 100_000)
SCALING_SIZES_QUICK = (1_000, 10_000)
#: Runs per size; the fastest is kept.  assumption: 2 filters most of the load of a shared machine
#: and keeps the 1e5-sample run (~20 s each) affordable.  The same count for every size, so that
#: the filtering does not bias the exponent.
SCALING_REPEATS = 2


def fit_exponent(n: np.ndarray, t: np.ndarray) -> tuple[float, float]:
    """Least-squares fit ``t = c n^k`` in log-log: returns (k, c)."""
    n, t = np.asarray(n, float), np.asarray(t, float)
    if n.size < 2 or np.any(n <= 0) or np.any(t <= 0):
        raise InputError(
            f"expected >= 2 positive sizes and times, found {n.tolist()}, {t.tolist()}",
            where="scaling",
        )
    k, logc = np.polyfit(np.log(n), np.log(t), 1)
    return float(k), float(math.exp(logc))


def run_scaling(quick: bool = False) -> dict:
    """Planner time (QP, default backend, suspended7) against the number of path samples."""
    robot = robots.load("suspended7")
    sizes = SCALING_SIZES_QUICK if quick else SCALING_SIZES
    plan(scaling_path(1), robot, PlanOptions(speed=0.2))  # warm-up: imports, pinocchio data
    points = []
    for n in sizes:
        copies = max(1, round(n / 1000))
        path = scaling_path(copies)
        best, rep, feasible = math.inf, None, False
        for _ in range(SCALING_REPEATS):  # the least disturbed run (other load on the machine)
            p = plan(path, robot, PlanOptions(speed=0.2))  # 0.2 m/s: cases.SPEED_S7
            if p.report["planning_time_s"] < best:
                best, rep, feasible = p.report["planning_time_s"], p.report, p.feasible
        points.append(
            {
                "target_samples": n,
                "copies": copies,
                "samples": rep["path_samples"],
                "planning_time_s": rep["planning_time_s"],
                "time_per_sample_ms": rep["time_per_sample_ms"],
                "feasible": feasible,
                "repeats": SCALING_REPEATS,
            }
        )
    k, c = fit_exponent([x["samples"] for x in points], [x["planning_time_s"] for x in points])
    return {
        "robot": "suspended7",
        "method": "qp",
        "solver": PlanOptions().redundancy.solver,
        "path": "copies of a 1000-sample circle in seed 000 Table 7's circle plane",
        "points": points,
        "exponent": k,
        "coefficient_s": c,
    }


__all__ = ["SCALING_REPEATS", "SCALING_SIZES", "SCALING_SIZES_QUICK", "fit_exponent", "run_scaling"]

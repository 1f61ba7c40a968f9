"""Planner time against the number of path samples, and the fitted power law; long strokes.

In: the sizes (copies of a 1000-sample circle or sharp-cornered square,
:func:`benchmarks.cases.scaling_path`) and the helix lengths (:func:`benchmarks.cases.helix_path`).
Out: the best planning time per size and shape, the exponent k of ``t = c n^k`` per shape, and
the time per sample of one long single stroke against a short one.
"""

from __future__ import annotations

import math

import numpy as np

import robots
from benchmarks.cases import SCALING_SHAPES, SPEED_S7, helix_path, scaling_path
from planner.path import SprayPath
from planner.pipeline import PlanOptions, plan
from robots.errors import InputError
from robots.model import Robot

#: Path samples of the scaling runs (copies of a 1000-sample stroke).
SCALING_SIZES = (1_000, 10_000, 100_000)
SCALING_SIZES_QUICK = (1_000, 10_000)
#: Runs per size; the fastest is kept.  assumption: 2 filters most of the load of a shared machine
#: (the quick suite's other worker runs beside these) and keeps the 1e5-sample run (~20 s each)
#: affordable.  The same count for every size, so that the filtering does not bias the exponent;
#: --quick too (one run measured 0.38-0.55 ms per sample on the square in two runs of one commit;
#: a second costs about 6 s of its minute).
SCALING_REPEATS = 2
SCALING_REPEATS_QUICK = 2
#: Helix lengths of the long-stroke runs (m): the issue's 10 m single stroke against a 1 m one.
LONG_STROKE_M = (1.0, 10.0)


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


def _best_plan(path: SprayPath, robot: Robot, repeats: int) -> dict:
    """The least disturbed of ``repeats`` plans of ``path`` (other load on the machine)."""
    best: dict | None = None
    for _ in range(repeats):
        p = plan(path, robot, PlanOptions(speed=SPEED_S7))
        if best is None or p.report["planning_time_s"] < best["planning_time_s"]:
            rep = p.report
            best = {
                "samples": rep["path_samples"],
                "planning_time_s": rep["planning_time_s"],
                "time_per_sample_ms": rep["time_per_sample_ms"],
                "feasible": p.feasible,
                "repeats": repeats,
            }
    assert best is not None
    return best


def _shape_scaling(robot: Robot, shape: str, sizes: tuple, repeats: int) -> dict:
    """Planning time per size for copies of one 1000-sample stroke, and the fitted exponent."""
    points = []
    for n in sizes:
        copies = max(1, round(n / 1000))
        best = _best_plan(scaling_path(copies, shape), robot, repeats)
        points.append({"target_samples": n, "copies": copies, **best})
    k, c = fit_exponent([x["samples"] for x in points], [x["planning_time_s"] for x in points])
    return {
        "shape": shape,
        "path": f"copies of a 1000-sample {shape} ({'sharp corners, ' if shape == 'square' else ''}"
        "seed 000 Table 7's plane)",
        "points": points,
        "exponent": k,
        "coefficient_s": c,
    }


def run_long_strokes(robot: Robot, repeats: int) -> dict:
    """Time per sample of single helical strokes of :data:`LONG_STROKE_M`; the longest over the
    shortest (1 when linear)."""
    points = [dict(length_m=L, **_best_plan(helix_path(L), robot, repeats)) for L in LONG_STROKE_M]
    return {
        "path": "one helical stroke, 80 mm radius, 5 mm rise per turn",
        "points": points,
        "ratio": points[-1]["time_per_sample_ms"] / points[0]["time_per_sample_ms"],
    }


def run_scaling(quick: bool = False) -> dict:
    """Planner time (default method and backend, suspended7) against the number of path samples.

    The top-level ``points``, ``exponent`` and ``coefficient_s`` are the circle's (as before);
    ``shapes`` holds every shape of :data:`SCALING_SHAPES`, ``long_strokes`` the helices.
    """
    robot = robots.load("suspended7")
    sizes = SCALING_SIZES_QUICK if quick else SCALING_SIZES
    repeats = SCALING_REPEATS_QUICK if quick else SCALING_REPEATS
    import numba  # noqa: F401  (the compiled kernels load with it, as in benchmarks.measure)

    # warm-up: imports, pinocchio data, the compiled kernels; the square also the corner sizing
    # and the speed stage's NLP (CasADi), so that no timed size pays a one-time load
    for shape in SCALING_SHAPES:
        plan(scaling_path(1, shape), robot, PlanOptions(speed=SPEED_S7))
    shapes = [_shape_scaling(robot, shape, sizes, repeats) for shape in SCALING_SHAPES]
    circle = shapes[0]
    return {
        "robot": "suspended7",
        "method": PlanOptions().redundancy.method,  # the default, as a user plans
        "solver": PlanOptions().redundancy.solver,
        "path": circle["path"],
        "points": circle["points"],
        "exponent": circle["exponent"],
        "coefficient_s": circle["coefficient_s"],
        "shapes": shapes,
        "long_strokes": run_long_strokes(robot, repeats),
    }


__all__ = [
    "LONG_STROKE_M",
    "SCALING_REPEATS",
    "SCALING_REPEATS_QUICK",
    "SCALING_SIZES",
    "SCALING_SIZES_QUICK",
    "fit_exponent",
    "run_long_strokes",
    "run_scaling",
]

"""Collision-query speed on the bundled shell example, along a planned trajectory.

Run from the repository root::

    python -m benchmarks.bench_collision [--quick] [-o DIR] [--commit HASH]

Scene: seed 000's suspended arm (``suspended7``: five capsules, the gun body among them), the
motorcycle-shell workpiece ``planner.patterns.shell_mesh()`` (15 360 triangles) and the booth
boxes of ``planner/examples/shell_scene.toml`` (ceiling plenum, back and side walls, floor,
conveyor; every size there is an assumption).  Trajectory: ``planner.pipeline.plan`` of
``shell_raster()`` at 200 mm/s with the ``qp`` redundancy, sampled at 250 Hz (seed 000 Table 7).

Measured on one core (best of ``REPEATS``):

1. ``Scene.distances`` over every output sample: samples/s and capsule-obstacle pair queries/s
   (each sample answers all 35 pairs: the exact minimum and its witness points);
2. ``Scene.pair_distances`` (every pair exact, even pairs 1.3 m apart; on a subset of samples):
   pair queries/s;
3. ``Scene.distance_rows`` at the path samples (influence 150 mm): rows and samples/s;
4. ``validate`` of the whole trajectory (samples, motion bound, interval halving, fcl check);
5. python-fcl on the same pairs, for comparison: ``fcl.collide`` (boolean) and ``fcl.distance``
   per pair (one Python call each), and fcl's largest distance error against the exact value;
6. the planner's time per path sample without collision checking, and the validation time per
   output sample (collision checking inside the QP is the lead's integration).

Writes ``benchmarks/results/collision-<YYYY-MM-DD>-<short commit>.json`` (or into ``-o DIR``) and
prints a table.  Timings are wall-clock and depend on the machine; nothing asserts on them.
"""

from __future__ import annotations

import os

# One core: BLAS / OpenMP pools are sized when numpy is first imported.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import datetime  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any

import numpy as np  # noqa: E402

import planner.collision as col  # noqa: E402
import robots  # noqa: E402
from benchmarks.bench_ik import _git_commit  # noqa: E402
from planner import EXAMPLES_DIR  # noqa: E402
from planner.collision.fcl_check import _frame_to_z  # noqa: E402
from planner.collision.mesh_tree import LEAF_SIZE  # noqa: E402
from planner.io.scene import scene_from_job  # noqa: E402
from planner.path.patterns import shell_mesh, shell_raster  # noqa: E402
from planner.pipeline import PlanOptions, plan  # noqa: E402
from planner.redundancy import RedundancyOptions  # noqa: E402

RESULTS_DIR = Path(__file__).resolve().parent / "results"
EXAMPLE = EXAMPLES_DIR / "shell_scene.toml"
#: Repetitions of each timed run; the best (least disturbed) one is reported.
REPEATS = 3
#: TCP speed of the planned trajectory, m/s (the example job's 200 mm/s; an assumption there).
SPEED = 0.2
#: Influence distance of the QP rows measured here, m. assumption: 150 mm.
INFLUENCE = 0.15
#: Samples used for the per-call fcl comparison (Python-call bound; a subset is enough).
FCL_SAMPLES = 400
#: Samples of the "every pair exact" run (far pairs are slow; a subset is enough).
EXACT_SAMPLES = 1500
#: ``--quick`` keeps every QUICK_STEP-th trajectory sample.
QUICK_STEP = 10


def _best(fn: Callable[[], Any], repeats: int = REPEATS) -> tuple[float, Any]:
    best, result = np.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - t0)
    return best, result


def build_scene(robot) -> col.Scene:
    """suspended7 + shell_mesh() + the example's booth boxes."""
    boxes = [o for o in scene_from_job(EXAMPLE, robot) if isinstance(o, col.BoxObstacle)]
    return col.Scene(robot, [col.mesh_obstacle(shell_mesh(), "shell")] + boxes)


def fcl_per_pair(scene: col.Scene, q: np.ndarray) -> dict[str, float]:
    """fcl.collide and fcl.distance per pair (one Python call each), and fcl's distance error."""
    import fcl

    caps, obs = scene.fcl_objects
    index = {o.name: i for i, o in enumerate(scene.obstacles)}
    pairs = [
        (scene.capsules.index(next(c for c in scene.capsules if c.name == a)), index[b])
        for a, b in scene.pair_names
    ]
    A, B, _ = scene.segments(q)
    creq = fcl.CollisionRequest(gjk_solver_type=1)
    dreq = fcl.DistanceRequest(enable_nearest_points=True, gjk_solver_type=1)

    def place(i: int) -> None:
        for ci, obj in enumerate(caps):
            a, b = A[i, ci], B[i, ci]
            obj.setTransform(fcl.Transform(_frame_to_z(b - a), 0.5 * (a + b)))

    t0 = time.perf_counter()
    for i in range(q.shape[0]):
        place(i)
        for ci, oi in pairs:
            fcl.collide(caps[ci], obs[oi], creq, fcl.CollisionResult())
    t_collide = time.perf_counter() - t0
    n_dist = max(1, q.shape[0] // 8)
    fd = np.empty((n_dist, len(pairs)))
    t0 = time.perf_counter()
    for i in range(n_dist):
        place(i)
        for p, (ci, oi) in enumerate(pairs):
            fd[i, p] = fcl.distance(caps[ci], obs[oi], dreq, fcl.DistanceResult())
    t_dist = time.perf_counter() - t0
    exact, _ = scene.pair_distances(q[:n_dist])
    sep = (fd > 0) & (exact > 0)
    return {
        "collide_pairs_per_s": q.shape[0] * len(pairs) / t_collide,
        "distance_pairs_per_s": n_dist * len(pairs) / t_dist,
        "distance_max_error_mm": float(np.max(np.abs(fd[sep] - exact[sep]))) * 1e3,
        "samples": int(q.shape[0]),
    }


def run(quick: bool = False) -> dict[str, Any]:
    robot = robots.load("suspended7")
    path = shell_raster()
    t0 = time.perf_counter()
    result = plan(path, robot, PlanOptions(speed=SPEED, redundancy=RedundancyOptions(method="qp")))
    plan_time = time.perf_counter() - t0
    if not result.feasible:
        raise SystemExit("the shell example did not plan; nothing to measure")
    t, q, qd, qdd = result.t, result.q, result.qd, result.qdd
    if quick:
        t, q, qd, qdd = t[::QUICK_STEP], q[::QUICK_STEP], qd[::QUICK_STEP], qdd[::QUICK_STEP]
    t_build, scene = _best(lambda: build_scene(robot), 1)
    n, n_pairs = q.shape[0], len(scene.pair_names)
    t_min, (d, pair, _) = _best(lambda: scene.distances(q))
    every = q[np.linspace(0, n - 1, min(n, EXACT_SAMPLES)).astype(int)]
    t_all, _ = _best(lambda: scene.pair_distances(every), 1)
    q_path = np.concatenate([sp.redundancy.q for sp in result.strokes])
    if quick:
        q_path = q_path[::QUICK_STEP]
    t_rows, rows = _best(lambda: scene.distance_rows(q_path, INFLUENCE, 0.03))
    t_val, val = _best(lambda: col.validate(robot, t, q, scene, qd=qd, qdd=qdd), 1)
    sub = np.linspace(0, n - 1, min(n, FCL_SAMPLES // (QUICK_STEP if quick else 1))).astype(int)
    fcl_res = fcl_per_pair(scene, q[sub])
    path_samples = int(result.report["path_samples"])
    return {
        "benchmark": "collision",
        "date": datetime.date.today().isoformat(),
        "machine": {
            "platform": platform.platform(),
            "python": platform.python_version(),
            "numpy": np.__version__,
            "cpu_count": os.cpu_count(),
        },
        "settings": {
            "quick": quick,
            "speed_m_s": SPEED,
            "influence_m": INFLUENCE,
            "repeats": REPEATS,
            "leaf_size": LEAF_SIZE,
        },
        "scene": {
            "capsules": [c.name for c in scene.capsules],
            "obstacles": [o.name for o in scene.obstacles],
            "pairs": n_pairs,
            "mesh_triangles": int(len(shell_mesh().faces)),
            "build_s": t_build,
        },
        "trajectory": {
            "samples": n,
            "duration_s": float(t[-1] - t[0]),
            "path_samples": path_samples,
        },
        "distances": {
            "time_s": t_min,
            "samples_per_s": n / t_min,
            "pair_queries_per_s": n * n_pairs / t_min,
            "us_per_sample": t_min / n * 1e6,
        },
        "pair_distances_all_exact": {
            "time_s": t_all,
            "samples": int(every.shape[0]),
            "pair_queries_per_s": every.shape[0] * n_pairs / t_all,
        },
        "distance_rows": {
            "time_s": t_rows,
            "samples": int(q_path.shape[0]),
            "rows": int(rows.d.size),
            "samples_per_s": q_path.shape[0] / t_rows,
        },
        "validate": {
            "time_s": t_val,
            "us_per_sample": t_val / n * 1e6,
            "queries": val.queries,
            "min_clearance_mm": val.min_clearance_mm,
            "lower_bound_mm": val.lower_bound * 1e3,
            "closest_pair": list(val.closest_pair) if val.closest_pair else None,
            "collision": None if val.collision is None else val.collision.as_dict(),
        },
        "fcl_per_call": fcl_res,
        "planner": {
            "plan_time_s": plan_time,
            "ms_per_path_sample_collisions_off": plan_time / path_samples * 1e3,
            "validation_ms_per_output_sample": t_val / n * 1e3,
        },
    }


def write(result: dict[str, Any], out_dir: Path | None, commit: str | None) -> Path:
    out_dir = Path(out_dir) if out_dir else RESULTS_DIR
    out_dir.mkdir(parents=True, exist_ok=True)
    result["commit"] = commit or _git_commit()
    path = out_dir / f"collision-{result['date']}-{result['commit']}.json"
    path.write_text(json.dumps(result, indent=2) + "\n")
    return path


def table(r: dict[str, Any]) -> str:
    f = r["fcl_per_call"]
    rows = [
        (
            "scene",
            f"{r['scene']['pairs']} pairs, {r['scene']['mesh_triangles']} triangles, "
            f"built in {r['scene']['build_s']:.2f} s",
        ),
        (
            "trajectory",
            f"{r['trajectory']['samples']} samples, {r['trajectory']['duration_s']:.1f} s",
        ),
        (
            "distances (min per sample)",
            f"{r['distances']['pair_queries_per_s']:,.0f} pair queries/s "
            f"({r['distances']['us_per_sample']:.0f} us/sample)",
        ),
        (
            "every pair exact",
            f"{r['pair_distances_all_exact']['pair_queries_per_s']:,.0f} pair queries/s",
        ),
        (
            "QP rows (150 mm)",
            f"{r['distance_rows']['rows']} rows, "
            f"{r['distance_rows']['samples_per_s']:,.0f} samples/s",
        ),
        (
            "validate",
            f"{r['validate']['time_s']:.2f} s ({r['validate']['us_per_sample']:.0f} us/sample), "
            f"min clearance {r['validate']['min_clearance_mm']:.1f} mm",
        ),
        ("fcl.collide per call", f"{f['collide_pairs_per_s']:,.0f} pairs/s"),
        (
            "fcl.distance per call",
            f"{f['distance_pairs_per_s']:,.0f} pairs/s, "
            f"max error {f['distance_max_error_mm']:.3f} mm",
        ),
        (
            "planner, collisions off",
            f"{r['planner']['ms_per_path_sample_collisions_off']:.3f} ms/path sample",
        ),
    ]
    w = max(len(a) for a, _ in rows)
    return "\n".join(f"| {a:<{w}} | {b} |" for a, b in rows)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help=f"every {QUICK_STEP}th sample only")
    ap.add_argument(
        "-o",
        "--out",
        type=Path,
        default=None,
        help="directory of the JSON result (default benchmarks/results)",
    )
    ap.add_argument(
        "--commit",
        default=None,
        help="commit label of the result file (default: git rev-parse --short HEAD)",
    )
    args = ap.parse_args(argv)
    result = run(args.quick)
    path = write(result, args.out, args.commit)
    print(table(result))
    print(f"written {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

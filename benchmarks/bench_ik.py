"""IK speed benchmark of every bundled robot: closed form (batched, single call) vs numerical DLS.

Run from the repository root::

    python -m benchmarks.bench_ik [--poses N] [--quick] [-o DIR]

For each robot of :func:`robots.bundled_names` it draws N joint vectors uniformly within the joint
limits (``numpy.random.default_rng`` with a fixed seed per robot), takes their poses
``T = robot.fk(q)`` and redundancy values ``r = robot.redundancy_of(q)``, and measures on one core:

1. batched ``robot.ik_all(T, r)`` (all branches, limits applied), poses/s, best of 3;
2. batched family-level IK (``robots.srs.ik`` / ``puma.ik`` / ``ur.ik`` / ``opw.ik``) on the
   base <- flange targets (no limits, mount, rail or tool handling), poses/s, best of 3;
3. single-call latency of ``robot.ik(T[i], r[i])`` and of the family call, median and 95th
   percentile (us); ``Robot.ik`` runs the compiled kernels of :mod:`robots.ik_compiled` for the
   SRS, UR and OPW arms (the family functions stay numpy), and the first IK call of the process
   (numba's import and cache load, or compilation) is timed apart;
4. numerical IK ``robots.numik.ik_from(robot, T[i], q0)`` from ``q0 = q[i] + N(0, 0.1 rad)``
   (clipped to the limits; the rail held at its true value), poses/s and success rate;
5. the targets: closed-form / numerical speed-up >= 50 for every robot and, for suspended7, the
   issue's batched SRS IK >= 200,000 poses/s on one core and a single call <= 100 us; for the
   OPW arms, batched IK within 2x of suspended7's (:func:`opw_vs_srs_targets`).
6. with EAIK installed (the ``bench`` extra), the SRS (KUKA R800, q3 fixed on EAIK's side) and UR5
   closed forms against EAIK, single and batched, with the ratios and issue 17's targets
   (:mod:`benchmarks.ik_peers`); without it that part is skipped with a note.

It also records the round-trip error of the batched ``ik_all`` run (largest TCP position and
rotation error of every returned solution against its target) and how often the original ``q`` is
among the solutions (its ``robot.branch_of`` row, angles compared modulo 2 pi).

The result is written as JSON to ``benchmarks/results/ik-<YYYY-MM-DD>-<short commit>.json`` (or
into ``-o DIR``) and a Markdown table is printed.  Timings are wall-clock and depend on the machine
and its load; nothing here asserts on them.
"""

from __future__ import annotations

import os

# One core: BLAS / OpenMP pools are sized when numpy is first imported, so this must come before
# the numpy import.  Forced (not setdefault): a multi-threaded run would not measure what the
# targets are stated for.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import sys  # noqa: E402

# If numpy was imported before this module (e.g. by a test runner), the variables above came too
# late; the JSON says so.
_NUMPY_PREIMPORTED = "numpy" in sys.modules

import argparse  # noqa: E402
import datetime  # noqa: E402
import importlib  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import subprocess  # noqa: E402
import time  # noqa: E402
import zlib  # noqa: E402
from collections.abc import Callable  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any

import numpy as np  # noqa: E402

import robots  # noqa: E402
from robots import numik, opw, puma, srs, ur  # noqa: E402
from robots.errors import InputError  # noqa: E402
from robots.model import Robot  # noqa: E402
from robots.transforms import inverse, rotation_angle_between  # noqa: E402

#: Default number of poses of the batched runs (the brief of the benchmark issue).
DEFAULT_POSES = 100_000
#: Single-call and numerical-IK pose counts at the default batch size; they scale with ``poses``.
#: assumption: 2000 / 300 give stable medians and percentiles in a few seconds per robot.
SINGLE_AT_DEFAULT = 2_000
NUMERICAL_AT_DEFAULT = 300
#: ``--quick`` divides every count by this.
QUICK_DIVISOR = 10
#: Repetitions of the batched runs; the best (least disturbed) one is reported.
BATCH_REPEATS = 3
#: Base seed of the pose samples; the robot name is mixed in so each robot has its own stream.
#: assumption: any fixed value; fixed so runs on different days compare the same poses.
SEED = 20_250_601
#: Standard deviation of the numerical-IK start perturbation (rad; the rail is not perturbed).
START_NOISE = 0.1
#: Joint tolerance for "the original q is among the solutions" (rad; m for the rail).
#: assumption: 1e-6 rad is far above the closed forms' rounding (~1e-12) yet far below any
#: distinct branch; near q4 = 0 or sin q2 = 0 the SRS recovery is less accurate (see robots.srs),
#: which is what the found fraction shows.
ORIGINAL_TOL = 1e-6
#: Chunk size (poses) of the round-trip FK check, to bound memory (8 branches per pose).
#: assumption: 20,000 poses x 8 branches keeps the FK temporaries near 100 MB.
CHECK_CHUNK = 20_000

#: Targets of the issue (no seed gives them).
SPEEDUP_TARGET = 50.0
SRS_BATCH_TARGET = 200_000.0  # poses/s on one core
SRS_SINGLE_TARGET = 100.0  # us per call

RESULTS_DIR = Path(__file__).resolve().parent / "results"


# ---------------------------------------------------------------------------- helpers
def _git_commit() -> str:
    """Short commit of the checkout, ``"nogit"`` when git or the repository is unavailable."""
    try:
        out = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            timeout=10,
            cwd=Path(__file__).resolve().parent,
        )
    except (OSError, subprocess.SubprocessError):
        return "nogit"
    commit = out.stdout.strip()
    return commit if out.returncode == 0 and commit else "nogit"


def _machine_info() -> dict[str, Any]:
    try:
        affinity = sorted(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        affinity = None
    try:
        import pinocchio

        pin_version = pinocchio.__version__
    except ImportError:
        pin_version = None
    return {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "processor": platform.processor(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "pinocchio": pin_version,
        "cpu_count": os.cpu_count(),
        "cpu_affinity": affinity,
        "threads_env": {
            v: os.environ.get(v)
            for v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
        },
        "threads_env_effective": not _NUMPY_PREIMPORTED,
    }


def _best_rate(fn: Callable[[], Any], n: int, repeats: int = BATCH_REPEATS) -> tuple[float, Any]:
    """Best poses/s of ``repeats`` calls of ``fn`` on ``n`` poses, and the last result."""
    best = np.inf
    out = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return n / best, out


def _latency_us(call: Callable[[int], Any], n: int) -> dict[str, float]:
    """Median and 95th percentile (us) of ``call(i)`` for i < n, after a short warm-up."""
    for i in range(min(n, 20)):  # warm-up: caches, lazy imports, cached properties
        call(i)
    dt = np.empty(n)
    clock = time.perf_counter_ns
    for i in range(n):
        t0 = clock()
        call(i)
        dt[i] = clock() - t0
    dt *= 1e-3
    return {
        "median_us": float(np.median(dt)),
        "p95_us": float(np.percentile(dt, 95)),
        "mean_us": float(dt.mean()),
        "calls": n,
    }


def _family_call(robot: Robot) -> tuple[str, Callable[[np.ndarray, Any], np.ndarray]]:
    """Name and ``f(Tb, psi)`` of the robot's closed-form family function (base <- flange)."""
    geom = robot.arm.geom
    if robot.kind == "srs":
        return "robots.srs.ik", lambda Tb, psi: srs.ik(geom, Tb, psi)
    if robot.kind == "puma":
        return "robots.puma.ik", lambda Tb, psi: puma.ik(geom, Tb)
    if robot.kind == "ur":
        return "robots.ur.ik", lambda Tb, psi: ur.ik(geom, Tb)
    if robot.kind == "opw":
        return "robots.opw.ik", lambda Tb, psi: opw.ik(geom, Tb)
    raise InputError(
        f"expected a closed-form robot (srs, puma, ur), found kind {robot.kind!r}", where="robot"
    )


def _family_targets(robot: Robot, q: np.ndarray, T: np.ndarray) -> np.ndarray:
    """Base <- flange targets (..., 4, 4) of world <- TCP poses ``T`` at configurations ``q``."""
    base = robot.base_pose(q[..., -1]) if robot.rail is not None else robot.mount
    return inverse(base) @ T @ inverse(robot.tool)


def _round_trip(robot: Robot, q: np.ndarray, T: np.ndarray, sols: np.ndarray) -> dict[str, Any]:
    """Pose error of every returned solution and whether the original ``q`` is among them."""
    n = q.shape[0]
    pos_max = 0.0
    rot_max = 0.0
    n_solutions = 0
    for start in range(0, n, CHECK_CHUNK):
        s = sols[start : start + CHECK_CHUNK]
        valid = ~np.isnan(s).any(axis=-1)  # (chunk, n_branches)
        if not valid.any():
            continue
        pose_idx = np.nonzero(valid)[0] + start
        Ts = robot.fk(s[valid])
        Tt = T[pose_idx]
        pos = np.linalg.norm(Ts[:, :3, 3] - Tt[:, :3, 3], axis=-1)
        rot = rotation_angle_between(Ts[:, :3, :3], Tt[:, :3, :3])
        pos_max = max(pos_max, float(pos.max()))
        rot_max = max(rot_max, float(rot.max()))
        n_solutions += int(valid.sum())

    branch = robot.branch_of(q)
    row = sols[np.arange(n), branch]  # (n, dof)
    diff = row - q
    rev = robot.revolute
    diff[:, rev] = np.mod(diff[:, rev] + np.pi, 2.0 * np.pi) - np.pi  # compare modulo 2 pi
    dev = np.abs(diff).max(axis=-1)  # NaN where the branch is missing
    found = np.nan_to_num(dev, nan=np.inf) <= ORIGINAL_TOL
    present = ~np.isnan(dev)
    return {
        "solutions_checked": n_solutions,
        "solutions_per_pose_mean": n_solutions / n,
        "max_position_error_m": pos_max,
        "max_rotation_error_rad": rot_max,
        "original_tolerance": ORIGINAL_TOL,
        "original_found": int(found.sum()),
        "original_found_fraction": float(found.mean()),
        "original_branch_missing": int((~present).sum()),
        "original_max_joint_deviation": float(dev[present].max()) if present.any() else None,
        "original_median_joint_deviation": (
            float(np.median(dev[present])) if present.any() else None
        ),
    }


def _counts(poses: int, quick: bool) -> tuple[int, int, int]:
    """Batched, single-call and numerical pose counts."""
    if isinstance(poses, bool) or not isinstance(poses, (int, np.integer)) or poses < 1:
        raise InputError(f"expected a positive integer, found {poses!r}", where="poses")
    div = QUICK_DIVISOR if quick else 1
    n_batch = max(1, int(poses) // div)
    scale = n_batch / DEFAULT_POSES
    n_single = max(1, min(n_batch, round(SINGLE_AT_DEFAULT * scale)))
    n_num = max(1, min(n_batch, round(NUMERICAL_AT_DEFAULT * scale)))
    return n_batch, n_single, n_num


# ---------------------------------------------------------------------------- one robot
def _samples(robot: Robot, n_batch: int) -> tuple[int, np.ndarray, np.ndarray, np.ndarray | None]:
    """The robot's seeded stream, ``n_batch`` joint vectors within limits, their poses and r."""
    stream = zlib.crc32(robot.name.encode())  # stable per robot, independent of list order
    rng = np.random.default_rng([SEED, stream])
    q = rng.uniform(robot.lower, robot.upper, size=(n_batch, robot.dof))
    T = robot.fk(q)
    r = robot.redundancy_of(q)
    return stream, q, T, r


def _single_latencies(
    robot: Robot,
    family: Callable[[np.ndarray, Any], np.ndarray],
    T: np.ndarray,
    r: np.ndarray | None,
    Tb: np.ndarray,
    psi: np.ndarray | None,
    n_single: int,
) -> tuple[dict[str, float], dict[str, float]]:
    """Step 3: single-call latency of ``Robot.ik`` and of the family function (us)."""
    if r is None:
        robot_single = _latency_us(lambda i: robot.ik(T[i], None), n_single)
    else:
        robot_single = _latency_us(lambda i: robot.ik(T[i], r[i]), n_single)
    if psi is None:
        family_single = _latency_us(lambda i: family(Tb[i], None), n_single)
    else:
        family_single = _latency_us(lambda i: family(Tb[i], psi[i]), n_single)
    return robot_single, family_single


def _numerical(
    robot: Robot, q: np.ndarray, T: np.ndarray, stream: int, n_num: int
) -> tuple[np.ndarray, float, float, float | None]:
    """Step 4: numerical IK from a perturbed start (the rail is locked by ik_from at q0[-1]).

    Returns
    -------
    ok, num_time, num_rate, num_pos
        Converged flags, total seconds, poses/s and the largest TCP position error (m) of the
        converged solutions (None if none converged).
    """
    noise_rng = np.random.default_rng([SEED, stream, 1])
    q0 = q[:n_num] + noise_rng.normal(0.0, START_NOISE, size=(n_num, robot.dof))
    q0 = np.clip(q0, robot.lower, robot.upper)
    if robot.rail is not None:
        q0[:, -1] = q[:n_num, -1]
    numik_fn = numik.ik_from
    numik_fn(robot, T[0], q0[0])  # warm-up: builds the pinocchio model and data
    q_num = np.empty_like(q0)
    ok = np.zeros(n_num, dtype=bool)
    t0 = time.perf_counter()
    for i in range(n_num):
        q_num[i], ok[i] = numik_fn(robot, T[i], q0[i])
    num_time = time.perf_counter() - t0
    num_rate = n_num / num_time
    T_num = robot.fk(q_num[ok]) if ok.any() else np.empty((0, 4, 4))
    num_pos = (
        float(np.linalg.norm(T_num[:, :3, 3] - T[:n_num][ok][:, :3, 3], axis=-1).max())
        if ok.any()
        else None
    )
    return ok, num_time, num_rate, num_pos


def _robot_targets(
    robot: Robot,
    speedup: float,
    robot_rate: float,
    family_rate: float,
    robot_single: dict[str, float],
    family_single: dict[str, float],
) -> list[dict[str, Any]]:
    """Step 5: the speed-up target, and for suspended7 the SRS batch and single-call targets."""
    targets = [
        {
            "name": "speedup closed-form batched (Robot.ik_all) / numerical",
            "target": SPEEDUP_TARGET,
            "measured": speedup,
            "unit": "ratio",
            "met": bool(speedup >= SPEEDUP_TARGET),
        }
    ]
    if robot.name == "suspended7":
        targets += [
            {
                "name": "batched SRS IK (robots.srs.ik), one core",
                "target": SRS_BATCH_TARGET,
                "measured": family_rate,
                "unit": "poses/s",
                "met": bool(family_rate >= SRS_BATCH_TARGET),
            },
            {
                "name": "batched SRS IK through Robot.ik_all, one core",
                "target": SRS_BATCH_TARGET,
                "measured": robot_rate,
                "unit": "poses/s",
                "met": bool(robot_rate >= SRS_BATCH_TARGET),
            },
            {
                "name": "single SRS IK call (robots.srs.ik), median",
                "target": SRS_SINGLE_TARGET,
                "measured": family_single["median_us"],
                "unit": "us",
                "met": bool(family_single["median_us"] <= SRS_SINGLE_TARGET),
            },
            {
                "name": "single SRS IK call through Robot.ik, median",
                "target": SRS_SINGLE_TARGET,
                "measured": robot_single["median_us"],
                "unit": "us",
                "met": bool(robot_single["median_us"] <= SRS_SINGLE_TARGET),
            },
        ]
    return targets


def bench_robot(robot: Robot, n_batch: int, n_single: int, n_num: int) -> dict[str, Any]:
    """Every measurement of one closed-form robot (see the module docstring).

    Parameters
    ----------
    robot : Robot
        A robot of kind ``srs``, ``puma`` or ``ur``.
    n_batch, n_single, n_num : int
        Poses of the batched runs, of the single-call runs (the first ones of the batch) and of
        the numerical-IK run.

    Returns
    -------
    dict
        JSON-ready measurements; rates in poses/s, latencies in us, errors in m and rad.
    """
    stream, q, T, r = _samples(robot, n_batch)
    Tb = _family_targets(robot, q, T)
    psi = r if robot.kind == "srs" else None
    family_name, family = _family_call(robot)

    # 1-2: batched
    robot_rate, sols = _best_rate(lambda: robot.ik_all(T, r), n_batch)
    family_rate, fam_sols = _best_rate(lambda: family(Tb, psi), n_batch)
    fam_valid = ~np.isnan(fam_sols).any(axis=-1)

    # 3: single calls
    robot_single, family_single = _single_latencies(robot, family, T, r, Tb, psi, n_single)

    # 4: numerical IK from a perturbed start
    ok, num_time, num_rate, num_pos = _numerical(robot, q, T, stream, n_num)

    # 5: speed-up of the closed form (full Robot path) over DLS
    speedup = robot_rate / num_rate
    targets = _robot_targets(robot, speedup, robot_rate, family_rate, robot_single, family_single)

    return {
        "robot": robot.name,
        "kind": robot.kind,
        "dof": robot.dof,
        "n_branches": robot.n_branches,
        "redundancy": robot.redundancy,
        "ik_path": "compiled (numba)" if robot._compiled is not None else "numpy",
        "seed": [SEED, stream],
        "poses": {"batched": n_batch, "single": n_single, "numerical": n_num},
        "batched": {
            "robot_ik_all_poses_per_s": robot_rate,
            "family_function": family_name,
            "family_poses_per_s": family_rate,
            "repeats": BATCH_REPEATS,
            "robot_solutions_per_pose_mean": float((~np.isnan(sols).any(-1)).sum() / n_batch),
            "family_solutions_per_pose_mean": float(fam_valid.sum() / n_batch),
        },
        "single": {"robot_ik": robot_single, "family": family_single},
        "numerical": {
            "function": "robots.numik.ik_from",
            "start_noise_rad": START_NOISE,
            "poses_per_s": num_rate,
            "total_s": num_time,
            "success_rate": float(ok.mean()),
            "median_iterations": None,  # ik_from returns (q, success) only
            "max_position_error_m_of_successes": num_pos,
        },
        "round_trip": _round_trip(robot, q, T, sols),
        "targets": targets,
    }


# ---------------------------------------------------------------------------- all robots
def _first_ik_call() -> dict[str, Any]:
    """Time of this process's first IK call: numba's import and the compiled kernels' cache load
    (or their compilation, when the cache is empty or stale: ``robots.ik_cache``)."""
    already = "numba" in sys.modules
    robot = robots.load("spray6")
    T = robot.fk(np.zeros(robot.dof))
    t0, c0 = time.perf_counter(), time.process_time()
    # Loading robots.ik_compiled imports numba, so every robot runs the compiled kernels from
    # the first call on (a library process switches once the numpy path has done about as much
    # work as loading costs: robots.model.COMPILE_AFTER_S).
    importlib.import_module("robots.ik_compiled")
    robot.ik(T)
    robot.ik_all(T[None])
    return {
        "wall_s": time.perf_counter() - t0,
        "cpu_s": time.process_time() - c0,
        "numba_imported_before": already,
        "compiled": robot._compiled is not None,
    }


def run(poses: int = DEFAULT_POSES, quick: bool = False) -> dict[str, Any]:
    """Benchmark every bundled robot.

    Parameters
    ----------
    poses : int
        Poses of the batched runs (the single-call and numerical counts scale with it: 2000 and
        300 at the default 100,000).
    quick : bool
        Divide every count by 10.

    Returns
    -------
    dict
        ``{"benchmark", "date", "commit", "machine", "settings", "robots": [...], "targets"}``,
        JSON-ready; see :func:`bench_robot` for one robot's entry.
    """
    n_batch, n_single, n_num = _counts(poses, quick)
    first_call = _first_ik_call()
    results = []
    for name in robots.bundled_names():
        results.append(bench_robot(robots.load(name), n_batch, n_single, n_num))
    targets = [dict(t, robot=res["robot"]) for res in results for t in res["targets"]]
    targets += opw_vs_srs_targets(results)
    from benchmarks.ik_peers import peer_targets, run_peers  # EAIK, when installed

    peers = run_peers(n_batch, n_single, (_best_rate, _latency_us))
    targets += peer_targets(peers)
    return {
        "benchmark": "ik",
        "date": datetime.date.today().isoformat(),
        "commit": _git_commit(),
        "machine": _machine_info(),
        "settings": {
            "poses": int(poses),
            "quick": bool(quick),
            "batched": n_batch,
            "single": n_single,
            "numerical": n_num,
            "repeats": BATCH_REPEATS,
            "seed": SEED,
            "start_noise_rad": START_NOISE,
        },
        "first_ik_call": first_call,
        "robots": results,
        "eaik": peers,
        "targets": targets,
        "all_targets_met": all(t["met"] for t in targets),
    }


#: Issue 16: batched OPW IK within 2x of the SRS family's poses/s on the same machine (>= 50 %).
OPW_VS_SRS_TARGET = 50.0


def opw_vs_srs_targets(results: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Each OPW robot's batched IK rate as a fraction of suspended7's (SRS), for the family
    function and for ``Robot.ik_all``, in per cent (issue 16: within 2x, i.e. >= 50 %)."""
    by_name = {res["robot"]: res["batched"] for res in results}
    srs_rates = by_name.get("suspended7")
    if srs_rates is None:
        return []
    out = []
    for res in results:
        if res["kind"] != "opw":
            continue
        for key, what in (("family_poses_per_s", "family"), ("robot_ik_all_poses_per_s", "Robot")):
            ratio = 100.0 * res["batched"][key] / srs_rates[key]
            out.append(
                {
                    "name": f"batched OPW IK / SRS IK ({what}: {res['batched'][key]:,.0f} vs "
                    f"{srs_rates[key]:,.0f} poses/s)",
                    "target": OPW_VS_SRS_TARGET,
                    "measured": ratio,
                    "unit": "%",
                    "met": bool(ratio >= OPW_VS_SRS_TARGET),
                    "robot": res["robot"],
                }
            )
    return out


def markdown(result: dict[str, Any]) -> str:
    """Markdown tables (per robot, then targets) of a :func:`run` result."""
    lines = [
        f"IK benchmark {result['date']} commit {result['commit']}, "
        f"{result['settings']['batched']} batched / {result['settings']['single']} single / "
        f"{result['settings']['numerical']} numerical poses, one core",
        "",
        "| robot | Robot.ik_all [poses/s] | family [poses/s] | Robot.ik median / p95 [us] "
        "| family single median / p95 [us] | numerical [poses/s] | num. success "
        "| speed-up | max pos err [m] | max rot err [rad] | original q found |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for res in result["robots"]:
        b, s, n, rt = res["batched"], res["single"], res["numerical"], res["round_trip"]
        speed = res["targets"][0]["measured"]
        lines.append(
            f"| {res['robot']} | {b['robot_ik_all_poses_per_s']:,.0f} "
            f"| {b['family_poses_per_s']:,.0f} "
            f"| {s['robot_ik']['median_us']:.1f} / {s['robot_ik']['p95_us']:.1f} "
            f"| {s['family']['median_us']:.1f} / {s['family']['p95_us']:.1f} "
            f"| {n['poses_per_s']:,.0f} | {100 * n['success_rate']:.1f} % "
            f"| {speed:,.0f} | {rt['max_position_error_m']:.2e} "
            f"| {rt['max_rotation_error_rad']:.2e} "
            f"| {100 * rt['original_found_fraction']:.2f} % |"
        )
    fc = result.get("first_ik_call")
    if fc:
        lines += [
            "",
            f"First IK call of the process (numba import, kernel cache load or compile): "
            f"{fc['wall_s']:.2f} s wall, {fc['cpu_s']:.2f} s CPU; compiled kernels: "
            + ", ".join(r["robot"] for r in result["robots"] if r["ik_path"] != "numpy"),
        ]
    from benchmarks.ik_peers import peer_markdown

    lines += peer_markdown(result.get("eaik"))
    lines += ["", "| robot | target | required | measured | met |", "|---|---|---:|---:|---|"]
    for t in result["targets"]:
        op = t.get("op", "<=" if t["unit"] == "us" else ">=")
        lines.append(
            f"| {t['robot']} | {t['name']} | {op} {t['target']:,.0f} {t['unit']} "
            f"| {t['measured']:,.1f} | {'yes' if t['met'] else 'NO'} |"
        )
    return "\n".join(lines)


def write(result: dict[str, Any], out_dir: Path | None = None) -> Path:
    """Write ``ik-<date>-<commit>.json`` into ``out_dir`` (default ``benchmarks/results``)."""
    out_dir = RESULTS_DIR if out_dir is None else Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f"ik-{result['date']}-{result['commit']}.json"
    path.write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    return path


def _pin_one_core() -> None:
    """Restrict this process to one CPU of its current set (Linux), so timings use one core."""
    try:
        cpus = sorted(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {cpus[-1]})
    except (AttributeError, OSError, IndexError):
        pass  # not available on this platform: the thread variables still apply


def main(argv: list[str] | None = None) -> int:
    """CLI entry point; returns the exit code (0 even when a target is missed: it is a report)."""
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.bench_ik",
        description="IK speed of every bundled robot, one core.",
    )
    parser.add_argument(
        "--poses",
        type=int,
        default=DEFAULT_POSES,
        help=f"poses of the batched runs (default {DEFAULT_POSES})",
    )
    parser.add_argument(
        "--quick", action="store_true", help=f"divide every pose count by {QUICK_DIVISOR}"
    )
    parser.add_argument(
        "-o",
        "--output",
        type=Path,
        default=None,
        metavar="DIR",
        help="directory of the JSON result (default benchmarks/results)",
    )
    args = parser.parse_args(argv)
    if args.poses < 1:
        parser.error(f"--poses: expected a positive integer, found {args.poses}")
    _pin_one_core()
    result = run(args.poses, args.quick)
    path = write(result, args.output)
    print(markdown(result))
    print(f"\nwritten: {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

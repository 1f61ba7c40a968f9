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
over strokes.  Metrics per case and method (rows of the JSON, see :func:`aggregate`):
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
"""

from __future__ import annotations

import datetime
import json
import math
import os
import platform
import sys
import time
import warnings
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

import numpy as np

import robots
from benchmarks.cases import SEED, Case, build_case, case_names, scaling_path
from planner.io.trajio import atomic_write, atomic_write_text, jsonable
from planner.path.waypoints import SprayPath
from planner.pipeline import (
    PlanOptions,
    StrokePlan,
    _time_and_join,
    build_report,
    plan,
    unique_samples,
)
from planner.redundancy import JUMP_MIN, JUMP_RATE, RedundancyOptions, RedundancyResult
from robots import numik
from robots.errors import InputError, SprayplanError
from robots.indicators import indicators
from robots.model import Robot
from solvers.qp import available_backends

RESULTS_DIR = Path(__file__).resolve().parent / "results"

#: Special task names accepted by ``--cases`` besides the case names.
EXTRA_TASKS = ("scaling", "controllers")
#: Path samples of the scaling runs (copies of a 1000-sample stroke).
SCALING_SIZES = (1_000, 10_000, 100_000)
SCALING_SIZES_QUICK = (1_000, 10_000)
#: Runs per size; the fastest is kept.  assumption: 2 filters most of the load of a shared machine
#: and keeps the 1e5-sample run (~20 s each) affordable.  The same count for every size, so that
#: the filtering does not bias the exponent.
SCALING_REPEATS = 2
#: Iterations of the numerical IK per sample when following the path.  assumption: a sample 1 mm
#: from the previous solution converges in 2-5 iterations; 50 bounds the time spent on samples
#: that cannot be reached (the default 200 would make out-of-reach tails dominate the timing).
NUMIK_MAX_ITER = 50
#: Repeats of the batched closed-form timing; the best is kept (least disturbed by other load).
#: A call on one stroke takes well under a millisecond, so 20 repeats cost little and keep a cold
#: first call or a timer tick from deciding the figure.
CF_REPEATS = 20

#: Issue targets (no seed gives them).
TARGET_IK_RATIO = 50.0
TARGET_MS_PER_SAMPLE = 0.5
TARGET_EXPONENT = (0.9, 1.1)

#: Seed numbers of the controller comparison.
SEED000_TABLE8 = {  # seed 000 Table 8: simulated max error per axis, mm
    "s000-rectangle": {"x": 0.10, "y": 0.20, "z": 0.09},
    "s000-circle": {"x": 0.20, "y": 0.20, "z": 0.20},
}
SEED001_TABLES = {  # seed 001 Tables 6 and 8 (hardware): (max, mean TCP error mm, mean speed error mm/s)
    ("line", "pid"): (30.516, 15.696, 0.027),
    ("line", "dff"): (9.448, 5.896, 0.003),
    ("circle", "pid"): (157.675, 33.442, 0.012),
    ("circle", "dff"): (9.625, 2.677, 0.001),
}
SOURCE_OURS = "ours (simulation)"

#: Required keys of every row (the schema the tests check).
ROW_KEYS = (
    "case",
    "robot",
    "method",
    "completion",
    "max_indicator",
    "max_tcp_deviation_mm",
    "time_per_sample_ms",
)


# ----------------------------------------------------------------------------- small helpers
def methods() -> list[str]:
    """Method names of the suite: fixed, relay, one ``qp-<backend>`` per installed backend, numik."""
    return ["fixed", "relay"] + [f"qp-{b}" for b in available_backends()] + ["numik"]


def _redundancy_options(method: str) -> RedundancyOptions:
    if method.startswith("qp-"):
        return RedundancyOptions(method="qp", solver=method[3:])
    return RedundancyOptions(method=method)


def _path_arrays(q: Any, s: Any, dof: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """q (N, dof) and s (N,) as float arrays, or InputError naming the argument."""
    q = np.asarray(q, dtype=float)
    s = np.asarray(s, dtype=float)
    if q.ndim != 2 or (dof is not None and q.shape[1] != dof):
        raise InputError(f"expected shape (N, {dof or 'dof'}), found {q.shape}", where="q")
    if s.shape != (q.shape[0],):
        raise InputError(f"expected shape ({q.shape[0]},), found {s.shape}", where="s")
    if not np.all(np.isfinite(s)) or np.any(np.diff(s) < 0):
        raise InputError("expected finite, non-decreasing arc lengths (m)", where="s")
    return q, s


def count_jumps(q: np.ndarray, s: np.ndarray) -> int:
    """Jumps between consecutive rows of q (N, dof) on arc length s (N,), m.

    A jump is the planner's rule (:data:`planner.redundancy.JUMP_RATE`, ``JUMP_MIN``): a joint
    moving more than JUMP_MIN and faster than JUMP_RATE per metre of path.  Pairs with a NaN row
    are skipped.
    """
    q, s = _path_arrays(q, s)
    if q.shape[0] < 2:
        return 0
    dq = np.abs(np.diff(q, axis=0))
    ds = np.maximum(np.diff(s), 1e-12)
    with np.errstate(invalid="ignore"):
        jump = ((dq > JUMP_MIN) & (dq / ds[:, None] > JUMP_RATE)).any(axis=1)
    return int(np.count_nonzero(jump & ~np.isnan(dq).any(axis=1)))


def first_bad(q: np.ndarray, s: np.ndarray, solved: np.ndarray) -> int:
    """Index of the first sample that is unsolved or reached by a jump (N if none)."""
    q, s = _path_arrays(q, s)
    bad = ~solved.copy()
    if q.shape[0] > 1:
        dq = np.abs(np.diff(q, axis=0))
        ds = np.maximum(np.diff(s), 1e-12)
        with np.errstate(invalid="ignore"):
            bad[1:] |= ((dq > JUMP_MIN) & (dq / ds[:, None] > JUMP_RATE)).any(axis=1)
    return int(np.argmax(bad)) if bad.any() else int(q.shape[0])


def joint_path_metrics(robot: Robot, s: np.ndarray, q: np.ndarray, speed: np.ndarray) -> dict:
    """What a joint path q(s) needs at the commanded TCP speed.

    Parameters
    ----------
    robot : Robot
    s : np.ndarray
        (M,) strictly increasing arc length, m.
    q : np.ndarray
        (M, dof) finite joint values along the path (rad; rail m).
    speed : np.ndarray
        (M,) commanded TCP speed, m/s.

    Returns
    -------
    dict
        ``peak_joint_speed_ratio`` (max over samples and joints of ``|dq/ds| v / v_max``),
        ``peak_joint_accel_ratio`` (``|d2q/ds2| v^2 / a_max``; the constant-speed part of the joint
        acceleration), the joints where they occur, ``joint_path_length_rad`` (sum over the
        revolute joints of their total variation), and for a rail ``rail_travel_mm``,
        ``peak_rail_speed_mm_s``, ``peak_rail_accel_mm_s2``.  Derivatives are second-order finite
        differences (``numpy.gradient``) on the samples.
    """
    q, s = _path_arrays(q, s, robot.dof)
    speed = np.asarray(speed, dtype=float)
    if speed.shape != s.shape or not np.all(np.isfinite(speed)) or np.any(speed <= 0):
        raise InputError(
            f"expected {s.size} finite speeds > 0 (m/s), found shape {speed.shape}", where="speed"
        )
    if q.shape[0] and not np.all(np.isfinite(q)):
        raise InputError("expected finite joint values along the followed path", where="q")
    out: dict[str, Any] = {
        "peak_joint_speed_ratio": None,
        "peak_speed_joint": None,
        "peak_joint_accel_ratio": None,
        "peak_accel_joint": None,
        "joint_path_length_rad": 0.0,
    }
    rev = robot.revolute
    if q.shape[0] >= 2:
        out["joint_path_length_rad"] = float(np.abs(np.diff(q[:, rev], axis=0)).sum())
    if q.shape[0] >= 3:
        dq = np.gradient(q, s, axis=0, edge_order=2)
        ddq = np.gradient(dq, s, axis=0, edge_order=2)
        vel = np.abs(dq) * speed[:, None]
        acc = np.abs(ddq) * speed[:, None] ** 2
        vr = (vel / robot.velocity_limit).max(axis=0)
        ar = (acc / robot.acceleration_limit).max(axis=0)
        out.update(
            {
                "peak_joint_speed_ratio": float(vr.max()),
                "peak_speed_joint": robot.joint_names[int(np.argmax(vr))],
                "peak_joint_accel_ratio": float(ar.max()),
                "peak_accel_joint": robot.joint_names[int(np.argmax(ar))],
            }
        )
        if robot.rail is not None:
            out["peak_rail_speed_mm_s"] = float(vel[:, -1].max() * 1000)
            out["peak_rail_accel_mm_s2"] = float(acc[:, -1].max() * 1000)
    if robot.rail is not None:
        out["rail_travel_mm"] = (
            float(np.abs(np.diff(q[:, -1])).sum() * 1000) if q.shape[0] >= 2 else 0.0
        )
    return out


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


def _commit() -> str:
    """Short commit of the checkout read from ``.git`` (no git process), ``"nogit"`` if none."""
    git = Path(__file__).resolve().parent.parent / ".git"
    try:
        if git.is_file():  # a worktree: "gitdir: <path>"
            git = Path(git.read_text().split(":", 1)[1].strip())
        head = (git / "HEAD").read_text().strip()
        if not head.startswith("ref:"):
            return head[:7]
        ref = head[4:].strip()
        common = git
        if (git / "commondir").is_file():
            common = (git / (git / "commondir").read_text().strip()).resolve()
        for base in (git, common):
            if (base / ref).is_file():
                return (base / ref).read_text().strip()[:7]
        packed = common / "packed-refs"
        if packed.is_file():
            for line in packed.read_text().splitlines():
                parts = line.split()
                if len(parts) == 2 and parts[1] == ref:
                    return parts[0][:7]
    except (OSError, IndexError):
        pass
    return "nogit"


def _machine() -> dict[str, Any]:
    return {
        "platform": platform.platform(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "cpu_count": os.cpu_count(),
        "processor": platform.processor(),
    }


def _short(text: str | None, n: int = 160) -> str | None:
    return None if text is None else (text if len(text) <= n else text[: n - 3] + "...")


# ----------------------------------------------------------------------------- per stroke
def _stroke_record(
    robot: Robot,
    s: np.ndarray,
    speed: np.ndarray,
    T: np.ndarray,
    q: np.ndarray,
    solved: np.ndarray,
    plan_time: float,
    report: dict | None,
    failure: str | None,
) -> dict:
    """Metrics of one stroke from its joint samples q (N, dof) (NaN rows allowed where unsolved)."""
    n = q.shape[0]
    k_bad = first_bad(q, s, solved)
    rec: dict[str, Any] = {
        "samples": n,
        "solved": int(solved.sum()),
        "followed": k_bad,
        "jumps": count_jumps(np.where(solved[:, None], q, np.nan), s),
        "time_s": plan_time,
        "failure": failure,
    }
    qs = q[solved]
    if qs.size:
        J = indicators(robot, qs).largest
        rec["max_indicator"] = float(np.nanmax(J))
        rec["sum_indicator"] = float(np.nansum(J))
        rev = robot.revolute
        dist = np.minimum(qs - robot.lower, robot.upper - qs)
        rec["min_limit_distance_deg"] = float(np.degrees(dist[:, rev].min())) if rev.any() else None
        if robot.rail is not None:
            rec["min_rail_limit_distance_mm"] = float(dist[:, -1].min() * 1000)
        p = robot.fk(qs)[:, :3, 3]
        rec["sample_deviation_mm"] = float(
            np.linalg.norm(p - T[solved, :3, 3], axis=1).max() * 1000
        )
    else:
        rec.update(
            {
                "max_indicator": None,
                "sum_indicator": 0.0,
                "min_limit_distance_deg": None,
                "sample_deviation_mm": None,
            }
        )
    rec.update(joint_path_metrics(robot, s[:k_bad], q[:k_bad], speed[:k_bad]))
    rec["feasible"] = bool(report is not None and report.get("feasible"))
    if report is not None and report.get("feasible"):
        st = report["strokes"][0]
        rec["trajectory_deviation_mm"] = report["max_tcp_deviation_mm"]
        rec["min_speed_ratio"] = report["min_speed_ratio"]
        if "peak_rail_acceleration_mm_s2" in st:
            rec["peak_rail_accel_traj_mm_s2"] = st["peak_rail_acceleration_mm_s2"]
    elif report is not None and report.get("failure") and rec["failure"] is None:
        rec["failure"] = "; ".join(str(f.get("reason")) for f in report["failure"])
    return rec


def _closed_form_strokes(robot: Robot, case: Case, method: str) -> tuple[list[dict], list]:
    """Plan every stroke alone with a closed-form method; records and the StrokePlans."""
    opts = PlanOptions(speed=case.speed, redundancy=_redundancy_options(method))
    records, plans = [], []
    for i, stroke in enumerate(case.path.strokes):
        p = plan(SprayPath((stroke,), f"{case.name} #{i + 1}"), robot, opts)
        sp_ = p.strokes[0]
        keep, _ = unique_samples(sp_.sampled)
        s, speed = sp_.sampled.s[keep], sp_.sampled.speed[keep]
        q = sp_.redundancy.q
        solved = ~np.isnan(q).any(axis=1)
        solved[solved] = robot.within_limits(q[solved], tol=1e-9)
        failure = sp_.redundancy.failure["reason"] if sp_.redundancy.failure else None
        records.append(
            _stroke_record(
                robot,
                s,
                speed,
                sp_.poses,
                q,
                solved,
                p.report["planning_time_s"],
                p.report,
                failure,
            )
        )
        plans.append(sp_)
    return records, plans


def _numik_start(robot: Robot, sp_: StrokePlan) -> np.ndarray:
    """The ``fixed`` method's first solution, else its best closed-form one, else mid-range."""
    q0 = sp_.redundancy.q[0]
    if not np.isnan(q0).any():
        return q0
    r = None if sp_.redundancy.r is None else float(sp_.redundancy.r[0])
    sols = robot.ik_all(sp_.poses[0], r)
    ok = ~np.isnan(sols).any(axis=-1)
    if ok.any():
        J = indicators(robot, sols[ok]).largest
        return sols[ok][int(np.argmin(J))]
    q = 0.5 * (robot.lower + robot.upper)
    if robot.rail is not None:
        q[-1] = robot.rail.home
    return q


def follow_numik(
    robot: Robot, T: np.ndarray, q_start: np.ndarray, max_iter: int = NUMIK_MAX_ITER
) -> tuple[np.ndarray, np.ndarray, float]:
    """Numerical IK along poses T (N, 4, 4), each sample started from the previous solution.

    The rail (if any) stays at ``q_start[-1]``.  A sample that does not converge is NaN and the
    next one starts again from the last converged solution.

    Returns
    -------
    q, ok, seconds
        (N, dof) joint values (NaN where not converged), (N,) converged flags, wall time.
    """
    n = T.shape[0]
    q = np.full((n, robot.dof), np.nan)
    ok = np.zeros(n, dtype=bool)
    prev = np.asarray(q_start, float)
    numik.ik_from(robot, T[0], prev, max_iter=1)  # warm-up: builds the pinocchio model and data
    t0 = time.perf_counter()
    for k in range(n):  # sequential by nature: each solve starts from the previous one
        qk, good = numik.ik_from(robot, T[k], prev, max_iter=max_iter)
        if good:
            q[k], ok[k], prev = qk, True, qk
    return q, ok, time.perf_counter() - t0


def _best_time(call: Callable[[], object]) -> float:
    """Best wall time of ``CF_REPEATS`` calls, s."""
    best = math.inf
    for _ in range(CF_REPEATS):
        t0 = time.perf_counter()
        call()
        best = min(best, time.perf_counter() - t0)
    return best


def _numik_strokes(robot: Robot, case: Case, fixed_plans: list) -> tuple[list[dict], dict]:
    """Numerical IK on the poses of the ``fixed`` plans; records and the IK speed comparison."""
    records = []
    n_total, t_num, t_cf, t_all = 0, 0.0, 0.0, 0.0
    opts = PlanOptions(speed=case.speed, redundancy=RedundancyOptions(method="fixed"))
    for sp_ in fixed_plans:
        keep, _ = unique_samples(sp_.sampled)
        s, speed, T = sp_.sampled.s[keep], sp_.sampled.speed[keep], sp_.poses
        q0 = _numik_start(robot, sp_)
        q, ok, dt = follow_numik(robot, T, q0)
        n_total += T.shape[0]
        t_num += dt
        # closed form on the same poses, batched, limits applied: like for like with the follower,
        # the one branch it holds (Robot.ik_branch), and next to it every branch (Robot.ik_all)
        r = (
            None
            if robot.redundancy is None
            else (sp_.redundancy.r if sp_.redundancy.r is not None else np.zeros(T.shape[0]))
        )
        held = int(robot.branch_of(q0))
        t_cf += _best_time(lambda: robot.ik_branch(T, r, held))  # noqa: B023 (called inside the loop)
        t_all += _best_time(lambda: robot.ik_all(T, r))  # noqa: B023 (called inside the loop)
        solved = ok.copy()
        report, failure, plan_time = None, None, dt
        if ok.all() and count_jumps(q, s) == 0:
            # a complete, continuous joint path: time it exactly like the planner's own
            red = RedundancyResult(
                q=q,
                r=robot.redundancy_of(q),
                branch=int(robot.branch_of(q[0])),
                feasible=True,
                failure=None,
                indicators=indicators(robot, q).stacked,
                stats={"time_s": dt, "method": "numik"},
            )
            st = StrokePlan(index=0, sampled=sp_.sampled, poses=T, redundancy=red)
            t0 = time.perf_counter()
            try:
                traj = _time_and_join(robot, [st], opts)
            except SprayplanError as exc:
                failure = f"timing: {exc}"
            else:
                plan_time = dt + time.perf_counter() - t0
                report = build_report(robot, opts, [st], traj, plan_time, T.shape[0])
        else:
            k = first_bad(q, s, solved)
            why = "did not converge" if k < len(ok) and not ok[k] else "jumps"
            failure = f"sample {k} (s = {s[min(k, len(s) - 1)] * 1000:.1f} mm): numerical IK {why}"
        rec = _stroke_record(robot, s, speed, T, q, solved, plan_time, report, failure)
        rec["ik_time_s"] = dt
        records.append(rec)
    speed_info = {
        "samples": n_total,
        "numerical_s": t_num,
        "closed_form_s": t_cf,
        "numerical_samples_per_s": n_total / t_num if t_num > 0 else None,
        "closed_form_samples_per_s": n_total / t_cf if t_cf > 0 else None,
        "ratio": (t_num / t_cf) if t_cf > 0 else None,
        "closed_form_all_branches_s": t_all,
        "closed_form_all_branches_samples_per_s": n_total / t_all if t_all > 0 else None,
        "ratio_all_branches": (t_num / t_all) if t_all > 0 else None,
        "numerical_max_iter": NUMIK_MAX_ITER,
    }
    return records, speed_info


def aggregate(case: Case, method: str, records: list[dict], robot: Robot) -> dict:
    """One row of the JSON from the per-stroke records of a case and method."""
    n = sum(r["samples"] for r in records)
    solved = sum(r["solved"] for r in records)

    def vals(key):
        return [r[key] for r in records if r.get(key) is not None]

    def vmax(key):
        v = vals(key)
        return float(max(v)) if v else None

    def vmin(key):
        v = vals(key)
        return float(min(v)) if v else None

    feasible = all(r["feasible"] for r in records)
    devs, of = [], "trajectory"
    for r in records:
        if r["feasible"]:
            devs.append(r["trajectory_deviation_mm"])
        elif r.get("sample_deviation_mm") is not None:
            devs.append(r["sample_deviation_mm"])
            of = "samples"
    per = [1000.0 * r["time_s"] / r["samples"] for r in records]
    row: dict[str, Any] = {
        "case": case.name,
        "robot": case.robot,
        "method": method,
        "group": case.group,
        "strokes": len(records),
        "samples": n,
        "speed_mm_s": case.speed * 1000,
        "feasible": feasible,
        "completion": solved / n if n else 0.0,
        "followed": sum(r["followed"] for r in records) / n if n else 0.0,
        "max_indicator": vmax("max_indicator"),
        "mean_indicator": (sum(r["sum_indicator"] for r in records) / solved) if solved else None,
        "min_limit_distance_deg": vmin("min_limit_distance_deg"),
        "peak_joint_speed_ratio": vmax("peak_joint_speed_ratio"),
        "peak_joint_accel_ratio": vmax("peak_joint_accel_ratio"),
        "joint_path_length_rad": float(sum(r["joint_path_length_rad"] for r in records)),
        "jumps": int(sum(r["jumps"] for r in records)),
        "max_tcp_deviation_mm": float(max(devs)) if devs else None,
        "tcp_deviation_of": of if devs else None,
        "time_per_sample_ms": 1000.0 * sum(r["time_s"] for r in records) / n if n else None,
        "time_per_sample_ms_median": float(np.median(per)) if per else None,
        "time_per_sample_ms_worst": float(max(per)) if per else None,
        "min_speed_ratio": vmin("min_speed_ratio") if feasible else None,
    }
    worst_v = max(records, key=lambda r: r.get("peak_joint_speed_ratio") or -1.0)
    worst_a = max(records, key=lambda r: r.get("peak_joint_accel_ratio") or -1.0)
    row["peak_speed_joint"] = worst_v.get("peak_speed_joint")
    row["peak_accel_joint"] = worst_a.get("peak_accel_joint")
    row["feasible_speed_mm_s"] = (
        row["min_speed_ratio"] * case.speed * 1000 if row["min_speed_ratio"] is not None else None
    )
    if robot.rail is not None:
        row["min_rail_limit_distance_mm"] = vmin("min_rail_limit_distance_mm")
        row["rail_travel_mm"] = float(sum(r.get("rail_travel_mm", 0.0) for r in records))
        row["peak_rail_speed_mm_s"] = vmax("peak_rail_speed_mm_s")
        row["peak_rail_accel_mm_s2"] = vmax("peak_rail_accel_mm_s2")
        row["peak_rail_accel_traj_mm_s2"] = vmax("peak_rail_accel_traj_mm_s2") if feasible else None
    if all("ik_time_s" in r for r in records):  # numik: the IK alone, without the timing stage
        row["ik_time_per_sample_ms"] = (
            1000.0 * sum(r["ik_time_s"] for r in records) / n if n else None
        )
    failures = [f"stroke {i + 1}: {r['failure']}" for i, r in enumerate(records) if r["failure"]]
    row["failure"] = _short(failures[0]) if failures else None
    if robot.redundancy is None and method not in ("fixed", "numik"):
        row["note"] = "no redundancy: the closed form itself"
    return row


def evaluate_case(name: str, quick: bool = False) -> dict:
    """Every method on one case: ``{"case": {...}, "rows": [...], "ik_speed": {...}}``."""
    case = build_case(name, quick)
    robot = robots.load(case.robot)
    rows, fixed_plans, ik_speed = [], None, None
    # warm-up (imports, pinocchio data, TOPP-RA set-up) outside the timed runs
    plan(
        SprayPath(case.path.strokes[:1], "warm-up"),
        robot,
        PlanOptions(speed=case.speed, redundancy=RedundancyOptions(method="fixed")),
    )
    for method in methods():
        if method == "numik":
            if fixed_plans is None:
                continue
            records, ik_speed = _numik_strokes(robot, case, fixed_plans)
        else:
            records, plans = _closed_form_strokes(robot, case, method)
            if method == "fixed":
                fixed_plans = plans
        rows.append(aggregate(case, method, records, robot))
    n = rows[0]["samples"] if rows else 0
    info = {
        "name": case.name,
        "robot": case.robot,
        "group": case.group,
        "description": case.description,
        "strokes": len(case.path.strokes),
        "samples": n,
        "speed_mm_s": case.speed * 1000,
    }
    return {"case": info, "rows": rows, "ik_speed": ik_speed}


# ----------------------------------------------------------------------------- scaling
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


# ----------------------------------------------------------------------------- controllers
def _controller_row(
    traj: str,
    robot: Robot,
    ver_metrics: dict | None,
    controller: str,
    plant: str,
    error: str | None = None,
) -> dict:
    row = {
        "trajectory": traj,
        "robot": robot.name,
        "controller": controller,
        "plant": plant,
        "source": SOURCE_OURS,
    }
    if ver_metrics is None:
        row.update(
            {
                "error": error,
                "max_abs_error_mm": None,
                "mean_tcp_error_mm": None,
                "max_tcp_error_mm": None,
                "mean_speed_error_mm_s": None,
                "warnings": [],
            }
        )
        return row
    m = ver_metrics
    row.update(
        {
            "max_abs_error_mm": m["max_abs_error_mm"],
            "mean_tcp_error_mm": m["mean_tcp_error_mm"],
            "max_tcp_error_mm": m["max_tcp_error_mm"],
            "mean_speed_error_mm_s": m["mean_speed_error_mm_s"],
            "rate_hz": m["rate_hz"],
            "disturbance": m["disturbance"],
            "warnings": [_short(w) for w in m["warnings"]],
            "wall_time_s": m["wall_time_s"],
        }
    )
    return row


def run_controllers(which: str, quick: bool = False) -> list[dict]:
    """Controller rows for ``which`` = ``"s000"`` (suspended7 Table 7 plans) or ``"s001"`` (spray6).

    seed 000: the rectangle and circle planned with the QP at 0.2 m/s, MDC and PID on the identified
    axis plant with the Table 7 disturbance, the dual loop on the rigid plant (full suite only: it
    needs ~15 s per trajectory).  seed 001: :func:`planner.verify.seed001_trajectories` on spray6,
    all three on the rigid plant.  The seeds' own numbers follow as rows of their own.
    """
    from planner.path import patterns
    from planner.sim.verify import VerifyOptions, seed001_trajectories, simulate_references
    from robots.errors import InfeasibleError

    rows: list[dict] = []
    if which == "s000":
        robot = robots.load("suspended7")
        runs = [("mdc", None), ("pid", None)] + ([] if quick else [("dff", None)])
        for traj, path in (
            ("s000-rectangle", patterns.rectangle()),
            ("s000-circle", patterns.circle()),
        ):
            p = plan(path, robot, PlanOptions(speed=0.2))
            spans = [(s.t_start, s.t_end) for s in p.strokes]
            for ctrl, plant in runs:
                opts = VerifyOptions(controller=ctrl, plant=plant)
                try:
                    ver = simulate_references(robot, p.t, p.q, p.qd, p.qdd, opts, spans=spans)
                    rows.append(_controller_row(traj, robot, ver.metrics, ctrl, opts.plant_kind))
                except InfeasibleError as exc:
                    rows.append(_controller_row(traj, robot, None, ctrl, opts.plant_kind, str(exc)))
            rows.append(
                {
                    "trajectory": traj,
                    "robot": "seed 000 arm",
                    "controller": "mdc",
                    "plant": "seed 000 eq. 41",
                    "source": "seed 000 Table 8 (their simulation)",
                    "max_abs_error_mm": SEED000_TABLE8[traj],
                    "mean_tcp_error_mm": None,
                    "max_tcp_error_mm": None,
                    "mean_speed_error_mm_s": None,
                    "warnings": [],
                }
            )
        return rows
    robot = robots.load("spray6")
    for traj, (t, q, qd, qdd) in seed001_trajectories(robot).items():
        for ctrl in ("mdc", "pid", "dff"):
            opts = VerifyOptions(controller=ctrl, plant="rigid")
            try:
                ver = simulate_references(robot, t, q, qd, qdd, opts)
                rows.append(_controller_row(f"s001-{traj}", robot, ver.metrics, ctrl, "rigid"))
            except InfeasibleError as exc:
                rows.append(_controller_row(f"s001-{traj}", robot, None, ctrl, "rigid", str(exc)))
        for ctrl in ("pid", "dff"):
            mx, mean, vel = SEED001_TABLES[(traj, ctrl)]
            table = "Table 6" if traj == "line" else "Table 8"
            rows.append(
                {
                    "trajectory": f"s001-{traj}",
                    "robot": "seed 001 arm",
                    "controller": ctrl,
                    "plant": "hardware",
                    "source": f"seed 001 {table} (hardware)",
                    "max_abs_error_mm": None,
                    "mean_tcp_error_mm": mean,
                    "max_tcp_error_mm": mx,
                    "mean_speed_error_mm_s": vel,
                    "warnings": [],
                }
            )
    return rows


# ----------------------------------------------------------------------------- tasks
def _run_task(task: str, quick: bool) -> tuple[str, Any, float]:
    """One unit of work for a worker process: a case, the scaling runs or a controller group."""
    warnings.simplefilter("ignore")  # backend chatter (OSQP status, TOPP-RA) would flood the bar
    t0 = time.perf_counter()
    if task == "scaling":
        out: Any = run_scaling(quick)
    elif task.startswith("controllers-"):
        out = run_controllers(task.split("-", 1)[1], quick)
    else:
        out = evaluate_case(task, quick)
    return task, out, time.perf_counter() - t0


def _tasks(cases: list[str] | None) -> list[str]:
    """Task list for ``--cases`` (None: everything); the longest first for load balance."""
    known = case_names()
    if cases is None:
        chosen = known + list(EXTRA_TASKS)
    else:
        if not cases:
            raise InputError(
                f"expected case names, found none; cases: {', '.join(known)}; "
                f"also {', '.join(EXTRA_TASKS)}",
                where="--cases",
            )
        bad = [c for c in cases if c not in known and c not in EXTRA_TASKS]
        if bad:
            raise InputError(
                f"unknown case {bad[0]!r}; expected one of {', '.join(known)}, "
                f"{', '.join(EXTRA_TASKS)}",
                where="--cases",
            )
        chosen = list(dict.fromkeys(cases))
    tasks = []
    for c in chosen:
        tasks += ["controllers-s000", "controllers-s001"] if c == "controllers" else [c]
    order = {"scaling": 0, "controllers-s001": 1, "shell": 2, "controllers-s000": 3}
    return sorted(tasks, key=lambda t: (order.get(t, 10 if not t.startswith("random") else 5), t))


def run(
    quick: bool = False,
    cases: list[str] | None = None,
    workers: int | None = None,
    progress: bool = True,
) -> dict:
    """Run the suite and return the JSON-ready result (see the module docstring)."""
    tasks = _tasks(cases)
    if workers is None:
        workers = min(2, os.cpu_count() or 1) if quick else (os.cpu_count() or 1)
    if not isinstance(workers, int) or workers < 1:
        raise InputError(
            f"expected a positive number of workers, found {workers!r}", where="--workers"
        )
    workers = min(workers, len(tasks))
    from tqdm import tqdm

    t_start = time.perf_counter()
    results: dict[str, tuple[Any, float]] = {}
    bar = tqdm(total=len(tasks), desc="bench", unit="case", disable=not progress)
    if workers == 1:
        for task in tasks:
            bar.set_postfix_str(task)
            name, out, dt = _run_task(task, quick)
            results[name] = (out, dt)
            bar.update(1)
    else:
        import multiprocessing as mp

        # one BLAS / OpenMP thread per worker, so that every timing is a one-core timing; the
        # variables reach the spawned workers before they import numpy
        for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
            os.environ[var] = "1"
        with ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn")) as pool:
            futures = [pool.submit(_run_task, task, quick) for task in tasks]
            for fut in as_completed(futures):
                name, out, dt = fut.result()
                results[name] = (out, dt)
                bar.set_postfix_str(name)
                bar.update(1)
    bar.close()
    wall = time.perf_counter() - t_start

    case_info, rows, ik = [], [], []
    for name in case_names():
        if name in results:
            out, dt = results[name]
            case_info.append(dict(out["case"], wall_time_s=dt))
            rows += out["rows"]
            if out["ik_speed"] is not None:
                ik.append(dict(out["ik_speed"], case=name, robot=out["case"]["robot"]))
    scaling = results["scaling"][0] if "scaling" in results else None
    controllers = None
    if any(t.startswith("controllers-") for t in results):
        controllers = []
        for key in ("controllers-s000", "controllers-s001"):
            if key in results:
                controllers += results[key][0]
    result = {
        "benchmark": "suite",
        "date": datetime.date.today().isoformat(),
        "commit": _commit(),
        "machine": _machine(),
        "settings": {
            "quick": bool(quick),
            "tasks": tasks,
            "workers": workers,
            "seed": SEED,
            "methods": methods(),
            "threads_per_worker": 1 if workers > 1 else None,
            "numik_max_iter": NUMIK_MAX_ITER,
        },
        "cases": case_info,
        "rows": rows,
        "ik_speed": ik,
        "scaling": scaling,
        "controllers": controllers,
        "wall_time_s": wall,
    }
    result["targets"] = targets(result)
    return result


# ----------------------------------------------------------------------------- targets
def targets(result: dict) -> list[dict]:
    """The issue's targets against what was measured (absent parts are skipped)."""
    out = []
    if result["ik_speed"]:
        worst = min(result["ik_speed"], key=lambda x: x["ratio"] or math.inf)
        out.append(
            {
                "name": "closed-form (held branch) / numerical IK samples per second (worst case)",
                "required": f">= {TARGET_IK_RATIO:g}",
                "measured": worst["ratio"],
                "detail": f"{worst['case']} ({worst['robot']}); "
                + ", ".join(f"{x['case']} {x['ratio']:.0f}" for x in result["ik_speed"]),
                "met": bool(worst["ratio"] is not None and worst["ratio"] >= TARGET_IK_RATIO),
            }
        )
    by = {(r["case"], r["method"]): r for r in result["rows"]}
    for case in sorted({r["case"] for r in result["rows"] if r["group"] == "seed002"}):
        relay = by.get((case, "relay"))
        for (c, m), row in sorted(by.items()):
            if c != case or not m.startswith("qp-") or relay is None:
                continue
            if not relay["feasible"]:
                out.append(
                    {
                        "name": f"{case}: {m} completes where the relay completes",
                        "required": "relay infeasible: nothing to compare",
                        "measured": row["feasible"],
                        "detail": relay["failure"],
                        "met": True,
                    }
                )
                continue
            ind_ok = (
                row["max_indicator"] is not None and row["max_indicator"] < relay["max_indicator"]
            )
            acc_q, acc_r = (
                row.get("peak_rail_accel_traj_mm_s2"),
                relay.get("peak_rail_accel_traj_mm_s2"),
            )
            acc_ok = acc_q is not None and acc_r is not None and acc_q < acc_r
            out.append(
                {
                    "name": f"{case}: {m} vs relay",
                    "required": "QP feasible, lower largest indicator, lower peak rail acceleration",
                    "measured": {
                        "feasible": row["feasible"],
                        "max_indicator": row["max_indicator"],
                        "relay_max_indicator": relay["max_indicator"],
                        "peak_rail_accel_mm_s2": acc_q,
                        "relay_peak_rail_accel_mm_s2": acc_r,
                    },
                    "detail": (
                        f"J {row['max_indicator']:.4f} vs {relay['max_indicator']:.4f}; "
                        f"rail acc {acc_q if acc_q is None else round(acc_q, 1)} vs "
                        f"{acc_r if acc_r is None else round(acc_r, 1)} mm/s^2"
                    ),
                    "met": bool(row["feasible"] and ind_ok and acc_ok),
                }
            )
    sc = result["scaling"]
    if sc:
        worst = max(sc["points"], key=lambda x: x["time_per_sample_ms"])
        out.append(
            {
                "name": "planner time per sample (scaling runs, worst size)",
                "required": f"<= {TARGET_MS_PER_SAMPLE:g} ms",
                "measured": worst["time_per_sample_ms"],
                "detail": ", ".join(
                    f"{x['samples']}: {x['time_per_sample_ms']:.3f} ms" for x in sc["points"]
                ),
                "met": bool(worst["time_per_sample_ms"] <= TARGET_MS_PER_SAMPLE),
            }
        )
        lo, hi = TARGET_EXPONENT
        out.append(
            {
                "name": "planner scaling exponent",
                "required": f"{lo:g} .. {hi:g}",
                "measured": sc["exponent"],
                "detail": f"t = {sc['coefficient_s']:.3g} s n^k",
                "met": bool(lo <= sc["exponent"] <= hi),
            }
        )
    qp_rows = [r for r in result["rows"] if r["method"] == "qp-proxqp" and r["time_per_sample_ms"]]
    if qp_rows:
        worst = max(qp_rows, key=lambda r: r["time_per_sample_ms"])
        out.append(
            {
                "name": "planner (qp-proxqp) time per sample, worst case of the suite",
                "required": f"<= {TARGET_MS_PER_SAMPLE:g} ms",
                "measured": worst["time_per_sample_ms"],
                "detail": f"{worst['case']}",
                "met": bool(worst["time_per_sample_ms"] <= TARGET_MS_PER_SAMPLE),
            }
        )
    return out


# ----------------------------------------------------------------------------- reporting
def _f(x: Any, fmt: str = ".3f") -> str:
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, (int, float)):
        if isinstance(x, float) and not math.isfinite(x):
            return "-"
        return format(x, fmt)
    return str(x)


def markdown(result: dict) -> str:
    """Markdown tables of a :func:`run` result."""
    s = result["settings"]
    lines = [
        f"Benchmark suite {result['date']} commit {result['commit']} "
        f"({'quick' if s['quick'] else 'full'}; {s['workers']} worker process(es); "
        f"wall {result['wall_time_s']:.0f} s). Command: `python cli.py bench"
        f"{' --quick' if s['quick'] else ''}`",
        "",
    ]
    if result["rows"]:
        lines += [
            "| case | robot | method | feasible | completion | followed | max J | mean J "
            "| min limit dist [deg] | peak v/vmax | peak a/amax | joint path [rad] | jumps "
            "| max TCP dev [mm] | ms/sample (all / median / worst) | speed ratio |",
            "|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
        ]
        for r in result["rows"]:
            dev = _f(r["max_tcp_deviation_mm"], ".1e")
            if r["tcp_deviation_of"] == "samples":
                dev += " (IK)"
            lines.append(
                f"| {r['case']} | {r['robot']} | {r['method']} | {_f(r['feasible'])} "
                f"| {100 * r['completion']:.1f} % | {100 * r['followed']:.1f} % "
                f"| {_f(r['max_indicator'])} | {_f(r['mean_indicator'])} "
                f"| {_f(r['min_limit_distance_deg'], '.1f')} | {_f(r['peak_joint_speed_ratio'], '.2f')} "
                f"| {_f(r['peak_joint_accel_ratio'], '.2f')} | {_f(r['joint_path_length_rad'], '.2f')} "
                f"| {r['jumps']} | {dev} "
                f"| {_f(r['time_per_sample_ms'])} / {_f(r['time_per_sample_ms_median'])} / "
                f"{_f(r['time_per_sample_ms_worst'])} | {_f(r['min_speed_ratio'])} |"
            )
        rail = [r for r in result["rows"] if "rail_travel_mm" in r]
        if rail:
            lines += [
                "",
                "| case | method | rail travel [mm] | peak rail speed (path) [mm/s] "
                "| peak rail acc (path) [mm/s^2] | peak rail acc (trajectory) [mm/s^2] "
                "| min rail limit dist [mm] | first failure |",
                "|---|---|---:|---:|---:|---:|---:|---|",
            ]
            for r in rail:
                lines.append(
                    f"| {r['case']} | {r['method']} | {_f(r['rail_travel_mm'], '.0f')} "
                    f"| {_f(r.get('peak_rail_speed_mm_s'), '.1f')} "
                    f"| {_f(r.get('peak_rail_accel_mm_s2'), '.1f')} "
                    f"| {_f(r.get('peak_rail_accel_traj_mm_s2'), '.1f')} "
                    f"| {_f(r.get('min_rail_limit_distance_mm'), '.0f')} "
                    f"| {(r['failure'] or '-').replace('|', '/')} |"
                )
    if result["ik_speed"]:
        lines += [
            "",
            "Closed form: batched, limits applied; the held branch (`Robot.ik_branch`, what a path "
            "follower needs, like the numerical IK) and every branch (`Robot.ik_all`).",
            "",
            "| case | robot | samples | closed form, held branch [samples/s] | closed form, all 8 branches "
            "[samples/s] | numerical [samples/s] | ratio (held) | ratio (all) |",
            "|---|---|---:|---:|---:|---:|---:|---:|",
        ]
        for x in result["ik_speed"]:
            lines.append(
                f"| {x['case']} | {x['robot']} | {x['samples']} "
                f"| {_f(x['closed_form_samples_per_s'], ',.0f')} "
                f"| {_f(x.get('closed_form_all_branches_samples_per_s'), ',.0f')} "
                f"| {_f(x['numerical_samples_per_s'], ',.0f')} | {_f(x['ratio'], ',.0f')} "
                f"| {_f(x.get('ratio_all_branches'), ',.0f')} |"
            )
    sc = result["scaling"]
    if sc:
        lines += [
            "",
            f"Planner scaling ({sc['robot']}, {sc['method']} / {sc['solver']}, {sc['path']}): "
            f"exponent {sc['exponent']:.3f}",
            "",
            "| path samples | planning time [s] | ms/sample |",
            "|---:|---:|---:|",
        ]
        for x in sc["points"]:
            lines.append(
                f"| {x['samples']} | {x['planning_time_s']:.2f} | {x['time_per_sample_ms']:.3f} |"
            )
    if result["controllers"]:
        lines += [
            "",
            "| trajectory | controller | plant | source | max abs x / y / z [mm] "
            "| mean TCP [mm] | max TCP [mm] | mean speed err [mm/s] | notes |",
            "|---|---|---|---|---:|---:|---:|---:|---|",
        ]
        for c in result["controllers"]:
            mx = c.get("max_abs_error_mm")
            xyz = " / ".join(_f(mx[a], ".3f") for a in "xyz") if mx else "-"
            note = c.get("error") or "; ".join(c.get("warnings") or []) or ""
            lines.append(
                f"| {c['trajectory']} | {c['controller']} | {c['plant']} | {c['source']} "
                f"| {xyz} | {_f(c['mean_tcp_error_mm'])} | {_f(c['max_tcp_error_mm'])} "
                f"| {_f(c['mean_speed_error_mm_s'])} | {note.replace('|', '/')} |"
            )
    if result["targets"]:
        lines += ["", "| target | required | measured | met | detail |", "|---|---|---|---|---|"]
        for t in result["targets"]:
            m = t["measured"]
            if isinstance(m, dict):
                m = "feasible " + _f(m.get("feasible"))
            lines.append(
                f"| {t['name']} | {t['required']} | {_f(m)} | {'yes' if t['met'] else 'NO'} "
                f"| {t['detail']} |"
            )
    return "\n".join(lines) + "\n"


def _save_png(fig: Any, path: Path) -> Path:
    """Write ``fig`` as PNG atomically and close it."""
    import matplotlib.pyplot as plt

    try:
        return atomic_write(path, lambda fh: fig.savefig(fh, format="png", dpi=110))
    finally:
        plt.close(fig)


def plot(result: dict, out_dir: Path, stem: str) -> list[Path]:
    """PNG plots beside the JSON: per-case bars, scaling (log-log), controllers vs seeds."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    rows = result["rows"]
    if rows:
        cases = list(dict.fromkeys(r["case"] for r in rows))
        meths = list(dict.fromkeys(r["method"] for r in rows))
        by = {(r["case"], r["method"]): r for r in rows}
        panels = [
            ("completion", "completion [-]", False),
            ("max_indicator", "largest indicator J", False),
            ("time_per_sample_ms", "planning time per sample [ms]", True),
            ("peak_joint_accel_ratio", "peak a / a_max needed", True),
        ]
        fig, axes = plt.subplots(
            2, 2, figsize=(max(10, 1.1 * len(cases) + 4), 8), constrained_layout=True
        )
        x = np.arange(len(cases))
        w = 0.8 / max(len(meths), 1)
        for ax, (key, label, log) in zip(axes.ravel(), panels):
            for j, m in enumerate(meths):
                vals = [by.get((c, m), {}).get(key) for c in cases]
                vals = [np.nan if v is None else v for v in vals]
                ax.bar(x + (j - (len(meths) - 1) / 2) * w, vals, w, label=m)
            ax.set_xticks(x, cases, rotation=35, ha="right", fontsize=8)
            ax.set_ylabel(label)
            if log:
                ax.set_yscale("log")
            ax.grid(axis="y", alpha=0.3)
        axes[0, 0].legend(fontsize=7, ncol=2)
        fig.suptitle(f"sprayplan benchmark {result['date']} {result['commit']}")
        p = out_dir / f"{stem}-cases.png"
        written.append(_save_png(fig, p))
    sc = result["scaling"]
    if sc:
        n = np.array([x["samples"] for x in sc["points"]], float)
        t = np.array([x["planning_time_s"] for x in sc["points"]])
        fig, ax = plt.subplots(figsize=(6, 4.5), constrained_layout=True)
        ax.loglog(n, t, "o-", label="measured")
        nn = np.geomspace(n.min(), n.max(), 50)
        ax.loglog(
            nn,
            sc["coefficient_s"] * nn ** sc["exponent"],
            "--",
            label=f"fit: exponent {sc['exponent']:.3f}",
        )
        ax.loglog(nn, TARGET_MS_PER_SAMPLE * 1e-3 * nn, ":", label="0.5 ms / sample")
        ax.set_xlabel("path samples")
        ax.set_ylabel("planning time [s]")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
        p = out_dir / f"{stem}-scaling.png"
        written.append(_save_png(fig, p))
    ctr = result["controllers"]
    if ctr:
        labels, ours, seeds = [], [], []
        for c in ctr:
            if c["source"] != SOURCE_OURS:
                continue
            match = [
                s
                for s in ctr
                if s["source"] != SOURCE_OURS
                and s["trajectory"] == c["trajectory"]
                and s["controller"] == c["controller"]
            ]
            val = (
                c["mean_tcp_error_mm"]
                if c["trajectory"].startswith("s001")
                else (max(c["max_abs_error_mm"].values()) if c.get("max_abs_error_mm") else None)
            )
            sval = None
            if match:
                s = match[0]
                sval = (
                    s["mean_tcp_error_mm"]
                    if c["trajectory"].startswith("s001")
                    else (max(s["max_abs_error_mm"].values()))
                )
            labels.append(f"{c['trajectory']}\n{c['controller']}")
            ours.append(np.nan if val is None else val)
            seeds.append(np.nan if sval is None else sval)
        fig, ax = plt.subplots(
            figsize=(max(7, 0.9 * len(labels) + 2), 4.5), constrained_layout=True
        )
        x = np.arange(len(labels))
        ax.bar(x - 0.2, ours, 0.4, label=SOURCE_OURS)
        ax.bar(x + 0.2, seeds, 0.4, label="seed (hardware or their simulation)")
        ax.set_xticks(x, labels, fontsize=7)
        ax.set_yscale("log")
        ax.set_ylabel("error [mm] (s000: max per axis; s001: mean TCP)")
        ax.legend()
        ax.grid(axis="y", alpha=0.3)
        p = out_dir / f"{stem}-controllers.png"
        written.append(_save_png(fig, p))
    return written


def write(result: dict, out_dir: str | Path | None = None) -> dict[str, Any]:
    """Write ``<date>-<commit>.json``, ``.md`` and the PNG plots into ``out_dir``.

    Returns
    -------
    dict
        ``{"json": Path, "markdown": Path, "plots": [Path, ...]}``.
    """
    out = RESULTS_DIR if out_dir is None else Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError("exists and is not a directory", source=str(out))
    out.mkdir(parents=True, exist_ok=True)
    stem = f"{result['date']}-{result['commit']}"
    js = out / f"{stem}.json"
    atomic_write_text(js, json.dumps(jsonable(result), indent=2, allow_nan=False) + "\n")
    md = out / f"{stem}.md"
    atomic_write_text(md, markdown(result))
    return {"json": js, "markdown": md, "plots": plot(result, out, stem)}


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
    _tasks(cases)  # bad names are bad input before any work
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
    "fit_exponent",
    "follow_numik",
    "ROW_KEYS",
]

if __name__ == "__main__":  # pragma: no cover - the CLI is the entry point
    import argparse

    ap = argparse.ArgumentParser(prog="python -m benchmarks.suite")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--cases", nargs="*")
    ap.add_argument("--workers", type=int)
    ap.add_argument("-o", "--outdir")
    sys.exit(main_bench(ap.parse_args()))

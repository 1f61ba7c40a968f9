"""Metrics of a joint path: jumps, first failure, what q(s) needs at the TCP speed, one stroke's record.

In: joint samples q (N, dof) on arc length s (N,) m, the commanded speed, the plan report.  Out:
plain dicts of JSON-ready numbers (the per-stroke records that :mod:`benchmarks.aggregate` sums).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from planner.redundancy import JUMP_MIN, JUMP_RATE
from robots.errors import InputError
from robots.indicators import indicators
from robots.model import Robot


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
        out.update(_peak_ratios(robot, s, q, speed))
    if robot.rail is not None:
        out["rail_travel_mm"] = (
            float(np.abs(np.diff(q[:, -1])).sum() * 1000) if q.shape[0] >= 2 else 0.0
        )
    return out


def _peak_ratios(robot: Robot, s: np.ndarray, q: np.ndarray, speed: np.ndarray) -> dict[str, Any]:
    """Peak joint speed and acceleration ratios of q(s) (M >= 3 samples) at ``speed`` (m/s).

    Second-order finite differences (``numpy.gradient``) in s; for a rail also its peak speed
    (mm/s) and acceleration (mm/s^2).
    """
    out: dict[str, Any] = {}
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
    return out


def stroke_record(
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
    rec.update(_solved_sample_metrics(robot, T, q[solved], solved))
    rec.update(joint_path_metrics(robot, s[:k_bad], q[:k_bad], speed[:k_bad]))
    _add_plan_report(rec, report)
    return rec


def _solved_sample_metrics(
    robot: Robot, T: np.ndarray, qs: np.ndarray, solved: np.ndarray
) -> dict[str, Any]:
    """Indicators, limit distances and TCP deviation of the solved samples ``qs`` = q[solved]."""
    rec: dict[str, Any] = {}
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
    return rec


def _add_plan_report(rec: dict[str, Any], report: dict | None) -> None:
    """Feasibility, trajectory deviation and speed ratio of the plan report into ``rec``."""
    rec["feasible"] = bool(report is not None and report.get("feasible"))
    if report is not None:  # also for a plan refused for its speed: it was timed
        ratio = report.get("min_speed_ratio")
        rec["plan_speed_ratio"] = float(ratio) if ratio is not None else None
        devs = [
            c["deviation_mm"]
            for st in report.get("strokes", [])
            for c in st.get("corners") or []
            if c.get("deviation_mm") is not None
        ]
        rec["max_corner_deviation_mm"] = float(max(devs)) if devs else 0.0
    if report is not None and report.get("feasible"):
        st = report["strokes"][0]
        rec["trajectory_deviation_mm"] = report["max_tcp_deviation_mm"]
        rec["min_speed_ratio"] = report["min_speed_ratio"]
        if "peak_rail_acceleration_mm_s2" in st:
            rec["peak_rail_accel_traj_mm_s2"] = st["peak_rail_acceleration_mm_s2"]
    elif report is not None and report.get("failure") and rec["failure"] is None:
        rec["failure"] = "; ".join(str(f.get("reason")) for f in report["failure"])


__all__ = ["count_jumps", "first_bad", "joint_path_metrics", "stroke_record"]

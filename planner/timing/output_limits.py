"""Whether a sampled joint trajectory holds the robot's limits, and where it breaks one.

In: the joined output (t, q, qd, qdd in SI), the robot's limits and the strokes' time spans.  Out:
one flag per limit (position, velocity, acceleration, jerk), the time of each limit's worst
sample, the jerk ratio and warning for the report, and the failure entry naming the stroke or
move of the first exceeded limit (mm, deg at this edge).
"""

from __future__ import annotations

import numpy as np

from planner.conventions import (
    TRAJECTORY_MAX_BYTES,
    TRAJECTORY_MAX_SAMPLES,
    TRAJECTORY_VALUE_CHARS,
)
from planner.timing.join import segment_at, segment_name
from robots.model import Robot

__all__ = ["jerk_shown", "limits_failure", "output_limits"]


def output_limits(
    rep: dict, robot: Robot, traj, spans: list, return_home: bool
) -> tuple[dict[str, bool], dict[str, float]]:
    """Whether the sampled output holds each limit, and the time (s) of each limit's worst
    sample; records the jerk ratio (and a warning naming the stroke or move of its time)."""
    t, q, qd, qdd = traj
    # the whole output within limits (positions; rates are TOPP-RA / Ruckig's job, checked here)
    tol = 1e-6
    pos_ok = bool(np.all(q >= robot.lower - tol) and np.all(q <= robot.upper + tol))
    vel_ok = bool(np.all(np.abs(qd) <= robot.velocity_limit * (1 + 1e-3) + 1e-9))
    acc_ok = bool(np.all(np.abs(qdd) <= robot.acceleration_limit * (1 + 1e-3) + 1e-9))
    # jerk: Ruckig's moves are jerk limited; the strokes' time laws are smoothed where their
    # speed changes, but a corner blend (circular arc) has a curvature step, so at constant
    # speed the joint jerk is unbounded there: reported, not hidden
    jerk = np.abs(np.diff(qdd, axis=0)) / np.diff(t)[:, None]
    ratio = jerk / robot.jerk_limit
    kj = np.unravel_index(int(np.argmax(ratio)), ratio.shape) if ratio.size else (0, 0)
    rep["max_jerk_ratio"] = float(ratio.max()) if ratio.size else 0.0
    if rep["max_jerk_ratio"] > 1.0 + 1e-6:
        where = segment_name(segment_at(spans, float(t[kj[0]]), return_home=return_home))
        rep["jerk_warning"] = (
            f"joint {robot.joint_names[kj[1]]} jerk {jerk_shown(robot, kj[1], jerk[kj])} at t = "
            f"{t[kj[0]]:.3f} s ({where}) is {rep['max_jerk_ratio']:.1f} x its limit "
            "(a corner blend or a speed change on a stroke)"
        )
    jerk_ok = rep["max_jerk_ratio"] <= 1.0 + 1e-6
    span = np.maximum(robot.upper - robot.lower, 1e-12)
    outside = np.maximum(robot.lower - q, q - robot.upper) / span
    worst = {
        "position": float(t[int(np.argmax(outside.max(axis=1)))]),
        "velocity": float(t[int(np.argmax((np.abs(qd) / robot.velocity_limit).max(axis=1)))]),
        "acceleration": float(
            t[int(np.argmax((np.abs(qdd) / robot.acceleration_limit).max(axis=1)))]
        ),
        "jerk": float(t[kj[0]]),
    }
    ok = {"position": pos_ok, "velocity": vel_ok, "acceleration": acc_ok, "jerk": jerk_ok}
    return ok, worst


def jerk_shown(robot: Robot, j: int, jerk: float) -> str:
    """A joint jerk (rad/s^3 or m/s^3) in deg/s^3 or mm/s^3."""
    if robot.revolute[j]:
        return f"{np.degrees(jerk):.3g} deg/s^3"
    return f"{jerk * 1000:.3g} mm/s^3"


def limits_failure(
    rep: dict, limits_ok: dict[str, bool], worst_t: dict[str, float], spans: list, return_home
) -> dict:
    """The failure entry naming every limit the output exceeds, at the stroke or move of the
    first exceeded limit's worst sample."""
    bad = [n for n, ok in limits_ok.items() if not ok]
    when = worst_t[bad[0]]
    where = segment_at(spans, when, return_home=return_home)
    return {
        **where,
        "time_s": when,
        "reason": "output exceeds "
        + ", ".join(bad)
        + f" limits (worst {bad[0]} at t = {when:.3f} s, {segment_name(where)})"
        + (f" ({rep['jerk_warning']})" if not limits_ok["jerk"] else ""),
    }


def size_failure(robot: Robot, t: np.ndarray, rate_hz: float) -> dict | None:
    """The failure entry of an output larger than trajectory.csv's readers accept, else None.

    The file's size is bounded before it is written: every value takes at most
    TRAJECTORY_VALUE_CHARS characters, so a sample (t, q, qd, qdd) at most that many per column.
    """
    row_bytes = (1 + 3 * robot.dof) * TRAJECTORY_VALUE_CHARS
    limit = min(TRAJECTORY_MAX_SAMPLES, TRAJECTORY_MAX_BYTES // row_bytes)
    if t.size <= limit:
        return None
    return {
        "stage": "output",
        "duration_s": float(t[-1]),
        "samples": int(t.size),
        "max_samples": int(limit),
        "reason": f"the trajectory would last {t[-1]:.1f} s = {t.size} samples at {rate_hz:g} Hz, "
        f"above the {limit} samples a trajectory.csv may hold for {robot.dof} joints (its readers "
        f"accept {TRAJECTORY_MAX_BYTES / 1e6:g} MB at up to {row_bytes} bytes per sample and "
        f"{TRAJECTORY_MAX_SAMPLES} samples); raise the speed or the limits, or split the path",
    }

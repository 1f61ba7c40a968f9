"""Check: consistency of the written q, qd, qdd with each other (trapezoid rule).

The trapezoid integral of qd must match the change of q, that of qdd the change of qd, within the
error bounds that follow from the jerk limit (:mod:`planner.checks.tolerances`).
"""

from __future__ import annotations

import numpy as np

from planner.checks.differences import SKIPPED_BAD_TIME
from planner.checks.episodes import episodes
from planner.checks.finding import Finding
from planner.checks.tolerances import CONSISTENCY_ATOL, CONSISTENCY_MARGIN, FD_NOISE
from planner.checks.trajectory import Trajectory, column_scale
from planner.checks.units import joint_units

__all__ = ["Consistency"]


class Consistency:
    """Runs of intervals where q and qd, or qd and qdd, disagree beyond the trapezoid bound."""

    def run(self, traj: Trajectory) -> Finding:
        """The ``consistency`` line (skipped when the time column is unusable)."""
        if not traj.time_ok:
            return Finding(statuses={"consistency": SKIPPED_BAD_TIME})
        t, robot, names = traj.t, traj.robot, traj.names
        c1, c2, tol1, tol2 = _residuals_and_bounds(traj)
        with np.errstate(invalid="ignore", over="ignore"):
            jerky = _jerky_intervals(traj)
            jerky = np.broadcast_to(jerky[:, None], c1.shape)
            bad1 = (np.abs(c1) > tol1) & ~jerky
            bad2 = (np.abs(c2) > tol2) & ~jerky
        notes: tuple[str, ...] = ()
        if jerky.any():
            notes = (
                f"consistency not judged on {int(jerky.any(axis=1).sum())} interval(s) "
                "where the given qdd exceeds the jerk limit (its bounds assume it)",
            )
        # beyond a bound: the columns disagree, or the motion between the samples has a jerk
        # above the limit (the bounds are exact for motions within it)
        cons = episodes(
            bad1,
            t[1:],
            c1,
            tol1,
            "consistency",
            "q~qd",
            names,
            joint_units(robot, 0),
            "change of q minus the trapezoid integral of qd; q and qd disagree or "
            "the jerk limit is exceeded between the samples",
        )
        cons += episodes(
            bad2,
            t[1:],
            c2,
            tol2,
            "consistency",
            "qd~qdd",
            names,
            joint_units(robot, 1),
            "change of qd minus the trapezoid integral of qdd; qd and qdd disagree "
            "or the jerk limit is exceeded between the samples",
        )
        return Finding(cons, counts={"consistency": len(cons)}, notes=notes)


def _residuals_and_bounds(
    traj: Trajectory,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(M-1, dof) residuals of q~qd and qd~qdd and their bounds (rad or m; rad/s or m/s)."""
    t, q, qd, qdd = traj.t, traj.q, traj.qd, traj.qdd
    jmax = traj.robot.jerk_limit
    h = np.diff(t)
    noise = FD_NOISE * column_scale(q)  # (dof,)
    # consistency: trapezoid rule error bounds from the jerk limit (planner.checks.tolerances)
    with np.errstate(invalid="ignore", over="ignore"):
        c1 = np.diff(q, axis=0) - 0.5 * h[:, None] * (qd[1:] + qd[:-1])
        c2 = np.diff(qd, axis=0) - 0.5 * h[:, None] * (qdd[1:] + qdd[:-1])
        qds = column_scale(qd)
        qdds = column_scale(qdd)
        tol1 = (
            CONSISTENCY_MARGIN * h[:, None] ** 3 * jmax / 12.0
            + 2.0 * noise
            + h[:, None] * FD_NOISE * qds
            + CONSISTENCY_ATOL
        )
        tol2 = (
            CONSISTENCY_MARGIN * h[:, None] ** 2 * jmax / 4.0
            + 2.0 * FD_NOISE * qds
            + h[:, None] * FD_NOISE * qdds
            + CONSISTENCY_ATOL
        )
    return c1, c2, tol1, tol2


def _jerky_intervals(traj: Trajectory) -> np.ndarray:
    """(M-1,) bool: intervals not judged, where the given qdd shows a jerk beyond the limit.

    The bounds assume the jerk limit: where the given qdd already shows a jerk beyond it on any
    joint (reported by the difference check; the trajectory is unsafe there anyway), they do not
    hold, so those intervals and their neighbours are not judged here on any joint (a time-law
    switch steps every joint's qdd, most of them by less than h j_max).
    """
    jmax, rtol = traj.robot.jerk_limit, traj.options.limit_rtol
    h = np.diff(traj.t)
    with np.errstate(invalid="ignore", over="ignore"):
        j_qdd = np.diff(traj.qdd, axis=0) / h[:, None]
        jerky = (np.abs(j_qdd) > jmax * (1.0 + rtol)).any(axis=1)
    jerky[1:] |= jerky[:-1].copy()
    jerky[:-1] |= jerky[1:].copy()
    return jerky

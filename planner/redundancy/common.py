"""Steps every redundancy method shares: IK on the held branch, continuity, the failure check.

In: TCP poses (N, 4, 4), redundancy values (N,) and a branch.  Out: continuous joint paths,
the first sample where the held branch fails (with the reason), the finished
``RedundancyResult``, and the best branch and redundancy at a single pose.
"""

from __future__ import annotations

import numpy as np

from planner.redundancy.options import JUMP_MIN, JUMP_RATE, RedundancyResult
from robots.display import format_joint, format_joint_change, format_redundancy, joint_in_window
from robots.indicators import INDICATORS, indicators
from robots.model import Robot


def branch_solutions(
    robot: Robot, T: np.ndarray, r: np.ndarray | None, branch: int, *, limits: bool = True
) -> np.ndarray:
    """Joint values (N, dof) of one branch along poses T (N, 4, 4) at redundancy r (N,)."""
    return robot.ik_branch(T, r, int(branch), limits=limits)


def make_continuous(robot: Robot, q: np.ndarray) -> np.ndarray:
    """Unwrap revolute joints along the samples, then shift by 2 pi to start within limits."""
    q = np.array(q, dtype=float, copy=True)
    good = ~np.isnan(q).any(axis=1)
    if not good.any():
        return q
    rev = robot.revolute
    qg = q[good]
    qg[:, rev] = np.unwrap(qg[:, rev], axis=0)
    centre = 0.5 * (robot.lower + robot.upper)
    shift = np.round((centre - qg[0]) / (2 * np.pi)) * 2 * np.pi
    shift[~rev] = 0.0
    # keep the first sample's representation inside its limits when possible
    first = qg[0] + shift
    for j in np.nonzero(rev)[0]:
        for cand in (first[j], first[j] - 2 * np.pi, first[j] + 2 * np.pi):
            if robot.lower[j] <= cand <= robot.upper[j]:
                shift[j] += cand - first[j]
                break
    qg += shift
    q[good] = qg
    return q


def first_failure(
    robot: Robot, T: np.ndarray, r: np.ndarray | None, branch: int, q: np.ndarray, s: np.ndarray
) -> dict | None:
    """The first sample where the held branch fails, with the reason; None if it never fails."""
    bad = np.isnan(q).any(axis=1)
    outside = ~bad & ~robot.within_limits(q, tol=1e-9)
    dq = np.abs(np.diff(q, axis=0))
    ds = np.maximum(np.diff(s), 1e-12)
    jump = np.zeros(q.shape[0], dtype=bool)
    with np.errstate(invalid="ignore"):
        jump[1:] = ((dq > JUMP_MIN) & (dq / ds[:, None] > JUMP_RATE)).any(axis=1)
    fail = bad | outside | jump
    if not fail.any():
        return None
    k = int(np.argmax(fail))
    rk = None if r is None else float(r[k])
    where = f"sample {k} (s = {s[k] * 1000:.1f} mm)"
    red = "" if rk is None else f" at {format_redundancy(robot, rk)}"
    if bad[k]:
        reason = _missing_reason(robot, T[k], rk, branch, red)
    elif outside[k]:
        reason = _outside_reason(robot, q[k], red)
    else:
        reason = _jump_reason(robot, q[k - 1], dq[k - 1], red)
    return {"sample": k, "s": float(s[k]), "reason": f"{where}: {reason}"}


def _missing_reason(robot: Robot, Tk: np.ndarray, rk: float | None, branch: int, red: str) -> str:
    """Why the held branch has no solution within the limits at pose Tk."""
    raw = robot.ik_all(Tk, rk, limits=False)
    if np.isnan(raw).any(axis=-1).all():
        return f"out of reach{red}: no IK solution for the pose"
    if np.isnan(raw[branch]).any():
        return f"configuration {branch} does not exist{red} (a branch flip would be needed)"
    return _outside_reason(robot, raw[branch], red)


def _outside_reason(robot: Robot, qk: np.ndarray, red: str) -> str:
    """The joint furthest outside its limits in configuration qk (angles read in the 360 deg
    window of their limits, so a joint inside them modulo a turn is not the one named)."""
    shown = np.array(
        [
            joint_in_window(v, lo, hi) if rev else v
            for v, lo, hi, rev in zip(qk, robot.lower, robot.upper, robot.revolute)
        ]
    )
    j = int(np.argmax(np.maximum(robot.lower - shown, shown - robot.upper)))
    ends = (robot.lower[j], robot.upper[j])[:: int(robot.joint_convention.signs[j])]  # controller's
    return (
        f"joint {robot.joint_names[j]} = {format_joint(robot, j, qk[j])} outside its limits "
        f"[{format_joint(robot, j, ends[0])}, {format_joint(robot, j, ends[1])}]{red}"
    )


def _jump_reason(robot: Robot, q_before: np.ndarray, dq: np.ndarray, red: str) -> str:
    """The joint that jumps most between two samples, with the singular-position indicators."""
    j = int(np.argmax(dq))
    ind = indicators(robot, q_before)
    singular = ", ".join(f"{i.name} = {float(ind[i.name]):.2f}" for i in INDICATORS if i.singular)
    return (
        f"joint {robot.joint_names[j]} jumps by {format_joint_change(robot, j, dq[j])} between "
        f"two samples{red} (singular position or branch flip: {singular})"
    )


def finish(
    robot: Robot, T: np.ndarray, s: np.ndarray, r: np.ndarray | None, branch: int, stats: dict
) -> RedundancyResult:
    """The result of a method: the held branch at r, made continuous and checked."""
    q = make_continuous(robot, branch_solutions(robot, T, r, branch))
    failure = first_failure(robot, T, r, branch, q, s)
    ind = indicators(robot, q).stacked
    return RedundancyResult(
        q=q,
        r=None if r is None else np.asarray(r, float),
        branch=branch,
        feasible=failure is None,
        failure=failure,
        indicators=ind,
        stats=stats,
    )


def redundancy_grid(robot: Robot, n: int) -> np.ndarray:
    """n values spanning the redundancy's range (the arm angle's period without its end)."""
    lo, hi = robot.redundancy_range
    if robot.redundancy == "arm_angle":
        return np.linspace(lo, hi, n, endpoint=False)
    return np.linspace(lo, hi, n)


def best_start(robot: Robot, T0: np.ndarray, grid: int = 72) -> tuple[int, float | None]:
    """Branch and redundancy value with the lowest largest indicator at one pose."""
    if robot.redundancy is None:
        q = robot.ik_all(T0, None)
        J = indicators(robot, q).largest
        J = np.where(np.isnan(J), np.inf, J)
        return int(np.argmin(J)), None
    rs = redundancy_grid(robot, grid)
    q = robot.ik_all(np.broadcast_to(T0, (grid, 4, 4)), rs)  # (grid, B, dof)
    J = indicators(robot, q).largest
    J = np.where(np.isnan(J), np.inf, J)
    k, b = np.unravel_index(np.argmin(J), J.shape)
    return int(b), float(rs[k])

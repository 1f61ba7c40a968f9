"""The ``fixed`` baseline: one redundancy value for the stroke, closed-form IK on every branch.

In: TCP poses and arc length of one stroke.  Out: ``RedundancyResult`` on the branch that gets
furthest with the lowest largest indicator.  A URDF arm (no closed form) is followed numerically
from the best solution at the first sample.
"""

from __future__ import annotations

import time

import numpy as np

from planner.redundancy.common import best_start, finish, first_failure, make_continuous
from planner.redundancy.options import RedundancyOptions, RedundancyResult
from robots.indicators import INDICATORS, indicators
from robots.model import Robot


def resolve_fixed(
    robot: Robot, T: np.ndarray, s: np.ndarray, opts: RedundancyOptions
) -> RedundancyResult:
    """``fixed``: one redundancy value for the stroke, closed-form IK on every branch.

    The value is the robot's home (the rail at its home, as in seed 002's comparison) or the arm
    angle with the lowest indicators at the first sample.  The branch is the one that follows
    the whole stroke with the lowest largest indicator; when none does, the one that gets
    furthest (its failure is reported).
    """
    t0 = time.perf_counter()
    if hasattr(robot.arm, "pinocchio_model"):
        return _follow_numerically(robot, T, s, t0)
    value = None
    if robot.redundancy is not None:
        value = opts.fixed_value
        if value is None:
            value = robot.rail.home if robot.redundancy == "rail" else best_start(robot, T[0])[1]
    r = None if value is None else np.full(T.shape[0], float(value))
    q_all = robot.ik_all(T, r)  # (N, B, dof)
    best_key, best_branch = None, 0
    for b in range(q_all.shape[1]):
        q = make_continuous(robot, q_all[:, b])
        failure = first_failure(robot, T, r, b, q, s)
        J = indicators(robot, q).largest
        reach = T.shape[0] if failure is None else failure["sample"]
        key = (-reach, float(np.nanmax(J)) if not np.isnan(J).all() else np.inf)
        if best_key is None or key < best_key:
            best_key, best_branch = key, b
    return finish(robot, T, s, r, best_branch, {"time_s": time.perf_counter() - t0})


def _follow_numerically(robot: Robot, T: np.ndarray, s: np.ndarray, t0: float) -> RedundancyResult:
    """A URDF arm (no closed form): the lowest-indicator solution at the first sample, then damped
    least squares from the previous sample's solution along the stroke (continuous by
    construction; a sample that does not converge ends the stroke as infeasible)."""
    from robots.numik import ik_from

    first = robot.ik_all(T[0], None)
    J = indicators(robot, first).largest
    q = np.full((T.shape[0], robot.dof), np.nan)
    if not np.isfinite(np.where(np.isnan(J), np.inf, J)).any():
        failure = {
            "sample": 0,
            "s": float(s[0]),
            "reason": "sample 0 (s = 0.0 mm): no numerical IK solution within the limits",
        }
        return RedundancyResult(
            q=q,
            r=None,
            branch=0,
            feasible=False,
            failure=failure,
            indicators=np.full((T.shape[0], len(INDICATORS)), np.nan),
            stats={"time_s": time.perf_counter() - t0},
        )
    q[0] = first[int(np.nanargmin(np.where(np.isnan(J), np.inf, J)))]
    for k in range(1, T.shape[0]):
        qk, ok = ik_from(robot, T[k], q[k - 1])
        if not ok:
            break
        q[k] = qk
    failure = first_failure(robot, T, None, 0, q, s)
    if failure is not None and np.isnan(q[failure["sample"]]).any():
        failure["reason"] = (
            f"sample {failure['sample']} (s = {s[failure['sample']] * 1000:.1f} mm): "
            "numerical IK did not converge from the previous sample"
        )
    return RedundancyResult(
        q=q,
        r=None,
        branch=0,
        feasible=failure is None,
        failure=failure,
        indicators=indicators(robot, q).stacked,
        stats={"time_s": time.perf_counter() - t0, "method": "numerical"},
    )

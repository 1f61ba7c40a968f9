"""The ``relay`` baseline: seed 002 Fig. 5 with the thresholds J_th of the robot (Sec. 6.3).

In: TCP poses, arc length and commanded speed of one stroke.  Out: ``RedundancyResult``.  At each
sample the largest indicator J at r is compared with J+ at r + dr; while any indicator exceeds
its threshold the redundancy's drive moves at the relay speed in the direction that lowers J.
"""

from __future__ import annotations

import time

import numpy as np

from planner.redundancy.common import best_start, finish
from planner.redundancy.fixed import resolve_fixed
from planner.redundancy.options import RedundancyOptions, RedundancyResult
from robots.indicators import indicators
from robots.model import Robot


def resolve_relay(
    robot: Robot, T: np.ndarray, s: np.ndarray, speed: np.ndarray, opts: RedundancyOptions
) -> RedundancyResult:
    """``relay``: seed 002 Fig. 5 with the thresholds J_th of the robot (Sec. 6.3)."""
    t0 = time.perf_counter()
    if robot.redundancy is None:
        return resolve_fixed(robot, T, s, opts)
    branch, r0 = best_start(robot, T[0])
    is_rail = robot.redundancy == "rail"
    probe = opts.relay_probe if opts.relay_probe is not None else (1e-3 if is_rail else 0.01)
    rate = _relay_speed(robot, opts)
    lo, hi = robot.redundancy_range
    n = T.shape[0]
    r = np.empty(n)
    r[0] = r0
    dt = np.diff(s) / speed[1:]
    # The relay switches the drive's speed command between -v, 0 and +v; the drive follows it
    # within its acceleration limit (seed 002 measures the actual q7 and solves the IK for it).
    # (and within its jerk limit, so that the references stay twice differentiable)
    # assumption: the drive uses 80 % of the rail's acceleration and 50 % of its jerk limit, the
    # rest is head-room for the stroke's time law (a slower passage raises the rail's jerk in time)
    a_max = 0.8 * robot.rail.acceleration if is_rail else opts.relay_accel
    j_max = 0.5 * robot.rail.jerk if is_rail else 10.0 * opts.relay_accel  # assumption for psi
    rate_now, acc_now = 0.0, 0.0
    for k in range(n - 1):
        command = _relay_command(robot, T[k], r[k], probe, branch, rate)
        # second-order rate limiter: the acceleration heads for the value that closes the speed
        # gap within a_max / j_max seconds, itself changing at most by j_max dt
        tau = a_max / j_max
        acc_goal = np.clip((command - rate_now) / max(tau, dt[k]), -a_max, a_max)
        acc_now += np.clip(acc_goal - acc_now, -j_max * dt[k], j_max * dt[k])
        rate_now += acc_now * dt[k]
        r[k + 1] = r[k] + rate_now * dt[k]
        if is_rail and not lo <= r[k + 1] <= hi:
            r[k + 1] = np.clip(r[k + 1], lo, hi)
            rate_now, acc_now = 0.0, 0.0
    return finish(
        robot,
        T,
        s,
        r,
        branch,
        {"time_s": time.perf_counter() - t0, "relay_speed": rate, "relay_probe": probe},
    )


def _relay_speed(robot: Robot, opts: RedundancyOptions) -> float:
    """The relay's constant speed: the option, else the rail's ``relay_speed`` (a quarter of its
    velocity limit when it has none), 0.5 rad/s for the arm angle."""
    is_rail = robot.redundancy == "rail"
    rate = opts.relay_speed
    if rate is None:
        rate = (
            robot.rail.relay_speed
            if is_rail and robot.rail.relay_speed > 0
            else (0.25 * robot.rail.velocity if is_rail else 0.5)
        )  # assumption for psi: 0.5 rad/s
    return rate


def _relay_command(
    robot: Robot, Tk: np.ndarray, rk: float, probe: float, branch: int, rate: float
) -> float:
    """The drive's speed command at one sample: -rate, 0 or +rate (relays 1 and 2 of Fig. 5)."""
    # blocks C of Fig. 5: the indicators at r and at r + dr, for the held configuration K
    pair = robot.ik_branch(np.broadcast_to(Tk, (2, 4, 4)), np.array([rk, rk + probe]), branch)
    ind = indicators(robot, pair).stacked
    J = np.nanmax(ind[0]) if not np.isnan(ind[0]).all() else np.inf
    Jp = np.nanmax(ind[1]) if not np.isnan(ind[1]).all() else np.inf
    active = np.isnan(ind[0]).any() or np.any(ind[0] > robot.indicator_thresholds)
    # relay 1 picks the direction, relay 2 switches the drive on while J > J_th
    return ((-1.0 if Jp > J else 1.0) * rate) if active else 0.0

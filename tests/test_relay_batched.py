"""The relay's batched commands against the sample-by-sample loop of seed 002 Fig. 5, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

import robots
from benchmarks.cases import build_case
from planner.path import resample
from planner.path.poses import tcp_poses
from planner.redundancy import RedundancyOptions, relay
from planner.redundancy.common import best_start


def _sequential_r(robot, T, s, speed, opts):
    """The relay's r at every sample by the original loop: one command per sample."""
    branch, r0 = best_start(robot, T[0])
    is_rail = robot.redundancy == "rail"
    probe = opts.relay_probe if opts.relay_probe is not None else (1e-3 if is_rail else 0.01)
    rate = relay._relay_speed(robot, opts)
    lo, hi = robot.redundancy_range
    n = T.shape[0]
    r = np.empty(n)
    r[0] = r0
    dt = np.diff(s) / speed[1:]
    a_max = 0.8 * robot.rail.acceleration if is_rail else opts.relay_accel
    j_max = 0.5 * robot.rail.jerk if is_rail else 10.0 * opts.relay_accel
    rate_now, acc_now = 0.0, 0.0
    switches = 0
    last = 0.0
    for k in range(n - 1):
        command = relay._relay_command(robot, T[k], r[k], probe, branch, rate)
        switches += command != last
        last = command
        tau = a_max / j_max
        acc_goal = np.clip((command - rate_now) / max(tau, dt[k]), -a_max, a_max)
        acc_now += np.clip(acc_goal - acc_now, -j_max * dt[k], j_max * dt[k])
        rate_now += acc_now * dt[k]
        r[k + 1] = r[k] + rate_now * dt[k]
        if is_rail and not lo <= r[k + 1] <= hi:
            r[k + 1] = np.clip(r[k + 1], lo, hi)
            rate_now, acc_now = 0.0, 0.0
    return r, switches


@pytest.mark.parametrize("case", ["s002-puma-rail", "s000-circle", "random-rv2fb-rail"])
def test_batched_relay_equals_the_sample_loop(case):
    c = build_case(case, quick=True)
    robot = robots.load(c.robot)
    opts = RedundancyOptions(method="relay")
    st = resample(c.path.strokes[0], 0.001, default_speed=c.speed)
    T = tcp_poses(st.points, st.axes)
    ref, switches = _sequential_r(robot, T, st.s, st.speed, opts)
    out = relay.resolve_relay(robot, T, st.s, st.speed, opts)
    assert switches >= 1  # the relay switches on this stroke: the speculation is exercised
    assert out.r.tobytes() == ref.tobytes()

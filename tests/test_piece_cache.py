"""Timed stroke pieces reused within a plan (planner.timing.piece_cache).

Oracles: the joined trajectory with the cache is bit-identical to the one without; the key
changes with every input the time law depends on; the store keeps its sample bound.
"""

from __future__ import annotations

import numpy as np
import pytest

import robots
from planner.timing import JointLimits, StrokeJoints, time_and_join
from planner.timing.piece_cache import TimedPieces, piece_key


@pytest.fixture(scope="module")
def strokes():
    """Two strokes of a 6-axis arm: smooth joint paths over 0.3 m at 0.2 m/s."""
    robot = robots.load("spray6")
    s = np.linspace(0.0, 0.3, 301)
    mid = 0.5 * (robot.lower + robot.upper)
    out = []
    for k in range(2):
        q = mid + 0.2 * np.sin(np.outer(s, np.arange(1, 7)) * 3.0 + k)
        out.append(StrokeJoints(s, q, ((0, s.size),), (0.2,)))
    limits = JointLimits(
        robot.velocity_limit, robot.acceleration_limit, robot.jerk_limit, robot.joint_names
    )
    return mid, out, limits


def _join(home, strokes, limits, cache):
    return time_and_join(strokes, limits, home, None, rate_hz=250.0, return_home=True, cache=cache)


def test_a_retimed_stroke_takes_its_stored_law_and_the_trajectory_is_the_same(strokes):
    robot, two, limits = strokes
    plain = _join(robot, two, limits, None)
    cache = TimedPieces()
    first = _join(robot, two, limits, cache)
    assert (cache.hits, cache.misses) == (0, 2)
    again = _join(robot, two, limits, cache)
    assert (cache.hits, cache.misses) == (2, 2)
    for got in (first, again):
        for name in ("t", "q", "qd", "qdd"):
            assert np.array_equal(getattr(got, name), getattr(plain, name))
    # one stroke changed: only its piece is timed again, the other's law is reused
    changed = StrokeJoints(two[1].s, two[1].q + 1e-3, two[1].pieces, two[1].speeds)
    mixed = _join(robot, [two[0], changed], limits, cache)
    assert (cache.hits, cache.misses) == (3, 3)
    fresh = _join(robot, [two[0], changed], limits, None)
    assert np.array_equal(mixed.q, fresh.q) and np.array_equal(mixed.t, fresh.t)


def test_the_key_changes_with_every_input_of_the_time_law(strokes):
    _, two, limits = strokes
    s, q = two[0].s, two[0].q
    base = piece_key(s, q, 0.2, (True, True), limits, 250.0)
    assert base == piece_key(s.copy(), q.copy(), 0.2, (True, True), limits, 250.0)
    slower = JointLimits(limits.velocity * 0.9, limits.acceleration, limits.jerk, ())
    jerkier = JointLimits(limits.velocity, limits.acceleration, limits.jerk * 2, ())
    q_moved = q.copy()
    q_moved[150, 2] += 1e-12
    others = [
        piece_key(s * 1.001, q, 0.2, (True, True), limits, 250.0),
        piece_key(s, q_moved, 0.2, (True, True), limits, 250.0),
        piece_key(s, q, 0.21, (True, True), limits, 250.0),
        piece_key(s, q, 0.2, (True, False), limits, 250.0),
        piece_key(s, q, 0.2, (True, True), slower, 250.0),
        piece_key(s, q, 0.2, (True, True), jerkier, 250.0),
        piece_key(s, q, 0.2, (True, True), limits, 500.0),
        piece_key(s[:-1], q[:-1], 0.2, (True, True), limits, 250.0),
    ]
    assert len({base, *others}) == len(others) + 1


def test_the_store_keeps_at_most_its_samples_least_recently_used_out_first():
    cache = TimedPieces(max_samples=10)
    cache.put(b"a", "A", 4)
    cache.put(b"b", "B", 4)
    assert cache.get(b"a") == "A"  # a is now the most recently used
    cache.put(b"c", "C", 4)  # 12 > 10: b goes
    assert cache.get(b"b") is None and cache.get(b"a") == "A" and cache.get(b"c") == "C"
    cache.put(b"big", "X", 11)  # larger than the store: not kept, nothing dropped
    assert cache.get(b"big") is None and cache.get(b"a") == "A"

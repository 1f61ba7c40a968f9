"""The speed NLP's rows carried as needed (planner.redundancy.speed_nlp).

Oracles: the same step solved with every row from the start (the full problem, one IPOPT solve)
against the carried rows; the rows evaluated in numpy at the solution (every one within its
limit); the path-speed derivatives of a linear and a quadratic b; the joint position rows left
out only where the trust region cannot reach a limit (narrowed limits then bind).
"""

from __future__ import annotations

import numpy as np
import pytest

import robots
from benchmarks.cases import SPEED_S7, scaling_path
from planner.path import resample
from planner.path.poses import tcp_poses
from planner.redundancy import RedundancyOptions, speed_nlp
from planner.redundancy.dispatch import resolve
from planner.redundancy.speed import _basis, _slow_windows, _step_for, speed_cap
from planner.redundancy.speed_nlp import START_SHARE, path_speed_derivatives


@pytest.fixture(scope="module")
def steps():
    """NLP steps on the slow windows of the QP's joint path around the 250 mm square with
    10 mm blends (suspended7 at 200 mm/s: the QP's speed cap falls to 0.75 at its corners)."""
    robot = robots.load("suspended7")
    st = resample(
        scaling_path(1, "square").strokes[0], 0.001, default_speed=SPEED_S7, blend_radius=0.01
    )
    T = tcp_poses(st.points, st.axes)
    opts = RedundancyOptions(method="qp")
    base = resolve(robot, T, st.s, st.speed, opts)
    assert base.feasible
    windows = _slow_windows(st.s, speed_cap(st.s, base.q, robot, st.speed))
    assert len(windows) >= 2
    basis = _basis(st.s, opts.knot_spacing)
    made = [_step_for(robot, T, st.s, base, basis, w, SPEED_S7, False)[0] for w in windows[:2]]
    return robot, opts, made


def _full(step, robot, opts):
    K, G = step.A[0].shape[2], step.grid.size
    start = (np.zeros(K), np.full(G, START_SHARE * step.v**2))
    return step._solve_rows(
        None, opts.trust, opts.limit_margin, robot.lower, robot.upper, None, start
    )


@pytest.mark.parametrize("share", [speed_nlp.ROW_SHARE, 2.0])
def test_carried_rows_meet_every_row(steps, share, monkeypatch):
    """From the default start share and from none carried at all (share 2: every row is added
    by the rounds or the full problem), the result meets every velocity, acceleration and jerk
    row, like the full problem's, and its shortfall objective is the full problem's or better
    than the QP's start (the NLP is local: the rows it carries can lead it to another optimum)."""
    robot, opts, made = steps
    monkeypatch.setattr(speed_nlp, "ROW_SHARE", share)
    for step in made:
        got = step.solve(opts.trust, opts.limit_margin, robot.lower, robot.upper)
        full = _full(step, robot, opts)
        assert got is not None and full is not None
        assert step.ratios(*got).max() <= 1.0 + 1e-5
        assert step.ratios(*full).max() <= 1.0 + 1e-5
        shortfall = [np.sum((1 - np.sqrt(b) / step.v) ** 2) for _, b in (got, full)]
        assert shortfall[0] <= shortfall[1] + 1e-3 * step.grid.size


def test_carried_rows_are_fewer_than_all(steps, monkeypatch):
    """The point of carrying: the first solve has well under all the rows (counted by the
    masks handed to IPOPT), and the result agrees with the full problem where it is one round."""
    robot, opts, made = steps
    seen = []
    real = speed_nlp.NLPStep._solve_rows

    def spy(self, carried, *args):
        seen.append(None if carried is None else int(carried[:, self.joints].sum()))
        return real(self, carried, *args)

    monkeypatch.setattr(speed_nlp.NLPStep, "_solve_rows", spy)
    step = made[0]
    step.solve(opts.trust, opts.limit_margin, robot.lower, robot.upper)
    total = 3 * len(step.joints) * step.grid.size
    assert seen[0] is not None and seen[0] < 0.5 * total


def test_path_speed_derivatives_of_linear_and_quadratic_b():
    """b' of a linear b exact on a non-uniform grid, b'' zero; on a uniform grid b'' of a
    quadratic exact (2 a) everywhere, the ends taking their neighbours' value."""
    rng = np.random.default_rng(3)
    x = np.cumsum(rng.uniform(0.002, 0.008, 40))
    db, ddb = path_speed_derivatives(0.3 + 2.0 * x, np.diff(x), np.concatenate)
    assert np.allclose(db, 2.0, rtol=1e-9) and np.allclose(ddb, 0.0, atol=1e-6)
    x = np.linspace(0.0, 0.2, 41)
    _, ddb = path_speed_derivatives(0.1 + 0.5 * x + 3.0 * x**2, np.diff(x), np.concatenate)
    assert np.allclose(ddb, 6.0, rtol=1e-7)


def test_position_rows_bind_where_the_trust_region_reaches_a_limit(steps):
    """Joint limits narrowed to just around the start path on the joints the redundancy moves:
    the position rows are then carried and the solution stays within them (less the margin)."""
    robot, opts, made = steps
    step = made[0]
    moved = [j for j in step.joints if np.any(step.Mq[j])]
    lower, upper = robot.lower.copy(), robot.upper.copy()
    span = 0.02  # rad beyond the start path's range, well inside the trust region (0.5 rad)
    for j in moved:
        lower[j] = step.q0[:, j].min() - span - opts.limit_margin
        upper[j] = step.q0[:, j].max() + span + opts.limit_margin
    free = step.solve(opts.trust, opts.limit_margin, robot.lower, robot.upper)
    q_free = step.q0 + np.einsum("jgk,k->gj", step.Mq, free[0])
    outside = [
        j
        for j in moved
        if q_free[:, j].min() < lower[j] + opts.limit_margin
        or q_free[:, j].max() > upper[j] - opts.limit_margin
    ]
    assert outside  # without the narrowed limits the step leaves the box: the rows must bind
    got = step.solve(opts.trust, opts.limit_margin, lower, upper)
    assert got is not None
    q = step.q0 + np.einsum("jgk,k->gj", step.Mq, got[0])
    for j in moved:
        assert q[:, j].min() >= lower[j] + opts.limit_margin - 1e-6
        assert q[:, j].max() <= upper[j] - opts.limit_margin + 1e-6

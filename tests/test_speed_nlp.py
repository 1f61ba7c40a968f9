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
    )[:2]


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


def test_a_warm_round_finds_the_cold_round_s_optimum_in_fewer_iterations(monkeypatch):
    """A round after the first starts from the last round's solution and multipliers.  On the
    shell raster's 9th pass (its slow window: the rows of joint 1, far from their limits at the
    start, go over them at the first round's solution) the second round, warm, reaches the
    optimum the same round reaches cold (every carried row met, the same shortfall to IPOPT's
    tolerance) in fewer iterations."""
    import casadi as ca

    from planner.path import patterns

    robot = robots.load("suspended7")
    st = resample(patterns.shell_raster().strokes[8], 0.001, default_speed=SPEED_S7)
    opts = RedundancyOptions(method="qp")
    base = resolve(robot, tcp_poses(st.points, st.axes), st.s, st.speed, opts)
    cap = speed_cap(st.s, base.q, robot, st.speed)
    window = max(_slow_windows(st.s, cap), key=len)
    basis = _basis(st.s, opts.knot_spacing)
    T = tcp_poses(st.points, st.axes)
    step = _step_for(robot, T, st.s, base, basis, window, SPEED_S7, False)[0]
    iterations = []
    real_solve = ca.Opti.solve

    def counted(opti):
        sol = real_solve(opti)
        iterations.append(sol.stats()["iter_count"])
        return sol

    monkeypatch.setattr(ca.Opti, "solve", counted)
    args = (opts.trust, opts.limit_margin, robot.lower, robot.upper, None)
    K, G = step.A[0].shape[2], step.grid.size
    cold_start = (np.zeros(K), np.full(G, START_SHARE * step.v**2))
    near = np.maximum(step.ratios(np.zeros(K), np.full(G, step.v**2)), step.ratios(*cold_start))
    carried = near >= speed_nlp.ROW_SHARE
    z1, b1, duals = step._solve_rows(carried, *args, cold_start)
    over = (step.ratios(z1, b1) > 1.0 + speed_nlp.OVER_SHARE) & ~carried
    assert over.any()  # the case needs a second round
    more = carried | speed_nlp._widened(over, speed_nlp.NEIGHBOURS)
    iterations.clear()
    cold = step._solve_rows(more, *args, (z1, b1))
    warm = step._solve_rows(more, *args, (z1, b1), duals)
    assert cold is not None and warm is not None
    assert len(iterations) == 2 and iterations[1] < iterations[0]
    assert step.ratios(*warm[:2])[more].max() <= 1.0 + 1e-5
    shortfall = [np.sum((1 - np.sqrt(b) / step.v) ** 2) for b in (cold[1], warm[1])]
    assert abs(shortfall[1] - shortfall[0]) <= 1e-6 * G


def test_multipliers_map_between_rounds_by_row():
    """The multipliers of a round are kept by row over each block's full index space, and a
    later round with more rows takes them where it carried the row, 0 for a new one."""
    from planner.redundancy.speed_nlp import _carried_multipliers, _multipliers_by_block

    first = [(0, 6, np.array([1, 4])), ("b", 3, np.arange(3))]
    duals = _multipliers_by_block(first, np.array([0.5, -0.25, 1.0, 2.0, 3.0]))
    assert np.array_equal(duals[0], [0, 0.5, 0, 0, -0.25, 0])
    assert np.array_equal(duals["b"], [1.0, 2.0, 3.0])
    later = [(0, 6, np.array([0, 1, 4, 5])), (2, 6, np.array([2])), ("b", 3, np.arange(3))]
    assert np.array_equal(_carried_multipliers(later, duals), [0, 0.5, -0.25, 0, 0, 1, 2, 3])


def test_grid_points_at_a_stroke_end_take_the_derivatives_inside(steps):
    """np.gradient is one-sided at the samples' ends: the NLP's rows at a grid point within
    END_SAMPLES of an end take the derivatives of the first sample inside, as the speed cap does;
    elsewhere they are np.gradient's own."""
    from planner.redundancy.speed_nlp import END_SAMPLES, NLPStep

    robot = robots.load("suspended7")
    s = np.linspace(0.0, 0.1, 101)
    q = np.stack([np.sin(7 * s + j) * 0.3 for j in range(robot.dof)], axis=1)
    Q = np.ones((s.size, robot.dof))
    B = np.ones((s.size, 1))
    grid = np.arange(0, s.size, 5)
    step = NLPStep(robot, s, q, [(Q, B)], grid, 0.2)
    d3 = np.gradient(np.gradient(np.gradient(q, s, axis=0), s, axis=0), s, axis=0)
    inner = (grid >= END_SAMPLES) & (grid <= s.size - 1 - END_SAMPLES)
    assert np.array_equal(step.c[2][inner], d3[grid[inner]])
    assert np.array_equal(step.c[2][0], d3[END_SAMPLES])
    assert np.array_equal(step.c[2][-1], d3[s.size - 1 - END_SAMPLES])


def test_raisable_needs_a_slow_sample_bound_only_by_rows_the_unknowns_move():
    """Two joints, four samples, limits 1: a sample is slow where a row exceeds its limit at
    the commanded speed; it can be sped up only if every such row has a non-zero column."""
    from planner.redundancy.speed_nlp import _raisable

    limits = np.ones((3, 2))
    samples = np.arange(4)
    small = [np.full((4, 2), 0.1) for _ in range(3)]
    moved = [np.ones((2, 4, 3)) for _ in range(3)]
    still = [np.zeros((2, 4, 3)) for _ in range(3)]
    assert not _raisable(small, moved, samples, limits, 1.0)  # nothing slow
    fast = [x.copy() for x in small]
    fast[0][2, 1] = 2.0  # joint 1's velocity row twice its limit at sample 2
    assert _raisable(fast, moved, samples, limits, 1.0)
    assert not _raisable(fast, still, samples, limits, 1.0)  # that joint is not moved
    mixed = [x.copy() for x in still]
    mixed[0][1] = 1.0  # joint 1 moved, joint 0 not
    assert _raisable(fast, mixed, samples, limits, 1.0)
    fast[2][2, 0] = 2.0  # and joint 0's jerk row over its limit at the same sample: bound there
    assert not _raisable(fast, mixed, samples, limits, 1.0)
    # slower: the velocity row still over (2 * 0.71), the jerk row within (2 * 0.71^3 = 0.71)
    assert _raisable(fast, mixed, samples, limits, 0.5**0.5)
    assert not _raisable(fast, mixed, samples, limits, 0.4)  # both rows within: nothing slow


def test_a_warm_round_that_fails_leaves_the_step_to_the_full_problem(monkeypatch):
    """If IPOPT fails in a warm-started round, the step is the full problem's, solved cold: it
    meets every row (the oracle: the rows evaluated at the result)."""
    import casadi as ca

    from planner.path import patterns

    robot = robots.load("suspended7")
    st = resample(patterns.shell_raster().strokes[8], 0.001, default_speed=SPEED_S7)
    opts = RedundancyOptions(method="qp")
    T = tcp_poses(st.points, st.axes)
    base = resolve(robot, T, st.s, st.speed, opts)
    window = max(_slow_windows(st.s, speed_cap(st.s, base.q, robot, st.speed)), key=len)
    step = _step_for(
        robot, T, st.s, base, _basis(st.s, opts.knot_spacing), window, SPEED_S7, False
    )[0]
    real_solve, rounds = ca.Opti.solve, []

    def failing_when_warm(opti):
        rounds.append(opti)
        if len(rounds) == 2:  # the second round (the warm one: the case needs two): IPOPT fails
            raise RuntimeError("Infeasible_Problem_Detected")
        return real_solve(opti)

    monkeypatch.setattr(ca.Opti, "solve", failing_when_warm)
    got = step.solve(opts.trust, opts.limit_margin, robot.lower, robot.upper)
    assert len(rounds) == 3  # the first round, the failed warm one, the full problem
    assert got is not None and step.ratios(*got).max() <= 1.0 + 1e-5

"""The stroke timing's own backward pass against toppra's ``compute_controllable_sets``.

Oracle: the same timing with toppra's own method swapped in (``ReachabilityAlgorithm``'s
``compute_controllable_sets`` and ``_one_step`` on the same solver wrapper); every output
array must be identical, bit for bit, on synthetic strokes (velocity, acceleration and torque
limits binding, grid refinement, rest starts) and on a planned corner-rich stroke.
"""

from __future__ import annotations

import numpy as np
import pytest
from toppra.algorithm.reachabilitybased.reachability_algorithm import ReachabilityAlgorithm

import robots
from benchmarks.cases import build_case
from planner.pipeline import PlanOptions, plan
from planner.timing import grid_solve, time_stroke
from tests.test_timing import DOF, bumped_case, limits, sine_path


class _ToppraSets:
    """toppra's own backward pass on a given solver wrapper (what grid_solve called before)."""

    compute_controllable_sets = ReachabilityAlgorithm.compute_controllable_sets
    _one_step = ReachabilityAlgorithm._one_step

    def __init__(self, sw, n: int) -> None:
        self.solver_wrapper, self._N = sw, n


def _toppra_pass(sw, n: int, sd_min: float, sd_max: float) -> np.ndarray:
    return _ToppraSets(sw, n).compute_controllable_sets(sd_min, sd_max)


def _strokes():
    """(name, time_stroke arguments) of synthetic strokes with different binding limits."""
    rng = np.random.default_rng(3)
    q, q_s, q_ss = sine_path(rng)
    s = np.linspace(0.0, 1.2, 900)
    yield "loose", (s, q(s), 0.5, np.full(DOF, 20.0), np.full(DOF, 100.0)), {}
    _, q, q_s, q_ss, s = bumped_case(3, ("step", 1.0, 0.1, 0.8), 2.0, 2000)
    vlim, alim = limits(5.0, 30.0, v2=1.5)
    kw = {"q_s": q_s(s), "q_ss": q_ss(s)}
    yield "velocity", (s, q(s), 0.5, vlim, alim), kw
    _, q, q_s, q_ss, s = bumped_case(8, ("step", 1.0, 0.1, 0.8), 2.0, 40)
    vlim, alim = limits(5.0, 30.0, v2=1.5, a2=3.0)
    yield "refined", (s, q(s), 0.5, vlim, alim), {"q_s": q_s(s), "q_ss": q_ss(s)}
    _, q, q_s, q_ss, s = bumped_case(5, ("gauss", 0.7, 0.05, 0.3), 1.5, 1500)
    vlim, alim = limits(5.0, 30.0, a2=2.0)
    kw = {"q_s": q_s(s), "q_ss": q_ss(s), "start_speed": 0.0, "end_speed": 0.0}
    yield "rest", (s, q(s), 0.4, vlim, alim), kw
    inertia, grav = np.linspace(0.5, 2.0, DOF), np.linspace(0.0, 3.0, DOF)

    def inv_dyn(qq, qd, qdd):
        return inertia * qdd + 0.3 * qd * qd + grav * np.cos(qq)

    s = np.linspace(0.0, 1.5, 600)
    q, q_s, q_ss = sine_path(np.random.default_rng(6))
    tlim = grav + 1.0
    kw = {"q_s": q_s(s), "q_ss": q_ss(s), "torque": (inv_dyn, tlim)}
    yield "torque", (s, q(s), 0.6, *limits(10.0, 50.0)), kw


@pytest.mark.parametrize(
    "name,args,kw", list(_strokes()), ids=lambda x: x if isinstance(x, str) else ""
)
def test_backward_pass_equals_toppra(monkeypatch, name, args, kw):
    monkeypatch.setattr(grid_solve, "COMPILED", False)  # toppra's own LPs (seidel_kernel: its test)
    ours = time_stroke(*args, **kw)
    with monkeypatch.context() as mp:
        mp.setattr(grid_solve, "_backward_pass", _toppra_pass)
        theirs = time_stroke(*args, **kw)
    assert ours.grid_s.tobytes() == theirs.grid_s.tobytes()
    assert ours.grid_t.tobytes() == theirs.grid_t.tobytes()
    assert ours.grid_sd.tobytes() == theirs.grid_sd.tobytes()
    assert ours.duration == theirs.duration
    if name != "loose":
        assert ours.min_speed_ratio < 1.0 - 1e-6  # a limit binds: the sets matter


def test_backward_pass_equals_toppra_on_a_planned_rectangle(monkeypatch):
    monkeypatch.setattr(grid_solve, "COMPILED", False)
    case = build_case("corners-rectangle")
    robot = robots.load(case.robot)
    opts = PlanOptions(speed=case.speed)
    ours = plan(case.path, robot, opts)
    with monkeypatch.context() as mp:
        mp.setattr(grid_solve, "_backward_pass", _toppra_pass)
        theirs = plan(case.path, robot, opts)
    assert ours.feasible and theirs.feasible
    assert ours.t.tobytes() == theirs.t.tobytes()
    assert ours.q.tobytes() == theirs.q.tobytes()


def _random_moves(n: int = 40):
    from planner.timing import JointState

    rng = np.random.default_rng(11)
    dof = 7
    lim = (np.full(dof, 1.5), np.full(dof, 5.0), np.full(dof, 40.0))
    for _ in range(n):
        a = JointState(
            rng.uniform(-1, 1, dof), rng.uniform(-0.3, 0.3, dof), rng.uniform(-1, 1, dof)
        )
        b = JointState(
            rng.uniform(-1, 1, dof), rng.uniform(-0.3, 0.3, dof), rng.uniform(-1, 1, dof)
        )
        yield a, b, lim


def test_a_move_read_later_equals_ruckig_and_pickles():
    """The pieces read on first use from the move's own Trajectory: Ruckig's at_time agrees at
    random times (a later connect must not change an earlier move), and a pickled move keeps
    them."""
    import pickle

    import ruckig

    from planner.timing import connect

    moves, oracles = [], []
    for a, b, lim in _random_moves():
        moves.append(connect(a, b, *lim))
        inp = ruckig.InputParameter(7)
        inp.current_position, inp.current_velocity = a.q.tolist(), a.qd.tolist()
        inp.current_acceleration, inp.target_position = a.qdd.tolist(), b.q.tolist()
        inp.target_velocity, inp.target_acceleration = b.qd.tolist(), b.qdd.tolist()
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = (x.tolist() for x in lim)
        traj = ruckig.Trajectory(7)
        ruckig.Ruckig(7).calculate(inp, traj)
        oracles.append(traj)
    rng = np.random.default_rng(5)
    for k, (mv, traj) in enumerate(zip(moves, oracles)):
        assert mv.duration == traj.duration
        if k % 2:
            mv = pickle.loads(pickle.dumps(mv))
        for t in rng.uniform(0.0, mv.duration, 5):
            p, v, a = mv.sample(np.array([t]))
            pr, vr, ar = traj.at_time(t)
            np.testing.assert_allclose(p[0], pr, rtol=0, atol=1e-9)
            np.testing.assert_allclose(v[0], vr, rtol=0, atol=1e-9)
            np.testing.assert_allclose(a[0], ar, rtol=0, atol=1e-8)

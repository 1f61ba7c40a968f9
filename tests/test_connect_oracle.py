"""``timing.connect`` against Ruckig's own calculation and against its reference state check.

Oracles: (1) for seeded random moves, with the joint count, the limits and the minimum duration
changing from move to move (connect reuses Ruckig's input object and writes the limits only when
they change), the move's duration equals, bit for bit, that of a fresh Ruckig, InputParameter and
Trajectory built for that move alone, its pieces equal those read from that fresh Trajectory, and
its samples equal Ruckig's own ``at_time``; (2) the one-pass state check ``_states_within`` that
guards connect agrees with the joint-naming reference ``_check_state_in_limits`` (abs and a sign
factor where the fast one has chained comparisons) on random states about the limits, states at
the bound itself among them; (3) limits given as lists, float32, big-endian or strided arrays (the
uncached path) give the same move as float64 arrays (the cached path).
"""

from __future__ import annotations

import numpy as np
import pytest

from planner.timing import JointState, connect
from planner.timing.moves import (
    _STATE_RTOL,
    _Bounds,
    _check_state_in_limits,
    _constant_jerk_pieces,
    _states_within,
)
from robots.errors import InfeasibleError, InputError


def _limits(rng: np.random.Generator, dof: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return rng.uniform(0.5, 2.0, dof), rng.uniform(1.0, 5.0, dof), rng.uniform(5.0, 50.0, dof)


def _inside(rng: np.random.Generator, vmax, amax, jmax) -> JointState:
    """A random state that can be left and entered within the limits (|qd| + qdd^2/2j <= vmax)."""
    dof = len(vmax)
    qdd = rng.uniform(-0.9, 0.9, dof) * np.minimum(amax, np.sqrt(2.0 * jmax * vmax))
    room = vmax - qdd**2 / (2.0 * jmax)
    qd = rng.uniform(-0.9, 0.9, dof) * room
    return JointState(rng.uniform(-2.0, 2.0, dof), qd, qdd)


def _ruckig_alone(start: JointState, goal: JointState, lim, min_duration: float):
    """The move from fresh Ruckig objects built for it alone."""
    import ruckig

    dof = len(start.q)
    inp = ruckig.InputParameter(dof)
    inp.current_position, inp.current_velocity = start.q.tolist(), start.qd.tolist()
    inp.current_acceleration, inp.target_position = start.qdd.tolist(), goal.q.tolist()
    inp.target_velocity, inp.target_acceleration = goal.qd.tolist(), goal.qdd.tolist()
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = (np.asarray(x).tolist() for x in lim)
    if min_duration > 0.0:
        inp.minimum_duration = min_duration
    traj = ruckig.Trajectory(dof)
    result = ruckig.Ruckig(dof).calculate(inp, traj)
    assert result in (ruckig.Result.Working, ruckig.Result.Finished)
    return traj


def test_connect_equals_a_fresh_ruckig_for_random_moves() -> None:
    rng = np.random.default_rng(1717)
    limit_sets = {dof: [_limits(rng, dof) for _ in range(3)] for dof in (3, 6, 7)}
    for k in range(240):
        dof = (7, 6, 7, 3)[k % 4]
        lim = limit_sets[dof][int(rng.integers(3))]
        start, goal = _inside(rng, *lim), _inside(rng, *lim)
        t_min = float(rng.choice([0.0, 0.0, 0.5, 4.0]))
        move = connect(start, goal, *lim, min_duration=t_min)
        traj = _ruckig_alone(start, goal, lim, t_min)
        assert move.duration == traj.duration
        assert move.duration >= t_min
        flat: list[float] = []
        for prof in traj.profiles[0]:
            flat += _constant_jerk_pieces(prof)
        ref = np.array(flat).reshape(dof, 5, 10).transpose(1, 0, 2)
        assert move._pieces.tobytes() == ref.tobytes()
        for t in rng.uniform(0.0, move.duration, 3):
            got = move.sample(np.array(t))
            want = traj.at_time(t)
            for x, y in zip(got, want):
                np.testing.assert_allclose(x, y, rtol=0.0, atol=1e-9)


def _reference_raises(start: JointState, goal: JointState, lists) -> bool:
    try:
        _check_state_in_limits(start, "start", lists, at_start=True)
        _check_state_in_limits(goal, "goal", lists, at_start=False)
    except (InputError, InfeasibleError):
        return True
    return False


def _near_limits(rng: np.random.Generator, vmax, amax, jmax) -> JointState:
    """A state inside the limits but for one joint about them: its rates in [-1.1, 1.1] x their
    limit, or exactly at the bound with its slack, just past it, or at the velocity bound reached
    after (before) the acceleration is ramped out."""
    inside = _inside(rng, vmax, amax, jmax)
    qd, qdd = inside.qd.copy(), inside.qdd.copy()
    j, pick, sign = int(rng.integers(len(vmax))), int(rng.integers(8)), rng.choice([-1.0, 1.0])
    top_v, top_a = vmax[j] * (1.0 + _STATE_RTOL), amax[j] * (1.0 + _STATE_RTOL)
    drive = qdd[j] * abs(qdd[j]) / (2.0 * jmax[j])
    qd[j], qdd[j] = (
        (rng.uniform(-1.1, 1.1) * vmax[j], rng.uniform(-1.1, 1.1) * amax[j]),
        (sign * top_v, 0.0),
        (qd[j], sign * top_a),
        (np.nextafter(sign * top_v, sign * np.inf), qdd[j]),
        (sign * top_v - drive, qdd[j]),
        (sign * top_v + drive, qdd[j]),
        (np.nextafter(sign * top_v - drive, sign * np.inf), qdd[j]),
        (np.nextafter(sign * top_v + drive, sign * np.inf), qdd[j]),
    )[pick]
    return JointState(np.zeros(len(vmax)), qd, qdd)


@pytest.mark.parametrize("dof", [1, 3, 7])
def test_state_check_agrees_with_the_reference(dof: int) -> None:
    rng = np.random.default_rng(40 + dof)
    counts = {True: 0, False: 0}
    for _ in range(1500):
        vmax, amax, jmax = _limits(rng, dof)
        if rng.random() < 0.3:  # equal limits on every joint, as a robot file often has
            vmax, amax, jmax = (np.full(dof, x[0]) for x in (vmax, amax, jmax))
        lists = (vmax.tolist(), amax.tolist(), jmax.tolist())
        start, goal = _near_limits(rng, vmax, amax, jmax), _near_limits(rng, vmax, amax, jmax)
        bad = _reference_raises(start, goal, lists)
        fast = _states_within(
            start.qd.tolist(),
            start.qdd.tolist(),
            goal.qd.tolist(),
            goal.qdd.tolist(),
            _Bounds(vmax, amax, jmax, None),
        )
        assert fast is not bad
        counts[bad] += 1
        if bad:  # connect names the joint (the reference's error), whatever Ruckig would say
            with pytest.raises((InputError, InfeasibleError), match="joint"):
                connect(start, goal, vmax, amax, jmax)
    assert min(counts.values()) > 200, counts  # both outcomes are exercised


def test_limits_in_any_form_give_the_same_move() -> None:
    rng = np.random.default_rng(8)
    lim = _limits(rng, 7)
    start, goal = _inside(rng, *lim), _inside(rng, *lim)
    want = connect(start, goal, *lim)
    forms = [
        tuple(x.tolist() for x in lim),
        tuple(x.astype(">f8") for x in lim),
        tuple(np.repeat(x, 2)[::2] for x in lim),
        tuple(np.asarray(x, dtype=np.float64).reshape(1, 7)[0] for x in lim),
    ]
    for given in forms:
        got = connect(start, goal, *given)
        assert got.duration == want.duration
        assert got._pieces.tobytes() == want._pieces.tobytes()
    lim32 = tuple(x.astype(np.float32) for x in lim)  # the float32 values, widened exactly
    got = connect(start, goal, *lim32)
    assert got.duration == connect(start, goal, *(x.astype(np.float64) for x in lim32)).duration
    assert connect(start, goal, *lim).duration == want.duration  # the cache was not disturbed


def test_connect_fills_every_field_of_its_move() -> None:
    """connect builds its Move without the dataclass __init__ (one dict update for speed): every
    field the dataclass declares is set, and nothing else."""
    from dataclasses import fields

    from planner.timing.moves import Move

    rng = np.random.default_rng(9)
    lim = _limits(rng, 3)
    move = connect(_inside(rng, *lim), _inside(rng, *lim), *lim)
    assert isinstance(move, Move)
    assert set(vars(move)) == {f.name for f in fields(Move)}

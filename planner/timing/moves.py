"""Jerk-limited moves between strokes: time-optimal, synchronised Ruckig trajectories.

In: a start and a goal joint state (q, qd, qdd) and the joint velocity, acceleration and jerk
limits.  Out: a :class:`Move`, piecewise cubic per joint, that ends exactly in the goal state.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from planner.timing.checks import (
    FloatArray,
    _float_array,
    _frozen,
    _positive_limits,
    _scalar,
    _times,
)
from robots.errors import InfeasibleError, InputError

# assumption: relative slack on boundary states at a limit (rounding of the stroke's states).
_STATE_RTOL = 1e-9


@dataclass(frozen=True, eq=False)
class JointState:
    """Joint position (rad), velocity (rad/s) and acceleration (rad/s^2): each (dof,)."""

    q: FloatArray
    qd: FloatArray
    qdd: FloatArray

    def __post_init__(self) -> None:
        q = _frozen(_float_array(self.q, "JointState.q", (None,)))
        object.__setattr__(self, "q", q)
        for name in ("qd", "qdd"):
            arr = _float_array(getattr(self, name), f"JointState.{name}", (len(q),))
            object.__setattr__(self, name, _frozen(arr))


@dataclass(frozen=True, eq=False)
class Move:
    """A Ruckig jerk-limited move: piecewise cubic per joint.

    Attributes
    ----------
    duration
        Move duration (s).
    start, goal
        Joint states at t = 0 and t = duration.
    knots
        (dof, K) start time (s) of each constant-jerk piece; the last piece (jerk 0) starts at
        the end of that joint's profile and carries its final state.
    p, v, a, j
        (dof, K) position, velocity, acceleration at the start of each piece and its jerk.
    """

    duration: float
    start: JointState
    goal: JointState
    knots: FloatArray
    p: FloatArray
    v: FloatArray
    a: FloatArray
    j: FloatArray

    def sample(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Joint position, velocity, acceleration at times ``t`` (s) in [0, duration].

        Returns three arrays of shape ``t.shape + (dof,)``.
        """
        tt = _times(t, self.duration)
        flat = tt.ravel()
        dof = self.knots.shape[0]
        out = np.empty((3, flat.size, dof))
        for d in range(dof):  # few joints; the samples are vectorised
            k = np.clip(
                np.searchsorted(self.knots[d], flat, side="right") - 1, 0, self.knots.shape[1] - 1
            )
            tau = flat - self.knots[d, k]
            p, v, a, j = self.p[d, k], self.v[d, k], self.a[d, k], self.j[d, k]
            out[0, :, d] = p + tau * (v + tau * (a / 2.0 + tau * j / 6.0))
            out[1, :, d] = v + tau * (a + tau * j / 2.0)
            out[2, :, d] = a + tau * j
        shape = tt.shape + (dof,)
        return out[0].reshape(shape), out[1].reshape(shape), out[2].reshape(shape)


def _check_state_in_limits(
    state: JointState,
    name: str,
    vmax: FloatArray,
    amax: FloatArray,
    jmax: FloatArray,
    at_start: bool,
) -> None:
    """Raise unless ``state`` lies within the limits and can be left / entered without overshoot."""
    for field, arr, lim in (("qd", state.qd, vmax), ("qdd", state.qdd, amax)):
        over = np.abs(arr) > lim * (1.0 + _STATE_RTOL)
        if np.any(over):
            j = int(np.argmax(over))
            raise InputError(
                f"joint {j}: |{field}| = {abs(arr[j]):.6g} exceeds its limit {lim[j]:.6g}",
                where=f"{name}.{field}[{j}]",
            )
    # jerk-limited: an acceleration a still drives v by a|a| / (2 jmax) before it is ramped out
    sign = 1.0 if at_start else -1.0
    peak = state.qd + sign * state.qdd * np.abs(state.qdd) / (2.0 * jmax)
    over = np.abs(peak) > vmax * (1.0 + _STATE_RTOL)
    if np.any(over):
        j = int(np.argmax(over))
        when = "after" if at_start else "before"
        raise InfeasibleError(
            f"connect: joint {j} {name} state (qd = {state.qd[j]:.6g}, qdd = "
            f"{state.qdd[j]:.6g}) reaches |qd| = {abs(peak[j]):.6g} > "
            f"velocity limit {vmax[j]:.6g} {when} it with jerk limit "
            f"{jmax[j]:.6g}"
        )


def _checked_ends(start: JointState, goal: JointState) -> int:
    """The number of joints of ``start`` and ``goal`` (which must agree)."""
    if not isinstance(start, JointState) or not isinstance(goal, JointState):
        raise InputError(
            f"expected JointState start and goal, found {type(start).__name__} "
            f"and {type(goal).__name__}",
            where="start/goal",
        )
    dof = len(start.q)
    if len(goal.q) != dof:
        raise InputError(
            f"expected goal with {dof} joints like start, found {len(goal.q)}", where="goal.q"
        )
    return dof


def _ruckig_input(
    ruckig: Any,
    start: JointState,
    goal: JointState,
    limits: tuple[FloatArray, FloatArray, FloatArray],
    t_min: float,
) -> Any:
    """Ruckig's input parameters for the move from ``start`` to ``goal``."""
    vmax, amax, jmax = limits
    inp = ruckig.InputParameter(len(start.q))
    inp.current_position, inp.current_velocity, inp.current_acceleration = (
        start.q.tolist(),
        start.qd.tolist(),
        start.qdd.tolist(),
    )
    inp.target_position, inp.target_velocity, inp.target_acceleration = (
        goal.q.tolist(),
        goal.qd.tolist(),
        goal.qdd.tolist(),
    )
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = (
        vmax.tolist(),
        amax.tolist(),
        jmax.tolist(),
    )
    if t_min > 0.0:
        inp.minimum_duration = t_min
    return inp


def _calculate(ruckig: Any, inp: Any, dof: int) -> Any:
    """Ruckig's offline trajectory for ``inp``, or an error saying why there is none."""
    traj = ruckig.Trajectory(dof)
    try:
        result = ruckig.Ruckig(dof).calculate(inp, traj)
    except ruckig.RuckigError as exc:
        raise InfeasibleError(f"connect: Ruckig found no trajectory: {_summary(exc)}") from None
    if result == ruckig.Result.ErrorInvalidInput:
        raise InputError("Ruckig rejected the input (limits or states)", where="connect")
    if result not in (ruckig.Result.Working, ruckig.Result.Finished):
        raise InfeasibleError(f"connect: Ruckig found no trajectory ({result})")
    return traj


def _summary(exc: Exception) -> str:
    """Ruckig's error as one line: its first message (it may dump the whole input after it)."""
    lines = [ln.replace("[ruckig]", "").strip() for ln in str(exc).splitlines()]
    first = next((ln for ln in lines if ln), type(exc).__name__)
    return first if len(first) <= 200 else first[:200] + "..."


def _constant_jerk_pieces(prof: Any) -> list[tuple[float, float, float, float, float]]:
    """Rows (t0, p, v, a, j) of one joint's profile, padded to 10 rows."""
    # pieces of constant jerk: the brake pre-trajectory (only if a state was at a limit;
    # Ruckig's own at_time ignores the "accel" post-trajectory, and so does this), the 7
    # phases, then a zero-jerk hold on the final state (covers rounding at t = duration)
    pieces = [
        (prof.brake.p[m], prof.brake.v[m], prof.brake.a[m], prof.brake.j[m], prof.brake.t[m])
        for m in range(2)
        if prof.brake.t[m] > 0.0
    ]
    pieces += [(prof.p[m], prof.v[m], prof.a[m], prof.j[m], prof.t[m]) for m in range(7)]
    rows = []
    t0 = 0.0
    for pp, vv, aa, jj, tt in pieces:
        rows.append((t0, pp, vv, aa, jj))
        t0 += tt
    rows.append((t0, prof.pf, prof.vf, prof.af, 0.0))
    rows += [rows[-1]] * (10 - len(rows))  # equal knots: searchsorted picks the last copy
    return rows


def connect(
    start: JointState,
    goal: JointState,
    velocity_limit: ArrayLike,
    acceleration_limit: ArrayLike,
    jerk_limit: ArrayLike,
    *,
    min_duration: float = 0.0,
) -> Move:
    """Time-optimal, jerk-limited, synchronised move from ``start`` to ``goal`` (Ruckig, offline).

    Parameters
    ----------
    start, goal
        Joint states (q in rad, qd in rad/s, qdd in rad/s^2); the move ends exactly in the
        goal's velocity and acceleration, so it joins a stroke without a step.
    velocity_limit, acceleration_limit, jerk_limit
        (dof,) symmetric limits (rad/s, rad/s^2, rad/s^3), > 0.
    min_duration
        Lower bound on the duration (s), >= 0.

    Returns
    -------
    Move

    Raises
    ------
    InputError
        Bad arguments, or a start / goal velocity or acceleration above its limit (the message
        names the joint).
    InfeasibleError
        A boundary state whose acceleration must overshoot the velocity limit, or Ruckig
        finds no trajectory.
    """
    import ruckig

    dof = _checked_ends(start, goal)
    vmax = _positive_limits(velocity_limit, "velocity_limit", dof)
    amax = _positive_limits(acceleration_limit, "acceleration_limit", dof)
    jmax = _positive_limits(jerk_limit, "jerk_limit", dof)
    t_min = _scalar(min_duration, "min_duration", strict=False)
    _check_state_in_limits(start, "start", vmax, amax, jmax, at_start=True)
    _check_state_in_limits(goal, "goal", vmax, amax, jmax, at_start=False)

    inp = _ruckig_input(ruckig, start, goal, (vmax, amax, jmax), t_min)
    traj = _calculate(ruckig, inp, dof)
    duration = float(traj.duration)
    knots, p, v, a, j = (np.zeros((dof, 10)) for _ in range(5))
    for d, prof in enumerate(traj.profiles[0]):
        knots[d], p[d], v[d], a[d], j[d] = np.array(_constant_jerk_pieces(prof)).T
    return Move(duration, start, goal, *(_frozen(x) for x in (knots, p, v, a, j)))

"""Jerk-limited moves between strokes: time-optimal, synchronised Ruckig trajectories.

In: a start and a goal joint state (q, qd, qdd) and the joint velocity, acceleration and jerk
limits.  Out: a :class:`Move`, piecewise cubic per joint, that ends exactly in the goal state.
"""

from __future__ import annotations

from dataclasses import dataclass
from dataclasses import field as _field
from functools import cached_property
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
    trajectory
        Ruckig's ``Trajectory`` of this move (its own object), from which the pieces below are
        read on first use (reading them costs more than Ruckig's calculation); None once they
        are read, or after pickling.
    knots
        (dof, K) start time (s) of each constant-jerk piece; the last piece (jerk 0) starts at
        the end of that joint's profile and carries its final state.
    p, v, a, j
        (dof, K) position, velocity, acceleration at the start of each piece and its jerk.
    """

    duration: float
    start: JointState
    goal: JointState
    trajectory: Any = _field(default=None, repr=False)

    @cached_property
    def _pieces(self) -> FloatArray:
        """(5, dof, 10) read-only: knots, p, v, a, j (see the class docstring)."""
        traj = self.trajectory
        # one flat list, one read-only array; its five (dof, 10) planes are the Move's fields
        flat: list[float] = []
        for prof in traj.profiles[0]:
            flat += _constant_jerk_pieces(prof)
        rows = np.array(flat).reshape(len(self.start.q), 5, 10).transpose(1, 0, 2)
        rows.flags.writeable = False
        object.__setattr__(self, "trajectory", None)  # the pieces hold all of it now
        return rows

    @property
    def knots(self) -> FloatArray:
        return self._pieces[0]

    @property
    def p(self) -> FloatArray:
        return self._pieces[1]

    @property
    def v(self) -> FloatArray:
        return self._pieces[2]

    @property
    def a(self) -> FloatArray:
        return self._pieces[3]

    @property
    def j(self) -> FloatArray:
        return self._pieces[4]

    def __getstate__(self) -> dict[str, Any]:
        """Pickled with its pieces read (Ruckig's Trajectory cannot be pickled)."""
        _ = self._pieces
        return dict(self.__dict__)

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
    limits: tuple[list[float], list[float], list[float]],
    at_start: bool,
) -> None:
    """Raise unless ``state`` lies within the limits and can be left / entered without overshoot.

    ``limits``: velocity, acceleration and jerk limits as Python lists (a handful of joints:
    float comparisons, the same float64 arithmetic as arrays, without per-call array overhead).
    """
    vmax, amax, jmax = limits
    qd, qdd = state.qd.tolist(), state.qdd.tolist()
    for field, arr, lim in (("qd", qd, vmax), ("qdd", qdd, amax)):
        for j, (x, top) in enumerate(zip(arr, lim)):
            if abs(x) > top * (1.0 + _STATE_RTOL):
                raise InputError(
                    f"joint {j}: |{field}| = {abs(x):.6g} exceeds its limit {top:.6g}",
                    where=f"{name}.{field}[{j}]",
                )
    # jerk-limited: an acceleration a still drives v by a|a| / (2 jmax) before it is ramped out
    sign = 1.0 if at_start else -1.0
    for j, (v, a, vm, jm) in enumerate(zip(qd, qdd, vmax, jmax)):
        peak = v + sign * a * abs(a) / (2.0 * jm)
        if abs(peak) > vm * (1.0 + _STATE_RTOL):
            when = "after" if at_start else "before"
            raise InfeasibleError(
                f"connect: joint {j} {name} state (qd = {v:.6g}, qdd = "
                f"{a:.6g}) reaches |qd| = {abs(peak):.6g} > "
                f"velocity limit {vm:.6g} {when} it with jerk limit "
                f"{jm:.6g}"
            )


class _Bounds:
    """What :func:`_states_within` compares with, computed once per set of limits (Python
    floats): the |qd| and |qdd| bounds with their slack, laid out as the stacked states
    (start qd, start qdd, goal qd, goal qdd); per joint of both ends the velocity bound, the
    jerk denominator 2 jmax and the sign (+1 at the start, -1 at the goal) of the acceleration's
    drive on the velocity."""

    def __init__(self, vmax: FloatArray, amax: FloatArray, jmax: FloatArray, key: Any) -> None:
        v_top = [x * (1.0 + _STATE_RTOL) for x in vmax.tolist()]
        a_top = [x * (1.0 + _STATE_RTOL) for x in amax.tolist()]
        twice_j = [2.0 * x for x in jmax.tolist()]
        self.top = v_top + a_top + v_top + a_top
        self.drive = list(
            zip(v_top + v_top, twice_j + twice_j, [1.0] * len(v_top) + [-1.0] * len(v_top))
        )
        self.key = key  # the limits' bytes (None: not cached)


def _states_within(start: JointState, goal: JointState, bounds: _Bounds) -> bool:
    """Whether both states pass :func:`_check_state_in_limits`: the same float64 comparisons,
    in one pass over both ends (that function then names the joint when one fails)."""
    qd, qdd = start.qd.tolist() + goal.qd.tolist(), start.qdd.tolist() + goal.qdd.tolist()
    n = len(qd) // 2
    stacked = qd[:n] + qdd[:n] + qd[n:] + qdd[n:]
    for x, top in zip(stacked, bounds.top):
        if abs(x) > top:
            return False
    for v, a, (v_top, twice_j, sign) in zip(qd, qdd, bounds.drive):
        if abs(v + sign * a * abs(a) / twice_j) > v_top:
            return False
    return True


_FLOAT64 = np.dtype(np.float64)

#: Limits validated before, by their bytes (every move of a plan has the same robot's limits):
#: the checked arrays, their Python lists and their _Bounds.  Bounded: cleared when it grows
#: past a few robots.
_LIMITS_SEEN: dict[bytes, tuple[tuple, tuple, _Bounds]] = {}


def _checked_limits(velocity: ArrayLike, acceleration: ArrayLike, jerk: ArrayLike, dof: int):
    """The three limit vectors checked (> 0, finite, (dof,)) and as lists; cached by value."""
    given = (velocity, acceleration, jerk)
    key = None
    f8, shape = _FLOAT64, (dof,)
    if (
        type(velocity) is np.ndarray
        and type(acceleration) is np.ndarray
        and type(jerk) is np.ndarray
        and velocity.dtype == f8
        and acceleration.dtype == f8
        and jerk.dtype == f8
        and velocity.shape == shape
        and acceleration.shape == shape
        and jerk.shape == shape
    ):
        key = velocity.tobytes() + acceleration.tobytes() + jerk.tobytes()
        hit = _LIMITS_SEEN.get(key)
        if hit is not None:
            return hit
    names = ("velocity_limit", "acceleration_limit", "jerk_limit")
    arrays = tuple(_frozen(_positive_limits(x, n, dof)) for x, n in zip(given, names))
    out = (arrays, tuple(x.tolist() for x in arrays), _Bounds(*arrays, key))
    if key is not None:
        if len(_LIMITS_SEEN) >= 16:
            _LIMITS_SEEN.clear()
        _LIMITS_SEEN[key] = out
    return out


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


#: Ruckig objects per joint count, reused by every move (their construction and the input's
#: allocation cost more than a small move's calculation): (Ruckig, InputParameter, Trajectory).
_RUCKIG_CACHE: dict[int, tuple[Any, Any, Any]] = {}


def _ruckig_objects(ruckig: Any, dof: int) -> tuple[Any, Any, Any]:
    """The reused (Ruckig, InputParameter, Trajectory) of ``dof`` joints."""
    objs = _RUCKIG_CACHE.get(dof)
    if objs is None:
        objs = (ruckig.Ruckig(dof), ruckig.InputParameter(dof), ruckig.Trajectory(dof))
        _RUCKIG_CACHE[dof] = objs
    return objs


def _ruckig_input(
    ruckig: Any,
    start: JointState,
    goal: JointState,
    limits: tuple[FloatArray, FloatArray, FloatArray],
    t_min: float,
    inp: Any = None,
    key: bytes | None = None,
) -> Any:
    """Ruckig's input parameters for the move from ``start`` to ``goal`` (written into ``inp``
    when given, every field set, so nothing of an earlier move remains; the limits are not
    written again when ``key``, their bytes, is the one last written into this ``inp``)."""
    vmax, amax, jmax = limits
    if inp is None:
        inp, key = ruckig.InputParameter(len(start.q)), None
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
    if key is None or _LIMITS_WRITTEN.get(id(inp)) != key:
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = (
            vmax.tolist(),
            amax.tolist(),
            jmax.tolist(),
        )
        if key is not None:
            _LIMITS_WRITTEN[id(inp)] = key
    inp.minimum_duration = t_min if t_min > 0.0 else None
    return inp


#: The limits' bytes last written into each reused InputParameter (by id; the reused objects of
#: _RUCKIG_CACHE live as long as the module).
_LIMITS_WRITTEN: dict[int, bytes | None] = {}


def _calculate(ruckig: Any, inp: Any, dof: int, objs: tuple[Any, Any, Any] | None = None) -> Any:
    """Ruckig's offline trajectory for ``inp``, or an error saying why there is none (in the
    reused Ruckig and Trajectory of ``objs`` when given)."""
    otg, _, traj = objs if objs is not None else (ruckig.Ruckig(dof), None, ruckig.Trajectory(dof))
    try:
        result = otg.calculate(inp, traj)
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


def _constant_jerk_pieces(prof: Any) -> list[float]:
    """One joint's profile as 50 numbers: t0, p, v, a, j of each constant-jerk piece, 10 each
    (padded by repeating the final state)."""
    # pieces of constant jerk: the brake pre-trajectory (only if a state was at a limit;
    # Ruckig's own at_time ignores the "accel" post-trajectory, and so does this), the 7
    # phases, then a zero-jerk hold on the final state (covers rounding at t = duration).
    # Every attribute of a Ruckig profile is a fresh Python list: each is read once.
    brake = prof.brake
    bt = brake.t
    if bt[0] > 0.0 or bt[1] > 0.0:
        keep = [m for m in range(2) if bt[m] > 0.0]
        bp, bv, ba, bj = brake.p, brake.v, brake.a, brake.j
        dur = [bt[m] for m in keep] + prof.t[:7]
        p = [bp[m] for m in keep] + prof.p[:7]
        v = [bv[m] for m in keep] + prof.v[:7]
        a = [ba[m] for m in keep] + prof.a[:7]
        j = [bj[m] for m in keep] + prof.j[:7]
    else:
        dur, p, v, a, j = prof.t[:7], prof.p[:7], prof.v[:7], prof.a[:7], prof.j[:7]
    t0 = [0.0]
    for tt in dur:  # the start of each piece, summed in order
        t0.append(t0[-1] + tt)
    pad = 10 - len(t0)  # equal knots: searchsorted picks the last copy
    end = t0[-1]
    pf, vf, af = prof.pf, prof.vf, prof.af
    return (
        t0
        + [end] * pad
        + p
        + [pf] * (pad + 1)
        + v
        + [vf] * (pad + 1)
        + a
        + [af] * (pad + 1)
        + j
        + [0.0] * (pad + 1)
    )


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
    limits, lists, bounds = _checked_limits(velocity_limit, acceleration_limit, jerk_limit, dof)
    t_min = 0.0 if min_duration.__class__ is float and min_duration == 0.0 else None
    if t_min is None:
        t_min = _scalar(min_duration, "min_duration", strict=False)
    if not _states_within(start, goal, bounds):  # which joint, and why (raises)
        _check_state_in_limits(start, "start", lists, at_start=True)
        _check_state_in_limits(goal, "goal", lists, at_start=False)
    otg, inp, _ = _ruckig_objects(ruckig, dof)
    inp = _ruckig_input(ruckig, start, goal, limits, t_min, inp, bounds.key)
    traj = _calculate(ruckig, inp, dof, (otg, inp, ruckig.Trajectory(dof)))
    return Move(float(traj.duration), start, goal, traj)

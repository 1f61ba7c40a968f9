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
    floats): per joint the velocity bound with its slack and its negative, the same for the
    acceleration, and the jerk denominator 2 jmax of the acceleration's drive on the velocity."""

    def __init__(self, vmax: FloatArray, amax: FloatArray, jmax: FloatArray, key: Any) -> None:
        v_top = [x * (1.0 + _STATE_RTOL) for x in vmax.tolist()]
        a_top = [x * (1.0 + _STATE_RTOL) for x in amax.tolist()]
        twice_j = [2.0 * x for x in jmax.tolist()]
        self.per_joint = [(v, -v, a, -a, j) for v, a, j in zip(v_top, a_top, twice_j)]
        self.key = key  # the limits' bytes (None: not cached)


def _states_within(
    s_qd: list[float], s_qdd: list[float], g_qd: list[float], g_qdd: list[float], bounds: _Bounds
) -> bool:
    """Whether the start (``s_``) and goal (``g_``) rates pass :func:`_check_state_in_limits`:
    the same float64 comparisons, one pass over the joints (that function then names the joint
    when one fails).  For finite x and t > 0, ``-t <= x <= t`` is ``not abs(x) > t``; at the goal
    ``v - a|a| / 2j`` is, bit for bit, ``v + (-1.0 * a)|a| / 2j``."""
    for v0, a0, v1, a1, (vt, neg_vt, at, neg_at, twice_j) in zip(
        s_qd, s_qdd, g_qd, g_qdd, bounds.per_joint
    ):
        if not (
            neg_vt <= v0 <= vt
            and neg_vt <= v1 <= vt
            and neg_at <= a0 <= at
            and neg_at <= a1 <= at
            and neg_vt <= v0 + a0 * abs(a0) / twice_j <= vt
            and neg_vt <= v1 - a1 * abs(a1) / twice_j <= vt
        ):
            return False
    return True


_FLOAT64 = np.dtype(np.float64)

#: Limits validated before, by their bytes (every move of a plan has the same robot's limits):
#: the checked arrays' Python lists and their _Bounds.  Bounded: cleared when it grows past a
#: few robots.
_LIMITS_SEEN: dict[bytes, tuple[tuple[list[float], ...], _Bounds]] = {}


def _checked_limits(
    velocity: ArrayLike, acceleration: ArrayLike, jerk: ArrayLike, dof: int
) -> tuple[tuple[list[float], ...], _Bounds]:
    """The three limit vectors checked (> 0, finite, (dof,)) as lists, and their bounds; cached
    by value (the fast path: float64 arrays of shape (dof,), whose bytes are the key)."""
    f8, shape = _FLOAT64, (dof,)
    key = None
    if (
        velocity.__class__ is np.ndarray
        and acceleration.__class__ is np.ndarray
        and jerk.__class__ is np.ndarray
        and velocity.dtype is f8  # the native float64 dtype is one object; others: slow path
        and acceleration.dtype is f8
        and jerk.dtype is f8
        and velocity.shape == shape
        and acceleration.shape == shape
        and jerk.shape == shape
    ):
        key = velocity.tobytes() + acceleration.tobytes() + jerk.tobytes()
        hit = _LIMITS_SEEN.get(key)
        if hit is not None:
            return hit
    names = ("velocity_limit", "acceleration_limit", "jerk_limit")
    given = (velocity, acceleration, jerk)
    arrays = tuple(_frozen(_positive_limits(x, n, dof)) for x, n in zip(given, names))
    out = (tuple(x.tolist() for x in arrays), _Bounds(*arrays, key))
    if key is not None:
        if len(_LIMITS_SEEN) >= 16:
            _LIMITS_SEEN.clear()
        _LIMITS_SEEN[key] = out
    return out


def _checked_ends(start: JointState, goal: JointState) -> int:
    """The number of joints of ``start`` and ``goal`` (which must agree)."""
    if start.__class__ is not JointState or goal.__class__ is not JointState:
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


class _RuckigSlot:
    """Ruckig's objects for one joint count, reused by every move (their construction and the
    input's allocation cost more than a small move's calculation), and what a call compares
    with, looked up once: the Trajectory class, the results that mean success, the invalid-input
    result, Ruckig's error type, and the key (limits' bytes) last written into ``inp``."""

    __slots__ = ("otg", "inp", "trajectory", "ok", "invalid", "error", "key")

    def __init__(self, ruckig: Any, dof: int) -> None:
        self.otg, self.inp = ruckig.Ruckig(dof), ruckig.InputParameter(dof)
        self.trajectory = ruckig.Trajectory
        self.ok = (ruckig.Result.Working, ruckig.Result.Finished)
        self.invalid = ruckig.Result.ErrorInvalidInput
        self.error = ruckig.RuckigError
        self.key: bytes | None = None


#: The reused Ruckig objects, by joint count.
_RUCKIG_SLOTS: dict[int, _RuckigSlot] = {}


def _ruckig_slot(dof: int) -> _RuckigSlot:
    """The reused :class:`_RuckigSlot` of ``dof`` joints (ruckig imported on first use)."""
    slot = _RUCKIG_SLOTS.get(dof)
    if slot is None:
        import ruckig

        slot = _RUCKIG_SLOTS[dof] = _RuckigSlot(ruckig, dof)
    return slot


def _calculate(slot: _RuckigSlot, dof: int) -> Any:
    """Ruckig's offline trajectory for the slot's input (a fresh Trajectory: the move keeps
    it), or an error saying why there is none."""
    traj = slot.trajectory(dof)
    try:
        result = slot.otg.calculate(slot.inp, traj)
    except slot.error as exc:
        raise InfeasibleError(f"connect: Ruckig found no trajectory: {_summary(exc)}") from None
    if result not in slot.ok:
        if result == slot.invalid:
            raise InputError("Ruckig rejected the input (limits or states)", where="connect")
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
    dof = _checked_ends(start, goal)
    lists, bounds = _checked_limits(velocity_limit, acceleration_limit, jerk_limit, dof)
    t_min = 0.0 if min_duration.__class__ is float and min_duration == 0.0 else None
    if t_min is None:
        t_min = _scalar(min_duration, "min_duration", strict=False)
    # each array to a list once: for the check and for Ruckig (lists are its fastest input)
    s_qd, s_qdd, g_qd, g_qdd = (
        start.qd.tolist(),
        start.qdd.tolist(),
        goal.qd.tolist(),
        goal.qdd.tolist(),
    )
    if not _states_within(s_qd, s_qdd, g_qd, g_qdd, bounds):  # which joint, and why (raises)
        _check_state_in_limits(start, "start", lists, at_start=True)
        _check_state_in_limits(goal, "goal", lists, at_start=False)
    slot = _RUCKIG_SLOTS.get(dof) or _ruckig_slot(dof)
    inp = slot.inp  # every field written, so nothing of an earlier move remains
    inp.current_position, inp.current_velocity, inp.current_acceleration = (
        start.q.tolist(),
        s_qd,
        s_qdd,
    )
    inp.target_position, inp.target_velocity, inp.target_acceleration = (
        goal.q.tolist(),
        g_qd,
        g_qdd,
    )
    key = bounds.key
    if key is None or slot.key != key:  # the limits, unless these are the ones last written
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = lists
        slot.key = key
    inp.minimum_duration = t_min if t_min > 0.0 else None
    traj = _calculate(slot, dof)
    move = _new_move(Move)
    move.__dict__.update(duration=float(traj.duration), start=start, goal=goal, trajectory=traj)
    return move


#: A Move without its dataclass __init__ (which sets the four fields one frozen setattr at a
#: time): :func:`connect` fills its __dict__ with the same four fields at once.
_new_move = object.__new__

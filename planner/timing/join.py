"""Timing and joining: every stroke timed (TOPP-RA, then jerk-limited), Ruckig moves between.

In: the strokes' joint paths (:class:`StrokeJoints`: distinct arc lengths, joint values, the
pieces between stop corners and their commanded speeds), the robot's joint limits, the home
configuration and, in a cell with obstacles, the backed-off via configurations.  Out: one
:class:`JoinedTrajectory` sampled at the controller rate, with a :class:`TimedStroke` per stroke
(time span, commanded speed, lowest speed ratio, slow sections).  Nothing given is changed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.interpolate import CubicSpline

from planner.timing.checks import FloatArray
from planner.timing.jerk_law import PathDerivative, _constant_speed, _smooth_time_law
from planner.timing.moves import JointState, Move, connect
from planner.timing.piece_cache import TimedPieces, piece_key
from planner.timing.rest_law import RestLaw, rest_law
from planner.timing.segments import Segment, concatenate, stroke_segment
from planner.timing.stroke import time_stroke
from planner.timing.stroke_timing import StrokeTiming
from robots.errors import InfeasibleError, InputError

#: Largest number of output samples (about 11 h at 250 Hz). assumption: guards memory.
MAX_OUTPUT_SAMPLES = 10_000_000
#: Share of the limits TOPP-RA leaves unused (its grid check tolerance is 1e-4). assumption.
STROKE_LIMIT_MARGIN = 2e-3
#: Largest share of a joint's velocity limit at a flying stroke start or end. assumption: 0.95.
BOUNDARY_HEADROOM = 0.95

#: Start and end via configurations (rad or m) of every stroke, None where there is none.
Vias = Sequence[tuple[FloatArray | None, FloatArray | None]]


@dataclass(frozen=True, eq=False)
class JointLimits:
    """The robot's joint limits and names.

    Attributes
    ----------
    velocity, acceleration, jerk
        (dof,) symmetric limits (rad/s, rad/s^2, rad/s^3; m/s, m/s^2, m/s^3 for a rail).
    joint_names
        Names of the joints, in robot order (they name the joint of a slow section).
    """

    velocity: FloatArray
    acceleration: FloatArray
    jerk: FloatArray
    joint_names: tuple[str, ...]


@dataclass(frozen=True, eq=False)
class StrokeJoints:
    """One stroke's joint path as the timing stage takes it.

    Attributes
    ----------
    s
        (N,) distinct arc lengths of the stroke's samples (m), increasing.
    q
        (N, dof) joint values there (rad or m).
    pieces
        Index ranges ``[a, b)`` into ``s`` of the pieces between stop corners (one piece without
        stop corners).
    speeds
        Commanded TCP speed of every piece (m/s).
    """

    s: FloatArray
    q: FloatArray
    pieces: tuple[tuple[int, int], ...]
    speeds: tuple[float, ...]


@dataclass(frozen=True)
class TimedStroke:
    """The timing stage's outcome for one stroke.

    Attributes
    ----------
    t_start, t_end
        Time span of the stroke in the joined trajectory (s).
    speed
        Commanded TCP speed (m/s) of the stroke's last piece.
    min_speed_ratio
        Lowest path speed / commanded speed over the stroke (-).
    slow_sections
        Report entries of the sections below 99 % of the commanded speed (mm, joint name, limit).
    stops
        Report entries of the stops at stop corners (mm): where the gun slows to rest and
        where it is back at its cruise speed (not counted as slow).
    """

    t_start: float
    t_end: float
    speed: float
    min_speed_ratio: float
    slow_sections: list[dict]
    stops: list[dict] = field(default_factory=list)


@dataclass(frozen=True, eq=False)
class JoinedTrajectory:
    """Joint references at the controller rate: t (K,) s; q, qd, qdd (K, dof); one
    :class:`TimedStroke` per stroke."""

    t: FloatArray
    q: FloatArray
    qd: FloatArray
    qdd: FloatArray
    strokes: tuple[TimedStroke, ...]


@dataclass(frozen=True, eq=False)
class _Piece:
    """A piece of a stroke between stop corners, with what TOPP-RA needs to time it.

    ``s`` (m) starts at 0; ``q_s``, ``q_ss`` are the joint spline's derivatives at ``s``;
    ``first`` / ``last``: the piece starts / ends the stroke (a flying end), else it rests there.
    """

    s: FloatArray
    q: FloatArray
    speed: float
    q_s: FloatArray
    q_ss: FloatArray
    first: bool
    last: bool
    velocity_limit: FloatArray
    acceleration_limit: FloatArray

    def time(self, start_speed: float | None, end_speed: float | None) -> StrokeTiming:
        """TOPP-RA time law of the piece with these end speeds (m/s, None = largest feasible)."""
        return time_stroke(
            self.s,
            self.q,
            self.speed,
            self.velocity_limit,
            self.acceleration_limit,
            q_s=self.q_s,
            q_ss=self.q_ss,
            start_speed=start_speed,
            end_speed=end_speed,
        )


def _joint_spline(s: np.ndarray, q: np.ndarray) -> CubicSpline:
    return CubicSpline(s, q, axis=0, bc_type="not-a-knot" if s.size > 3 else "natural")


def _inside(state: JointState, vlim: np.ndarray, alim: np.ndarray) -> JointState:
    """A stroke boundary state strictly inside the limits for Ruckig.

    TOPP-RA's profile may touch a limit exactly at a stroke end; Ruckig refuses a target *at*
    the limit after rounding, so the state is pulled inside by 1e-9 relative (a velocity step of
    ~1e-9 rad/s at the junction).
    """
    k = 1.0 - 1e-9
    return JointState(
        state.q, np.clip(state.qd, -k * vlim, k * vlim), np.clip(state.qdd, -k * alim, k * alim)
    )


def _move(prev: JointState, goal: JointState, limits: JointLimits) -> Move:
    """Ruckig move from ``prev`` (pulled inside the limits) to ``goal``."""
    vlim, alim, jlim = limits.velocity, limits.acceleration, limits.jerk
    return connect(_inside(prev, vlim, alim), goal, vlim, alim, jlim)


def _boundary_cap(piece: _Piece, k: int, limits: JointLimits) -> float:
    """Largest path speed (m/s) at sample ``k`` (0: the start, -1: the end) of a flying end that
    Ruckig can arrive at (leave from): :func:`_boundary_limit`'s speed."""
    return _boundary_limit(piece, k, limits)[0]


def _boundary_limit(piece: _Piece, k: int, limits: JointLimits) -> tuple[float, int, str]:
    """Largest path speed (m/s) at sample ``k`` (0: the start, -1: the end) of a flying end that
    Ruckig can arrive at (leave from), the joint and the limit ("velocity", "acceleration") that
    set it.

    At a constant path speed c the joints there have qd = q_s c and qdd = q_ss c^2; each is
    held to BOUNDARY_HEADROOM of its limit, and so is the velocity that acceleration still
    drives the joint to before the jerk limit ramps it out: qd + qdd |qdd| / (2 jmax) after the
    end (the move leaves with qdd), qd - qdd |qdd| / (2 jmax) before the start (the move arrives
    with it): the move's own precondition (:func:`planner.timing.moves.connect`).
    """
    vlim, alim, jlim = limits.velocity, limits.acceleration, limits.jerk
    qs, qss = piece.q_s[k], piece.q_ss[k]
    vel = BOUNDARY_HEADROOM * vlim / np.maximum(np.abs(qs), 1e-12)
    acc = np.sqrt(BOUNDARY_HEADROOM * alim / np.maximum(np.abs(qss), 1e-12))
    best = min((float(vel[j]), j, "velocity") for j in range(vel.size))
    best = min(best, min((float(acc[j]), j, "acceleration") for j in range(acc.size)))
    # f(c) = q_s c + sign q_ss |q_ss| c^4 / (2 jmax): the cap is the first c > 0 where some
    # joint's |f| reaches the head-room (f is continuous from f(0) = 0: every c' below it keeps
    # the head-room too)
    sign = 1.0 if k == -1 or k == len(piece.s) - 1 else -1.0
    quartic = sign * qss * np.abs(qss) / (2.0 * jlim)
    for j, (a, b, top) in enumerate(zip(qs, quartic, BOUNDARY_HEADROOM * vlim)):
        for rhs in (top, -top):
            roots = np.roots([b, 0.0, 0.0, a, -rhs]) if b != 0.0 else np.roots([a, -rhs])
            real = roots.real[(np.abs(roots.imag) <= 1e-9 * np.abs(roots)) & (roots.real > 0)]
            if real.size and real.min() < best[0]:
                best = (float(real.min()), j, "velocity")
    return best


def _topp_timing(piece: _Piece, limits: JointLimits) -> StrokeTiming:
    """TOPP-RA time law of a piece, its flying ends held to the head-room Ruckig needs."""
    first, last = piece.first, piece.last
    # TOPP-RA finds the largest feasible flying speed at an open end (None) ...
    timing = piece.time(None if first else 0.0, None if last else 0.0)
    # ... then the ends are held to the head-room Ruckig needs (or brought to rest)
    want_start = min(timing.start_speed, _boundary_cap(piece, 0, limits)) if first else 0.0
    want_end = min(timing.end_speed, _boundary_cap(piece, -1, limits)) if last else 0.0
    if want_start < timing.start_speed or want_end < timing.end_speed:
        try:
            timing = piece.time(want_start, want_end)
        except InfeasibleError:
            timing = piece.time(0.0, 0.0)
    return timing


def _jerk_limited_timing(
    piece: _Piece,
    timing: StrokeTiming,
    spline: CubicSpline,
    derivatives: tuple[PathDerivative, PathDerivative],
    limits: JointLimits,
    rate_hz: float,
) -> StrokeTiming:
    """The smoothed (jerk-limited) law of ``timing``, entering and leaving slower if need be."""
    d1, d2 = derivatives
    vlim, alim, jlim = limits.velocity, limits.acceleration, limits.jerk
    s, first, last = piece.s, piece.first, piece.last
    smooth = _smooth_time_law(timing, s, spline, d1, d2, vlim, alim, jlim, rate_hz)
    for _retry in range(4):
        if (
            smooth is not timing
            or _constant_speed(timing)
            or timing.start_speed <= 0.0
            or timing.end_speed <= 0.0
        ):
            break
        # no jerk-limited law with these flying ends: enter and leave the stroke slower
        try:
            timing = piece.time(
                0.8 * timing.start_speed if first else 0.0,
                0.8 * timing.end_speed if last else 0.0,
            )
        except InfeasibleError:
            break
        smooth = _smooth_time_law(timing, s, spline, d1, d2, vlim, alim, jlim, rate_hz)
    return smooth


def _piece_timing(
    piece: _Piece,
    spline: CubicSpline,
    derivatives: tuple[PathDerivative, PathDerivative],
    limits: JointLimits,
    rate_hz: float,
) -> StrokeTiming:
    """The time law of a piece: stop and go (:func:`rest_law`) when it rests at a stop corner,
    else TOPP-RA made jerk-limited (also the fallback when no stop-and-go law keeps the limits)."""
    d1, d2 = derivatives
    if not (piece.first and piece.last):  # a stop corner: rest, then go (jerk-limited ramps)
        # only a flying end (the stroke's own start or end) is held to what a move can take
        caps = [
            _boundary_limit(piece, k, limits) for k, f in ((0, piece.first), (-1, piece.last)) if f
        ]
        cap, joint, kind = min(caps, default=(np.inf, 0, "velocity"))
        law = rest_law(
            float(piece.s[-1]),
            piece.speed,
            (not piece.first, not piece.last),
            (d1, d2, spline.derivative(3)),
            (piece.velocity_limit, piece.acceleration_limit, limits.jerk),
            cap,
            (joint, kind),
        )
        if law is not None:
            return law
    topp = _topp_timing(piece, limits)
    return _jerk_limited_timing(piece, topp, spline, derivatives, limits, rate_hz)


def _slow_entries(timing: StrokeTiming, offset: float, limits: JointLimits) -> list[dict]:
    """Report entries of a piece's slow sections; ``offset`` (m) is the piece's start on the stroke."""
    return [
        {
            "s_start_mm": (x.s_start + offset) * 1000,
            "s_end_mm": (x.s_end + offset) * 1000,
            "speed_ratio": x.speed_ratio,
            "joint": limits.joint_names[x.joint],
            "limit": x.limit,
        }
        for x in timing.slow_sections
    ]


def _state_at(
    timing: StrokeTiming,
    t: float,
    q: FloatArray,
    s: float,
    derivatives: tuple[PathDerivative, PathDerivative],
) -> JointState:
    """Joint state at time ``t`` (s) of a timed piece, at arc length ``s`` (m) with joints ``q``."""
    d1, d2 = derivatives
    sd = float(timing.sd_of_t(np.array([t]))[0])
    sdd = float(timing.sdd_of_t(np.array([t]))[0])
    return JointState(q, d1(s) * sd, d2(s) * sd**2 + d1(s) * sdd)


def _approach(
    prev: JointState,
    start_state: JointState,
    vias: tuple[FloatArray | None, ...],
    limits: JointLimits,
) -> list[Move]:
    """Moves from ``prev`` through the via configurations (at rest) to a stroke's start state."""
    zero = np.zeros(len(limits.velocity))
    moves: list[Move] = []
    for via in vias:
        if via is not None and np.abs(via - prev.q).max() > 1e-9:
            moves.append(_move(prev, JointState(via, zero, zero), limits))
            prev = JointState(via, zero, zero)
    vlim, alim = limits.velocity, limits.acceleration
    moves.append(_move(prev, _inside(start_state, vlim, alim), limits))
    return moves


def _stroke_vias(vias: Vias | None, i_stroke: int) -> tuple[FloatArray | None, ...]:
    """Via configurations before stroke ``i_stroke``: the previous stroke's end, its start."""
    if vias is None:
        return ()
    # with obstacles: back off from the last stroke's end, cross over, approach
    # the next start along its spray axis (rest at each via point)
    return ((vias[i_stroke - 1][1] if i_stroke > 0 else None), vias[i_stroke][0])


def _named_move(name: str, make: Any, *args: Any) -> list[Move]:
    """``make(*args)``, a move Ruckig cannot make named by its place (``name``) in the plan."""
    try:
        return make(*args)
    except InfeasibleError as exc:
        raise InfeasibleError(f"the {name}: {exc}") from None


def _closing_moves(
    prev: JointState,
    last_via: FloatArray | None,
    home: FloatArray,
    return_home: bool,
    limits: JointLimits,
) -> list[Move]:
    """Moves after the last stroke: to its backed-off via (if any), then home (if asked)."""
    dof = len(limits.velocity)
    zero = np.zeros(dof)
    moves: list[Move] = []
    if last_via is not None:
        moves.append(_move(prev, JointState(last_via, zero, zero), limits))
        prev = JointState(last_via, zero, zero)
    if return_home:
        moves.append(_move(prev, JointState(home, np.zeros(dof), np.zeros(dof)), limits))
    return moves


def _check_sample_count(segments: Sequence[Segment], rate_hz: float) -> None:
    """Refuse a trajectory of more than MAX_OUTPUT_SAMPLES samples (memory)."""
    total = sum(seg.duration for seg in segments)
    if total * rate_hz > MAX_OUTPUT_SAMPLES:
        raise InputError(
            "the commanded speed (--speed, the job's speed or the waypoint file's speed column) "
            f"is too low for this path: the trajectory would last {total:.0f} s = "
            f"{total * rate_hz:.3g} samples at {rate_hz:g} Hz, above the limit of "
            f"{MAX_OUTPUT_SAMPLES:.0e} samples; raise the speed or split the path",
            where="speed",
        )


def time_and_join(
    strokes: Sequence[StrokeJoints],
    limits: JointLimits,
    home: FloatArray,
    vias: Vias | None,
    *,
    rate_hz: float,
    return_home: bool,
    cache: TimedPieces | None = None,
) -> JoinedTrajectory:
    """TOPP-RA along strokes, Ruckig between them; sample everything at the output rate.

    Parameters
    ----------
    strokes
        The strokes' joint paths, in execution order.
    limits
        The robot's joint limits; the strokes are timed a hair inside them.
    home
        (dof,) start configuration (rad or m), and the end one with ``return_home``.
    vias
        With obstacles: per stroke the backed-off configurations before its start and after its
        end (rest there; None where there is none); None without obstacles.
    rate_hz
        Controller rate (Hz).
    return_home
        End with a Ruckig move back to ``home``.
    cache
        Timed pieces of earlier calls in the same plan (:class:`TimedPieces`): a piece with the
        same inputs takes its stored law; the new ones are stored.  None: every piece is timed.

    Returns
    -------
    JoinedTrajectory

    Raises
    ------
    InputError
        A trajectory above MAX_OUTPUT_SAMPLES samples.
    InfeasibleError
        A stroke piece without a time law, or a move Ruckig cannot make.
    """
    segments: list[Segment] = []
    stroke_segment_ids: list[list[int]] = []
    dof = len(limits.velocity)
    prev = JointState(home, np.zeros(dof), np.zeros(dof))
    joined = []
    for i_stroke, stroke in enumerate(strokes):
        move = (
            "approach (home -> stroke 1)"
            if i_stroke == 0
            else f"between strokes {i_stroke} and {i_stroke + 1}"
        )
        via = _stroke_vias(vias, i_stroke)
        part = _join_stroke(stroke, prev, via, limits, (rate_hz, cache), move)
        stroke_segment_ids.append([len(segments) + k for k in part.stroke_positions])
        segments.extend(part.segments)
        prev = part.end_state
        joined.append(part)
    last_via = None if vias is None else vias[-1][1]
    retract = f"retract (stroke {len(strokes)} -> home)"
    segments.extend(_named_move(retract, _closing_moves, prev, last_via, home, return_home, limits))
    _check_sample_count(segments, rate_hz)
    sampled = concatenate(segments, rate_hz)
    timed = tuple(
        TimedStroke(
            t_start=float(sampled.spans[ids[0]][0]),
            t_end=float(sampled.spans[ids[-1]][1]),
            speed=part.speed,
            min_speed_ratio=part.min_speed_ratio,
            slow_sections=part.slow_sections,
            stops=part.stops,
        )
        for part, ids in zip(joined, stroke_segment_ids)
    )
    return JoinedTrajectory(sampled.t, sampled.q, sampled.qd, sampled.qdd, timed)


@dataclass(frozen=True, eq=False)
class _JoinedStroke:
    """One stroke's segments (approach moves and timed pieces) and outcome.

    ``stroke_positions`` index the timed pieces in ``segments``; ``end_state`` is the joint
    state at the stroke's end.
    """

    segments: list[Segment]
    stroke_positions: list[int]
    end_state: JointState
    speed: float
    min_speed_ratio: float
    slow_sections: list[dict]
    stops: list[dict]


def _stop_entries(timing: StrokeTiming, offset: float) -> list[dict]:
    """Report entries (mm) of the stop ramps of a piece that rests at a stop corner."""
    if not isinstance(timing, RestLaw):
        return []
    return [
        {"s_start_mm": (a + offset) * 1000, "s_end_mm": (b + offset) * 1000}
        for a, b in timing.stops
    ]


def _join_stroke(
    stroke: StrokeJoints,
    prev: JointState,
    vias: tuple[FloatArray | None, ...],
    limits: JointLimits,
    timing_args: tuple[float, TimedPieces | None],
    move: str,
) -> _JoinedStroke:
    """Time every piece of a stroke and prepend the move from ``prev`` (through ``vias``);
    ``timing_args`` is (output rate Hz, cache or None); ``move`` names that move in a failure
    (``"approach (home -> stroke 1)"``, ...)."""
    segments: list[Segment] = []
    positions: list[int] = []
    ratios: list[float] = []
    slow: list[dict] = []
    stops: list[dict] = []
    for (a, b), v in zip(stroke.pieces, stroke.speeds):
        piece, spline, derivatives, timing = _timed_piece(stroke, a, b, v, limits, *timing_args)
        ratios.append(timing.min_speed_ratio)
        slow.extend(_slow_entries(timing, stroke.s[a], limits))
        stops.extend(_stop_entries(timing, stroke.s[a]))
        start_state = _state_at(timing, 0.0, piece.q[0], 0.0, derivatives)
        if a == 0:  # approach / stroke-to-stroke move, jerk limited (Ruckig)
            segments.extend(_named_move(move, _approach, prev, start_state, vias, limits))
        segments.append(stroke_segment(timing, spline, *derivatives))
        positions.append(len(segments) - 1)
        prev = _state_at(timing, timing.duration, piece.q[-1], piece.s[-1], derivatives)
    return _JoinedStroke(
        segments, positions, prev, stroke.speeds[-1], float(min(ratios)), slow, stops
    )


def _timed_piece(
    stroke: StrokeJoints,
    a: int,
    b: int,
    speed: float,
    limits: JointLimits,
    rate_hz: float,
    cache: TimedPieces | None,
) -> tuple[_Piece, CubicSpline, tuple[PathDerivative, PathDerivative], StrokeTiming]:
    """Piece ``[a, b)`` of a stroke (:func:`_piece`) and its time law (:func:`_piece_timing`),
    from ``cache`` when it holds a piece with the same inputs (:func:`piece_key`)."""
    key = None
    if cache is not None:
        ends = (a == 0, b == len(stroke.s))
        key = piece_key(stroke.s[a:b] - stroke.s[a], stroke.q[a:b], speed, ends, limits, rate_hz)
        found = cache.get(key)
        if found is not None:
            return found
    piece, spline, derivatives = _piece(stroke, a, b, speed, limits)
    out = (piece, spline, derivatives, _piece_timing(piece, spline, derivatives, limits, rate_hz))
    if cache is not None and key is not None:
        cache.put(key, out, b - a)
    return out


def _piece(
    stroke: StrokeJoints, a: int, b: int, speed: float, limits: JointLimits
) -> tuple[_Piece, CubicSpline, tuple[PathDerivative, PathDerivative]]:
    """Piece ``[a, b)`` of a stroke (arc length from 0), its joint spline and derivatives."""
    s = stroke.s[a:b] - stroke.s[a]
    q = stroke.q[a:b]
    spline = _joint_spline(s, q)
    d1, d2 = spline.derivative(1), spline.derivative(2)
    # TOPP-RA checks its limits on a grid (to 1e-4 between grid points): give it limits a hair
    # inside the robot's so that the sampled output never exceeds them (assumption: 0.2 %)
    v_stroke = limits.velocity * (1.0 - STROKE_LIMIT_MARGIN)
    a_stroke = limits.acceleration * (1.0 - STROKE_LIMIT_MARGIN)
    first, last = a == 0, b == len(stroke.s)
    piece = _Piece(s, q, speed, d1(s), d2(s), first, last, v_stroke, a_stroke)
    return piece, spline, (d1, d2)


def segment_at(spans: Sequence[tuple[float, float]], t: float, *, return_home: bool = True) -> dict:
    """Where time ``t`` (s) of a joined trajectory lies, for failure entries.

    Parameters
    ----------
    spans
        ``(t_start, t_end)`` of every stroke, s, in execution order (:class:`TimedStroke`).
    t
        A time of the trajectory, s.
    return_home
        Whether the trajectory ends with the move home (names the last move).

    Returns
    -------
    dict
        ``{"stroke": i}`` (from 1) for a time on stroke i (its ends included), else ``{"move":
        name}`` with name ``"approach (home -> stroke 1)"``, ``"between strokes i and i+1"`` or
        ``"retract (stroke n -> home)"`` (``"retract (after stroke n)"`` without the move home).
    """
    tol = 1e-9  # s, assumption: far below one output sample
    for i, (a, b) in enumerate(spans):
        if a - tol <= t <= b + tol:
            return {"stroke": i + 1}
    n_before = sum(1 for a, _ in spans if a <= t)
    if not spans or n_before == 0:
        return {"move": "approach (home -> stroke 1)"}
    if n_before == len(spans):
        n = len(spans)
        return {
            "move": f"retract (stroke {n} -> home)"
            if return_home
            else f"retract (after stroke {n})"
        }
    return {"move": f"between strokes {n_before} and {n_before + 1}"}


def segment_name(where: dict) -> str:
    """The words for a :func:`segment_at` result: ``"stroke 9"`` or the move's name."""
    if "stroke" in where:
        return f"stroke {where['stroke']}"
    move = where["move"]
    return f"the move {move}" if move.startswith("between") else f"the {move}"

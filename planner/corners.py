"""Corners sized to the robot: blends enlarged where the spray speed falls short, up to a tolerance.

The pipeline plans every stroke with its corners blended at the requested smallest radius
(``PlanOptions.blend_radius``).  Where the timed plan's spray speed falls below
``min_speed_ratio`` in a section that covers a corner blend, that corner's radius grows by the
factor the section's shortfall asks for under its binding limit (``_SPEED_POWER``, within
``_GROWTH``; bounded by the radius whose clothoid pair leaves the user's polyline by
``corner_tolerance``, and by the room its neighbouring segments leave), only the strokes whose
corners changed are resampled and their redundancy resolved again, and the plan is timed again.
The loop stops when no section at a corner falls short, when every such corner is at its bound,
or after ``_MAX_ROUNDS`` rounds.  A corner that is at its bound and still slow is described by
:func:`corner_note` (what the blend needs against what the joints allow) for the failure entry.

In: the timed stroke plans (their samples, corners, slow sections), the options, and two callables
of the pipeline: ``replan(k, radii)`` (stroke k resampled with those corner radii and resolved)
and ``retime(strokes)`` (every stroke timed and joined).  Out: the final stroke plans, the
trajectory and, per stroke, each corner's sizing record.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from planner.path.blends import clothoid_shape
from planner.path.deviation import polyline_distance
from planner.path.stroke import Corner, SampledStroke
from planner.redundancy.speed_derivatives import tcp_speed
from planner.timing.requirement import speed_failures, spraying_sections
from planner.timing.stroke_timing import SLOW_RATIO
from robots.errors import InfeasibleError

__all__ = ["CornerSize", "corner_note", "roomless", "size_corners", "speed_requirement"]

#: Bounds of the factor a slow corner's radius grows by per round. assumption: 1.25 to 4.
_GROWTH = (1.25, 4.0)
#: How the speed a blend allows scales with its radius R, by the binding limit: acceleration
#: v^2 / R (sd ~ R^(1/2)), jerk v^3 / (R L_h) with L_h ~ R (sd ~ R^(2/3)); a joint velocity limit
#: is barely eased by R (assumption: sd ~ R).  The radius is grown by (1 / ratio)^(1 / p) times
#: a margin of 1.1 (assumption), within _GROWTH.
_SPEED_POWER = {"acceleration": 0.5, "torque": 0.5, "jerk": 2.0 / 3.0, "velocity": 1.0}
#: Rounds of sizing at most. assumption: 8 (1.6^8 = 43x the requested radius).
_MAX_ROUNDS = 8


@dataclass(frozen=True)
class CornerSize:
    """A corner's sizing: the radius asked for (m) and what stops it growing (``None``: it did
    not need to; ``"tolerance"``: its deviation reached the corner tolerance; ``"segment"``: its
    neighbouring segments leave no more room; ``"rounds"``: the loop ended)."""

    radius: float
    bound: str | None = None
    grown: bool = False


def _largest_radius(c: Corner, tolerance: float) -> float:
    """The radius (m) whose clothoid pair leaves the polyline by ``tolerance`` (m) at corner c."""
    return tolerance / (c.turn * clothoid_shape(c.turn)[1])


def _blend_ranges(sampled: SampledStroke) -> list[tuple[float, float]]:
    """Resampled arc-length range (m) of every corner's blend (empty at a stop corner)."""
    _, s_poly, _ = polyline_distance(sampled.points, sampled.polyline)
    out = []
    for c in sampled.corners:
        inside = np.abs(s_poly - c.s) <= c.tangent + 1e-9
        if c.kind != "blend" or not inside.any():
            out.append((np.inf, -np.inf))
            continue
        out.append((float(sampled.s[inside].min()), float(sampled.s[inside].max())))
    return out


def _slow_corners(sp_: Any, min_ratio: float) -> dict[int, list[int]]:
    """Corner index -> the positions of the stroke's slow sections below ``min_ratio`` over it."""
    ranges = _blend_ranges(sp_.sampled)
    out: dict[int, list[int]] = {}
    for j, x in enumerate(sp_.slow_sections):
        if x["speed_ratio"] >= min_ratio:
            continue
        a, b = x["s_start_mm"] / 1000.0, x["s_end_mm"] / 1000.0
        for k, (ra, rb) in enumerate(ranges):
            if ra <= b and rb >= a:
                out.setdefault(k, []).append(j)
    return out


def _grow(sp_: Any, sizes: list[CornerSize], slow: dict[int, list[int]], opts: Any) -> bool:
    """Grow the radii of the slow corners of one stroke in place; whether any grew."""
    grew = False
    for k in slow:
        c, size = sp_.sampled.corners[k], sizes[k]
        top = _largest_radius(c, opts.corner_tolerance)
        if c.radius >= top * (1 - 1e-9):
            sizes[k] = replace(size, bound="tolerance")
            continue
        if c.radius < size.radius * (1 - 1e-9):  # the fit to the segments shrank it
            sizes[k] = replace(size, bound="segment")
            continue
        worst = min((sp_.slow_sections[j] for j in slow[k]), key=lambda x: x["speed_ratio"])
        power = _SPEED_POWER.get(worst["limit"], 1.0)
        factor = 1.1 * (1.0 / max(worst["speed_ratio"], 1e-3)) ** (1.0 / power)
        factor = float(np.clip(factor, *_GROWTH))
        sizes[k] = CornerSize(min(size.radius * factor, top), None, True)
        grew = True
    return grew


def size_corners(
    strokes: list[Any],
    traj: tuple,
    opts: Any,
    replan: Callable[[int, dict[int, float]], Any],
    retime: Callable[[list[Any]], tuple[list[Any], tuple]],
) -> tuple[list[Any], tuple, list[list[CornerSize]]]:
    """Enlarge the corner blends of a timed plan where the spray speed falls short (module notes).

    Parameters
    ----------
    strokes
        The timed stroke plans (``planner.pipeline.StrokePlan``).
    traj
        Their trajectory ``(t, q, qd, qdd)``.
    opts
        ``PlanOptions`` (``min_speed_ratio``, ``corner_tolerance``, ``blend_radius``).
    replan, retime
        The pipeline's resolution of one stroke with given corner radii and its timing stage.

    Returns
    -------
    strokes, traj, sizes
        The final plans and trajectory, and per stroke a :class:`CornerSize` per corner.
    """
    sizes = [[CornerSize(opts.blend_radius) for _ in sp_.sampled.corners] for sp_ in strokes]
    for _round in range(_MAX_ROUNDS):
        changed = []
        for k, sp_ in enumerate(strokes):
            slow = _slow_corners(sp_, opts.min_speed_ratio)
            if slow and _grow(sp_, sizes[k], slow, opts):
                changed.append(k)
        if not changed:
            return strokes, traj, sizes
        trial = list(strokes)
        for k in changed:
            radii = {j: cs.radius for j, cs in enumerate(sizes[k])}
            trial[k] = replan(k, radii)
        if not all(sp_.redundancy.feasible for sp_ in trial):
            break  # a larger blend the redundancy cannot follow: keep the last plan
        try:
            strokes, traj = retime(trial)
        except InfeasibleError:
            break
    for k, sp_ in enumerate(strokes):  # what still falls short when the loop ends
        for j in _slow_corners(sp_, opts.min_speed_ratio):
            if sizes[k][j].bound is None:
                sizes[k][j] = replace(sizes[k][j], bound="rounds")
    return strokes, traj, sizes


def roomless(sp_: Any, section: dict) -> bool:
    """Whether a slow section lies over a corner whose neighbouring segments leave its blend no
    more room (sizing bound ``"segment"``): a redundancy cannot buy the radius it lacks."""
    a, b = section["s_start_mm"] / 1000.0, section["s_end_mm"] / 1000.0
    sizes = list(sp_.corner_sizes)
    return any(
        ra <= b and rb >= a and k < len(sizes) and sizes[k].bound == "segment"
        for k, (ra, rb) in enumerate(_blend_ranges(sp_.sampled))
    )


def corner_note(sp_: Any, section: dict, sizes: list[CornerSize]) -> str | None:
    """What the corner under a slow section needs against what the joints allow, or None.

    The blend of smallest radius R and half length L_h needs, at the commanded speed v, a TCP
    acceleration v^2 / R and a TCP jerk v^3 / (R L_h) (the clothoid's curvature slope); the timing
    found the joints allow it at the section's lowest speed sd only, i.e. sd^2 / R and
    sd^3 / (R L_h).  The figure of the limit that binds (acceleration or jerk) is given; a joint
    velocity limit is named as such (no blend changes it).
    """
    ranges = _blend_ranges(sp_.sampled)
    a, b = section["s_start_mm"] / 1000.0, section["s_end_mm"] / 1000.0
    for k, (ra, rb) in enumerate(ranges):
        if not (ra <= b and rb >= a):
            continue
        c = sp_.sampled.corners[k]
        v = sp_.speed
        sd = section["speed_ratio"] * v
        half = c.radius * c.turn
        why = {
            "tolerance": "its deviation is at the corner tolerance",
            "segment": "its neighbouring segments leave no more room; corner_rule = "
            '"split" (plan --corner-rule split) turns around outside the painted area instead',
            "rounds": "the sizing rounds ran out",
            None: "not enlarged",
        }[sizes[k].bound if k < len(sizes) else None]
        place = (
            f"corner {k + 1} at s = {c.s * 1000:.0f} mm along the polyline (turn "
            f"{np.degrees(c.turn):.0f} deg), blend R = {c.radius * 1000:.1f} mm, deviation "
            f"{c.bound * 1000:.2f} mm ({why})"
        )
        if section["limit"] == "velocity":  # the blend's curvature is not what holds it back
            return (
                f"{place}: the joint's velocity limit allows {sd * 1000:.0f} mm/s there, "
                "whatever the blend"
            )
        head = f"{place}: at {v * 1000:.0f} mm/s it needs"
        if section["limit"] == "jerk":
            need, allow = v**3 / (c.radius * half), sd**3 / (c.radius * half)
            return f"{head} a TCP jerk of {need:.3g} m/s^3, the joints allow {allow:.3g} m/s^3"
        need, allow = v**2 / c.radius, sd**2 / c.radius
        return f"{head} a TCP acceleration of {need:.3g} m/s^2, the joints allow {allow:.3g} m/s^2"
    return None


def speed_requirement(
    opts: Any,
    strokes: list[Any],
    entries: list[dict],
    robot: Any = None,
    traj: tuple | None = None,
) -> list[dict]:
    """Failure entries of every spraying section below ``min_speed_ratio`` (a corner the sizing
    could not fix says what it needs); a split stroke's ratio is that of its spraying part (at
    least 0.99, the slow-section threshold, where no slow section reaches it).

    A section that reaches over the end of a split stroke's spraying part into a gun-off
    overrun is cut to the spraying part, and its lowest ratio measured there on the output
    ``traj`` = (t, q, qd) of ``robot`` (:func:`_spraying_part`): the overrun's speed is no
    spraying speed."""
    out = []
    for sp_, entry in zip(strokes, entries):
        spray = None if sp_.spray is None else (sp_.spray[0] * 1000, sp_.spray[1] * 1000)
        sections = spraying_sections(sp_.slow_sections, spray)
        if spray is not None:
            if traj is not None and robot is not None:
                sections = [_spraying_part(x, spray, sp_, robot, traj) for x in sections]
            entry["spray_s_mm"] = list(spray)
            entry["min_speed_ratio"] = min(
                [x["speed_ratio"] for x in sections], default=max(sp_.min_speed_ratio, SLOW_RATIO)
            )
        notes = {
            j: note
            for j, x in enumerate(sections)
            if (note := corner_note(sp_, x, list(sp_.corner_sizes)) or stop_note(sp_, x))
            is not None
        }
        out += speed_failures(sp_.index + 1, sections, opts.min_speed_ratio, notes)
    return out


def stop_note(sp_: Any, section: dict) -> str | None:
    """A sentence on a slow section that is the peak of a piece between two stop corners too
    short to reach the commanded speed (the ramp into the piece ends where the ramp out of it
    begins: no cruise), else None."""
    a, b = section["s_start_mm"], section["s_end_mm"]
    tol = 1e-6  # mm. assumption: the two ramps meet at one point, to rounding (1 nm)
    if b - a > tol:
        return None
    ups = [x for x in sp_.stops if abs(x["s_end_mm"] - a) <= tol]
    downs = [x for x in sp_.stops if abs(x["s_start_mm"] - b) <= tol]
    if not (ups and downs):
        return None
    lo, hi = ups[0]["s_start_mm"], downs[0]["s_end_mm"]
    return (
        f"the {hi - lo:.1f} mm from {lo:.1f} to {hi:.1f} mm lie between two stops "
        '(corner_rule = "stop") and are too short to reach the commanded speed: the gun '
        'ramps up and straight down again, peaking here; corner_rule = "split" turns around '
        "outside the painted area instead"
    )


def _spraying_part(
    section: dict, spray_mm: tuple[float, float], sp_: Any, robot: Any, traj: tuple
) -> dict:
    """``section`` (a report entry, mm) cut to the spraying range ``spray_mm``; when cut, its
    lowest ratio is the output's own TCP speed |J(q) qd| over the samples inside the cut range
    (their place along the stroke: the TCP's chord length from the stroke's start, mm) over
    the commanded speed, never below the section's."""
    a, b = max(section["s_start_mm"], spray_mm[0]), min(section["s_end_mm"], spray_mm[1])
    if a <= section["s_start_mm"] and b >= section["s_end_mm"]:
        return section
    t, q, qd = traj[:3]
    on = np.flatnonzero((t >= sp_.t_start - 1e-12) & (t <= sp_.t_end + 1e-12))
    p = robot.fk(q[on])[:, :3, 3]
    s_mm = 1000.0 * np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
    inside = on[(s_mm >= a) & (s_mm <= b)]
    if inside.size == 0:
        return {**section, "s_start_mm": a, "s_end_mm": b}
    speed = tcp_speed(robot, q[inside], qd[inside])
    ratio = max(float(speed.min() / sp_.speed), section["speed_ratio"])
    return {**section, "s_start_mm": a, "s_end_mm": b, "speed_ratio": ratio}

"""Arc-length resampling of strokes: smooth runs, straight segments, blended or stopped corners.

In: a :class:`~planner.path.stroke.Stroke` (or a whole :class:`~planner.path.stroke.SprayPath`)
and the resampling options (spacing, m; corner angle, deg; corner rule; blend radius, m).  Out: a
:class:`~planner.path.stroke.SampledStroke` per stroke.

Resampling (:func:`resample`) turns a stroke into samples uniformly spaced in arc length:

* smooth runs of the input (turn angle between successive input segments at or below
  ``corner_angle_deg``) are interpolated by a C2 cubic spline (chord-length parameter, scipy);
  a run of two points is an exact straight line and collinear points stay collinear, because a
  cubic spline reproduces linear data exactly;
* a segment at least 4x longer than a neighbour in its smooth run is a *straight segment*: it is
  kept exactly straight and the neighbouring spline is clamped to its direction (G1 join; a C2
  spline through a line followed by a densely sampled arc would bulge the line by centimetres);
  two straight segments meeting at a small turn are joined by a blend arc;
* a *corner* (turn angle above ``corner_angle_deg``) is either replaced by a curvature-continuous
  blend tangent to both neighbouring segments (rule ``"blend"``: a symmetric clothoid pair,
  :mod:`planner.path.blends`) or kept sharp and recorded as a stop (rule ``"stop"``; the timing
  stage brings the gun to rest there).

Blend sizing: the blend radius R is the blend's smallest radius of curvature (at its midpoint; the
TCP's largest centripetal acceleration is v^2 / R).  A clothoid pair of smallest radius R at a
turn theta has half length L_h = R theta and starts and ends at the tangent distance
t = f(theta) L_h from the corner along the two neighbouring input segments
(:func:`planner.path.blends.clothoid_shape`).  t is limited to half of the shorter neighbouring
segment, so that two blends never overlap and every input segment keeps (part of) its straight
line; the radius actually used is then smaller than requested (so a corner next to densely sampled
points gets a small blend: its neighbouring segment is short).  Each corner's radius can be given
on its own (``blend_radii``: the corner sizing of :mod:`planner.corners`).  A turn above
``_REVERSAL_DEG`` (a hairpin) is always a stop: a blend tangent to two nearly opposite lines
degenerates to a point.

The path is G1 everywhere inside a segment and G2 across a corner blend (its curvature is 0 where
it meets the lines); the curvature is continuous inside a spline run and may jump where a spline
run meets a line (a smooth run of the user's own points).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from planner.path.blends import ClothoidPair, clothoid_shape
from planner.path.curves import (
    LinePiece,
    PieceSamples,
    SplinePiece,
    orthonormal_x,
    slerp,
)
from planner.path.curves import Piece as CurvePiece
from planner.path.stroke import DUPLICATE_TOL, Corner, SampledStroke, SprayPath, Stroke
from robots.errors import InputError

__all__ = ["resample", "resample_path"]

#: A piece of a resampled stroke: a line, a spline run or a G2 corner blend.
Piece = CurvePiece | ClothoidPair

# assumption: a turn sharper than 175 deg is a reversal; it is always a stop corner.
_REVERSAL_DEG = 175.0
# assumption: in a smooth run, a segment 4x longer than a neighbour is a straight line, not a
# coarse sample of a curve (CAD line-arc paths; hand-picked points on a curve are rarely that uneven).
_LONG_RATIO = 4.0
# assumption: bound on samples per stroke (1e7 samples = 10 km at 1 mm) to refuse runaway spacing.
_MAX_SAMPLES = 10_000_000


def _check_positive(value: object, name: str) -> float:
    """``value`` as a finite float > 0, or InputError naming ``name``."""
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(f"expected a number for {name}, found {value!r}", where=name) from None
    if not math.isfinite(v) or v <= 0.0:
        raise InputError(f"expected a finite {name} > 0, found {value!r}", where=name)
    return v


def _check_corner_angle(corner_angle_deg: object) -> float:
    """The corner angle as a float in [0, 180) deg, or InputError."""
    try:
        ang = float(corner_angle_deg)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(
            f"expected a number for corner_angle_deg, found {corner_angle_deg!r}",
            where="corner_angle_deg",
        ) from None
    if not (math.isfinite(ang) and 0.0 <= ang < 180.0):
        raise InputError(
            f"expected corner_angle_deg in [0, 180), found {corner_angle_deg!r}",
            where="corner_angle_deg",
        )
    return ang


def _input_speeds(stroke: Stroke, default_speed: float | None) -> np.ndarray:
    """TCP speed (N,) at the input points, m/s: the stroke's own, else ``default_speed``."""
    if stroke.speed is None:
        if default_speed is None:
            raise InputError(
                f"expected default_speed (m/s) for a stroke without speeds ({stroke.source})",
                where="default_speed",
            )
        return np.full(stroke.n_points, _check_positive(default_speed, "default_speed"))
    return np.asarray(stroke.speed)


def _dedup(
    stroke: Stroke, v: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
    """Merge consecutive duplicate points (keep the first of each group)."""
    P = stroke.points
    keep = np.r_[True, np.linalg.norm(np.diff(P, axis=0), axis=1) > DUPLICATE_TOL]
    X = None if stroke.x_axis is None else stroke.x_axis[keep]
    return P[keep], stroke.axes[keep], v[keep], X


def _on_segment(
    P: np.ndarray, A: np.ndarray, V: np.ndarray, X: np.ndarray | None, i: int, j: int, f: float
) -> tuple[np.ndarray, np.ndarray, float, np.ndarray | None]:
    """Point, axis, speed and x axis at fraction f from vertex i towards vertex j (linear)."""
    ff = np.array([f])
    p = P[i] + f * (P[j] - P[i])
    a = slerp(A[i], A[j], ff)[0]
    x = None if X is None else orthonormal_x(slerp(X[i], X[j], ff), a[None, :])[0]
    return p, a, float(V[i] + f * (V[j] - V[i])), x


def _straight_segments(L: np.ndarray, corner: np.ndarray) -> np.ndarray:
    """Which input segments are straight lines: a segment at least ``_LONG_RATIO`` times longer
    than a neighbour in the same smooth run (corners separate runs).

    A C2 spline through a long segment next to densely sampled curve bulges the segment far off
    its chord (a line meeting an arc is only G1, which C2 cannot follow), so such a segment is kept
    exact and the neighbouring spline meets it tangentially.  A segment with a corner at an end
    has no neighbour on that side.
    """
    m = len(L)
    out = np.zeros(m, dtype=bool)
    if m < 2:
        return out
    # neighbour on the left/right within the same run (a corner vertex v separates segments v-1, v)
    left = np.r_[np.inf, L[:-1]]
    right = np.r_[L[1:], np.inf]
    left[1:][corner[1:-1]] = np.inf
    right[:-1][corner[1:-1]] = np.inf
    return L >= _LONG_RATIO * np.minimum(left, right)


def _line_piece(P: np.ndarray, A: np.ndarray, V: np.ndarray, X: np.ndarray | None) -> LinePiece:
    """The exact line through a run of two points."""
    return LinePiece(
        P[0],
        P[1],
        a0=A[0],
        a1=A[1],
        v0=float(V[0]),
        v1=float(V[1]),
        x0=None if X is None else X[0],
        x1=None if X is None else X[1],
    )


@dataclass(frozen=True)
class _Polyline:
    """The deduplicated input of one stroke and its segment geometry (internal).

    ``P, A, V, X``: vertices (n, 3) m, unit spray axes, speeds (n,) m/s, gun x axes or None;
    ``L, D``: segment lengths (n-1,) m and unit directions (n-1, 3); ``turn``: turn angle (n,) rad
    at each vertex (0 at the ends); ``corner``: vertices turning more than the corner angle;
    ``straight``: segments kept as exact lines (:func:`_straight_segments`).
    """

    P: np.ndarray
    A: np.ndarray
    V: np.ndarray
    X: np.ndarray | None
    L: np.ndarray
    D: np.ndarray
    turn: np.ndarray
    corner: np.ndarray
    straight: np.ndarray


def _polyline(stroke: Stroke, v_in: np.ndarray, ang: float) -> _Polyline:
    """Merge duplicate points, then measure segments, turns, corners and straight segments."""
    P, A, V, X = _dedup(stroke, v_in)
    n = len(P)
    if n < 2:  # why: points creeping by < 1 nm each merge into one
        raise InputError(
            "expected a stroke with two points at least 1 nm apart, found a single point",
            source=stroke.source or None,
            where=None if stroke.source else "stroke",
        )
    seg = np.diff(P, axis=0)
    L = np.linalg.norm(seg, axis=1)
    D = seg / L[:, None]
    cross = np.linalg.norm(np.cross(D[:-1], D[1:]), axis=1)
    turn = np.arctan2(cross, np.einsum("ij,ij->i", D[:-1], D[1:]))  # rad, at vertices 1..n-2
    turn = np.r_[0.0, turn, 0.0]  # indexed by vertex; the stroke ends do not turn
    corner = turn > math.radians(ang)
    corner[[0, -1]] = False
    straight = _straight_segments(L, corner)
    return _Polyline(P, A, V, X, L, D, turn, corner, straight)


def _joins(poly: _Polyline, corner_rule: str) -> dict[int, str]:
    """Vertex -> kind of join (``"stop"``, ``"blend"`` or ``"tangent"``) under ``corner_rule``."""
    corner, turn, straight = poly.corner, poly.turn, poly.straight
    # Joins: every vertex where one piece ends and the next begins.
    #   "stop"    sharp corner, the gun rests (segment boundary)
    #   "blend"   tangent arc (a corner under rule "blend", or two straight segments meeting)
    #   "tangent" a straight segment meets a spline run: the spline is clamped to its direction
    joins: dict[int, str] = {}
    for v in range(1, len(poly.P) - 1):
        if corner[v]:
            reversal = math.degrees(turn[v]) > _REVERSAL_DEG
            joins[v] = "stop" if (corner_rule == "stop" or reversal) else "blend"
        elif straight[v - 1] and straight[v]:
            joins[v] = "blend" if turn[v] > 1e-9 else "tangent"
        elif straight[v - 1] or straight[v]:
            joins[v] = "tangent"
    return joins


def _blend_arcs(
    poly: _Polyline,
    joins: dict[int, str],
    blend_radius: float,
    blend_radii: Mapping[int, float] | None = None,
    max_deviation: float | None = None,
) -> dict[int, tuple[float, float, float]]:
    """Blend vertex -> (tangent distance t, smallest radius R, half length L_h), all m, fitted as
    in the module docstring; ``blend_radii`` overrides the requested radius of corner k (its index
    among the stroke's blend and stop joins, as in ``SampledStroke.corners``); a blend never
    leaves the polyline by more than ``max_deviation`` (m)."""
    turn, L = poly.turn, poly.L
    wanted = dict(blend_radii or {})
    order = [v for v in sorted(joins) if joins[v] in ("blend", "stop")]
    arcs: dict[int, tuple[float, float, float]] = {}
    for k, v in enumerate(order):
        if joins[v] != "blend":
            continue
        f, g = clothoid_shape(float(turn[v]))
        half = wanted.get(k, blend_radius) * turn[v]  # kappa_max = turn / L_h = 1 / R
        if max_deviation is not None:
            half = min(half, max_deviation / g)
        t = min(f * half, 0.5 * L[v - 1], 0.5 * L[v])  # fit: see module docstring
        arcs[v] = (t, t / f / turn[v], t / f)
    return arcs


def _close_periodic(poly: _Polyline, joins: dict[int, str], ang: float) -> tuple[_Polyline, bool]:
    """Whether a closed stroke without joins is one periodic spline (then closed exactly)."""
    P, D = poly.P, poly.D
    n = len(P)
    closed = n >= 4 and np.linalg.norm(P[-1] - P[0]) <= DUPLICATE_TOL
    periodic = False
    if closed and not joins:
        c_cross = np.linalg.norm(np.cross(D[-1], D[0]))
        periodic = math.degrees(math.atan2(c_cross, float(D[-1] @ D[0]))) <= ang
        if periodic:
            P = P.copy()
            P[-1] = P[0]  # why: scipy's periodic spline needs an exact closure
            poly = replace(poly, P=P)
    return poly, periodic


def _clamp(poly: _Polyline, joins: dict[int, str], v: int, side: str) -> np.ndarray | None:
    """Unit tangent imposed on a run at join vertex v (``side`` of the run: start/end)."""
    D, straight = poly.D, poly.straight
    kind = joins.get(v)
    if kind == "blend":
        return D[v] if side == "start" else D[v - 1]
    if kind == "tangent":
        return D[v - 1] if straight[v - 1] else D[v]
    return None


#: Point, spray axis, speed and gun x axis where a blend arc begins.
_ArcStart = tuple[np.ndarray, np.ndarray, float, np.ndarray | None]


def _run_vertices(
    poly: _Polyline, arcs: dict[int, tuple[float, float, float]], i0: int, i1: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
    """Points, axes, speeds and x axes of the run i0..i1, its ends moved to blend tangent points."""
    P, A, V, X, L = poly.P, poly.A, poly.V, poly.X, poly.L
    RP, RA, RV = P[i0 : i1 + 1].copy(), A[i0 : i1 + 1].copy(), V[i0 : i1 + 1].copy()
    RX = None if X is None else X[i0 : i1 + 1].copy()
    if i0 in arcs:  # run starts at the end of a blend: tangent point on segment i0 -> i0+1
        t = arcs[i0][0]
        RP[0], RA[0], RV[0], x = _on_segment(P, A, V, X, i0, i0 + 1, t / L[i0])
        if RX is not None:
            RX[0] = x
    if i1 in arcs:  # run ends at the start of a blend: tangent point on segment i1-1 -> i1
        t = arcs[i1][0]
        RP[-1], RA[-1], RV[-1], x = _on_segment(P, A, V, X, i1, i1 - 1, t / L[i1 - 1])
        if RX is not None:
            RX[-1] = x
    return RP, RA, RV, RX


def _blend_arc(
    poly: _Polyline,
    arcs: dict[int, tuple[float, float, float]],
    v: int,
    start: _ArcStart,
    a1: np.ndarray,
    v1: float,
    x1: np.ndarray | None,
) -> ClothoidPair:
    """The G2 blend at vertex v from ``start`` to the run that follows (axis a1, speed v1, x x1)."""
    _, _, half = arcs[v]
    p0, a0, v0, x0 = start
    return ClothoidPair(
        p0=p0,
        d1=poly.D[v - 1],
        d2=poly.D[v],
        turn=float(poly.turn[v]),
        half=half,
        a0=a0,
        a1=a1,
        v0=v0,
        v1=v1,
        x0=x0,
        x1=x1,
    )


def _pieces(
    poly: _Polyline,
    joins: dict[int, str],
    arcs: dict[int, tuple[float, float, float]],
    periodic: bool,
) -> list[list[Piece]]:
    """Pieces run by run, in groups: a stop join closes a group (one stop-free segment)."""
    groups: list[list[Piece]] = [[]]
    bounds = [0] + sorted(joins) + [len(poly.P) - 1]
    pending_arc_start: _ArcStart | None = None  # (p, a, v, x) where the last blend arc begins
    for r in range(len(bounds) - 1):
        i0, i1 = bounds[r], bounds[r + 1]
        RP, RA, RV, RX = _run_vertices(poly, arcs, i0, i1)
        arc_in = None
        if i1 in arcs:
            arc_in = (
                RP[-1].copy(),
                RA[-1].copy(),
                float(RV[-1]),
                None if RX is None else RX[-1].copy(),
            )
        if pending_arc_start is not None:
            # the blend arc at vertex i0 ends where this run starts
            x1 = None if RX is None else RX[0].copy()
            groups[-1].append(
                _blend_arc(poly, arcs, i0, pending_arc_start, RA[0].copy(), float(RV[0]), x1)
            )
            pending_arc_start = None
        if (
            np.linalg.norm(RP[-1] - RP[0]) > DUPLICATE_TOL or len(RP) > 2
        ):  # two blends may meet exactly
            # an exact line for two points, else a spline (tangents clamped where given)
            t_start = _clamp(poly, joins, i0, "start") if i0 in joins else None
            t_end = _clamp(poly, joins, i1, "end") if i1 in joins else None
            groups[-1].append(
                _line_piece(RP, RA, RV, RX)
                if len(RP) == 2
                else SplinePiece(RP, RA, RV, RX, t_start, t_end, periodic)
            )
        pending_arc_start = arc_in
        if joins.get(i1) == "stop":
            groups.append([])
    return groups


def _sample_group(pieces: list[Piece], spacing: float) -> tuple[np.ndarray, PieceSamples]:
    """Uniform arc-length samples over a chain of pieces (one stop-free segment)."""
    lengths = np.array([p.length for p in pieces])
    cum = np.r_[0.0, np.cumsum(lengths)]
    total = float(cum[-1])
    m = (
        int(math.ceil(total / spacing * (1.0 - 1e-12))) + 1
    )  # why: exact multiples get no extra sample
    m = max(m, 2)
    if m > _MAX_SAMPLES:
        raise InputError(
            f"expected at most {_MAX_SAMPLES} samples per stroke, found {m} "
            f"(length {total:.6g} m at spacing {spacing:.3g} m)",
            where="spacing",
        )
    s = np.linspace(0.0, total, m)
    idx = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(pieces) - 1)
    out: list[PieceSamples] = []
    order: list[np.ndarray] = []
    for k, piece in enumerate(pieces):
        sel = np.flatnonzero(idx == k)
        if sel.size:
            out.append(piece.eval(s[sel] - cum[k]))
            order.append(sel)
    return s, _merge(out, order, m)


def _merge(parts: list[PieceSamples], order: list[np.ndarray], m: int) -> PieceSamples:
    """Scatter the samples of each piece (``parts``) to their indices ``order`` among m."""
    p = np.empty((m, 3))
    a = np.empty((m, 3))
    t = np.empty((m, 3))
    k = np.empty((m, 3))
    v = np.empty(m)
    has_x = parts[0].x is not None
    x = np.empty((m, 3)) if has_x else None
    for part, sel in zip(parts, order):
        p[sel], a[sel], t[sel], k[sel], v[sel] = part.p, part.a, part.t, part.k, part.v
        if x is not None:
            x[sel] = part.x
    return PieceSamples(p, a, t, k, v, x)


def _corners(
    poly: _Polyline, joins: dict[int, str], arcs: dict[int, tuple[float, float, float]]
) -> tuple[Corner, ...]:
    """The blend and stop joins of the polyline, with their place along it (m) and radius."""
    s_vertex = np.r_[0.0, np.cumsum(poly.L)]
    out = []
    for v in sorted(joins):
        if joins[v] in ("blend", "stop"):
            t, rad, _ = arcs.get(v, (0.0, 0.0, 0.0))
            out.append(Corner(float(s_vertex[v]), rad, float(poly.turn[v]), t, joins[v]))
    return tuple(out)


def _sampled_stroke(
    groups: list[list[Piece]], spacing: float, source: str, with_x: bool
) -> SampledStroke:
    """Sample every group at uniform arc length and join them into one stroke (stops between)."""
    s_parts, samples, segments = [], [], []
    offset, start = 0.0, 0
    for pieces in groups:
        s, smp = _sample_group(pieces, spacing)
        s_parts.append(s + offset)
        samples.append(smp)
        offset += float(s[-1])
        segments.append((start, start + len(s)))
        start += len(s)
    cat = np.concatenate
    x_all = cat([q.x for q in samples]) if with_x else None
    return SampledStroke(
        s=cat(s_parts),
        points=cat([q.p for q in samples]),
        axes=cat([q.a for q in samples]),
        tangent=cat([q.t for q in samples]),
        curvature_vec=cat([q.k for q in samples]),
        speed=cat([q.v for q in samples]),
        segments=tuple(segments),
        source=source,
        x_axis=x_all,
    )


def resample(
    stroke: Stroke,
    spacing: float = 0.001,
    *,
    default_speed: float | None = None,
    corner_angle_deg: float = 20.0,
    corner_rule: str = "blend",
    blend_radius: float = 0.010,
    blend_radii: Mapping[int, float] | None = None,
    max_blend_deviation: float | None = None,
) -> SampledStroke:
    """Resample a stroke uniformly in arc length.

    Parameters
    ----------
    stroke
        The input stroke.
    spacing
        Largest arc-length step between samples, m.  # assumption: default 1 mm, fine enough for
        0.2 mm tracking tolerances (seed 000 Table 8) at spray speeds.  Within each segment the
        step actually used is length / ceil(length / spacing), uniform.
    default_speed
        TCP speed, m/s, used if the stroke gives none (then required).
    corner_angle_deg
        Turn angle between successive input segments above which a vertex is a corner, deg.
        # assumption: 20 deg - a polyline sampled from a smooth curve turns far less per vertex.
    corner_rule
        ``"blend"``: replace each corner by a G2 clothoid-pair blend of smallest radius
        ``blend_radius`` (reduced to fit, see module docstring); ``"stop"``: keep the sharp corner
        and end a segment there.
    blend_radius
        Requested smallest radius of curvature of a blend, m.  # assumption: 10 mm, small
        against a spray fan.
    blend_radii
        Corner index (among ``SampledStroke.corners``) -> requested radius (m) for that corner
        instead of ``blend_radius`` (the corner sizing sets them).
    max_blend_deviation
        Largest distance (m) of a blend from the polyline (the corner tolerance): a blend that
        would leave it further is made smaller.  None: no bound.

    Returns
    -------
    SampledStroke

    Raises
    ------
    InputError
        Bad arguments (non-finite or non-positive spacing/speed/radius, unknown rule, angle outside
        [0, 180) deg, missing default speed, too many samples).

    Notes
    -----
    Runs, straight segments, corners and blend sizing are described in the module docstring.
    A closed stroke (last point = first point) whose closing turn is not a corner and that has no
    other join is interpolated by a periodic spline (smooth through its start).  The spray axis
    (and the gun x axis, if fixed) is interpolated by the same spline parameter and normalised;
    across a blend it is slerped from its value at the blend start to its value at the blend end
    (by arc length).
    The speed is interpolated linearly between input points (no overshoot below zero).
    """
    if not isinstance(stroke, Stroke):
        raise InputError(f"expected a Stroke, found {type(stroke).__name__}", where="stroke")
    spacing = _check_positive(spacing, "spacing")
    blend_radius = _check_positive(blend_radius, "blend_radius")
    ang = _check_corner_angle(corner_angle_deg)
    if corner_rule not in ("blend", "stop"):
        raise InputError(
            f"expected corner_rule 'blend' or 'stop', found {corner_rule!r}", where="corner_rule"
        )
    v_in = _input_speeds(stroke, default_speed)
    poly = _polyline(stroke, v_in, ang)
    joins = _joins(poly, corner_rule)
    arcs = _blend_arcs(poly, joins, blend_radius, blend_radii, max_blend_deviation)
    poly, periodic = _close_periodic(poly, joins, ang)
    groups = _pieces(poly, joins, arcs, periodic)
    out = _sampled_stroke(groups, spacing, stroke.source, poly.X is not None)
    return replace(out, polyline=poly.P, corners=_corners(poly, joins, arcs))


def resample_path(spray_path: SprayPath, *args: Any, **options: Any) -> tuple[SampledStroke, ...]:
    """Resample every stroke of a path; the other arguments are those of :func:`resample` (see it
    for the parameters, their defaults and units).

    Returns
    -------
    tuple of SampledStroke
        One per stroke, in order.
    """
    if not isinstance(spray_path, SprayPath):
        raise InputError(
            f"expected a SprayPath, found {type(spray_path).__name__}", where="spray_path"
        )
    return tuple(resample(st, *args, **options) for st in spray_path.strokes)

"""Distance from the user's own path: the polyline through the stroke's input points.

The user's input is the polyline of a stroke's (deduplicated) input points: straight segments
between waypoints, or for a pattern its own dense points (a circle's 2 mm chords, within
0.0013 mm of the true arc).  :func:`polyline_distance` measures points against it exactly,
vectorised: the polyline is cut into pieces no longer than its mean segment, a KD-tree over the
piece midpoints gives an upper bound (the nearest midpoint) and then only the pieces that can be
nearer (midpoint within that bound plus half a piece) are measured, so long strokes cost
O(K log M), not O(K M); a polyline of a few pieces (waypoints) is measured against every piece.

:class:`PathReference` adds what the planner itself may add to that distance: at a corner blend
(its radius as sized, at most the corner tolerance away) the blend's own deviation, the clothoid
pair's midpoint offset from either line (``Corner.bound``, :mod:`planner.path.blends`); on a
smooth (spline) run the spline's own sag from the chords, measured on the finely resampled
stroke.  Elsewhere (straight
parts) only the tolerance is allowed.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.spatial import cKDTree

from planner.path.stroke import Corner, SampledStroke
from robots.model import Robot

__all__ = [
    "PathReference",
    "corner_entries",
    "deviation_entry",
    "path_reference",
    "polyline_distance",
]


def _pieces(V: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Pieces (a, b) of the polyline V no longer than its mean segment, their segment and the
    arc length (m) at each piece start."""
    L = np.linalg.norm(np.diff(V, axis=0), axis=1)
    h = max(float(L.mean()), 1e-12)
    n_sub = np.maximum(np.ceil(L / h * (1.0 - 1e-12)), 1).astype(int)
    seg = np.repeat(np.arange(L.size), n_sub)
    k = np.arange(seg.size) - np.repeat(np.cumsum(n_sub) - n_sub, n_sub)
    f0 = k / n_sub[seg]
    f1 = (k + 1) / n_sub[seg]
    d = V[1:] - V[:-1]
    a = V[:-1][seg] + f0[:, None] * d[seg]
    b = V[:-1][seg] + f1[:, None] * d[seg]
    s0 = np.r_[0.0, np.cumsum(L)][seg] + f0 * L[seg]
    return a, b, seg, s0


#: Pieces up to which every point is measured against every piece, without the KD-tree (a
#: waypoint polyline): the tree's per-point candidate lists (Python objects) then cost more than
#: the K x M products.  assumption: 24, from CPU times measured on the suite's strokes (tree /
#: every piece): rectangle 4 pieces 3.8 / 0.8 ms, shell 24 pieces 1.4 / 0.8 ms, serpentine 26
#: pieces 32 / 37 ms, rv2fb-rail 56 pieces 0.6 / 0.8 ms; the same arithmetic per pair either
#: way, so the same result.
_EVERY_PIECE_MAX = 24
#: Points per block of the every-piece path (bounds its temporaries to ~10 MB at 64 pieces).
_BLOCK = 4096


def polyline_distance(p: np.ndarray, V: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Distance (m) of points p (K, 3) from the polyline V (N, 3), N >= 2.

    Returns
    -------
    distance, s, segment
        (K,) each: the distance, the arc length (m along the polyline) of the nearest point and
        the index of its segment (V[i] -> V[i + 1]).
    """
    p = np.atleast_2d(np.asarray(p, float))
    if p.shape[0] == 0:
        return np.zeros(0), np.zeros(0), np.zeros(0, dtype=int)
    a, b, seg, s0 = _pieces(np.asarray(V, float))
    ab = b - a
    ll = np.einsum("ij,ij->i", ab, ab)
    if a.shape[0] <= _EVERY_PIECE_MAX:
        blocks = [_every_piece(p[k : k + _BLOCK], a, ab, ll) for k in range(0, len(p), _BLOCK)]
        dist, best, u = (np.concatenate(x) for x in zip(*blocks))
    else:
        dist, best, u = _candidate_pieces(p, a, b, ab, ll)
    s = s0[best] + u * np.sqrt(ll[best])
    return dist, s, seg[best]


def _measured(
    p: np.ndarray, a: np.ndarray, ab: np.ndarray, ll: np.ndarray, row: np.ndarray, piece: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Distance (m) of points ``p[row]`` from pieces ``piece`` and the nearest point's place
    along each piece (0..1), for (point, piece) pairs."""
    u = np.einsum("ij,ij->i", p[row] - a[piece], ab[piece]) / np.maximum(ll[piece], 1e-300)
    u = np.clip(u, 0.0, 1.0)
    return np.linalg.norm(a[piece] + u[:, None] * ab[piece] - p[row], axis=1), u


def _every_piece(
    p: np.ndarray, a: np.ndarray, ab: np.ndarray, ll: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Nearest piece of every point measured against every piece: distance, piece, place; ties
    to the lowest piece, as :func:`_candidate_pieces` (its candidates come sorted).  The pairs
    are broadcast, not gathered; each value is the one :func:`_measured` computes for it."""
    k, m = p.shape[0], a.shape[0]
    d = (p[:, None, :] - a[None, :, :]).reshape(-1, 3)
    ab_pairs = np.broadcast_to(ab, (k, m, 3)).reshape(-1, 3)
    den = np.broadcast_to(np.maximum(ll, 1e-300), (k, m)).reshape(-1)
    u = np.clip(np.einsum("ij,ij->i", d, ab_pairs) / den, 0.0, 1.0).reshape(k, m, 1)
    gap = (a[None, :, :] + u * ab[None, :, :] - p[:, None, :]).reshape(-1, 3)
    dist = np.linalg.norm(gap, axis=1).reshape(k, m)
    best = np.argmin(dist, axis=1)
    rows = np.arange(k)
    return dist[rows, best], best, u[rows, best, 0]


def _candidate_pieces(
    p: np.ndarray, a: np.ndarray, b: np.ndarray, ab: np.ndarray, ll: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Nearest piece of every point by the KD-tree bound (module notes): distance, piece, place."""
    mid = 0.5 * (a + b)
    half = 0.5 * float(np.sqrt(ll.max()))
    tree = cKDTree(mid)
    upper, _ = tree.query(p)  # the nearest midpoint: the distance is at most this
    cand = tree.query_ball_point(p, upper + half + 1e-12)
    counts = np.fromiter((len(c) for c in cand), dtype=int, count=len(cand))
    piece = np.concatenate([np.asarray(c, dtype=int) for c in cand])
    row = np.repeat(np.arange(p.shape[0]), counts)
    dist, u = _measured(p, a, ab, ll, row, piece)
    order = np.lexsort((dist, row))
    first = order[np.r_[0, np.cumsum(counts)[:-1]]]
    return dist[first], piece[first], u[first]


@dataclass(frozen=True)
class PathReference:
    """A stroke's polyline (m), its corners and the deviation the planner's own path may add.

    ``spline_sag``: (N-1,) m, the largest distance of the finely resampled stroke from each
    segment outside the corner blends (0 on straight segments, the chord sag on smooth runs).
    ``points``: (F, 3) m, the finely resampled stroke (points on the user's path, blends
    included), ``points_s`` their arc length along the polyline (m) and ``points_extra`` what
    the planner's path may deviate there (m; the sag of their segment or their blend's bound).
    """

    polyline: np.ndarray
    corners: tuple[Corner, ...]
    spline_sag: np.ndarray
    points: np.ndarray
    points_s: np.ndarray
    points_extra: np.ndarray

    def _extra(self, s: np.ndarray, seg: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
        """What the path may deviate (m) at arc lengths s on segments seg; who is in each blend."""
        extra = self.spline_sag[seg]
        inside = [np.abs(s - c.s) <= c.tangent + 1e-9 for c in self.corners]
        for c, ins in zip(self.corners, inside):
            extra[ins] = np.maximum(extra[ins], c.bound)
        return extra, inside

    def measure(self, p: np.ndarray, tolerance: float) -> tuple[np.ndarray, ...]:
        """Distance (m) of TCP points p (K, 3) from the polyline, the arc length (m) of their
        nearest points, what each may deviate (m: tolerance plus the blend's or the spline's
        own) and the largest distance within each corner's blend (m; a corner with no sample
        inside, as a stop corner whose rest falls between two samples: the largest of the two
        samples nearest to it along the path; NaN without samples)."""
        d, s, seg = polyline_distance(p, self.polyline)
        extra, inside = self._extra(s, seg)
        at_corner = np.full(len(inside), np.nan)
        for k, (c, ins) in enumerate(zip(self.corners, inside)):
            if ins.any():
                at_corner[k] = float(d[ins].max())
            elif d.size:
                at_corner[k] = float(d[np.argsort(np.abs(s - c.s), kind="stable")[:2]].max())
        return d, s, tolerance + extra, at_corner

    def missed(self, p: np.ndarray, tolerance: float) -> tuple[np.ndarray, ...]:
        """Distance (m) of the user's path (``points``) from the TCP's polyline p (K, 3) through
        the output samples (what a controller streaming them passes between samples), their arc
        length (m) and what each may deviate (m).  Catches an output that skips the path between
        samples (a rate too low for the path's curvature)."""
        if p.shape[0] < 2:
            d = np.linalg.norm(self.points - p[:1], axis=1)
        else:
            d, _, _ = polyline_distance(self.points, p)
        return d, self.points_s, tolerance + self.points_extra


def path_reference(fine: SampledStroke) -> PathReference:
    """The reference of a stroke from its fine resampling (which carries polyline and corners)."""
    V = fine.polyline
    d, s, seg = polyline_distance(fine.points, V)
    outside = np.ones(d.size, dtype=bool)
    for c in fine.corners:
        outside &= np.abs(s - c.s) > c.tangent
    sag = np.zeros(V.shape[0] - 1)
    np.maximum.at(sag, seg[outside], d[outside])
    ref = PathReference(V, fine.corners, sag, fine.points, s, np.zeros(s.size))
    return replace(ref, points_extra=ref._extra(s, seg)[0])


def corner_entries(ref: PathReference | None, at_corner: np.ndarray | None) -> list[dict]:
    """Each corner of a stroke for report.json: kind, place (mm along the polyline), turn (deg),
    blend radius, its bound and the TCP's largest deviation within it (mm; None untimed)."""
    if ref is None:
        return []
    return [
        {
            "kind": c.kind,
            "s_mm": c.s * 1000.0,
            "turn_deg": float(np.degrees(c.turn)),
            "blend_radius_mm": c.radius * 1000.0,
            "blend_bound_mm": c.bound * 1000.0,
            "deviation_mm": None
            if at_corner is None or np.isnan(at_corner[k])
            else float(at_corner[k] * 1000.0),
        }
        for k, c in enumerate(ref.corners)
    ]


def deviation_entry(
    ref: PathReference, p: np.ndarray, p_span: np.ndarray, tolerance: float, name: str
) -> dict:
    """A stroke's deviation from the user's polyline for report.json (mm): the largest, the
    corners, and ``off_path``, where it goes furthest beyond what it may deviate (None when it
    never does).  Measured both ways: the output samples from the polyline and the user's path
    from the polyline through the output samples.

    ``p``: TCP positions (K, 3), m, of the output samples on the stroke; ``p_span``: the same with
    one sample either side (the stroke's ends lie between samples); ``tolerance`` m; ``name`` the
    stroke in messages.
    """
    d, s, allowed, at_corner = ref.measure(p, tolerance)
    out = {
        "max_tcp_deviation_mm": float(d.max() * 1000) if d.size else 0.0,
        "corners": corner_entries(ref, at_corner),
        "off_path": None,
    }
    if p.shape[0]:  # and the user's path from the output's polyline (samples skipping it)
        missed = ref.missed(p_span, tolerance)
        out["max_path_missed_mm"] = float(missed[0].max() * 1000)
        d, s, allowed = (np.r_[a, b] for a, b in zip((d, s, allowed), missed))
    excess = d - allowed
    if d.size and excess.max() > 1e-12:
        k = int(np.argmax(excess))
        more = allowed[k] - tolerance > 1e-12
        out["off_path"] = {
            "s_mm": float(s[k] * 1000),
            "deviation_mm": float(d[k] * 1000),
            "allowed_mm": float(allowed[k] * 1000),
            "tolerance_mm": tolerance * 1000,
            "reason": f"TCP leaves the input path of {name} at s = {s[k] * 1000:.1f} mm along "
            f"it by {d[k] * 1000:.3g} mm (tolerance {tolerance * 1000:g} mm"
            + (f", {allowed[k] * 1000:.3g} mm allowed there" if more else "")
            + ")",
        }
    return out


def unique_samples(sampled: SampledStroke) -> tuple[np.ndarray, list[tuple[int, int]]]:
    """Indices of distinct samples (stop corners appear twice) and the segments on them."""
    keep = np.ones(sampled.s.size, dtype=bool)
    keep[1:] = np.diff(sampled.s) > 0
    new_index = np.cumsum(keep) - 1
    segs = []
    for a, b in sampled.segments:
        segs.append((int(new_index[a]), int(new_index[b - 1]) + 1))
    return np.nonzero(keep)[0], segs


class _Piecewise:
    """C2 splines of values (N, 3) over arc lengths s (N,), one per segment ``[a, b)`` (the pieces
    between stop corners share their corner sample): evaluated like one CubicSpline."""

    def __init__(self, s: np.ndarray, values: np.ndarray, segs: list[tuple[int, int]]) -> None:
        self.bounds = np.array([s[a] for a, _ in segs[1:]])
        self.splines = [CubicSpline(s[a:b], values[a:b], axis=0) for a, b in segs]

    def __call__(self, x: np.ndarray, nu: int = 0) -> np.ndarray:
        x = np.asarray(x, float)
        which = np.searchsorted(self.bounds, x, side="right")
        out = np.empty(x.shape + (3,))
        for g, spline in enumerate(self.splines):
            sel = which == g
            if sel.any():
                out[sel] = spline(x[sel], nu)
        return out


#: Points of the coarse search for the nearest point of a stroke's spline within one sample
#: spacing of a sample (before Newton's method refines it). assumption: 9 (ds / 4 apart: the
#: distance to a spline whose curvature radius is above ds has one minimum in each piece).
_COARSE = 9
#: Newton steps of the projection onto the spline. assumption: 3 (from ds / 8 the error falls
#: quadratically: below 1e-12 m after three on the bench's paths, measured).
_NEWTON_STEPS = 3


def _newton_projection(path, p: np.ndarray, c: np.ndarray, lo: np.ndarray, hi: np.ndarray):
    """Arc lengths (K,) of the nearest points of the spline ``path`` to ``p`` (K, 3), by Newton's
    method on d/dc |path(c) - p|^2 / 2 = 0 from ``c`` (K,), each kept within [lo, hi]."""
    for _ in range(_NEWTON_STEPS):
        r = path(c) - p
        t1, t2 = path(c, 1), path(c, 2)
        grad = np.sum(r * t1, axis=1)
        curv = np.sum(t1 * t1, axis=1) + np.sum(r * t2, axis=1)
        step = np.where(curv > 0.0, -grad / np.where(curv > 0.0, curv, 1.0), 0.0)
        c = np.clip(c + step, lo, hi)
    return c


def tcp_deviation(
    robot: Robot, t: np.ndarray, q: np.ndarray, sp_: Any
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Distance (m) and spray-axis angle (rad) of the output samples on a stroke from the
    resampled path (the user's own path: :mod:`planner.path.deviation`).

    Each output sample in [t_start, t_end] is compared with the nearest point of the resampled
    stroke (its C2 spline, refined around the nearest sample), independently of the time law.

    Returns
    -------
    times, distance, axis_angle, speed
        For the samples on the stroke; ``speed`` is |J qd| (m/s) where available (NaN otherwise).
    """
    on = (t >= sp_.t_start - 1e-12) & (t <= sp_.t_end + 1e-12)
    T = robot.fk(q[on])
    p = T[:, :3, 3]
    keep, segs = unique_samples(sp_.sampled)
    s = sp_.sampled.s[keep]
    pts = sp_.sampled.points[keep]
    axes = sp_.sampled.axes[keep]
    # nearest sample, then the nearest point of the stroke's C2 spline within one sample of it
    from scipy.spatial import cKDTree

    path = _Piecewise(s, pts, segs)  # one spline per stop-free segment (none across a stop)
    axis_spline = _Piecewise(s, axes, segs)
    # several nearest samples: on a closed stroke the start and the end are the same point
    _, kk = cKDTree(pts).query(p, k=min(4, len(s)))
    kk = np.atleast_2d(kk.T).T if kk.ndim == 1 else kk
    ds = np.diff(s).max() if s.size > 1 else 0.0
    u = np.linspace(-1.0, 1.0, _COARSE)
    rows = np.arange(p.shape[0])
    best = np.full(p.shape[0], np.inf)
    best_c = np.zeros(p.shape[0])
    for col in range(kk.shape[1]):
        lo = np.maximum(s[kk[:, col]] - ds, s[0])
        hi = np.minimum(s[kk[:, col]] + ds, s[-1])
        cand = np.clip(s[kk[:, col]][:, None] + u[None, :] * ds, s[0], s[-1])
        d = np.linalg.norm(path(cand) - p[:, None, :], axis=2)
        c = _newton_projection(path, p, cand[rows, np.argmin(d, axis=1)], lo, hi)
        # remove the along-track part of the residual (what the Newton steps leave of it)
        resid = p - path(c)
        tangent = path(c, 1)
        tangent /= np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-30)
        interior = ((c > s[0]) & (c < s[-1]))[:, None]  # beyond an end the full distance counts
        resid -= interior * np.sum(resid * tangent, axis=1, keepdims=True) * tangent
        dist = np.linalg.norm(resid, axis=1)
        better = dist < best
        best = np.where(better, dist, best)
        best_c = np.where(better, c, best_c)
    best_axis = axis_spline(best_c)
    best_axis /= np.linalg.norm(best_axis, axis=1, keepdims=True)
    cosang = np.clip(np.sum(T[:, :3, 2] * best_axis, axis=1), -1.0, 1.0)
    angle = np.arccos(cosang)
    return t[on], best, angle, p

"""Corner rule ``"split"``: strokes cut at their sharp corners, with gun-off overruns, as painters
raster.

A stroke is cut at every vertex whose turn exceeds the corner angle (the corners rule ``"blend"``
would round).  Each part runs on, gun off, for ``overrun`` beyond its cut end along its last
segment, and the next part starts ``overrun`` before its cut start along its first segment; the
move between them (a Ruckig turn-around, gun off) happens outside the painted area.  The original
ends of the stroke get no overrun.  The overruns are straight continuations, so the spraying part
of each piece is exactly the user's segment run.

In: a :class:`~planner.path.stroke.Stroke`, the corner angle (deg) and the overrun (m).  Out: the
parts as strokes, each with the arc-length range (m) where the gun sprays.
"""

from __future__ import annotations

import numpy as np

from planner.path.stroke import DUPLICATE_TOL, Stroke

__all__ = ["split_stroke"]


def _cut_vertices(points: np.ndarray, corner_angle_deg: float) -> list[int]:
    """Indices of the vertices of ``points`` (deduplicated) turning more than the corner angle."""
    d = np.diff(points, axis=0)
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    cos_turn = np.clip(np.einsum("ij,ij->i", d[:-1], d[1:]), -1.0, 1.0)
    turn = np.degrees(np.arccos(cos_turn))
    return [int(k) + 1 for k in np.flatnonzero(turn > corner_angle_deg)]


def _rows(a: np.ndarray | None, idx: np.ndarray) -> np.ndarray | None:
    return None if a is None else a[idx]


def split_stroke(
    stroke: Stroke, corner_angle_deg: float, overrun: float
) -> list[tuple[Stroke, tuple[float, float]]]:
    """The parts of ``stroke`` between its sharp corners, each with its spraying range.

    Parameters
    ----------
    stroke
        The user's stroke.
    corner_angle_deg
        Turns above this (deg) are cut.
    overrun
        Gun-off run (m) beyond each cut end and before each cut start.

    Returns
    -------
    list of (Stroke, (s_on, s_off))
        The parts in order; ``s_on``, ``s_off`` (m) the arc length along the part where the gun
        is on (the overruns are outside it).  A stroke without sharp corners is returned whole.
    """
    keep = np.r_[True, np.linalg.norm(np.diff(stroke.points, axis=0), axis=1) > DUPLICATE_TOL]
    idx_all = np.flatnonzero(keep)
    P = stroke.points[idx_all]
    if P.shape[0] < 3:
        return [(stroke, (0.0, _length(P)))]
    cuts = _cut_vertices(P, corner_angle_deg)
    if not cuts:
        return [(stroke, (0.0, _length(P)))]
    bounds = [0, *cuts, P.shape[0] - 1]
    parts = []
    for k in range(len(bounds) - 1):
        idx = idx_all[bounds[k] : bounds[k + 1] + 1]
        pts = stroke.points[idx]
        head = overrun if k > 0 else 0.0
        tail = overrun if k < len(bounds) - 2 else 0.0
        parts.append((_extended(stroke, idx, pts, head, tail, k), (head, head + _length(pts))))
    return parts


def _length(P: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(P, axis=0), axis=1).sum())


def _extended(
    stroke: Stroke, idx: np.ndarray, pts: np.ndarray, head: float, tail: float, k: int
) -> Stroke:
    """The part ``idx`` of ``stroke`` with ``head`` / ``tail`` m of straight overrun added."""
    rows = list(idx)
    new_pts = [pts]
    if head > 0.0:
        d = pts[1] - pts[0]
        new_pts.insert(0, (pts[0] - head * d / np.linalg.norm(d))[None, :])
        rows.insert(0, idx[0])
    if tail > 0.0:
        d = pts[-1] - pts[-2]
        new_pts.append((pts[-1] + tail * d / np.linalg.norm(d))[None, :])
        rows.append(idx[-1])
    r = np.asarray(rows)
    source = f"{stroke.source or 'stroke'} part {k + 1}"
    return Stroke(
        points=np.vstack(new_pts),
        axes=stroke.axes[r],
        speed=_rows(stroke.speed, r),
        x_axis=_rows(stroke.x_axis, r),
        source=source,
    )

"""The checker's own geometry of a waypoint path: strokes, point-segment distances, corners.

In: waypoints (m, world frame) and TCP positions.  Out: distances (m), segment parameters and the
corners a blend may cut.  The path is the polyline through the waypoints of each stroke (the
checker does not re-create the planner's spline).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from planner.checks.options import CheckOptions
from robots.errors import InputError

__all__ = ["path_strokes", "seg_dist", "exempt_corners", "polyline_distance"]


def path_strokes(path: Any) -> list[np.ndarray] | None:
    """Waypoint arrays (N, 3) per stroke, consecutive duplicates removed, or None."""
    if path is None:
        return None
    if hasattr(path, "strokes"):
        raw = [s.points for s in path.strokes]
    elif isinstance(path, np.ndarray) and path.ndim == 2:
        raw = [path]
    else:
        raw = list(path)
    out = []
    for i, pts in enumerate(raw):
        try:
            a = np.asarray(pts, dtype=float)
        except (TypeError, ValueError):
            raise InputError("expected (N, 3) waypoint arrays", where=f"path stroke {i}") from None
        if a.ndim != 2 or a.shape[1] != 3 or a.shape[0] < 1 or not np.isfinite(a).all():
            raise InputError(
                f"expected a finite (N, 3) waypoint array, found shape {a.shape}",
                where=f"path stroke {i}",
            )
        keep = np.r_[True, np.linalg.norm(np.diff(a, axis=0), axis=1) > 1e-9]
        out.append(a[keep])
    if not out:
        raise InputError("expected at least one stroke", where="path")
    return out


def seg_dist(x: np.ndarray, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance from points x to segments a-b (rows broadcast) and the segment parameter."""
    ab = b - a
    L2 = np.einsum("...i,...i->...", ab, ab)
    u = np.einsum("...i,...i->...", x - a, ab) / np.where(L2 > 0, L2, 1.0)
    u = np.clip(np.where(L2 > 0, u, 0.0), 0.0, 1.0)
    d = np.linalg.norm(x - (a + u[..., None] * ab), axis=-1)
    return d, u


def exempt_corners(w: np.ndarray, opts: CheckOptions) -> tuple[np.ndarray, np.ndarray]:
    """Waypoints a blend may cut by more than path_tol, and their tangent lengths (m)."""
    n = w.shape[0]
    exempt = np.zeros(n, dtype=bool)
    zone = np.zeros(n)
    if n < 3 or opts.blend_radius <= 0:
        return exempt, zone
    seg = np.diff(w, axis=0)
    L = np.linalg.norm(seg, axis=1)
    e = seg / L[:, None]
    cos = np.clip(np.einsum("ij,ij->i", e[:-1], e[1:]), -1.0, 1.0)
    theta = np.arccos(cos)  # turn angle at interior waypoints 1..n-2
    half = 0.5 * theta
    with np.errstate(divide="ignore"):
        cut = opts.blend_radius * (1.0 / np.maximum(np.cos(half), 1e-12) - 1.0)
        tangent = np.minimum(
            opts.blend_radius * np.tan(np.minimum(half, 1.5)), 0.5 * np.minimum(L[:-1], L[1:])
        )
    ex = cut > opts.path_tol
    exempt[1:-1] = ex
    zone[1:-1] = np.where(ex, tangent + opts.path_tol, 0.0)
    return exempt, zone


def polyline_distance(x: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Distance (m) from points x (K, 3) to the polyline through w (N, 3).

    Candidates: the segments next to the 8 nearest vertices of the polyline densified to
    0.5 mm (assumption: exact when the curvature radius of the waypoints is >> 0.5 mm).
    """
    from scipy.spatial import cKDTree

    if w.shape[0] == 1:
        return np.linalg.norm(x - w[0], axis=1)
    seg = np.diff(w, axis=0)
    L = np.linalg.norm(seg, axis=1)
    n_sub = np.maximum(np.ceil(L / 5e-4).astype(int), 1)
    owner = np.repeat(np.arange(L.size), n_sub)
    frac = np.concatenate([np.arange(n) / n for n in n_sub]) if n_sub.sum() < 2_000_000 else None
    if frac is None:
        raise InputError(
            f"expected a path of at most 1 km of polyline, found {L.sum():.4g} m", where="path"
        )
    verts = w[owner] + frac[:, None] * seg[owner]
    verts = np.vstack([verts, w[-1]])
    owner = np.r_[owner, L.size - 1]
    k = min(8, verts.shape[0])
    _, idx = cKDTree(verts).query(x, k=k)
    idx = idx.reshape(x.shape[0], k)
    cand = np.concatenate(
        [owner[idx], np.maximum(owner[idx] - 1, 0), np.minimum(owner[idx] + 1, L.size - 1)], axis=1
    )
    d, _ = seg_dist(x[:, None, :], w[cand], w[cand + 1])
    return d.min(axis=1)

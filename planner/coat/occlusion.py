"""Self-occlusion: is the segment from the gun to a vertex blocked by the part's own triangles?

A vectorised Moeller-Trumbore test on (ray, triangle) pairs.  The candidate pairs are cut down
with a grid in the gun's view: targets and triangles are projected through the gun onto a plane
normal to the mean view direction, binned on a grid over the targets, and a ray is tested only
against the triangles whose projected bounding box overlaps its cell.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from planner.coat.surface import Surface

__all__ = ["Occluder"]

#: Largest number of (ray, triangle) pairs tested at once (memory: about 200 bytes each).
_PAIRS = 1_000_000
#: Relative tolerance on the ray parameter (a hit at the target itself is no occlusion).
_EPS = 1e-6


class Occluder:
    """Ray tests against the triangles of ``surface``."""

    def __init__(self, surface: Surface) -> None:
        self.surface = surface
        self.tri = surface.vertices[surface.faces]  # (F, 3, 3)
        cen = self.tri.mean(axis=1)
        self.radius = float(np.linalg.norm(self.tri - cen[:, None], axis=2).max())
        self.tree = cKDTree(cen)

    def _candidates(self, origin: np.ndarray, pts: np.ndarray) -> np.ndarray:
        """Triangles near the segments from ``origin`` to ``pts``."""
        c = 0.5 * (origin + pts.mean(axis=0))
        r = float(np.linalg.norm(np.vstack([pts, origin[None]]) - c, axis=1).max())
        return np.asarray(self.tree.query_ball_point(c, r + self.radius), dtype=np.int64)

    def visible(self, origin: np.ndarray, targets: np.ndarray) -> np.ndarray:
        """1.0 for each vertex index in ``targets`` that sees ``origin`` (m), else 0.0."""
        pts = self.surface.vertices[targets]
        out = np.ones(targets.size)
        if targets.size == 0:
            return out
        cand = self._candidates(origin, pts)
        if cand.size == 0:
            return out
        view = pts.mean(axis=0) - origin
        view /= np.linalg.norm(view)
        e1 = np.cross(view, [1.0, 0.0, 0.0] if abs(view[0]) < 0.9 else [0.0, 1.0, 0.0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(view, e1)
        basis = np.stack([e1, e2, view])  # (3, 3)
        pairs = self._pairs(origin, pts, cand, basis)
        if pairs is None:
            return out
        ray, tri = pairs
        for a in range(0, ray.size, _PAIRS):
            r, f = ray[a : a + _PAIRS], tri[a : a + _PAIRS]
            own = np.any(self.surface.faces[f] == targets[r][:, None], axis=1)
            hit = _hits(origin, pts[r], self.tri[f]) & ~own
            out[r[hit]] = 0.0
        return out

    def _pairs(self, origin, pts, cand, basis) -> tuple[np.ndarray, np.ndarray] | None:
        """(ray index, triangle index) pairs whose projected cells overlap."""
        dp = (pts - origin) @ basis.T
        ab = dp[:, :2] / dp[:, 2:3]
        dt = (self.tri[cand] - origin) @ basis.T  # (C, 3, 3)
        depth = dt[..., 2]
        keep = depth.max(axis=1) > 0.0  # entirely behind the gun: cannot cross a segment
        cand, dt, depth = cand[keep], dt[keep], depth[keep]
        if cand.size == 0:
            return None
        straddle = depth.min(axis=1) <= 1e-9
        tab = dt[..., :2] / np.where(depth > 1e-9, depth, 1.0)[..., None]
        lo, hi = ab.min(axis=0), ab.max(axis=0)
        g = int(np.clip(np.sqrt(pts.shape[0] / 2.0), 1, 256))  # assumption: ~2 rays per cell
        size = np.maximum((hi - lo) / g, 1e-12)
        cell_xy = np.clip(((ab - lo) / size).astype(np.int64), 0, g - 1)
        cell = cell_xy[:, 0] * g + cell_xy[:, 1]
        t_lo = np.clip(np.floor((tab.min(axis=1) - lo) / size), 0, g - 1).astype(np.int64)
        t_hi = np.clip(np.floor((tab.max(axis=1) - lo) / size), 0, g - 1).astype(np.int64)
        outside = (tab.max(axis=1) < lo).any(axis=1) | (tab.min(axis=1) > hi).any(axis=1)
        t_lo[straddle], t_hi[straddle] = 0, g - 1
        ok = ~outside | straddle
        cand, t_lo, t_hi = cand[ok], t_lo[ok], t_hi[ok]
        # (triangle, cell) pairs
        nx, ny = t_hi[:, 0] - t_lo[:, 0] + 1, t_hi[:, 1] - t_lo[:, 1] + 1
        cnt = nx * ny
        ti = np.repeat(np.arange(cand.size), cnt)
        local = np.arange(ti.size) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        cx = t_lo[ti, 0] + local // ny[ti]
        cy = t_lo[ti, 1] + local % ny[ti]
        pc = cx * g + cy
        # (triangle, ray) pairs: every ray of each pair's cell
        order = np.argsort(cell, kind="stable")
        per_cell = np.bincount(cell, minlength=g * g)
        start = np.cumsum(per_cell) - per_cell
        k = per_cell[pc]
        tj = np.repeat(ti, k)
        offs = np.arange(tj.size) - np.repeat(np.cumsum(k) - k, k)
        rays = order[np.repeat(start[pc], k) + offs]
        return rays, cand[tj]


def _hits(origin: np.ndarray, pts: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Moeller-Trumbore: does the segment origin -> pts[i] cross triangle tri[i] before pts[i]?"""
    d = pts - origin
    a, e1, e2 = tri[:, 0], tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    pvec = np.cross(d, e2)
    det = np.sum(e1 * pvec, axis=1)
    ok = np.abs(det) > 1e-18
    inv = np.divide(1.0, det, out=np.zeros_like(det), where=ok)
    tvec = origin - a
    u = np.sum(tvec * pvec, axis=1) * inv
    qvec = np.cross(tvec, e1)
    v = np.sum(d * qvec, axis=1) * inv
    t = np.sum(e2 * qvec, axis=1) * inv
    return ok & (u >= 0.0) & (v >= 0.0) & (u + v <= 1.0) & (t > _EPS) & (t < 1.0 - _EPS)

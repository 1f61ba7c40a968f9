"""Obstacles compiled for batched exact queries: the mesh hierarchy and the box frame.

Mesh acceleration: a bounding-sphere hierarchy (median splits, leaves of :data:`LEAF_SIZE`
triangles) is traversed for all queries at once, level by level, pruning nodes whose lower bound
exceeds the query's threshold, which shrinks to the distance of each visited node's
representative vertex (a surface point: an upper bound); see :class:`_CompiledMesh`.
"""

from __future__ import annotations

import numpy as np
import trimesh

from planner.collision.geometry import (
    _bary,
    _dot,
    _seg_point,
    _seg_tri,
    _triangles,
    _unit,
    _winding_number,
)
from planner.collision.obstacles import BoxObstacle

#: Triangles per leaf of the mesh hierarchy. assumption: on the shell example (15 360 triangles)
#: leaves of 8 and 16 ran within 10 % of each other, 32 was 45 % slower on the minimum query.
LEAF_SIZE = 16


class _CompiledMesh:
    """A mesh prepared for batched exact queries: sphere hierarchy, pseudo-normals.

    Query = branch and bound over a binary hierarchy of bounding spheres, for all queries at once,
    level by level: a node is dropped when its lower bound (the larger of the sphere bound and the
    distance to the node's slab around its mean normal) exceeds the query's threshold; the
    threshold shrinks to the distance of the node's representative vertex (a surface point, so
    an upper bound).  The triangles of the surviving leaves get a per-triangle lower bound
    (bounding sphere, supporting plane); the one with the smallest bound is evaluated exactly,
    then every other triangle whose bound does not exceed that value.
    """

    def __init__(self, mesh: trimesh.Trimesh):
        self.tri = _triangles(mesh)  # (F, 3, 3)
        self.watertight = bool(mesh.is_watertight and mesh.is_winding_consistent)
        self.lo = np.asarray(mesh.vertices).min(axis=0)
        self.hi = np.asarray(mesh.vertices).max(axis=0)
        tc = self.tri.mean(axis=1)
        self.tri_center = tc
        self.tri_radius = np.max(np.linalg.norm(self.tri - tc[:, None, :], axis=2), axis=1)
        self.tri_normal, self.tri_nok = _unit(
            np.cross(self.tri[:, 1] - self.tri[:, 0], self.tri[:, 2] - self.tri[:, 0]), 0.0
        )
        self._build_hierarchy()
        if self.watertight:
            self._pseudo_normals(mesh)

    def _build_hierarchy(self) -> None:
        tri = self.tri
        cent = tri.mean(axis=1)
        order: list[int] = []
        centers, radii, left, right, start, stop = [], [], [], [], [], []
        fn_area = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])  # 2 x area x normal
        normals, thick, reps = [], [], []

        def node(ids: np.ndarray) -> int:
            k = len(centers)
            pts = tri[ids].reshape(-1, 3)
            lo, hi = pts.min(axis=0), pts.max(axis=0)
            c = 0.5 * (lo + hi)
            dist = np.linalg.norm(pts - c, axis=1)
            centers.append(c)
            radii.append(float(dist.max()))
            reps.append(pts[int(np.argmin(dist))])
            # slab |nrm . (x - c)| <= thickness around the mean normal: tight for flat patches
            nsum = fn_area[ids].sum(axis=0)
            nl = np.linalg.norm(nsum)
            nrm = nsum / nl if nl > 0 else np.array([0.0, 0.0, 1.0])
            normals.append(nrm)
            thick.append(float(np.max(np.abs((pts - c) @ nrm))))
            left.append(-1)
            right.append(-1)
            start.append(-1)
            stop.append(-1)
            if ids.size <= LEAF_SIZE:
                start[k] = len(order)
                order.extend(ids.tolist())
                stop[k] = len(order)
                return k
            cc = cent[ids]
            axis = int(np.argmax(cc.max(axis=0) - cc.min(axis=0)))
            srt = ids[np.argsort(cc[:, axis], kind="stable")]
            half = srt.size // 2
            left[k] = node(srt[:half])
            right[k] = node(srt[half:])
            return k

        node(np.arange(tri.shape[0]))
        self.order = np.array(order, dtype=int)
        self.center = np.array(centers)
        self.radius = np.array(radii)
        self.rep = np.array(reps)
        self.normal = np.array(normals)
        self.thick = np.array(thick)
        self.left = np.array(left)
        self.right = np.array(right)
        self.start = np.array(start)
        self.count = np.array(stop) - self.start
        # nodes of depth <= 5 for the cheap upper bound
        depth = np.zeros(len(centers), dtype=int)
        for k in range(len(centers)):
            if self.left[k] >= 0:
                depth[self.left[k]] = depth[self.right[k]] = depth[k] + 1
        self._coarse = np.nonzero(depth <= 5)[0]

    def _pseudo_normals(self, mesh: trimesh.Trimesh) -> None:
        faces = np.asarray(mesh.faces)
        fn = self.tri_normal.copy()
        if mesh.volume < 0.0:  # why: pseudo-normals must point outwards
            fn = -fn
        self.face_normal = fn
        ang = np.asarray(mesh.face_angles)
        vn = np.zeros((len(mesh.vertices), 3))
        np.add.at(vn, faces, ang[..., None] * fn[:, None, :])
        self.vertex_normal = vn
        # edge k of a face joins local vertices k and k+1
        e = np.stack([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]], axis=1).reshape(-1, 2)
        key = np.sort(e, axis=1)
        _, inv = np.unique(key, axis=0, return_inverse=True)
        inv = inv.ravel()
        sums = np.zeros((inv.max() + 1, 3))
        np.add.at(sums, inv, np.repeat(fn, 3, axis=0))
        self.edge_normal = sums[inv].reshape(-1, 3, 3)
        self.faces = faces

    def upper_bound(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:
        """Cheap upper bound (Q,) of the core segments' distance: the nearest representative
        vertex of the hierarchy's top nodes (vertices are surface points)."""
        R = self.rep[self._coarse]
        out = np.full(A.shape[0], np.inf)
        for lo in range(0, A.shape[0], 4096):
            a, b = A[lo : lo + 4096, None, :], B[lo : lo + 4096, None, :]
            out[lo : lo + 4096] = _seg_point(a, b, R[None]).min(axis=1)
        return out

    def _bounds(
        self,
        A: np.ndarray,
        B: np.ndarray,
        center: np.ndarray,
        radius: np.ndarray,
        normal: np.ndarray,
        thick: np.ndarray,
    ) -> np.ndarray:
        """Lower bound of the unsigned segment distance to pieces inside the ball (center,
        radius) and the slab |normal . (x - center)| <= thick.

        For segment points x(t) and piece points z, |x - z|^2 = (normal part)^2 + (in-plane
        part)^2 >= (h_min - thick)_+^2 + (e_min - radius)_+^2, with h_min the smallest distance
        of the segment to the mid-plane and e_min the in-plane distance of the projected segment
        to the centre (each minimised over t separately, which only lowers the bound)."""
        sph = _seg_point(A, B, center) - radius
        sa, sb = _dot(A - center, normal), _dot(B - center, normal)
        h = np.where(sa * sb > 0.0, np.minimum(np.abs(sa), np.abs(sb)), 0.0)
        e = _seg_point(A - sa[:, None] * normal, B - sb[:, None] * normal, center)
        hh = np.maximum(h - thick, 0.0)
        ee = np.maximum(e - radius, 0.0)
        return np.maximum(sph, np.sqrt(hh * hh + ee * ee))

    def query(
        self, A: np.ndarray, B: np.ndarray, thr: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Signed distance of core segments (Q,) with thresholds thr (Q,) on the core distance.

        Returns (sd, n, c, y, exact): sd exact where ``exact`` (always when the unsigned
        distance is <= thr), else sd = thr (a lower bound).  Thresholds below 0 act as 0 so that
        every penetration is evaluated."""
        thr = np.maximum(np.asarray(thr, dtype=float).copy(), 0.0)
        sd, n, c, y, exact = self._query(A, B, thr)
        if self.watertight:
            # a core inside the closed mesh that is far from its surface was pruned: redo it
            mid = 0.5 * (A + B)
            inbox = ~exact & np.all((mid >= self.lo) & (mid <= self.hi), axis=1)
            if inbox.any():
                k = np.nonzero(inbox)[0]
                r = self._query(A[k], B[k], np.full(k.size, np.inf))
                for arr, val in zip((sd, n, c, y, exact), r):
                    arr[k] = val
        return sd, n, c, y, exact

    def _query(
        self, A: np.ndarray, B: np.ndarray, thr: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        Q = A.shape[0]
        thr = thr.copy()
        lq, ln = self._surviving_leaves(A, B, thr)
        sd = thr.copy()
        n = np.zeros((Q, 3))
        c = 0.5 * (A + B)
        y = c.copy()
        exact = np.zeros(Q, dtype=bool)
        if lq.size == 0:
            return sd, n, c, y, exact
        pq, pt, lb = self._leaf_triangles(A, B, thr, lq, ln)
        qi, ss, nn, cc, yy, tt = self._nearest_triangles(A, B, thr, pq, pt, lb)
        sd[qi], n[qi], c[qi], y[qi] = ss, nn, cc, yy
        exact[qi] = True
        if self.watertight:
            self._inside(qi, tt, sd, n, c, y)
        return sd, n, c, y, exact

    def _surviving_leaves(
        self, A: np.ndarray, B: np.ndarray, thr: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Traverse the hierarchy level by level for all queries; ``thr`` (Q,) shrinks in place to
        the representative vertices' distances.  Returns (query, leaf node) of the leaves kept."""
        fq = np.arange(A.shape[0])
        fn = np.zeros(A.shape[0], dtype=int)
        leaf_q, leaf_n = [], []
        while fq.size:
            a, b = A[fq], B[fq]
            np.minimum.at(thr, fq, _seg_point(a, b, self.rep[fn]))
            lb = self._bounds(
                a, b, self.center[fn], self.radius[fn], self.normal[fn], self.thick[fn]
            )
            keep = lb <= thr[fq]
            fq, fn = fq[keep], fn[keep]
            is_leaf = self.left[fn] < 0
            leaf_q.append(fq[is_leaf])
            leaf_n.append(fn[is_leaf])
            iq, inn = fq[~is_leaf], fn[~is_leaf]
            fq = np.concatenate([iq, iq])
            fn = np.concatenate([self.left[inn], self.right[inn]])
        return np.concatenate(leaf_q), np.concatenate(leaf_n)

    def _leaf_triangles(
        self, A: np.ndarray, B: np.ndarray, thr: np.ndarray, lq: np.ndarray, ln: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The triangles of the surviving leaves whose lower bound (bounding sphere, supporting
        plane) does not exceed the threshold: (query, triangle, bound m)."""
        cnt = self.count[ln]
        pq = np.repeat(lq, cnt)
        offs = np.arange(pq.size) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        pt = self.order[np.repeat(self.start[ln], cnt) + offs]
        lb = self._bounds(
            A[pq],
            B[pq],
            self.tri_center[pt],
            self.tri_radius[pt],
            np.where(self.tri_nok[pt, None], self.tri_normal[pt], 0.0),
            np.zeros(pt.size),
        )
        keep = lb <= thr[pq]
        return pq[keep], pt[keep], lb[keep]

    def _nearest_triangles(
        self,
        A: np.ndarray,
        B: np.ndarray,
        thr: np.ndarray,
        pq: np.ndarray,
        pt: np.ndarray,
        lb: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Exact distances of the candidate triangles, smallest bound first.  Returns, per query
        with a candidate, (query, sd m, normal, core point, surface point, triangle)."""
        # phase 1: the smallest bound of each query, exactly
        o = np.lexsort((lb, pq))
        pq, pt, lb = pq[o], pt[o], lb[o]
        first = np.ones(pq.size, dtype=bool)
        first[1:] = pq[1:] != pq[:-1]
        T = self.tri[pt[first]]
        s1, n1, c1, y1 = _seg_tri(A[pq[first]], B[pq[first]], T[:, 0], T[:, 1], T[:, 2])
        q1 = pq[first]
        thr2 = thr.copy()
        thr2[q1] = np.maximum(np.minimum(thr[q1], s1), 0.0)
        # phase 2: every other triangle that may be closer (or also touching)
        rest = ~first & (lb <= thr2[pq])
        T = self.tri[pt[rest]]
        s2, n2, c2, y2 = _seg_tri(A[pq[rest]], B[pq[rest]], T[:, 0], T[:, 1], T[:, 2])
        qq = np.concatenate([q1, pq[rest]])
        ss = np.concatenate([s1, s2])
        nn = np.concatenate([n1, n2])
        cc = np.concatenate([c1, c2])
        yy = np.concatenate([y1, y2])
        tt = np.concatenate([pt[first], pt[rest]])
        o = np.lexsort((ss, qq))
        qq, ss, nn, cc, yy, tt = qq[o], ss[o], nn[o], cc[o], yy[o], tt[o]
        first = np.ones(qq.size, dtype=bool)
        first[1:] = qq[1:] != qq[:-1]
        return qq[first], ss[first], nn[first], cc[first], yy[first], tt[first]

    def _inside(
        self,
        qi: np.ndarray,
        tri_id: np.ndarray,
        sd: np.ndarray,
        n: np.ndarray,
        c: np.ndarray,
        y: np.ndarray,
    ) -> None:
        """Flip to a negative distance the queries whose core lies inside the closed mesh."""
        pos = sd[qi] > 0.0
        if not pos.any():
            return
        q, t = qi[pos], tri_id[pos]
        T = self.tri[t]
        bu, bv, bw, ok = _bary(y[q], T[:, 0], T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
        bar = np.stack([bu, bv, bw], axis=1)
        tol = 1e-9  # assumption: barycentric tolerance for "on an edge / a vertex"
        small = bar <= tol
        nsmall = small.sum(axis=1)
        pn = self.face_normal[t].copy()
        # one coordinate ~0: on the edge opposite that vertex (local edge (k+1) % 3 ... see below)
        e1 = nsmall == 1
        if e1.any():
            zero = np.argmax(small[e1], axis=1)
            edge = (zero + 1) % 3  # u~0 -> edge v1-v2 (1), v~0 -> v2-v0 (2), w~0 -> v0-v1 (0)
            pn[e1] = self.edge_normal[t[e1], edge]
        v2 = nsmall >= 2
        if v2.any():
            vert = np.argmax(bar[v2], axis=1)
            pn[v2] = self.vertex_normal[self.faces[t[v2], vert]]
        inside = _dot(c[q] - y[q], pn) < 0.0
        if not inside.any():
            return
        qq = q[inside]
        w = _winding_number(self.tri, c[qq])
        conf = np.abs(w) > 0.5
        qq = qq[conf]
        d = sd[qq]
        sd[qq] = -d
        n[qq] = -n[qq]


class _CompiledBox:
    """A box prepared for queries in its own frame: rotation R (3, 3), centre p (3,) m and half
    sizes h (3,) m."""

    def __init__(self, box: BoxObstacle):
        self.R = box.pose[:3, :3].copy()
        self.p = box.pose[:3, 3].copy()
        self.h = 0.5 * np.asarray(box.size, dtype=float)

"""Zig-zag raster passes over a curved workpiece, by casting a planar raster of parallel rays.

Ray casting: the rays of a raster are parallel, so the first hit of each ray is found in the
raster plane: triangles are projected onto it, bucketed in a uniform grid, and each ray's point is
tested against the triangles of its cell (exact barycentric test; the hit is the barycentric
combination of the triangle's vertices, so it lies on the mesh to rounding).  trimesh's
``RayMeshIntersector`` needs the ``rtree`` package, which this environment does not have.

In: a ``trimesh.Trimesh`` (m, outward normals), the ray direction, pass spacing, standoff and ray
step (m), incidence and crease limits (deg), speed (m/s).  Out: a
:class:`~planner.path.stroke.SprayPath` of the passes' pieces that the gun can coat.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from planner.path.patterns.arguments import positive, speed_arg, vec3
from planner.path.patterns.plane_raster import pass_offsets
from planner.path.stroke import SprayPath, Stroke, make_stroke
from robots.errors import InfeasibleError, InputError

if TYPE_CHECKING:  # imported where a mesh is rastered: trimesh costs ~0.4 s of start-up
    import trimesh

__all__ = ["MESH_STEP", "raster_mesh"]

# assumption: default raster sampling step along a pass on a mesh, m.
MESH_STEP = 0.01


def _raster_frame(
    direction: np.ndarray, pass_dir: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray]:
    """Unit pass direction e_u and step direction e_v = direction x e_u, both perpendicular to it."""
    cands = (
        [pass_dir]
        if pass_dir is not None
        else [np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])]
    )
    for c in cands:
        e = c - (c @ direction) * direction
        if np.linalg.norm(e) > 1e-6:
            e_u = e / np.linalg.norm(e)
            return e_u, np.cross(direction, e_u)
    raise InputError(
        "expected pass_dir not parallel to direction, found parallel", where="pass_dir"
    )


@dataclass(frozen=True)
class _TriangleGrid:
    """Projected triangles bucketed in a uniform grid of the raster plane (internal).

    ``origin`` (2,) and ``cell`` (m): grid origin and cell size; ``key``: sorted cell keys
    (``ix * ny + iy``) with ``tri_id``, the triangle of each entry; ``ix_max``, ``ny``: largest
    column index and number of rows.
    """

    origin: np.ndarray
    cell: float
    key: np.ndarray
    tri_id: np.ndarray
    ix_max: np.integer
    ny: int


def _triangle_grid(t2: np.ndarray) -> _TriangleGrid:
    """Bucket the projected triangles t2 (T, 3, 2), m, into the cells their bounding boxes cover."""
    lo, hi = t2.min(axis=1), t2.max(axis=1)
    cell = float(np.median(np.max(hi - lo, axis=1)))
    cell = max(
        cell, 1e-6
    )  # assumption: cells of the median triangle size keep candidate lists short
    g0 = lo.min(axis=0)
    ilo = np.floor((lo - g0) / cell).astype(np.int64)
    ihi = np.floor((hi - g0) / cell).astype(np.int64)
    nxy = ihi - ilo + 1
    ny_grid = int(ihi[:, 1].max()) + 1
    cnt = nxy[:, 0] * nxy[:, 1]
    tri_id = np.repeat(np.arange(len(t2)), cnt)
    local = np.arange(int(cnt.sum())) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    cx = ilo[tri_id, 0] + local % nxy[tri_id, 0]
    cy = ilo[tri_id, 1] + local // nxy[tri_id, 0]
    key = cx * ny_grid + cy
    order = np.argsort(key, kind="stable")
    key, tri_id = key[order], tri_id[order]
    return _TriangleGrid(g0, cell, key, tri_id, ihi[:, 0].max(), ny_grid)


def _ray_candidates(grid: _TriangleGrid, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(ray, triangle) index pairs: every triangle bucketed in the cell of each ray point uv."""
    R = uv.shape[0]
    g0, cell, ny_grid = grid.origin, grid.cell, grid.ny
    rc = np.floor((uv - g0) / cell).astype(np.int64)
    inside_grid = (rc >= 0).all(axis=1) & (rc[:, 0] <= grid.ix_max) & (rc[:, 1] < ny_grid)
    rkey = np.where(inside_grid, rc[:, 0] * ny_grid + rc[:, 1], -1)
    a = np.searchsorted(grid.key, rkey, side="left")
    b = np.searchsorted(grid.key, rkey, side="right")
    nc = np.where(inside_grid, b - a, 0)
    ray = np.repeat(np.arange(R), nc)
    cand = grid.tri_id[
        np.repeat(a, nc) + (np.arange(int(nc.sum())) - np.repeat(np.cumsum(nc) - nc, nc))
    ]
    return ray, cand


def _barycentric_hits(
    t2: np.ndarray, uv: np.ndarray, ray: np.ndarray, cand: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The candidate pairs whose triangle contains the ray point, with its barycentric (K, 3)."""
    # 2D barycentric coordinates of the ray point in each candidate triangle
    A, B, C = t2[cand, 0], t2[cand, 1], t2[cand, 2]
    P = uv[ray]
    v0, v1, v2 = B - A, C - A, P - A
    den = v0[:, 0] * v1[:, 1] - v1[:, 0] * v0[:, 1]
    ok = np.abs(den) > 1e-18  # why: triangles seen edge-on cannot be hit by a parallel ray
    den = np.where(ok, den, 1.0)
    l1 = (v2[:, 0] * v1[:, 1] - v1[:, 0] * v2[:, 1]) / den
    l2 = (v0[:, 0] * v2[:, 1] - v2[:, 0] * v0[:, 1]) / den
    l0 = 1.0 - l1 - l2
    eps = -1e-12  # why: rays through a shared edge must hit one of its triangles
    ok &= (l0 >= eps) & (l1 >= eps) & (l2 >= eps)
    ray, cand = ray[ok], cand[ok]
    lam = np.stack([l0[ok], l1[ok], l2[ok]], axis=1)
    return ray, cand, lam


def _first_hits(
    mesh: trimesh.Trimesh, direction: np.ndarray, e_u: np.ndarray, e_v: np.ndarray, uv: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """First intersection of lines {u e_u + v e_v + t direction} (t increasing) with the mesh.

    Parameters
    ----------
    mesh
        The workpiece.
    direction, e_u, e_v
        Orthonormal raster frame.
    uv
        (R, 2) ray coordinates in the raster plane, m.

    Returns
    -------
    hit
        (R,) bool.
    tri
        (R,) triangle index (-1 where no hit).
    bary
        (R, 3) barycentric coordinates of the hit in its triangle.
    """
    V = np.asarray(mesh.vertices, dtype=float)
    F = np.asarray(mesh.faces, dtype=np.int64)
    q = np.stack([V @ e_u, V @ e_v], axis=1)
    depth = V @ direction
    t2 = q[F]  # (T, 3, 2)
    ray, cand = _ray_candidates(_triangle_grid(t2), uv)
    ray, cand, lam = _barycentric_hits(t2, uv, ray, cand)
    d = np.einsum("ij,ij->i", lam, depth[F[cand]])
    R = uv.shape[0]
    hit = np.zeros(R, dtype=bool)
    tri = np.full(R, -1, dtype=np.int64)
    bary = np.zeros((R, 3))
    if ray.size:
        o = np.lexsort((d, ray))  # by ray, then depth
        first = o[np.r_[True, ray[o][1:] != ray[o][:-1]]]
        hit[ray[first]] = True
        tri[ray[first]] = cand[first]
        bary[ray[first]] = lam[first]
    return hit, tri, bary


def _corner_normals(mesh: trimesh.Trimesh, crease_deg: float) -> np.ndarray:
    """Smoothed normals at the three corners of every face, (T, 3, 3).

    The normal at corner (f, v) is the area-weighted mean of the normals of the faces around v
    that are within ``crease_deg`` of face f: smooth across a finely tessellated curved surface,
    but a flat face next to a sharp edge (a box top) keeps its exact normal.
    """
    F = np.asarray(mesh.faces, dtype=np.int64)
    fn = np.asarray(mesh.face_normals, dtype=float)
    area = np.asarray(mesh.area_faces, dtype=float)
    T = len(F)
    inc_v = F.ravel()  # corner c = 3 f + k sits on vertex inc_v[c]
    inc_f = np.repeat(np.arange(T), 3)
    order = np.argsort(inc_v, kind="stable")
    sv, sf = inc_v[order], inc_f[order]
    start = np.searchsorted(sv, np.arange(len(mesh.vertices)), side="left")
    count = np.searchsorted(sv, np.arange(len(mesh.vertices)), side="right") - start
    n_adj = count[inc_v]  # faces around each corner's vertex
    corner = np.repeat(np.arange(3 * T), n_adj)
    local = np.arange(int(n_adj.sum())) - np.repeat(np.cumsum(n_adj) - n_adj, n_adj)
    other = sf[start[inc_v[corner]] + local]
    keep = np.einsum("ij,ij->i", fn[inc_f[corner]], fn[other]) >= math.cos(math.radians(crease_deg))
    w = (area[other] * keep)[:, None] * fn[other]
    out = np.zeros((3 * T, 3))
    np.add.at(out, corner, w)
    out /= np.maximum(np.linalg.norm(out, axis=1, keepdims=True), 1e-300)
    return out.reshape(T, 3, 3)


@dataclass(frozen=True)
class _RasterSettings:
    """Checked arguments of :func:`raster_mesh` (internal): unit ray ``direction``, pass
    ``pitch``, ``standoff`` and ray ``step`` (m), ``incidence_deg`` (deg), ``max_gap`` (m),
    unit ``pass_dir`` or None, ``speed`` (m/s) or None."""

    direction: np.ndarray
    pitch: float
    standoff: float
    step: float
    incidence_deg: float
    max_gap: float
    pass_dir: np.ndarray | None
    speed: float | None


def _checked_settings(
    direction: object,
    spacing: float,
    standoff: float,
    step: float,
    max_incidence_deg: float,
    max_gap: float | None,
    pass_dir: object | None,
    speed: float | None,
) -> _RasterSettings:
    """Check the arguments of :func:`raster_mesh` (same names and units) in their order."""
    d = vec3(direction, "direction", unit=True)
    pitch = positive(spacing, "spacing")
    off = positive(standoff, "standoff", allow_zero=True)
    h = positive(step, "step")
    inc = positive(max_incidence_deg, "max_incidence_deg")
    if inc >= 90.0:
        raise InputError(
            f"expected max_incidence_deg < 90, found {max_incidence_deg!r}",
            where="max_incidence_deg",
        )
    gap = 4.0 * h / math.cos(math.radians(inc)) if max_gap is None else positive(max_gap, "max_gap")
    pd = None if pass_dir is None else vec3(pass_dir, "pass_dir", unit=True)
    sp = speed_arg(speed)
    return _RasterSettings(d, pitch, off, h, inc, gap, pd, sp)


def _ray_grid(
    V: np.ndarray, e_u: np.ndarray, e_v: np.ndarray, h: float, pitch: float
) -> tuple[np.ndarray, np.ndarray]:
    """Ray coordinates (passes, rays) along e_u and e_v, m, covering the projection of the
    vertices V: rays ``h`` apart along a pass, passes ``pitch`` apart (centred)."""
    qu, qv = V @ e_u, V @ e_v
    us = np.arange(qu.min() - h, qu.max() + 1.5 * h, h)  # why: one miss beyond each end
    vs = pass_offsets(float(qv.min()), float(qv.max()), pitch)
    UU, VV = np.meshgrid(us, vs)  # (passes, rays)
    return UU, VV


def _coatable_hits(
    mesh: trimesh.Trimesh,
    V: np.ndarray,
    d: np.ndarray,
    hit: np.ndarray,
    tri: np.ndarray,
    bary: np.ndarray,
    crease: float,
    inc: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Hit points (R, 3) m, smoothed unit surface normals (R, 3) and whether the gun can coat
    there (R,): a front face hit within ``inc`` deg of facing the ray ``d``."""
    F = np.asarray(mesh.faces)
    tri_c = np.where(hit, tri, 0)
    loc = np.einsum("ij,ijk->ik", bary, V[F[tri_c]])
    nrm = np.einsum("ij,ijk->ik", bary, _corner_normals(mesh, crease)[tri_c])
    nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-300)
    face_n = np.asarray(mesh.face_normals, dtype=float)[tri_c]
    good = hit & (face_n @ d < 0.0) & (-(nrm @ d) >= math.cos(math.radians(inc)))
    return loc, nrm, good


def _pass_pieces(good: np.ndarray, loc: np.ndarray, gap: float) -> list[np.ndarray]:
    """Ray indices of the pieces of one pass: maximal runs of good rays without a jump > gap."""
    g = good.copy()
    jump = np.linalg.norm(np.diff(loc, axis=0), axis=1) > gap
    # a stroke is a maximal run of good rays with no jump between neighbours
    brk = np.r_[True, ~g[:-1] | ~g[1:] | jump] & g
    run_id = np.cumsum(brk) * g
    pieces = []
    for r in np.unique(run_id[run_id > 0]):
        idx = np.flatnonzero(run_id == r)
        if idx.size >= 2:
            pieces.append(idx)
    return pieces


def _pass_strokes(
    good: np.ndarray, loc: np.ndarray, nrm: np.ndarray, opt: _RasterSettings, name: str
) -> list[Stroke]:
    """Strokes of all passes (arrays (passes, rays, ...)), alternate passes reversed, each point
    offset by the standoff along its normal."""
    strokes: list[Stroke] = []
    for k in range(good.shape[0]):  # loop over passes (a handful), not samples
        pieces = _pass_pieces(good[k], loc[k], opt.max_gap)
        if k % 2 == 1:
            pieces = [p[::-1] for p in pieces[::-1]]
        for j, idx in enumerate(pieces):
            pts = loc[k, idx] + opt.standoff * nrm[k, idx]
            strokes.append(
                make_stroke(pts, -nrm[k, idx], speed=opt.speed, source=f"{name} pass {k}.{j}")
            )
    return strokes


def raster_mesh(
    mesh: trimesh.Trimesh,
    direction: object,
    spacing: float,
    standoff: float,
    *,
    step: float = MESH_STEP,
    pass_dir: object | None = None,
    max_incidence_deg: float = 60.0,
    max_gap: float | None = None,
    crease_deg: float = 30.0,
    speed: float | None = None,
    name: str = "raster_mesh",
) -> SprayPath:
    """Zig-zag passes over a curved workpiece by casting a planar raster of parallel rays.

    Rays run along ``direction`` on a grid of the plane perpendicular to it: passes along the
    pass direction, ``spacing`` apart, rays ``step`` apart along each pass, covering the mesh's
    projection.  Each first hit is offset by ``standoff`` along the smoothed surface normal (corner
    normals averaged over the faces within ``crease_deg``, interpolated barycentrically), and the
    spray axis is minus that normal.  A pass is split
    where a ray misses, hits a back face, meets the surface more obliquely than ``max_incidence_deg``
    (the gun cannot coat there) or jumps by more than ``max_gap``; pieces with fewer than two
    points are dropped.  Alternate passes run in opposite directions.

    Parameters
    ----------
    mesh
        The workpiece (outward normals), m.
    direction
        Ray (spray) direction, normalised.
    spacing
        Distance between passes, m.
    standoff
        Gun distance from the surface along its normal, m.
    step
        Ray spacing along a pass, m.  # assumption: 10 mm default, the spline smooths between.
    pass_dir
        Direction of the passes (projected onto the raster plane).  Default: world x, or world y if
        x is parallel to ``direction``.
    max_incidence_deg
        Largest angle between the surface normal and the reversed ray, deg.
        # assumption: 60 deg, beyond which transfer efficiency collapses.
    crease_deg
        Faces meeting at a larger angle are not smoothed together, deg.  # assumption: 30 deg
        (a tessellated curved part turns a few degrees per face; CAD edges are sharper).
    max_gap
        Largest distance between consecutive hits in one stroke, m; default 4 * step / cos(max
        incidence).  # assumption: steeper jumps are steps in the part, not one surface.
    speed, name
        As in :func:`~planner.path.patterns.plane_raster.raster_plane`.

    Returns
    -------
    SprayPath

    Raises
    ------
    InputError
        Bad arguments (not a Trimesh, empty mesh, non-finite or non-positive values).
    InfeasibleError
        No pass hits the mesh.
    """
    import trimesh

    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise InputError(
            f"expected a non-empty trimesh.Trimesh, found {type(mesh).__name__}", where="mesh"
        )
    opt = _checked_settings(
        direction, spacing, standoff, step, max_incidence_deg, max_gap, pass_dir, speed
    )
    d = opt.direction
    e_u, e_v = _raster_frame(d, opt.pass_dir)

    V = np.asarray(mesh.vertices, dtype=float)
    if not np.isfinite(V).all():
        raise InputError("expected finite mesh vertices, found NaN/Inf", where="mesh")
    UU, VV = _ray_grid(V, e_u, e_v, opt.step, opt.pitch)  # (passes, rays)
    uv = np.stack([UU.ravel(), VV.ravel()], axis=1)
    hit, tri, bary = _first_hits(mesh, d, e_u, e_v, uv)
    crease = positive(crease_deg, "crease_deg", allow_zero=True)
    loc, nrm, good = _coatable_hits(mesh, V, d, hit, tri, bary, crease, opt.incidence_deg)

    n_pass, n_ray = UU.shape
    good = good.reshape(n_pass, n_ray)
    loc, nrm = loc.reshape(n_pass, n_ray, 3), nrm.reshape(n_pass, n_ray, 3)
    strokes = _pass_strokes(good, loc, nrm, opt, name)
    if not strokes:
        raise InfeasibleError(f"{name}: no raster pass hits the mesh along direction {d.tolist()}")
    return SprayPath(tuple(strokes), name=name)

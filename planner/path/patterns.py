"""Generated spray paths: the seed's rectangle and circle, plane and mesh rasters, a shell workpiece.

Every generator returns a :class:`planner.path.SprayPath` (SI units, world frame: origin at the
ceiling mount of the suspended robot, z up; spray axis = gun towards part = TCP z axis).

Reach of seed 000's suspended arm, used to check the bundled patterns: the shoulder (joint 2 axis
crossing) is at (0, 0, -l_bs); the wrist point is w = p - (l_wt + gun) * axis; a TCP pose is
*comfortably reachable* if REACH_MIN <= |w - shoulder| <= REACH_MAX (the fully stretched arm reaches
l_se + l_ew = 1.276 m).

Our choice for the seed's Table 7 rectangle and circle (the seed gives only start points and
sizes): both lie on a panel inclined at 45 deg that faces the robot (plane normal (1, 0, 1)/sqrt 2),
sprayed perpendicularly, i.e. spray axis (-1, 0, -1)/sqrt 2.  A horizontal panel sprayed straight
down puts the far corners of both paths out of comfortable reach (wrist 1.20 m and 1.23 m from
the shoulder); the inclined panel keeps the rectangle within 1.04-1.07 m and the circle within
0.73-0.89 m.

Ray casting: the rays of a raster are parallel, so the first hit of each ray is found in the
raster plane: triangles are projected onto it, bucketed in a uniform grid, and each ray's point is
tested against the triangles of its cell (exact barycentric test; the hit is the barycentric
combination of the triangle's vertices, so it lies on the mesh to rounding).  trimesh's
``RayMeshIntersector`` needs the ``rtree`` package, which this environment does not have.
"""

from __future__ import annotations

import math

import numpy as np
import trimesh

from planner.path.waypoints import (
    SprayPath,
    Stroke,
    make_stroke,
    read_waypoints_csv,
    write_waypoints_csv,
)
from robots.errors import InfeasibleError, InputError

__all__ = [
    "SHOULDER",
    "WRIST_OFFSET",
    "REACH_MIN",
    "REACH_MAX",
    "FULL_STRETCH",
    "WORKSPACE_BOX",
    "wrist_distance",
    "check_reach",
    "rectangle",
    "circle",
    "raster_plane",
    "raster_mesh",
    "shell_mesh",
    "shell_raster",
    "write_waypoints_csv",
    "read_waypoints_csv",
]

_S2 = 1.0 / math.sqrt(2.0)

SHOULDER = np.array([0.0, 0.0, -0.422])  # seed 000 Table 4: l_bs = 422 mm below the ceiling mount
WRIST_OFFSET = (
    0.360 + 0.170
)  # seed 000 Table 4: l_wt = 360 mm, + 170 mm gun (SEED-NOTES convention)
FULL_STRETCH = 0.760 + 0.516  # seed 000 Table 4: l_se + l_ew, m
REACH_MIN = 0.45  # assumption: comfortable band from the project brief (folded elbow limit)
REACH_MAX = 1.22  # assumption: comfortable band (~96 % of full stretch; the IK decides the rest)
# seed 000 Table 2: the eight reach points are the corners of this TCP box (m), rows x, y, z.
WORKSPACE_BOX = np.array([[-1.435, -0.735], [-0.425, 0.475], [-1.300, -0.400]])

# assumption: spacing of generated points along curved patterns (the spline makes it exact).
_CIRCLE_STEP = 0.002
# assumption: default raster sampling step along a pass on a mesh, m.
_MESH_STEP = 0.01


# --------------------------------------------------------------------------------------------------
# small validated helpers
# --------------------------------------------------------------------------------------------------


def _vec3(value: object, name: str, *, unit: bool = False) -> np.ndarray:
    """A finite 3-vector (normalised if ``unit``) or InputError naming ``name``."""
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(
            f"expected a 3-vector of numbers for {name}, found {value!r}", where=name
        ) from None
    if v.shape != (3,):
        raise InputError(f"expected a 3-vector for {name}, found shape {v.shape}", where=name)
    if not np.isfinite(v).all():
        raise InputError(f"expected finite values in {name}, found {v.tolist()}", where=name)
    if unit:
        n = float(np.linalg.norm(v))
        if n <= 1e-12:
            raise InputError(
                f"expected a non-zero direction for {name}, found {v.tolist()}", where=name
            )
        v = v / n
    return v


def _positive(value: object, name: str, *, allow_zero: bool = False) -> float:
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(f"expected a number for {name}, found {value!r}", where=name) from None
    if not math.isfinite(v) or v < 0.0 or (v == 0.0 and not allow_zero):
        raise InputError(
            f"expected a finite {name} {'>=' if allow_zero else '>'} 0, found {value!r}", where=name
        )
    return v


def _finite(value: object, name: str) -> float:
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(f"expected a number for {name}, found {value!r}", where=name) from None
    if not math.isfinite(v):
        raise InputError(f"expected a finite {name}, found {value!r}", where=name)
    return v


def _orthogonal(a: np.ndarray, b: np.ndarray, na: str, nb: str) -> None:
    if abs(float(a @ b)) > 1e-9:
        raise InputError(
            f"expected {na} perpendicular to {nb}, found cos = {float(a @ b):.3g}", where=nb
        )


def _speed_arg(speed: float | None) -> float | None:
    return None if speed is None else _positive(speed, "speed")


# --------------------------------------------------------------------------------------------------
# reach
# --------------------------------------------------------------------------------------------------


def wrist_distance(points: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """Distance from seed 000's shoulder to the wrist point of TCP poses.

    Parameters
    ----------
    points
        (..., 3) TCP positions, m.
    axes
        (..., 3) unit spray axes.

    Returns
    -------
    numpy.ndarray
        (...,) |p - WRIST_OFFSET * axis - SHOULDER|, m.
    """
    p = np.asarray(points, dtype=float)
    a = np.asarray(axes, dtype=float)
    if p.shape[-1:] != (3,) or a.shape != p.shape:
        raise InputError(
            f"expected points and axes of equal shape (..., 3), found {p.shape} and {a.shape}",
            where="points",
        )
    return np.linalg.norm(p - WRIST_OFFSET * a - SHOULDER, axis=-1)


def check_reach(spray_path: SprayPath, *, step: float = 0.005) -> float:
    """Check that a path stays comfortably reachable by seed 000's arm.

    The strokes are checked at their points and every ``step`` along the straight segments
    between them (axes interpolated and normalised), because the wrist distance of a straight
    segment can dip below the lower bound between its ends.

    Parameters
    ----------
    spray_path
        The path.
    step
        Check spacing along each segment, m.

    Returns
    -------
    float
        The smallest margin to the band, m (>= 0).

    Raises
    ------
    InfeasibleError
        A pose outside [REACH_MIN, REACH_MAX]; the message names the stroke and the pose.
    """
    step = _positive(step, "step")
    margin = math.inf
    for k, st in enumerate(spray_path.strokes):
        seg = np.linalg.norm(np.diff(st.points, axis=0), axis=1)
        m = int(max(1, math.ceil(float(seg.max()) / step)))
        f = np.linspace(0.0, 1.0, m + 1)[None, :, None]
        p = st.points[:-1, None, :] + f * (st.points[1:] - st.points[:-1])[:, None, :]
        a = st.axes[:-1, None, :] + f * (st.axes[1:] - st.axes[:-1])[:, None, :]
        a = a / np.linalg.norm(a, axis=-1, keepdims=True)
        d = wrist_distance(p, a).ravel()
        low, high = d - REACH_MIN, REACH_MAX - d
        worst = int(np.argmin(np.minimum(low, high)))
        if min(low[worst], high[worst]) < 0.0:
            pw = p.reshape(-1, 3)[worst]
            raise InfeasibleError(
                f"{spray_path.name}: stroke {k} ({st.source}) leaves the comfortable reach: TCP "
                f"{np.round(pw * 1e3, 1).tolist()} mm has its wrist {d[worst]:.3f} m from the shoulder, "
                f"expected {REACH_MIN}..{REACH_MAX} m"
            )
        margin = min(margin, float(np.min(np.minimum(low, high))))
    return margin


# --------------------------------------------------------------------------------------------------
# seed 000 Table 7 patterns
# --------------------------------------------------------------------------------------------------


def rectangle(
    start: object = (-0.900, 0.250, -1.700),
    width: float = 0.5,
    height: float = 0.5,
    u: object = (0.0, -1.0, 0.0),
    v: object = (-_S2, 0.0, _S2),
    axis: object = (-_S2, 0.0, -_S2),
    *,
    speed: float | None = None,
    check: bool = True,
) -> SprayPath:
    """Seed 000 Table 7 rectangle: one closed stroke through four corners, start = end.

    Parameters
    ----------
    start
        First corner, m.  Default: seed 000 Table 7 "starting coordinates" [-900, 250, -1700] mm.
    width, height
        Side lengths along ``u`` and ``v``, m.  Default: seed 000 Table 7 "rectangular length
        500 mm"; # assumption: the rectangle is a 500 x 500 mm square (one length is given).
    u, v
        Perpendicular in-plane directions of the first and second side (normalised).
        # assumption: the 45-deg panel of the module docstring (u = -y, v = (-1, 0, 1)/sqrt 2).
    axis
        Spray axis at every point (normalised).  # assumption: perpendicular into that panel.
    speed
        TCP speed, m/s, or None for the job default.
    check
        Check the comfortable reach (:func:`check_reach`); raise InfeasibleError if violated.

    Returns
    -------
    SprayPath
        Named ``"rectangle"``; corners start, start + W u, start + W u + H v, start + H v, start.
    """
    p0 = _vec3(start, "start")
    uu, vv = _vec3(u, "u", unit=True), _vec3(v, "v", unit=True)
    _orthogonal(uu, vv, "u", "v")
    ax = _vec3(axis, "axis", unit=True)
    w, h = _positive(width, "width"), _positive(height, "height")
    pts = np.array([p0, p0 + w * uu, p0 + w * uu + h * vv, p0 + h * vv, p0])
    sp = _speed_arg(speed)
    path = SprayPath((make_stroke(pts, ax, speed=sp, source="rectangle"),), name="rectangle")
    if check:
        check_reach(path)
    return path


def circle(
    start: object = (-0.750, -0.400, -1.400),
    radius: float = 0.4,
    center_dir: object = (0.0, 1.0, 0.0),
    normal: object = (_S2, 0.0, _S2),
    axis: object = (-_S2, 0.0, -_S2),
    *,
    speed: float | None = None,
    step: float = _CIRCLE_STEP,
    check: bool = True,
) -> SprayPath:
    """Seed 000 Table 7 circle: one closed stroke starting and ending at ``start``.

    Parameters
    ----------
    start
        Start (= end) point on the circle, m.  Default: seed 000 Table 7 [-750, -400, -1400] mm.
    radius
        m.  Default: seed 000 Table 7 "circular radius 400 mm".
    center_dir
        Direction from ``start`` to the centre (normalised; perpendicular to ``normal``).
        # assumption: +y, so the circle spans y in [-0.4, 0.4] m around the robot's x-z plane.
    normal
        Plane normal (normalised); the stroke runs counter-clockwise about it.
        # assumption: the 45-deg panel of the module docstring.
    axis
        Spray axis (normalised).  # assumption: perpendicular into the panel (= -normal).
    speed
        TCP speed, m/s, or None for the job default.
    step
        Chord between generated points, m (the resampling spline then reproduces the circle to
        ~(step^4 / radius^3) / 384, 1e-13 m at the default).
    check
        Check the comfortable reach.

    Returns
    -------
    SprayPath
        Named ``"circle"``.
    """
    p0 = _vec3(start, "start")
    cd = _vec3(center_dir, "center_dir", unit=True)
    nn = _vec3(normal, "normal", unit=True)
    _orthogonal(nn, cd, "normal", "center_dir")
    ax = _vec3(axis, "axis", unit=True)
    r = _positive(radius, "radius")
    step = _positive(step, "step")
    centre = p0 + r * cd
    e1 = -cd
    e2 = np.cross(nn, e1)
    n = max(64, int(math.ceil(2.0 * math.pi * r / step)))  # assumption: never fewer than 64 points
    phi = np.linspace(0.0, 2.0 * math.pi, n + 1)
    pts = centre + r * (np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2)
    pts[-1] = p0  # why: exact closure at the seed's start point
    pts[0] = p0
    path = SprayPath(
        (make_stroke(pts, ax, speed=_speed_arg(speed), source="circle"),), name="circle"
    )
    if check:
        check_reach(path)
    return path


# --------------------------------------------------------------------------------------------------
# rasters
# --------------------------------------------------------------------------------------------------


def _pass_offsets(lo: float, hi: float, spacing: float) -> np.ndarray:
    """Pass positions at exactly ``spacing`` covering [lo, hi], centred (the band is symmetric)."""
    n = int(math.floor((hi - lo) / spacing + 1e-9)) + 1
    return lo + 0.5 * ((hi - lo) - (n - 1) * spacing) + spacing * np.arange(n)


def raster_plane(
    origin: object,
    u: object,
    v: object,
    length_u: float,
    length_v: float,
    spacing: float,
    standoff: float,
    *,
    overrun: float = 0.0,
    speed: float | None = None,
    name: str = "raster_plane",
) -> SprayPath:
    """Zig-zag passes over a plane rectangle.

    Parameters
    ----------
    origin
        Corner of the rectangle on the surface, m.
    u, v
        Perpendicular in-plane directions (normalised): passes run along ``u`` and step along ``v``.
    length_u, length_v
        Rectangle size along ``u`` and ``v``, m.
    spacing
        Distance between passes along ``v``, m.  Passes are exactly ``spacing`` apart and centred
        in ``length_v`` (floor(length_v / spacing) + 1 passes).
    standoff
        Gun distance from the plane, m, on the side of n = u x v.  Spray axis = -n.
    overrun
        Extension of every pass beyond the rectangle at both ends, m (start/stop off the part).
    speed
        TCP speed, m/s, or None for the job default.
    name
        Name of the path.

    Returns
    -------
    SprayPath
        One straight stroke per pass, alternate passes reversed.
    """
    o = _vec3(origin, "origin")
    uu, vv = _vec3(u, "u", unit=True), _vec3(v, "v", unit=True)
    _orthogonal(uu, vv, "u", "v")
    lu, lv = _positive(length_u, "length_u"), _positive(length_v, "length_v", allow_zero=True)
    pitch, off = _positive(spacing, "spacing"), _positive(standoff, "standoff", allow_zero=True)
    ov = _positive(overrun, "overrun", allow_zero=True)
    sp = _speed_arg(speed)
    n = np.cross(uu, vv)
    strokes: list[Stroke] = []
    for k, vk in enumerate(_pass_offsets(0.0, lv, pitch)):
        a = o + vk * vv + off * n - ov * uu
        b = a + (lu + 2.0 * ov) * uu
        pts = np.array([a, b]) if k % 2 == 0 else np.array([b, a])
        strokes.append(make_stroke(pts, -n, speed=sp, source=f"{name} pass {k}"))
    return SprayPath(tuple(strokes), name=name)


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
    tri_id = np.repeat(np.arange(len(F)), cnt)
    local = np.arange(int(cnt.sum())) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    cx = ilo[tri_id, 0] + local % nxy[tri_id, 0]
    cy = ilo[tri_id, 1] + local // nxy[tri_id, 0]
    key = cx * ny_grid + cy
    order = np.argsort(key, kind="stable")
    key, tri_id = key[order], tri_id[order]

    R = uv.shape[0]
    rc = np.floor((uv - g0) / cell).astype(np.int64)
    inside_grid = (rc >= 0).all(axis=1) & (rc[:, 0] <= ihi[:, 0].max()) & (rc[:, 1] < ny_grid)
    rkey = np.where(inside_grid, rc[:, 0] * ny_grid + rc[:, 1], -1)
    a = np.searchsorted(key, rkey, side="left")
    b = np.searchsorted(key, rkey, side="right")
    nc = np.where(inside_grid, b - a, 0)
    ray = np.repeat(np.arange(R), nc)
    cand = tri_id[np.repeat(a, nc) + (np.arange(int(nc.sum())) - np.repeat(np.cumsum(nc) - nc, nc))]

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
    d = np.einsum("ij,ij->i", lam, depth[F[cand]])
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


def raster_mesh(
    mesh: trimesh.Trimesh,
    direction: object,
    spacing: float,
    standoff: float,
    *,
    step: float = _MESH_STEP,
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
    speed
        TCP speed, m/s, or None for the job default.
    name
        Name of the path.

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
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise InputError(
            f"expected a non-empty trimesh.Trimesh, found {type(mesh).__name__}", where="mesh"
        )
    d = _vec3(direction, "direction", unit=True)
    pitch = _positive(spacing, "spacing")
    off = _positive(standoff, "standoff", allow_zero=True)
    h = _positive(step, "step")
    inc = _positive(max_incidence_deg, "max_incidence_deg")
    if inc >= 90.0:
        raise InputError(
            f"expected max_incidence_deg < 90, found {max_incidence_deg!r}",
            where="max_incidence_deg",
        )
    gap = (
        4.0 * h / math.cos(math.radians(inc)) if max_gap is None else _positive(max_gap, "max_gap")
    )
    pd = None if pass_dir is None else _vec3(pass_dir, "pass_dir", unit=True)
    sp = _speed_arg(speed)
    e_u, e_v = _raster_frame(d, pd)

    V = np.asarray(mesh.vertices, dtype=float)
    if not np.isfinite(V).all():
        raise InputError("expected finite mesh vertices, found NaN/Inf", where="mesh")
    qu, qv = V @ e_u, V @ e_v
    us = np.arange(qu.min() - h, qu.max() + 1.5 * h, h)  # why: one miss beyond each end
    vs = _pass_offsets(float(qv.min()), float(qv.max()), pitch)
    UU, VV = np.meshgrid(us, vs)  # (passes, rays)
    uv = np.stack([UU.ravel(), VV.ravel()], axis=1)
    hit, tri, bary = _first_hits(mesh, d, e_u, e_v, uv)

    F = np.asarray(mesh.faces)
    tri_c = np.where(hit, tri, 0)
    loc = np.einsum("ij,ijk->ik", bary, V[F[tri_c]])
    crease = _positive(crease_deg, "crease_deg", allow_zero=True)
    nrm = np.einsum("ij,ijk->ik", bary, _corner_normals(mesh, crease)[tri_c])
    nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-300)
    face_n = np.asarray(mesh.face_normals, dtype=float)[tri_c]
    good = hit & (face_n @ d < 0.0) & (-(nrm @ d) >= math.cos(math.radians(inc)))

    n_pass, n_ray = UU.shape
    good = good.reshape(n_pass, n_ray)
    loc, nrm = loc.reshape(n_pass, n_ray, 3), nrm.reshape(n_pass, n_ray, 3)
    strokes: list[Stroke] = []
    for k in range(n_pass):  # loop over passes (a handful), not samples
        g = good[k].copy()
        jump = np.linalg.norm(np.diff(loc[k], axis=0), axis=1) > gap
        # a stroke is a maximal run of good rays with no jump between neighbours
        brk = np.r_[True, ~g[:-1] | ~g[1:] | jump] & g
        run_id = np.cumsum(brk) * g
        pieces = []
        for r in np.unique(run_id[run_id > 0]):
            idx = np.flatnonzero(run_id == r)
            if idx.size >= 2:
                pieces.append(idx)
        if k % 2 == 1:
            pieces = [p[::-1] for p in pieces[::-1]]
        for j, idx in enumerate(pieces):
            pts = loc[k, idx] + off * nrm[k, idx]
            strokes.append(make_stroke(pts, -nrm[k, idx], speed=sp, source=f"{name} pass {k}.{j}"))
    if not strokes:
        raise InfeasibleError(f"{name}: no raster pass hits the mesh along direction {d.tolist()}")
    return SprayPath(tuple(strokes), name=name)


# --------------------------------------------------------------------------------------------------
# the bundled shell workpiece
# --------------------------------------------------------------------------------------------------

# assumption: a 600 x 400 x 150 mm superellipsoid cap, inside seed 000 Table 1's workpiece limits
# (max 800 x 600 x 800 mm, min 440 x 300 x 120 mm).
_SHELL_SIZE = (0.60, 0.40, 0.15)
# assumption: exponents 0.7 (profile) and 0.8 (footprint): a rounded, boxy, doubly curved shell.
_SHELL_EXP = (0.7, 0.8)
# assumption: the shell lies on a fixture tilted 30 deg about world y so that its top faces the
# robot (top normal (sin 30, 0, cos 30)), base centre at (-0.85, 0, -1.64) m, so that the wrist
# stays 0.60-1.21 m from the shoulder and (nearly) on the -x side of the joint-1 axis, where the
# suspended arm's joint 1 has its range (robots/suspended7.toml).
# The seed's own shell coordinates (Table 7) are out of reach (SEED-NOTES).
_SHELL_BASE = (-0.85, 0.0, -1.64)
_SHELL_TILT_DEG = 30.0
_SHELL_STANDOFF = 0.20  # assumption: 200 mm gun-to-part distance, typical for air spray guns
_SHELL_PITCH = 0.05  # assumption: 50 mm pass pitch (about half a 100 mm fan width)
# assumption: spray only where the surface is within 45 deg of facing the gun; the steep flanks
# need a second raster from the side (and put the wrist out of comfortable reach from the top).
_SHELL_MAX_INCIDENCE = 45.0


def _tilt_matrix(tilt_deg: float) -> np.ndarray:
    """Rotation about world y by ``tilt_deg`` (positive turns +z towards +x)."""
    t = math.radians(tilt_deg)
    return np.array(
        [[math.cos(t), 0.0, math.sin(t)], [0.0, 1.0, 0.0], [-math.sin(t), 0.0, math.cos(t)]]
    )


def _spow(x: np.ndarray, e: float) -> np.ndarray:
    return np.sign(x) * np.abs(x) ** e


def shell_mesh(
    *,
    base: object = _SHELL_BASE,
    tilt_deg: float = _SHELL_TILT_DEG,
    size: object = _SHELL_SIZE,
    exponents: object = _SHELL_EXP,
    n_around: int = 160,
    n_up: int = 48,
) -> trimesh.Trimesh:
    """A motorcycle-shell-like workpiece: the upper half of a superellipsoid on a flat base.

    Local surface: x = a C(eta)^e1 C(w)^e2, y = b C(eta)^e1 S(w)^e2, z = c S(eta)^e1 (signed
    powers), eta in [0, pi/2], w in [0, 2 pi), closed by the flat base z = 0; then rotated by
    ``tilt_deg`` about world y (about the base centre) and moved to ``base``.

    Parameters
    ----------
    base
        Centre of the base, m (world frame).
    tilt_deg
        Fixture tilt about world y, deg (positive turns the top towards +x, i.e. the robot).
    size
        Length (x), width (y) and height (z) of the shell, m.
    exponents
        (e1, e2): profile and footprint exponents (1 = ellipsoid, < 1 = boxier).
    n_around, n_up
        Mesh resolution: vertices around the footprint and rings from base to top.

    Returns
    -------
    trimesh.Trimesh
        Watertight, outward-oriented.
    """
    b0 = _vec3(base, "base")
    sz = _vec3(size, "size")
    if (sz <= 0.0).any():
        raise InputError(f"expected positive size, found {sz.tolist()}", where="size")
    try:
        e1, e2 = (float(x) for x in exponents)  # type: ignore[union-attr]
    except (TypeError, ValueError):
        raise InputError(
            f"expected two exponents, found {exponents!r}", where="exponents"
        ) from None
    if not (0.2 <= e1 <= 2.0 and 0.2 <= e2 <= 2.0):
        raise InputError(f"expected exponents in [0.2, 2], found {(e1, e2)}", where="exponents")
    if int(n_around) < 8 or int(n_up) < 2:
        raise InputError(
            f"expected n_around >= 8 and n_up >= 2, found {n_around}, {n_up}", where="n_around"
        )
    na, nu = int(n_around), int(n_up)
    a, b, c = sz[0] / 2.0, sz[1] / 2.0, sz[2]
    eta = np.linspace(0.0, 0.5 * math.pi, nu + 1)[:-1]  # rings; the top pole is separate
    w = np.linspace(0.0, 2.0 * math.pi, na + 1)[:-1]
    E, W = np.meshgrid(eta, w, indexing="ij")  # (nu, na)
    ring = np.stack(
        [
            a * _spow(np.cos(E), e1) * _spow(np.cos(W), e2),
            b * _spow(np.cos(E), e1) * _spow(np.sin(W), e2),
            c * _spow(np.sin(E), e1),
        ],
        axis=-1,
    ).reshape(-1, 3)
    top = len(ring)
    bottom = top + 1
    tilt = _finite(tilt_deg, "tilt_deg")
    verts = np.vstack([ring, [[0.0, 0.0, c]], [[0.0, 0.0, 0.0]]]) @ _tilt_matrix(tilt).T + b0
    i = np.arange(nu - 1)[:, None] * na
    j = np.arange(na)[None, :]
    jn = (j + 1) % na
    q00, q01, q10, q11 = i + j, i + jn, i + na + j, i + na + jn
    side = np.concatenate(
        [np.stack([q00, q01, q11], -1).reshape(-1, 3), np.stack([q00, q11, q10], -1).reshape(-1, 3)]
    )
    last = (nu - 1) * na
    cap = np.stack([last + j[0], last + jn[0], np.full(na, top)], -1)
    floor = np.stack([j[0], np.full(na, bottom), jn[0]], -1)
    faces = np.concatenate([side, cap, floor])
    mesh = trimesh.Trimesh(vertices=verts, faces=faces, process=True)
    if mesh.volume < 0.0:  # why: keep normals outward whatever the winding above
        mesh.invert()
    return mesh


def shell_raster(
    *,
    mesh: trimesh.Trimesh | None = None,
    spacing: float = _SHELL_PITCH,
    standoff: float = _SHELL_STANDOFF,
    step: float = _MESH_STEP,
    max_incidence_deg: float = _SHELL_MAX_INCIDENCE,
    speed: float | None = None,
    check: bool = True,
) -> SprayPath:
    """The bundled example: a zig-zag raster over the top of :func:`shell_mesh`.

    Rays run along the shell's (tilted) downward axis -(sin 30, 0, cos 30); passes are horizontal
    (world y) and step up the inclined shell.

    Parameters
    ----------
    mesh
        Workpiece; default :func:`shell_mesh` () (the ray direction follows the default tilt).
    spacing, standoff, step, max_incidence_deg, speed
        See :func:`raster_mesh`; the defaults are the assumptions of this module.
    check
        Check the comfortable reach.

    Returns
    -------
    SprayPath
        Named ``"shell_raster"``.
    """
    m = shell_mesh() if mesh is None else mesh
    direction = _tilt_matrix(_SHELL_TILT_DEG) @ np.array([0.0, 0.0, -1.0])
    path = raster_mesh(
        m,
        direction,
        spacing,
        standoff,
        step=step,
        pass_dir=(0.0, 1.0, 0.0),
        max_incidence_deg=max_incidence_deg,
        speed=speed,
        name="shell_raster",
    )
    if check:
        check_reach(path)
    return path

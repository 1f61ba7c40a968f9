"""Collision scene: robot capsules, spray-gun body, workpiece meshes and booth boxes.

What is modelled
----------------
* The robot's links are the capsules of its robot file (``robot.capsules``); a capsule moves with
  one chain frame (frame 0 = the DH base, k = arm joint k after its motion, ``arm_dof + 1`` = the
  flange).  The spray-gun body is the robot file's capsule named ``"gun"`` or ``"tool"``; a robot
  without one gets :data:`DEFAULT_GUN` built from its tool offset.  The spray cone itself is not an
  object: it is allowed to approach the part (the standoff); the gun body and links keep clearance.
* Obstacles are :class:`BoxObstacle` (booth walls, ceiling, conveyor) and :class:`MeshObstacle`
  (the workpiece, any triangle soup: watertight or not).  A job file lists them as
  ``[[scene.box]]`` and ``[[scene.mesh]]`` tables (mm, degrees; :func:`scene_from_job`).

Pairs
-----
Every robot capsule is paired with every obstacle.  Robot-robot pairs are checked only with
``self_collision=True``; then each capsule's pairs with the capsules of *adjacent frames* are left
out once, when the scene is built: frames are ranked by the sorted distinct capsule frames, and two
capsules whose ranks differ by at most one (or share a frame) always touch at their common joint
(suspended7: column-upper_arm, upper_arm-forearm, forearm-wrist, wrist-gun).  Pairs in contact at
every one of :data:`ALWAYS_SAMPLES` random configurations are left out as well (they share a
joint in the robot's geometry; puma-rail's column and forearm).  ``exclude`` removes further named
pairs; :attr:`Scene.excluded` lists the robot-robot pairs left out and why.

Signed distance
---------------
``d > 0`` is the clearance, ``d < 0`` a penetration, d in metres.  A capsule is a segment (its core)
swept by a ball, so ``d = sd(core, obstacle) - radius`` exactly.  The core's signed distance is
computed in closed form, vectorised with numpy:

* separated: the exact segment-box / segment-triangle / segment-segment distance (the minimum over
  end-point-to-face and segment-to-edge candidates; closest points are the witness points);
* intersecting a convex piece P (the box, or one triangle): the penetration depth, i.e. the
  shortest translation that separates them, from support functions: with
  ``M = P (+) (-core)``, ``sd = max_n -(h_P(n) + h_-core(n))`` over the facet normals of M (for a
  box +-e_k and +-(e_k x u); for a triangle +-n, +-(e_k x u), +-(n x e_k), +-(n x u)).  This is
  the EPA answer without iteration.
* A mesh's signed distance is the minimum over its triangles (a triangle soup has no inside); for
  a crossing capsule the depth is therefore that of the deepest single triangle, a lower bound of
  the translation that clears the whole surface.  For a watertight mesh a capsule lying entirely
  inside (touching no triangle) is detected with the angle-weighted pseudo-normal at the closest
  point (Baerentzen and Aanaes 2005), confirmed by the generalised winding number, and gets
  ``d = -(distance of the core to the surface + radius)``.

Why not fcl's own distance: python-fcl 0.7 (libccd and the independent GJK alike) stops GJK at a
tolerance that left errors up to 1.2e-4 m (capsule-box) and 2.9e-4 m (capsule-mesh) against exact
values in our measurements, returns -1 instead of a signed distance for meshes, and took 0.8 ms
per capsule-shell query (15 360 triangles).  fcl still holds the scene (``fcl.Capsule``,
``fcl.Box``, ``fcl.BVHModel``) and answers the boolean collision test (:meth:`Scene.collides_fcl`,
about 1 us per pair), which :func:`validate` uses as an independent second opinion near contact.

Mesh acceleration: a bounding-sphere hierarchy (median splits, leaves of :data:`LEAF_SIZE`
triangles) is traversed for all queries at once, level by level, pruning nodes whose lower bound
exceeds the query's threshold, which shrinks to the distance of each visited node's
representative vertex (a surface point: an upper bound); see :class:`_CompiledMesh`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import trimesh

from robots.errors import InputError
from robots.model import Capsule, Robot
from robots.textfile import read_toml
from robots.transforms import pose_from_xyz_rpy

__all__ = [
    "BoxObstacle",
    "MeshObstacle",
    "Obstacle",
    "box_obstacle",
    "mesh_obstacle",
    "scene_from_job",
    "check_base",
    "Scene",
    "Collision",
    "DistanceRows",
    "Validation",
    "clearance_slope",
    "validate",
    "motion_levers",
    "DEFAULT_GUN",
]

#: Triangles per leaf of the mesh hierarchy. assumption: on the shell example (15 360 triangles)
#: leaves of 8 and 16 ran within 10 % of each other, 32 was 45 % slower on the minimum query.
LEAF_SIZE = 16
#: Samples evaluated per batch (bounds the temporary arrays to some tens of MB). assumption.
CHUNK = 2048
#: Default gun body for robots whose file has no "gun"/"tool" capsule: from the flange along the
#: TCP direction to this share of the flange-TCP distance, with this radius. assumption: a
#: typical air-spray gun body (the last 30 % is the nozzle and the cone, allowed near the part).
DEFAULT_GUN = (0.7, 0.04)
#: validate(): exact clearances below this (m) are also checked with fcl's boolean test.
#: assumption: 1 mm, far above both engines' rounding.
FCL_CHECK_BAND = 1e-3
#: validate(): largest number of interval halvings where the motion bound cannot certify a sample
#: interval. assumption: 10 halvings of a 4 ms interval give 4 us, far below any real motion.
MAX_SUBDIVISION = 10
#: Random configurations (and their seed) used once per scene to find robot-robot pairs that are
#: in contact everywhere (left out). assumption: 256 samples; a pair touching in all of them
#: shares a joint.
ALWAYS_SAMPLES = 256
ALWAYS_SEED = 20_251_212
#: Central-difference step for dq/dr (rad or m); same reasoning as
#: robots.indicators.REDUNDANCY_FD_STEP (truncation O(h^2) vs round-off O(eps/h)).
SLOPE_STEP = 1e-6

_TINY = 1e-300
_NEG = -1e300


# ==================================================================================================
# obstacles
# ==================================================================================================


@dataclass(frozen=True, eq=False)
class BoxObstacle:
    """A box (booth wall, ceiling, conveyor).

    Attributes
    ----------
    size : np.ndarray
        (3,) full edge lengths along the box axes, m.
    pose : np.ndarray
        (4, 4) world <- box centre.
    name : str
        Label used in reports.
    source, where : str | None
        File and key it came from (for messages).
    """

    size: np.ndarray
    pose: np.ndarray
    name: str = "box"
    source: str | None = None
    where: str | None = None


@dataclass(frozen=True, eq=False)
class MeshObstacle:
    """A triangle mesh in world coordinates (m); need not be watertight.

    Attributes
    ----------
    mesh : trimesh.Trimesh
        World-frame mesh, m.
    name : str
    source, where : str | None
    """

    mesh: trimesh.Trimesh
    name: str = "mesh"
    source: str | None = None
    where: str | None = None


Obstacle = BoxObstacle | MeshObstacle


def _vec3(
    value: Any, name: str, source: str | None = None, *, positive: bool = False
) -> np.ndarray:
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(
            f"expected 3 numbers, found {value!r}", source=source, where=name
        ) from None
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise InputError(f"expected 3 finite numbers, found {value!r}", source=source, where=name)
    if positive and np.any(v <= 0):
        raise InputError(f"expected 3 numbers > 0, found {v.tolist()}", source=source, where=name)
    return v


def box_obstacle(
    size: Sequence[float],
    position: Sequence[float],
    rpy: Sequence[float] = (0.0, 0.0, 0.0),
    name: str = "box",
) -> BoxObstacle:
    """A box from edge lengths ``size`` (m), centre ``position`` (m) and roll-pitch-yaw (rad)."""
    s = _vec3(size, "size", positive=True)
    p = _vec3(position, "position")
    r = _vec3(rpy, "rpy")
    return BoxObstacle(s, pose_from_xyz_rpy(p, r), name)


def mesh_obstacle(
    mesh: trimesh.Trimesh, name: str = "mesh", source: str | None = None, where: str | None = None
) -> MeshObstacle:
    """Wrap a world-frame mesh (m), checking that it has finite vertices and triangles."""
    _check_mesh(mesh, source or name, where)
    return MeshObstacle(mesh, name, source, where)


def _check_mesh(mesh: Any, source: str, where: str | None) -> None:
    if not isinstance(mesh, trimesh.Trimesh):
        raise InputError(
            f"expected a triangle mesh, found {type(mesh).__name__}", source=source, where=where
        )
    if len(mesh.faces) == 0:
        raise InputError("mesh has no triangles", source=source, where=where)
    if not np.all(np.isfinite(mesh.vertices)):
        raise InputError("mesh has non-finite vertex coordinates", source=source, where=where)


# ==================================================================================================
# job-file scene
# ==================================================================================================

_SCENE_KEYS = {"box", "mesh"}
_BOX_KEYS = {"size", "position", "rpy", "name"}
_MESH_KEYS = {"file", "unit", "position", "rpy", "name"}


def _table_vec(
    table: dict, key: str, src: str, where: str, default: Any = None, positive: bool = False
) -> np.ndarray:
    if key not in table:
        if default is None:
            raise InputError(
                "missing (a list of 3 numbers)", source=src, where=f"key '{where}.{key}'"
            )
        return np.asarray(default, dtype=float)
    v = table[key]
    if (
        not isinstance(v, list)
        or len(v) != 3
        or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)
        or not all(math.isfinite(x) for x in v)
    ):
        raise InputError(
            f"expected a list of 3 finite numbers, found {v!r}",
            source=src,
            where=f"key '{where}.{key}'",
        )
    arr = np.asarray(v, dtype=float)
    if positive and np.any(arr <= 0):
        raise InputError(
            f"expected 3 numbers > 0, found {v!r}", source=src, where=f"key '{where}.{key}'"
        )
    return arr


def _table_text(
    table: dict,
    key: str,
    src: str,
    where: str,
    default: str | None,
    choices: tuple[str, ...] | None = None,
) -> str | None:
    if key not in table:
        return default
    v = table[key]
    if not isinstance(v, str):
        raise InputError(
            f"expected a string, found {v!r}", source=src, where=f"key '{where}.{key}'"
        )
    if choices and v not in choices:
        raise InputError(
            f"expected one of {', '.join(choices)}, found {v!r}",
            source=src,
            where=f"key '{where}.{key}'",
        )
    return v


def _load_mesh_file(f: Path, job_src: str, where: str) -> trimesh.Trimesh:
    name = str(f)
    if not f.is_file():
        raise InputError(f"mesh file not found (from key '{where}.file' of {job_src})", source=name)
    try:
        mesh = trimesh.load(name, force="mesh")
    except Exception as exc:  # trimesh raises many different types for malformed files
        raise InputError(
            f"unreadable mesh ({type(exc).__name__}: {exc}) (from key '{where}.file' of {job_src})",
            source=name,
        ) from exc
    if not isinstance(mesh, trimesh.Trimesh) or len(getattr(mesh, "faces", ())) == 0:
        raise InputError(
            f"mesh has no triangles (from key '{where}.file' of {job_src})", source=name
        )
    if not np.all(np.isfinite(mesh.vertices)):
        raise InputError(
            f"mesh has non-finite vertex coordinates (from key '{where}.file' of {job_src})",
            source=name,
        )
    return mesh


def scene_from_job(job_toml_path: str | Path, robot: Robot | None = None) -> tuple[Obstacle, ...]:
    """Obstacles of a job file's ``[[scene.box]]`` and ``[[scene.mesh]]`` tables (SI units).

    ``[[scene.box]]``: ``size`` [mm x 3] (edge lengths), ``position`` [mm] (centre), ``rpy`` [deg,
    optional], ``name`` (optional).  ``[[scene.mesh]]``: ``file`` (STL, OBJ, PLY...; relative to
    the job file), ``unit`` ("mm" default, or "m"), ``position`` [mm] and ``rpy`` [deg] (optional;
    applied to the file's coordinates), ``name`` (optional, default the file stem).

    Parameters
    ----------
    job_toml_path
        The job file.
    robot
        Used for the "an obstacle contains the robot base" check; default: the job's ``robot``.

    Returns
    -------
    tuple of BoxObstacle | MeshObstacle
        Empty when the job has no ``[scene]``.

    Raises
    ------
    InputError
        Unreadable job, unknown or malformed keys, a missing or unreadable mesh, a mesh without
        triangles, an obstacle containing the robot base; the message names the file and key.
    """
    path = Path(job_toml_path)
    src = str(path)
    from planner.io.job import MAX_JOB_BYTES

    data = read_toml(path, "job TOML", MAX_JOB_BYTES)
    scene = data.get("scene")
    if scene is None:
        return ()
    if not isinstance(scene, dict):
        raise InputError(
            "expected a table [scene] with [[scene.box]] / [[scene.mesh]] entries",
            source=src,
            where="key 'scene'",
        )
    extra = sorted(set(scene) - _SCENE_KEYS)
    if extra:
        raise InputError(
            "unknown key; expected box or mesh", source=src, where=f"key 'scene.{extra[0]}'"
        )
    obstacles: list[Obstacle] = []
    for kind in ("box", "mesh"):
        entries = scene.get(kind, [])
        if isinstance(entries, dict):
            entries = [entries]
        if not isinstance(entries, list) or not all(isinstance(e, dict) for e in entries):
            raise InputError(
                f"expected [[scene.{kind}]] tables", source=src, where=f"key 'scene.{kind}'"
            )
        for i, table in enumerate(entries, start=1):
            where = f"scene.{kind}[{i}]"
            allowed = _BOX_KEYS if kind == "box" else _MESH_KEYS
            extra = sorted(set(table) - allowed)
            if extra:
                raise InputError(
                    f"unknown key; expected one of {', '.join(sorted(allowed))}",
                    source=src,
                    where=f"key '{where}.{extra[0]}'",
                )
            rpy = np.radians(_table_vec(table, "rpy", src, where, [0.0, 0.0, 0.0]))
            if kind == "box":
                size = _table_vec(table, "size", src, where, positive=True) / 1000.0
                pos = _table_vec(table, "position", src, where) / 1000.0
                name = _table_text(table, "name", src, where, f"box{i}")
                obstacles.append(BoxObstacle(size, pose_from_xyz_rpy(pos, rpy), name, src, where))
            else:
                file = _table_text(table, "file", src, where, None)
                if file is None:
                    raise InputError(
                        "missing (an STL or OBJ file)", source=src, where=f"key '{where}.file'"
                    )
                unit = _table_text(table, "unit", src, where, "mm", ("mm", "m"))
                pos = _table_vec(table, "position", src, where, [0.0, 0.0, 0.0]) / 1000.0
                f = path.parent / file
                mesh = _load_mesh_file(f, src, where)
                if unit == "mm":
                    mesh.apply_scale(0.001)
                mesh.apply_transform(pose_from_xyz_rpy(pos, rpy))
                name = _table_text(table, "name", src, where, Path(file).stem)
                obstacles.append(MeshObstacle(mesh, name, str(f), where))
    if robot is None and obstacles:
        import robots

        ref = data.get("robot")
        if isinstance(ref, str):
            candidate = path.parent / ref
            robot = robots.load(candidate if (candidate.suffix and candidate.exists()) else ref)
    if robot is not None:
        check_base(robot, obstacles)
    return tuple(obstacles)


def _base_points(robot: Robot) -> np.ndarray:
    """World positions (k, 3) of the DH base origin: at the rail ends and home for rail robots."""
    if robot.rail is None:
        return robot.mount[None, :3, 3]
    values = np.array([robot.rail.lower, robot.rail.home, robot.rail.upper])
    return robot.base_pose(values)[:, :3, 3]


def check_base(robot: Robot, obstacles: Iterable[Obstacle]) -> None:
    """InputError when a box or a watertight mesh contains the robot's base (DH base origin)."""
    pts = _base_points(robot)
    for ob in obstacles:
        if isinstance(ob, BoxObstacle):
            T = ob.pose
            local = (pts - T[:3, 3]) @ T[:3, :3]
            inside = np.all(np.abs(local) < 0.5 * ob.size, axis=-1)
        else:
            if not ob.mesh.is_watertight:
                continue  # a triangle soup has no inside
            inside = np.abs(_winding_number(_triangles(ob.mesh), pts)) > 0.5
        if np.any(inside):
            p = pts[np.argmax(inside)] * 1000.0
            what = "box" if isinstance(ob, BoxObstacle) else "mesh"
            raise InputError(
                f"the {what} {ob.name!r} contains the base of robot {robot.name!r} at "
                f"[{p[0]:.1f}, {p[1]:.1f}, {p[2]:.1f}] mm",
                source=ob.source or ob.name,
                where=ob.where,
            )


# ==================================================================================================
# geometry kernels (vectorised over leading axes; SI units)
# ==================================================================================================


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("...i,...i->...", a, b)


def _unit(v: np.ndarray, eps: float = 1e-12) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors and a validity mask (norm > eps)."""
    n = np.linalg.norm(v, axis=-1)
    ok = n > eps
    return v / np.where(ok, n, 1.0)[..., None], ok


def _seg_seg(
    p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Closest points of segments [p1, q1] and [p2, q2] (Ericson, Real-Time Collision Detection
    5.1.9), degenerate segments included.  Returns (distance, c1, c2)."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f = _dot(d1, d1), _dot(d2, d2), _dot(d2, r)
    c, b = _dot(d1, r), _dot(d1, d2)
    eps = 1e-24
    a_ok, e_ok = a > eps, e > eps
    sa, se = np.where(a_ok, a, 1.0), np.where(e_ok, e, 1.0)
    denom = a * e - b * b
    # why: nearly parallel segments make s ill-conditioned (error ~ eps / sin(angle)), while
    # s = 0 (then t and s re-clamped below) errs by at most length * sin(angle): switching at
    # sin^2 = 1e-15 keeps both below ~3e-8 m per metre of segment.
    nonpar = denom > 1e-15 * a * e
    s = np.where(nonpar, np.clip((b * f - c * e) / np.where(nonpar, denom, 1.0), 0.0, 1.0), 0.0)
    t = (b * s + f) / se
    s = np.where(
        t < 0.0, np.clip(-c / sa, 0.0, 1.0), np.where(t > 1.0, np.clip((b - c) / sa, 0.0, 1.0), s)
    )
    t = np.clip(t, 0.0, 1.0)
    # degenerate cases
    s = np.where(~a_ok, 0.0, np.where(~e_ok, np.clip(-c / sa, 0.0, 1.0), s))
    t = np.where(~e_ok, 0.0, np.where(~a_ok, np.clip(f / se, 0.0, 1.0), t))
    c1 = p1 + s[..., None] * d1
    c2 = p2 + t[..., None] * d2
    return np.linalg.norm(c1 - c2, axis=-1), c1, c2


def _seg_point(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Distance from points p to segments [a, b]."""
    u = b - a
    uu = _dot(u, u)
    t = np.clip(_dot(p - a, u) / np.where(uu > 1e-24, uu, 1.0), 0.0, 1.0)
    return np.linalg.norm(a + t[..., None] * u - p, axis=-1)


def _support_depth(
    a: np.ndarray, b: np.ndarray, normals: np.ndarray, valid: np.ndarray, h_piece: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Penetration of segments into convex pieces: sd = max_n -(h_P(n) + max(-n.a, -n.b)).

    ``normals`` (M, K, 3) candidate unit normals, ``valid`` (M, K), ``h_piece`` (M, K) the support
    values h_P(n).  Returns (sd (M,) <= 0 when the origin lies in P (+) (-segment), n* (M, 3),
    index of n* (M,))."""
    hs = np.maximum(-_dot(normals, a[:, None, :]), -_dot(normals, b[:, None, :]))
    val = np.where(valid, -(h_piece + hs), _NEG)
    k = np.argmax(val, axis=1)
    idx = np.arange(a.shape[0])
    sd, n = val[idx, k], normals[idx, k]
    none = sd <= 0.5 * _NEG  # no valid normal (a point against a degenerate sliver): touching
    if none.any():
        sd = np.where(none, 0.0, sd)
        n = np.where(none[:, None], np.array([0.0, 0.0, 1.0]), n)
    return sd, n, k


def _deepest_core_point(a: np.ndarray, b: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Core point furthest along -n (the segment's support point), midpoint on a tie."""
    da, db = _dot(n, a), _dot(n, b)
    tie = np.abs(da - db) <= 1e-12 * (1.0 + np.abs(da) + np.abs(db))
    return np.where(tie[:, None], 0.5 * (a + b), np.where((da < db)[:, None], a, b))


_BOX_SIGNS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
# the 12 box edges as pairs of corner indices (corners differing in one sign)
_BOX_EDGES = np.array(
    [
        (i, j)
        for i in range(8)
        for j in range(i + 1, 8)
        if np.sum(_BOX_SIGNS[i] != _BOX_SIGNS[j]) == 1
    ]
)


def _point_box_sd(p: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Signed distance of points p (box frame) to the box of half sizes h."""
    q = np.abs(p) - h
    return np.linalg.norm(np.maximum(q, 0.0), axis=-1) + np.minimum(q.max(axis=-1), 0.0)


def _seg_box(
    a: np.ndarray, b: np.ndarray, h: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Exact signed distance of segments [a, b] to boxes of half sizes h, all in the box frame.

    Returns (sd, n, c, y): signed distance of the segment (m), unit normal (the direction in which
    moving the segment increases sd), the segment point c and the box point y with c - y = sd n.
    """
    m = a.shape[0]
    u = b - a
    # slab test: does the segment meet the solid box?
    t0, t1 = np.zeros(m), np.ones(m)
    hit = np.ones(m, dtype=bool)
    for k in range(3):
        dk, ak, hk = u[:, k], a[:, k], h[:, k]
        par = np.abs(dk) < 1e-15
        hit &= ~par | (np.abs(ak) <= hk)
        sd_ = np.where(par, 1.0, dk)
        ta, tb = (-hk - ak) / sd_, (hk - ak) / sd_
        t0 = np.where(par, t0, np.maximum(t0, np.minimum(ta, tb)))
        t1 = np.where(par, t1, np.minimum(t1, np.maximum(ta, tb)))
    hit &= t0 <= t1
    sd = np.empty(m)
    n = np.zeros((m, 3))
    c = np.empty((m, 3))
    y = np.empty((m, 3))
    out = ~hit
    if out.any():
        ao, bo, ho = a[out], b[out], h[out]
        cand_d, cand_c, cand_y = [], [], []
        for p in (ao, bo):
            yp = np.clip(p, -ho, ho)
            cand_d.append(np.linalg.norm(p - yp, axis=-1))
            cand_c.append(p)
            cand_y.append(yp)
        corners = _BOX_SIGNS[None, :, :] * ho[:, None, :]  # (M, 8, 3)
        for i, j in _BOX_EDGES:
            d_, c_, y_ = _seg_seg(ao, bo, corners[:, i], corners[:, j])
            cand_d.append(d_)
            cand_c.append(c_)
            cand_y.append(y_)
        D = np.stack(cand_d, axis=1)
        k = np.argmin(D, axis=1)
        idx = np.arange(D.shape[0])
        dmin = D[idx, k]
        cc = np.stack(cand_c, axis=1)[idx, k]
        yy = np.stack(cand_y, axis=1)[idx, k]
        nn, ok = _unit(cc - yy, 1e-300)
        sd[out], c[out], y[out] = dmin, cc, yy
        n[out] = np.where(ok[:, None], nn, 0.0)
    if hit.any():
        ai, bi, hi = a[hit], b[hit], h[hit]
        ui, uok = _unit(bi - ai)
        E = np.eye(3)
        cand = [E[k] * s for k in range(3) for s in (1.0, -1.0)]
        normals = np.broadcast_to(np.array(cand), (ai.shape[0], 6, 3))
        cr = np.stack([np.cross(E[k], ui) for k in range(3)], axis=1)  # (M, 3, 3)
        crn, crok = _unit(cr)
        crok &= uok[:, None]
        normals = np.concatenate([normals, crn, -crn], axis=1)
        valid = np.concatenate([np.ones((ai.shape[0], 6), bool), crok, crok], axis=1)
        hP = np.einsum("mkj,mj->mk", np.abs(normals), hi)
        s_, ns, kk = _support_depth(ai, bi, normals, valid, hP)
        s_ = np.minimum(s_, 0.0)
        ci = _deepest_core_point(ai, bi, ns)
        # an edge-segment normal (e_k x u): the depth is the signed distance of the two lines,
        # so the witness is the segment point closest to the supporting box edge (a midpoint
        # would give a wrong rotation gradient)
        ee = kk >= 6
        if ee.any():
            axis = (kk[ee] - 6) % 3
            m = ns[ee]
            corner = np.sign(m) * hi[ee]
            e0, e1 = corner.copy(), corner.copy()
            rows_ = np.arange(axis.size)
            e0[rows_, axis] = -hi[ee][rows_, axis]
            e1[rows_, axis] = hi[ee][rows_, axis]
            _, cl, _ = _seg_seg(ai[ee], bi[ee], e0, e1)
            ci[ee] = cl
        sd[hit], n[hit], c[hit] = s_, ns, ci
        y[hit] = ci - s_[:, None] * ns
    return sd, n, c, y


def _bary(
    p: np.ndarray, v0: np.ndarray, e1: np.ndarray, e2: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Barycentric coordinates (u, v, w) of the projection of p on triangle planes, and validity."""
    w_ = p - v0
    d00, d01, d11 = _dot(e1, e1), _dot(e1, e2), _dot(e2, e2)
    d20, d21 = _dot(w_, e1), _dot(w_, e2)
    den = d00 * d11 - d01 * d01
    ok = den > 1e-14 * d00 * d11
    sden = np.where(ok, den, 1.0)
    v = (d11 * d20 - d01 * d21) / sden
    w = (d00 * d21 - d01 * d20) / sden
    return 1.0 - v - w, v, w, ok & (den > _TINY)


def _seg_tri(
    a: np.ndarray, b: np.ndarray, v0: np.ndarray, v1: np.ndarray, v2: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Exact signed distance of segments [a, b] to triangles (v0, v1, v2); see :func:`_seg_box`.

    Separated: minimum over segment-edge distances and end points projecting inside the triangle.
    Intersecting: the support-function penetration depth of the (convex) triangle.
    """
    m = a.shape[0]
    e1, e2 = v1 - v0, v2 - v0
    nrm_raw = np.cross(e1, e2)
    nrm, nok = _unit(nrm_raw, 0.0)
    nok &= np.linalg.norm(nrm_raw, axis=-1) > 1e-14 * np.linalg.norm(e1, axis=-1) * np.linalg.norm(
        e2, axis=-1
    )
    cand_d, cand_c, cand_y = [], [], []
    for p, q_ in ((v0, v1), (v1, v2), (v2, v0)):
        d_, c_, y_ = _seg_seg(a, b, p, q_)
        cand_d.append(d_)
        cand_c.append(c_)
        cand_y.append(y_)
    for p in (a, b):
        bu, bv, bw, ok = _bary(p, v0, e1, e2)
        inside = ok & nok & (bu >= 0) & (bv >= 0) & (bw >= 0)
        h_ = _dot(p - v0, nrm)
        cand_d.append(np.where(inside, np.abs(h_), np.inf))
        cand_c.append(p)
        cand_y.append(p - h_[:, None] * nrm)
    D = np.stack(cand_d, axis=1)
    k = np.argmin(D, axis=1)
    idx = np.arange(m)
    dist = D[idx, k]
    c = np.stack(cand_c, axis=1)[idx, k]
    y = np.stack(cand_y, axis=1)[idx, k]
    # crossing of the triangle's interior
    s0, s1 = _dot(a - v0, nrm), _dot(b - v0, nrm)
    crossing = nok & (s0 * s1 < 0.0)
    tc = s0 / np.where(crossing, s0 - s1, 1.0)
    x = a + tc[:, None] * (b - a)
    bu, bv, bw, ok = _bary(x, v0, e1, e2)
    crossing &= ok & (bu >= 0) & (bv >= 0) & (bw >= 0)
    hit = crossing | (dist <= 1e-12)  # why: below this c - y is rounding noise, not a normal
    sd = dist.copy()
    n, ok_n = _unit(c - y, 1e-300)
    n = np.where(ok_n[:, None], n, 0.0)
    if hit.any():
        ai, bi = a[hit], b[hit]
        V = np.stack([v0[hit], v1[hit], v2[hit]], axis=1)  # (M, 3, 3)
        ni, niok = nrm[hit], nok[hit]
        ui, uok = _unit(bi - ai)
        edges = np.stack([V[:, 1] - V[:, 0], V[:, 2] - V[:, 1], V[:, 0] - V[:, 2]], axis=1)
        c1, c1ok = _unit(np.cross(edges, ui[:, None, :]))
        c1ok &= uok[:, None]
        c2, c2ok = _unit(np.cross(ni[:, None, :], edges))
        c2ok &= niok[:, None]
        c3, c3ok = _unit(np.cross(ni, ui))
        c3ok &= niok & uok
        normals = np.concatenate(
            [ni[:, None], -ni[:, None], c1, -c1, c2, -c2, c3[:, None], -c3[:, None]], axis=1
        )
        valid = np.concatenate(
            [niok[:, None], niok[:, None], c1ok, c1ok, c2ok, c2ok, c3ok[:, None], c3ok[:, None]],
            axis=1,
        )
        proj = np.einsum("mkj,mvj->mkv", normals, V)
        hP = np.max(proj, axis=2)
        s_, ns, kk = _support_depth(ai, bi, normals, valid, hP)
        s_ = np.minimum(s_, 0.0)
        ci = _deepest_core_point(ai, bi, ns)
        rows_ = np.arange(kk.size)
        # edge x segment normals: witness = segment point closest to that triangle edge (the
        # depth is the signed distance of the two lines there)
        ee = (kk >= 2) & (kk < 8)
        if ee.any():
            e = (kk[ee] - 2) % 3
            va = V[rows_[ee], e]
            vb = V[rows_[ee], (e + 1) % 3]
            _, cl, _ = _seg_seg(ai[ee], bi[ee], va, vb)
            ci[ee] = cl
        # n x u normals: the triangle's supporting vertex against the whole segment
        vu = kk >= 14
        if vu.any():
            vtx = V[rows_[vu], np.argmax(proj[rows_[vu], kk[vu]], axis=1)]
            u_ = bi[vu] - ai[vu]
            uu = np.maximum(_dot(u_, u_), _TINY)
            tt = np.clip(_dot(vtx - ai[vu], u_) / uu, 0.0, 1.0)
            ci[vu] = ai[vu] + tt[:, None] * u_
        sd[hit], n[hit], c[hit] = s_, ns, ci
        y[hit] = ci - s_[:, None] * ns
    return sd, n, c, y


def _triangles(mesh: trimesh.Trimesh) -> np.ndarray:
    return np.asarray(mesh.vertices, dtype=float)[np.asarray(mesh.faces)]


def _winding_number(tri: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Generalised winding number (Jacobson et al. 2013) of points (k, 3) w.r.t. triangles (F, 3, 3)."""
    out = np.empty(pts.shape[0])
    for i, p in enumerate(pts):  # why: O(F) per point; used only for a few confirmation points
        A, B, C = tri[:, 0] - p, tri[:, 1] - p, tri[:, 2] - p
        la, lb, lc = (np.linalg.norm(X, axis=1) for X in (A, B, C))
        det = _dot(A, np.cross(B, C))
        den = la * lb * lc + _dot(A, B) * lc + _dot(B, C) * la + _dot(C, A) * lb
        out[i] = np.sum(2.0 * np.arctan2(det, den)) / (4.0 * np.pi)
    return out


# ==================================================================================================
# compiled obstacles
# ==================================================================================================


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
        fq = np.arange(Q)
        fn = np.zeros(Q, dtype=int)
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
        lq, ln = np.concatenate(leaf_q), np.concatenate(leaf_n)
        sd = thr.copy()
        n = np.zeros((Q, 3))
        c = 0.5 * (A + B)
        y = c.copy()
        exact = np.zeros(Q, dtype=bool)
        if lq.size == 0:
            return sd, n, c, y, exact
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
        pq, pt, lb = pq[keep], pt[keep], lb[keep]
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
        qi = qq[first]
        sd[qi], n[qi], c[qi], y[qi] = ss[first], nn[first], cc[first], yy[first]
        exact[qi] = True
        if self.watertight:
            self._inside(qi, tt[first], sd, n, c, y)
        return sd, n, c, y, exact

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
    def __init__(self, box: BoxObstacle):
        self.R = box.pose[:3, :3].copy()
        self.p = box.pose[:3, 3].copy()
        self.h = 0.5 * np.asarray(box.size, dtype=float)


# ==================================================================================================
# scene
# ==================================================================================================


@dataclass(frozen=True)
class Collision:
    """A contact found along a trajectory.

    Attributes
    ----------
    pair : tuple[str, str]
        Robot capsule and obstacle (or second capsule).
    time : float
        First time of contact, s.
    sample : int
        Index of the first output sample in contact (or just after the contact for a contact
        found between samples).
    depth : float
        Largest penetration depth over the contact, m (>= 0).
    """

    pair: tuple[str, str]
    time: float
    sample: int
    depth: float

    def as_dict(self) -> dict:
        return {
            "pair": list(self.pair),
            "time_s": self.time,
            "sample": self.sample,
            "depth_mm": self.depth * 1000.0,
        }


@dataclass(frozen=True)
class DistanceRows:
    """Linearised clearance rows for the redundancy QP: ``jac @ dq >= lower`` keeps ``d >= margin``.

    K rows, one per (sample, pair) closer than the influence distance.

    Attributes
    ----------
    sample : np.ndarray
        (K,) sample index into the q batch.
    pair : np.ndarray
        (K,) index into :attr:`Scene.pair_names`.
    d : np.ndarray
        (K,) signed distance, m.
    normal : np.ndarray
        (K, 3) unit normal: moving the robot witness point along it increases d.
    p_robot, p_other : np.ndarray
        (K, 3) witness points, m (world).
    jac : np.ndarray
        (K, dof) dd/dq = n^T (J_p(p_robot) - J_p(p_other)) (second term for robot-robot pairs).
    lower : np.ndarray
        (K,) margin - d.
    dr : np.ndarray | None
        (K,) dd/dr = jac @ dq/dr when ``dq_dr`` was given.
    """

    sample: np.ndarray
    pair: np.ndarray
    d: np.ndarray
    normal: np.ndarray
    p_robot: np.ndarray
    p_other: np.ndarray
    jac: np.ndarray
    lower: np.ndarray
    dr: np.ndarray | None = None


@dataclass
class _Pairs:
    """Dense per-(sample, pair) results of one evaluation."""

    d: np.ndarray  # (N, P)
    exact: np.ndarray  # (N, P)
    n: np.ndarray  # (N, P, 3)
    p_robot: np.ndarray  # (N, P, 3)
    p_other: np.ndarray  # (N, P, 3)


def _frame_to_z(u: np.ndarray) -> np.ndarray:
    """A rotation (3, 3) whose z axis is the unit vector u."""
    z = u / np.linalg.norm(u)
    a = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(a, z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


class Scene:
    """Robot capsules (links and gun body) against booth boxes and workpiece meshes.

    Parameters
    ----------
    robot : Robot
    obstacles : iterable of BoxObstacle | MeshObstacle
        World frame, m.
    gun : Capsule | None
        Gun body in the flange frame; default: the robot's capsule named "gun" or "tool", else
        :data:`DEFAULT_GUN` along the tool's TCP offset.
    self_collision : bool
        Also check robot-robot pairs (adjacent frames excluded, see the module notes).
    exclude : iterable of (str, str)
        Further pairs (capsule or obstacle names, either order) never checked.
    check_base_inside : bool
        Raise InputError when an obstacle contains the robot base.

    Raises
    ------
    InputError
        A capsule frame outside 0..arm_dof+1, duplicate names, an obstacle containing the base.
    """

    def __init__(
        self,
        robot: Robot,
        obstacles: Iterable[Obstacle] = (),
        *,
        gun: Capsule | None = None,
        self_collision: bool = False,
        exclude: Iterable[tuple[str, str]] = (),
        check_base_inside: bool = True,
    ):
        self.robot = robot
        self.obstacles: tuple[Obstacle, ...] = tuple(obstacles)
        for ob in self.obstacles:
            if isinstance(ob, MeshObstacle):
                _check_mesh(ob.mesh, ob.source or ob.name, ob.where)
            elif not isinstance(ob, BoxObstacle):
                raise InputError(
                    f"expected BoxObstacle or MeshObstacle, found {type(ob).__name__}",
                    where="obstacles",
                )
        if check_base_inside:
            check_base(robot, self.obstacles)
        caps = list(robot.capsules)
        has_gun = any(c.name in ("gun", "tool") for c in caps)
        if gun is not None:
            if gun.frame != robot.arm_dof + 1:
                raise InputError(
                    f"expected the gun capsule in the flange frame {robot.arm_dof + 1}, "
                    f"found frame {gun.frame}",
                    where="gun",
                )
            caps = [c for c in caps if c.name not in ("gun", "tool")] + [gun]
        elif not has_gun:
            share, radius = DEFAULT_GUN
            tip = robot.tool[:3, 3] * share
            caps.append(Capsule(robot.arm_dof + 1, np.zeros(3), tip, radius, "gun"))
        self.self_collision = bool(self_collision)
        self._setup_capsules(caps)
        names = [c.name for c in self.capsules] + [o.name for o in self.obstacles]
        if len(set(names)) != len(names):
            dup = sorted({x for x in names if names.count(x) > 1})
            raise InputError(
                f"expected unique capsule and obstacle names, found duplicates {dup}",
                where="obstacles",
            )
        # the robot file's never-touching pairs (collision_exclude), then the caller's
        excl = {
            frozenset(p) for p in tuple(getattr(robot, "collision_exclude", ())) + tuple(exclude)
        }
        # pairs: (capsule index, kind, other index); kind 0 = box, 1 = mesh, 2 = capsule
        self._boxes = [
            (i, _CompiledBox(o)) for i, o in enumerate(self.obstacles) if isinstance(o, BoxObstacle)
        ]
        self._meshes = [
            (i, _CompiledMesh(o.mesh))
            for i, o in enumerate(self.obstacles)
            if isinstance(o, MeshObstacle)
        ]
        pairs: list[tuple[int, int, int]] = []
        for ci, cap in enumerate(self.capsules):
            for bi, (oi, _) in enumerate(self._boxes):
                if frozenset((cap.name, self.obstacles[oi].name)) not in excl:
                    pairs.append((ci, 0, bi))
            for mi, (oi, _) in enumerate(self._meshes):
                if frozenset((cap.name, self.obstacles[oi].name)) not in excl:
                    pairs.append((ci, 1, mi))
        #: robot-robot pairs left out, with the reason
        self.excluded: dict[tuple[str, str], str] = {}
        if self.self_collision:
            frames = sorted({c.frame for c in self.capsules})
            rank = {f: k for k, f in enumerate(frames)}
            for i in range(len(self.capsules)):
                for j in range(i + 1, len(self.capsules)):
                    a, b = self.capsules[i], self.capsules[j]
                    if abs(rank[a.frame] - rank[b.frame]) <= 1:
                        # adjacent frames always touch at their joint
                        self.excluded[(a.name, b.name)] = "adjacent frames"
                    elif frozenset((a.name, b.name)) not in excl:
                        pairs.append((i, 2, j))
        self._pairs = np.array(pairs, dtype=int).reshape(-1, 3)
        if self.self_collision:
            self._drop_always_touching()
        self.pair_names: tuple[tuple[str, str], ...] = tuple(
            (
                self.capsules[ci].name,
                self.obstacles[self._boxes[o][0]].name
                if k == 0
                else self.obstacles[self._meshes[o][0]].name
                if k == 1
                else self.capsules[o].name,
            )
            for ci, k, o in self._pairs
        )
        self._fcl = None

    def _drop_always_touching(self) -> None:
        """Leave out robot-robot pairs in contact at every one of ALWAYS_SAMPLES random
        configurations (seeded, within the limits): they share a joint in the robot's geometry
        (e.g. a capsule starting at the previous link's joint), so their distance carries no
        information and their rows would only push against the kinematics."""
        self_rows = np.nonzero(self._pairs[:, 1] == 2)[0]
        if self_rows.size == 0:
            return
        rng = np.random.default_rng(ALWAYS_SEED)
        q = rng.uniform(self.robot.lower, self.robot.upper, (ALWAYS_SAMPLES, self.robot.dof))
        A, B, _ = self.segments(q)
        drop = []
        for p in self_rows:
            ci, _, cj = self._pairs[p]
            dist, _, _ = _seg_seg(A[:, ci], B[:, ci], A[:, cj], B[:, cj])
            if np.all(dist - self.radii[ci] - self.radii[cj] < 0.0):
                drop.append(p)
                self.excluded[(self.capsules[ci].name, self.capsules[cj].name)] = (
                    "always in contact"
                )
        self._pairs = np.delete(self._pairs, drop, axis=0)

    # ------------------------------------------------------------------ capsules and kinematics
    def _setup_capsules(self, caps: list[Capsule]) -> None:
        robot = self.robot
        off = 1 if robot.rail is not None else 0
        chain = robot.chain
        idx, p0, p1, rad = [], [], [], []
        for c in caps:
            if not 0 <= c.frame <= robot.arm_dof + 1:
                raise InputError(
                    f"capsule {c.name!r}: expected a frame 0..{robot.arm_dof + 1}, found {c.frame}",
                    source=robot.source or robot.name,
                )
            if c.frame == 0:
                X = robot.mount
                k = 0 if robot.rail is not None else -1  # -1: static (no rail)
            elif c.frame <= robot.arm_dof:
                X, k = np.eye(4), c.frame - 1 + off
            else:
                X, k = np.eye(4), chain.dof  # joint_frames entry of the flange
            a = X[:3, :3] @ np.asarray(c.p0, float) + X[:3, 3]
            b = X[:3, :3] @ np.asarray(c.p1, float) + X[:3, 3]
            idx.append(k)
            p0.append(a)
            p1.append(b)
            rad.append(float(c.radius))
        self.capsules: tuple[Capsule, ...] = tuple(caps)
        self._cap_index = np.array(idx, dtype=int)
        self._cap_p0 = np.array(p0)
        self._cap_p1 = np.array(p1)
        self.radii = np.array(rad)
        # the chain joints moving each capsule (joints 0..m, m = the capsule's chain joint)
        m = np.where(self._cap_index == chain.dof, chain.dof - 1, self._cap_index)
        self._cap_last_joint = m
        self._axes = np.array([j.axis for j in chain.joints], dtype=float)
        self._revolute = np.array([j.kind == "revolute" for j in chain.joints])
        self._q_index = np.array([j.q_index for j in chain.joints], dtype=int)

    def segments(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """World core segments of every capsule.

        Parameters
        ----------
        q : np.ndarray
            (N, dof) joint values (rad, m).

        Returns
        -------
        A, B : np.ndarray
            (N, C, 3) end points, m.
        frames : np.ndarray
            (N, dof + 2, 4, 4) the chain's joint frames (for Jacobians).
        """
        F = self.robot.chain.joint_frames(q)
        N = q.shape[0]
        C = len(self.capsules)
        A = np.empty((N, C, 3))
        B = np.empty((N, C, 3))
        for ci in range(C):
            k = self._cap_index[ci]
            if k < 0:
                T = np.broadcast_to(np.eye(4), (N, 4, 4))
            else:
                T = F[:, k]
            A[:, ci] = T[:, :3, :3] @ self._cap_p0[ci] + T[:, :3, 3]
            B[:, ci] = T[:, :3, :3] @ self._cap_p1[ci] + T[:, :3, 3]
        return A, B, F

    def point_jacobian(self, frames: np.ndarray, capsule: np.ndarray, p: np.ndarray) -> np.ndarray:
        """Linear-velocity Jacobians of points rigidly attached to capsules.

        Geometric Jacobian from the same joint frames the FK uses: column j is
        ``z_j x (p - o_j)`` for a revolute joint and ``z_j`` for a prismatic one, for the joints
        that move the capsule (exact, no finite-difference step or pinocchio frame bookkeeping;
        the tests check it against finite differences of the FK).

        Parameters
        ----------
        frames : np.ndarray
            (K, dof + 2, 4, 4) joint frames of each row's configuration (:meth:`segments`).
        capsule : np.ndarray
            (K,) capsule index.
        p : np.ndarray
            (K, 3) world points, m.

        Returns
        -------
        np.ndarray
            (K, 3, dof) in robot joint order (m/rad or m/m).
        """
        return self._columns_point(frames, np.asarray(capsule, dtype=int), p).transpose(0, 2, 1)

    def _columns(self, cols: np.ndarray) -> np.ndarray:
        """(K, nj, 3) chain-order columns -> (K, dof, 3) robot joint order."""
        out = np.zeros((cols.shape[0], self.robot.dof, 3))
        out[:, self._q_index] = cols
        return out

    # ------------------------------------------------------------------ evaluation
    def _evaluate(self, q: np.ndarray, mode: str, cutoff: float) -> _Pairs:
        """Signed distances of every pair at every sample (exact where it matters).

        mode ``"min"``: exact for every pair that can be the sample's minimum; ``"cut"``: exact for
        every pair whose distance is <= cutoff.  Pruned entries hold a lower bound (> threshold).
        """
        out = []
        for lo in range(0, q.shape[0], CHUNK):
            out.append(self._evaluate_chunk(q[lo : lo + CHUNK], mode, cutoff))
        return _Pairs(
            *(
                np.concatenate([getattr(o, f) for o in out])
                for f in ("d", "exact", "n", "p_robot", "p_other")
            )
        )

    def _evaluate_chunk(self, q: np.ndarray, mode: str, cutoff: float) -> _Pairs:
        A, B, _ = self.segments(q)
        N, P = q.shape[0], self._pairs.shape[0]
        r = self.radii
        d = np.full((N, P), np.inf)
        exact = np.zeros((N, P), dtype=bool)
        nrm = np.zeros((N, P, 3))
        pr = np.zeros((N, P, 3))
        po = np.zeros((N, P, 3))
        if P == 0:
            return _Pairs(d, exact, nrm, pr, po)
        lb = np.full((N, P), -np.inf)
        ub = np.full((N, P), np.inf)
        local: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        for p, (ci, kind, oi) in enumerate(self._pairs):
            if kind == 0:
                bx = self._boxes[oi][1]
                a = (A[:, ci] - bx.p) @ bx.R
                b = (B[:, ci] - bx.p) @ bx.R
                local[p] = (a, b)
                half_len = 0.5 * np.linalg.norm(b - a, axis=-1)
                hb = np.broadcast_to(bx.h, a.shape)
                lb[:, p] = _point_box_sd(0.5 * (a + b), hb) - half_len - r[ci]
                ub[:, p] = np.minimum(_point_box_sd(a, hb), _point_box_sd(b, hb)) - r[ci]
            elif kind == 2:
                dist, c1, c2 = _seg_seg(A[:, ci], B[:, ci], A[:, oi], B[:, oi])
                # crossing cores: d = -(r1 + r2) exactly, separated along the common normal
                n_, ok = _unit(c1 - c2, 1e-12)
                alt, _ = _unit(np.cross(B[:, ci] - A[:, ci], B[:, oi] - A[:, oi]))
                n_ = np.where(ok[:, None], n_, alt)
                d[:, p] = dist - r[ci] - r[oi]
                exact[:, p] = True
                nrm[:, p] = n_
                pr[:, p] = c1 - r[ci] * n_
                po[:, p] = c2 + r[oi] * n_
                lb[:, p] = ub[:, p] = d[:, p]
            elif mode == "min":
                ub[:, p] = self._meshes[oi][1].upper_bound(A[:, ci], B[:, ci]) - r[ci]
        if mode == "min":
            thr = np.minimum(np.min(ub, axis=1), cutoff)
        else:
            thr = np.full(N, cutoff)
        for p, (ci, kind, oi) in enumerate(self._pairs):
            if kind == 0:
                sel = np.nonzero(lb[:, p] <= thr)[0]
                d[:, p] = np.maximum(lb[:, p], thr)  # lower bound where pruned
                if sel.size == 0:
                    continue
                bx = self._boxes[oi][1]
                a, b = local[p]
                sd, n_, c, y = _seg_box(a[sel], b[sel], np.broadcast_to(bx.h, (sel.size, 3)))
                d[sel, p] = sd - r[ci]
                exact[sel, p] = True
                nw = n_ @ bx.R.T
                nrm[sel, p] = nw
                cw = c @ bx.R.T + bx.p
                pr[sel, p] = cw - r[ci] * nw
                po[sel, p] = y @ bx.R.T + bx.p
            elif kind == 1:
                mesh = self._meshes[oi][1]
                sd, n_, c, y, ex = mesh.query(A[:, ci], B[:, ci], np.maximum(thr, 0.0) + r[ci])
                d[:, p] = sd - r[ci]
                exact[:, p] = ex
                nrm[:, p] = n_
                pr[:, p] = c - r[ci] * n_
                po[:, p] = y
        return _Pairs(d, exact, nrm, pr, po)

    def _check_q(self, q: np.ndarray, name: str = "q_samples") -> np.ndarray:
        q = self.robot.check_q(q, name)
        return q.reshape(-1, self.robot.dof) if q.ndim != 2 else q

    # ------------------------------------------------------------------ public queries
    def distances(self, q_samples: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Minimum signed distance per sample with its pair and witness points.

        Parameters
        ----------
        q_samples : np.ndarray
            (N, dof) joint values.

        Returns
        -------
        d : np.ndarray
            (N,) minimum signed distance, m (negative: penetration depth); +inf without pairs.
        pair : np.ndarray
            (N,) index into :attr:`pair_names` (-1 without pairs).
        witness : np.ndarray
            (N, 2, 3) robot point and obstacle (or second capsule) point, m.
        """
        q = self._check_q(q_samples)
        res = self._evaluate(q, "min", np.inf)
        return self._reduce(res)

    def _reduce(self, res: _Pairs) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        N = res.d.shape[0]
        if res.d.shape[1] == 0:
            return np.full(N, np.inf), np.full(N, -1), np.zeros((N, 2, 3))
        dd = np.where(res.exact, res.d, np.inf)
        k = np.argmin(dd, axis=1)
        idx = np.arange(N)
        w = np.stack([res.p_robot[idx, k], res.p_other[idx, k]], axis=1)
        return dd[idx, k], k, w

    def pair_distances(
        self, q_samples: np.ndarray, cutoff: float = np.inf
    ) -> tuple[np.ndarray, np.ndarray]:
        """Signed distance of every pair, exact up to ``cutoff`` (m).

        Returns
        -------
        d : np.ndarray
            (N, P), m; entries above ``cutoff`` may hold a lower bound (> cutoff).
        exact : np.ndarray
            (N, P) bool.
        """
        q = self._check_q(q_samples)
        res = self._evaluate(q, "cut", float(cutoff))
        return res.d, res.exact

    def first_collision(self, q_samples: np.ndarray, t: np.ndarray) -> Collision | None:
        """The first sample in contact (d < 0), or None.

        Parameters
        ----------
        q_samples : np.ndarray
            (N, dof).
        t : np.ndarray
            (N,) sample times, s.

        Returns
        -------
        Collision | None
            Pair and time of the first sample in contact; depth = the deepest penetration over
            the run of consecutive samples in contact that starts there.
        """
        q = self._check_q(q_samples)
        t = _check_times(t, q.shape[0])
        res = self._evaluate(q, "cut", 0.0)
        d, pair, _ = self._reduce(res)
        hit = np.nonzero(d < 0.0)[0]
        if hit.size == 0:
            return None
        i = int(hit[0])
        j = i
        while j + 1 < d.size and d[j + 1] < 0.0:
            j += 1
        return Collision(self.pair_names[pair[i]], float(t[i]), i, float(-d[i : j + 1].min()))

    def distance_rows(
        self, q: np.ndarray, influence: float, margin: float, *, dq_dr: np.ndarray | None = None
    ) -> DistanceRows:
        """Linearised minimum-distance rows of every pair closer than ``influence``.

        For a pair at signed distance d with unit normal n (gradient of d w.r.t. the robot
        witness point), ``dd/dq = n^T J_p(p_robot)`` (minus ``n^T J_p(p_other)`` for a second
        robot capsule).  J_p is the geometric point Jacobian of :meth:`point_jacobian` (exact,
        from the FK's own joint frames; equal to pinocchio's at the TCP, see the tests).  The row
        is the gradient of d where the closest points are unique (d > 0) or the deepest facet is
        unique (d < 0, envelope theorem on the support-function depth); where they are not (a
        link parallel to a face) d has a kink and the row is one of its one-sided gradients.

        Parameters
        ----------
        q : np.ndarray
            (dof,) or (N, dof).
        influence : float
            Rows for pairs with d < influence, m.
        margin : float
            Clearance to keep, m: row ``jac @ dq >= margin - d``.
        dq_dr : np.ndarray | None
            (N, dof) dq/dr per sample (:func:`clearance_slope`); adds ``dr = jac @ dq/dr``.

        Returns
        -------
        DistanceRows
        """
        if not (isinstance(influence, (int, float)) and math.isfinite(influence) and influence > 0):
            raise InputError(
                f"expected a finite influence distance > 0 m, found {influence!r}",
                where="influence",
            )
        if not (
            isinstance(margin, (int, float)) and math.isfinite(margin) and 0 <= margin < influence
        ):
            raise InputError(
                f"expected a margin in [0, influence) m, found {margin!r}", where="margin"
            )
        q = self._check_q(q, "q")
        res = self._evaluate(q, "cut", float(influence))
        close = res.exact & (res.d < influence)
        si, pi = np.nonzero(close)
        d = res.d[si, pi]
        n = res.n[si, pi]
        prob, poth = res.p_robot[si, pi], res.p_other[si, pi]
        _, _, F = self.segments(q)
        Fk = F[si]
        ci = self._pairs[pi, 0]
        Jr = self._columns_point(Fk, ci, prob)
        jac = np.einsum("kjc,kc->kj", Jr, n)
        second = self._pairs[pi, 1] == 2
        if second.any():
            Jo = self._columns_point(Fk[second], self._pairs[pi[second], 2], poth[second])
            jac[second] -= np.einsum("kjc,kc->kj", Jo, n[second])
        dr = None
        if dq_dr is not None:
            dq_dr = np.asarray(dq_dr, dtype=float).reshape(-1, self.robot.dof)
            if dq_dr.shape[0] != q.shape[0]:
                raise InputError(
                    f"expected dq_dr of shape ({q.shape[0]}, {self.robot.dof}), found "
                    f"{dq_dr.shape}",
                    where="dq_dr",
                )
            dr = np.einsum("kj,kj->k", jac, dq_dr[si])
        return DistanceRows(si, pi, d, n, prob, poth, jac, margin - d, dr)

    def _columns_point(self, frames: np.ndarray, capsule: np.ndarray, p: np.ndarray) -> np.ndarray:
        nj = self._axes.shape[0]
        R = frames[:, :nj, :3, :3]
        O = frames[:, :nj, :3, 3]
        Z = np.einsum("kjab,jb->kja", R, self._axes)
        cols = np.where(self._revolute[None, :, None], np.cross(Z, p[:, None, :] - O), Z)
        last = self._cap_last_joint[capsule]
        moving = (np.arange(nj)[None, :] <= last[:, None]) & (self._cap_index[capsule] >= 0)[
            :, None
        ]
        return self._columns(np.where(moving[..., None], cols, 0.0))

    # ------------------------------------------------------------------ fcl
    def _fcl_setup(self) -> None:
        import fcl

        caps = []
        for ci, c in enumerate(self.capsules):
            length = float(np.linalg.norm(self._cap_p1[ci] - self._cap_p0[ci]))
            geom = (
                fcl.Capsule(float(c.radius), length) if length > 0 else fcl.Sphere(float(c.radius))
            )
            caps.append(fcl.CollisionObject(geom, fcl.Transform()))
        obs = []
        for ob in self.obstacles:
            if isinstance(ob, BoxObstacle):
                geom = fcl.Box(*map(float, ob.size))
                obs.append(
                    fcl.CollisionObject(
                        geom, fcl.Transform(ob.pose[:3, :3].copy(), ob.pose[:3, 3].copy())
                    )
                )
            else:
                m = fcl.BVHModel()
                V = np.asarray(ob.mesh.vertices, dtype=float)
                Fc = np.asarray(ob.mesh.faces, dtype=int)
                m.beginModel(len(V), len(Fc))
                m.addSubModel(V, Fc)
                m.endModel()
                obs.append(fcl.CollisionObject(m, fcl.Transform()))
        box_obj = [obs[i] for i, _ in self._boxes]
        mesh_obj = [obs[i] for i, _ in self._meshes]
        # GJK solver "independent" (1): no crash seen with it on meshes (libccd segfaulted once).
        self._fcl = (fcl, caps, box_obj, mesh_obj, fcl.CollisionRequest(gjk_solver_type=1))

    @property
    def fcl_objects(self) -> tuple[list, list]:
        """fcl CollisionObjects: (capsules, obstacles in the order of :attr:`obstacles`)."""
        if self._fcl is None:
            self._fcl_setup()
        _, caps, box_obj, mesh_obj, _ = self._fcl
        obs: list = [None] * len(self.obstacles)
        for (i, _), o in zip(self._boxes, box_obj):
            obs[i] = o
        for (i, _), o in zip(self._meshes, mesh_obj):
            obs[i] = o
        return caps, obs

    def collides_fcl(self, q_samples: np.ndarray) -> np.ndarray:
        """fcl's boolean collision test of every pair, (N, P) bool (independent of the numpy
        distances; one Python call per pair, ~1 us each)."""
        q = self._check_q(q_samples)
        if self._fcl is None:
            self._fcl_setup()
        fcl, caps, box_obj, mesh_obj, req = self._fcl
        A, B, _ = self.segments(q)
        out = np.zeros((q.shape[0], self._pairs.shape[0]), dtype=bool)
        for i in range(q.shape[0]):
            for ci, obj in enumerate(caps):
                a, b = A[i, ci], B[i, ci]
                u = b - a
                R = _frame_to_z(u) if np.linalg.norm(u) > 0 else np.eye(3)
                obj.setTransform(fcl.Transform(R, 0.5 * (a + b)))
            for p, (ci, kind, oi) in enumerate(self._pairs):
                other = box_obj[oi] if kind == 0 else mesh_obj[oi] if kind == 1 else caps[oi]
                out[i, p] = fcl.collide(caps[ci], other, req, fcl.CollisionResult()) > 0
        return out


# ==================================================================================================
# redundancy derivative
# ==================================================================================================


def clearance_slope(
    robot: Robot,
    T: np.ndarray,
    r: np.ndarray,
    branch: int | np.ndarray,
    *,
    step: float = SLOPE_STEP,
) -> np.ndarray:
    """dq/dr along one IK branch for fixed TCP poses, by central differences of ``robot.ik_all``.

    The QP varies the redundancy r (arm angle or rail position) with the TCP pose held; the
    clearance changes by ``dd/dr = (dd/dq) (dq/dr)`` (pass the result as ``dq_dr`` to
    :meth:`Scene.distance_rows`).

    Parameters
    ----------
    robot : Robot
        A robot with redundancy.
    T : np.ndarray
        (N, 4, 4) world <- TCP poses.
    r : np.ndarray
        (N,) redundancy values (rad or m).
    branch : int | np.ndarray
        IK branch index (or (N,) indices).
    step : float
        Difference step (rad or m).

    Returns
    -------
    np.ndarray
        (N, dof); NaN rows where the branch does not exist at r - step or r + step.
    """
    if robot.redundancy is None:
        raise InputError(f"robot {robot.name!r} has no redundancy", where="robot")
    T = np.asarray(T, dtype=float)
    if T.ndim == 2:
        T = T[None]
    r = np.broadcast_to(np.asarray(r, dtype=float), T.shape[:1])
    idx = np.arange(T.shape[0])
    br = np.broadcast_to(np.asarray(branch, dtype=int), T.shape[:1])
    if np.any(br < 0) or np.any(br >= robot.n_branches):
        raise InputError(
            f"expected a branch in 0..{robot.n_branches - 1}, found {branch!r}", where="branch"
        )
    if np.ndim(branch) == 0:  # one branch held: solve only it
        qp = robot.ik_branch(T, r + step, int(branch))
        qm = robot.ik_branch(T, r - step, int(branch))
    else:
        qp = robot.ik_all(T, r + step)[idx, br]
        qm = robot.ik_all(T, r - step)[idx, br]
    dq = qp - qm
    rev = robot.revolute
    dq[:, rev] = (dq[:, rev] + np.pi) % (2.0 * np.pi) - np.pi  # why: ik_all wraps the angles
    return dq / (2.0 * step)


# ==================================================================================================
# validation with a motion bound
# ==================================================================================================


def motion_levers(scene: Scene) -> np.ndarray:
    """Configuration-independent lever arms lambda (C, dof) of every capsule, m per (rad/s).

    Any core point p of capsule c moves at most at ``sum_j |qd_j| lambda[c, j]`` (m/s):
    revolute joint j moves p at ``|z_j x (p - o_j)| <= |p - o_j|``, and by the triangle
    inequality along the chain ``|p - o_j| <= sum_{k=j+1..m} |t_k| + max |p - o_m|``, where t_k
    is the translation of joint k's placement (the distance between consecutive joint origins,
    constant for revolute joints; prismatic joints between add their largest travel) and o_m the
    origin of the capsule's chain frame; a prismatic joint moves every point at |qd_j| (lambda = 1).
    """
    robot = scene.robot
    joints = robot.chain.joints
    trans = np.array([np.linalg.norm(j.placement[:3, 3]) for j in joints])
    travel = np.array(
        [
            0.0
            if j.kind == "revolute"
            else max(abs(robot.lower[j.q_index]), abs(robot.upper[j.q_index]))
            for j in joints
        ]
    )
    lev = np.zeros((len(scene.capsules), robot.dof))
    flange_t = np.linalg.norm(robot.chain.flange[:3, 3])
    for ci in range(len(scene.capsules)):
        k = scene._cap_index[ci]
        if k < 0:
            continue
        m = scene._cap_last_joint[ci]
        extra = flange_t if k == robot.chain.dof else 0.0
        # capsule points in the frame of chain joint m (the flange frame sits flange_t beyond it)
        rho = max(np.linalg.norm(scene._cap_p0[ci]), np.linalg.norm(scene._cap_p1[ci])) + extra
        for j in range(m + 1):
            if joints[j].kind == "prismatic":
                lev[ci, joints[j].q_index] = 1.0
            else:
                lev[ci, joints[j].q_index] = float(
                    np.sum(trans[j + 1 : m + 1]) + np.sum(travel[j + 1 : m + 1]) + rho
                )
    return lev


@dataclass
class Validation:
    """Outcome of :func:`validate`.

    Attributes
    ----------
    collision_free : bool
        Certified: no contact at any sample nor between samples (motion bound, refined by interval
        halving where needed).
    min_clearance : float
        Smallest signed distance over all evaluated instants (samples and halving points), m.
    lower_bound : float
        Certified lower bound of the clearance over the whole trajectory, m.
    clearance : np.ndarray
        (N,) minimum signed distance at every output sample, m (for plots).
    pair : np.ndarray
        (N,) index of the closest pair per sample (``pair_names``).
    pair_names : tuple
    closest_pair : tuple[str, str] | None
        Pair at ``min_clearance``.
    closest_time : float
        Time of ``min_clearance``, s.
    collision : Collision | None
        First contact (pair, time, depth).
    uncertified : list[tuple[float, float]]
        Time spans where neither a contact nor freedom could be shown after
        :data:`MAX_SUBDIVISION` halvings (treated as not collision-free).
    fcl_disagreements : int
        Samples where fcl's boolean test found a contact the exact distance did not (counted as
        contacts).
    margin : float
        Clearance asked for, m; ``below_margin`` tells whether ``min_clearance`` < margin.
    queries : int
        Capsule-obstacle distance queries made.
    interval_bound : np.ndarray
        (N - 1,) the motion bound ``(d_i + d_i+1 - V h) / 2`` of every output interval before
        any halving, m.
    """

    collision_free: bool
    min_clearance: float
    lower_bound: float
    clearance: np.ndarray
    pair: np.ndarray
    pair_names: tuple
    closest_pair: tuple[str, str] | None
    closest_time: float
    collision: Collision | None
    uncertified: list = field(default_factory=list)
    fcl_disagreements: int = 0
    margin: float = 0.0
    queries: int = 0
    interval_bound: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def min_clearance_mm(self) -> float:
        return self.min_clearance * 1000.0

    @property
    def below_margin(self) -> bool:
        return self.min_clearance < self.margin

    def report(self) -> dict:
        """The figures for ``report.json``."""
        return {
            "min_clearance_mm": self.min_clearance * 1000.0,
            "clearance_lower_bound_mm": self.lower_bound * 1000.0,
            "closest_pair": list(self.closest_pair) if self.closest_pair else None,
            "closest_time_s": self.closest_time,
            "collision_free": self.collision_free,
            "collision": None if self.collision is None else self.collision.as_dict(),
            "uncertified_spans_s": [list(s) for s in self.uncertified],
            "margin_mm": self.margin * 1000.0,
        }


def _check_times(t: Any, n: int) -> np.ndarray:
    try:
        t = np.asarray(t, dtype=float)
    except (TypeError, ValueError):
        raise InputError("expected a numeric array of times", where="t") from None
    if t.shape != (n,):
        raise InputError(f"expected {n} sample times, found shape {t.shape}", where="t")
    if not np.all(np.isfinite(t)):
        raise InputError("expected finite times, found NaN or Inf", where="t")
    if n > 1 and np.any(np.diff(t) <= 0):
        raise InputError("expected strictly increasing times", where="t")
    return t


def _interpolate(
    q0: np.ndarray,
    q1: np.ndarray,
    v0: np.ndarray | None,
    v1: np.ndarray | None,
    h: np.ndarray,
    s: np.ndarray,
) -> np.ndarray:
    """Cubic Hermite (with rates) or linear interpolation at fractions s in [0, 1]."""
    if v0 is None:
        return q0 + s[:, None] * (q1 - q0)
    s2, s3 = s * s, s * s * s
    h00, h10, h01, h11 = 2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s, -2 * s3 + 3 * s2, s3 - s2
    hh = h[:, None]
    return h00[:, None] * q0 + h10[:, None] * hh * v0 + h01[:, None] * q1 + h11[:, None] * hh * v1


def validate(
    robot: Robot,
    t: np.ndarray,
    q: np.ndarray,
    scene: Scene,
    *,
    margin: float = 0.0,
    qd: np.ndarray | None = None,
    qdd: np.ndarray | None = None,
    fcl_check: bool = True,
) -> Validation:
    """Check a trajectory at every output sample and bound what happens between samples.

    Motion bound (why a sample interval [t_i, t_i+1] of length h with no contact at its ends can
    still be certified free):

    1. Joint rates.  If |qdd_j| <= a_j on the interval, then
       ``|qd_j(t)| <= min(|qd_j(t_i)| + a_j (t - t_i), |qd_j(t_i+1)| + a_j (t_i+1 - t))
       <= (|qd_j(t_i)| + |qd_j(t_i+1)| + a_j h) / 2 =: w_j``.  Without ``qd`` the mean value
       theorem gives ``w_j = |q_j(t_i+1) - q_j(t_i)| / h + a_j h``.  a_j is the robot's
       acceleration limit (the planner's references respect it), or the largest |qdd_j| at the
       two samples if larger.
    2. Point speeds.  A point p of capsule c moves at
       ``|v| <= sum_j |qd_j| |p - o_j| <= V_c := sum_j w_j lambda[c, j]`` with the
       configuration-independent levers of :func:`motion_levers`.
    3. Distances.  The signed distance of a capsule to a static obstacle is 1-Lipschitz in the
       largest displacement of its core points (``d = sd(core) - radius``, and the signed
       distance of convex pieces is 1-Lipschitz under Hausdorff perturbations), so
       ``|dd/dt| <= V_c`` (``V_a + V_b`` for two capsules).  Hence on the interval
       ``d(t) >= max(d_i - V (t - t_i), d_i+1 - V (t_i+1 - t)) >= (d_i + d_i+1 - V h) / 2``,
       with V the largest rate over the pairs and d the per-sample minimum over the pairs.
       If that bound is > 0 the interval is free.
    4. Otherwise the interval is halved (the joint path between samples is the cubic Hermite
       interpolant of q and qd, or linear without qd), the midpoint is checked, and step 3 is
       repeated on both halves with the same V, up to :data:`MAX_SUBDIVISION` times.

    Parameters
    ----------
    robot : Robot
    t : np.ndarray
        (N,) sample times, s.
    q : np.ndarray
        (N, dof) joint references.
    scene : Scene
        Built for ``robot``.
    margin : float
        Clearance asked for, m (reported as ``below_margin``; contacts are d < 0).
    qd, qdd : np.ndarray | None
        (N, dof) joint rates and accelerations (tighter bound, Hermite interpolation).
    fcl_check : bool
        Also run fcl's boolean test where the exact clearance is below :data:`FCL_CHECK_BAND`.

    Returns
    -------
    Validation
    """
    if scene.robot is not robot and (
        scene.robot.name != robot.name or scene.robot.dof != robot.dof
    ):
        raise InputError(
            f"scene built for robot {scene.robot.name!r}, not {robot.name!r}", where="scene"
        )
    q = robot.check_q(q, "q")
    if q.ndim != 2 or q.shape[0] < 1:
        raise InputError(f"expected q of shape (N, {robot.dof}), found {q.shape}", where="q")
    N = q.shape[0]
    t = _check_times(t, N)
    if not (isinstance(margin, (int, float)) and math.isfinite(margin) and margin >= 0):
        raise InputError(f"expected a margin >= 0 m, found {margin!r}", where="margin")
    qd = None if qd is None else robot.check_q(qd, "qd")
    qdd = None if qdd is None else robot.check_q(qdd, "qdd")
    for name, arr in (("qd", qd), ("qdd", qdd)):
        if arr is not None and arr.shape != q.shape:
            raise InputError(f"expected shape {q.shape}, found {arr.shape}", where=name)

    d, pair, _ = scene.distances(q)
    queries = N * scene._pairs.shape[0]
    fcl_hit = np.zeros(N, dtype=bool)  # fcl contact where the exact distance is >= 0
    if fcl_check and scene._pairs.shape[0]:
        near = np.nonzero((d < FCL_CHECK_BAND) & (d >= 0.0))[0]
        if near.size:
            fcl_hit[near] = scene.collides_fcl(q[near]).any(axis=1)
    times = [t]
    dists = [d]
    pairs_ = [pair]
    flags = [fcl_hit]
    uncertified: list[tuple[float, float]] = []
    lower_bound = float(np.min(d)) if N else np.inf
    interval_bound = np.zeros(0)
    if N > 1:
        h = np.diff(t)
        acc = np.broadcast_to(robot.acceleration_limit, (N - 1, robot.dof)).copy()
        if qdd is not None:
            acc = np.maximum(acc, np.maximum(np.abs(qdd[:-1]), np.abs(qdd[1:])))
        if qd is not None:
            w = 0.5 * (np.abs(qd[:-1]) + np.abs(qd[1:]) + acc * h[:, None])
        else:
            w = np.abs(np.diff(q, axis=0)) / h[:, None] + acc * h[:, None]
        lev = motion_levers(scene)  # (C, dof)
        Vc = w @ lev.T  # (N-1, C)
        kinds = scene._pairs[:, 1]
        if np.any(kinds == 2):
            sp = scene._pairs[kinds == 2]
            Vmax = np.maximum(Vc.max(axis=1), (Vc[:, sp[:, 0]] + Vc[:, sp[:, 2]]).max(axis=1))
        else:
            Vmax = Vc.max(axis=1)
        # intervals: (left time, right time, left d, right d, V, index of the output interval)
        ta, tb, da, db, V, iv = t[:-1], t[1:], d[:-1], d[1:], Vmax, np.arange(N - 1)
        interval_bound = 0.5 * (da + db - V * (tb - ta))
        for depth in range(MAX_SUBDIVISION + 1):
            lbv = 0.5 * (da + db - V * (tb - ta))
            bad = (lbv <= 0.0) & (da >= 0.0) & (db >= 0.0)
            ok_lb = lbv[~bad & (da >= 0.0) & (db >= 0.0)]
            if ok_lb.size:
                lower_bound = min(lower_bound, float(ok_lb.min()))
            if not bad.any():
                break
            ta, tb, da, db, V, iv = ta[bad], tb[bad], da[bad], db[bad], V[bad], iv[bad]
            if depth == MAX_SUBDIVISION:
                uncertified = [(float(x), float(y)) for x, y in zip(ta, tb)]
                lower_bound = min(lower_bound, float(lbv[bad].min()))
                break
            tm = 0.5 * (ta + tb)
            hseg = t[iv + 1] - t[iv]
            s = (tm - t[iv]) / hseg
            qm = _interpolate(
                q[iv],
                q[iv + 1],
                None if qd is None else qd[iv],
                None if qd is None else qd[iv + 1],
                hseg,
                s,
            )
            dm, pm, _ = scene.distances(qm)
            queries += qm.shape[0] * scene._pairs.shape[0]
            times.append(tm)
            dists.append(dm)
            pairs_.append(pm)
            flags.append(np.zeros(tm.size, dtype=bool))
            ta, tb = np.concatenate([ta, tm]), np.concatenate([tm, tb])
            da, db = np.concatenate([da, dm]), np.concatenate([dm, db])
            V, iv = np.concatenate([V, V]), np.concatenate([iv, iv])
    T_all = np.concatenate(times)
    D_all = np.concatenate(dists)
    P_all = np.concatenate(pairs_)
    H_all = np.concatenate(flags)
    order = np.argsort(T_all, kind="stable")
    T_all, D_all, P_all, H_all = T_all[order], D_all[order], P_all[order], H_all[order]
    k = int(np.argmin(D_all))
    min_clear = float(D_all[k])
    names = scene.pair_names
    closest = names[P_all[k]] if P_all[k] >= 0 else None
    collision = None
    touching = (D_all < 0.0) | H_all
    contact = np.nonzero(touching)[0]
    if contact.size:
        i = int(contact[0])
        j = i
        while j + 1 < D_all.size and touching[j + 1]:
            j += 1
        sample = int(np.searchsorted(t, T_all[i]))
        collision = Collision(
            names[P_all[i]] if P_all[i] >= 0 else ("?", "?"),
            float(T_all[i]),
            min(sample, N - 1),
            float(max(0.0, -D_all[i : j + 1].min())),
        )
        lower_bound = min(lower_bound, min_clear, 0.0)
    return Validation(
        collision_free=collision is None and not uncertified,
        min_clearance=min_clear,
        lower_bound=float(lower_bound),
        clearance=d,
        pair=pair,
        pair_names=names,
        closest_pair=closest,
        closest_time=float(T_all[k]),
        collision=collision,
        uncertified=uncertified,
        fcl_disagreements=int(fcl_hit.sum()),
        margin=float(margin),
        queries=int(queries),
        interval_bound=interval_bound,
    )

"""Obstacles of a collision scene: booth boxes and workpiece meshes (world frame, m).

:class:`BoxObstacle` (booth walls, ceiling, conveyor) and :class:`MeshObstacle` (the workpiece,
any triangle soup: watertight or not), their checked constructors, and :func:`check_base` (no
obstacle may contain the robot's base).  A job file lists them as ``[[scene.box]]`` and
``[[scene.mesh]]`` tables (mm, degrees; read by :func:`planner.io.scene.scene_from_job`).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import trimesh

from planner.collision.geometry import _triangles, _winding_number
from planner.conventions import MAX_ABS_MM
from robots.errors import InputError
from robots.model import Robot
from robots.transforms import pose_from_xyz_rpy

__all__ = [
    "BoxObstacle",
    "MeshObstacle",
    "Obstacle",
    "box_obstacle",
    "mesh_obstacle",
    "check_base",
    "check_mesh_coordinates",
]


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
    check_mesh_coordinates(mesh, source, where)


def check_mesh_coordinates(
    mesh: trimesh.Trimesh, source: str | None, where: str | None, origin: str = ""
) -> None:
    """InputError when a world-frame vertex (m) lies beyond :data:`MAX_ABS_MM` of any axis.

    The bound of every other coordinate input (job keys, waypoints): beyond it the distances
    lose their meaning (and trimesh's vertex merging overflows).  ``origin`` ends the message
    (e.g. which job key named the file)."""
    if len(mesh.vertices) == 0:
        return
    v = np.abs(np.asarray(mesh.vertices, dtype=float))
    worst = float(v.max()) * 1000.0
    if not worst <= MAX_ABS_MM:
        raise InputError(
            f"expected mesh vertex coordinates within +-{MAX_ABS_MM:.0e} mm of the world origin "
            f"(after placing), found {worst:.6g} mm{origin}",
            source=source,
            where=where,
        )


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

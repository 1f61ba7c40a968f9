"""The job file's ``[scene]`` table: booth boxes and workpiece meshes as collision obstacles.

In: a job TOML with ``[[scene.box]]`` and ``[[scene.mesh]]`` tables (mm, degrees; mesh files
relative to the job file, read by :func:`planner.io.mesh.read_mesh` with its size caps).  Out:
:class:`~planner.collision.BoxObstacle` and :class:`~planner.collision.MeshObstacle` in the world
frame (m), checked not to contain the robot's base, every mesh vertex within
:data:`planner.conventions.MAX_ABS_MM` of the world origin after placing.  The ``[scene]`` table
itself may hold ``clearance_margin`` (mm) and ``clearance_rule`` (``"refuse"`` | ``"warn"``), read
by :func:`scene_clearance`.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import trimesh

import robots
from planner.collision import (
    CLEARANCE_RULES,
    DEFAULT_CLEARANCE_MARGIN,
    DEFAULT_CLEARANCE_RULE,
    BoxObstacle,
    MeshObstacle,
    Obstacle,
    Scene,
    check_base,
    check_mesh_coordinates,
    validate,
)
from planner.conventions import MAX_ABS_MM, MAX_JOB_BYTES
from planner.io.mesh import place_mesh, read_mesh
from robots.errors import InputError
from robots.model import Robot
from robots.tables import TomlTable
from robots.textfile import read_toml
from robots.transforms import pose_from_xyz_rpy

# Scene and validate are re-exported: planner.check finds scene_from_job, Scene and validate here.
__all__ = ["MAX_JOB_BYTES", "scene_from_job", "scene_clearance", "Scene", "validate"]

_SCENE_KEYS = {"box", "mesh", "clearance_margin", "clearance_rule"}
_BOX_KEYS = {"size", "position", "rpy", "name"}
_MESH_KEYS = {"file", "unit", "position", "rpy", "name"}


def _vec(table: TomlTable, key: str, default: Any = None, positive: bool = False) -> np.ndarray:
    """A list of 3 finite numbers (mm or deg, |x| <= MAX_ABS_MM) of a scene table."""
    v = table.vec(key, default)
    if v is None:
        raise table.err(key, "missing (a list of 3 numbers)")
    if positive and np.any(v <= 0):
        raise table.err(key, f"expected 3 numbers > 0, found {table.table[key]!r}")
    return v


def _load_mesh_file(f: Path, job_src: str, where: str) -> trimesh.Trimesh:
    """The mesh file named by the table ``where`` of the job ``job_src`` (file units)."""
    return read_mesh(f, f"key '{where}.file' of {job_src}")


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
        Unreadable job, unknown or malformed keys, a missing, unreadable or oversized mesh, a
        mesh without triangles, an obstacle containing the robot base; the message names the
        file and key.
    """
    path = Path(job_toml_path)
    src = str(path)
    data = read_toml(path, "job TOML", MAX_JOB_BYTES)
    scene = data.get("scene")
    if scene is None:
        return ()
    obstacles: list[Obstacle] = []
    for kind, i, raw, where in _scene_tables(scene, src):
        table = TomlTable(raw, src, f"{where}.", error=InputError, max_abs=MAX_ABS_MM)
        rpy = np.radians(_vec(table, "rpy", [0.0, 0.0, 0.0]))
        if kind == "box":
            obstacles.append(_box_from_table(table, src, where, i, rpy))
        else:
            obstacles.append(_mesh_from_table(table, path, where, rpy))
    if robot is None and obstacles:
        robot = _job_robot(data, path)
    if robot is not None:
        check_base(robot, obstacles)
    return tuple(obstacles)


def scene_clearance(job_toml_path: str | Path, data: dict | None = None) -> tuple[float, str]:
    """The ``[scene]`` table's ``clearance_margin`` (mm, >= 0; returned in m) and
    ``clearance_rule`` (``"refuse"`` or ``"warn"``), the defaults where not given
    (:data:`planner.collision.DEFAULT_CLEARANCE_MARGIN`, ``DEFAULT_CLEARANCE_RULE``).

    ``data``: the job's parsed TOML, if already read.  InputError naming the file and key."""
    src = str(job_toml_path)
    if data is None:
        data = read_toml(Path(job_toml_path), "job TOML", MAX_JOB_BYTES)
    scene = data.get("scene")
    if not isinstance(scene, dict):
        return DEFAULT_CLEARANCE_MARGIN, DEFAULT_CLEARANCE_RULE
    table = TomlTable(scene, src, "scene.", error=InputError, max_abs=MAX_ABS_MM)
    margin = table.number(
        "clearance_margin", DEFAULT_CLEARANCE_MARGIN * 1000.0, bounds=(0.0, MAX_ABS_MM)
    )
    rule = table.string("clearance_rule", DEFAULT_CLEARANCE_RULE, CLEARANCE_RULES)
    return margin / 1000.0, rule


def _scene_tables(scene: Any, src: str) -> Iterator[tuple[str, int, dict, str]]:
    """Yield (kind, number from 1, table, "scene.<kind>[<number>]") of every ``[[scene.box]]``,
    then every ``[[scene.mesh]]`` table, each checked for unknown keys when it is reached."""
    if not isinstance(scene, dict):
        raise InputError(
            "expected a table [scene] with [[scene.box]] / [[scene.mesh]] entries",
            source=src,
            where="key 'scene'",
        )
    extra = sorted(set(scene) - _SCENE_KEYS)
    if extra:
        raise InputError(
            "unknown key; expected box, mesh, clearance_margin or clearance_rule",
            source=src,
            where=f"key 'scene.{extra[0]}'",
        )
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
            yield kind, i, table, where


def _box_from_table(table: TomlTable, src: str, where: str, i: int, rpy: np.ndarray) -> BoxObstacle:
    """A ``[[scene.box]]`` table (number i) as a box, m; ``rpy`` already in rad."""
    size = _vec(table, "size", positive=True) / 1000.0
    pos = _vec(table, "position") / 1000.0
    name = table.string("name", f"box{i}")
    return BoxObstacle(size, pose_from_xyz_rpy(pos, rpy), name, src, where)


def _mesh_from_table(table: TomlTable, path: Path, where: str, rpy: np.ndarray) -> MeshObstacle:
    """A ``[[scene.mesh]]`` table of the job ``path`` as a placed mesh, m; ``rpy`` in rad."""
    src = str(path)
    file = table.string("file")
    if file is None:
        raise table.err("file", "missing (an STL or OBJ file)")
    unit = table.string("unit", "mm", ("mm", "m"))
    pos = _vec(table, "position", [0.0, 0.0, 0.0]) / 1000.0
    f = path.parent / file
    mesh = _load_mesh_file(f, src, where)
    place_mesh(mesh, unit, pos, rpy)
    check_mesh_coordinates(
        mesh, str(f), None, f" (from key '{where}.file' of {src}, placed by its position and rpy)"
    )
    name = table.string("name", Path(file).stem)
    return MeshObstacle(mesh, name, str(f), where)


def _job_robot(data: dict, path: Path) -> Robot | None:
    """The job's ``robot`` (a robot file next to the job, or a bundled name), if it names one."""
    ref = data.get("robot")
    if isinstance(ref, str):
        candidate = path.parent / ref
        return robots.load(candidate if (candidate.suffix and candidate.exists()) else ref)
    return None

"""Mesh files: the one reader of workpiece meshes (STL, OBJ, PLY...), with its size caps.

In: a mesh file (and, for a ``[pattern]`` table, its ``unit``, ``position`` and ``rpy`` keys).
Out: a ``trimesh.Trimesh`` in metres, placed in the world frame.  The ``[pattern]`` mesh
(:func:`load_mesh`) and the ``[[scene.mesh]]`` files (:func:`planner.io.scene.scene_from_job`)
both go through :func:`read_mesh`, so both are refused above :data:`MAX_MESH_BYTES` and
:data:`MAX_MESH_FACES`.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Protocol

import numpy as np

from robots.errors import InputError
from robots.transforms import pose_from_xyz_rpy

if TYPE_CHECKING:  # imported where a mesh is read: trimesh costs ~0.4 s of start-up
    import trimesh

__all__ = ["MAX_MESH_BYTES", "MAX_MESH_FACES", "read_mesh", "place_mesh", "load_mesh"]

#: Largest mesh file read (bytes). assumption: a workpiece STL of 5 million triangles is 250 MB.
MAX_MESH_BYTES = 256_000_000
#: Largest mesh (triangles). assumption: the raster casts rays against every triangle.
MAX_MESH_FACES = 5_000_000


class MeshTable(Protocol):
    """What :func:`load_mesh` asks of a job table (a :class:`robots.tables.TomlTable`)."""

    def err(self, key: str, msg: str) -> InputError: ...

    def file(self, key: str) -> str | None: ...

    def text(
        self, key: str, default: str | None = None, choices: tuple[str, ...] | None = None
    ) -> str | None: ...

    def vec(self, key: str, default=None) -> np.ndarray | None: ...


def _from(msg: str, origin: str | None) -> str:
    """The message, naming the job key the file came from (scene meshes)."""
    return msg if origin is None else f"{msg} (from {origin})"


def read_mesh(f: Path, origin: str | None = None) -> trimesh.Trimesh:
    """Read a mesh file as it is (file units, not placed), refusing files over the caps.

    Parameters
    ----------
    f : Path
        The mesh file.
    origin : str | None
        None for a ``[pattern]`` mesh.  For a ``[[scene.mesh]]`` file the job key that named it
        (``"key 'scene.mesh[1].file' of job.toml"``): the messages then end with
        ``(from <origin>)`` in the scene reader's wording, and the checks only the pattern raster
        needs (an empty file, a 3-D vertex array, a mesh of non-zero size) are left out.

    Returns
    -------
    trimesh.Trimesh

    Raises
    ------
    InputError
        A missing, unreadable, empty or oversized file (> :data:`MAX_MESH_BYTES` bytes or
        > :data:`MAX_MESH_FACES` triangles), a mesh without triangles or with non-finite
        vertices; the error's source is the mesh file.
    """
    size = _file_size(f, origin)
    if size > MAX_MESH_BYTES:
        raise InputError(
            _from(
                f"expected a mesh file of at most {MAX_MESH_BYTES} bytes, found {size} bytes",
                origin,
            ),
            source=str(f),
        )
    mesh = _parse(f, origin)
    if origin is None:
        verts = np.asarray(mesh.vertices)
        if verts.ndim != 2 or verts.shape[1] != 3:
            raise InputError(
                f"expected 3-D vertices, found vertex array of shape {verts.shape}", source=str(f)
            )
    if len(mesh.faces) > MAX_MESH_FACES:
        raise InputError(
            _from(f"expected at most {MAX_MESH_FACES} triangles, found {len(mesh.faces)}", origin),
            source=str(f),
        )
    if not np.all(np.isfinite(mesh.vertices)):
        raise InputError(
            "expected finite vertex coordinates, found NaN or Inf"
            if origin is None
            else _from("mesh has non-finite vertex coordinates", origin),
            source=str(f),
        )
    if origin is None and float(np.ptp(mesh.vertices, axis=0).max()) <= 0.0:
        raise InputError(
            "expected a mesh of non-zero size, found all vertices equal", source=str(f)
        )
    return mesh


def _file_size(f: Path, origin: str | None) -> int:
    """Size of an existing regular file (bytes); InputError when missing or unreadable."""
    try:
        if not f.is_file():
            if origin is not None:
                raise InputError(_from("mesh file not found", origin), source=str(f))
            raise InputError(
                "mesh file not found"
                if not f.exists()
                else "expected a mesh file, found a directory or device",
                source=str(f),
            )
        size = f.stat().st_size
    except InputError:
        raise
    except (OSError, ValueError) as exc:
        raise InputError(
            _from(f"cannot read the mesh file: {exc}", origin), source=str(f)
        ) from None
    if origin is None and size == 0:
        raise InputError("expected an STL or OBJ mesh, found an empty file", source=str(f))
    return size


def _load(name: str):
    """trimesh's reading of a file, without numpy's cast warnings: trimesh's vertex merging casts
    coordinates to integers, which overflows for coordinates far beyond any cell (those are
    refused after placing, :func:`planner.collision.check_mesh_coordinates`)."""
    import trimesh

    with np.errstate(invalid="ignore", over="ignore"):
        return trimesh.load(name, force="mesh")


def _parse(f: Path, origin: str | None) -> trimesh.Trimesh:
    """trimesh's reading of the file, with at least one triangle."""
    import trimesh

    name = str(f)
    if origin is None:
        try:
            mesh = _load(name)
        except Exception as exc:  # trimesh raises many types for malformed files
            raise InputError(f"unreadable mesh: {str(exc)[:200]}", source=name) from None
        if not hasattr(mesh, "faces") or len(mesh.faces) == 0:
            raise InputError("expected a mesh with triangles, found none", source=name)
        return mesh
    try:
        mesh = _load(name)
    except Exception as exc:  # trimesh raises many different types for malformed files
        raise InputError(
            _from(f"unreadable mesh ({type(exc).__name__}: {exc})", origin), source=name
        ) from exc
    if not isinstance(mesh, trimesh.Trimesh) or len(getattr(mesh, "faces", ())) == 0:
        raise InputError(_from("mesh has no triangles", origin), source=name)
    return mesh


def place_mesh(
    mesh: trimesh.Trimesh, unit: str | None, position: np.ndarray, rpy: np.ndarray
) -> None:
    """Scale a mesh from ``unit`` ("mm" or "m") to metres, then move it by the pose ``position``
    (m) and roll-pitch-yaw ``rpy`` (rad), in place."""
    if unit == "mm":
        mesh.apply_scale(0.001)
    mesh.apply_transform(pose_from_xyz_rpy(position, rpy))


def load_mesh(base: Path, p: MeshTable) -> trimesh.Trimesh:
    """A workpiece mesh (STL/OBJ) from a [pattern] table, in metres, placed.

    Keys: ``mesh`` (the file, relative to ``base``, the job file's folder), ``unit`` ("mm"
    default, or "m"), ``position`` [mm] and ``rpy`` [deg] (optional).
    """
    name = p.file("mesh")
    if name is None:
        raise p.err("mesh", "missing (an STL or OBJ file)")
    mesh = read_mesh(base / name)
    unit = p.text("unit", "mm", ("mm", "m"))
    pos = p.vec("position", [0.0, 0.0, 0.0]) / 1000.0
    rpy = np.radians(p.vec("rpy", [0.0, 0.0, 0.0]))
    place_mesh(mesh, unit, pos, rpy)
    return mesh

"""The workpiece a job's ``[pattern]`` sprays, as triangles for the plots (``path3d.png``).

In: the ``[pattern]`` table of a job file (mm, degrees) and the job's folder.  Out: named
(T, 3, 3) triangles in metres, world frame: the mesh of ``raster_mesh`` (placed as the pattern
places it), the bundled shell of ``shell``, the rectangle of ``raster_plane``; nothing for the
patterns without a surface (``rectangle``, ``circle``: the gun's own path) or a waypoint CSV.
They ride on :attr:`planner.plan_types.PlanOptions.workpiece` to the plots and do not change the
plan.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from planner.io.mesh import load_mesh
from robots.tables import TomlTable

Triangles = tuple[str, np.ndarray]


def pattern_workpiece(pattern: TomlTable | None, base: Path) -> tuple[Triangles, ...]:
    """The ``[pattern]``'s workpiece as ``((name, (T, 3, 3) triangles [m]),)``, or ``()``.

    Parameters
    ----------
    pattern
        The job's ``[pattern]`` table, already read by the pattern reader (its keys are valid),
        or None (a job with a waypoint CSV).
    base
        The job file's folder (a ``raster_mesh`` file is relative to it).
    """
    if pattern is None:
        return ()
    kind = pattern.table.get("kind")
    if kind == "raster_mesh":
        mesh = load_mesh(base, pattern)  # the pattern's own placement (unit, position, rpy)
        return ((f"workpiece ({pattern.table['mesh']})", _mesh_triangles(mesh)),)
    if kind == "shell":
        from planner.path.patterns import shell_mesh

        return (("workpiece (bundled shell)", _mesh_triangles(shell_mesh())),)
    if kind == "raster_plane":
        return (("workpiece (raster_plane rectangle)", _rectangle(pattern)),)
    return ()


def _mesh_triangles(mesh) -> np.ndarray:
    """A trimesh's faces as (T, 3, 3) vertex coordinates [m]."""
    return np.asarray(mesh.vertices, dtype=float)[np.asarray(mesh.faces)]


def _rectangle(p: TomlTable) -> np.ndarray:
    """The raster_plane's rectangle (origin corner, u, v, length_u, length_v in mm) as two
    triangles [m]."""
    o = np.asarray(p.vec("origin"), float) / 1000.0
    u, v = (np.asarray(p.vec(k), float) for k in ("u", "v"))
    lu = float(p.number("length_u")) / 1000.0
    lv = float(p.number("length_v")) / 1000.0
    du, dv = lu * u / np.linalg.norm(u), lv * v / np.linalg.norm(v)
    a, b, c, d = o, o + du, o + du + dv, o + dv
    return np.array([[a, b, c], [a, c, d]])

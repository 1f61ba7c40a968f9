"""Generated spray paths: the seed's rectangle and circle, plane and mesh rasters, a shell workpiece.

Every generator returns a :class:`planner.path.SprayPath` (SI units, world frame: origin at the
ceiling mount of the suspended robot, z up; spray axis = gun towards part = TCP z axis).

In: pattern parameters (points and sizes in m, angles in deg, speeds in m/s) or a workpiece mesh.
Out: a ``SprayPath``; the bundled patterns are checked against seed 000's comfortable reach.
Modules: :mod:`~planner.path.patterns.reach` (reach band, :func:`check_reach`),
:mod:`~planner.path.patterns.seed_shapes` (Table 7 rectangle and circle),
:mod:`~planner.path.patterns.plane_raster`, :mod:`~planner.path.patterns.mesh_raster` (ray-cast
raster over a mesh) and :mod:`~planner.path.patterns.shell` (the bundled shell workpiece).
"""

from __future__ import annotations

from planner.path.patterns import reach
from planner.path.patterns.mesh_raster import raster_mesh
from planner.path.patterns.plane_raster import raster_plane
from planner.path.patterns.reach import *  # noqa: F403  (its __all__, re-exported below)
from planner.path.patterns.seed_shapes import circle, rectangle
from planner.path.patterns.shell import shell_mesh, shell_raster
from planner.path.waypoints import read_waypoints_csv, write_waypoints_csv

__all__ = [
    *reach.__all__,
    "rectangle",
    "circle",
    "raster_plane",
    "raster_mesh",
    "shell_mesh",
    "shell_raster",
    "write_waypoints_csv",
    "read_waypoints_csv",
]

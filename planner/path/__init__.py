"""The spray path: from what the user wrote to TCP frames along a resampled curve.

In: a waypoint CSV (mm, world frame, spray axis gun -> part), a pattern over a plane or a
workpiece mesh.  Out: ``SprayPath`` (strokes of points and spray axes), ``SampledStroke`` (arc
length, positions, axes, derivatives; corners blended or stopped) and TCP frames (``poses``).

Modules: ``stroke`` (Stroke, SprayPath, SampledStroke, make_stroke), ``waypoints`` (the CSV
format), ``curves`` (lines, blend arcs and splines a resampled stroke is made of), ``resample``
(arc-length resampling), ``poses`` (TCP frames) and the ``patterns`` sub-package (generated paths,
imported on its own: ``from planner.path import patterns``).
"""

from __future__ import annotations

from planner.path.poses import reference_x, tcp_poses
from planner.path.resample import resample, resample_path
from planner.path.stroke import SampledStroke, SprayPath, Stroke, make_stroke
from planner.path.waypoints import read_waypoints_csv, write_waypoints_csv

__all__ = [
    "SprayPath",
    "Stroke",
    "SampledStroke",
    "make_stroke",
    "read_waypoints_csv",
    "write_waypoints_csv",
    "resample",
    "resample_path",
    "tcp_poses",
    "reference_x",
]

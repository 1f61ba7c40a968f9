"""The spray-path pipeline: path -> redundancy -> timing -> collision -> outputs, and its I/O.

Sub-packages, one per stage of the data flow: ``path`` (waypoints, patterns, resampling, TCP
frames), ``redundancy`` (branch and redundant coordinate), ``timing`` (TOPP-RA, jerk-limited time
law, Ruckig moves), ``collision`` (distances, clearance rows, certification), ``sim`` (plants,
controllers, verification) and ``io`` (job, scene, mesh and trajectory files, reports, plots).
``pipeline``, ``check`` and ``batch`` sit at the top.
"""

from pathlib import Path

#: The bundled example jobs and meshes.
EXAMPLES_DIR = Path(__file__).resolve().parent / "examples"

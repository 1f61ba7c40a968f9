"""Collision: the robot's capsules against booth boxes and workpiece meshes.

In: a ``Robot`` (capsules, gun body) and obstacles.  Out: signed distances and their gradients
(QP clearance rows), and the validation of a sampled trajectory with a motion bound between
samples (certified clearance or the first collision).

Modules: ``geometry`` (exact segment-box / segment-triangle kernels), ``obstacles`` (boxes,
meshes, the base check), ``mesh_tree`` (the compiled bounding-sphere hierarchy), ``scene``
(:class:`Scene`: pairs, distances, QP rows), ``fcl_check`` (fcl's boolean second opinion),
``clearance`` (dq/dr, motion levers) and ``certify`` (:func:`validate`).  The job file's
``[scene]`` table is read in :mod:`planner.io.scene`.
"""

from planner.collision import obstacles
from planner.collision.certify import (
    CLEARANCE_RULES,
    DEFAULT_CLEARANCE_MARGIN,
    DEFAULT_CLEARANCE_RULE,
    Validation,
    validate,
)
from planner.collision.clearance import clearance_slope, motion_levers
from planner.collision.obstacles import *  # noqa: F403  (its __all__, re-exported below)
from planner.collision.scene import DEFAULT_GUN, Collision, DistanceRows, Scene

__all__ = [
    *obstacles.__all__,
    "Scene",
    "Collision",
    "DistanceRows",
    "Validation",
    "clearance_slope",
    "validate",
    "motion_levers",
    "DEFAULT_GUN",
    "CLEARANCE_RULES",
    "DEFAULT_CLEARANCE_MARGIN",
    "DEFAULT_CLEARANCE_RULE",
]

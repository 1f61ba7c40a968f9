"""The checks of the independent trajectory checker, one per module, as toppra keeps constraints.

In: a :class:`Trajectory` (arrays t, q, qd, qdd in SI units, the robot, the options, an optional
waypoint path and scene), built by :func:`checked_trajectory` or read by
:func:`parse_trajectory_csv`.  Out: one :class:`Finding` per check (its :class:`Violation` records
and the report lines it fills); :mod:`planner.check` runs them in order into a
:class:`CheckReport`.
"""

from planner.checks.consistency import Consistency
from planner.checks.differences import DifferenceLimits
from planner.checks.episodes import MAX_EPISODES, episodes
from planner.checks.finding import Check, Finding, count_status
from planner.checks.finite import FiniteValues
from planner.checks.given_limits import ACCELERATION_LIMITS, VELOCITY_LIMITS, GivenColumnLimit
from planner.checks.options import CheckOptions, validated_options
from planner.checks.parse import MAX_SAMPLES, MAX_TRAJECTORY_BYTES, parse_trajectory_csv
from planner.checks.position import PositionLimits
from planner.checks.report import SUMMARY_COUNT, CheckReport
from planner.checks.scene_clearance import SceneClearance
from planner.checks.time_grid import TimeGrid
from planner.checks.tolerances import (
    BLEND_RADIUS,
    CONSISTENCY_ATOL,
    CONSISTENCY_MARGIN,
    FD_NOISE,
    LIMIT_RTOL,
    MAX_SEARCH_SEGMENT,
    PATH_TOL,
    POSITION_ATOL,
    TIME_RTOL,
)
from planner.checks.trajectory import Trajectory, checked_trajectory
from planner.checks.violation import Violation
from planner.checks.waypoint_path import WaypointPath

__all__ = [
    "ACCELERATION_LIMITS",
    "BLEND_RADIUS",
    "CONSISTENCY_ATOL",
    "CONSISTENCY_MARGIN",
    "Check",
    "CheckOptions",
    "CheckReport",
    "Consistency",
    "DifferenceLimits",
    "FD_NOISE",
    "Finding",
    "FiniteValues",
    "GivenColumnLimit",
    "LIMIT_RTOL",
    "MAX_EPISODES",
    "MAX_SAMPLES",
    "MAX_SEARCH_SEGMENT",
    "MAX_TRAJECTORY_BYTES",
    "PATH_TOL",
    "POSITION_ATOL",
    "PositionLimits",
    "SUMMARY_COUNT",
    "SceneClearance",
    "TIME_RTOL",
    "TimeGrid",
    "Trajectory",
    "VELOCITY_LIMITS",
    "Violation",
    "WaypointPath",
    "checked_trajectory",
    "count_status",
    "episodes",
    "parse_trajectory_csv",
    "validated_options",
]

"""Time laws: TOPP-RA along strokes, jerk-limited smoothing, Ruckig moves, joining.

In: joint paths q(s) of strokes and the robot's limits.  Out: stroke timings (s(t), slow
sections naming the binding limit), jerk-limited moves between strokes, and one sampled
trajectory on a uniform control grid.

Modules: ``stroke`` (TOPP-RA :func:`time_stroke`; with ``grid_solve``, ``constraints``,
``joint_path`` and ``checks`` behind it), ``stroke_timing`` (the :class:`StrokeTiming` record),
``jerk_law`` (the smoothed, jerk-limited law), ``moves`` (Ruckig :func:`connect`), ``segments``
(sampling and :func:`concatenate`), ``join`` (the whole stage: :func:`time_and_join`).
"""

from planner.timing.constraints import InverseDynamics
from planner.timing.jerk_law import SMOOTHING_WIDTHS, SmoothStrokeTiming
from planner.timing.join import (
    BOUNDARY_HEADROOM,
    MAX_OUTPUT_SAMPLES,
    STROKE_LIMIT_MARGIN,
    JoinedTrajectory,
    JointLimits,
    StrokeJoints,
    TimedStroke,
    segment_at,
    segment_name,
    time_and_join,
)
from planner.timing.moves import JointState, Move, connect
from planner.timing.segments import (
    SampledTrajectory,
    Segment,
    StrokeSegment,
    concatenate,
    sample_times,
    stroke_segment,
)
from planner.timing.stroke import time_stroke
from planner.timing.stroke_timing import SLOW_RATIO, SlowSection, StrokeTiming

__all__ = [
    "BOUNDARY_HEADROOM",
    "InverseDynamics",
    "JoinedTrajectory",
    "JointLimits",
    "JointState",
    "MAX_OUTPUT_SAMPLES",
    "Move",
    "SLOW_RATIO",
    "SMOOTHING_WIDTHS",
    "STROKE_LIMIT_MARGIN",
    "SampledTrajectory",
    "Segment",
    "SlowSection",
    "SmoothStrokeTiming",
    "StrokeJoints",
    "StrokeSegment",
    "StrokeTiming",
    "TimedStroke",
    "concatenate",
    "connect",
    "sample_times",
    "segment_at",
    "segment_name",
    "stroke_segment",
    "time_and_join",
    "time_stroke",
]

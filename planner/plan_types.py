"""What the planner is told and what it answers: :class:`PlanOptions`, :class:`StrokePlan` and
:class:`Plan` (the data of ``planner.pipeline``, apart from its steps so that the report's
builder, ``planner.plan_report``, can name them)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from planner.conventions import DEFAULT_RATE_HZ
from planner.path import SampledStroke
from planner.path.deviation import (
    PathReference,
)
from planner.redundancy import RedundancyOptions, RedundancyResult
from robots.errors import InputError
from robots.model import Robot

if TYPE_CHECKING:
    pass


@dataclass(frozen=True)
class PlanOptions:
    """What to plan and how (SI units).

    Attributes
    ----------
    speed : float | None
        Commanded TCP spray speed, m/s (per-point speeds of the path take precedence).
    redundancy : RedundancyOptions
        Method (speed, the default; qp, relay, fixed), weights, QP backend.
    rate_hz : float
        Output sample rate, Hz (seed 000 Table 7: 250 Hz).
    spacing : float
        Arc-length resampling step, m.  assumption: 1 mm.
    corner_rule : str
        ``"blend"`` (a G2 clothoid-pair blend, sized to the robot: :mod:`planner.corners`),
        ``"stop"`` (the gun stops at corners and goes again) or ``"split"`` (the stroke ends at a
        corner, runs ``overrun`` beyond it gun-off, and the next starts ``overrun`` before it:
        a turn-around outside the painted area, :mod:`planner.path.split`).
    blend_radius : float
        Smallest radius of curvature of a blend before sizing, m. assumption: 10 mm.
    corner_tolerance : float
        Largest deviation (m) of a sized corner blend from the user's polyline (like a
        controller's zone): blends are enlarged while the spray speed falls short at them, up to
        this. assumption: 20 mm (a controller zone "z20"), small against a spray fan of 150+ mm.
    min_speed_ratio : float
        Lowest spray speed / commanded speed allowed on the spraying parts of strokes (stops of
        ``"stop"`` corners and split overruns excepted); below it the plan is infeasible.
        assumption: 0.95 (film thickness goes as 1 / speed: at most ~5 % thicker).
    overrun : float
        With ``"split"``: the gun-off run beyond a corner and before the next stroke, m.
        assumption: 50 mm.
    corner_angle_deg : float
        Turns above this are corners. assumption: 20 deg.
    home : np.ndarray | None
        Start and end configuration (robot joint order); None = zeros (seed 000 Table 7 starts
        from q = 0) shifted into the limits, with the rail at its home.
    return_home : bool
        End with a Ruckig move back to ``home``.
    progress : bool
        Show a progress bar over strokes.
    obstacles : tuple
        Collision obstacles (``planner.collision.scene`` boxes and meshes, world frame); with any, the
        QP keeps the links and gun body ``redundancy.clearance_margin`` away from them and every
        plan is validated against them at every output sample and between samples.
    clearance_rule : str
        With obstacles, what a plan whose clearance is below ``redundancy.clearance_margin``
        gets: ``"refuse"`` (infeasible, a failure entry) or ``"warn"`` (``clearance_warning``).
        assumption: ``"refuse"`` (``planner.collision.DEFAULT_CLEARANCE_RULE``).
    backoff : float
        With obstacles, moves between strokes pass through poses backed off this far along the
        spray axis from the stroke ends (m). assumption: 150 mm.
    tolerance : float
        Largest TCP deviation (m) of the output samples from the user's path (the polyline of
        the stroke's input points) on its straight parts; a corner blend may add its own largest
        distance (``Corner.bound``, at most ``corner_tolerance``), a smooth (spline) run its own
        chord sag.  A plan beyond it is
        infeasible.  assumption: 0.01 mm, the planner's TCP target (seed brief "<= 0.01 mm").
    workpiece : tuple
        The surface the path sprays, for the plots only (``path3d.png``): (name, (T, 3, 3)
        triangles [m, world frame]) pairs; the job reader fills it from a ``[pattern]`` with a
        surface (``planner.io.workpiece``).  It does not change the plan (an obstacle to keep
        clear of goes in ``obstacles``).
    """

    speed: float | None = None
    redundancy: RedundancyOptions = field(default_factory=RedundancyOptions)
    rate_hz: float = DEFAULT_RATE_HZ
    spacing: float = 0.001
    corner_rule: str = "blend"
    blend_radius: float = 0.010
    corner_tolerance: float = 0.020
    min_speed_ratio: float = 0.95
    overrun: float = 0.05
    corner_angle_deg: float = 20.0
    home: np.ndarray | None = None
    return_home: bool = True
    progress: bool = False
    obstacles: tuple = ()
    backoff: float = 0.15
    clearance_rule: str = "refuse"
    tolerance: float = 1e-5
    workpiece: tuple = ()

    def __post_init__(self) -> None:
        _check_option_types(self)


#: The PlanOptions fields that are numbers (SI units; ``speed`` may also be None).
_NUMBER_OPTIONS = (
    "speed",
    "rate_hz",
    "spacing",
    "blend_radius",
    "corner_angle_deg",
    "backoff",
    "min_speed_ratio",
    "corner_tolerance",
    "overrun",
)


def _check_option_types(opts: PlanOptions) -> None:
    """InputError (naming the field) for a PlanOptions field of the wrong type (a string speed)."""
    for name in (*_NUMBER_OPTIONS, "tolerance"):
        v = getattr(opts, name)
        if v is None and name == "speed":
            continue
        if isinstance(v, (bool, np.bool_)) or not isinstance(
            v, (int, float, np.integer, np.floating)
        ):
            raise InputError(f"expected a number, found {type(v).__name__} {v!r:.40}", where=name)
    if not isinstance(opts.redundancy, RedundancyOptions):
        raise InputError(
            f"expected RedundancyOptions, found {type(opts.redundancy).__name__}",
            where="redundancy",
        )
    for name in ("progress", "return_home"):
        if not isinstance(getattr(opts, name), (bool, np.bool_)):
            raise InputError(
                f"expected True or False, found {getattr(opts, name)!r:.40}", where=name
            )


#: Spacing (m) of the resampling the TCP's allowed deviation on smooth runs is measured on.
#: assumption: 1 mm, the default spacing (a coarser planning spacing is measured on this one).
REFERENCE_SPACING = 0.001


@dataclass(frozen=True)
class StrokePlan:
    """One stroke's samples and outcome (the timing fields are NaN until the stroke is timed).

    ``stops``: report entries of the stop-corner stops; ``spray``: the arc length range (m) where
    the gun sprays (a split stroke's overruns outside it; None: all of it); ``corner_sizes``: the
    :class:`planner.corners.CornerSize` of every corner once sized."""

    index: int
    sampled: SampledStroke
    poses: np.ndarray
    redundancy: RedundancyResult
    t_start: float = float("nan")
    t_end: float = float("nan")
    min_speed_ratio: float = float("nan")
    slow_sections: list = field(default_factory=list)
    speed: float = float("nan")
    reference: PathReference | None = None
    stops: list = field(default_factory=list)
    spray: tuple[float, float] | None = None
    corner_sizes: tuple = ()
    spin: np.ndarray | None = None  # (N,) rad about the spray axis from the reference x


@dataclass
class Plan:
    """The planner's answer.

    Attributes
    ----------
    feasible : bool
        True when every stroke is followed within the limits on one branch.
    t, q, qd, qdd : np.ndarray | None
        Joint references at the output rate (s; rad or m and their rates), None if infeasible.
    strokes : list[StrokePlan]
    report : dict
        The figures of ``report.json``.
    clearance : np.ndarray | None
        Minimum link / gun-body clearance (m) at every output sample, with a collision scene.
    """

    robot: Robot
    feasible: bool
    t: np.ndarray | None
    q: np.ndarray | None
    qd: np.ndarray | None
    qdd: np.ndarray | None
    strokes: list[StrokePlan]
    report: dict
    options: PlanOptions
    clearance: np.ndarray | None = None

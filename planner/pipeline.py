"""The planning pipeline: strokes -> redundancy -> TOPP-RA / Ruckig timing -> joint references.

``plan(path, robot, options) -> Plan`` needs no files: cell software calls it directly; the CLI
adds reading and writing around it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from planner.conventions import (
    DEFAULT_RATE_HZ,
    TRAJECTORY_MAX_BYTES,
    TRAJECTORY_MAX_SAMPLES,
    TRAJECTORY_VALUE_CHARS,
)
from planner.path import SampledStroke, SprayPath, Stroke, resample
from planner.path.deviation import (
    PathReference,
    corner_entries,
    deviation_entry,
    path_reference,
    tcp_deviation,
    unique_samples,
)
from planner.path.poses import tcp_poses
from planner.path.waypoints import check_units
from planner.redundancy import METHODS, RedundancyOptions, RedundancyResult, resolve
from planner.timing import JointLimits, StrokeJoints, segment_at, segment_name, time_and_join
from planner.timing.output_limits import limits_failure, output_limits
from robots.display import redundancy_unit, redundancy_values
from robots.errors import InfeasibleError, InputError
from robots.indicators import INDICATOR_NAMES
from robots.model import Robot

if TYPE_CHECKING:
    from planner.collision.scene import Scene


@dataclass(frozen=True)
class PlanOptions:
    """What to plan and how (SI units).

    Attributes
    ----------
    speed : float | None
        Commanded TCP spray speed, m/s (per-point speeds of the path take precedence).
    redundancy : RedundancyOptions
        Method (qp, relay, fixed), weights, QP backend.
    rate_hz : float
        Output sample rate, Hz (seed 000 Table 7: 250 Hz).
    spacing : float
        Arc-length resampling step, m.  assumption: 1 mm.
    corner_rule : str
        ``"blend"`` (a tangent arc of ``blend_radius``) or ``"stop"`` (the gun stops at corners).
    blend_radius : float
        m. assumption: 10 mm.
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
        the stroke's input points) on its straight parts; a corner blend may add its own
        R (1 - cos(turn / 2)), a smooth (spline) run its own chord sag.  A plan beyond it is
        infeasible.  assumption: 0.01 mm, the planner's TCP target (seed brief "<= 0.01 mm").
    """

    speed: float | None = None
    redundancy: RedundancyOptions = field(default_factory=RedundancyOptions)
    rate_hz: float = DEFAULT_RATE_HZ
    spacing: float = 0.001
    corner_rule: str = "blend"
    blend_radius: float = 0.010
    corner_angle_deg: float = 20.0
    home: np.ndarray | None = None
    return_home: bool = True
    progress: bool = False
    obstacles: tuple = ()
    backoff: float = 0.15
    clearance_rule: str = "refuse"
    tolerance: float = 1e-5

    def __post_init__(self) -> None:
        _check_option_types(self)


#: Spacing (m) of the resampling the TCP's allowed deviation on smooth runs is measured on.
#: assumption: 1 mm, the default spacing (a coarser planning spacing is measured on this one).
_REFERENCE_SPACING = 0.001


@dataclass(frozen=True)
class StrokePlan:
    """One stroke's samples and outcome (the timing fields are NaN until the stroke is timed)."""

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


def tcp_speed(robot: Robot, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """TCP speed |J(q)[:3] qd| (m/s) of samples (M, dof)."""
    return np.array([np.linalg.norm(robot.jacobian(qi)[:3] @ vi) for qi, vi in zip(q, qd)])


def default_home(robot: Robot) -> np.ndarray:
    """q = 0 (seed 000 Table 7's start), clipped into the limits; rail at its home."""
    q = np.clip(np.zeros(robot.dof), robot.lower, robot.upper)
    if robot.rail is not None:
        q[-1] = robot.rail.home
    return q


#: The PlanOptions fields that are numbers (SI units; ``speed`` may also be None).
_NUMBER_OPTIONS = ("speed", "rate_hz", "spacing", "blend_radius", "corner_angle_deg", "backoff")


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


def _check_plan_arguments(path: object, robot: object, options: object) -> None:
    """InputError for arguments of :func:`plan` of the wrong type (not AttributeError later)."""
    for value, kind, name in ((path, SprayPath, "path"), (robot, Robot, "robot")):
        if not isinstance(value, kind):
            hint = " (robots.load(name) gives one)" if name == "robot" else ""
            raise InputError(
                f"expected a {kind.__name__}{hint}, found {type(value).__name__}", where=name
            )
    if options is not None and not isinstance(options, PlanOptions):
        raise InputError(f"expected PlanOptions, found {type(options).__name__}", where="options")


def _validate_options(opts: PlanOptions) -> None:
    if opts.speed is not None and not (np.isfinite(opts.speed) and opts.speed > 0):
        raise InputError(
            f"expected a speed > 0 (mm/s at the CLI), found {opts.speed}", where="speed"
        )
    if not (np.isfinite(opts.rate_hz) and opts.rate_hz > 0):
        raise InputError(f"expected a rate > 0 Hz, found {opts.rate_hz}", where="rate")
    if not (np.isfinite(opts.tolerance) and opts.tolerance > 0):
        raise InputError(
            f"expected a tolerance > 0 (mm at the CLI), found {opts.tolerance}", where="tolerance"
        )
    if opts.corner_rule not in ("blend", "stop"):
        raise InputError(
            f"expected 'blend' or 'stop', found {opts.corner_rule!r}", where="corner_rule"
        )
    if opts.clearance_rule not in ("refuse", "warn"):
        raise InputError(
            f"expected 'refuse' or 'warn', found {opts.clearance_rule!r}", where="clearance_rule"
        )
    m, infl = opts.redundancy.clearance_margin, opts.redundancy.clearance_influence
    if not (isinstance(m, (int, float)) and np.isfinite(m) and 0 <= m < infl):
        raise InputError(
            f"expected a clearance margin in [0, {infl * 1000:g}) mm (the QP's clearance rows "
            f"reach {infl * 1000:g} mm), found {m * 1000:g} mm",
            where="clearance_margin",
        )
    if opts.redundancy.method not in METHODS:
        *first, last = METHODS
        raise InputError(
            f"expected {', '.join(first)} or {last}, found {opts.redundancy.method!r}",
            where="redundancy",
        )


def _reach(robot: Robot) -> float:
    """How far the TCP gets from the mount, m: the largest distance over 64 configurations spread
    over the joint ranges (a plausibility figure, not an exact workspace)."""
    lo, hi = np.maximum(robot.lower, -np.pi), np.minimum(robot.upper, np.pi)
    q = lo + (hi - lo) * np.random.default_rng(0).random((64, robot.dof))
    p = robot.fk(q)[:, :3, 3]
    return float(np.linalg.norm(p - robot.mount[:3, 3], axis=1).max())


def _stroke_speed(sampled: SampledStroke, lo: int, hi: int) -> float:
    return float(np.min(sampled.speed[lo:hi]))


def plan(path: SprayPath, robot: Robot, options: PlanOptions | None = None) -> Plan:
    """Plan joint references for a spray path.

    Parameters
    ----------
    path : SprayPath
        Strokes in the world frame (m).
    robot : Robot
    options : PlanOptions

    Returns
    -------
    Plan
        ``feasible`` False (with ``report["failure"]``) when a stroke cannot be followed, a
        stroke or a move cannot be timed (the stage's InfeasibleError, ``stage`` "timing") or
        the output would exceed the trajectory file's bounds (``stage`` "output"); the
        trajectory arrays are then None.

    Raises
    ------
    InputError
        Bad options, a path no redundancy value can reach (outside the robot's reach) or one
        whose coordinates look like metres (:func:`planner.path.waypoints.check_units`).
    """
    _check_plan_arguments(path, robot, options)
    opts = options or PlanOptions()
    _validate_options(opts)
    check_units(path, _reach(robot))
    scene = None
    if opts.obstacles:
        from planner.collision.scene import Scene

        scene = Scene(robot, opts.obstacles)
    t_start = time.perf_counter()
    strokes: list[StrokePlan] = []
    iterator = list(enumerate(path.strokes))
    if opts.progress:
        from tqdm import tqdm

        iterator = tqdm(iterator, desc="strokes", unit="stroke", leave=False)
    for i, stroke in iterator:
        strokes.append(_resolve_stroke(i, stroke, robot, opts, scene))
    planning_time = time.perf_counter() - t_start
    n_samples = sum(int(sp_.poses.shape[0]) for sp_ in strokes)
    feasible = all(sp_.redundancy.feasible for sp_ in strokes)
    if not feasible:
        return _infeasible(robot, opts, strokes, (planning_time, n_samples), None, scene)
    try:
        strokes, traj = _time_and_join(robot, strokes, opts)
    except InfeasibleError as exc:  # a stroke or a move that cannot be timed: where and why
        failure = {"stage": "timing", "reason": str(exc)}
        return _infeasible(robot, opts, strokes, (planning_time, n_samples), failure, scene)
    total = time.perf_counter() - t_start
    too_large = _size_failure(robot, traj[0], opts.rate_hz)
    if too_large is not None:  # a file its own readers (simulate, check) would refuse
        return _infeasible(robot, opts, strokes, (total, n_samples), too_large, None)
    report = build_report(robot, opts, strokes, traj, total, n_samples)
    clearance = None
    if scene is not None:
        clearance = _collision_report(robot, scene, traj, report, opts, strokes)
    return Plan(
        robot,
        report["feasible"],
        traj[0],
        traj[1],
        traj[2],
        traj[3],
        strokes,
        report,
        opts,
        clearance,
    )


def _infeasible(
    robot: Robot,
    opts: PlanOptions,
    strokes: list[StrokePlan],
    timing: tuple[float, int],
    failure: dict | None,
    scene: Scene | None,
) -> Plan:
    """An infeasible plan (no trajectory): the report with ``failure`` added, and with a scene
    the clearance of the stroke samples; ``timing`` is (planning time s, path samples)."""
    report = build_report(robot, opts, strokes, None, *timing)
    if failure is not None:
        report["failure"].append(failure)
        report.update({k: failure[k] for k in ("duration_s", "samples") if k in failure})
    if scene is not None:
        from planner.collision.report import stroke_clearance

        strokes_q = [(sp_.index + 1, sp_.redundancy.q) for sp_ in strokes]
        stroke_clearance(scene, strokes_q, opts.redundancy.clearance_margin, report)
    return Plan(robot, False, None, None, None, None, strokes, report, opts)


def _size_failure(robot: Robot, t: np.ndarray, rate_hz: float) -> dict | None:
    """The failure entry of an output larger than trajectory.csv's readers accept, else None.

    The file's size is bounded before it is written: every value takes at most
    TRAJECTORY_VALUE_CHARS characters, so a sample (t, q, qd, qdd) at most that many per column.
    """
    row_bytes = (1 + 3 * robot.dof) * TRAJECTORY_VALUE_CHARS
    limit = min(TRAJECTORY_MAX_SAMPLES, TRAJECTORY_MAX_BYTES // row_bytes)
    if t.size <= limit:
        return None
    return {
        "stage": "output",
        "duration_s": float(t[-1]),
        "samples": int(t.size),
        "max_samples": int(limit),
        "reason": f"the trajectory would last {t[-1]:.1f} s = {t.size} samples at {rate_hz:g} Hz, "
        f"above the {limit} samples a trajectory.csv may hold for {robot.dof} joints (its readers "
        f"accept {TRAJECTORY_MAX_BYTES / 1e6:g} MB at up to {row_bytes} bytes per sample and "
        f"{TRAJECTORY_MAX_SAMPLES} samples); raise the speed or the limits, or split the path",
    }


def _resolve_stroke(
    i: int, stroke: Stroke, robot: Robot, opts: PlanOptions, scene: Scene | None
) -> StrokePlan:
    """Resample stroke ``i``, compute its TCP poses and resolve the redundancy along it."""
    if stroke.speed is None and opts.speed is None:
        raise InputError(
            "no speed: give --speed (mm/s), a job 'speed' or a CSV speed column",
            where=stroke.source or f"stroke {i + 1}",
        )

    def resampled(spacing: float) -> SampledStroke:
        return resample(
            stroke,
            spacing,
            default_speed=opts.speed,
            corner_angle_deg=opts.corner_angle_deg,
            corner_rule=opts.corner_rule,
            blend_radius=opts.blend_radius,
        )

    sampled = resampled(opts.spacing)
    fine = sampled if opts.spacing <= _REFERENCE_SPACING else resampled(_REFERENCE_SPACING)
    keep, _ = unique_samples(sampled)
    T = tcp_poses(
        sampled.points[keep],
        sampled.axes[keep],
        None if sampled.x_axis is None else sampled.x_axis[keep],
    )
    _check_reachable(robot, T, stroke.source or f"stroke {i + 1}")
    red = resolve(robot, T, sampled.s[keep], sampled.speed[keep], opts.redundancy, scene)
    return StrokePlan(
        index=i, sampled=sampled, poses=T, redundancy=red, reference=path_reference(fine)
    )


def _collision_report(
    robot: Robot, scene, traj, report: dict, opts: PlanOptions, strokes: list[StrokePlan]
) -> np.ndarray:
    """Validate the whole output against the scene (:func:`planner.collision.report.
    clearance_report`): a collision, or a clearance below the margin under the rule
    ``"refuse"``, makes the plan infeasible; failures name the stroke or move of their time.

    Returns the minimum clearance (m) at every output sample."""
    from planner.collision import validate
    from planner.collision.report import clearance_report

    t, q, qd, qdd = traj
    margin = opts.redundancy.clearance_margin
    val = validate(robot, t, q, scene, margin=margin, qd=qd, qdd=qdd)
    spans = [(sp_.t_start, sp_.t_end) for sp_ in strokes]

    def locate(time: float) -> tuple[dict, str]:
        where = segment_at(spans, time, return_home=opts.return_home)
        return where, segment_name(where)

    figures, failure = clearance_report(val, locate, opts.clearance_rule)
    report.update(figures)
    if failure is not None:
        report["feasible"] = False
        report["failure"] = list(report.get("failure", [])) + [failure]
    return val.clearance


def _check_reachable(robot: Robot, T: np.ndarray, source: str) -> None:
    """Bad input: a pose that no redundancy value reaches at all (outside the robot's reach)."""
    if robot.redundancy is None:
        r_values = [None]
    else:
        lo, hi = robot.redundancy_range
        r_values = list(np.linspace(lo, hi, 16))
    if hasattr(robot.arm, "pinocchio_model"):
        # a URDF arm is solved numerically, sample by sample: check the ends only here
        T = T[[0, -1]]
    reach = np.zeros(T.shape[0], dtype=bool)
    for r in r_values:
        q = robot.ik_all(T, r, limits=False)
        reach |= ~np.isnan(q).any(axis=-1).all(axis=-1)
        if reach.all():
            return
    k = int(np.argmin(reach))
    p = T[k, :3, 3] * 1000
    raise InputError(
        f"waypoint {k} at [{p[0]:.1f}, {p[1]:.1f}, {p[2]:.1f}] mm (sample of the "
        f"resampled stroke) is outside the reach of robot {robot.name!r} for every "
        f"{robot.redundancy or 'configuration'}",
        where=source,
    )


def _backoff(
    robot: Robot, sp_: StrokePlan, opts: PlanOptions
) -> tuple[np.ndarray | None, np.ndarray | None]:
    """Joint values with the gun backed off along its spray axis from a stroke's start and end.

    Same branch and redundancy value as the stroke's end sample; None where that pose has no
    solution within the limits (the move then goes straight to the stroke).
    """
    out = []
    for k in (0, -1):
        T = sp_.poses[k].copy()
        T[:3, 3] -= opts.backoff * T[:3, 2]
        r = None if sp_.redundancy.r is None else float(sp_.redundancy.r[k])
        q = robot.ik_branch(T, r, sp_.redundancy.branch)
        if np.isnan(q).any():
            out.append(None)
            continue
        # the 2 pi representation nearest the stroke's own
        ref = sp_.redundancy.q[k]
        q = q + np.round((ref - q) / (2 * np.pi)) * 2 * np.pi * robot.revolute
        out.append(q if robot.within_limits(q) else None)
    return out[0], out[1]


def _home(robot: Robot, opts: PlanOptions, vias: list | None) -> np.ndarray:
    """Start (and end) configuration: the options' home, else a default."""
    if opts.home is not None:
        return np.asarray(opts.home, float)
    if vias is not None and vias[0][0] is not None:
        # in a cell with obstacles the default home is above the first stroke's start (the
        # seed's q = 0 start would swing the gun through the part)
        return vias[0][0]
    return default_home(robot)


def _stroke_joints(sp_: StrokePlan) -> StrokeJoints:
    """A stroke's joint path as the timing stage takes it (distinct samples, pieces, speeds)."""
    keep, segs = unique_samples(sp_.sampled)
    speeds = tuple(_stroke_speed(sp_.sampled, int(keep[a]), int(keep[b - 1]) + 1) for a, b in segs)
    return StrokeJoints(sp_.sampled.s[keep], sp_.redundancy.q, tuple(segs), speeds)


def _time_and_join(
    robot: Robot, strokes: list[StrokePlan], opts: PlanOptions
) -> tuple[list[StrokePlan], tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """TOPP-RA along strokes, Ruckig between them; sample everything at the output rate.

    Returns new stroke plans carrying their timing (the given ones are not changed) and the
    trajectory ``(t, q, qd, qdd)``.
    """
    vias = [_backoff(robot, sp_, opts) for sp_ in strokes] if opts.obstacles else None
    limits = JointLimits(
        robot.velocity_limit,
        robot.acceleration_limit,
        robot.jerk_limit,
        tuple(robot.joint_names),
    )
    joined = time_and_join(
        [_stroke_joints(sp_) for sp_ in strokes],
        limits,
        _home(robot, opts, vias),
        vias,
        rate_hz=opts.rate_hz,
        return_home=opts.return_home,
    )
    timed = [
        replace(
            sp_,
            t_start=ts.t_start,
            t_end=ts.t_end,
            min_speed_ratio=ts.min_speed_ratio,
            slow_sections=ts.slow_sections,
            speed=ts.speed,
        )
        for sp_, ts in zip(strokes, joined.strokes)
    ]
    return timed, (joined.t, joined.q, joined.qd, joined.qdd)


# ----------------------------------------------------------------------------- report
def build_report(
    robot: Robot,
    opts: PlanOptions,
    strokes: list[StrokePlan],
    traj,
    planning_time: float,
    n_samples: int,
) -> dict:
    """The figures of report.json (mm, deg, s at this edge)."""
    rep = _report_header(robot, opts, planning_time, n_samples)
    failures = [
        dict(stroke=sp_.index + 1, **_failure_entry(sp_.redundancy.failure))
        for sp_ in strokes
        if sp_.redundancy.failure
    ]
    _add_redundancy_range(rep, robot, strokes)
    rep["max_indicator"] = _max_indicator(strokes)
    if traj is None:
        rep.update(
            {
                "feasible": False,
                "failure": failures,
                "duration_s": None,
                "max_tcp_deviation_mm": None,
                "max_tcp_deviation_from_resampled_mm": None,
                "tcp_tolerance_mm": opts.tolerance * 1000.0,
                "max_axis_deviation_deg": None,
                "min_speed_ratio": None,
            }
        )
        for sp_ in strokes:
            rep["strokes"].append(_stroke_entry(robot, sp_, None, opts.tolerance))
        return rep
    t, q, qd, qdd = traj
    dev_all, dev_resampled, ang_all, off_path = [], [], [], []
    for sp_ in strokes:
        entry = _stroke_entry(robot, sp_, (t, q, qd, qdd), opts.tolerance)
        rep["strokes"].append(entry)
        dev_all.append(entry["max_tcp_deviation_mm"])
        dev_resampled.append(entry["max_tcp_deviation_from_resampled_mm"])
        ang_all.append(entry["max_axis_deviation_deg"])
        if entry["off_path"] is not None:
            off_path.append(dict(stroke=sp_.index + 1, **entry["off_path"]))
    spans = [(sp_.t_start, sp_.t_end) for sp_ in strokes]
    limits_ok, worst_t = output_limits(rep, robot, (t, q, qd, qdd), spans, opts.return_home)
    ok_all = all(limits_ok.values())
    rep.update(
        {
            "feasible": ok_all and not off_path,
            "failure": (
                [] if ok_all else [limits_failure(rep, limits_ok, worst_t, spans, opts.return_home)]
            )
            + off_path,
            "duration_s": float(t[-1]),
            "samples": int(t.size),
            "max_tcp_deviation_mm": float(max(dev_all)) if dev_all else 0.0,
            "max_tcp_deviation_from_resampled_mm": float(max(dev_resampled))
            if dev_resampled
            else 0.0,
            "tcp_tolerance_mm": opts.tolerance * 1000.0,
            "max_axis_deviation_deg": float(max(ang_all)) if ang_all else 0.0,
            "min_speed_ratio": float(min(sp_.min_speed_ratio for sp_ in strokes))
            if strokes
            else 1.0,
            "limits_ok": limits_ok,
        }
    )
    return rep


def _report_header(robot: Robot, opts: PlanOptions, planning_time: float, n_samples: int) -> dict:
    """The opening keys of report.json: robot, method, rate and planning time."""
    return {
        "robot": robot.name,
        "redundancy": {
            "method": opts.redundancy.method,
            "parameter": robot.redundancy,
            "units": redundancy_unit(robot),
        },
        "rate_hz": opts.rate_hz,
        "planning_time_s": planning_time,
        "path_samples": n_samples,
        "time_per_sample_ms": 1000.0 * planning_time / max(n_samples, 1),
        "strokes": [],
    }


def _add_redundancy_range(rep: dict, robot: Robot, strokes: list[StrokePlan]) -> None:
    """``redundancy.range_deg`` (arm angle in (-180, 180]) or ``range_mm`` (rail) over every
    stroke's finite redundancy values."""
    red_values = [sp_.redundancy.r for sp_ in strokes if sp_.redundancy.r is not None]
    if red_values:
        allr = np.concatenate([r[np.isfinite(r)] for r in red_values])
        if allr.size:
            rep["redundancy"][f"range_{redundancy_unit(robot)}"] = _value_range(robot, allr)


def _value_range(robot: Robot, r: np.ndarray) -> list[float]:
    """[min, max] of finite redundancy values r (rad or m) in display units (deg wrapped, mm)."""
    shown = redundancy_values(robot, r[np.isfinite(r)])
    return [float(shown.min()), float(shown.max())]


def _failure_entry(failure: dict | None) -> dict | None:
    """A redundancy failure as report.json shows it: the path position ``s`` (m) as ``s_mm``."""
    if failure is None:
        return None
    return {
        ("s_mm" if k == "s" else k): (float(v) * 1000.0 if k == "s" else v)
        for k, v in failure.items()
    }


def _max_indicator(strokes: list[StrokePlan]) -> float:
    """The largest indicator value over all strokes (NaN where none was computed)."""
    # the finite values only: np.nanmax of all-NaN values warns (a stroke failed at its start)
    values = [sp_.redundancy.indicators[~np.isnan(sp_.redundancy.indicators)] for sp_ in strokes]
    values = [v for v in values if v.size]
    return float(max(v.max() for v in values)) if values else float("nan")


def _span_tcp(robot: Robot, q: np.ndarray, on: np.ndarray) -> np.ndarray:
    """TCP positions (m) of the output samples ``on`` a stroke and one sample either side."""
    idx = np.nonzero(on)[0]
    if idx.size == 0:
        return np.zeros((0, 3))
    lo, hi = max(int(idx[0]) - 1, 0), min(int(idx[-1]) + 2, q.shape[0])
    return robot.fk(q[lo:hi])[:, :3, 3]


def _stroke_entry(robot: Robot, sp_: StrokePlan, traj, tolerance: float) -> dict:
    red = sp_.redundancy
    ind = red.indicators
    entry = {
        "index": sp_.index + 1,
        "source": sp_.sampled.source,
        "length_mm": float(sp_.sampled.length * 1000),
        "samples": int(sp_.poses.shape[0]),
        "branch": int(red.branch),
        "feasible": bool(red.feasible),
        "failure": _failure_entry(red.failure),
        "max_indicator": float(np.nanmax(ind)) if not np.isnan(ind).all() else None,
        "max_indicators": {
            name: (float(np.nanmax(ind[:, i])) if not np.isnan(ind[:, i]).all() else None)
            for i, name in enumerate(INDICATOR_NAMES)
        },
        "redundancy_stats": {
            k: v for k, v in red.stats.items() if isinstance(v, (int, float, str))
        },
    }
    if red.r is not None and np.isfinite(red.r).any():
        entry[f"redundancy_range_{redundancy_unit(robot)}"] = _value_range(robot, red.r)
    if traj is None:
        entry["corners"] = corner_entries(sp_.reference, None)
        return entry
    t, q, qd = traj[:3]
    times, dist, ang, p = tcp_deviation(robot, t, q, sp_)
    on = (t >= sp_.t_start - 1e-12) & (t <= sp_.t_end + 1e-12)
    step = max(1, int(on.sum()) // 400)  # the speed of ~400 samples is plenty for a range
    speed = tcp_speed(robot, q[on][::step], qd[on][::step])
    if robot.redundancy == "rail":  # the rail's motion while spraying (the moves excluded)
        entry["peak_rail_velocity_mm_s"] = (
            float(np.abs(qd[on, -1]).max() * 1000) if on.any() else 0.0
        )
        entry["peak_rail_acceleration_mm_s2"] = (
            float(np.abs(traj[3][on, -1]).max() * 1000) if on.any() else 0.0
        )
    entry.update(
        {
            "t_start_s": sp_.t_start,
            "t_end_s": sp_.t_end,
            "speed_mm_s": sp_.speed * 1000,
            "max_tcp_deviation_from_resampled_mm": float(dist.max() * 1000) if dist.size else 0.0,
            **deviation_entry(
                sp_.reference or path_reference(sp_.sampled),  # a StrokePlan built by hand
                p,
                _span_tcp(robot, q, on),
                tolerance,
                f"stroke {sp_.index + 1} ({sp_.sampled.source or 'no source'})",
            ),
            "max_axis_deviation_deg": float(np.degrees(ang.max())) if ang.size else 0.0,
            "min_speed_ratio": sp_.min_speed_ratio,
            "measured_speed_mm_s": [float(speed.min() * 1000), float(speed.max() * 1000)]
            if speed.size
            else None,
            "slow_sections": sp_.slow_sections,
        }
    )
    return entry


__all__ = [
    "Plan",
    "PlanOptions",
    "StrokePlan",
    "plan",
    "default_home",
    "build_report",
    "tcp_deviation",
    "tcp_speed",
    "unique_samples",
]

"""The planning pipeline: strokes -> redundancy -> TOPP-RA / Ruckig timing -> joint references.

``plan(path, robot, options) -> Plan`` needs no files: cell software calls it directly; the CLI
adds reading and writing around it.
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from planner.corners import roomless, size_corners
from planner.path import SampledStroke, SprayPath, Stroke, resample
from planner.path.deviation import (
    path_reference,
    tcp_deviation,
    unique_samples,
)
from planner.path.poses import tcp_poses
from planner.path.split import split_stroke
from planner.path.waypoints import check_units
from planner.plan_report import build_report, tcp_speed
from planner.plan_types import REFERENCE_SPACING, Plan, PlanOptions, StrokePlan
from planner.redundancy import METHODS, RedundancyOptions, refine, resolve
from planner.redundancy.spin import (
    FIXED_ANGLE,
    SPIN_MODES,
    rotate_about_z,
    spin_angle,
    stroke_spin_poses,
)
from planner.timing import (
    JointLimits,
    StrokeJoints,
    segment_at,
    segment_name,
    time_and_join,
)
from planner.timing.output_limits import size_failure
from planner.timing.piece_cache import TimedPieces
from robots.errors import InfeasibleError, InputError
from robots.model import Robot

if TYPE_CHECKING:
    from planner.collision.scene import Scene


def default_home(robot: Robot) -> np.ndarray:
    """q = 0 (seed 000 Table 7's start), clipped into the limits; rail at its home."""
    q = np.clip(np.zeros(robot.dof), robot.lower, robot.upper)
    if robot.rail is not None:
        q[-1] = robot.rail.home
    return q


def _finite_number(value) -> bool:
    """A real finite number (bool and strings excluded)."""
    return (
        isinstance(value, (int, float, np.floating, np.integer))
        and not isinstance(value, bool)
        and bool(np.isfinite(value))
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


#: Smallest corner tolerance, m. assumption: a blend needs some room (1 um).
MIN_CORNER_TOLERANCE = 1e-6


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
    if opts.corner_rule not in ("blend", "stop", "split"):
        raise InputError(
            f"expected 'blend', 'stop' or 'split', found {opts.corner_rule!r}", where="corner_rule"
        )
    if not (np.isfinite(opts.min_speed_ratio) and 0.0 < opts.min_speed_ratio <= 1.0):
        raise InputError(
            f"expected a min_speed_ratio in (0, 1], found {opts.min_speed_ratio}",
            where="min_speed_ratio",
        )
    for name, value, low in (
        ("corner_tolerance", opts.corner_tolerance, MIN_CORNER_TOLERANCE),
        ("overrun", opts.overrun, 0.0),
    ):
        if not (np.isfinite(value) and value >= low):
            raise InputError(
                f"expected a {name} >= {low * 1000:g} mm, found {value * 1000:g} mm", where=name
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
    spin = opts.redundancy.spin
    if not (spin in SPIN_MODES or _finite_number(spin)):
        raise InputError(
            f"expected spin 'free', 'fixed', 'reference' or a finite angle (degrees in files and at the CLI), "
            f"found {spin!r}",
            where="spin",
        )
    if opts.redundancy.method not in METHODS:
        *first, last = METHODS
        raise InputError(
            f"expected {', '.join(first)} or {last}, found {opts.redundancy.method!r}",
            where="redundancy",
        )


def reach_estimate(robot: Robot) -> float:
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
    check_units(path, reach_estimate(robot))
    scene = None
    if opts.obstacles:
        from planner.collision.scene import Scene

        scene = Scene(robot, opts.obstacles)
    result = _plan_with(path, robot, opts, scene)
    if scene is None or opts.redundancy.spin != "free" or result.feasible:
        return result
    if not any("pair" in f for f in result.report.get("failure", [])):
        return result
    # the free spin turns the gun body with it; where that collides, the reference spin (TCP x
    # held near one world axis) may not: the better plan of the two stands
    ref = replace(opts, redundancy=replace(opts.redundancy, spin="reference"))
    alt = _plan_with(path, robot, ref, scene)
    if _time_law_rank(alt) <= _time_law_rank(result):
        return result
    alt.report["spin_note"] = (
        "the free spin's plan collided (gun body turned with the spin); planned with the "
        "reference spin (TCP x held near one world axis)"
    )
    return alt


def _plan_with(path: SprayPath, robot: Robot, opts: PlanOptions, scene: Scene | None) -> Plan:
    """:func:`plan` after its checks: resolve every stroke, time, size the corners, report."""
    t_start = time.perf_counter()
    strokes: list[StrokePlan] = []
    inputs = _stroke_inputs(path, opts)
    iterator = list(enumerate(inputs))
    if opts.progress:
        from tqdm import tqdm

        iterator = tqdm(iterator, desc="strokes", unit="stroke", leave=False)
    for i, (stroke, spray) in iterator:
        strokes.append(_resolve_stroke(i, stroke, robot, opts, scene, spray=spray))
    planning_time = time.perf_counter() - t_start
    n_samples = sum(int(sp_.poses.shape[0]) for sp_ in strokes)
    feasible = all(sp_.redundancy.feasible for sp_ in strokes)
    if not feasible:
        return _infeasible(robot, opts, strokes, (planning_time, n_samples), None, scene)
    clock = (t_start, planning_time, n_samples)
    pieces = TimedPieces()  # a piece timed again with the same inputs takes its law from here
    timed = _timed(robot, opts, strokes, scene, clock, inputs, pieces)
    if opts.redundancy.method != "speed":
        return _reported(robot, opts, scene, clock, timed)
    # the speed method: the qp plan (corners sized) above, then the NLP on its slow sections;
    # the refined joint paths stand only where their time law is better
    qp_strokes = timed.strokes if isinstance(timed, Plan) else timed[0]
    refined = [_speed_stage(robot, opts, sp_, scene) for sp_ in qp_strokes]
    if not any(sp_.redundancy.fallback is not None for sp_ in refined):
        return _noted(_reported(robot, opts, scene, clock, timed), refined)
    retimed = _timed(robot, opts, refined, scene, clock, inputs, pieces, size=False)
    if _fails_speed(timed, opts) and _fails_speed(retimed, opts):
        # both plans fail the speed requirement whatever else their reports say: the better
        # time law wins (ties to the qp plan, as below), and only its report is built
        if _timed_law(retimed) > _timed_law(timed):
            return _reported(robot, opts, scene, clock, retimed)
        result = _reported(robot, opts, scene, clock, timed)
        return _noted(result, [_undo_speed_stage(sp_) for sp_ in refined])
    again = _reported(robot, opts, scene, clock, retimed)
    rank = _time_law_rank(again)
    if not isinstance(timed, Plan) and rank[0] and rank[1:] > _timed_law(timed):
        return again  # feasible with a better time law: better whatever the qp plan's report
    result = _reported(robot, opts, scene, clock, timed)
    if rank > _time_law_rank(result):
        return again
    return _noted(result, [_undo_speed_stage(sp_) for sp_ in refined])


def _speed_stage(robot: Robot, opts: PlanOptions, sp_: StrokePlan, scene) -> StrokePlan:
    """The ``speed`` method's NLP on one timed qp stroke: skipped at once where its time law
    holds the commanded speed; a slow section over a corner whose neighbouring segments leave
    no room is left to the QP."""
    red = sp_.redundancy
    if not sp_.min_speed_ratio < 1.0 - 1e-6:  # NaN (not timed) too
        note = "not needed: the QP's time law holds the commanded speed"
        return replace(sp_, redundancy=replace(red, stats={**red.stats, "speed_stage": note}))
    within = tuple(
        (x["s_start_mm"] / 1000.0, x["s_end_mm"] / 1000.0)
        for x in sp_.slow_sections
        if not roomless(sp_, x)
    )
    if sp_.slow_sections and not within:
        note = "skipped: every slow section lies at a corner with no room to grow"
        return replace(sp_, redundancy=replace(red, stats={**red.stats, "speed_stage": note}))
    T = sp_.poses if red.spin is None else rotate_about_z(sp_.poses, -red.spin)
    keep, _ = unique_samples(sp_.sampled)
    s, speed = sp_.sampled.s[keep], sp_.sampled.speed[keep]
    out = refine(robot, T, s, speed, opts.redundancy, red, scene, within=within or None)
    if out.fallback is None or out.poses is None:
        return replace(sp_, redundancy=out)
    held = 0.0 if red.spin is None else red.spin  # None: the QP kept the reference spin
    return replace(sp_, redundancy=out, poses=out.poses, spin=sp_.spin - held + out.spin)


def _noted(result: Plan, strokes: list[StrokePlan]) -> Plan:
    """The plan with each stroke's speed-stage note, and the time it spent, in its report entry
    (the plan unchanged; ``time_s`` then counts the NLP's time too, kept or not)."""
    for entry, sp_ in zip(result.report["strokes"], strokes):
        stats = sp_.redundancy.stats
        for key in ("speed_stage", "speed_time_s", "time_s"):
            if key in stats:
                entry["redundancy_stats"][key] = stats[key]
    return result


def _time_law_rank(result: Plan) -> tuple[bool, float, float]:
    """Feasible first, then the lowest spray speed ratio, then the shorter trajectory."""
    rep = result.report
    return (bool(result.feasible), *_law(rep.get("min_speed_ratio"), rep.get("duration_s")))


def _law(ratio: float | None, duration: float | None) -> tuple[float, float]:
    """(lowest spray speed ratio, minus the duration s) as ranked: -1 for a ratio that is not a
    number, -inf for no trajectory."""
    return (
        float(ratio) if ratio is not None and np.isfinite(ratio) else -1.0,
        -float(duration) if duration is not None else -np.inf,
    )


def _undo_speed_stage(sp_: StrokePlan) -> StrokePlan:
    """The stroke with the redundancy stage's fallback (the QP's result) in place of its own."""
    red = sp_.redundancy
    if red.fallback is None:
        return sp_
    note = "undone: the QP's joint path times better (or the refined one not within the limits)"
    spent = {k: red.stats[k] for k in ("speed_time_s", "time_s") if k in red.stats}
    back = replace(red.fallback, stats={**red.fallback.stats, **spent, "speed_stage": note})
    if back.poses is None or red.spin is None or back.spin is None or sp_.spin is None:
        return replace(sp_, redundancy=back)
    return replace(sp_, redundancy=back, poses=back.poses, spin=sp_.spin - red.spin + back.spin)


def _timed(
    robot: Robot,
    opts: PlanOptions,
    strokes: list[StrokePlan],
    scene: Scene | None,
    clock: tuple[float, float, int],
    inputs: list[tuple[Stroke, tuple | None]],
    pieces: TimedPieces | None = None,
    size: bool = True,
) -> Plan | tuple[list[StrokePlan], tuple[np.ndarray, ...], float]:
    """Time and join resolved strokes (corners sized to the robot unless ``size`` is False):
    the timed strokes, the trajectory and the time spent so far (s), or the infeasible plan where
    the timing failed; :func:`_reported` makes the plan of it
    (``clock``: the planning's start time, its redundancy time s and the path samples;
    ``inputs``: the strokes to plan and where each sprays, as :func:`_stroke_inputs`;
    ``pieces``: the plan's timed pieces, ``planner.timing.piece_cache``)."""
    t_start, planning_time, n_samples = clock
    try:
        strokes, traj = _time_and_join(robot, strokes, opts, pieces)
        if size and opts.corner_rule in ("blend", "split"):  # split parts keep their gentle corners
            strokes, traj = _sized(robot, opts, scene, inputs, (strokes, traj), pieces)
    except InfeasibleError as exc:  # a stroke or a move that cannot be timed: where and why
        failure = {"stage": "timing", "reason": str(exc)}
        return _infeasible(robot, opts, strokes, (planning_time, n_samples), failure, scene)
    total = time.perf_counter() - t_start
    too_large = size_failure(robot, traj[0], opts.rate_hz)
    if too_large is not None:  # a file its own readers (simulate, check) would refuse
        return _infeasible(robot, opts, strokes, (total, n_samples), too_large, None)
    return strokes, traj, total


def _reported(
    robot: Robot,
    opts: PlanOptions,
    scene: Scene | None,
    clock: tuple[float, float, int],
    timed: Plan | tuple[list[StrokePlan], tuple[np.ndarray, ...], float],
) -> Plan:
    """The plan of :func:`_timed`'s result: its report (and clearance with a scene) built."""
    if isinstance(timed, Plan):
        return timed
    strokes, traj, total = timed
    report = build_report(robot, opts, strokes, traj, total, clock[2])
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


def _timed_law(
    timed: tuple[list[StrokePlan], tuple[np.ndarray, ...], float],
) -> tuple[float, float]:
    """The time-law part of :func:`_time_law_rank` (lowest spray speed ratio, minus the duration)
    of a timed plan whose report is not built: the report's own figures (its ratio is the
    strokes' lowest, its duration the trajectory's last time)."""
    strokes, traj, _ = timed
    return _law(float(min(sp_.min_speed_ratio for sp_ in strokes)) if strokes else 1.0, traj[0][-1])


def _fails_speed(
    timed: Plan | tuple[list[StrokePlan], tuple[np.ndarray, ...], float], opts: PlanOptions
) -> bool:
    """Whether a timed plan whose report is not built surely fails the speed requirement: no
    stroke is split (a split stroke's gun-off overruns are excused, which only its report
    tells) and a slow section lies below ``min_speed_ratio`` (the report's own rule,
    ``planner.corners.speed_requirement``, on the same sections).  False for a plan whose
    timing failed (its report is built already)."""
    if isinstance(timed, Plan):
        return False
    strokes = timed[0]
    return all(sp_.spray is None for sp_ in strokes) and any(
        x["speed_ratio"] < opts.min_speed_ratio for sp_ in strokes for x in sp_.slow_sections
    )


def _stroke_inputs(path: SprayPath, opts: PlanOptions) -> list[tuple[Stroke, tuple | None]]:
    """The strokes to plan and where each sprays (m; None: all of it): the path's own, or
    with corner rule "split" their parts between sharp corners with gun-off overruns."""
    if opts.corner_rule != "split":
        return [(st, None) for st in path.strokes]
    return [
        part
        for st in path.strokes
        for part in split_stroke(st, opts.corner_angle_deg, opts.overrun)
    ]


def _sized(
    robot: Robot,
    opts: PlanOptions,
    scene: Scene | None,
    inputs: list[tuple[Stroke, tuple | None]],
    timed: tuple[list[StrokePlan], tuple[np.ndarray, ...]],
    pieces: TimedPieces | None,
) -> tuple[list[StrokePlan], tuple[np.ndarray, ...]]:
    """The plan with its corner blends sized to the robot (:func:`planner.corners.size_corners`):
    the stroke plans, each with its ``corner_sizes``, and the trajectory (``timed``: the timed
    strokes and trajectory before; ``pieces``: the plan's timed pieces, for the trials)."""
    strokes, traj = timed

    def replan(k: int, radii: dict[int, float]) -> StrokePlan:
        stroke, spray = inputs[k]
        return _resolve_stroke(k, stroke, robot, opts, scene, radii, spray)

    strokes, traj, sizes = size_corners(
        strokes, traj, opts, replan, lambda trial: _time_and_join(robot, trial, opts, pieces)
    )
    return [replace(sp_, corner_sizes=tuple(cs)) for sp_, cs in zip(strokes, sizes)], traj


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


def _resolve_stroke(
    i: int,
    stroke: Stroke,
    robot: Robot,
    opts: PlanOptions,
    scene: Scene | None,
    blend_radii: dict[int, float] | None = None,
    spray: tuple[float, float] | None = None,
) -> StrokePlan:
    """Resample stroke ``i`` (corner k blended at ``blend_radii[k]`` m where given), compute its
    TCP poses and resolve the redundancy along it; ``spray``: where the gun sprays (m)."""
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
            corner_rule="blend" if opts.corner_rule == "split" else opts.corner_rule,
            blend_radius=opts.blend_radius,
            blend_radii=blend_radii,
            max_blend_deviation=opts.corner_tolerance,
        )

    sampled = resampled(opts.spacing)
    fine = sampled if opts.spacing <= REFERENCE_SPACING else resampled(REFERENCE_SPACING)
    keep, _ = unique_samples(sampled)
    given_x = sampled.x_axis is not None
    reference = tcp_poses(
        sampled.points[keep], sampled.axes[keep], sampled.x_axis[keep] if given_x else None
    )
    spin = opts.redundancy.spin
    T = reference
    if not given_x and spin not in ("free", "reference"):  # the fan at an angle to the stroke
        T = stroke_spin_poses(reference, FIXED_ANGLE if spin == "fixed" else float(spin))
    # bad input is a sprayed point out of reach; an unreachable gun-off overrun of a split
    # stroke is the plan's failure (the redundancy stage names it), not the user's
    s_kept = sampled.s[keep]
    painted = (
        np.ones(s_kept.size, bool)
        if spray is None
        else ((s_kept >= spray[0] - 1e-9) & (s_kept <= spray[1] + 1e-9))
    )
    _check_reachable(robot, T[painted], stroke.source or f"stroke {i + 1}")
    red = resolve(
        robot,
        T,
        sampled.s[keep],
        sampled.speed[keep],
        _first_stage(opts.redundancy),
        scene,
        free_spin=spin == "free" and not given_x,
    )
    poses = T if red.poses is None else red.poses
    return StrokePlan(
        index=i,
        sampled=sampled,
        poses=poses,
        redundancy=red,
        reference=path_reference(fine),
        spray=spray,
        spin=spin_angle(poses, reference),
    )


def _first_stage(red: RedundancyOptions) -> RedundancyOptions:
    """The options a stroke is resolved with: the ``speed`` method's first stage is ``qp`` (its
    NLP runs once on the sized plan, :func:`_speed_stage`)."""
    return replace(red, method="qp") if red.method == "speed" else red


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
    robot: Robot, strokes: list[StrokePlan], opts: PlanOptions, pieces: TimedPieces | None = None
) -> tuple[list[StrokePlan], tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """TOPP-RA along strokes, Ruckig between them; sample everything at the output rate
    (``pieces``: the plan's timed pieces, reused where a piece's inputs are the same).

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
        cache=pieces,
    )
    timed = [
        replace(
            sp_,
            t_start=ts.t_start,
            t_end=ts.t_end,
            min_speed_ratio=ts.min_speed_ratio,
            slow_sections=ts.slow_sections,
            speed=ts.speed,
            stops=ts.stops,
        )
        for sp_, ts in zip(strokes, joined.strokes)
    ]
    return timed, (joined.t, joined.q, joined.qd, joined.qdd)


# ----------------------------------------------------------------------------- report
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

"""Write a plan to OUTDIR: trajectory.csv, report.json and the plots (all or nothing); an
infeasible plan writes report.json only.

In: a ``Plan`` and a staging ``OutputDir``.  Out: the files of :data:`WRITERS` (one small writer
per output, run in order by :func:`write_plan`) and the terminal summary.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from planner.io.plot_worker import PlotJob, PlotWorkers, run_split
from planner.io.ros2 import Ros2TrajectoryWriter
from planner.io.trajio import OutputDir, trajectory_text
from planner.path.deviation import unique_samples
from planner.pipeline import Plan
from robots.indicators import INDICATORS


def arm_polylines(plan: Plan, count: int = 5) -> list[np.ndarray]:
    """Joint-origin polylines (world, m) of the arm at ``count`` samples spread over the strokes."""
    robot = plan.robot
    samples = [
        (i, k) for i, sp_ in enumerate(plan.strokes) for k in range(sp_.redundancy.q.shape[0])
    ]
    if not samples:
        return []
    lines = []
    for j in np.linspace(0, len(samples) - 1, min(count, len(samples))).astype(int):
        i, k = samples[j]
        q = plan.strokes[i].redundancy.q[k]
        if np.isnan(q).any():
            continue
        try:
            frames = robot.chain.joint_frames(q)
        except NotImplementedError:  # URDF arms: no chain description
            return []
        lines.append(frames[:, :3, 3])
    return lines


class Writer(Protocol):
    """One output of a plan: a file (or a plot) staged in OUTDIR."""

    #: A PNG plot (skipped with ``plots=False``); its ``job(out, plan)`` gives the drawing as a
    #: :class:`~planner.io.plot_worker.PlotJob` (plain data) that a worker process may draw, so
    #: it only writes its file (a change to the plan would be lost).
    plot: bool
    #: Written only for a feasible plan with a trajectory.
    needs_trajectory: bool
    # A writer with a ``format`` attribute (e.g. ``"ros2"``) is written only when that format is
    # asked for (``plan --format``); the others always.
    #: Also written for an infeasible plan (where it failed); a writer without it is not.
    infeasible: bool

    def write(self, out: OutputDir, plan: Plan) -> None:
        """Stage the output in ``out`` (nothing when it does not apply to this plan)."""


def _path_series(plan: Plan) -> tuple[np.ndarray, np.ndarray, list[np.ndarray], np.ndarray]:
    """Path length (m, strokes end to end), indicators (clipped to [0, 1]) and redundancy values
    of every stroke, with one NaN sample between strokes (a gap in the plots), and where each
    stroke starts on that path length (m)."""
    x_all, J_all, r_all, starts = [], [], [], []
    offset = 0.0
    for sp_ in plan.strokes:
        starts.append(offset)
        keep, _ = unique_samples(sp_.sampled)
        s = sp_.sampled.s[keep]
        x_all.append(s + offset)  # m; the plot converts to mm
        J_all.append(np.clip(sp_.redundancy.indicators, 0.0, 1.0))  # > 1: beyond a limit
        if sp_.redundancy.r is not None:
            r_all.append(sp_.redundancy.r)
        offset += s[-1]
        x_all.append(np.array([offset]))  # a NaN sample: gap between strokes
        J_all.append(np.full((1, len(INDICATORS)), np.nan))
        if sp_.redundancy.r is not None:
            r_all.append(np.array([np.nan]))
    return np.concatenate(x_all), np.concatenate(J_all), r_all, np.array(starts)


class _Plot:
    """A plot writer: :meth:`job` (None: nothing to draw for this plan), drawn here by
    :meth:`write` or by a plot worker (:func:`write_plan`)."""

    plot = True

    def job(self, out: OutputDir, plan: Plan) -> PlotJob | None:
        raise NotImplementedError

    def write(self, out: OutputDir, plan: Plan) -> None:
        job = self.job(out, plan)
        if job is not None:
            job()


class ReportWriter:
    """``report.json``: the figures of the plan, also where and why it is infeasible."""

    plot, needs_trajectory, infeasible = False, False, True

    def write(self, out: OutputDir, plan: Plan) -> None:
        out.write_json("report.json", plan.report)


class IndicatorsPlot(_Plot):
    """``indicators.png``: every indicator along the path with its threshold."""

    needs_trajectory, infeasible = False, False

    def job(self, out: OutputDir, plan: Plan) -> PlotJob | None:
        x, J, _, starts = _path_series(plan)
        return PlotJob(
            "plot_indicators",
            (out.path("indicators.png"), x, J, plan.robot.indicator_thresholds),
            {
                "stroke_starts": starts,
                "title": f"{plan.robot.name}, {plan.options.redundancy.method}: indicators of "
                "undesirable configurations",
            },
        )


class RedundancyPlot(_Plot):
    """``redundancy.png``: the arm angle or the rail position along the path, with its range."""

    needs_trajectory, infeasible = False, False

    def job(self, out: OutputDir, plan: Plan) -> PlotJob | None:
        x, _, r_all, starts = _path_series(plan)
        if not r_all:
            return None
        robot = plan.robot
        # the rail has limits; the arm angle's range is its period, no limit (none drawn)
        lo, hi = robot.redundancy_range if robot.redundancy == "rail" else (None, None)
        return PlotJob(
            "plot_redundancy",
            (out.path("redundancy.png"), x, np.concatenate(r_all), robot.redundancy),
            {
                "lower": lo,
                "upper": hi,
                "labels": [f"{plan.options.redundancy.method} (planned)"],
                "stroke_starts": starts,
                "title_prefix": f"{robot.name}, {plan.options.redundancy.method}: ",
            },
        )


class PathPlot(_Plot):
    """``path3d.png``: the strokes in 3-D with their spray axes, the obstacles, the arm at a few
    samples and, for an infeasible plan (``plan --failure-plot``), where it fails."""

    needs_trajectory, infeasible = False, True

    def job(self, out: OutputDir, plan: Plan) -> PlotJob | None:
        if not plan.strokes:  # failed before any stroke was sampled: nothing to draw
            return None
        fails = _failure_points(plan)
        verdict = (
            "spray path in 3-D, world frame"
            if plan.feasible
            else f"INFEASIBLE, {len(plan.report.get('failure') or [])} failure(s) "
            "(red crosses; why: report.json)"
        )
        return PlotJob(
            "plot_path_3d",
            (out.path("path3d.png"), [sp_.sampled.points for sp_ in plan.strokes]),
            {
                "arms": arm_polylines(plan) if plan.feasible else None,
                "title": f"{plan.robot.name}, {plan.options.redundancy.method}: {verdict}",
                "axes": [sp_.sampled.axes for sp_ in plan.strokes],
                "solids": _solids(plan),
                "failures": fails,
                "base": _mount_line(plan.robot),
            },
        )


def _failure_points(plan: Plan) -> list[tuple[np.ndarray, str]]:
    """Where each failure of the report lies on its stroke ((3,) m, label): at its ``s_mm``, else
    the stroke's start; failures without a stroke (a move, a stage) are not placed."""
    by_index = {sp_.index: sp_ for sp_ in plan.strokes}
    out = []
    for f in plan.report.get("failure") or []:
        sp_ = by_index.get(f.get("stroke", -1) - 1) if "stroke" in f else None
        if sp_ is None:
            continue
        s = sp_.sampled.s
        at = float(f.get("s_mm", 0.0)) / 1000.0  # mm -> m
        point = np.array([np.interp(at, s, sp_.sampled.points[:, k]) for k in range(3)])
        where = f"stroke {f['stroke']}" + (f" at {f['s_mm']:.0f} mm" if "s_mm" in f else "")
        out.append((point, where))
    return out


def _mount_line(robot) -> np.ndarray:
    """Where the robot stands (m): its mount, or the two ends of its mount's travel on the rail."""
    if robot.rail is None:
        return robot.mount[None, :3, 3]
    return np.stack([robot.base_pose(x)[:3, 3] for x in (robot.rail.lower, robot.rail.upper)])


def _solids(plan: Plan) -> list[tuple[str, np.ndarray]]:
    """The workpiece (``PlanOptions.workpiece``) and the collision obstacles (booth boxes,
    workpiece meshes) as named (T, 3, 3) triangles, m; an obstacle that is the workpiece itself
    (a scene mesh of the same part) is drawn once, as the workpiece, named after both."""
    work = [(str(nm), np.asarray(t, float)) for nm, t in plan.options.workpiece]
    obstacles = []
    for ob in plan.options.obstacles:
        from planner.collision.obstacles import BoxObstacle  # here: it loads trimesh, fcl

        if isinstance(ob, BoxObstacle):
            import trimesh

            mesh = trimesh.creation.box(extents=ob.size, transform=ob.pose)
        else:
            mesh = ob.mesh
        tri = np.asarray(mesh.vertices, float)[np.asarray(mesh.faces)]
        same = next((k for k, (_, w) in enumerate(work) if _same_part(w, tri)), None)
        if same is None:
            obstacles.append((ob.name, tri))
        else:
            work[same] = (f"{work[same][0]} = obstacle {ob.name}", work[same][1])
    return work + obstacles


def _same_part(a: np.ndarray, b: np.ndarray) -> bool:
    """Two triangle sets (T, 3, 3) [m] are one part: as many triangles, and bounding boxes within
    1 mm (assumption: a part exported to a file and read back, the job's mm placement rounded)."""
    if a.shape != b.shape:
        return False
    lo = np.abs(a.reshape(-1, 3).min(axis=0) - b.reshape(-1, 3).min(axis=0))
    hi = np.abs(a.reshape(-1, 3).max(axis=0) - b.reshape(-1, 3).max(axis=0))
    return bool(max(lo.max(), hi.max()) <= 1e-3)


class ClearancePlot(_Plot):
    """``clearance.png``: the minimum clearance against time, with a collision scene."""

    needs_trajectory, infeasible = False, False

    def job(self, out: OutputDir, plan: Plan) -> PlotJob | None:
        if plan.clearance is None:
            return None
        return PlotJob(
            "plot_clearance",
            (
                out.path("clearance.png"),
                plan.t,
                plan.clearance,
                plan.options.redundancy.clearance_margin,
            ),
            {
                "spans": gun_spans(plan),
                "closest_pair": plan.report.get("closest_pair") or None,
                "title": f"{plan.robot.name}: minimum clearance to the obstacles",
            },
        )


def stroke_events(plan: Plan) -> tuple[np.ndarray, np.ndarray]:
    """Per sample of ``plan.t``: the 1-based stroke index (0 between strokes) and the gun (0/1),
    on from each stroke's start time to its end time (inclusive); on a split stroke only over
    its spraying range (report ``gun_on_s``), off on the overruns."""
    stroke = np.zeros(plan.t.size, dtype=np.int64)
    gun = np.zeros(plan.t.size, dtype=np.int64)
    for i, (t0, t1) in enumerate(gun_spans(plan)):
        sp_ = plan.strokes[i]
        stroke[(plan.t >= sp_.t_start) & (plan.t <= sp_.t_end)] = i + 1
        gun[(plan.t >= t0) & (plan.t <= t1)] = 1
    return stroke, gun


def gun_spans(plan: Plan) -> list[tuple[float, float]]:
    """Per stroke the (t_on, t_off) of the gun, s: the stroke's span, or a split stroke's
    spraying part (``gun_on_s`` of its report entry)."""
    entries = plan.report.get("strokes") or [{} for _ in plan.strokes]
    return [
        tuple(e.get("gun_on_s") or (sp_.t_start, sp_.t_end))
        for sp_, e in zip(plan.strokes, entries)
    ]


class TrajectoryWriter:
    """``trajectory.csv``: the joint references in the controller's values, with the stroke and
    gun columns (never for an infeasible plan)."""

    plot, needs_trajectory, infeasible = False, True, False

    def write(self, out: OutputDir, plan: Plan) -> None:
        q, qd, qdd = plan.robot.joint_convention.trajectory_to_controller(plan.q, plan.qd, plan.qdd)
        out.write_text(
            "trajectory.csv",
            trajectory_text(plan.t, q, qd, qdd, plan.robot.name, events=stroke_events(plan)),
        )


class JointsPlot(_Plot):
    """``joints.png``: the joint references against time with their limits, in the controller's
    joint values (``robots.joint_convention``: the values of trajectory.csv) and names."""

    needs_trajectory, infeasible = True, False

    def job(self, out: OutputDir, plan: Plan) -> PlotJob | None:
        robot = plan.robot
        conv = robot.joint_convention
        # a negative sign swaps a joint's limits
        lo, hi = conv.to_controller(robot.lower), conv.to_controller(robot.upper)
        values = (
            "(as trajectory.csv)" if conv.is_identity else "(controller values, as trajectory.csv)"
        )
        return PlotJob(
            "plot_joints",
            (
                out.path("joints.png"),
                plan.t,
                conv.to_controller(plan.q),
                np.minimum(lo, hi),
                np.maximum(lo, hi),
                list(robot.joint_names),
                robot.revolute,
            ),
            {
                "spans": gun_spans(plan),
                "title": f"{robot.name}, {plan.options.redundancy.method}: joint values against "
                f"time {values}",
            },
        )


class SpeedPlot(_Plot):
    """``speed.png``: the TCP speed against time with the commanded speed on the strokes."""

    needs_trajectory, infeasible = True, False

    def job(self, out: OutputDir, plan: Plan) -> PlotJob | None:
        # the commanded spray speed where the gun sprays (a split stroke's gun-off overruns have
        # none); the shading too is the gun's (the plots' "spraying" spans)
        commanded = np.full(plan.t.size, np.nan)
        for sp_, (t0, t1) in zip(plan.strokes, gun_spans(plan)):
            commanded[(plan.t >= t0) & (plan.t <= t1)] = sp_.speed
        return PlotJob(
            "plot_speed",
            (out.path("speed.png"), plan.t, _tcp_speed(plan.robot, plan.q, plan.qd), commanded),
            {
                "spans": gun_spans(plan),
                "title": f"{plan.robot.name}, {plan.options.redundancy.method}: TCP speed "
                "against time, the commanded spray speed on the strokes",
            },
        )


def _tcp_speed(robot, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """TCP speed |J(q) qd| (m/s) of samples (M, dof), batched: the central difference of the TCP
    position along qd, a directional derivative (two batched FK calls instead of M Jacobians,
    which took a third of the plots' time; step h = 1e-6 s, error O(h^2), far below the mm/s
    the plot shows)."""
    # assumption: h = 1e-6 s: truncation ~h^2 |d3p| and round-off ~1e-16 / h m/s both negligible.
    h = 1e-6
    p_plus = robot.fk(q + h * qd)[:, :3, 3]
    p_minus = robot.fk(q - h * qd)[:, :3, 3]
    return np.linalg.norm(p_plus - p_minus, axis=1) / (2.0 * h)


#: The outputs of a plan by name, in the order :func:`write_plan` stages them: the files a cell
#: needs (trajectory, report) first, then the plots.
WRITERS: dict[str, Writer] = {
    "trajectory": TrajectoryWriter(),
    "ros2": Ros2TrajectoryWriter(),
    "report": ReportWriter(),
    "indicators": IndicatorsPlot(),
    "redundancy": RedundancyPlot(),
    "path3d": PathPlot(),
    "clearance": ClearancePlot(),
    "joints": JointsPlot(),
    "speed": SpeedPlot(),
}


#: The extra formats ``plan --format`` may ask for (the writers with that ``format``).
FORMATS: tuple[str, ...] = ("csv", "ros2")


def write_plan(
    out: OutputDir,
    plan: Plan,
    plots: bool = True,
    formats: tuple[str, ...] = ("csv",),
    failure_plot: bool = False,
    workers: PlotWorkers | None = None,
) -> None:
    """Stage the plan's files in ``out`` (call ``out.commit()`` afterwards): every writer of
    :data:`WRITERS` in order, the plots only with ``plots``, a writer with a ``format`` only
    when ``formats`` names it (``trajectory.csv`` is always written).
    A report without a ``warnings`` list first gets the plausibility warnings on the robot
    file and the path (:mod:`planner.io.plausibility`), printed on stderr.

    An infeasible plan gets only ``report.json`` (where and why; README "Use"): no
    ``trajectory.csv`` and no plots (a half-made plan is not an output); with ``failure_plot``
    (``plan --failure-plot``) also ``path3d.png``, the path with each failure marked.  The files
    come first; then the plots: given ``workers`` (forked and warmed while the plan was made,
    :func:`planner.io.plot_worker.plot_workers`), those along the path and those against time go
    to one worker each and this returns while they draw (the workers' block waits for them,
    before the commit); else those against time are drawn in a worker forked now while this
    process draws those along the path (:func:`~planner.io.plot_worker.run_split`; one after the
    other where it cannot fork).
    """
    from planner.io.plausibility import emit, plan_warnings

    # The files' plausibility warnings (one line each on stderr, and in report.json), unless the
    # caller found them before planning (``plan`` does: planning may refuse the path).
    if "warnings" not in plan.report:
        plan.report["warnings"] = emit(plan_warnings(plan))
    has_trajectory = plan.feasible and plan.q is not None
    chosen = [
        w
        for w in WRITERS.values()
        if (plots or not w.plot)
        and getattr(w, "format", None) in (None, *formats)
        and (
            has_trajectory
            or (
                getattr(w, "infeasible", False)
                and not w.needs_trajectory
                and (failure_plot or not w.plot)
            )
        )
    ]
    for writer in chosen:
        if not writer.plot:
            writer.write(out, plan)
    # The plots as jobs of plain data: those along the path, those against time.
    figures = [(w.job(out, plan), w.needs_trajectory) for w in chosen if w.plot]
    along = [job for job, against_time in figures if job is not None and not against_time]
    timed = [job for job, against_time in figures if job is not None and against_time]
    if workers is not None:
        workers.submit([along, timed])
    else:
        run_split(along, timed)


def summary(plan: Plan) -> str:
    """A one-screen summary for the terminal (mm, deg, s)."""
    r = plan.report
    lines = [
        f"robot {r['robot']}, redundancy {r['redundancy']['method']}"
        + (f" ({r['redundancy']['parameter']})" if r["redundancy"]["parameter"] else ""),
        f"strokes {len(r['strokes'])}, path samples {r['path_samples']}, "
        f"planning {r['planning_time_s']:.2f} s ({r['time_per_sample_ms']:.3f} ms/sample)",
    ]
    if r["feasible"]:
        lines += [
            f"FEASIBLE: duration {r['duration_s']:.2f} s, {r['samples']} samples at {r['rate_hz']:g} Hz",
            f"max TCP deviation {r['max_tcp_deviation_mm']:.2e} mm from the input path "
            f"(tolerance {r['tcp_tolerance_mm']:g} mm on straight parts; corner blends and smooth runs "
            f"their own), "
            f"{r['max_tcp_deviation_from_resampled_mm']:.2e} mm from the resampled path",
            f"max spray-axis deviation {r['max_axis_deviation_deg']:.2e} deg",
            f"max indicator {r['max_indicator']:.3f}, lowest speed ratio {r['min_speed_ratio']:.3f}",
        ]
        if r.get("jerk_warning"):
            lines.append("WARNING: " + r["jerk_warning"])
        if r.get("min_clearance_mm") is not None:
            lines.append(
                f"min clearance {r['min_clearance_mm']:.1f} mm "
                f"({' - '.join(r.get('closest_pair') or [])}), margin "
                f"{r.get('clearance_margin_mm', float('nan')):.1f} mm"
            )
        if r.get("clearance_warning"):
            lines.append("WARNING: " + r["clearance_warning"])
        corners = [c for st in r["strokes"] for c in st.get("corners", [])]
        devs = [c["deviation_mm"] for c in corners if c["deviation_mm"] is not None]
        if devs:  # a stop corner the gun rests at between two samples has no deviation figure
            lines.append(
                f"corners {len(corners)}: largest deviation {max(devs):.2f} mm from the input path "
                f"(corner tolerance {r.get('corner_tolerance_mm', float('nan')):g} mm)"
            )
        for st in r["strokes"]:
            for x in st.get("stops", []):
                lines.append(
                    f"  stroke {st['index']}: stop corner, the gun stops and goes from "
                    f"{x['s_start_mm']:.0f} to {x['s_end_mm']:.0f} mm"
                )
            if st.get("spray_s_mm"):
                a, b = st["spray_s_mm"]
                lines.append(
                    f"  stroke {st['index']}: split at a corner, sprays from {a:.0f} to {b:.0f} mm "
                    "(gun off beyond)"
                )
            if st.get("slow_sections"):
                worst = min(st["slow_sections"], key=lambda x: x["speed_ratio"])
                n_slow = len(st["slow_sections"])
                lines.append(
                    f"  stroke {st['index']}: spray speed below 99 % from "
                    f"{worst['s_start_mm']:.0f} to {worst['s_end_mm']:.0f} mm "
                    f"({100 * worst['speed_ratio']:.0f} % of commanded; {worst['joint']} "
                    f"{worst['limit']} limit)"
                    + (
                        f", the worst of {n_slow} slow sections (every one in report.json)"
                        if n_slow > 1
                        else ""
                    )
                )
    else:
        lines.append("INFEASIBLE:")
        for f in r["failure"]:
            where = (
                f"stroke {f['stroke']}" if "stroke" in f else f.get("move", f.get("stage", "plan"))
            )
            lines.append(f"  {where}: {f['reason']}")
    return "\n".join(lines)

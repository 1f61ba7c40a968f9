"""Write a plan to OUTDIR: trajectory.csv, report.json and the plots (all or nothing)."""

from __future__ import annotations

import numpy as np

from planner.io.trajio import OutputDir, trajectory_text
from planner.pipeline import Plan, tcp_speed, unique_samples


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


def write_plan(out: OutputDir, plan: Plan, plots: bool = True) -> None:
    """Stage the plan's files in ``out`` (call ``out.commit()`` afterwards).

    An infeasible plan gets ``report.json`` (where and why) and diagnostic plots, never a
    ``trajectory.csv``.
    """
    from planner.io import plots as P

    robot = plan.robot
    out.write_json("report.json", plan.report)
    if plots:
        x_all, J_all, r_all = [], [], []
        offset = 0.0
        for sp_ in plan.strokes:
            keep, _ = unique_samples(sp_.sampled)
            s = sp_.sampled.s[keep]
            x_all.append(s + offset)  # m; the plot converts to mm
            J_all.append(np.clip(sp_.redundancy.indicators, 0.0, 1.0))  # > 1: beyond a limit
            if sp_.redundancy.r is not None:
                r_all.append(sp_.redundancy.r)
            offset += s[-1]
            x_all.append(np.array([offset]))  # a NaN sample: gap between strokes
            J_all.append(np.full((1, 4), np.nan))
            if sp_.redundancy.r is not None:
                r_all.append(np.array([np.nan]))
        P.plot_indicators(
            out.path("indicators.png"),
            np.concatenate(x_all),
            np.concatenate(J_all),
            robot.indicator_thresholds,
        )
        if r_all:
            x = np.concatenate(x_all)
            lo, hi = robot.redundancy_range
            P.plot_redundancy(
                out.path("redundancy.png"),
                x,
                np.concatenate(r_all),
                robot.redundancy,
                lower=lo,
                upper=hi,
            )
        P.plot_path_3d(
            out.path("path3d.png"),
            [sp_.sampled.points for sp_ in plan.strokes],
            arms=arm_polylines(plan),
            title=f"{robot.name}: spray path",
        )
    if plots and plan.clearance is not None:
        P.plot_clearance(
            out.path("clearance.png"),
            plan.t,
            plan.clearance,
            plan.options.redundancy.clearance_margin,
        )
    if not plan.feasible or plan.q is None:
        return
    out.write_text("trajectory.csv", trajectory_text(plan.t, plan.q, plan.qd, plan.qdd, robot.name))
    if plots:
        spans = [(sp_.t_start, sp_.t_end) for sp_ in plan.strokes]
        P.plot_joints(
            out.path("joints.png"),
            plan.t,
            plan.q,
            robot.lower,
            robot.upper,
            list(robot.joint_names),
            robot.revolute,
            spans=spans,
        )
        commanded = np.full(plan.t.size, np.nan)
        for sp_ in plan.strokes:
            on = (plan.t >= sp_.t_start) & (plan.t <= sp_.t_end)
            commanded[on] = sp_.speed
        P.plot_speed(
            out.path("speed.png"), plan.t, tcp_speed(robot, plan.q, plan.qd), commanded, spans=spans
        )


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
            f"max TCP deviation {r['max_tcp_deviation_mm']:.2e} mm, max spray-axis deviation "
            f"{r['max_axis_deviation_deg']:.2e} deg",
            f"max indicator {r['max_indicator']:.3f}, lowest speed ratio {r['min_speed_ratio']:.3f}",
        ]
        if r.get("jerk_warning"):
            lines.append("WARNING: " + r["jerk_warning"])
        if r.get("min_clearance_mm") is not None:
            lines.append(
                f"min clearance {r['min_clearance_mm']:.1f} mm "
                f"({' - '.join(r.get('closest_pair') or [])})"
            )
        for st in r["strokes"]:
            if st.get("slow_sections"):
                worst = min(st["slow_sections"], key=lambda x: x["speed_ratio"])
                lines.append(
                    f"  stroke {st['index']}: spray speed not feasible from "
                    f"{worst['s_start_mm']:.0f} to {worst['s_end_mm']:.0f} mm "
                    f"({100 * worst['speed_ratio']:.0f} % of commanded; {worst['joint']} "
                    f"{worst['limit']} limit)"
                )
    else:
        lines.append("INFEASIBLE:")
        for f in r["failure"]:
            lines.append(f"  stroke {f.get('stroke', '?')}: {f['reason']}")
    return "\n".join(lines)

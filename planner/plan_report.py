"""The plan's report (report.json's figures): per stroke and over the plan, from the stroke plans
and the sampled trajectory; the TCP speed of a joint trajectory."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from planner.corners import speed_requirement
from planner.path.deviation import (
    corner_entries,
    deviation_entry,
    path_reference,
    polyline_distance,
    tcp_deviation,
)
from planner.redundancy.speed_derivatives import tcp_speed
from planner.timing.output_limits import limits_failure, output_limits
from robots.display import redundancy_unit, redundancy_values
from robots.indicators import INDICATOR_NAMES
from robots.model import Robot

if TYPE_CHECKING:
    pass


from planner.plan_types import PlanOptions, StrokePlan


def gun_window(sp_: StrokePlan, t_on: np.ndarray, p_on: np.ndarray) -> list[float]:
    """[first, last] output time (s) of a split stroke's samples inside its spraying range
    ``sp_.spray`` (m along the stroke), from the stroke's output times ``t_on`` (K,) and TCP
    positions ``p_on`` (K, 3) m: where each sample lies along the stroke is its TCP's
    projection on the resampled path (:func:`planner.path.deviation.polyline_distance`)."""
    if t_on.size == 0:
        return [float(sp_.t_start), float(sp_.t_end)]
    _, s, _ = polyline_distance(p_on, sp_.sampled.points)
    s = s + float(sp_.sampled.s[0])
    a, b = sp_.spray
    inside = np.flatnonzero((s >= a - 1e-9) & (s <= b + 1e-9))
    if inside.size == 0:
        return [float(sp_.t_start), float(sp_.t_end)]
    return [float(t_on[inside[0]]), float(t_on[inside[-1]])]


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
    slow = speed_requirement(opts, strokes, rep["strokes"], robot, (t, q, qd))
    spans = [(sp_.t_start, sp_.t_end) for sp_ in strokes]
    limits_ok, worst_t = output_limits(rep, robot, (t, q, qd, qdd), spans, opts.return_home)
    ok_all = all(limits_ok.values())
    rep.update(
        {
            "feasible": ok_all and not off_path and not slow,
            "failure": (
                [] if ok_all else [limits_failure(rep, limits_ok, worst_t, spans, opts.return_home)]
            )
            + off_path
            + slow,
            "duration_s": float(t[-1]),
            "samples": int(t.size),
            "max_tcp_deviation_mm": float(max(dev_all)) if dev_all else 0.0,
            "max_tcp_deviation_from_resampled_mm": float(max(dev_resampled))
            if dev_resampled
            else 0.0,
            "tcp_tolerance_mm": opts.tolerance * 1000.0,
            "max_axis_deviation_deg": float(max(ang_all)) if ang_all else 0.0,
            "min_speed_ratio": float(min(e["min_speed_ratio"] for e in rep["strokes"]))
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
        "ik_solver": robot.solver,
        "redundancy": {
            "method": opts.redundancy.method,
            "parameter": robot.redundancy,
            "units": redundancy_unit(robot),
        },
        "rate_hz": opts.rate_hz,
        "planning_time_s": planning_time,
        "path_samples": n_samples,
        "time_per_sample_ms": 1000.0 * planning_time / max(n_samples, 1),
        "corner_rule": opts.corner_rule,
        "corner_tolerance_mm": opts.corner_tolerance * 1000.0,
        "min_speed_ratio_required": opts.min_speed_ratio,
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
    if sp_.spin is not None and sp_.spin.size:
        entry["spin_range_deg"] = [
            float(np.degrees(sp_.spin.min())),
            float(np.degrees(sp_.spin.max())),
        ]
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
            "stops": sp_.stops,
        }
    )
    for c, size in zip(entry["corners"], sp_.corner_sizes):
        c["sizing"] = size.bound or ("enlarged" if size.grown else "as requested")
    if sp_.spray is not None:  # a split stroke: the gun is off on its overruns
        entry["gun_on_s"] = gun_window(sp_, times, p)
    return entry

"""One row of the suite's JSON per case and method, summed from the per-stroke records.

In: the :class:`benchmarks.cases.Case`, the method name, the records of
:func:`benchmarks.metrics.stroke_record` and the robot.  Out: a JSON-ready row (the keys of
:data:`ROW_KEYS` at least).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from benchmarks.cases import Case
from robots.model import Robot

#: Required keys of every row (the schema the tests check).
ROW_KEYS = (
    "case",
    "robot",
    "method",
    "completion",
    "max_indicator",
    "max_tcp_deviation_mm",
    "time_per_sample_ms",
)


def short(text: str | None, n: int = 160) -> str | None:
    """``text`` cut to ``n`` characters (an ellipsis marks the cut); None stays None."""
    return None if text is None else (text if len(text) <= n else text[: n - 3] + "...")


def _vals(records: list[dict], key: str) -> list[Any]:
    return [r[key] for r in records if r.get(key) is not None]


def _vmax(records: list[dict], key: str) -> float | None:
    v = _vals(records, key)
    return float(max(v)) if v else None


def _vmin(records: list[dict], key: str) -> float | None:
    v = _vals(records, key)
    return float(min(v)) if v else None


def _tcp_deviations(records: list[dict]) -> tuple[list[float], str]:
    """TCP deviations (mm) of the strokes: of the trajectory where feasible, else of the samples."""
    devs, of = [], "trajectory"
    for r in records:
        if r["feasible"]:
            devs.append(r["trajectory_deviation_mm"])
        elif r.get("sample_deviation_mm") is not None:
            devs.append(r["sample_deviation_mm"])
            of = "samples"
    return devs, of


def _summary(case: Case, method: str, records: list[dict]) -> dict[str, Any]:
    """The fields every row has: completion, indicators, joint path, deviation, timing."""
    n = sum(r["samples"] for r in records)
    solved = sum(r["solved"] for r in records)
    feasible = all(r["feasible"] for r in records)
    devs, of = _tcp_deviations(records)
    per = [1000.0 * r["time_s"] / r["samples"] for r in records]
    return {
        "case": case.name,
        "robot": case.robot,
        "method": method,
        "group": case.group,
        "strokes": len(records),
        "samples": n,
        "speed_mm_s": case.speed * 1000,
        "feasible": feasible,
        "completion": solved / n if n else 0.0,
        "followed": sum(r["followed"] for r in records) / n if n else 0.0,
        "max_indicator": _vmax(records, "max_indicator"),
        "mean_indicator": (sum(r["sum_indicator"] for r in records) / solved) if solved else None,
        "min_limit_distance_deg": _vmin(records, "min_limit_distance_deg"),
        "peak_joint_speed_ratio": _vmax(records, "peak_joint_speed_ratio"),
        "peak_joint_accel_ratio": _vmax(records, "peak_joint_accel_ratio"),
        "joint_path_length_rad": float(sum(r["joint_path_length_rad"] for r in records)),
        "jumps": int(sum(r["jumps"] for r in records)),
        "max_tcp_deviation_mm": float(max(devs)) if devs else None,
        "tcp_deviation_of": of if devs else None,
        "time_per_sample_ms": 1000.0 * sum(r["time_s"] for r in records) / n if n else None,
        "time_per_sample_ms_median": float(np.median(per)) if per else None,
        "time_per_sample_ms_worst": float(max(per)) if per else None,
        "min_speed_ratio": _vmin(records, "min_speed_ratio") if feasible else None,
        # the timed speed ratio also of a plan refused for its speed (issue 12's rows)
        "plan_speed_ratio": _vmin(records, "plan_speed_ratio"),
        "max_corner_deviation_mm": _vmax(records, "max_corner_deviation_mm"),
    }


def _rail_fields(records: list[dict], feasible: bool) -> dict[str, Any]:
    """Rail travel, peak rail speed and accelerations and the rail limit distance (mm)."""
    return {
        "min_rail_limit_distance_mm": _vmin(records, "min_rail_limit_distance_mm"),
        "rail_travel_mm": float(sum(r.get("rail_travel_mm", 0.0) for r in records)),
        "peak_rail_speed_mm_s": _vmax(records, "peak_rail_speed_mm_s"),
        "peak_rail_accel_mm_s2": _vmax(records, "peak_rail_accel_mm_s2"),
        "peak_rail_accel_traj_mm_s2": (
            _vmax(records, "peak_rail_accel_traj_mm_s2") if feasible else None
        ),
    }


def aggregate(case: Case, method: str, records: list[dict], robot: Robot) -> dict:
    """One row of the JSON from the per-stroke records of a case and method."""
    row = _summary(case, method, records)
    n, feasible = row["samples"], row["feasible"]
    worst_v = max(records, key=lambda r: r.get("peak_joint_speed_ratio") or -1.0)
    worst_a = max(records, key=lambda r: r.get("peak_joint_accel_ratio") or -1.0)
    row["peak_speed_joint"] = worst_v.get("peak_speed_joint")
    row["peak_accel_joint"] = worst_a.get("peak_accel_joint")
    row["feasible_speed_mm_s"] = (
        row["min_speed_ratio"] * case.speed * 1000 if row["min_speed_ratio"] is not None else None
    )
    if robot.rail is not None:
        row.update(_rail_fields(records, feasible))
    if all("ik_time_s" in r for r in records):  # numik: the IK alone, without the timing stage
        row["ik_time_per_sample_ms"] = (
            1000.0 * sum(r["ik_time_s"] for r in records) / n if n else None
        )
    failures = [f"stroke {i + 1}: {r['failure']}" for i, r in enumerate(records) if r["failure"]]
    row["failure"] = short(failures[0]) if failures else None
    if robot.redundancy is None and method not in ("fixed", "numik"):
        row["note"] = "no redundancy: the closed form itself"
    return row


__all__ = ["ROW_KEYS", "aggregate", "short"]

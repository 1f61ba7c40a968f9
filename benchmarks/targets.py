"""The issue's targets against what the suite measured (no seed gives them).

In: a suite result (rows, IK speed, scaling).  Out: one entry per target with what is required,
what was measured and whether it is met; absent parts of the result are skipped.
"""

from __future__ import annotations

import math

from benchmarks.cases import CORNER_CASES

#: Issue targets (no seed gives them).  Per-sample time: issue 17, on the worst corner-rich case
#: and the worst scaling run; long strokes: issue 17, 10 m within 1.5x the 1 m time per sample.
TARGET_IK_RATIO = 50.0
TARGET_MS_PER_SAMPLE = 0.3
TARGET_EXPONENT = (0.9, 1.1)
TARGET_LONG_STROKE_RATIO = 1.5
#: A URDF arm solved in closed form against the bundled one. assumption: 1.5x (the same closed
#: form; the URDF's mount and tool make the poses differ in the last digits only).
TARGET_URDF_RATIO = 1.5


def targets(result: dict) -> list[dict]:
    """The issue's targets against what was measured (absent parts are skipped)."""
    out = _ik_speed_targets(result)
    out += _qp_vs_relay_targets(result)
    out += _scaling_targets(result)
    out += _qp_time_targets(result)
    out += _sweep_targets(result)
    out += _urdf_targets(result)
    return out


def _urdf_targets(result: dict) -> list[dict]:
    """Issue 16: a URDF arm found to be a closed form plans at the closed form's speed (its
    time per sample within 1.5x of the bundled description's on the same strokes)."""
    from planner.redundancy import RedundancyOptions

    method = f"qp-{RedundancyOptions().solver}"
    rows = {r["case"]: r for r in result["rows"] if r["method"] in (method, "fixed")}
    urdf, own = rows.get("urdf-spray6"), rows.get("random-spray6")
    if not urdf or not own or not urdf["time_per_sample_ms"] or not own["time_per_sample_ms"]:
        return []
    ratio = urdf["time_per_sample_ms"] / own["time_per_sample_ms"]
    return [
        {
            "name": "URDF spray6 (closed form found) vs bundled spray6, time per sample",
            "required": f"<= {TARGET_URDF_RATIO:g}x",
            "measured": ratio,
            "detail": f"{urdf['time_per_sample_ms']:.3f} vs {own['time_per_sample_ms']:.3f} ms "
            f"({urdf['method']})",
            "met": bool(ratio <= TARGET_URDF_RATIO),
        }
    ]


def _sweep_targets(result: dict) -> list[dict]:
    """Issue 18: worst TCP error per axis of MDC (strokes) and MDC-FF (whole run) on the sweep."""
    sweep = result.get("tracking_sweep")
    if not sweep:
        return []
    out = []
    for name, w in sweep["worst"].items():
        part = w.get("target_on")
        if w["target_mm"] is None or not w[part]:
            continue
        what = "on the strokes (seed 000 Table 8)" if part == "strokes_mm" else "whole trajectory"
        worst = max(w[part].values())
        out.append(
            {
                "name": f"tracking sweep: {name} worst TCP error per axis, {what}",
                "required": f"<= {w['target_mm']:g} mm",
                "measured": worst,
                "detail": ", ".join(f"{a} {v:.4f}" for a, v in w[part].items())
                + f" mm over {w['runs']} runs ({w['errors']} failed)",
                "met": bool(worst <= w["target_mm"] and w["errors"] == 0),
            }
        )
    return out


def _ik_speed_targets(result: dict) -> list[dict]:
    """Closed-form (held branch) over numerical IK samples per second, the worst case."""
    out = []
    if result["ik_speed"]:
        worst = min(result["ik_speed"], key=lambda x: x["ratio"] or math.inf)
        out.append(
            {
                "name": "closed-form (held branch) / numerical IK samples per second (worst case)",
                "required": f">= {TARGET_IK_RATIO:g}",
                "measured": worst["ratio"],
                "detail": f"{worst['case']} ({worst['robot']}); "
                + ", ".join(f"{x['case']} {x['ratio']:.0f}" for x in result["ik_speed"]),
                "met": bool(worst["ratio"] is not None and worst["ratio"] >= TARGET_IK_RATIO),
            }
        )
    return out


def _qp_vs_relay_targets(result: dict) -> list[dict]:
    """On the seed 002 cases: each QP backend feasible, lower indicator and rail acceleration."""
    out = []
    by = {(r["case"], r["method"]): r for r in result["rows"]}
    for case in sorted({r["case"] for r in result["rows"] if r["group"] == "seed002"}):
        relay = by.get((case, "relay"))
        for (c, m), row in sorted(by.items()):
            if c != case or not m.startswith("qp-") or relay is None:
                continue
            if not relay["feasible"]:
                out.append(
                    {
                        "name": f"{case}: {m} completes where the relay completes",
                        "required": "relay infeasible: nothing to compare",
                        "measured": row["feasible"],
                        "detail": relay["failure"],
                        "met": True,
                    }
                )
                continue
            ind_ok = (
                row["max_indicator"] is not None and row["max_indicator"] < relay["max_indicator"]
            )
            acc_q, acc_r = (
                row.get("peak_rail_accel_traj_mm_s2"),
                relay.get("peak_rail_accel_traj_mm_s2"),
            )
            acc_ok = acc_q is not None and acc_r is not None and acc_q < acc_r
            out.append(
                {
                    "name": f"{case}: {m} vs relay",
                    "required": "QP feasible, lower largest indicator, lower peak rail acceleration",
                    "measured": {
                        "feasible": row["feasible"],
                        "max_indicator": row["max_indicator"],
                        "relay_max_indicator": relay["max_indicator"],
                        "peak_rail_accel_mm_s2": acc_q,
                        "relay_peak_rail_accel_mm_s2": acc_r,
                    },
                    "detail": (
                        f"J {row['max_indicator']:.4f} vs {relay['max_indicator']:.4f}; "
                        f"rail acc {acc_q if acc_q is None else round(acc_q, 1)} vs "
                        f"{acc_r if acc_r is None else round(acc_r, 1)} mm/s^2"
                    ),
                    "met": bool(row["feasible"] and ind_ok and acc_ok),
                }
            )
    return out


def _scaling_targets(result: dict) -> list[dict]:
    """Time per sample at the worst size and shape of the scaling runs, the fitted exponent per
    shape, and the long single stroke against the short one."""
    out = []
    sc = result["scaling"]
    if sc:
        shapes = sc.get("shapes") or [dict(sc, shape="circle")]
        pts = [dict(x, shape=sh["shape"]) for sh in shapes for x in sh["points"]]
        worst = max(pts, key=lambda x: x["time_per_sample_ms"])
        out.append(
            {
                "name": "planner time per sample (scaling runs, worst size and shape)",
                "required": f"<= {TARGET_MS_PER_SAMPLE:g} ms",
                "measured": worst["time_per_sample_ms"],
                "detail": ", ".join(
                    f"{x['shape']} {x['samples']}: {x['time_per_sample_ms']:.3f} ms" for x in pts
                ),
                "met": bool(worst["time_per_sample_ms"] <= TARGET_MS_PER_SAMPLE),
            }
        )
        lo, hi = TARGET_EXPONENT
        for sh in shapes:
            out.append(
                {
                    "name": f"planner scaling exponent ({sh['shape']})",
                    "required": f"{lo:g} .. {hi:g}",
                    "measured": sh["exponent"],
                    "detail": f"t = {sh['coefficient_s']:.3g} s n^k",
                    "met": bool(lo <= sh["exponent"] <= hi),
                }
            )
        out += _long_stroke_targets(sc.get("long_strokes"))
    return out


def _long_stroke_targets(long: dict | None) -> list[dict]:
    """The longest single helix's time per sample over the shortest's."""
    if not long:
        return []
    a, b = long["points"][0], long["points"][-1]
    return [
        {
            "name": f"long stroke: {b['length_m']:g} m helix / {a['length_m']:g} m, time per sample",
            "required": f"<= {TARGET_LONG_STROKE_RATIO:g}",
            "measured": long["ratio"],
            "detail": ", ".join(
                f"{x['length_m']:g} m: {x['time_per_sample_ms']:.3f} ms ({x['samples']} samples)"
                for x in long["points"]
            ),
            "met": bool(long["ratio"] <= TARGET_LONG_STROKE_RATIO),
        }
    ]


def _default_method_row_name() -> str:
    """The suite's method name of the planner's default (``speed``, or ``qp-<backend>``)."""
    from planner.redundancy import RedundancyOptions

    default = RedundancyOptions()
    return f"qp-{default.solver}" if default.method == "qp" else default.method


def _qp_time_targets(result: dict) -> list[dict]:
    """The planner's time per sample with its default method (as a user runs it) on the worst
    corner-rich case; the QP alone (default backend) and the worst case of the whole suite beside
    it (short strokes carry fixed per-stroke costs)."""
    from planner.redundancy import RedundancyOptions

    method = _default_method_row_name()
    qp_method = f"qp-{RedundancyOptions().solver}"

    def timed(name: str) -> list[dict]:
        return [r for r in result["rows"] if r["method"] == name and r["time_per_sample_ms"]]

    rows = timed(method)
    corner = [r for r in rows if r["case"] in CORNER_CASES]
    if not corner:
        return []
    worst = max(corner, key=lambda r: r["time_per_sample_ms"])
    suite = max(rows, key=lambda r: r["time_per_sample_ms"])
    qp_corner = [r for r in timed(qp_method) if r["case"] in CORNER_CASES]
    qp_note = (
        f"; {qp_method} alone: "
        + ", ".join(f"{r['case']} {r['time_per_sample_ms']:.3f} ms" for r in qp_corner)
        if qp_corner and qp_method != method
        else ""
    )
    return [
        {
            "name": f"planner (default method, {method}) time per sample, worst corner-rich case",
            "required": f"<= {TARGET_MS_PER_SAMPLE:g} ms",
            "measured": worst["time_per_sample_ms"],
            "detail": ", ".join(f"{r['case']} {r['time_per_sample_ms']:.3f} ms" for r in corner)
            + f"; whole suite worst: {suite['case']} {suite['time_per_sample_ms']:.3f} ms"
            + qp_note,
            "met": bool(worst["time_per_sample_ms"] <= TARGET_MS_PER_SAMPLE),
        }
    ]


__all__ = [
    "TARGET_EXPONENT",
    "TARGET_IK_RATIO",
    "TARGET_LONG_STROKE_RATIO",
    "TARGET_MS_PER_SAMPLE",
    "targets",
]

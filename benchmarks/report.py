"""The suite's result as text and files: Markdown tables and the JSON beside its PNG plots.

In: a suite result (:func:`benchmarks.suite.run`).  Out: Markdown text (:func:`markdown`), and
``<date>-<commit>.json``, ``.md`` and the plots written into a directory (:func:`write`).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from benchmarks.plots import plot
from planner.io.trajio import atomic_write_text, jsonable
from robots.errors import InputError

RESULTS_DIR = Path(__file__).resolve().parent / "results"


def _f(x: Any, fmt: str = ".3f") -> str:
    """A table cell: ``-`` for None or non-finite, yes / no for a bool, ``fmt`` for a number."""
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, (int, float)):
        if isinstance(x, float) and not math.isfinite(x):
            return "-"
        return format(x, fmt)
    return str(x)


def markdown(result: dict) -> str:
    """Markdown tables of a :func:`benchmarks.suite.run` result."""
    lines = _header(result)
    if result["rows"]:
        lines += _rows_table(result["rows"])
        lines += _rail_table(result["rows"])
    if result["ik_speed"]:
        lines += _ik_speed_table(result["ik_speed"])
    if result["scaling"]:
        lines += _scaling_table(result["scaling"])
    if result["controllers"]:
        lines += _controllers_table(result["controllers"])
    if result["targets"]:
        lines += _targets_table(result["targets"])
    return "\n".join(lines) + "\n"


def _header(result: dict) -> list[str]:
    """The first line: date, commit, quick or full, workers, wall time, the command."""
    s = result["settings"]
    return [
        f"Benchmark suite {result['date']} commit {result['commit']} "
        f"({'quick' if s['quick'] else 'full'}; {s['workers']} worker process(es); "
        f"wall {result['wall_time_s']:.0f} s). Command: `python cli.py bench"
        f"{' --quick' if s['quick'] else ''}`",
        "",
    ]


def _rows_table(rows: list[dict]) -> list[str]:
    """One line per case and method: completion, indicators, joint path, deviation, timing."""
    lines = [
        "| case | robot | method | feasible | completion | followed | max J | mean J "
        "| min limit dist [deg] | peak v/vmax | peak a/amax | joint path [rad] | jumps "
        "| max TCP dev [mm] | ms/sample (all / median / worst) | speed ratio "
        "| timed speed ratio | corner dev [mm] |",
        "|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        dev = _f(r["max_tcp_deviation_mm"], ".1e")
        if r["tcp_deviation_of"] == "samples":
            dev += " (IK)"
        lines.append(
            f"| {r['case']} | {r['robot']} | {r['method']} | {_f(r['feasible'])} "
            f"| {100 * r['completion']:.1f} % | {100 * r['followed']:.1f} % "
            f"| {_f(r['max_indicator'])} | {_f(r['mean_indicator'])} "
            f"| {_f(r['min_limit_distance_deg'], '.1f')} | {_f(r['peak_joint_speed_ratio'], '.2f')} "
            f"| {_f(r['peak_joint_accel_ratio'], '.2f')} | {_f(r['joint_path_length_rad'], '.2f')} "
            f"| {r['jumps']} | {dev} "
            f"| {_f(r['time_per_sample_ms'])} / {_f(r['time_per_sample_ms_median'])} / "
            f"{_f(r['time_per_sample_ms_worst'])} | {_f(r['min_speed_ratio'])} "
            f"| {_f(r.get('plan_speed_ratio'))} | {_f(r.get('max_corner_deviation_mm'), '.1f')} |"
        )
    return lines


def _table(head: str, align: str, rows: list[str], intro: tuple[str, ...] = ()) -> list[str]:
    """A Markdown table after a blank line (and the ``intro`` lines): header, alignment, rows."""
    return ["", *intro, head, align, *rows]


def _rail_table(rows: list[dict]) -> list[str]:
    """The rail of every row of a robot with a rail (travel, speeds, accelerations, failure)."""
    rail = [r for r in rows if "rail_travel_mm" in r]
    if not rail:
        return []
    return _table(
        "| case | method | rail travel [mm] | peak rail speed (path) [mm/s] "
        "| peak rail acc (path) [mm/s^2] | peak rail acc (trajectory) [mm/s^2] "
        "| min rail limit dist [mm] | first failure |",
        "|---|---|---:|---:|---:|---:|---:|---|",
        [_rail_row(r) for r in rail],
    )


def _rail_row(r: dict) -> str:
    """A row's rail line."""
    return (
        f"| {r['case']} | {r['method']} | {_f(r['rail_travel_mm'], '.0f')} "
        f"| {_f(r.get('peak_rail_speed_mm_s'), '.1f')} "
        f"| {_f(r.get('peak_rail_accel_mm_s2'), '.1f')} "
        f"| {_f(r.get('peak_rail_accel_traj_mm_s2'), '.1f')} "
        f"| {_f(r.get('min_rail_limit_distance_mm'), '.0f')} "
        f"| {(r['failure'] or '-').replace('|', '/')} |"
    )


def _ik_speed_table(ik_speed: list[dict]) -> list[str]:
    """Closed-form vs numerical IK samples per second per case."""
    return _table(
        "| case | robot | samples | closed form, held branch [samples/s] | closed form, all 8 branches "
        "[samples/s] | numerical [samples/s] | ratio (held) | ratio (all) |",
        "|---|---|---:|---:|---:|---:|---:|---:|",
        [_ik_speed_row(x) for x in ik_speed],
        intro=(
            "Closed form: batched, limits applied; the held branch (`Robot.ik_branch`, what a path "
            "follower needs, like the numerical IK) and every branch (`Robot.ik_all`).",
            "",
        ),
    )


def _ik_speed_row(x: dict) -> str:
    """A case's IK speed line."""
    return (
        f"| {x['case']} | {x['robot']} | {x['samples']} "
        f"| {_f(x['closed_form_samples_per_s'], ',.0f')} "
        f"| {_f(x.get('closed_form_all_branches_samples_per_s'), ',.0f')} "
        f"| {_f(x['numerical_samples_per_s'], ',.0f')} | {_f(x['ratio'], ',.0f')} "
        f"| {_f(x.get('ratio_all_branches'), ',.0f')} |"
    )


def _scaling_table(sc: dict) -> list[str]:
    """Planning time per size of the scaling runs and the fitted exponent."""
    return _table(
        "| path samples | planning time [s] | ms/sample |",
        "|---:|---:|---:|",
        [
            f"| {x['samples']} | {x['planning_time_s']:.2f} | {x['time_per_sample_ms']:.3f} |"
            for x in sc["points"]
        ],
        intro=(
            f"Planner scaling ({sc['robot']}, {sc['method']} / {sc['solver']}, {sc['path']}): "
            f"exponent {sc['exponent']:.3f}",
            "",
        ),
    )


def _controllers_table(controllers: list[dict]) -> list[str]:
    """Controller errors on the seed trajectories, ours beside the seeds'."""
    return _table(
        "| trajectory | controller | plant | source | max abs x / y / z [mm] "
        "| mean TCP [mm] | max TCP [mm] | mean speed err [mm/s] | notes |",
        "|---|---|---|---|---:|---:|---:|---:|---|",
        [_controllers_row(c) for c in controllers],
    )


def _controllers_row(c: dict) -> str:
    """A controller run's line (the x / y / z maxima in one cell)."""
    mx = c.get("max_abs_error_mm")
    xyz = " / ".join(_f(mx[a], ".3f") for a in "xyz") if mx else "-"
    note = c.get("error") or "; ".join(c.get("warnings") or []) or ""
    return (
        f"| {c['trajectory']} | {c['controller']} | {c['plant']} | {c['source']} "
        f"| {xyz} | {_f(c['mean_tcp_error_mm'])} | {_f(c['max_tcp_error_mm'])} "
        f"| {_f(c['mean_speed_error_mm_s'])} | {note.replace('|', '/')} |"
    )


def _targets_table(targets: list[dict]) -> list[str]:
    """The issue's targets: required, measured, met."""
    return _table(
        "| target | required | measured | met | detail |",
        "|---|---|---|---|---|",
        [_targets_row(t) for t in targets],
    )


def _targets_row(t: dict) -> str:
    """A target's line (a dict measure shown by its feasibility)."""
    m = t["measured"]
    if isinstance(m, dict):
        m = "feasible " + _f(m.get("feasible"))
    return (
        f"| {t['name']} | {t['required']} | {_f(m)} | {'yes' if t['met'] else 'NO'} "
        f"| {t['detail']} |"
    )


def write(result: dict, out_dir: str | Path | None = None) -> dict[str, Any]:
    """Write ``<date>-<commit>.json``, ``.md`` and the PNG plots into ``out_dir``.

    Returns
    -------
    dict
        ``{"json": Path, "markdown": Path, "plots": [Path, ...]}``.
    """
    out = RESULTS_DIR if out_dir is None else Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError("exists and is not a directory", source=str(out))
    out.mkdir(parents=True, exist_ok=True)
    stem = f"{result['date']}-{result['commit']}"
    js = out / f"{stem}.json"
    atomic_write_text(js, json.dumps(jsonable(result), indent=2, allow_nan=False) + "\n")
    md = out / f"{stem}.md"
    atomic_write_text(md, markdown(result))
    return {"json": js, "markdown": md, "plots": plot(result, out, stem)}


__all__ = ["RESULTS_DIR", "markdown", "write"]

"""The controllers (MDC, PID, dual loop with feedforward) on the seed trajectories, beside the seeds.

In: ``"s000"`` (suspended7, seed 000 Table 7 plans) or ``"s001"`` (spray6, seed 001 line and
circle).  Out: one row per trajectory and controller (errors in mm), then the seeds' own numbers
as rows of their own.
"""

from __future__ import annotations

import robots
from benchmarks.aggregate import short
from planner.pipeline import PlanOptions, plan
from robots.model import Robot

#: Seed numbers of the controller comparison.
SEED000_TABLE8 = {  # seed 000 Table 8: simulated max error per axis, mm
    "s000-rectangle": {"x": 0.10, "y": 0.20, "z": 0.09},
    "s000-circle": {"x": 0.20, "y": 0.20, "z": 0.20},
}
SEED001_TABLES = {  # seed 001 Tables 6 and 8 (hardware): (max, mean TCP error mm, mean speed error mm/s)
    ("line", "pid"): (30.516, 15.696, 0.027),
    ("line", "dff"): (9.448, 5.896, 0.003),
    ("circle", "pid"): (157.675, 33.442, 0.012),
    ("circle", "dff"): (9.625, 2.677, 0.001),
}
SOURCE_OURS = "ours (simulation)"


def _controller_row(
    traj: str,
    robot: Robot,
    ver_metrics: dict | None,
    controller: str,
    plant: str,
    error: str | None = None,
) -> dict:
    """One row of ours: the verification metrics, or the error when the run was infeasible."""
    row = {
        "trajectory": traj,
        "robot": robot.name,
        "controller": controller,
        "plant": plant,
        "source": SOURCE_OURS,
    }
    if ver_metrics is None:
        row.update(
            {
                "error": error,
                "max_abs_error_mm": None,
                "mean_tcp_error_mm": None,
                "max_tcp_error_mm": None,
                "mean_speed_error_mm_s": None,
                "warnings": [],
            }
        )
        return row
    m = ver_metrics
    row.update(
        {
            "max_abs_error_mm": m["max_abs_error_mm"],
            "mean_tcp_error_mm": m["mean_tcp_error_mm"],
            "max_tcp_error_mm": m["max_tcp_error_mm"],
            "mean_speed_error_mm_s": m["mean_speed_error_mm_s"],
            "rate_hz": m["rate_hz"],
            "disturbance": m["disturbance"],
            "warnings": [short(w) for w in m["warnings"]],
            "wall_time_s": m["wall_time_s"],
        }
    )
    return row


def run_controllers(which: str, quick: bool = False) -> list[dict] | dict:
    """Controller rows for ``which`` = ``"s000"`` (suspended7 Table 7 plans) or ``"s001"`` (spray6);
    ``"sweep"``: the tracking sweep's result (:func:`benchmarks.tracking_sweep.run`, a dict).

    seed 000: the rectangle and circle planned with the QP at 0.2 m/s, MDC and PID on the identified
    axis plant with the Table 7 disturbance, the dual loop on the rigid plant (full suite only: it
    needs ~15 s per trajectory).  seed 001: :func:`planner.verify.seed001_trajectories` on spray6,
    all three on the rigid plant.  The seeds' own numbers follow as rows of their own.
    """
    if which == "s000":
        return _seed000_rows(quick)
    if which == "sweep":
        from benchmarks.tracking_sweep import run as run_sweep

        return run_sweep(quick)
    return _seed001_rows()


def _seed000_rows(quick: bool) -> list[dict]:
    """seed 000: our controllers on the Table 7 plans, then seed 000 Table 8 per trajectory."""
    from planner.path import patterns
    from planner.sim import VerifyOptions, simulate_references
    from robots.errors import InfeasibleError

    rows: list[dict] = []
    robot = robots.load("suspended7")
    runs = [("mdc", None), ("mdc-ff", None), ("pid", None)] + ([] if quick else [("dff", None)])
    for traj, path in (
        ("s000-rectangle", patterns.rectangle()),
        ("s000-circle", patterns.circle()),
    ):
        p = plan(path, robot, PlanOptions(speed=0.2))
        spans = [(s.t_start, s.t_end) for s in p.strokes]
        for ctrl, plant in runs:
            opts = VerifyOptions(controller=ctrl, plant=plant)
            try:
                ver = simulate_references(robot, p.t, p.q, p.qd, p.qdd, opts, spans=spans)
                rows.append(_controller_row(traj, robot, ver.metrics, ctrl, opts.plant_kind))
            except InfeasibleError as exc:
                rows.append(_controller_row(traj, robot, None, ctrl, opts.plant_kind, str(exc)))
        rows.append(
            {
                "trajectory": traj,
                "robot": "seed 000 arm",
                "controller": "mdc",
                "plant": "seed 000 eq. 41",
                "source": "seed 000 Table 8 (their simulation)",
                "max_abs_error_mm": SEED000_TABLE8[traj],
                "mean_tcp_error_mm": None,
                "max_tcp_error_mm": None,
                "mean_speed_error_mm_s": None,
                "warnings": [],
            }
        )
    return rows


def _seed001_rows() -> list[dict]:
    """seed 001: our controllers on the line and circle (rigid plant), then its Tables 6 and 8."""
    from planner.sim import VerifyOptions, seed001_trajectories, simulate_references
    from robots.errors import InfeasibleError, InputError

    rows: list[dict] = []
    robot = robots.load("spray6")
    for traj, (t, q, qd, qdd) in seed001_trajectories(robot).items():
        for ctrl in ("mdc", "pid", "dff"):
            opts = VerifyOptions(controller=ctrl, plant="rigid")
            try:
                ver = simulate_references(robot, t, q, qd, qdd, opts)
                rows.append(_controller_row(f"s001-{traj}", robot, ver.metrics, ctrl, "rigid"))
            except (InfeasibleError, InputError) as exc:  # mdc is refused on the rigid plant
                rows.append(_controller_row(f"s001-{traj}", robot, None, ctrl, "rigid", str(exc)))
        for ctrl in ("pid", "dff"):
            mx, mean, vel = SEED001_TABLES[(traj, ctrl)]
            table = "Table 6" if traj == "line" else "Table 8"
            rows.append(
                {
                    "trajectory": f"s001-{traj}",
                    "robot": "seed 001 arm",
                    "controller": ctrl,
                    "plant": "hardware",
                    "source": f"seed 001 {table} (hardware)",
                    "max_abs_error_mm": None,
                    "mean_tcp_error_mm": mean,
                    "max_tcp_error_mm": mx,
                    "mean_speed_error_mm_s": vel,
                    "warnings": [],
                }
            )
    return rows


__all__ = ["SEED000_TABLE8", "SEED001_TABLES", "SOURCE_OURS", "run_controllers"]

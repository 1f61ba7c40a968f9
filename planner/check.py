"""Independent safety check of a joint trajectory (``cli.py check``).

This module is the gate between the planner and the servo drives.  It shares none of the
planning, timing or redundancy code (:mod:`planner.pipeline`, :mod:`planner.timing`,
:mod:`planner.redundancy`): it parses ``trajectory.csv`` itself (csv/numpy, not
:mod:`planner.io.trajio`), computes its own differences, tolerances and path geometry
(:mod:`planner.checks`), takes the limits from the robot description (:func:`robots.load`) and
the TCP from the robot's forward kinematics (:meth:`robots.model.Robot.fk`).  What it shares with
the planner are the readers of the input files and the collision kernel: the waypoint CSV reader
(:func:`planner.path.waypoints.read_waypoints_csv`), the job's scene reader ``scene_from_job`` and
the robot-scene distances with their motion bound between samples (``Scene``, ``validate`` of
:mod:`planner.collision`), both imported only when asked.  SI units inside (s, rad, m); the text
report uses the CLI's units (deg, mm).

What is checked (every check on every sample; a violation is a record with the time, the joint,
the quantity, the value and the limit), in the order of :data:`CHECKS`, one module of
:mod:`planner.checks` each:

* finite values (t, q, qd, qdd);
* time strictly increasing with a uniform step (the median step); the last step may be shorter;
* position limits; velocity limits on the given ``qd``; acceleration limits on the given ``qdd``;
  jerk limits on the first differences of the given ``qdd``;
* velocity, acceleration and jerk limits on the 1st, 2nd and 3rd divided differences of the
  positions, and acceleration limits on the first differences of the given ``qd``;
* consistency of q, qd, qdd (the trapezoid integral of qd matches the change of q, the trapezoid
  integral of qdd matches the change of qd);
* with a waypoint path: the TCP visits every waypoint, in order, within ``path_tol``, and stays
  within ``path_tol`` of the path between the first and the last waypoint of each stroke;
* with a scene (a job TOML's ``[[scene.box]]`` / ``[[scene.mesh]]``): collisions at every sample
  and between samples (:func:`planner.collision.validate`, imported only when asked; without
  that module a note says they were NOT checked), and the clearance against the margin asked
  for (``check --clearance-margin`` MM, else the job's ``[scene] clearance_margin``, else 20 mm):
  below it a ``clearance`` violation, or a warning note where the job's ``clearance_rule`` is
  ``"warn"``.

Why the limits get no O(dt^2) slack and how the consistency bounds follow from the jerk limit:
:mod:`planner.checks.tolerances`.  The path rule: :mod:`planner.checks.waypoint_path`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from planner.checks import (
    ACCELERATION_LIMITS,
    VELOCITY_LIMITS,
    Check,
    CheckOptions,
    CheckReport,
    Consistency,
    DifferenceLimits,
    Finding,
    FiniteValues,
    PositionLimits,
    SceneClearance,
    TimeGrid,
    Trajectory,
    Violation,
    WaypointPath,
    checked_trajectory,
    count_status,
    parse_trajectory_csv,
)
from robots.model import Robot

__all__ = [
    "Violation",
    "CheckReport",
    "CheckOptions",
    "CHECKS",
    "parse_trajectory_csv",
    "check_trajectory",
    "check_file",
    "main_check",
]

#: The checks, in the order they run and fill the report (a list, as toppra keeps constraints).
CHECKS: tuple[Check, ...] = (
    FiniteValues(),
    TimeGrid(),
    PositionLimits(),
    VELOCITY_LIMITS,
    ACCELERATION_LIMITS,
    DifferenceLimits(),
    Consistency(),
    WaypointPath(),
    SceneClearance(),
)


def check_trajectory(
    t: Any,
    q: Any,
    qd: Any,
    qdd: Any,
    robot: Robot,
    *,
    path: Any = None,
    options: CheckOptions | None = None,
    scene: str | Path | None = None,
    source: str = "",
    gun: Any = None,
) -> CheckReport:
    """Check a sampled joint trajectory against a robot's limits (and a path, and a scene).

    Parameters
    ----------
    t : array_like
        (M,) sample times, s.
    q, qd, qdd : array_like
        (M, dof) positions (rad; m for a rail), velocities (rad/s; m/s), accelerations
        (rad/s^2; m/s^2), robot joint order.  Non-finite entries are violations, not errors.
    robot : Robot
        Limits and forward kinematics.
    path : SprayPath | sequence of (N, 3) arrays | (N, 3) array | None
        Waypoints (m, world frame) the TCP must follow, one array per stroke.
    options : CheckOptions | None
        Tolerances (default :class:`CheckOptions`).
    scene : str | Path | None
        A job TOML with a scene, checked for collisions if :mod:`planner.collision.scene` exists.
    source : str
        Name of the trajectory for the report.
    gun : array_like | None
        (M,) the gun on (!= 0) or off: only gun-on samples are on the path (a split stroke's
        overrun and turn-around run with the gun off); None: every sample between a stroke's
        first and last waypoint visit.

    Returns
    -------
    CheckReport
        ``safe`` is True only when no check found a violation.

    Raises
    ------
    InputError
        Arrays of the wrong shape or not numeric, bad options or path.
    """
    traj = checked_trajectory(
        t, q, qd, qdd, robot, path=path, options=options, scene=scene, gun=gun
    )
    return _report(traj, [check.run(traj) for check in CHECKS], source)


def _report(traj: Trajectory, findings: list[Finding], source: str) -> CheckReport:
    """Merge the findings, in order, into the report: counts add up, peaks keep the largest."""
    viol: list[Violation] = []
    checks: dict[str, str] = {}
    notes: list[str] = []
    peak: dict[str, float] = {}
    figures: dict[str, float | None] = {}
    for f in findings:
        viol.extend(f.violations)
        for key, n in f.counts.items():
            prev = checks.get(key)
            total = n + (int(prev.split()[0]) if prev and prev[0].isdigit() else 0)
            checks[key] = count_status(total)
        checks.update(f.statuses)
        notes.extend(f.notes)
        for key, r in f.peaks.items():
            peak[key] = max(peak.get(key, 0.0), r)
        for name in ("path_max_deviation", "path_worst_visit", "min_clearance"):
            if getattr(f, name) is not None:
                figures[name] = getattr(f, name)
    viol.sort(
        key=lambda v: (
            v.time if np.isfinite(v.time) else -np.inf,
            v.quantity,
            v.joint_index if v.joint_index is not None else -1,
        )
    )
    return CheckReport(
        safe=not viol,
        violations=viol,
        n_samples=int(traj.t.size),
        duration=traj.duration,
        step=traj.step,
        checks=checks,
        notes=notes,
        peak_ratio=peak,
        robot=traj.robot.name,
        source=source,
        **figures,
    )


def check_file(
    traj_path: str | Path,
    robot: Robot | str | Path,
    path_csv: str | Path | None = None,
    *,
    scene: str | Path | None = None,
    options: CheckOptions | None = None,
) -> CheckReport:
    """Check a ``trajectory.csv`` file (see :func:`check_trajectory`).

    Parameters
    ----------
    traj_path
        The trajectory file (s, rad, m).
    robot
        A Robot, or a bundled name / robot TOML path (loaded with :func:`robots.load`).
    path_csv
        Waypoint CSV (mm) the TCP must follow, or None.
    scene
        Job TOML with a scene, or None.
    options
        Tolerances.

    Raises
    ------
    InputError
        Unreadable or malformed files (see :func:`parse_trajectory_csv`).
    """
    if not isinstance(robot, Robot):
        import robots

        robot = robots.load(robot)
    t, *qs, gun = parse_trajectory_csv(traj_path, robot.dof, gun=True)  # controller's values
    q, qd, qdd = robot.joint_convention.trajectory_to_family(*qs)
    spray = None
    if path_csv is not None:
        # the product's validated waypoint reader: the format is the product's; the geometry
        # computed from it here is the checker's own
        from planner.path.waypoints import read_waypoints_csv

        spray = read_waypoints_csv(path_csv)
    return check_trajectory(
        t,
        q,
        qd,
        qdd,
        robot,
        path=spray,
        options=options,
        scene=scene,
        source=str(traj_path),
        gun=gun,
    )


def main_check(args: Any) -> int:
    """``cli.py check``: print the report; 0 when safe, 1 when unsafe (InputError -> cli's 2)."""
    import robots

    robot = robots.load(args.robot)
    margin = getattr(args, "clearance_margin", None)
    report = check_file(
        args.trajectory,
        robot,
        getattr(args, "path", None),
        scene=getattr(args, "scene", None),
        options=None if margin is None else CheckOptions(clearance_margin=margin / 1000.0),
    )
    print(report.summary(revolute=list(robot.revolute)))
    return 0 if report.safe else 1

"""Plausibility warnings on a user's files: numbers that parse but look like a unit or key slip.

In: the ``Robot`` (its file's values and the keys it left to defaults) and the plan's strokes.
Out: one line per warning, printed on stderr by :func:`emit` and kept in ``report.json`` under
``warnings``.  A warning never changes the exit code: the plan is made as the files say.

What is refused instead (exit 2, elsewhere): a waypoint file whose coordinates all lie within
5 mm while the robot reaches metres (:func:`planner.path.waypoints.check_units`: a file in
metres read as mm), and a link length above 20 m (``robots.loader``: millimetres in a file in
metres).  The warnings here cover the softer cases:

- the path lies far beyond the robot's reach (a unit other than mm, or another frame);
- the robot reaches farther, or its tool, or its rail, is longer than any spray robot
  (lengths in cm or mm in a file in metres);
- a limit key was missing and its default used (named: which key, which default);
- a stroke's speed column varies: the timing stage sprays each stretch between stop corners at
  one speed, the lowest given on it (the user asked for more in places).
"""

from __future__ import annotations

import sys
from collections.abc import Iterable, Sequence
from typing import TextIO

import numpy as np

from planner.path.stroke import SprayPath
from planner.pipeline import reach_estimate
from robots.loader import DEFAULTED_LIMITS
from robots.model import Robot

# assumption: industrial spray arms reach 0.5 to 4 m; a reach above 5 m is a file in cm or mm.
MAX_PLAUSIBLE_REACH_M = 5.0
# assumption: a spray gun's TCP sits well within 1 m of the flange.
MAX_PLAUSIBLE_TOOL_M = 1.0
# assumption: spray-line rails are at most tens of metres long; 100 m is a file in cm or mm.
MAX_PLAUSIBLE_RAIL_M = 100.0
# assumption: a path point beyond 5 x the robot's reach is no placement slip but a unit or frame
# error (cm read as mm puts it 10 x farther; a slip a few metres off is reported by the planner
# as out of reach anyway).
PATH_REACH_FACTOR = 5.0

_UNITS = {"velocity": "rad/s", "acceleration": "rad/s^2", "jerk": "rad/s^3"}


def robot_warnings(robot: Robot) -> list[str]:
    """Warnings on a robot file: lengths that look like cm or mm, limits left to defaults."""
    src = robot.source or robot.name
    out = []
    reach = reach_estimate(robot)
    if reach > MAX_PLAUSIBLE_REACH_M:
        out.append(
            f"{src}: the robot reaches {reach:.3g} m from its mount (more than "
            f"{MAX_PLAUSIBLE_REACH_M:g} m): lengths look like cm or mm; robot files are in metres"
        )
    tool = float(np.linalg.norm(robot.tool[:3, 3]))
    if tool > MAX_PLAUSIBLE_TOOL_M:
        out.append(
            f"{src}: [tool] xyz puts the TCP {tool:.3g} m from the flange (more than "
            f"{MAX_PLAUSIBLE_TOOL_M:g} m): looks like millimetres; robot files are in metres"
        )
    if robot.rail is not None and robot.rail.upper - robot.rail.lower > MAX_PLAUSIBLE_RAIL_M:
        out.append(
            f"{src}: [rail] lower..upper spans {robot.rail.upper - robot.rail.lower:.4g} m (more "
            f"than {MAX_PLAUSIBLE_RAIL_M:g} m): looks like millimetres; robot files are in metres"
        )
    for key in robot.defaulted_keys:
        default = DEFAULTED_LIMITS.get(key)
        value = f"{default:g} {_UNITS.get(key, '')}".strip() if default is not None else "a default"
        out.append(
            f"{src}: no '{key}' key: every arm joint's {key} limit defaults to {value} "
            f"(robots/loader.py); give the arm's datasheet values (docs/robot-toml.md)"
        )
    return out


def path_warnings(strokes: Sequence[np.ndarray], robot: Robot) -> list[str]:
    """Warnings on a path ((N_i, 3) TCP points per stroke, m, world frame): a point far beyond
    the robot's reach from its mount (from the nearest mount position along a rail)."""
    pts = [np.asarray(p, float) for p in strokes if np.size(p)]
    if not pts:
        return []
    p = np.concatenate(pts)
    p = p[np.isfinite(p).all(axis=1)]
    if p.size == 0:
        return []
    reach = reach_estimate(robot)
    dist = _distance_from_mount(robot, p)
    far = int(np.argmax(dist))
    if dist[far] <= PATH_REACH_FACTOR * reach:
        return []
    return [
        f"the path has a point {dist[far] * 1e3:.0f} mm from the robot's mount, more than "
        f"{PATH_REACH_FACTOR:g} x its reach ({reach * 1e3:.0f} mm): are the waypoints in mm and "
        f"in the robot's world frame (docs/waypoint-csv.md, docs/conventions.md)?"
    ]


def speed_warnings(path: SprayPath) -> list[str]:
    """Warnings on strokes whose own speeds (a CSV ``speed`` column) vary: the timing stage
    (``planner.pipeline._stroke_speed``) sprays each stretch between stop corners at the lowest
    speed given on it, so the faster speeds asked for are not met (nor reported as missed)."""
    out = []
    for k, st in enumerate(path.strokes, start=1):
        if st.speed is None:
            continue
        lo, hi = float(np.min(st.speed)) * 1e3, float(np.max(st.speed)) * 1e3
        if hi > lo * (1.0 + 1e-9):
            where = f"{st.source}: " if st.source else ""
            out.append(
                f"{where}the speed column varies along stroke {k} ({lo:.6g} to {hi:.6g} mm/s): "
                f'each stretch of a stroke between stop corners (corner_rule = "stop") is sprayed '
                f"at one speed, the lowest given on it ({lo:.6g} mm/s on a stroke without stops)"
            )
    return out


def input_warnings(robot: Robot, path: SprayPath) -> list[str]:
    """The robot file's and the path's warnings, before planning (which may refuse the path)."""
    points = [st.points for st in path.strokes]
    return robot_warnings(robot) + path_warnings(points, robot) + speed_warnings(path)


def plan_warnings(plan) -> list[str]:
    """The robot's and the path's warnings of a plan (its strokes as sampled)."""
    strokes = [sp_.sampled.points for sp_ in plan.strokes]
    return robot_warnings(plan.robot) + path_warnings(strokes, plan.robot)


def emit(warnings: Iterable[str], stream: TextIO | None = None) -> list[str]:
    """Print every warning as one line ``warning: ...`` on ``stream`` (default stderr); the
    warnings as a list."""
    out = list(warnings)
    stream = sys.stderr if stream is None else stream
    for w in out:
        print(f"warning: {w}", file=stream)
    return out


def _distance_from_mount(robot: Robot, p: np.ndarray) -> np.ndarray:
    """(N,) distance [m] of points (N, 3) from the mount, or from the segment the mount travels
    along the rail."""
    if robot.rail is None:
        return np.linalg.norm(p - robot.mount[:3, 3], axis=1)
    a = robot.base_pose(robot.rail.lower)[:3, 3]
    b = robot.base_pose(robot.rail.upper)[:3, 3]
    ab = b - a
    u = np.clip((p - a) @ ab / max(float(ab @ ab), 1e-300), 0.0, 1.0)
    return np.linalg.norm(p - (a + u[:, None] * ab), axis=1)

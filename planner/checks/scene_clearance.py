"""Check: no collision with a job's scene, at every sample and between samples.

In: a job TOML with ``[[scene.box]]`` / ``[[scene.mesh]]``.  The scene is read and the trajectory
validated by the product's collision code (``scene_from_job``, ``Scene``, ``validate``), imported
only when asked: without it a note says the collisions were NOT checked.
"""

from __future__ import annotations

import importlib
import math
from pathlib import Path
from typing import Any

import numpy as np

from planner.checks.finding import Finding, count_status
from planner.checks.trajectory import Trajectory
from planner.checks.violation import Violation
from robots.errors import InputError
from robots.model import Robot

__all__ = ["SceneClearance", "check_scene"]

#: What the checker uses of the product's collision code (and the scene's clearance keys).
COLLISION_API = ("scene_from_job", "scene_clearance", "Scene", "validate")


def _collision_api() -> dict[str, Any]:
    """``scene_from_job``, ``Scene`` and ``validate`` by name (those the installation has).

    The one place that imports them (ImportError when a module is not installed).
    """
    reader = importlib.import_module("planner.io.scene")  # scene_from_job
    collision = importlib.import_module("planner.collision")  # Scene, validate
    owner = {
        "scene_from_job": reader,
        "scene_clearance": reader,
        "Scene": collision,
        "validate": collision,
    }
    return {n: getattr(owner[n], n) for n in COLLISION_API if hasattr(owner[n], n)}


class SceneClearance:
    """Collisions and uncertified clearance against the scene of a job file."""

    def run(self, traj: Trajectory) -> Finding:
        """The ``scene`` line and the smallest clearance (``not given`` without a scene)."""
        if traj.scene is None:
            return Finding(statuses={"scene": "not given"})
        if not (
            traj.time_ok
            and np.isfinite(traj.q).all()
            and np.isfinite(traj.qd).all()
            and np.isfinite(traj.qdd).all()
        ):
            return Finding(
                statuses={"scene": "NOT CHECKED"},
                notes=(
                    "collisions were NOT checked: the time column or joint values are unusable "
                    "(see the violations above)",
                ),
            )
        found, note, clearance, margin = check_scene(
            traj.robot,
            traj.t,
            traj.q,
            traj.qd,
            traj.qdd,
            traj.scene,
            traj.options.clearance_margin,
        )
        if note and clearance is None:
            return Finding(statuses={"scene": "NOT CHECKED"}, notes=(note,))
        status = count_status(len(found)) + (
            " (no obstacles in the scene)"
            if clearance == math.inf
            else f" (min clearance {clearance * 1e3:.4g} mm, margin {margin * 1e3:.4g} mm)"
        )
        notes = (note,) if note else ()
        return Finding(found, statuses={"scene": status}, notes=notes, min_clearance=clearance)


def check_scene(
    robot: Robot,
    t: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    scene: str | Path,
    margin: float | None = None,
) -> tuple[list[Violation], str | None, float | None, float | None]:
    """Collisions with a job's ``[scene]`` through :mod:`planner.io.scene` and :mod:`planner.collision`, if installed.

    Uses ``scene_from_job(path, robot)``, ``scene_clearance(path)`` (the job's clearance margin
    and rule), ``Scene(robot, obstacles)`` and ``validate(robot, t, q, scene, qd=, qdd=)``
    (every sample, plus its motion bound between samples).  ``margin`` (m) replaces the job's
    margin.  A collision-free clearance below the margin is a ``clearance`` violation under the
    rule ``"refuse"``, a warning note under ``"warn"``.  Returns (violations, note, min clearance
    m, margin m); the note says why nothing was checked (clearance None) or warns.
    """
    try:
        found = Path(scene).is_file()
    except (OSError, ValueError) as exc:  # e.g. a NUL in the name
        raise InputError(f"cannot read the scene job file: {exc}", source=str(scene)) from None
    if not found:
        raise InputError("scene job file not found", source=str(scene))
    try:
        api = _collision_api()
    except ImportError:
        return (
            [],
            (
                f"collisions with the scene {scene} were NOT checked: planner.io.scene or "
                "planner.collision is not available in this installation"
            ),
            None,
            None,
        )
    if len(api) < len(COLLISION_API):
        return (
            [],
            (
                f"collisions with the scene {scene} were NOT checked: planner.io.scene / "
                "planner.collision have no scene_from_job / scene_clearance / Scene / validate"
            ),
            None,
            None,
        )
    obstacles = api["scene_from_job"](scene, robot)
    job_margin, rule = api["scene_clearance"](scene)
    margin = job_margin if margin is None else float(margin)
    if not obstacles:
        return [], None, math.inf, margin  # nothing to hit
    val = api["validate"](
        robot, t, q, api["Scene"](robot, obstacles), margin=margin, qd=qd, qdd=qdd
    )
    found = _validation_violations(val)
    note = None
    if val.collision_free and val.below_margin:
        below = _below_margin(val)
        if rule == "warn":
            note = f"WARNING: {below.message} (the scene's clearance_rule is warn)"
        else:
            found.append(below)
    return found, note, float(val.min_clearance), margin


def _below_margin(val: Any) -> Violation:
    """The record of a collision-free clearance below the margin asked for."""
    pair = " - ".join(val.closest_pair) if val.closest_pair else "?"
    return Violation(
        float(val.closest_time),
        None,
        "clearance",
        float(val.min_clearance),
        float(val.margin),
        f"clearance {val.min_clearance * 1e3:.4g} mm of {pair} at t={val.closest_time:.6f} s is "
        f"below the clearance margin {val.margin * 1e3:.4g} mm",
        "scene",
    )


def _validation_violations(val: Any) -> list[Violation]:
    """Records of a ``Validation``: the first collision, uncertified intervals, else not free."""
    out: list[Violation] = []
    c = val.collision
    if c is not None:
        out.append(
            Violation(
                float(c.time),
                None,
                "collision",
                -float(c.depth),
                0.0,
                f"collision {c.pair[0]} - {c.pair[1]} at t={c.time:.6f} s, depth "
                f"{c.depth * 1e3:.4g} mm",
                "scene",
            )
        )
    for a, b in val.uncertified:
        out.append(
            Violation(
                float(a),
                None,
                "collision",
                float("nan"),
                0.0,
                f"clearance not certified from t={a:.6f} s to {b:.6f} s (the motion "
                "bound could not exclude a contact between the samples)",
                "scene",
                None,
                float(b),
            )
        )
    if not out and not val.collision_free:
        out.append(
            Violation(
                float(val.closest_time),
                None,
                "collision",
                float(val.min_clearance),
                0.0,
                f"not collision free (closest {val.closest_pair} at t={val.closest_time:.6f} s)",
                "scene",
            )
        )
    return out

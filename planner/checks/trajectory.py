"""The trajectory under check: its arrays, the robot, the options, and what it is checked against.

In: array-likes (t, q, qd, qdd), a :class:`~robots.model.Robot`, options, an optional waypoint path
and scene.  Out: one frozen :class:`Trajectory` that every check reads (and the time grid's
derived facts: finite stamps, strictly increasing, median step).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from planner.checks.options import CheckOptions, validated_options
from planner.checks.path_geometry import path_strokes
from robots.errors import InputError
from robots.model import Robot

__all__ = ["Trajectory", "checked_trajectory", "column_scale"]


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A sampled joint trajectory with everything the checks compare it with (SI).

    Attributes
    ----------
    t : np.ndarray
        (M,) sample times, s (may hold non-finite entries: the checks report them).
    q, qd, qdd : np.ndarray
        (M, dof) positions (rad; m), velocities (rad/s; m/s), accelerations (rad/s^2; m/s^2).
    robot : Robot
        Limits and forward kinematics.
    options : CheckOptions
        Tolerances (validated).
    strokes : list[np.ndarray] | None
        Waypoints (N, 3) per stroke, m, consecutive duplicates removed; None without a path.
    scene : str | Path | None
        A job TOML with a scene, or None.
    gun : np.ndarray | None
        (M,) bool: the gun on (the file's ``gun`` column), or None (a file without it): the
        path check takes only gun-on samples as on the path.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    robot: Robot
    options: CheckOptions
    strokes: list[np.ndarray] | None = None
    scene: str | Path | None = None
    gun: np.ndarray | None = None

    @property
    def names(self) -> list[str]:
        """Joint names, robot order."""
        return list(self.robot.joint_names)

    @cached_property
    def finite_t(self) -> np.ndarray:
        """(M,) bool: which times are finite."""
        return np.isfinite(self.t)

    @cached_property
    def stamps(self) -> np.ndarray:
        """(M,) the times with the non-finite ones as NaN, s (the time of each sample's record)."""
        return np.where(self.finite_t, self.t, np.nan)

    @cached_property
    def time_ok(self) -> bool:
        """True when every time is finite and the times strictly increase."""
        return bool(self.finite_t.all()) and not bool((np.diff(self.t) <= 0).any())

    @cached_property
    def step(self) -> float:
        """The median time step, s (NaN unless :attr:`time_ok`)."""
        return float(np.median(np.diff(self.t))) if self.time_ok else float("nan")

    @property
    def duration(self) -> float:
        """Last minus first time, s (NaN when either is not finite)."""
        t = self.t
        ok = self.time_ok or np.isfinite(t[[0, -1]]).all()
        return float(t[-1] - t[0]) if ok else float("nan")


def column_scale(a: np.ndarray) -> np.ndarray:
    """(dof,) ``1 + max |a|`` per column over the finite entries: the scale of its noise."""
    return 1.0 + np.nanmax(np.where(np.isfinite(a), np.abs(a), np.nan), axis=0, initial=0.0)


def checked_trajectory(
    t: Any,
    q: Any,
    qd: Any,
    qdd: Any,
    robot: Robot,
    *,
    path: Any = None,
    options: CheckOptions | None = None,
    scene: str | Path | None = None,
    gun: Any = None,
) -> Trajectory:
    """The :class:`Trajectory` of the arguments of :func:`planner.check.check_trajectory`.

    Raises
    ------
    InputError
        Not a Robot, bad options, arrays of the wrong shape or not numeric, a bad path.
    """
    if not isinstance(robot, Robot):
        raise InputError(f"expected a Robot, found {type(robot).__name__}", where="robot")
    opts = validated_options(options)
    t, q, qd, qdd = _as_samples(t, q, qd, qdd, robot.dof)
    return Trajectory(t, q, qd, qdd, robot, opts, path_strokes(path), scene, _gun(gun, t.size))


def _gun(gun: Any, m: int) -> np.ndarray | None:
    """The gun column as (M,) bool (on where != 0; a NaN counts as on), or None."""
    if gun is None:
        return None
    try:
        g = np.asarray(gun, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"expected a numeric gun column, found {exc}", where="gun") from None
    if g.shape != (m,):
        raise InputError(f"expected gun of shape ({m},), found {g.shape}", where="gun")
    return g != 0.0


def _as_samples(
    t: Any, q: Any, qd: Any, qdd: Any, dof: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    try:
        t = np.asarray(t, dtype=float)
        arrs = [np.asarray(a, dtype=float) for a in (q, qd, qdd)]
    except (TypeError, ValueError) as exc:
        raise InputError(f"expected numeric arrays, found {exc}", where="trajectory") from None
    if t.ndim != 1 or t.size < 2:
        raise InputError(f"expected t of shape (M,) with M >= 2, found shape {t.shape}", where="t")
    for name, a in zip(("q", "qd", "qdd"), arrs):
        if a.shape != (t.size, dof):
            raise InputError(
                f"expected {name} of shape ({t.size}, {dof}), found {a.shape}", where=name
            )
    return t, arrs[0], arrs[1], arrs[2]

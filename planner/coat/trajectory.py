"""The gun's motion: sampled TCP positions and spray axes, and when the gun is on.

The gun is on only while a stroke is sprayed (the plan's stroke time ranges), never on the
moves between strokes.  :meth:`SprayTrajectory.from_joints` turns a joint trajectory (a plan or
a simulated tracking run) into TCP poses with the robot's forward kinematics.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from robots.errors import InputError
from robots.model import Robot

__all__ = ["SprayTrajectory", "straight_stroke", "raster_trajectory"]


@dataclass(frozen=True)
class SprayTrajectory:
    """TCP samples and gun-on intervals (SI, world frame).

    Attributes
    ----------
    t : np.ndarray
        (M,) sample times, s, strictly increasing.
    position : np.ndarray
        (M, 3) TCP (gun) positions, m.
    axis : np.ndarray
        (M, 3) unit spray axes (TCP z, gun towards the part).
    x_axis : np.ndarray
        (M, 3) unit TCP x axes (the fan's major axis with ``fan = "tool_x"``).
    spans : tuple[tuple[float, float], ...]
        Gun-on intervals (t0, t1), s.
    """

    t: np.ndarray
    position: np.ndarray
    axis: np.ndarray
    x_axis: np.ndarray
    spans: tuple[tuple[float, float], ...]

    def __post_init__(self) -> None:
        t = np.asarray(self.t, float)
        m = t.shape[0] if t.ndim == 1 else -1
        if m < 2 or not np.all(np.diff(t) > 0.0) or not np.isfinite(t).all():
            raise InputError("expected at least 2 strictly increasing finite times", where="t")
        for key in ("position", "axis", "x_axis"):
            a = np.asarray(getattr(self, key), float)
            if a.shape != (m, 3) or not np.isfinite(a).all():
                raise InputError(f"expected finite ({m}, 3) {key}, found {a.shape}", where=key)
        for t0, t1 in self.spans:
            if not (np.isfinite(t0) and np.isfinite(t1) and t1 >= t0):
                raise InputError(f"expected spans t0 <= t1, found ({t0}, {t1})", where="spans")

    @classmethod
    def from_joints(
        cls,
        robot: Robot,
        t: np.ndarray,
        q: np.ndarray,
        spans: Sequence[tuple[float, float]],
    ) -> SprayTrajectory:
        """From joint samples (M, dof) (rad; rail m) at times ``t`` (s) via ``robot.fk``."""
        T = robot.fk(np.asarray(q, float))
        return cls(
            np.asarray(t, float),
            T[:, :3, 3],
            T[:, :3, 2],
            T[:, :3, 0],
            tuple((float(a), float(b)) for a, b in spans),
        )

    def spray_time(self) -> float:
        """Seconds of gun-on time inside [t[0], t[-1]] (overlapping spans counted once)."""
        lo, hi = float(self.t[0]), float(self.t[-1])
        iv = sorted((max(a, lo), min(b, hi)) for a, b in self.spans if min(b, hi) > max(a, lo))
        total, end = 0.0, -np.inf
        for a, b in iv:
            a = max(a, end)
            if b > a:
                total += b - a
                end = b
        return total


def straight_stroke(
    start: np.ndarray,
    direction: np.ndarray,
    axis: np.ndarray,
    length: float,
    speed: float,
    rate: float = 250.0,
) -> SprayTrajectory:
    """A straight stroke at constant ``speed`` (m/s), gun on throughout, sampled at ``rate`` (Hz).

    ``start`` (m), ``direction`` of travel and spray ``axis`` (unit, perpendicular), ``length`` m.
    The TCP x axis is the direction of travel.
    """
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    z = np.asarray(axis, float) / np.linalg.norm(axis)
    duration = length / speed
    n = max(2, int(np.ceil(duration * rate)) + 1)
    t = np.linspace(0.0, duration, n)
    pos = np.asarray(start, float) + (speed * t)[:, None] * d
    return SprayTrajectory(t, pos, np.tile(z, (n, 1)), np.tile(d, (n, 1)), ((0.0, duration),))


def raster_trajectory(
    centre: np.ndarray,
    length: float,
    pitch: float,
    passes: int,
    standoff: float,
    speed: float,
    rate: float = 250.0,
    turn: float = 0.5,
) -> SprayTrajectory:
    """A zig-zag raster over the plane z = centre[2]: ``passes`` straight passes along world x,
    ``length`` m long, ``pitch`` m apart in y, centred on ``centre`` (m), the gun ``standoff`` m
    above the plane spraying straight down at ``speed`` m/s, sampled at ``rate`` Hz; the gun is
    off during the ``turn`` s step between passes (a straight move to the next pass's start)."""
    c = np.asarray(centre, float)
    n_step = max(2, int(np.ceil(length / speed * rate)) + 1)
    n_turn = max(2, int(np.ceil(turn * rate)) + 1)
    ts, ps, spans, t = [], [], [], 0.0
    for k in range(passes):
        y = c[1] + (k - 0.5 * (passes - 1)) * pitch
        x0, x1 = (c[0] - 0.5 * length, c[0] + 0.5 * length)[:: 1 if k % 2 == 0 else -1]
        tt = t + np.linspace(0.0, length / speed, n_step)
        ps.append(np.column_stack([np.linspace(x0, x1, n_step), np.full(n_step, y)]))
        ts.append(tt)
        spans.append((tt[0], tt[-1]))
        t = tt[-1]
        if k + 1 < passes:
            tm = t + np.linspace(0.0, turn, n_turn)[1:-1]
            ps.append(np.column_stack([np.full(tm.size, x1), y + pitch * (tm - t) / turn]))
            ts.append(tm)
            t += turn
    xy = np.concatenate(ps)
    pos = np.column_stack([xy, np.full(xy.shape[0], c[2] + standoff)])
    m = pos.shape[0]
    return SprayTrajectory(
        np.concatenate(ts),
        pos,
        np.tile([0.0, 0.0, -1.0], (m, 1)),
        np.tile([1.0, 0.0, 0.0], (m, 1)),
        tuple(spans),
    )

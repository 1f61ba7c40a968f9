"""Seed 001's two 2-second high-speed task trajectories (Sec. 5.2) for ``spray6``, in simulation.

In: a robot without redundancy and a sample rate [Hz].  Out: the back-and-forth line and the
circle as joint references ``(t, q, qd, qdd)`` (s; rad, rad/s, rad/s^2), and their geometry
(:data:`SEED001_LINE`, :data:`SEED001_CIRCLE_CENTER`, ... in m).
"""

from __future__ import annotations

import math
from typing import Final

import numpy as np
from numpy.typing import NDArray

from planner.sim.rates import DUAL_LOOP_RATE_HZ
from robots.errors import InfeasibleError, InputError
from robots.model import Robot

FloatArray = NDArray[np.float64]

# --- seed 001 task trajectories on spray6 (Sec. 5.2: two 2-second high-speed trajectories) ---------
SEED001_DURATION_S: Final[float] = 2.0  # seed 001 Sec. 5.2: "Both ... took only 2 s to complete"
# assumption: the back-and-forth line, 0.335 m long, sloping down 0.1 m, out in 1 s and back in 1 s
# (peak TCP speed 1.875 * 0.335 m / 1 s = 0.63 m/s); joints 1-4 all move, as in seed 001 Fig. 12.
SEED001_LINE: Final[tuple[tuple[float, float, float], tuple[float, float, float]]] = (
    (0.45, 0.00, 0.25),
    (0.20, -0.20, 0.15),
)
# assumption: the circle, radius 0.10 m about (0.30, -0.15, 0.20) m, one turn in 2 s
# (peak TCP speed 1.875 * 2 pi * 0.1 m / 2 s = 0.59 m/s).
SEED001_CIRCLE_CENTER: Final[tuple[float, float, float]] = (0.30, -0.15, 0.20)
SEED001_CIRCLE_RADIUS: Final[float] = 0.10
# assumption: the spray gun points straight down (world -z) along both paths.
SEED001_TOOL_ROTATION: Final[FloatArray] = np.diag([1.0, -1.0, -1.0])


def _min_jerk(s: FloatArray) -> FloatArray:
    """Quintic rest-to-rest time law ``10 s^3 - 15 s^4 + 6 s^5`` on ``[0, 1]``."""
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10.0 - 15.0 * s + 6.0 * s**2)


def _joint_path(
    robot: Robot, t: FloatArray, p: FloatArray, rot: FloatArray, name: str
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """IK of TCP positions ``p`` (M, 3) with fixed orientation on one branch; rates by differences."""
    poses = np.broadcast_to(np.eye(4), (p.shape[0], 4, 4)).copy()
    poses[:, :3, :3] = rot
    poses[:, :3, 3] = p
    sols = robot.ik_all(poses, None)  # (M, branches, dof); NaN rows outside the limits
    valid = ~np.isnan(sols).any(axis=2)
    order = []
    for b in np.flatnonzero(valid.all(axis=0)):
        # the most dexterous branch at the start: largest smallest singular value of J
        order.append(
            (-float(np.linalg.svd(robot.jacobian(sols[0, b]), compute_uv=False).min()), int(b))
        )
    h = float(t[1] - t[0])
    for _, b in sorted(order):
        q = sols[:, b, :].copy()
        q[:, robot.revolute] = np.unwrap(q[:, robot.revolute], axis=0)
        if not robot.within_limits(q).all():
            continue
        if np.max(np.abs(np.diff(q, axis=0))) > 0.05:  # a branch flip, not a motion
            continue
        qd = np.gradient(q, h, axis=0, edge_order=2)
        qdd = np.gradient(qd, h, axis=0, edge_order=2)
        return t, q, qd, qdd
    raise InfeasibleError(
        f"seed 001 {name} trajectory: no IK branch of robot {robot.name!r} stays continuous "
        "and within its limits along the whole path"
    )


def seed001_trajectories(
    robot: Robot, rate_hz: float = DUAL_LOOP_RATE_HZ
) -> dict[str, tuple[FloatArray, FloatArray, FloatArray, FloatArray]]:
    """Seed 001's two 2-second high-speed task trajectories (Sec. 5.2), in simulation.

    ``"line"``: back and forth along :data:`SEED001_LINE` (1 s out, 1 s back); ``"circle"``: one
    turn of :data:`SEED001_CIRCLE_RADIUS` about :data:`SEED001_CIRCLE_CENTER`.  Both with the gun
    pointing down, a quintic rest-to-rest time law per leg, closed-form IK
    (``robot.ik_all(T, None)``) on one branch held along the path (the most dexterous one at the
    start that stays continuous), rates and accelerations by second-order central differences.
    Sizes and placement are assumptions (the seed shows them only in Figs. 12-13) chosen inside the
    reach of ``spray6``.

    Parameters
    ----------
    robot
        A robot without redundancy (``spray6``).
    rate_hz
        Sample rate, Hz (default :data:`~planner.sim.rates.DUAL_LOOP_RATE_HZ`).

    Returns
    -------
    dict
        ``{"line": (t, q, qd, qdd), "circle": (t, q, qd, qdd)}``, ``t`` (M,) s, the rest (M, dof).

    Raises
    ------
    InputError
        A robot with redundancy, a bad rate.
    InfeasibleError
        The paths leave the robot's reach or limits.
    """
    if not isinstance(robot, Robot):
        raise InputError(f"expected a robots.Robot, found {type(robot).__name__}", where="robot")
    if robot.redundancy is not None:
        raise InputError(
            f"expected a robot without redundancy (spray6), found {robot.name!r} "
            f"({robot.redundancy})",
            where="robot",
        )
    rate = float(rate_hz)
    if not math.isfinite(rate) or rate <= 0.0:
        raise InputError(
            f"expected a finite positive rate in Hz, found {rate_hz!r}", where="rate_hz"
        )
    dur = SEED001_DURATION_S
    n = int(round(dur * rate)) + 1
    t = np.linspace(0.0, dur, n)
    a, b = np.array(SEED001_LINE[0]), np.array(SEED001_LINE[1])
    half = 0.5 * dur
    s = np.where(t <= half, _min_jerk(t / half), 1.0 - _min_jerk((t - half) / half))
    line = a + s[:, None] * (b - a)
    phi = 2.0 * np.pi * _min_jerk(t / dur)
    c = np.array(SEED001_CIRCLE_CENTER)
    circle = c + SEED001_CIRCLE_RADIUS * np.stack(
        [np.cos(phi), np.sin(phi), np.zeros_like(phi)], axis=1
    )
    return {
        "line": _joint_path(robot, t, line, SEED001_TOOL_ROTATION, "line"),
        "circle": _joint_path(robot, t, circle, SEED001_TOOL_ROTATION, "circle"),
    }

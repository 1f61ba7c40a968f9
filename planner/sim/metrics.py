"""What a verification run measured: TCP and joint errors, torque saturation, divergence.

In: the ``Robot``, the closed-loop :class:`~planner.sim.controllers.Tracking` and its reference
(rad, rail m).  Out: JSON-ready metrics in mm, deg and mm/s as their keys say, the TCP error
(m), the share of samples at a torque limit, or an ``InfeasibleError`` for a diverged loop.
"""

from __future__ import annotations

from typing import Any, Final

import numpy as np
from numpy.typing import NDArray

from planner.sim.controllers import Tracking
from planner.sim.robot_model import torque_limit
from robots.display import format_joint_change
from robots.errors import InfeasibleError
from robots.model import Robot

FloatArray = NDArray[np.float64]

# assumption: a joint error above 1 rad (1 m on a rail) is a diverged loop, not a tracking result.
DIVERGED_JOINT_ERROR: Final[float] = 1.0


def check_divergence(
    robot: Robot, run: Tracking, controller: str, plant_kind: str, rate: float
) -> None:
    """Raise ``InfeasibleError`` if a joint left the reference by more than ``DIVERGED_JOINT_ERROR``."""
    worst = np.max(np.abs(run.error), axis=0)
    if np.any(worst > DIVERGED_JOINT_ERROR):
        j = int(np.argmax(worst))
        raise InfeasibleError(
            f"closed loop diverged: {controller} on the {plant_kind} plant at {rate:g} Hz "
            f"left "
            f"joint {robot.joint_names[j]} {format_joint_change(robot, j, worst[j])} "
            "off the reference"
        )


def tracking_metrics(
    robot: Robot, run: Tracking, q_ref: FloatArray, mask: FloatArray
) -> tuple[dict[str, Any], FloatArray]:
    """TCP and joint error metrics (mm, deg, mm/s) of a run against its reference.

    Returns the metrics and the TCP position error ``fk(q_true) - fk(q_ref)``, m, ``(M, 3)``;
    ``mask`` selects the samples of the speed error (the spraying spans).
    """
    from planner.sim.tcp_positions import tcp_positions  # here: numba only where it is used

    t = run.t
    p_ref = tcp_positions(robot, q_ref)  # robot.fk's translation, compiled
    p_meas = tcp_positions(robot, run.q_true)
    err = p_meas - p_ref
    dist = np.linalg.norm(err, axis=1)
    rev = robot.revolute
    scale = np.where(rev, 180.0 / np.pi, 1e3)
    jerr = np.abs(run.q_true - q_ref) * scale
    # TCP speed by central differences of the positions (both treated alike)
    v_ref = np.linalg.norm(np.gradient(p_ref, t, axis=0), axis=1)
    v_meas = np.linalg.norm(np.gradient(p_meas, t, axis=0), axis=1)
    dv = (v_meas - v_ref)[mask]
    metrics = {
        "max_abs_error_mm": {
            ax: float(1e3 * np.max(np.abs(err[:, i]))) for i, ax in enumerate("xyz")
        },
        # the same over the spraying spans only (the path, where seed 000 Table 8 measures it;
        # the moves between strokes run at the joints' acceleration limits with the gun off)
        "max_abs_error_strokes_mm": {
            ax: float(1e3 * np.max(np.abs(err[mask, i]))) for i, ax in enumerate("xyz")
        },
        "mean_tcp_error_mm": float(1e3 * dist.mean()),
        "max_tcp_error_mm": float(1e3 * dist.max()),
        "max_joint_error_deg": [float(x) for x in jerr.max(axis=0)],
        "mean_joint_error_deg": [float(x) for x in jerr.mean(axis=0)],
        "joint_error_units": ["deg" if r else "mm" for r in rev],
        "mean_speed_error_mm_s": float(1e3 * np.mean(np.abs(dv))),
        "mean_signed_speed_error_mm_s": float(1e3 * np.mean(dv)),
    }
    return metrics, err


def torque_saturation(robot: Robot, run: Tracking) -> tuple[float, str | None]:
    """Share of the samples with a joint at its torque limit (rigid plant), and a warning if any."""
    at_limit = np.abs(run.u_applied) >= (1.0 - 1e-9) * torque_limit(robot)
    saturated = float(np.mean(np.any(at_limit, axis=1)))
    if saturated > 0.0:
        names = [robot.joint_names[j] for j in np.flatnonzero(at_limit.any(axis=0))]
        return saturated, (
            f"torque limit reached in {100 * saturated:.1f} % of the samples (joints "
            f"{', '.join(names)}): the reference asks more than the actuators give"
        )
    return saturated, None

"""``trajectory.yaml``: the plan as a ROS 2 ``trajectory_msgs/msg/JointTrajectory`` message.

The YAML mirrors the message's fields exactly (``header.stamp.sec`` / ``nanosec``,
``header.frame_id``, ``joint_names``, ``points[]`` with ``positions``, ``velocities``,
``accelerations``, ``effort`` and ``time_from_start.sec`` / ``nanosec``), so a ROS 2 node loads it
as it is: ``rosidl_runtime_py.set_message_fields(JointTrajectory(), yaml.safe_load(text))``.
Every number of a float64 field is written with a decimal point (``1.0e-05``, never ``1e-05``,
which YAML 1.1 reads as a string, nor ``0``, which rclpy refuses for a float field).  Joint values
are the controller's (``robots.joint_convention``), names those of the robot file.
"""

from __future__ import annotations

import json
import math

import numpy as np

from planner.io.trajio import OutputDir
from planner.pipeline import Plan

#: ``header.frame_id`` of the message.  assumption: empty, as ROS 2 trajectory controllers ignore
#: it (the joint values need no frame).
FRAME_ID = ""


def yaml_float(x: float) -> str:
    """A finite float as a YAML 1.1 float literal (a '.' in the mantissa, a signed exponent)."""
    text = repr(float(x))
    mantissa, e, exponent = text.partition("e")
    if "." not in mantissa:
        mantissa += ".0"
    return mantissa + (e + exponent if e else "")


def duration(t: float) -> tuple[int, int]:
    """``builtin_interfaces/Duration`` of ``t`` >= 0 s: (sec, nanosec), nanosec < 10^9."""
    sec = math.floor(t)
    nanosec = round((t - sec) * 1e9)
    if nanosec >= 1_000_000_000:  # rounding up to the next second
        sec, nanosec = sec + 1, nanosec - 1_000_000_000
    return int(sec), int(nanosec)


def _floats(values: np.ndarray) -> str:
    return "[" + ", ".join(yaml_float(v) for v in values) + "]"


def joint_trajectory_yaml(
    names: list[str], t: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
) -> str:
    """The YAML text of a JointTrajectory: one point per sample (t s; q rad or m; rates per s)."""
    lines = [
        "# sprayplan trajectory as trajectory_msgs/msg/JointTrajectory (positions rad or m,",
        "# velocities per s, accelerations per s^2, time_from_start from the first sample)",
        "header:",
        "  stamp: {sec: 0, nanosec: 0}",
        f"  frame_id: {json.dumps(FRAME_ID)}",
        "joint_names: [" + ", ".join(json.dumps(n) for n in names) + "]",
        "points:",
    ]
    t0 = float(t[0])
    for k in range(t.size):  # one text line per sample; the file is written once per plan
        sec, nanosec = duration(float(t[k]) - t0)
        lines.append(
            f"- {{positions: {_floats(q[k])}, velocities: {_floats(qd[k])}, "
            f"accelerations: {_floats(qdd[k])}, effort: [], "
            f"time_from_start: {{sec: {sec}, nanosec: {nanosec}}}}}"
        )
    return "\n".join(lines) + "\n"


class Ros2TrajectoryWriter:
    """``trajectory.yaml`` (with ``plan --format ros2``): the ROS 2 JointTrajectory of the plan."""

    plot, needs_trajectory = False, True
    #: Written only when this format is asked for (``plan --format ros2``).
    format = "ros2"

    def write(self, out: OutputDir, plan: Plan) -> None:
        q, qd, qdd = plan.robot.joint_convention.trajectory_to_controller(plan.q, plan.qd, plan.qdd)
        text = joint_trajectory_yaml(list(plan.robot.joint_names), plan.t, q, qd, qdd)
        out.write_text("trajectory.yaml", text)

"""Units of the joint quantities: the derivative order of each, and their SI unit names."""

from __future__ import annotations

from robots.model import Robot

__all__ = ["DERIVATIVE_ORDER", "joint_units"]

#: Time derivative of q that each limited quantity is (0 position ... 3 jerk).
DERIVATIVE_ORDER = {"position": 0, "velocity": 1, "acceleration": 2, "jerk": 3}


def joint_units(robot: Robot, k: int) -> list[str]:
    """SI unit of the ``k``-th time derivative of each joint (``rad/s^2``, ``m/s`` ...)."""
    base = ["rad" if r else "m" for r in robot.revolute]
    return [u if k == 0 else u + ("/s" if k == 1 else f"/s^{k}") for u in base]

"""Joint and redundancy values as a user sees them: degrees and millimetres, wrapped like the limits.

SI inside (rad, m); at every edge (messages, the command line, report.json, plots) a revolute
joint is shown in degrees in the 360 deg window of its own limit range, a prismatic joint (the
rail) in mm, and the arm angle in degrees wrapped to (-180, 180].
"""

from __future__ import annotations

import numpy as np

from robots.transforms import wrap_angle

_TWO_PI = 2.0 * np.pi


def joint_in_window(value: float, lower: float, upper: float) -> float:
    """A revolute joint value (rad) shifted by whole turns the way its limits [lower, upper] read.

    Inside the range (after some 2 pi shift) it is shown there (itself if already inside);
    otherwise the shift that puts it nearest to the range (ties: the smaller shift).
    """
    v = float(value)
    if not np.isfinite(v):
        return v
    best, key = v, None
    for k in sorted(range(-4, 5), key=abs):  # ranges within [-4 pi, 4 pi] need |k| <= 4
        c = v + _TWO_PI * k
        dist = max(lower - c, c - upper, 0.0)
        if key is None or dist < key:
            best, key = c, dist
    return best


def joint_value(robot, j: int, value: float) -> float:
    """Joint ``j``'s value (rad or m, the family's) in display units, as the controller counts it
    (``Robot.joint_convention``): degrees in its limit window, or mm."""
    sign, offset = robot.joint_convention.signs[j], robot.joint_convention.offsets[j]
    shown = sign * (float(value) + offset)
    if robot.revolute[j]:
        lo, hi = sorted((sign * (robot.lower[j] + offset), sign * (robot.upper[j] + offset)))
        return float(np.degrees(joint_in_window(shown, lo, hi)))
    return shown * 1000.0


def format_joint(robot, j: int, value: float) -> str:
    """``"203.6 deg"`` or ``"120.0 mm"``: joint ``j``'s value (rad or m) as a user sees it."""
    unit = "deg" if robot.revolute[j] else "mm"
    return f"{joint_value(robot, j, value):.1f} {unit}"


def format_joint_change(robot, j: int, delta: float) -> str:
    """A change of joint ``j`` (rad or m) in deg or mm (not wrapped: a jump is a jump), with the
    controller's sign."""
    delta = robot.joint_convention.signs[j] * delta
    if robot.revolute[j]:
        return f"{np.degrees(delta):.1f} deg"
    return f"{delta * 1000:.1f} mm"


def redundancy_unit(robot) -> str | None:
    """``"deg"`` (arm angle), ``"mm"`` (rail) or ``None`` (no redundancy)."""
    if robot.redundancy is None:
        return None
    return "deg" if robot.redundancy == "arm_angle" else "mm"


def redundancy_values(robot, r: np.ndarray) -> np.ndarray:
    """Redundancy values (rad or m) in display units: arm angle deg in (-180, 180], rail mm."""
    r = np.asarray(r, dtype=float)
    if robot.redundancy == "arm_angle":
        return np.degrees(wrap_angle(r))
    return r * 1000.0


def format_redundancy(robot, r: float) -> str:
    """``"arm_angle = -35.2 deg"`` or ``"rail = 120.0 mm"``."""
    value = float(redundancy_values(robot, np.asarray(r)))
    return f"{robot.redundancy} = {value:.1f} {redundancy_unit(robot)}"

"""Seed 000 Table 7 patterns: the rectangle and the circle.

Our choice for the seed's Table 7 rectangle and circle (the seed gives only start points and
sizes): both lie on a panel inclined at 45 deg that faces the robot (plane normal (1, 0, 1)/sqrt 2),
sprayed perpendicularly, i.e. spray axis (-1, 0, -1)/sqrt 2.  A horizontal panel sprayed straight
down puts the far corners of both paths out of comfortable reach (wrist 1.20 m and 1.23 m from
the shoulder); the inclined panel keeps the rectangle within 1.04-1.07 m and the circle within
0.73-0.89 m.

In: start point, sizes (m), directions, speed (m/s).  Out: a one-stroke
:class:`~planner.path.stroke.SprayPath`, checked against the comfortable reach.
"""

from __future__ import annotations

import math

import numpy as np

from planner.path.patterns.arguments import orthogonal, positive, speed_arg, vec3
from planner.path.patterns.reach import check_reach
from planner.path.stroke import SprayPath, make_stroke

__all__ = ["rectangle", "circle"]

_S2 = 1.0 / math.sqrt(2.0)

# assumption: spacing of generated points along curved patterns (the spline makes it exact).
_CIRCLE_STEP = 0.002


def rectangle(
    start: object = (-0.900, 0.250, -1.700),
    width: float = 0.5,
    height: float = 0.5,
    u: object = (0.0, -1.0, 0.0),
    v: object = (-_S2, 0.0, _S2),
    axis: object = (-_S2, 0.0, -_S2),
    *,
    speed: float | None = None,
    check: bool = True,
) -> SprayPath:
    """Seed 000 Table 7 rectangle: one closed stroke through four corners, start = end.

    Parameters
    ----------
    start
        First corner, m.  Default: seed 000 Table 7 "starting coordinates" [-900, 250, -1700] mm.
    width, height
        Side lengths along ``u`` and ``v``, m.  Default: seed 000 Table 7 "rectangular length
        500 mm"; # assumption: the rectangle is a 500 x 500 mm square (one length is given).
    u, v
        Perpendicular in-plane directions of the first and second side (normalised).
        # assumption: the 45-deg panel of the module docstring (u = -y, v = (-1, 0, 1)/sqrt 2).
    axis
        Spray axis at every point (normalised).  # assumption: perpendicular into that panel.
    speed
        TCP speed, m/s, or None for the job default.
    check
        Check the comfortable reach (:func:`check_reach`); raise InfeasibleError if violated.

    Returns
    -------
    SprayPath
        Named ``"rectangle"``; corners start, start + W u, start + W u + H v, start + H v, start.
    """
    p0 = vec3(start, "start")
    uu, vv = vec3(u, "u", unit=True), vec3(v, "v", unit=True)
    orthogonal(uu, vv, "u", "v")
    ax = vec3(axis, "axis", unit=True)
    w, h = positive(width, "width"), positive(height, "height")
    pts = np.array([p0, p0 + w * uu, p0 + w * uu + h * vv, p0 + h * vv, p0])
    sp = speed_arg(speed)
    path = SprayPath((make_stroke(pts, ax, speed=sp, source="rectangle"),), name="rectangle")
    if check:
        check_reach(path)
    return path


def circle(
    start: object = (-0.750, -0.400, -1.400),
    radius: float = 0.4,
    center_dir: object = (0.0, 1.0, 0.0),
    normal: object = (_S2, 0.0, _S2),
    axis: object = (-_S2, 0.0, -_S2),
    *,
    speed: float | None = None,
    step: float = _CIRCLE_STEP,
    check: bool = True,
) -> SprayPath:
    """Seed 000 Table 7 circle: one closed stroke starting and ending at ``start``.

    Parameters
    ----------
    start
        Start (= end) point on the circle, m.  Default: seed 000 Table 7 [-750, -400, -1400] mm.
    radius
        m.  Default: seed 000 Table 7 "circular radius 400 mm".
    center_dir
        Direction from ``start`` to the centre (normalised; perpendicular to ``normal``).
        # assumption: +y, so the circle spans y in [-0.4, 0.4] m around the robot's x-z plane.
    normal
        Plane normal (normalised); the stroke runs counter-clockwise about it.
        # assumption: the 45-deg panel of the module docstring.
    axis
        Spray axis (normalised).  # assumption: perpendicular into the panel (= -normal).
    speed
        TCP speed, m/s, or None for the job default.
    step
        Chord between generated points, m (the resampling spline then reproduces the circle to
        ~(step^4 / radius^3) / 384, 1e-13 m at the default).
    check
        Check the comfortable reach.

    Returns
    -------
    SprayPath
        Named ``"circle"``.
    """
    p0 = vec3(start, "start")
    cd = vec3(center_dir, "center_dir", unit=True)
    nn = vec3(normal, "normal", unit=True)
    orthogonal(nn, cd, "normal", "center_dir")
    ax = vec3(axis, "axis", unit=True)
    r = positive(radius, "radius")
    step = positive(step, "step")
    centre = p0 + r * cd
    e1 = -cd
    e2 = np.cross(nn, e1)
    n = max(64, int(math.ceil(2.0 * math.pi * r / step)))  # assumption: never fewer than 64 points
    phi = np.linspace(0.0, 2.0 * math.pi, n + 1)
    pts = centre + r * (np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2)
    pts[-1] = p0  # why: exact closure at the seed's start point
    pts[0] = p0
    path = SprayPath(
        (make_stroke(pts, ax, speed=speed_arg(speed), source="circle"),), name="circle"
    )
    if check:
        check_reach(path)
    return path

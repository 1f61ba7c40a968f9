"""Zig-zag raster passes over a plane rectangle.

In: the rectangle (corner, in-plane directions, sizes, m), pass spacing, standoff and overrun (m),
speed (m/s).  Out: a :class:`~planner.path.stroke.SprayPath` of one straight stroke per pass.
"""

from __future__ import annotations

import math

import numpy as np

from planner.path.patterns.arguments import orthogonal, positive, speed_arg, vec3
from planner.path.stroke import SprayPath, Stroke, make_stroke

__all__ = ["pass_offsets", "raster_plane"]


def pass_offsets(lo: float, hi: float, spacing: float) -> np.ndarray:
    """Pass positions at exactly ``spacing`` covering [lo, hi], centred (the band is symmetric)."""
    n = int(math.floor((hi - lo) / spacing + 1e-9)) + 1
    return lo + 0.5 * ((hi - lo) - (n - 1) * spacing) + spacing * np.arange(n)


def raster_plane(
    origin: object,
    u: object,
    v: object,
    length_u: float,
    length_v: float,
    spacing: float,
    standoff: float,
    *,
    overrun: float = 0.0,
    speed: float | None = None,
    name: str = "raster_plane",
) -> SprayPath:
    """Zig-zag passes over a plane rectangle.

    Parameters
    ----------
    origin
        Corner of the rectangle on the surface, m.
    u, v
        Perpendicular in-plane directions (normalised): passes run along ``u`` and step along ``v``.
    length_u, length_v
        Rectangle size along ``u`` and ``v``, m.
    spacing
        Distance between passes along ``v``, m.  Passes are exactly ``spacing`` apart and centred
        in ``length_v`` (floor(length_v / spacing) + 1 passes).
    standoff
        Gun distance from the plane, m, on the side of n = u x v.  Spray axis = -n.
    overrun
        Extension of every pass beyond the rectangle at both ends, m (start/stop off the part).
    speed
        TCP speed, m/s, or None for the job default.
    name
        Name of the path.

    Returns
    -------
    SprayPath
        One straight stroke per pass, alternate passes reversed.
    """
    o = vec3(origin, "origin")
    uu, vv = vec3(u, "u", unit=True), vec3(v, "v", unit=True)
    orthogonal(uu, vv, "u", "v")
    lu, lv = positive(length_u, "length_u"), positive(length_v, "length_v", allow_zero=True)
    pitch, off = positive(spacing, "spacing"), positive(standoff, "standoff", allow_zero=True)
    ov = positive(overrun, "overrun", allow_zero=True)
    sp = speed_arg(speed)
    n = np.cross(uu, vv)
    strokes: list[Stroke] = []
    for k, vk in enumerate(pass_offsets(0.0, lv, pitch)):
        a = o + vk * vv + off * n - ov * uu
        b = a + (lu + 2.0 * ov) * uu
        pts = np.array([a, b]) if k % 2 == 0 else np.array([b, a])
        strokes.append(make_stroke(pts, -n, speed=sp, source=f"{name} pass {k}"))
    return SprayPath(tuple(strokes), name=name)

"""Reach of seed 000's suspended arm, used to check the bundled patterns.

The shoulder (joint 2 axis crossing) is at (0, 0, -l_bs); the wrist point is
w = p - (l_wt + gun) * axis; a TCP pose is *comfortably reachable* if
REACH_MIN <= |w - shoulder| <= REACH_MAX (the fully stretched arm reaches l_se + l_ew = 1.276 m).

In: a :class:`~planner.path.stroke.SprayPath` (or TCP points and spray axes, m).  Out: wrist
distances and the smallest margin to the band, m, or :class:`~robots.errors.InfeasibleError`.
"""

from __future__ import annotations

import math

import numpy as np

from planner.path.patterns.arguments import positive
from planner.path.stroke import SprayPath
from robots.errors import InfeasibleError, InputError

__all__ = [
    "SHOULDER",
    "WRIST_OFFSET",
    "REACH_MIN",
    "REACH_MAX",
    "FULL_STRETCH",
    "WORKSPACE_BOX",
    "wrist_distance",
    "check_reach",
]

SHOULDER = np.array([0.0, 0.0, -0.422])  # seed 000 Table 4: l_bs = 422 mm below the ceiling mount
WRIST_OFFSET = (
    0.360 + 0.170
)  # seed 000 Table 4: l_wt = 360 mm, + 170 mm gun (SEED-NOTES convention)
FULL_STRETCH = 0.760 + 0.516  # seed 000 Table 4: l_se + l_ew, m
REACH_MIN = 0.45  # assumption: comfortable band from the project brief (folded elbow limit)
REACH_MAX = 1.22  # assumption: comfortable band (~96 % of full stretch; the IK decides the rest)
# seed 000 Table 2: the eight reach points are the corners of this TCP box (m), rows x, y, z.
WORKSPACE_BOX = np.array([[-1.435, -0.735], [-0.425, 0.475], [-1.300, -0.400]])


def wrist_distance(points: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """Distance from seed 000's shoulder to the wrist point of TCP poses.

    Parameters
    ----------
    points
        (..., 3) TCP positions, m.
    axes
        (..., 3) unit spray axes.

    Returns
    -------
    numpy.ndarray
        (...,) |p - WRIST_OFFSET * axis - SHOULDER|, m.
    """
    p = np.asarray(points, dtype=float)
    a = np.asarray(axes, dtype=float)
    if p.shape[-1:] != (3,) or a.shape != p.shape:
        raise InputError(
            f"expected points and axes of equal shape (..., 3), found {p.shape} and {a.shape}",
            where="points",
        )
    return np.linalg.norm(p - WRIST_OFFSET * a - SHOULDER, axis=-1)


def check_reach(spray_path: SprayPath, *, step: float = 0.005) -> float:
    """Check that a path stays comfortably reachable by seed 000's arm.

    The strokes are checked at their points and every ``step`` along the straight segments
    between them (axes interpolated and normalised), because the wrist distance of a straight
    segment can dip below the lower bound between its ends.

    Parameters
    ----------
    spray_path
        The path.
    step
        Check spacing along each segment, m.

    Returns
    -------
    float
        The smallest margin to the band, m (>= 0).

    Raises
    ------
    InfeasibleError
        A pose outside [REACH_MIN, REACH_MAX]; the message names the stroke and the pose.
    """
    step = positive(step, "step")
    margin = math.inf
    for k, st in enumerate(spray_path.strokes):
        seg = np.linalg.norm(np.diff(st.points, axis=0), axis=1)
        m = int(max(1, math.ceil(float(seg.max()) / step)))
        f = np.linspace(0.0, 1.0, m + 1)[None, :, None]
        p = st.points[:-1, None, :] + f * (st.points[1:] - st.points[:-1])[:, None, :]
        a = st.axes[:-1, None, :] + f * (st.axes[1:] - st.axes[:-1])[:, None, :]
        a = a / np.linalg.norm(a, axis=-1, keepdims=True)
        d = wrist_distance(p, a).ravel()
        low, high = d - REACH_MIN, REACH_MAX - d
        worst = int(np.argmin(np.minimum(low, high)))
        if min(low[worst], high[worst]) < 0.0:
            pw = p.reshape(-1, 3)[worst]
            raise InfeasibleError(
                f"{spray_path.name}: stroke {k} ({st.source}) leaves the comfortable reach: TCP "
                f"{np.round(pw * 1e3, 1).tolist()} mm has its wrist {d[worst]:.3f} m from the shoulder, "
                f"expected {REACH_MIN}..{REACH_MAX} m"
            )
        margin = min(margin, float(np.min(np.minimum(low, high))))
    return margin

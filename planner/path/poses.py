"""TCP poses along a stroke: the spray axis is the TCP z axis; the spin about it is fixed smoothly."""

from __future__ import annotations

import numpy as np

_WORLD = np.eye(3)


def reference_x(axes: np.ndarray) -> np.ndarray:
    """A world direction far from every spray axis of a stroke (the gun's x reference).

    The rotation about the spray axis is free (the gun is axially symmetric); holding the gun's
    x axis as close as possible to one world direction keeps the last wrist joint still along the
    stroke (a tangent-aligned x would wind that joint up on a circle).
    """
    axes = np.asarray(axes, dtype=float)
    # the world axis whose worst alignment with the spray axes is smallest
    worst = np.abs(axes @ _WORLD.T).max(axis=0)
    return _WORLD[int(np.argmin(worst))]


def tcp_poses(points: np.ndarray, axes: np.ndarray, x_axis: np.ndarray | None = None) -> np.ndarray:
    """World <- TCP poses (N, 4, 4) with z = spray axis.

    Parameters
    ----------
    points : np.ndarray
        (N, 3) TCP positions, m.
    axes : np.ndarray
        (N, 3) unit spray axes (gun towards the part).
    x_axis : np.ndarray | None
        (N, 3) gun x axes fixed by the input, or ``None``: the projection of
        :func:`reference_x` onto the plane normal to the axis.
    """
    z = np.asarray(axes, dtype=float)
    if x_axis is None:
        ref = reference_x(z)
        x = ref - (z @ ref)[:, None] * z
    else:
        x = np.asarray(x_axis, dtype=float)
        x = x - np.sum(x * z, axis=1, keepdims=True) * z
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    y = np.cross(z, x)
    T = np.zeros((z.shape[0], 4, 4))
    T[:, :3, 0], T[:, :3, 1], T[:, :3, 2] = x, y, z
    T[:, :3, 3] = points
    T[:, 3, 3] = 1.0
    return T

"""Rigid transforms, batched over leading axes (SI units: m, rad).

Homogeneous transforms are ``(..., 4, 4)`` arrays; ``T_a_b`` maps coordinates in frame *b* to
frame *a* (read "a <- b").
"""

from __future__ import annotations

import numpy as np

from robots.arrays import float_array
from robots.errors import PoseError

_LAST_ROW = np.array([0.0, 0.0, 0.0, 1.0])
_I3 = np.eye(3)

#: Orthonormality tolerance for user poses.  assumption: 1e-6 admits poses written with ~7
#: significant digits in a file, yet rejects a scaled or sheared matrix.
ORTHONORMAL_TOL = 1e-6


def _rotation(angle: np.ndarray | float, i: int, j: int) -> np.ndarray:
    """Rotation by ``angle`` (rad) turning axis ``i`` towards axis ``j``; shape ``(..., 3, 3)``."""
    a = np.asarray(angle, dtype=float)
    c, s = np.cos(a), np.sin(a)
    R = np.zeros(a.shape + (3, 3))
    k = 3 - i - j  # the axis of rotation
    R[..., k, k] = 1.0
    R[..., i, i] = c
    R[..., i, j] = -s
    R[..., j, i] = s
    R[..., j, j] = c
    return R


def rot_x(angle: np.ndarray | float) -> np.ndarray:
    """Rotation about x by ``angle`` (rad); shape ``(..., 3, 3)``."""
    return _rotation(angle, 1, 2)


def rot_y(angle: np.ndarray | float) -> np.ndarray:
    """Rotation about y by ``angle`` (rad); shape ``(..., 3, 3)``."""
    return _rotation(angle, 2, 0)


def rot_z(angle: np.ndarray | float) -> np.ndarray:
    """Rotation about z by ``angle`` (rad); shape ``(..., 3, 3)``."""
    return _rotation(angle, 0, 1)


def rpy_to_matrix(rpy: np.ndarray) -> np.ndarray:
    """Roll-pitch-yaw (rad, URDF convention R = Rz(yaw) Ry(pitch) Rx(roll)) to ``(..., 3, 3)``."""
    rpy = np.asarray(rpy, dtype=float)
    return rot_z(rpy[..., 2]) @ rot_y(rpy[..., 1]) @ rot_x(rpy[..., 0])


def homogeneous(R: np.ndarray | None = None, p: np.ndarray | None = None) -> np.ndarray:
    """Build ``(..., 4, 4)`` from a rotation ``(..., 3, 3)`` and a translation ``(..., 3)`` (m)."""
    if R is None:
        R = np.eye(3)
    if p is None:
        p = np.zeros(3)
    R = np.asarray(R, dtype=float)
    p = np.asarray(p, dtype=float)
    shape = np.broadcast_shapes(R.shape[:-2], p.shape[:-1])
    T = np.zeros(shape + (4, 4))
    T[..., :3, :3] = R
    T[..., :3, 3] = p
    T[..., 3, 3] = 1.0
    return T


def pose_from_xyz_rpy(xyz: np.ndarray, rpy: np.ndarray) -> np.ndarray:
    """Transform from a translation (m) and roll-pitch-yaw angles (rad)."""
    return homogeneous(rpy_to_matrix(np.asarray(rpy, dtype=float)), np.asarray(xyz, dtype=float))


def inverse(T: np.ndarray) -> np.ndarray:
    """Inverse of rigid transforms ``(..., 4, 4)``."""
    R = T[..., :3, :3]
    Rt = np.swapaxes(R, -1, -2)
    out = np.zeros_like(T)
    out[..., :3, :3] = Rt
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", Rt, T[..., :3, 3])
    out[..., 3, 3] = 1.0
    return out


def rodrigues(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotation by ``angle`` (rad) about the unit ``axis`` (..., 3): ``(..., 3, 3)``."""
    k = np.asarray(axis, dtype=float)
    a = np.asarray(angle, dtype=float)
    shape = np.broadcast_shapes(k.shape[:-1], a.shape)
    k = np.broadcast_to(k, shape + (3,))
    a = np.broadcast_to(a, shape)
    K = skew(k)
    s = np.sin(a)[..., None, None]
    c = np.cos(a)[..., None, None]
    return np.eye(3) + s * K + (1.0 - c) * (K @ K)


def skew(v: np.ndarray) -> np.ndarray:
    """Cross-product matrix of ``(..., 3)`` vectors: ``(..., 3, 3)``."""
    v = np.asarray(v, dtype=float)
    K = np.zeros(v.shape[:-1] + (3, 3))
    K[..., 0, 1] = -v[..., 2]
    K[..., 0, 2] = v[..., 1]
    K[..., 1, 0] = v[..., 2]
    K[..., 1, 2] = -v[..., 0]
    K[..., 2, 0] = -v[..., 1]
    K[..., 2, 1] = v[..., 0]
    return K


def rotation_angle_between(R1: np.ndarray, R2: np.ndarray) -> np.ndarray:
    """Angle (rad) of ``R1^T R2``, accurate near zero (uses the skew part, not acos)."""
    D = np.swapaxes(R1, -1, -2) @ R2
    w = np.stack(
        [D[..., 2, 1] - D[..., 1, 2], D[..., 0, 2] - D[..., 2, 0], D[..., 1, 0] - D[..., 0, 1]],
        axis=-1,
    )
    s = 0.5 * np.linalg.norm(w, axis=-1)
    c = 0.5 * (np.trace(D, axis1=-2, axis2=-1) - 1.0)
    return np.arctan2(s, c)


def check_pose(T: np.ndarray, name: str = "T") -> np.ndarray:
    """Validate homogeneous transforms; return them as a float array.

    Raises
    ------
    PoseError
        Wrong shape, non-finite entries, a last row other than [0, 0, 0, 1], or a rotation part
        that is not orthonormal with determinant +1 (tolerance :data:`ORTHONORMAL_TOL`).
    """
    T = float_array(
        T, "expected a numeric (..., 4, 4) transform, found {type}", where=name, error=PoseError
    )
    if T.ndim < 2 or T.shape[-2:] != (4, 4):
        raise PoseError(f"expected shape (..., 4, 4), found {T.shape}", where=name)
    if not np.isfinite(T).all():
        raise PoseError("expected finite values, found NaN or Inf", where=name)
    if np.abs(T[..., 3, :] - _LAST_ROW).max(initial=0.0) > ORTHONORMAL_TOL:
        raise PoseError("expected the last row [0, 0, 0, 1]", where=name)
    R = T[..., :3, :3]
    err = np.abs(np.swapaxes(R, -1, -2) @ R - _I3).max(initial=0.0)
    if err > ORTHONORMAL_TOL:
        raise PoseError(
            f"rotation part not orthonormal (|R^T R - I| up to {err:.3g}, "
            f"tolerance {ORTHONORMAL_TOL:g})",
            where=name,
        )
    # det = (x cross y) . z; orthonormal already, so its sign tells a reflection
    det = (
        R[..., 0, 0] * (R[..., 1, 1] * R[..., 2, 2] - R[..., 1, 2] * R[..., 2, 1])
        - R[..., 0, 1] * (R[..., 1, 0] * R[..., 2, 2] - R[..., 1, 2] * R[..., 2, 0])
        + R[..., 0, 2] * (R[..., 1, 0] * R[..., 2, 1] - R[..., 1, 1] * R[..., 2, 0])
    )
    if (det < 0).any():
        raise PoseError("rotation part has determinant -1 (a reflection)", where=name)
    return T


def wrap_angle(a: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Wrap angles (rad) to (-pi, pi]; values already in range are returned unchanged, bit for bit.

    Only values outside are mapped, by ``pi - mod(pi - a, 2 pi)`` (most angles come from atan2
    and are in range already); where that lands on -pi by rounding (``a`` one ulp above an odd
    multiple of pi) the result is pi.

    Parameters
    ----------
    a
        Angles (rad), any shape.
    out
        Array to write the result into (may be ``a`` itself, for in-place use on hot paths);
        by default a new array.
    """
    a = np.asarray(a, dtype=float)
    if out is None:
        out = a.copy()
    elif out is not a:
        out[...] = a
    outside = (out > np.pi) | (out <= -np.pi)
    if outside.any():
        w = np.pi - np.mod(np.pi - out[outside], 2.0 * np.pi)
        out[outside] = np.where(w <= -np.pi, np.pi, w)
    return out

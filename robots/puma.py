"""Closed-form kinematics of PUMA-type 6-DoF arms (seed 002, Filaretov et al., Robotics 2023).

The inverse kinematics is the one of seed 002, Sec. 3 (eqs. 2-15) with the typo fixes listed in
``SEED-NOTES.md`` (eq. 7 uses ``R'_z - L1``; ``d = sqrt(R'_x^2 + R'_y^2 + (R'_z - L1)^2)``), extended
to the RV-2FB-D's two-segment third link of Sec. 6.1 (eqs. 20-21).

The seed gives the joint zero positions and signs only in its figures.  This module fixes the forward
kinematics that makes eqs. 2-15 its exact inverse (base frame ``O'x'y'z'``, z up, SI units)::

    h  = (-s1, c1, 0)            horizontal arm direction (q1 = 0: arm along +y')
    e2 = (c1, s1, 0)             axis of joints 2 and 3
    P' = (0, 0, L1)
    u2 = c2 h + s2 z             link-2 direction (q2 = elevation above the horizontal)
    W' = P' + L2 u2
    u3 = c23 h + s23 z           forearm direction
    n  = e2 x u3 = (s1 s23, -c1 s23, c23)
    R' = W' + L3t u3 + d23 n     wrist point (eq. 20: L3 = |R' - W'|)
    e5 = c4 n + s4 e2            axis of joint 5 (q4 turns about u3, right-hand rule)
    a' = c5 u3 + s5 (s4 n - c4 e2)   approach vector = tool (spray) axis
    b' = c6 e5 + s6 (a' x e5)
    r' = R' + L4 a'              TCP

The end ("flange") frame has rotation columns ``[b', a' x b', a']`` (its z axis is the spray axis)
and origin ``r'``.  At q = 0 the arm is stretched horizontally along +y', a' = +y', b' = +z'.

Angles are wrapped to (-pi, pi]; no joint limits are applied here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robots.arrays import float_array
from robots.branches import Selector, bit_selectors
from robots.errors import InputError, PoseError
from robots.transforms import wrap_angle as _wrap

__all__ = [
    "PumaGeometry",
    "SIMULATION_ARM",
    "RV_2FB_D",
    "chain",
    "fk",
    "frames",
    "wrist_point",
    "ik",
    "branch_of",
    "N_BRANCHES",
]

#: Number of IK configurations K = [k1, k2, k3] (seed 002, Sec. 3: k1 in {0, 1}, k2, k3 = +-1).
N_BRANCHES = 8

_PI = math.pi

# assumption: a wrist point closer than 1e-12 m to the z' axis is "on the axis" (seed 002, first
# singular position, Fig. 12a); q1 then falls back to 0 (k1 = 0) or pi (k1 = 1).
_AXIS_TOL = 1e-12
# assumption: |sin q5| below 1e-12 is the wrist singularity q5 = 0 (seed 002, Fig. 4d, eq. 18);
# q4 then falls back to 0 and q6 takes the whole roll about a'.
_WRIST_TOL = 1e-12
# assumption: a wrist point up to 1e-12 m outside the annulus |L2 - L3| <= d <= L2 + L3 is rounding,
# not "out of reach" (keeps the stretched and folded arm solvable).
_REACH_TOL = 1e-12
# assumption: a pose's rotation part is accepted when |R^T R - I| and the bottom-row error are
# below 1e-6 (a homogeneous transform produced by float arithmetic, not hand-typed to 3 digits).
_ORTHO_TOL = 1e-6


@dataclass(frozen=True)
class PumaGeometry:
    """Link lengths of a PUMA-type arm (seed 002, Fig. 1 and Fig. 11a), in metres.

    Parameters
    ----------
    L1
        Height of the joint-2 axis point P' above the base origin O' [m].
    L2
        Length of link 2, P'W' [m].
    L3t
        Forearm segment along the forearm direction u3, P~'R' [m] (``L3~`` of seed 002 Table 2;
        equals L3 when ``d23 = 0``).
    L4
        Distance from the wrist point R' to the TCP r' along a' [m].
    d23
        Forearm offset segment W'P~' along the in-plane normal n [m] (``d~23`` of seed 002, Table 2);
        0 for the arm of Fig. 1.
    """

    L1: float
    L2: float
    L3t: float
    L4: float
    d23: float = 0.0

    def __post_init__(self) -> None:
        for name in ("L1", "L2", "L3t", "L4", "d23"):
            raw = getattr(self, name)
            if isinstance(raw, bool):
                raise InputError(f"expected a length in metres, found bool {raw!r}", where=name)
            try:
                value = float(raw)
            except (TypeError, ValueError):
                raise InputError(
                    f"expected a length in metres, found {type(raw).__name__} {raw!r}", where=name
                ) from None
            if not math.isfinite(value):
                raise InputError(f"expected a finite length in metres, found {value!r}", where=name)
            if name == "d23":
                if value < 0.0:
                    raise InputError(f"expected a length >= 0 m, found {value!r}", where=name)
            elif value <= 0.0:
                raise InputError(f"expected a length > 0 m, found {value!r}", where=name)
            # Store plain floats so that numpy scalars or ints behave the same downstream.
            object.__setattr__(self, name, value)

    @property
    def L3(self) -> float:
        """Distance W'R' between the joint-3 axis and the wrist point [m] (seed 002, eq. 20)."""
        return math.hypot(self.d23, self.L3t)

    @property
    def theta(self) -> float:
        """Angle of W'R' above the forearm direction u3 [rad]: atan2(d23, L3t) (seed 002, eq. 21)."""
        return math.atan2(self.d23, self.L3t)


#: Simulation arm of seed 002, Sec. 5: L1 = L2 = L3 = 0.5 m, L4 = 0.15 m.
SIMULATION_ARM = PumaGeometry(L1=0.5, L2=0.5, L3t=0.5, L4=0.15)
#: Mitsubishi RV-2FB-D of seed 002, Table 2: L1 = 0.295, L2 = 0.23, d23 = 0.05, L3~ = 0.27,
#: L4 = 0.07 m.
RV_2FB_D = PumaGeometry(L1=0.295, L2=0.23, L3t=0.27, L4=0.07, d23=0.05)


# ----------------------------------------------------------------------------------------------
# helpers


def _check_geom(geom: PumaGeometry) -> None:
    if not isinstance(geom, PumaGeometry):
        raise InputError(f"expected a PumaGeometry, found {type(geom).__name__}", where="geom")


def _as_q(q: ArrayLike, name: str = "q") -> NDArray[np.float64]:
    arr = float_array(q, "expected a real array of shape (..., 6) [rad]", where=name)
    if arr.ndim < 1 or arr.shape[-1] != 6:
        raise InputError(f"expected shape (..., 6) [rad], found shape {arr.shape}", where=name)
    if not np.all(np.isfinite(arr)):
        raise InputError("expected finite joint angles [rad], found NaN or inf", where=name)
    return arr


def _as_pose(T: ArrayLike, name: str = "T") -> NDArray[np.float64]:
    arr = float_array(T, "expected a real array of shape (..., 4, 4)", where=name, error=PoseError)
    if arr.ndim < 2 or arr.shape[-2:] != (4, 4):
        raise PoseError(f"expected shape (..., 4, 4), found shape {arr.shape}", where=name)
    if not np.all(np.isfinite(arr)):
        raise PoseError("expected a finite homogeneous transform, found NaN or inf", where=name)
    rot = arr[..., :3, :3]
    gram = np.einsum("...ki,...kj->...ij", rot, rot) - np.eye(3)
    ortho_err = float(np.max(np.abs(gram), initial=0.0))
    if ortho_err > _ORTHO_TOL:
        raise PoseError(
            f"expected an orthonormal rotation part (|R^T R - I| <= {_ORTHO_TOL:g}), "
            f"found a deviation of {ortho_err:.3g}",
            where=name,
        )
    det_min = float(np.min(np.linalg.det(rot), initial=1.0))
    if det_min < 0.0:
        raise PoseError("expected a proper rotation (det = +1), found det = -1", where=name)
    row_err = float(np.max(np.abs(arr[..., 3, :] - np.array([0.0, 0.0, 0.0, 1.0])), initial=0.0))
    if row_err > _ORTHO_TOL:
        raise PoseError(
            f"expected the bottom row [0, 0, 0, 1], found a deviation of {row_err:.3g}", where=name
        )
    return arr


def _transform(
    x: NDArray[np.float64], y: NDArray[np.float64], z: NDArray[np.float64], p: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Stack column vectors (..., 3) into homogeneous transforms (..., 4, 4)."""
    shape = np.broadcast_shapes(x.shape, y.shape, z.shape, p.shape)
    out = np.zeros(shape[:-1] + (4, 4))
    out[..., :3, 0] = x
    out[..., :3, 1] = y
    out[..., :3, 2] = z
    out[..., :3, 3] = p
    out[..., 3, 3] = 1.0
    return out


def _cross(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    # Explicit components: np.cross is several times slower on small trailing axes.
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    bx, by, bz = b[..., 0], b[..., 1], b[..., 2]
    return np.stack((ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx), axis=-1)


def _vectors(geom: PumaGeometry, q: NDArray[np.float64]) -> dict[str, NDArray[np.float64]]:
    """The direction vectors and points of the module docstring, each of shape (..., 3)."""
    s = np.sin(q)
    c = np.cos(q)
    s1, s2, s4, s5, s6 = s[..., 0], s[..., 1], s[..., 3], s[..., 4], s[..., 5]
    c1, c2, c4, c5, c6 = c[..., 0], c[..., 1], c[..., 3], c[..., 4], c[..., 5]
    q23 = q[..., 1] + q[..., 2]
    s23 = np.sin(q23)
    c23 = np.cos(q23)
    zero = np.zeros_like(s1)
    one = np.ones_like(s1)

    e2 = np.stack((c1, s1, zero), axis=-1)
    h = np.stack((-s1, c1, zero), axis=-1)
    zz = np.stack((zero, zero, one), axis=-1)
    u2 = c2[..., None] * h + s2[..., None] * zz
    u3 = np.stack((-s1 * c23, c1 * c23, s23), axis=-1)
    n = np.stack((s1 * s23, -c1 * s23, c23), axis=-1)
    p = np.stack((zero, zero, geom.L1 * one), axis=-1)
    w = p + geom.L2 * u2
    r = w + geom.L3t * u3 + geom.d23 * n
    c4_, s4_ = c4[..., None], s4[..., None]
    e5 = c4_ * n + s4_ * e2
    a = c5[..., None] * u3 + s5[..., None] * (s4_ * n - c4_ * e2)
    a_x_e5 = _cross(a, e5)
    b = c6[..., None] * e5 + s6[..., None] * a_x_e5
    return {
        "e2": e2, "h": h, "z": zz, "u2": u2, "u3": u3, "n": n, "P": p, "W": w, "R": r,
        "e5": e5, "a": a, "a_x_e5": a_x_e5, "b": b,
    }  # fmt: skip


def _checked_vectors(
    geom: PumaGeometry, q: ArrayLike
) -> tuple[NDArray[np.float64], dict[str, NDArray[np.float64]]]:
    """``q`` checked (:func:`_as_q`) and its :func:`_vectors`, for :func:`fk` and :func:`frames`."""
    _check_geom(geom)
    qa = _as_q(q)
    return qa, _vectors(geom, qa)


# ----------------------------------------------------------------------------------------------
# forward kinematics


def chain(geom: PumaGeometry) -> list[tuple[np.ndarray, str]]:
    """Joint placements and axes of the kinematic chain (for building e.g. a pinocchio model).

    Frame ``i`` (after joint ``i``) is ``F_i = F_{i-1} @ M_i @ Rot(axis_i, q_i)`` with ``F_0 = I``;
    the end frame is ``F_6 @ M_end``.  Joint frames (axes in base coordinates):

    1. at O', axis z (= z');  columns [e2, h, z]
    2. at P' = M_1 (0, 0, L1), axis x (= e2); columns [e2, u2, e2 x u2]
    3. at W' = M_2 (0, L2, 0), axis x (= e2); columns [e2, u3, n]
    4. at R' = M_3 (0, L3t, d23), axis y (= u3); columns [c4 e2 - s4 n, u3, e5]
    5. at R', axis z (= e5); columns [a' x e5, a', e5]
    6. at R', axis y (= a'); columns [a' x b', a', b']

    end: M_end maps (x, y, z) of frame 6 to (z, x, y), offset (0, L4, 0): columns [b', a' x b', a']
    at r' = R' + L4 a'.

    Parameters
    ----------
    geom
        Arm geometry [m].

    Returns
    -------
    list of (placement, axis)
        Seven entries: for joints 1..6 the 4x4 placement of the joint frame in the previous joint
        frame at q = 0 [m] and the rotation axis name ``'x'``, ``'y'`` or ``'z'`` (positive
        rotation by the right-hand rule); the seventh entry is the fixed end-frame placement in
        frame 6 with axis name ``'fixed'``.
    """
    _check_geom(geom)

    def trans(x: float, y: float, z: float) -> np.ndarray:
        m = np.eye(4)
        m[:3, 3] = (x, y, z)
        return m

    end = np.eye(4)
    # Columns: end x = frame-6 z (b'), end y = frame-6 x (a' x b'), end z = frame-6 y (a').
    end[:3, :3] = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
    end[:3, 3] = (0.0, geom.L4, 0.0)
    return [
        (np.eye(4), "z"),
        (trans(0.0, 0.0, geom.L1), "x"),
        (trans(0.0, geom.L2, 0.0), "x"),
        (trans(0.0, geom.L3t, geom.d23), "y"),
        (np.eye(4), "z"),
        (np.eye(4), "y"),
        (end, "fixed"),
    ]


def fk(geom: PumaGeometry, q: ArrayLike) -> NDArray[np.float64]:
    """Forward kinematics: pose of the end frame in the base frame O'x'y'z'.

    Parameters
    ----------
    geom
        Arm geometry [m].
    q
        Joint angles, shape (..., 6) [rad].

    Returns
    -------
    ndarray, shape (..., 4, 4)
        Homogeneous transforms base <- end frame: rotation columns [b', a' x b', a'] and origin
        the TCP r' [m].

    Raises
    ------
    InputError
        If ``q`` is not a finite array of shape (..., 6).
    """
    _, v = _checked_vectors(geom, q)
    a, b = v["a"], v["b"]
    return _transform(b, _cross(a, b), a, v["R"] + geom.L4 * a)


def frames(geom: PumaGeometry, q: ArrayLike) -> NDArray[np.float64]:
    """Frames of the chain documented in :func:`chain`: F_0 = I and the frames after joints 1..6.

    ``geom`` and ``q`` as in :func:`fk`.

    Returns
    -------
    ndarray, shape (..., 7, 4, 4)
        ``F_0 .. F_6`` in the base frame [m]; ``fk(geom, q) == F_6 @ chain(geom)[6][0]``.

    Raises
    ------
    InputError
        If ``q`` is not a finite array of shape (..., 6).
    """
    qa, v = _checked_vectors(geom, q)
    c4 = np.cos(qa[..., 3])[..., None]
    s4 = np.sin(qa[..., 3])[..., None]
    zero3 = np.zeros_like(v["e2"])
    f0 = np.broadcast_to(np.eye(4), qa.shape[:-1] + (4, 4))
    f1 = _transform(v["e2"], v["h"], v["z"], zero3)
    f2 = _transform(v["e2"], v["u2"], _cross(v["e2"], v["u2"]), v["P"])
    f3 = _transform(v["e2"], v["u3"], v["n"], v["W"])
    f4 = _transform(c4 * v["e2"] - s4 * v["n"], v["u3"], v["e5"], v["R"])
    f5 = _transform(v["a_x_e5"], v["a"], v["e5"], v["R"])
    f6 = _transform(_cross(v["a"], v["b"]), v["a"], v["b"], v["R"])
    return np.stack((f0, f1, f2, f3, f4, f5, f6), axis=-3)


def wrist_point(geom: PumaGeometry, T: ArrayLike) -> NDArray[np.float64]:
    """Wrist point R' = r' - L4 a' of end-frame poses (seed 002, eq. 2 and the R'_z of eq. 4).

    Parameters
    ----------
    geom
        Arm geometry [m].
    T
        End-frame poses, shape (..., 4, 4) [m].

    Returns
    -------
    ndarray, shape (..., 3)
        Wrist point in the base frame [m].

    Raises
    ------
    PoseError
        (an :class:`InputError`) if ``T`` is not a finite homogeneous transform of shape (..., 4, 4).
    """
    _check_geom(geom)
    Ta = _as_pose(T)
    return Ta[..., :3, 3] - geom.L4 * Ta[..., :3, 2]


# ----------------------------------------------------------------------------------------------
# inverse kinematics


def ik(
    geom: PumaGeometry, T: ArrayLike, branch: int | None = None, *, check: bool = True
) -> NDArray[np.float64]:
    """All eight closed-form IK solutions of end-frame poses (seed 002, eqs. 2-15, 20-21).

    Row ``branch = 4*k1 + 2*(k2 < 0) + (k3 < 0)`` holds the configuration K = [k1, k2, k3]:
    k1 in {0, 1} selects q1 = -atan2(R'x, R'y) + pi*k1 (eq. 2), k2 = sign of sin(q3_0) (eq. 5),
    k3 = sign of q5 (eq. 13).

    Parameters
    ----------
    geom
        Arm geometry [m].
    T
        End-frame poses base <- end, shape (..., 4, 4) [m]; the z column is the approach vector a'
        and the x column is b'.
    branch
        ``None``: all eight.  A branch index: that configuration only, shape (..., 6) (the same
        values as its row; 8x less work for a path follower that holds its configuration).
    check
        Validate ``T`` (shape, finite, proper rigid transform).  ``False`` is for a caller that
        built ``T`` from transforms it has validated itself (:class:`robots.model.Robot`).

    Returns
    -------
    ndarray, shape (..., 8, 6)
        Joint angles wrapped to (-pi, pi] [rad].  All rows of a pose are NaN when its wrist point is
        out of reach (|L2 - L3| <= |P'R'| <= L2 + L3 violated by more than 1e-12 m).

    Raises
    ------
    PoseError
        (an :class:`InputError`) if ``T`` is not a finite homogeneous transform of shape (..., 4, 4).

    Notes
    -----
    Eqs. 4-5 are evaluated as c3 = (d^2 - L2^2 - L3^2)/(2 L2 L3) and
    |s3| = sqrt(((L2+L3)^2 - d^2)(d^2 - (L2-L3)^2))/(2 L2 L3), the same values (c3^2 + s3^2 = 1
    identically) but free of the cancellation in 1 - c3^2 near the reach boundary.  Eqs. 13-15
    are evaluated in their atan2 form: with s5 = k3 |s5|,
    q5 = k3 atan2(|s5|, a'.u3), q4 = atan2(k3 a'.n, -k3 a'.e2), q6 = atan2(b'.(a' x e5), b'.e5);
    arccos of eqs. 10/12/13 gives the same magnitudes, and the sign rules sign(k3 k4 k5) of eq. 14
    and sign(k6) of eq. 15 equal sign(s4) and sign(s6) of these expressions.

    Singular sets stay finite: a wrist point within 1e-12 m of the z' axis takes q1 = 0 (k1 = 0)
    or pi (k1 = 1); |s5| <= 1e-12 takes q4 = 0 and puts the whole roll into q6.
    """
    _check_geom(geom)
    Ta = _as_pose(T) if check else np.asarray(T, dtype=np.float64)
    sel1, sel2, sel3 = bit_selectors(branch)
    a = Ta[..., :3, 2]
    b = Ta[..., :3, 0]
    R = Ta[..., :3, 3] - geom.L4 * a  # wrist point R' (eq. 2, R'_x = r'_x - a'_x L4, ...)
    Rx, Ry, Rz = R[..., 0], R[..., 1], R[..., 2]
    rho, q1 = _waist_angles(Rx, Ry, sel1)
    reach, q2, q3 = _arm_angles(geom, rho, Rz, sel1, sel2)
    q4, q5, q6 = _wrist_angles(a, b, q1, q2, q3, sel3)
    out = _branch_rows((q1, q2, q3, q4, q5, q6))
    out[~reach] = np.nan
    return out if branch is None else out[..., 0, :]


def _waist_angles(
    Rx: NDArray[np.float64], Ry: NDArray[np.float64], sel1: Selector
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Horizontal wrist distance rho [m] and q1 of eq. 2 for k1 = 0, 1 [rad], shape (..., 2)."""
    # --- q1, eq. 2 (k1 = 0, 1); on the z' axis any q1 works: take 0 / pi.
    rho = np.hypot(Rx, Ry)
    phi = np.where(rho <= _AXIS_TOL, 0.0, np.arctan2(Rx, Ry))
    q1 = _wrap(np.stack((-phi, _PI - phi), axis=-1))[..., sel1]  # (..., 2): k1
    return rho, q1


def _arm_angles(
    geom: PumaGeometry,
    rho: NDArray[np.float64],
    Rz: NDArray[np.float64],
    sel1: Selector,
    sel2: Selector,
) -> tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.float64]]:
    """Reach mask and q2, q3 [rad] of eqs. 3-9, 20-21, shape (..., k1, k2)."""
    L1, L2, L3 = geom.L1, geom.L2, geom.L3
    # --- q3_0, eqs. 3-5 (planar two-link problem with L2, L3 = eq. 20).
    zr = Rz - L1
    d = np.hypot(rho, zr)  # |P'R'|, with the typo of d fixed (SEED-NOTES)
    l_sum = L2 + L3
    l_dif = abs(L2 - L3)
    reach = (d <= l_sum + _REACH_TOL) & (d >= l_dif - _REACH_TOL)
    two_l2l3 = 2.0 * L2 * L3
    c3 = np.clip((d * d - L2 * L2 - L3 * L3) / two_l2l3, -1.0, 1.0)  # eq. 4
    s3_sq = (l_sum - d) * (l_sum + d) * (d - l_dif) * (d + l_dif)
    s3 = np.sqrt(np.maximum(s3_sq, 0.0)) / two_l2l3  # |s3| of eq. 5
    s3k = np.stack((s3, -s3), axis=-1)[..., sel2]  # (..., 2): k2 = +1, -1
    c3k = c3[..., None]
    q30 = np.arctan2(s3k, c3k)  # eq. 3

    # --- q2, eqs. 6-9.
    alpha1 = np.arctan2(zr, rho)  # eq. 7 with R'_z - L1 (SEED-NOTES typo fix)
    alpha = np.stack((alpha1, _PI - alpha1), axis=-1)[..., sel1]  # (..., 2): k1; eq. 8
    beta = np.arctan2(L3 * s3k, L2 + L3 * c3k)  # eq. 9, (..., 2): k2
    q2 = _wrap(alpha[..., :, None] - beta[..., None, :])  # eq. 6, (..., 2, 2)
    q3 = _wrap(np.broadcast_to(q30[..., None, :] - geom.theta, q2.shape))  # eq. 21
    return reach, q2, q3


def _wrist_angles(
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    q1: NDArray[np.float64],
    q2: NDArray[np.float64],
    q3: NDArray[np.float64],
    sel3: Selector,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """q4, q5, q6 [rad] of eqs. 10-15 for approach ``a`` and ``b`` = x column, (..., k1, k2, k3)."""
    # --- q4..q6, eqs. 10-15 in atan2 form; axes (..., k1, k2, k3).
    c1 = np.cos(q1)[..., :, None, None]
    s1 = np.sin(q1)[..., :, None, None]
    q23 = (q2 + q3)[..., None]
    c23 = np.cos(q23)
    s23 = np.sin(q23)
    ax, ay, az = (a[..., i][..., None, None, None] for i in range(3))
    bx, by, bz = (b[..., i][..., None, None, None] for i in range(3))
    a_u3 = -ax * s1 * c23 + ay * c1 * c23 + az * s23  # cos q5, eq. 13
    a_n = ax * s1 * s23 - ay * c1 * s23 + az * c23  # s5 s4
    a_e2 = ax * c1 + ay * s1  # -s5 c4, eq. 10 numerator with the sign flipped
    abs_s5 = np.hypot(a_n, a_e2)
    k3 = np.array([1.0, -1.0])[sel3]  # last axis: k3 = +1, -1
    q5 = _wrap(k3 * np.arctan2(abs_s5, a_u3))  # eq. 13
    singular = abs_s5 <= _WRIST_TOL
    q4 = _wrap(np.where(singular, 0.0, np.arctan2(k3 * a_n, -k3 * a_e2)))  # eqs. 10, 14
    c4 = np.cos(q4)
    s4 = np.sin(q4)
    # e5 = c4 n + s4 e2 (the vector of eq. 12)
    e5x = s1 * s23 * c4 + c1 * s4
    e5y = -c1 * s23 * c4 + s1 * s4
    e5z = c23 * c4
    b_e5 = bx * e5x + by * e5y + bz * e5z  # cos q6, eq. 12
    # b'.(a' x e5) = (e5 x b').a' = k6 of eq. 15 = s6
    b_axe5 = bx * (ay * e5z - az * e5y) + by * (az * e5x - ax * e5z) + bz * (ax * e5y - ay * e5x)
    q6 = _wrap(np.arctan2(b_axe5, b_e5))  # eqs. 12, 15
    return q4, q5, q6


def _branch_rows(q: tuple[NDArray[np.float64], ...]) -> NDArray[np.float64]:
    """Joint angles q1 (..., k1), q2, q3 (..., k1, k2), q4, q5, q6 (..., k1, k2, k3) [rad] as rows
    ``4*k1 + 2*k2 + k3`` of shape (..., 8, 6) (or (..., 1, 6) for a held branch)."""
    shape = q[3].shape
    # the trailing branch axes a joint does not depend on: size 1, broadcast
    out = np.stack(
        [np.broadcast_to(qi.reshape(qi.shape + (1,) * (len(shape) - qi.ndim)), shape) for qi in q],
        axis=-1,
    )
    return out.reshape(shape[:-3] + (shape[-3] * shape[-2] * shape[-1], 6))  # 8 rows, or 1 held


def branch_of(geom: PumaGeometry, q: ArrayLike) -> NDArray[np.int64]:
    """Configuration index of joint vectors, consistent with the row order of :func:`ik`.

    ``branch = 4*k1 + 2*(k2 < 0) + (k3 < 0)`` with k1 = 1 when the wrist point lies behind the arm's
    horizontal direction (h . R' < 0), k2 = sign(sin(q3 + theta)), k3 = sign(wrap(q5)), where
    sign(x) = 1 for x >= 0 and -1 otherwise (seed 002, eq. 14).  Then
    ``ik(geom, fk(geom, q))[..., branch_of(geom, q), :]`` equals ``q`` modulo 2 pi away from the
    singular sets.

    ``geom`` and ``q`` as in :func:`fk`.

    Returns
    -------
    ndarray of int64, shape (...)
        Branch index in 0..7.

    Raises
    ------
    InputError
        If ``q`` is not a finite array of shape (..., 6).
    """
    _check_geom(geom)
    qa = _as_q(q)
    q2, q3 = qa[..., 1], qa[..., 2]
    q23 = q2 + q3
    # h . (R' - P') = L2 c2 + L3t c23 + d23 (n . h), with n . h = -s23; it does not depend on q1.
    horiz = geom.L2 * np.cos(q2) + geom.L3t * np.cos(q23) - geom.d23 * np.sin(q23)
    k1 = (horiz < 0.0).astype(np.int64)
    k2_neg = (np.sin(q3 + geom.theta) < 0.0).astype(np.int64)
    k3_neg = (_wrap(qa[..., 4]) < 0.0).astype(np.int64)
    return 4 * k1 + 2 * k2_neg + k3_neg

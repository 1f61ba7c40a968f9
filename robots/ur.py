r"""Closed-form kinematics of UR-type 6-DoF arms (seed 001's spraying robot).

Everything here is in the DH base frame (frame 0) and ends at the flange (frame 6); the mount
and tool transforms are applied elsewhere.

Modified DH of seed 001 equals a standard-DH UR arm
---------------------------------------------------
Seed 001, Table 4, gives Craig's modified DH, one factor per row,

.. math::  {}^{i-1}T_i = R_x(\alpha_{i-1})\,T_x(a_{i-1})\,R_z(\theta_i)\,T_z(d_i),

with :math:`(\alpha_{i-1}, a_{i-1}, d_i)` = (0, 0, d1), (pi/2, 0, 0), (0, a2, 0), (0, a3, d4),
(pi/2, 0, d5), (-pi/2, 0, d6) and :math:`\theta = (q_1, q_2 - \pi/2, q_3, q_4 - \pi/2, q_5, q_6)`.
Write the full product and move the brackets one factor to the right:

.. math::
    [R_xT_x]_0\,[R_zT_z]_1\,[R_xT_x]_1\,[R_zT_z]_2 \cdots [R_xT_x]_5\,[R_zT_z]_6
    = [R_xT_x]_0\,\prod_{i=1}^{6}\big(R_z(\theta_i)T_z(d_i)\,T_x(a_i)R_x(\alpha_i)\big)

where the factor borrowed from row i+1 is renamed :math:`(\alpha_i, a_i) := (\alpha_i^{mod},
a_i^{mod})` and a trailing :math:`(\alpha_6, a_6) = (0, 0)` (identity) is appended.  Each group
:math:`R_z T_z T_x R_x` is the standard DH matrix (:math:`T_x` and :math:`R_x` commute, both act
along x).  The leading factor is the identity because :math:`\alpha_0 = a_0 = 0` in Table 4.  So the
flange pose equals the standard-DH product with alpha = (pi/2, 0, 0, pi/2, -pi/2, 0),
a = (0, a2, a3, 0, 0, 0), d = (d1, 0, 0, d4, d5, d6): the UR family, joint offsets -pi/2 on joints
2 and 4.  Only the intermediate frames differ (standard frame i = modified frame i times
:math:`T_x(a_i)R_x(\alpha_i)`); frames 0 and 6 coincide.  ``tests/test_ur.py`` checks this with a
literal Table 4 chain.

Closed-form inverse (``ik``)
----------------------------
Let :math:`\theta_i = q_i + \text{offset}_i`, :math:`n = (s_1, -c_1, 0)` (the common direction of
joint axes 2, 3, 4), :math:`x = a_2c_2 + a_3c_{23}`, :math:`y = a_2s_2 + a_3s_{23}`.  From ``fk``:

1. Wrist point :math:`p_{05} = p - d_6 z_6`.  Its xy part is :math:`r(c_1, s_1) + d_4(s_1, -c_1)`
   with :math:`r = x + d_5 s_{234}`, hence :math:`r = \pm\sqrt{\rho^2 - d_4^2}`, :math:`\rho =
   |p_{05,xy}|` and :math:`\theta_1 = \operatorname{atan2}(r p_y + d_4 p_x,\; r p_x - d_4 p_y)`.
2. :math:`z_6\cdot n = c_5`, :math:`x_6\cdot n = s_5 c_6`, :math:`y_6\cdot n = -s_5 s_6`, so
   :math:`\theta_5 = \operatorname{atan2}(\pm h, z_6\cdot n)` with :math:`h = |(x_6\cdot n, y_6\cdot
   n)|`, and :math:`\theta_6 = \operatorname{atan2}(-y_6\cdot n / s_5, x_6\cdot n / s_5)`.  (The
   z-offset relation :math:`p\cdot n = d_4 + d_6 c_5` then holds automatically.)
3. :math:`z_4 = -s_6 x_6 - c_6 y_6 = (c_1 s_{234}, s_1 s_{234}, -c_{234})` gives
   :math:`\theta_{234}`; :math:`p_{04} = p_{05} - d_5 z_4` gives
   :math:`x = (c_1, s_1)\cdot p_{04,xy}`, :math:`y = p_{04,z} - d_1`.
4. Planar two-link: :math:`D = x^2 + y^2`, :math:`2a_2a_3 c_3 = D - a_2^2 - a_3^2`,
   :math:`|2a_2a_3 s_3| = S = \sqrt{((a_2+a_3)^2 - D)(D - (a_2-a_3)^2)}` (factored for precision),
   :math:`\theta_3 = \operatorname{atan2}(\pm S, \operatorname{sgn}(a_2a_3)(D - a_2^2 - a_3^2))`,
   :math:`\theta_2 = \operatorname{atan2}(y k_1 - x k_2,\; x k_1 + y k_2)` with
   :math:`k_1 = a_2 + a_3c_3`, :math:`k_2 = a_3 s_3`, and
   :math:`\theta_4 = \theta_{234} - \theta_2 - \theta_3`.

Branch order (fixed): ``branch = 4*b1 + 2*b5 + b3`` with

* ``b1 = 0``: :math:`r = +\sqrt{\rho^2 - d_4^2} \ge 0` (``b1 = 1``: :math:`r < 0`), where
  :math:`r = a_2c_2 + a_3c_{23} + d_5 s_{234}` is the signed distance of the wrist point p05 from
  the plane through the base z axis normal to n.  NB: this is *not* the '+' of the textbook form
  :math:`\theta_1 = \varphi + \pi/2 \pm \arccos(d_4/\rho)`, whose '+' gives r <= 0.
* ``b5 = 0``: :math:`\sin\theta_5 \ge 0` (``b5 = 1``: :math:`\sin\theta_5 < 0`).
* ``b3 = 0``: :math:`\sin\theta_3 \ge 0` (``b3 = 1``: :math:`\sin\theta_3 < 0`).

Every candidate row is checked with ``fk``; a row that does not reproduce the pose to
``IK_POS_TOL`` (m) and ``IK_ROT_TOL`` (rad), or that does not exist (rho < |d4|, D outside the
annulus of the two links), is NaN.

Wrist singularity: when :math:`h <` ``WRIST_EPS``, joint 6 and joints 2-4 turn about the same
axis and the solutions form a one-parameter family.  The fallback picks the member whose elbow is
closest to a right angle (planar distance :math:`D` closest to :math:`a_2^2 + a_3^2`, see
``_wrist_fallback_theta6``), so a reachable singular pose keeps its solutions; the two wrist rows
(b5 = 0, 1) then coincide to rounding.  Such rows are verified by ``fk`` too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robots.arrays import float_array
from robots.branches import Selector, bit_selectors, drop_rows_off_pose
from robots.errors import InputError, PoseError
from robots.transforms import wrap_angle

__all__ = [
    "URGeometry",
    "SPRAY6",
    "IK_POS_TOL",
    "IK_ROT_TOL",
    "WRIST_EPS",
    "ORTHO_TOL",
    "fk",
    "frames",
    "chain",
    "ik",
    "branch_of",
]

# assumption: an IK row counts as reproducing the pose if the flange position is within 1e-9 m and
# the rotation within 1e-9 rad (the project's round-trip tolerance).
IK_POS_TOL: float = 1e-9
IK_ROT_TOL: float = 1e-9
# assumption: |sin(theta5)| below 1e-12 is treated as the wrist singularity (theta6 from the
# fallback); above it atan2 still resolves theta6 and the fk check guards the result.
WRIST_EPS: float = 1e-12
# assumption: a pose's rotation block must satisfy max|R^T R - I| <= 1e-9, and its last row must be
# (0, 0, 0, 1) to 1e-9; looser poses could never be reproduced to IK_ROT_TOL, so they are refused.
ORTHO_TOL: float = 1e-9
# assumption: radicands (rho^2 - d4^2, the two-link product) down to -1e-12 times their scale
# (sum of the squared terms) are rounding noise at a singular boundary and are clipped to 0; the fk
# check decides whether the resulting row is kept.
_RADICAND_TOL: float = 1e-12

# Modified-DH twists alpha_{i-1} of the UR family (seed 001, Table 4); fixed by the family.
_ALPHA_MOD: tuple[float, ...] = (0.0, math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2)


def _check_real(name: str, value: object) -> float:
    """Return ``value`` as a finite float or raise :class:`InputError` naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputError(
            f"expected a real number, found {type(value).__name__} {value!r}", where=name
        )
    out = float(value)
    if not math.isfinite(out):
        raise InputError(f"expected a finite number, found {out!r}", where=name)
    return out


@dataclass(frozen=True)
class URGeometry:
    """Standard-DH lengths of a UR-type arm (alpha = pi/2, 0, 0, pi/2, -pi/2, 0).

    Parameters
    ----------
    d1, d4, d5, d6
        Standard-DH offsets along the joint axes 1, 4, 5, 6 (m).  ``d5`` and ``d6`` must be nonzero.
    a2, a3
        Standard-DH link lengths of the upper arm and forearm (m); signed, nonzero (the planar
        two-link IK divides by ``a2 * a3``).
    offsets
        Six joint offsets (rad): DH angle ``theta_i = q_i + offsets[i]``.
    """

    d1: float
    a2: float
    a3: float
    d4: float
    d5: float
    d6: float
    offsets: tuple[float, ...] = (0.0, -math.pi / 2, 0.0, -math.pi / 2, 0.0, 0.0)

    def __post_init__(self) -> None:
        for name in ("d1", "a2", "a3", "d4", "d5", "d6"):
            object.__setattr__(self, name, _check_real(name, getattr(self, name)))
        for name in ("a2", "a3", "d5", "d6"):
            if getattr(self, name) == 0.0:
                raise InputError("expected a nonzero length (m), found 0.0", where=name)
        offs = self.offsets
        try:
            offs_t = tuple(offs)  # type: ignore[arg-type]
        except TypeError:
            raise InputError(
                f"expected a tuple of 6 angles (rad), found {offs!r}", where="offsets"
            ) from None
        if len(offs_t) != 6:
            raise InputError(f"expected 6 angles (rad), found {len(offs_t)}", where="offsets")
        object.__setattr__(
            self, "offsets", tuple(_check_real(f"offsets[{i}]", v) for i, v in enumerate(offs_t))
        )


# Seed 001, Table 4 (mm in the seed, m here): d1 = 122.3, a2 = -270, a3 = -253, d4 = 123.3,
# d5 = 107.1, d6 = 99.1; offsets -pi/2 on joints 2 and 4 (Table 4, theta column).
SPRAY6 = URGeometry(
    d1=0.1223,  # seed 001, Table 4, d_1
    a2=-0.270,  # seed 001, Table 4, a_2 (row 3's a_{i-1})
    a3=-0.253,  # seed 001, Table 4, a_3 (row 4's a_{i-1})
    d4=0.1233,  # seed 001, Table 4, d_4
    d5=0.1071,  # seed 001, Table 4, d_5
    d6=0.0991,  # seed 001, Table 4, d_6
    offsets=(0.0, -math.pi / 2, 0.0, -math.pi / 2, 0.0, 0.0),  # seed 001, Table 4, theta_i column
)


# --------------------------------------------------------------------------------------------
# validation helpers


def _check_geom(geom: object) -> URGeometry:
    if not isinstance(geom, URGeometry):
        raise InputError(f"expected a URGeometry, found {type(geom).__name__}", where="geom")
    return geom


def _as_q(q: ArrayLike) -> NDArray[np.float64]:
    arr = float_array(q, "expected a real array of shape (..., 6) (rad), found {reason}", where="q")
    if arr.ndim < 1 or arr.shape[-1] != 6:
        raise InputError(f"expected shape (..., 6) (rad), found {arr.shape}", where="q")
    if not np.all(np.isfinite(arr)):
        raise InputError("expected finite joint angles (rad), found NaN or inf", where="q")
    return arr


def _as_pose(T: ArrayLike) -> NDArray[np.float64]:
    arr = float_array(
        T, "expected a real array of shape (..., 4, 4), found {reason}", where="T", error=PoseError
    )
    if arr.ndim < 2 or arr.shape[-2:] != (4, 4):
        raise PoseError(f"expected shape (..., 4, 4), found {arr.shape}", where="T")
    if not np.all(np.isfinite(arr)):
        raise PoseError("expected a finite homogeneous transform, found NaN or inf", where="T")
    R = arr[..., :3, :3]
    ortho = np.abs(np.matmul(np.swapaxes(R, -1, -2), R) - np.eye(3))
    bottom = np.abs(arr[..., 3, :] - np.array([0.0, 0.0, 0.0, 1.0]))
    worst_o = float(ortho.max(initial=0.0))
    worst_b = float(bottom.max(initial=0.0))
    if worst_o > ORTHO_TOL:
        raise PoseError(
            f"expected an orthonormal rotation block (max|R^T R - I| <= {ORTHO_TOL:g}), found {worst_o:.3g}",
            where="T",
        )
    if worst_b > ORTHO_TOL:
        raise PoseError(f"expected last row (0, 0, 0, 1), found deviation {worst_b:.3g}", where="T")
    if np.any(np.linalg.det(R) <= 0.0):
        raise PoseError("expected a proper rotation (det R = +1), found det R = -1", where="T")
    return arr


# --------------------------------------------------------------------------------------------
# forward kinematics


def _fk_theta(geom: URGeometry, th: NDArray[np.float64]) -> NDArray[np.float64]:
    """Flange pose from DH angles ``th`` (..., 6) (rad), no validation.

    Written out from the standard-DH product: with e1 = (c1 c234, s1 c234, s234),
    e2 = (s1, -c1, 0), e3 = (c1 s234, s1 s234, -c234) the columns of R_0^4 and the wrist block
    R_4^6 = Rz(th5) Rx(-pi/2) Rz(th6), p_4^6 = (-d6 s5, d6 c5, d5):
    x6 = c5c6 e1 + s5c6 e2 - s6 e3, y6 = -c5s6 e1 - s5s6 e2 - c6 e3, z6 = -s5 e1 + c5 e2,
    p = p4 - d6 s5 e1 + d6 c5 e2 + d5 e3 with p4 = (c1 x + s1 d4, s1 x - c1 d4, d1 + y).
    Every element is assembled in scalar arrays (no stacking) because this runs on 8 rows per
    pose inside :func:`ik`.
    """
    t1, t2, t5, t6 = th[..., 0], th[..., 1], th[..., 4], th[..., 5]
    t23 = t2 + th[..., 2]
    t234 = t23 + th[..., 3]
    c1, s1 = np.cos(t1), np.sin(t1)
    c, s = np.cos(t234), np.sin(t234)
    c5, s5 = np.cos(t5), np.sin(t5)
    c6, s6 = np.cos(t6), np.sin(t6)
    x = geom.a2 * np.cos(t2) + geom.a3 * np.cos(t23)
    y = geom.a2 * np.sin(t2) + geom.a3 * np.sin(t23)
    out = np.empty(th.shape[:-1] + (4, 4))
    # x6: in-plane part h0 along (c1, s1), normal part s5 c6 along n = (s1, -c1, 0)
    h0 = c * c5 * c6 - s * s6
    b0 = s5 * c6
    out[..., 0, 0] = c1 * h0 + s1 * b0
    out[..., 1, 0] = s1 * h0 - c1 * b0
    out[..., 2, 0] = s * c5 * c6 + c * s6
    # y6
    h1 = -(c * c5 * s6 + s * c6)
    b1 = -s5 * s6
    out[..., 0, 1] = c1 * h1 + s1 * b1
    out[..., 1, 1] = s1 * h1 - c1 * b1
    out[..., 2, 1] = c * c6 - s * c5 * s6
    # z6
    h2 = -c * s5
    out[..., 0, 2] = c1 * h2 + s1 * c5
    out[..., 1, 2] = s1 * h2 - c1 * c5
    out[..., 2, 2] = -s * s5
    # position
    u = x - geom.d6 * s5 * c + geom.d5 * s
    v = geom.d4 + geom.d6 * c5
    out[..., 0, 3] = c1 * u + s1 * v
    out[..., 1, 3] = s1 * u - c1 * v
    out[..., 2, 3] = geom.d1 + y - geom.d6 * s5 * s - geom.d5 * c
    out[..., 3, :3] = 0.0
    out[..., 3, 3] = 1.0
    return out


def fk(geom: URGeometry, q: ArrayLike) -> NDArray[np.float64]:
    """Flange pose in the DH base frame (closed form, batched).

    Parameters
    ----------
    geom
        Arm geometry.
    q
        Joint angles, shape (..., 6) (rad); ``geom.offsets`` are added inside.

    Returns
    -------
    numpy.ndarray
        Homogeneous transforms base <- flange, shape (..., 4, 4) (m).
    """
    geom = _check_geom(geom)
    qa = _as_q(q)
    return _fk_theta(geom, qa + np.asarray(geom.offsets))


def _rx(a: float) -> NDArray[np.float64]:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]], dtype=np.float64)


def _rz(a: float) -> NDArray[np.float64]:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], dtype=np.float64)


def _trans(x: float, y: float, z: float) -> NDArray[np.float64]:
    out = np.eye(4)
    out[:3, 3] = (x, y, z)
    return out


def chain(geom: URGeometry) -> list[NDArray[np.float64]]:
    """Joint placements for building a kinematic tree (e.g. a pinocchio model).

    Joint frame i is the modified-DH (Craig) frame i of seed 001 Table 4: its z axis is joint i's
    axis.  Element i (i = 0..5) is the 4x4 placement of joint frame i+1 in joint frame i (frame 0 =
    DH base) at q = 0, i.e. ``Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(offset_i) Tz(d_i)``; the joint then
    turns about its local z.  Element 6 is the fixed flange placement in joint frame 6 (identity,
    because Craig frame 6 already is the flange).  Thus
    ``fk(geom, q) == M0 Rz(q1) M1 Rz(q2) ... M5 Rz(q6) M6``.

    Parameters
    ----------
    geom
        Arm geometry.

    Returns
    -------
    list of numpy.ndarray
        Seven 4x4 transforms (m, rad); fresh arrays, safe to modify.
    """
    geom = _check_geom(geom)
    a_mod = (0.0, 0.0, geom.a2, geom.a3, 0.0, 0.0)
    d = (geom.d1, 0.0, 0.0, geom.d4, geom.d5, geom.d6)
    out = [
        _rx(_ALPHA_MOD[i])
        @ _trans(a_mod[i], 0.0, 0.0)
        @ _rz(geom.offsets[i])
        @ _trans(0.0, 0.0, d[i])
        for i in range(6)
    ]
    out.append(np.eye(4))
    return out


def frames(geom: URGeometry, q: ArrayLike) -> NDArray[np.float64]:
    """Poses of the base, the six joint frames and (as frame 6) the flange.

    ``geom`` and ``q`` as in :func:`fk`.

    Returns
    -------
    numpy.ndarray
        Shape (..., 7, 4, 4): element 0 is the identity (DH base), element i (1..6) is base <-
        joint frame i as in :func:`chain` (Craig frame i, z along joint i's axis); element 6 is
        also the flange, equal to :func:`fk`.
    """
    geom = _check_geom(geom)
    qa = _as_q(q)
    places = chain(geom)
    batch = qa.shape[:-1]
    out = np.empty(batch + (7, 4, 4))
    out[..., 0, :, :] = np.eye(4)
    cur = np.broadcast_to(np.eye(4), batch + (4, 4))
    for i in range(6):  # loop over the 6 joints, vectorised over samples
        c, s = np.cos(qa[..., i]), np.sin(qa[..., i])
        rz = np.zeros(batch + (4, 4))
        rz[..., 0, 0] = c
        rz[..., 0, 1] = -s
        rz[..., 1, 0] = s
        rz[..., 1, 1] = c
        rz[..., 2, 2] = 1.0
        rz[..., 3, 3] = 1.0
        cur = cur @ places[i] @ rz
        out[..., i + 1, :, :] = cur
    out[..., 6, :, :] = out[..., 6, :, :] @ places[6]
    return out


# --------------------------------------------------------------------------------------------
# inverse kinematics


def _clip_radicand(v: NDArray[np.float64], scale: ArrayLike) -> NDArray[np.float64]:
    """Clip rounding-level negative radicands (>= -tol * scale) to 0; others become NaN."""
    return np.where(v >= -_RADICAND_TOL * np.asarray(scale), np.maximum(v, 0.0), np.nan)


class _Shoulder(NamedTuple):
    """The shoulder-pan solution the wrist and arm angles start from (:func:`_shoulder_pan`)."""

    #: Wrist-2 centre p05 (m), (..., 3).
    p05: NDArray[np.float64]
    #: cos and sin of theta1 of the branches ``sel1``, (..., 2).
    c1: NDArray[np.float64]
    s1: NDArray[np.float64]


def _wrist_fallback_theta6(
    geom: URGeometry, sh: _Shoulder, x6: NDArray[np.float64], y6: NDArray[np.float64]
) -> NDArray[np.float64]:
    """theta6 (rad) at the wrist singularity sin(theta5) = 0, one per theta1 choice (..., 2).

    There z6 = +-n, joint 6 turns about the same axis as joints 2-4, and only theta234 +- theta6 is
    fixed by the orientation: a one-parameter family.  Pick the member whose planar two-link
    distance D = |p04 - d1 z0|^2 (in the arm plane) is closest to a2^2 + a3^2 (elbow at a right
    angle, the middle of the reachable annulus), so that a solution is found whenever one exists.
    With w_p the wrist point p05 - d1 z0 projected on the arm plane and L = |w_p|:
    D = L^2 + d5^2 - 2 d5 (w_p . z4), hence w_p . z4 = (L^2 + d5^2 - D) / (2 d5); z4 is the unit
    vector of the arm plane at that projection, taken on the n x w_p side (assumption: '+' side).
    Then theta6 = atan2(-z4 . x6, -z4 . y6).
    """
    d1, d4, d5 = geom.d1, geom.d4, geom.d5
    p05, c1, s1 = sh
    n = np.stack((s1, -c1, np.zeros_like(c1)), axis=-1)  # (..., 2, 3)
    w = p05 - np.array([0.0, 0.0, d1])
    wp = w[..., None, :] - d4 * n  # w . n = d4 exactly for the computed theta1
    L = np.linalg.norm(wp, axis=-1)
    target = geom.a2**2 + geom.a3**2
    D = np.clip(target, (L - abs(d5)) ** 2, (L + abs(d5)) ** 2)
    safe_L = np.where(L > 1e-12, L, 1.0)  # assumption: L < 1e-12 m means w_p = 0 (any z4 works)
    m = (L * L + d5 * d5 - D) / (2.0 * d5)
    cg = np.clip(m / safe_L, -1.0, 1.0)
    sg = np.sqrt(1.0 - cg * cg)
    wh = wp / safe_L[..., None]
    wperp = np.cross(n, wh)
    z4 = cg[..., None] * wh + sg[..., None] * wperp
    z4 = np.where((L > 1e-12)[..., None], z4, -y6[..., None, :])  # w_p = 0: theta6 = 0
    zx = np.sum(z4 * x6[..., None, :], axis=-1)
    zy = np.sum(z4 * y6[..., None, :], axis=-1)
    return np.arctan2(-zx, -zy)


def ik(
    geom: URGeometry, T: ArrayLike, branch: int | None = None, *, check: bool = True
) -> NDArray[np.float64]:
    """All eight closed-form inverse-kinematics branches.

    Parameters
    ----------
    geom
        Arm geometry.
    T
        Flange poses base <- flange, shape (..., 4, 4) (m); the rotation must be orthonormal to
        ``ORTHO_TOL``.
    branch
        ``None``: all eight.  A branch index ``4*b1 + 2*b5 + b3``: that one only, shape (..., 6)
        (the same values as its row, at an eighth of the work and of the fk check).
    check
        Validate ``T``; ``False`` as in :meth:`robots.arm.ArmKinematics.ik_flange`.

    Returns
    -------
    numpy.ndarray
        Joint angles, shape (..., 8, 6) (rad, wrapped to (-pi, pi]); row ``4*b1 + 2*b5 + b3`` is
        the branch described in the module docstring.  A row is all-NaN if that branch does not
        exist or does not reproduce ``T`` to ``IK_POS_TOL`` / ``IK_ROT_TOL`` under :func:`fk`.

    Raises
    ------
    robots.errors.PoseError
        If ``T`` has the wrong shape, is not finite or is not a proper rigid transform.
    """
    geom = _check_geom(geom)
    Ta = _as_pose(T) if check else np.asarray(T, dtype=np.float64)
    sel1, sel5, sel3 = bit_selectors(branch)
    R, p = Ta[..., :3, :3], Ta[..., :3, 3]
    p05, th1 = _shoulder_pan(geom, p, R[..., :, 2], sel1)
    sh = _Shoulder(p05, np.cos(th1), np.sin(th1))
    th5, th6 = _wrist_angles(geom, sh, R, sel5)
    c6, s6 = np.cos(th6), np.sin(th6)
    th2, th3, th4 = _arm_angles(geom, sh, R, c6, s6, sel3)
    th = _branch_rows(Ta.shape[:-2], (th1, th2, th3, th4, th5, th6))
    q = th - np.asarray(geom.offsets)
    wrap_angle(q, out=q)
    _drop_rows_off_pose(geom, q, Ta)
    return q if branch is None else q[..., 0, :]


def _shoulder_pan(
    geom: URGeometry, p: NDArray[np.float64], z6: NDArray[np.float64], sel1: Selector
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Wrist-2 centre p05 (m) and theta1 (rad) of the branches ``sel1``, shape (..., 2)."""
    d4, d6 = geom.d4, geom.d6
    # theta1 (2 choices of r = +-sqrt(rho^2 - d4^2)) -> shape (..., 2)
    p05 = p - d6 * z6
    px, py = p05[..., 0], p05[..., 1]
    rho2 = px * px + py * py
    rad1 = _clip_radicand(rho2 - d4 * d4, rho2 + d4 * d4)
    r_abs = np.sqrt(rad1)
    r = np.stack((r_abs, -r_abs), axis=-1)[..., sel1]  # b1 = 0, 1
    th1 = np.arctan2(r * py[..., None] + d4 * px[..., None], r * px[..., None] - d4 * py[..., None])
    return p05, th1


def _wrist_angles(
    geom: URGeometry, sh: _Shoulder, R: NDArray[np.float64], sel5: Selector
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """theta5 and theta6 (rad) for each theta1, shape (..., 2, 2) [b1, b5]; ``R`` the flange's
    rotation (..., 3, 3)."""
    _, c1, s1 = sh
    x6, y6, z6 = R[..., :, 0], R[..., :, 1], R[..., :, 2]

    # theta5, theta6 for each theta1 -> shape (..., 2, 2)  [b1, b5]
    def dot_n(v: NDArray[np.float64]) -> NDArray[np.float64]:
        return s1 * v[..., 0, None] - c1 * v[..., 1, None]

    xn, yn, zn = dot_n(x6), dot_n(y6), dot_n(z6)  # (..., 2): s5 c6, -s5 s6, c5
    h = np.hypot(xn, yn)
    sgn5 = np.array([1.0, -1.0])[sel5]  # b5 = 0: sin(theta5) >= 0
    s5 = h[..., None] * sgn5
    th5 = np.arctan2(s5, zn[..., None])
    # sign(s5) * (x.n, -y.n) = |s5| (c6, s6)
    th6 = np.arctan2(-yn[..., None] * sgn5, xn[..., None] * sgn5)
    singular = h < WRIST_EPS
    if np.any(singular):
        th6 = np.where(
            singular[..., None], _wrist_fallback_theta6(geom, sh, x6, y6)[..., None], th6
        )
    return th5, th6


def _arm_angles(
    geom: URGeometry,
    sh: _Shoulder,
    R: NDArray[np.float64],
    c6: NDArray[np.float64],
    s6: NDArray[np.float64],
    sel3: Selector,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """theta2, theta3, theta4 (rad) of the planar two-link problem, (..., 2, 2, 2) [b1, b5, b3]."""
    a2, a3, d1, d5 = geom.a2, geom.a3, geom.d1, geom.d5
    p05, c1, s1 = sh
    x6, y6 = R[..., :, 0], R[..., :, 1]
    # z4 = -s6 x6 - c6 y6 ; theta234 ; planar target (x, y)   shape (..., 2, 2, 3)
    z4 = -s6[..., None] * x6[..., None, None, :] - c6[..., None] * y6[..., None, None, :]
    c1b, s1b = c1[..., :, None], s1[..., :, None]
    s234 = c1b * z4[..., 0] + s1b * z4[..., 1]
    c234 = -z4[..., 2]
    th234 = np.arctan2(s234, c234)
    p04 = p05[..., None, None, :] - d5 * z4
    xp = c1b * p04[..., 0] + s1b * p04[..., 1]
    yp = p04[..., 2] - d1

    # planar two-link -> shape (..., 2, 2, 2)  [b1, b5, b3]
    D = xp * xp + yp * yp
    prod = ((a2 + a3) ** 2 - D) * (D - (a2 - a3) ** 2)
    S = np.sqrt(_clip_radicand(prod, (D + (abs(a2) + abs(a3)) ** 2) ** 2))
    k = math.copysign(1.0, a2 * a3)
    sgn3 = np.array([1.0, -1.0])[sel3]  # b3 = 0: sin(theta3) >= 0
    th3 = np.arctan2(S[..., None] * sgn3, (k * (D - a2 * a2 - a3 * a3))[..., None])
    c3, s3 = np.cos(th3), np.sin(th3)
    k1 = a2 + a3 * c3
    k2 = a3 * s3
    xe, ye = xp[..., None], yp[..., None]
    th2 = np.arctan2(ye * k1 - xe * k2, xe * k1 + ye * k2)
    th4 = th234[..., None] - th2 - th3
    return th2, th3, th4


def _branch_rows(
    batch: tuple[int, ...], angles: tuple[NDArray[np.float64], ...]
) -> NDArray[np.float64]:
    """DH angles (rad) as rows ``4*b1 + 2*b5 + b3``, shape (*batch, 8, 6) (or 1 held row).

    ``angles``: theta1 (..., b1), theta2..theta4 (..., b1, b5, b3), theta5, theta6 (..., b1, b5).
    """
    th1, th3, th5 = angles[0], angles[2], angles[4]
    shape8 = batch + (th1.shape[-1], th5.shape[-1], th3.shape[-1])
    th = np.empty(shape8 + (6,))
    for j, t in enumerate(angles):  # trailing branch axes a joint does not depend on: size 1
        th[..., j] = t.reshape(t.shape + (1,) * (len(shape8) - t.ndim))
    return th.reshape(batch + (math.prod(shape8[-3:]), 6))  # C order: index = 4*b1 + 2*b5 + b3


def _drop_rows_off_pose(geom: URGeometry, q: NDArray[np.float64], Ta: NDArray[np.float64]) -> None:
    """Set to NaN (in place) every row of ``q`` that does not reproduce ``Ta`` under fk."""
    # Guard: every returned row must reproduce the pose under fk (which adds the offsets exactly
    # as here, so this is the very check a caller would make).
    offsets = np.asarray(geom.offsets)
    drop_rows_off_pose(lambda rows: _fk_theta(geom, rows + offsets), q, Ta, IK_POS_TOL, IK_ROT_TOL)


def branch_of(geom: URGeometry, q: ArrayLike) -> NDArray[np.int64]:
    """Index of the :func:`ik` row that contains the configuration ``q``.

    ``geom`` and ``q`` as in :func:`fk`.

    Returns
    -------
    numpy.ndarray
        Integers in 0..7, shape (...): ``4*b1 + 2*b5 + b3`` with ``b1 = [r < 0]``, ``r = a2 c2 +
        a3 c23 + d5 s234``, ``b5 = [sin(theta5) < 0]``, ``b3 = [sin(theta3) < 0]`` (DH angles
        ``theta = q + offsets``).  On the singular sets (r = 0, sin = 0) the '0' choice is taken.
    """
    geom = _check_geom(geom)
    qa = _as_q(q)
    th = qa + np.asarray(geom.offsets)
    t23 = th[..., 1] + th[..., 2]
    r = geom.a2 * np.cos(th[..., 1]) + geom.a3 * np.cos(t23) + geom.d5 * np.sin(t23 + th[..., 3])
    b1 = (r < 0).astype(np.int64)
    b5 = (np.sin(th[..., 4]) < 0).astype(np.int64)
    b3 = (np.sin(th[..., 2]) < 0).astype(np.int64)
    return 4 * b1 + 2 * b5 + b3

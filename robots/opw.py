r"""Closed-form kinematics of ortho-parallel arms with a spherical wrist (OPW).

Brandstötter, Angerer and Hofbaur, "An analytical solution of the inverse kinematics problem of
industrial serial manipulators with an ortho-parallel basis and a spherical wrist", Austrian
Robotics Workshop 2014 (below: "the paper").  Most industrial 6-axis arms (ABB, KUKA, FANUC,
Yaskawa, Stäubli) are of this kind.  Everything here is in the arm's base frame and ends at the
flange; mount, tool, rail and the controller's joint signs and zeros are applied elsewhere
(``robots.model``, ``robots.joint_convention``).

Geometry (the paper, Fig. 1 and Sec. 2; seven lengths, m)
---------------------------------------------------------
``c1`` height of the joint-2 axis above the base, ``a1`` its offset along x, ``b`` the lateral
offset along the joint-2 axis, ``c2`` the upper arm, ``a2`` the elbow offset, ``c3`` the forearm
(joint 3 to the wrist centre), ``c4`` wrist centre to flange.  Joint axes at theta = 0: z, y, y,
z, y, z; the arm stands upright.  Forward kinematics (the paper, Sec. 3)::

    psi3 = atan2(a2, c3),  k = sqrt(a2^2 + c3^2)
    cx1 = c2 sin th2 + k sin(th2 + th3 + psi3) + a1,  cy1 = b,  cz1 = c2 cos th2 + k cos(th23 + psi3)
    C   = Rz(th1) (cx1, cy1, cz1) + (0, 0, c1)                     wrist centre
    R   = Rz(th1) Ry(th2 + th3) Rz(th4) Ry(th5) Rz(th6)            flange rotation
    p   = C + c4 R e_z                                              flange origin

Inverse (the paper, Sec. 4), batched over poses
-----------------------------------------------
``C = p - c4 R e_z``; ``m = sqrt(Cx^2 + Cy^2 - b^2)`` is the wrist centre's distance from the
joint-1 axis in the arm plane.  Shoulder: theta1 = atan2(Cy, Cx) - atan2(b, m) (front) or
atan2(Cy, Cx) + atan2(b, m) - pi (back, the wrist centre behind the joint-1 axis).  In the arm
plane the wrist centre lies at (u, h) = (m - a1, Cz - c1) (front) or (-(m + a1), Cz - c1) (back)
from the joint-2 axis, a planar two-link problem with links c2 and k:
``beta = th3 + psi3 = atan2(+-S, u^2 + h^2 - c2^2 - k^2)``, S the factored
``sqrt(((c2 + k)^2 - D)(D - (c2 - k)^2))`` (the paper's arccos, written for precision near the
stretched arm) and ``th2 = atan2(u k1 - h k2, h k1 + u k2)``, ``k1 = c2 + k cos beta``,
``k2 = k sin beta``.  Wrist: ``E = Ry(-th23) Rz(-th1) R = Rz(th4) Ry(th5) Rz(th6)``, so
``th5 = atan2(+-|(E02, E12)|, E22)``, ``th4 = atan2(+-E12, +-E02)``, ``th6 = atan2(+-E21, -+E20)``.

Branch order (fixed, the same as opw_kinematics' eight solutions)
-----------------------------------------------------------------
``branch = 4*b_wrist + 2*b_shoulder + b_elbow`` with

* ``b_shoulder = 0``: front, the wrist centre on the arm's side of the joint-1 axis
  (``cx1 >= 0``; 1: behind it, ``cx1 < 0``);
* ``b_elbow = 0``: ``sin(th3 + psi3) >= 0`` (1: ``< 0``);
* ``b_wrist = 0``: ``sin th5 >= 0`` (1: ``< 0``).

Wrist singularity (``|(E02, E12)| <`` ``WRIST_EPS``): only th4 +- th6 is fixed; th4 falls back
to 0 and th6 takes the whole roll (``Robot`` then moves that split within the joint limits, as for
the PUMA family).  Every row is checked with :func:`fk`; one that does not reproduce the pose to
``robots.ur.IK_POS_TOL`` / ``IK_ROT_TOL`` (or does not exist) is NaN.  Angles are wrapped to (-pi, pi].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robots.arrays import float_array
from robots.branches import Selector, bit_selectors, rows_on_pose
from robots.errors import InputError
from robots.transforms import check_pose, wrap_angle
from robots.ur import IK_POS_TOL, IK_ROT_TOL, _check_real, _clip_radicand

__all__ = ["OPWGeometry", "fk", "ik", "branch_of", "wrist_centre", "chain", "N_BRANCHES"]

#: Eight configurations: shoulder front/back, elbow, wrist flip (the paper, Sec. 4).
N_BRANCHES = 8
# assumption: |sin th5| below 1e-12 is the wrist singularity; above it atan2 still resolves th4
# and th6 and the fk check guards the result (the same threshold as the UR family).
WRIST_EPS = 1e-12
# assumption: a wrist centre closer than 1e-12 m to the joint-1 axis (m = 0) leaves theta1 free;
# atan2(0, 0) = 0 then picks theta1 = atan2(b, 0)-shifted values and the fk check keeps the row.

#: Poses solved per block: the temporaries of a block stay in the cache.  assumption: 4096 was the
#: fastest of 512 .. 100,000 on the development machine (1.5x over one block of 100,000).
CHUNK = 4096

_LENGTHS = ("a1", "a2", "b", "c1", "c2", "c3", "c4")


@dataclass(frozen=True)
class OPWGeometry:
    """The seven OPW lengths (m) of the paper, Fig. 1.

    ``c2`` (upper arm) and ``c3`` (forearm) must be positive: with either zero the arm is
    degenerate (the planar two-link problem loses a link).
    """

    a1: float
    a2: float
    b: float
    c1: float
    c2: float
    c3: float
    c4: float

    def __post_init__(self) -> None:
        for name in _LENGTHS:
            object.__setattr__(self, name, _check_real(name, getattr(self, name)))
        for name in ("c2", "c3"):
            if getattr(self, name) <= 0.0:
                raise InputError(
                    f"expected a positive length (m) (a degenerate arm otherwise), found "
                    f"{getattr(self, name)!r}",
                    where=name,
                )

    @property
    def psi3(self) -> float:
        """Angle of the forearm's elbow offset, atan2(a2, c3) (rad)."""
        return math.atan2(self.a2, self.c3)

    @property
    def k(self) -> float:
        """Elbow to wrist centre, sqrt(a2^2 + c3^2) (m)."""
        return math.hypot(self.a2, self.c3)


def _as_q(q: ArrayLike) -> NDArray[np.float64]:
    arr = float_array(q, "expected a real array of shape (..., 6) (rad), found {reason}", where="q")
    if arr.ndim < 1 or arr.shape[-1] != 6:
        raise InputError(f"expected shape (..., 6) (rad), found {arr.shape}", where="q")
    return arr


def _arm_position(
    g: OPWGeometry, th2: NDArray[np.float64], th23: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(cx1, cz1 - c1) of the wrist centre in the arm plane (m), the paper's Sec. 3."""
    s23, c23 = np.sin(th23), np.cos(th23)
    # k sin(th23 + psi3) = c3 s23 + a2 c23; k cos(th23 + psi3) = c3 c23 - a2 s23
    cx1 = g.c2 * np.sin(th2) + g.c3 * s23 + g.a2 * c23 + g.a1
    cz1 = g.c2 * np.cos(th2) + g.c3 * c23 - g.a2 * s23
    return cx1, cz1


def _fk_theta(g: OPWGeometry, th: NDArray[np.float64]) -> NDArray[np.float64]:
    """Base <- flange (..., 4, 4) of angles th (..., 6) (rad), no validation."""
    t1, t2 = th[..., 0], th[..., 1]
    t23 = t2 + th[..., 2]
    c1, s1 = np.cos(t1), np.sin(t1)
    c23, s23 = np.cos(t23), np.sin(t23)
    c4, s4 = np.cos(th[..., 3]), np.sin(th[..., 3])
    c5, s5 = np.cos(th[..., 4]), np.sin(th[..., 4])
    c6, s6 = np.cos(th[..., 5]), np.sin(th[..., 5])
    # E = Rz(th4) Ry(th5) Rz(th6), rows e0, e1, e2
    e0 = (c4 * c5 * c6 - s4 * s6, -c4 * c5 * s6 - s4 * c6, c4 * s5)
    e1 = (s4 * c5 * c6 + c4 * s6, -s4 * c5 * s6 + c4 * c6, s4 * s5)
    e2 = (-s5 * c6, s5 * s6, c5)
    out = np.empty(th.shape[:-1] + (4, 4))
    for j in range(3):  # columns of R = Rz(th1) Ry(th23) E
        f0 = c23 * e0[j] + s23 * e2[j]
        out[..., 0, j] = c1 * f0 - s1 * e1[j]
        out[..., 1, j] = s1 * f0 + c1 * e1[j]
        out[..., 2, j] = c23 * e2[j] - s23 * e0[j]
    cx1, cz1 = _arm_position(g, t2, t23)
    out[..., 0, 3] = c1 * cx1 - s1 * g.b + g.c4 * out[..., 0, 2]
    out[..., 1, 3] = s1 * cx1 + c1 * g.b + g.c4 * out[..., 1, 2]
    out[..., 2, 3] = cz1 + g.c1 + g.c4 * out[..., 2, 2]
    out[..., 3, :3] = 0.0
    out[..., 3, 3] = 1.0
    return out


def fk(geom: OPWGeometry, q: ArrayLike) -> NDArray[np.float64]:
    """Base <- flange poses (..., 4, 4) (m) of joint angles q (..., 6) (rad, the paper's theta)."""
    return _fk_theta(geom, _as_q(q))


def wrist_centre(geom: OPWGeometry, T: ArrayLike) -> NDArray[np.float64]:
    """Wrist centre C = p - c4 R e_z (..., 3) (m) of base <- flange poses (..., 4, 4)."""
    T = np.asarray(T, dtype=float)
    return T[..., :3, 3] - geom.c4 * T[..., :3, 2]


def chain(geom: OPWGeometry) -> tuple[list[np.ndarray], list[str], np.ndarray]:
    """Joint placements (at zero, each in the previous joint's frame), axes and the flange.

    ``fk == P1 R_z(th1) P2 R_y(th2) P3 R_y(th3) P4 R_z(th4) P5 R_y(th5) P6 R_z(th6) F``: the
    translations (a1, b, c1), (0, 0, c2), (a2, 0, 0), (0, 0, c3), 0 and the flange (0, 0, c4).
    """
    g = geom

    def tr(x: float, y: float, z: float) -> np.ndarray:
        out = np.eye(4)
        out[:3, 3] = (x, y, z)
        return out

    places = [np.eye(4), tr(g.a1, g.b, g.c1), tr(0, 0, g.c2), tr(g.a2, 0, 0), tr(0, 0, g.c3)]
    return places + [np.eye(4)], ["z", "y", "y", "z", "y", "z"], tr(0, 0, g.c4)


def ik(
    geom: OPWGeometry, T: ArrayLike, branch: int | None = None, *, check: bool = True
) -> NDArray[np.float64]:
    """The eight closed-form branches (..., 8, 6) (rad), or one branch (..., 6).

    Parameters
    ----------
    geom
        Arm geometry.
    T
        Base <- flange poses (..., 4, 4) (m).
    branch
        ``None``: all eight in the order of the module docstring; an index: that row only, the
        same values as its row of the all-branch solve (elementwise the same arithmetic).
    check
        Validate ``T`` (``False`` when the caller already did).

    Returns
    -------
    numpy.ndarray
        Angles wrapped to (-pi, pi]; NaN rows where a branch does not exist or does not reproduce
        ``T`` to ``robots.ur.IK_POS_TOL`` (m) and ``IK_ROT_TOL`` (rad) under :func:`fk`.
    """
    Ta = check_pose(T, "T") if check else np.asarray(T, dtype=np.float64)
    flat = Ta.reshape(-1, 4, 4)
    rows = N_BRANCHES if branch is None else 1
    out = np.empty((flat.shape[0], rows, 6))
    for start in range(0, flat.shape[0], CHUNK):  # blocks that stay in cache (measured 1.5x)
        out[start : start + CHUNK] = _solve(geom, flat[start : start + CHUNK], branch)
    if branch is None:
        return out.reshape(Ta.shape[:-2] + (N_BRANCHES, 6))
    return out.reshape(Ta.shape[:-2] + (6,))


def _solve(geom: OPWGeometry, Ta: NDArray[np.float64], branch: int | None) -> NDArray[np.float64]:
    """The branches ``branch`` selects (all, or one) of poses (n, 4, 4): (n, rows, 6) (rad).

    The fk check runs on the wrist-unflipped rows only: a flipped row (theta4 + pi, -theta5,
    theta6 + pi; the same theta1..theta3) is the same pose exactly (Rz(a + pi) Ry(-b) Rz(c + pi)
    = Rz(a) Ry(b) Rz(c)), so its verdict is its sibling's; this halves the check's cost.
    """
    sel_w, sel_s, sel_e = bit_selectors(branch)
    R = Ta[..., :3, :3]
    C = wrist_centre(geom, Ta)
    th1, u, h = _shoulder(geom, C, sel_s)  # (..., S)
    th2, th3 = _elbow(geom, u, h, sel_e)  # (..., S, E)
    th = _rows(th1, th2, th3, _wrist(R, th1, th2 + th3, sel_w))  # (..., S, E, W, 6)
    ref = th[..., :1, :] if sel_w != [1] else _rows(th1, th2, th3, _wrist(R, th1, th2 + th3, [0]))
    n_se = ref.shape[-4] * ref.shape[-3]
    flat = ref.reshape(ref.shape[:-4] + (n_se, 6))
    ok = rows_on_pose(lambda q: _fk_theta(geom, q), flat, Ta, IK_POS_TOL, IK_ROT_TOL)
    bad = np.broadcast_to(~ok.reshape(ref.shape[:-1]), th.shape[:-1])  # over the wrist axis
    th[bad] = np.nan
    # (..., S, E, W, 6) -> (..., W, S, E, 6): index = 4 b_wrist + 2 b_shoulder + b_elbow
    return np.moveaxis(th, -2, -4).reshape(th.shape[:-4] + (-1, 6))


def _rows(
    th1: NDArray[np.float64],
    th2: NDArray[np.float64],
    th3: NDArray[np.float64],
    wrist: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]],
) -> NDArray[np.float64]:
    """The angles as rows (..., S, E, W, 6), wrapped to (-pi, pi]."""
    th4, th5, th6 = wrist
    th = np.empty(th4.shape + (6,))
    th[..., 0] = th1[..., :, None, None]
    th[..., 1] = th2[..., None]
    th[..., 2] = th3[..., None]
    th[..., 3], th[..., 4], th[..., 5] = th4, th5, th6
    return wrap_angle(th, out=th)


def _shoulder(
    g: OPWGeometry, C: NDArray[np.float64], sel: Selector
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """theta1 (rad) and the planar wrist-centre coordinates (u, h) (m), each (..., S)."""
    cx, cy = C[..., 0], C[..., 1]
    rho2 = cx * cx + cy * cy
    m = np.sqrt(_clip_radicand(rho2 - g.b * g.b, rho2 + g.b * g.b))
    phi = np.arctan2(cy, cx)
    t = np.arctan2(g.b, m)
    th1 = np.stack((phi - t, phi + t - np.pi), axis=-1)[..., sel]
    u = np.stack((m - g.a1, -(m + g.a1)), axis=-1)[..., sel]
    h = np.broadcast_to((C[..., 2] - g.c1)[..., None], u.shape)
    return th1, u, h


def _elbow(
    g: OPWGeometry, u: NDArray[np.float64], h: NDArray[np.float64], sel: Selector
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """theta2 and theta3 (rad), (..., S, E): the planar two-link problem, links c2 and k."""
    c2, k = g.c2, g.k
    D = u * u + h * h
    prod = ((c2 + k) ** 2 - D) * (D - (c2 - k) ** 2)
    S = np.sqrt(_clip_radicand(prod, (D + (c2 + k) ** 2) ** 2))
    sgn = np.array([1.0, -1.0])[sel]  # b_elbow = 0: sin(beta) >= 0
    beta = np.arctan2(S[..., None] * sgn, (D - c2 * c2 - k * k)[..., None])
    k1 = c2 + k * np.cos(beta)
    k2 = k * np.sin(beta)
    ue, he = u[..., None], h[..., None]
    th2 = np.arctan2(ue * k1 - he * k2, he * k1 + ue * k2)
    return th2, beta - g.psi3


def _wrist(
    R: NDArray[np.float64], th1: NDArray[np.float64], th23: NDArray[np.float64], sel: Selector
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """theta4, theta5, theta6 (rad), (..., S, E, W), from E = Ry(-th23) Rz(-th1) R.

    The unflipped wrist (sin theta5 >= 0) by atan2; the flipped one is (theta4 + pi, -theta5,
    theta6 + pi), the same rotation (wrapped by the caller).
    """
    c1, s1 = np.cos(th1)[..., None], np.sin(th1)[..., None]  # (..., S, 1)
    c23, s23 = np.cos(th23), np.sin(th23)  # (..., S, E)

    def rz_rows(j: int) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Rows 0, 1, 2 of Rz(-th1) R at column j, each broadcastable to (..., S, E)."""
        r0 = R[..., 0, j][..., None, None]
        r1 = R[..., 1, j][..., None, None]
        return c1 * r0 + s1 * r1, c1 * r1 - s1 * r0, R[..., 2, j][..., None, None]

    a0, e12, r2 = rz_rows(2)
    e02, e22 = c23 * a0 - s23 * r2, s23 * a0 + c23 * r2
    b0, b1, b2 = rz_rows(0)
    e20 = s23 * b0 + c23 * b2
    d0, d1, d2 = rz_rows(1)
    e21 = s23 * d0 + c23 * d2
    hyp = np.hypot(e02, e12)
    t5 = np.arctan2(hyp, e22)
    t4 = np.arctan2(np.broadcast_to(e12, e02.shape), e02)
    t6 = np.arctan2(e21, -e20)
    singular = hyp < WRIST_EPS
    if np.any(singular):  # th4 = 0: E = Ry(th5) Rz(th6), row 1 = (s6, c6, 0)
        t4 = np.where(singular, 0.0, t4)
        t6 = np.where(singular, np.arctan2(np.broadcast_to(b1, d1.shape), d1), t6)
    th4 = np.stack((t4, t4 + np.pi), axis=-1)[..., sel]
    th5 = np.stack((t5, -t5), axis=-1)[..., sel]
    th6 = np.stack((t6, t6 + np.pi), axis=-1)[..., sel]
    return th4, th5, th6


def branch_of(geom: OPWGeometry, q: ArrayLike) -> NDArray[np.int64]:
    """Row of :func:`ik` (...) that holds the configurations q (..., 6) (rad).

    ``4*b_wrist + 2*b_shoulder + b_elbow`` as in the module docstring; on the singular sets
    (cx1 = 0, sin = 0) the '0' choice.
    """
    qa = _as_q(q)
    cx1, _ = _arm_position(geom, qa[..., 1], qa[..., 1] + qa[..., 2])
    b_s = (cx1 < 0).astype(np.int64)
    b_e = (np.sin(qa[..., 2] + geom.psi3) < 0).astype(np.int64)
    b_w = (np.sin(qa[..., 4]) < 0).astype(np.int64)
    return 4 * b_w + 2 * b_s + b_e

"""Closed-form kinematics of the SRS 7-axis spray arm of seed 000, parameterised by the arm angle.

Seed 000 (Liu, Liu, Liu, *Machines* 2025), Sec. 3.3.  Standard DH, Table 4::

    joint   alpha    a    d
      1     -pi/2    0    l_bs
      2     +pi/2    0    0
      3     -pi/2    0    l_se
      4     +pi/2    0    0
      5     -pi/2    0    l_ew
      6     +pi/2    0    0
      7      0       0    l_wt          (theta_i = q_i, no offsets)

Everything here is expressed in the DH base frame (frame 0) and ends at the flange (frame 7).
Mount and tool transforms belong to the caller.

Structure used throughout
-------------------------
Because ``Rx(-pi/2) Rz(t) Rx(+pi/2) = Ry(t)``, the DH chain collapses to

    R_0^7 = Rz(q1) Ry(q2) Rz(q3) Ry(q4) Rz(q5) Ry(q6) Rz(q7),

a spherical shoulder (z-y-z), an elbow (y) and a spherical wrist (z-y-z).  The DH rotation of
frame 3 is ``R_0^3 = Rz1 Ry2 Rz3 Rx(-pi/2)`` (columns ``[P1, -P3, P2]`` of ``P = Rz1 Ry2 Rz3``),
and ``R_0^4 = Rz1 Ry2 Rz3 Ry4``, ``R_4^7 = Rz5 Ry6 Rz7``.

Arm angle (seed 000, Sec. 3.3 and eq. 25)
-----------------------------------------
``psi`` is the angle from the reference plane to the actual shoulder-elbow-wrist plane, positive
by the right-hand rule about the shoulder->wrist unit vector ``u``; ``R_psi = Rodrigues(u, psi)``
(eq. 21) maps the reference elbow onto the actual one.  The reference plane is that of the
solution with ``q3 = 0`` and the same ``q4``.  Two such solutions exist; this module uses the one
with ``q1' = atan2(L_y, L_x)``, ``L`` the shoulder->wrist vector (eq. 19): the reference shoulder
azimuth points at the wrist and ``q2'`` follows uniquely.  When the wrist lies on the joint-1
axis (``L_x = L_y = 0``) the reference plane is undefined and ``q1' = 0`` is used (fallback: the
results stay finite, but ``psi`` jumps there).

Branches and singular sets
--------------------------
``ik`` returns all 8 solutions in the fixed order ``branch = 4*b2 + 2*b4 + b6`` with ``b2 = 0`` iff
``q2 >= 0`` (shoulder), ``b4 = 0`` iff ``q4 >= 0`` (elbow), ``b6 = 0`` iff ``q6 >= 0`` (wrist).
Without joint limits either all 8 exist (wrist point within reach) or none (NaN rows).  At
``sin q2 = 0`` (``sin q6 = 0``) only ``q1 +- q3`` (``q5 +- q7``) is determined; ``q1`` (``q5``) is
then the ``atan2`` of rounding noise (or 0) and ``q3`` (``q7``) completes the pose exactly.  Near
``q4 = 0`` the recovered ``q4`` carries an error ~ ``1e-16 / |q4|`` rad (the wrist distance is
quadratic in ``q4`` there); the pose is still reproduced.

Departures from the printed equations (and why)
-----------------------------------------------
* eq. 4, ``T_7^6``: third row ``0 0 1 l_wt`` (eq. 3 with ``alpha_7 = 0``), not ``0 1 1 l_wt``.
* eq. 31: ``Z_S = (I + K^2) R_0^3'``, not ``(I + K) R_0^3'`` (SEED-NOTES), so that
  ``R_psi = sin(psi) K + cos(psi) (-K^2) + (I + K^2)``.
* eqs. 27-28: ``q4 = atan2(+-sin q4, cos q4)`` with ``cos q4 = -cos(theta4')`` and ``sin q4`` from
  a factored, cancellation-free form of ``1 - cos^2`` (``acos`` loses precision near 0 and pi).
* eqs. 32-34 agree with this DH table (``-R_0^3[:, 1] = (c1 s2, s1 s2, c2)``) and are used as
  ``atan2`` forms; ``q3`` is taken from the residual ``(Rz1 Ry2)^T R_0^3`` instead of eq. 34 so
  that the returned angles reproduce ``R_0^3`` even when ``sin q2`` is tiny.
* eqs. 35-37: the printed sign pattern is not self-consistent (eq. 35 mixes ``+S X`` and ``-C Y``,
  eq. 37 mixes ``-S X`` and ``+C Y``).  With ``M = R_4^7 = sin(psi) A_w + cos(psi) B_w + C_w`` this
  DH table gives ``q5 = atan2(M23, M13)``, ``q6 = atan2(+-sqrt(M13^2 + M23^2), M33)`` and ``q7``
  from the residual ``(Rz5 Ry6)^T M`` (equal to ``atan2(M32, -M31)`` away from ``q6 = 0``, exact
  at it).  ``M`` is evaluated as ``(R_0^3 R_3^4)^T R_0^7``: the same linear form in
  ``(sin psi, cos psi)`` with one matrix product instead of three.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from robots.branches import check_branch
from robots.errors import InputError, PoseError

__all__ = [
    "SRSGeometry",
    "SEED_000_GEOMETRY",
    "frames",
    "fk",
    "ik",
    "arm_angle",
    "branch_of",
    "psi_intervals",
    "elbow_wrist_points",
]

# assumption: a wrist point outside reach by less than this in sin^2(q4) (dimensionless, ~3e-13 m
# in distance for the seed-000 lengths) is treated as on the boundary, so that FK poses of
# fully stretched/folded configurations stay solvable despite rounding.
_REACH_TOL = 1e-12
# assumption: tolerance on |R^T R - I| (max entry) and on the bottom row of a pose.
_ORTHO_TOL = 1e-6
_BOTTOM_TOL = 1e-9
# assumption: psi grid size of psi_intervals (2048 cells over 2 pi, ~3.1e-3 rad each).
_PSI_GRID = 2048


@dataclass(frozen=True)
class SRSGeometry:
    """Link lengths of the SRS arm (seed 000, Table 4 / Fig. 4).

    Parameters
    ----------
    l_bs
        Base to shoulder, DH ``d_1`` (m).
    l_se
        Shoulder to elbow, DH ``d_3`` (m).
    l_ew
        Elbow to wrist, DH ``d_5`` (m).
    l_wt
        Wrist to flange, DH ``d_7`` (m).
    """

    l_bs: float
    l_se: float
    l_ew: float
    l_wt: float

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            try:
                x = float(value)
            except (TypeError, ValueError):
                raise InputError(
                    f"expected a positive finite length in m, found {value!r}",
                    source="SRSGeometry",
                    where=f.name,
                ) from None
            if not (math.isfinite(x) and x > 0.0):
                raise InputError(
                    f"expected a positive finite length in m, found {x!r}",
                    source="SRSGeometry",
                    where=f.name,
                )
            object.__setattr__(self, f.name, x)


# seed 000, Sec. 3.3 (text under Table 4): l_bs = 422, l_se = 760, l_ew = 516, l_wt = 360 mm.
SEED_000_GEOMETRY = SRSGeometry(l_bs=0.422, l_se=0.760, l_ew=0.516, l_wt=0.360)


# ----------------------------------------------------------------------------------------------
# Input validation
# ----------------------------------------------------------------------------------------------


def _check_geom(geom: Any) -> SRSGeometry:
    if not isinstance(geom, SRSGeometry):
        raise InputError(f"expected an SRSGeometry, found {type(geom).__name__}", where="geom")
    return geom


def _as_q(q: Any, name: str = "q") -> np.ndarray:
    try:
        a = np.asarray(q, dtype=float)
    except (TypeError, ValueError):
        raise InputError(
            f"expected a real array of shape (..., 7) in rad, found {q!r}", where=name
        ) from None
    if a.ndim < 1 or a.shape[-1] != 7:
        raise InputError(f"expected shape (..., 7) in rad, found shape {a.shape}", where=name)
    if not np.all(np.isfinite(a)):
        raise InputError("expected finite joint angles, found NaN or inf", where=name)
    return a


def _as_pose(T: Any, name: str = "T") -> np.ndarray:
    """Validate a batch of homogeneous transforms (..., 4, 4)."""
    try:
        a = np.asarray(T, dtype=float)
    except (TypeError, ValueError):
        raise PoseError(
            f"expected a real array of shape (..., 4, 4), found {T!r}", where=name
        ) from None
    if a.ndim < 2 or a.shape[-2:] != (4, 4):
        raise PoseError(f"expected shape (..., 4, 4), found shape {a.shape}", where=name)
    if not np.all(np.isfinite(a)):
        raise PoseError("expected a finite transform, found NaN or inf", where=name)
    bottom = a[..., 3, :] - np.array([0.0, 0.0, 0.0, 1.0])
    if a.size and np.max(np.abs(bottom)) > _BOTTOM_TOL:
        raise PoseError(
            f"expected bottom row [0, 0, 0, 1], found max deviation {np.max(np.abs(bottom)):.3g}",
            where=name,
        )
    if a.size:
        c = np.moveaxis(a[..., :3, :3], (-2, -1), (0, 1))
        cols = [(c[0, j], c[1, j], c[2, j]) for j in range(3)]
        err = 0.0
        for i in range(3):
            for j in range(i, 3):
                dot = cols[i][0] * cols[j][0] + cols[i][1] * cols[j][1] + cols[i][2] * cols[j][2]
                err = max(err, float(np.max(np.abs(dot - (1.0 if i == j else 0.0)))))
        x, y, z = cols
        det = (
            (x[1] * y[2] - x[2] * y[1]) * z[0]
            + (x[2] * y[0] - x[0] * y[2]) * z[1]
            + (x[0] * y[1] - x[1] * y[0]) * z[2]
        )
        if err > _ORTHO_TOL or np.any(det <= 0.0):
            raise PoseError(
                f"expected a proper rotation block (|R^T R - I| <= {_ORTHO_TOL:g}, "
                f"det > 0), found |R^T R - I| = {err:.3g}, min det = {np.min(det):.3g}",
                where=name,
            )
    return a


def _pose_py(T: np.ndarray, name: str = "T") -> list[list[float]]:
    """Scalar-path validation of one (4, 4) pose; same rules as :func:`_as_pose`."""
    t = T.tolist()
    flat = t[0] + t[1] + t[2] + t[3]
    if not all(math.isfinite(x) for x in flat):
        raise PoseError("expected a finite transform, found NaN or inf", where=name)
    dev = max(abs(t[3][0]), abs(t[3][1]), abs(t[3][2]), abs(t[3][3] - 1.0))
    if dev > _BOTTOM_TOL:
        raise PoseError(
            f"expected bottom row [0, 0, 0, 1], found max deviation {dev:.3g}", where=name
        )
    c = [(t[0][j], t[1][j], t[2][j]) for j in range(3)]
    err = 0.0
    for i in range(3):
        for j in range(i, 3):
            dot = c[i][0] * c[j][0] + c[i][1] * c[j][1] + c[i][2] * c[j][2]
            err = max(err, abs(dot - (1.0 if i == j else 0.0)))
    a, b, e = c
    det = (
        (a[1] * b[2] - a[2] * b[1]) * e[0]
        + (a[2] * b[0] - a[0] * b[2]) * e[1]
        + (a[0] * b[1] - a[1] * b[0]) * e[2]
    )
    if err > _ORTHO_TOL or det <= 0.0:
        raise PoseError(
            f"expected a proper rotation block (|R^T R - I| <= {_ORTHO_TOL:g}, "
            f"det > 0), found |R^T R - I| = {err:.3g}, det = {det:.3g}",
            where=name,
        )
    return t


def _as_psi(psi: Any) -> np.ndarray:
    try:
        a = np.asarray(psi, dtype=float)
    except (TypeError, ValueError):
        raise InputError(
            f"expected a real array of arm angles in rad, found {psi!r}", where="psi"
        ) from None
    if not np.all(np.isfinite(a)):
        raise InputError("expected finite arm angles, found NaN or inf", where="psi")
    return a


# ----------------------------------------------------------------------------------------------
# Arithmetic back-ends: the same core code runs on Python floats (single-pose fast path) and on
# numpy arrays (batched path).  Only +, -, *, / and sqrt (all correctly rounded in both) appear in
# the core; atan2 is applied once at the end with numpy in both paths, so results are identical.
# ----------------------------------------------------------------------------------------------


class _NumpyOps:
    sqrt = staticmethod(np.sqrt)

    @staticmethod
    def unit2(x: Any, y: Any) -> tuple[Any, Any]:
        """(x, y) / |(x, y)|, or (1, 0) where the norm is 0 (direction fallback)."""
        r = np.sqrt(x * x + y * y)
        ok = r > 0.0
        rs = np.where(ok, r, 1.0)
        return np.where(ok, x / rs, 1.0), np.where(ok, y / rs, 0.0)

    @staticmethod
    def pos(x: Any) -> Any:
        return np.where(x > 0.0, x, 0.0)

    @staticmethod
    def safe(x: Any) -> Any:
        return np.where(x > 0.0, x, 1.0)


class _ScalarOps:
    sqrt = staticmethod(math.sqrt)

    @staticmethod
    def unit2(x: float, y: float) -> tuple[float, float]:
        r = math.sqrt(x * x + y * y)
        if r > 0.0:
            return x / r, y / r
        return 1.0, 0.0

    @staticmethod
    def pos(x: float) -> float:
        return x if x > 0.0 else 0.0

    @staticmethod
    def safe(x: float) -> float:
        return x if x > 0.0 else 1.0


def _abc(ns: Any, l_se: float, l_ew: float, L: tuple, u: tuple, c4: Any, s4: Any) -> tuple:
    """Reference shoulder rotation and the seed's A/B/C matrices (eqs. 25, 29-31 corrected).

    Parameters
    ----------
    L, u
        Shoulder->wrist vector (m) and its unit vector, 3-tuples.
    c4, s4
        cos and (signed) sin of q4.

    Returns
    -------
    (As, Bs, Cs)
        9-tuples (row-major) with ``R_0^3(psi) = sin(psi) As + cos(psi) Bs + Cs`` (DH frame 3).
    """
    Lx, Ly, Lz = L
    ux, uy, uz = u
    # Reference q1' = atan2(L_y, L_x), fallback q1' = 0 on the joint-1 axis (module docstring).
    c1, s1 = ns.unit2(Lx, Ly)
    rho = ns.sqrt(Lx * Lx + Ly * Ly)
    # Wrist in the frame after Rz(q1')Ry(q2') for q3 = 0: v = (l_ew s4, 0, l_se + l_ew c4);
    # q2' rotates v onto (rho, 0, L_z) (no trig needed).
    vx = l_ew * s4
    vz = l_se + l_ew * c4
    c2, s2 = ns.unit2(rho * vx + Lz * vz, rho * vz - Lz * vx)
    # DH R_0^3' = Rz(q1') Ry(q2') Rx(-pi/2): columns [P1, -P3, P2].
    R = (c1 * c2, -c1 * s2, -s1, s1 * c2, -s1 * s2, c1, -s2, -c2, 0.0)
    # eq. 29: As = K R' (K v = u x v, column by column); eq. 30: Bs = -K^2 R' = -K As;
    # eq. 31 (corrected): Cs = (I + K^2) R' = R' - Bs.
    A = [0.0] * 9
    B = [0.0] * 9
    for j in range(3):
        vx_, vy_, vz_ = R[j], R[3 + j], R[6 + j]
        ax = uy * vz_ - uz * vy_
        ay = uz * vx_ - ux * vz_
        az = ux * vy_ - uy * vx_
        A[j], A[3 + j], A[6 + j] = ax, ay, az
        B[j] = uz * ay - uy * az
        B[3 + j] = ux * az - uz * ax
        B[6 + j] = uy * ax - ux * ay
    C = tuple(R[k] - B[k] for k in range(9))
    return tuple(A), tuple(B), C


def _pre(
    ns: Any, g: SRSGeometry, R: tuple, p: tuple, elbow_signs: tuple[float, ...] = (1.0, -1.0)
) -> tuple:
    """psi-independent part of the IK for target rotation ``R`` (9-tuple) and position ``p``.

    ``elbow_signs`` lists the elbows to solve: +1 for ``b4 = 0`` (q4 >= 0), -1 for ``b4 = 1``.
    """
    l_bs, l_se, l_ew, l_wt = g.l_bs, g.l_se, g.l_ew, g.l_wt
    r13, r23, r33 = R[2], R[5], R[8]
    # eq. 18: wrist point; eqs. 19-20: shoulder->wrist vector (shoulder at (0, 0, l_bs)).
    Lx = p[0] - l_wt * r13
    Ly = p[1] - l_wt * r23
    Lz = p[2] - l_wt * r33 - l_bs
    d2 = Lx * Lx + Ly * Ly + Lz * Lz
    d = ns.sqrt(d2)
    # eqs. 26-28: cos q4 = -cos(theta4') = (|L|^2 - l_se^2 - l_ew^2) / (2 l_se l_ew);
    # sin^2 q4 = (1 - c)(1 + c) in factored form (no cancellation near q4 = 0 or pi).
    k = 2.0 * l_se * l_ew
    lsum = l_se + l_ew
    ldif = l_se - l_ew
    c4 = (d2 - l_se * l_se - l_ew * l_ew) / k
    s4sq = ((lsum - d) * (lsum + d)) * ((d - ldif) * (d + ldif)) / (k * k)
    valid = (s4sq >= -_REACH_TOL) & (d > 0.0)
    s4 = ns.sqrt(ns.pos(s4sq))
    c4, s4 = ns.unit2(c4, s4)
    ds = ns.safe(d)
    u = (Lx / ds, Ly / ds, Lz / ds)  # eq. 24
    L = (Lx, Ly, Lz)
    elbows = []
    for e in elbow_signs:  # b4 = 0 (q4 >= 0), b4 = 1 (q4 < 0)
        s4e = e * s4
        elbows.append((c4, s4e, _abc(ns, l_se, l_ew, L, u, c4, s4e)))
    return valid, elbows


def _post(ns: Any, elbows: list, sp: Any, cp: Any, R: tuple) -> list:
    """Joint-angle atan2 arguments for both elbows at arm angle (sin, cos) = (sp, cp).

    Returns, per elbow, ``[(y1, x1), (y2, x2), (y3, x3), (y4, x4), (y5, x5), (y6, x6), (y7, x7)]``
    for ``b2 = b6 = 0``; the ``b = 1`` partners are formed in :func:`_assemble_np`.
    """
    t11, t12, t13, t21, t22, t23, t31, t32, t33 = R
    out = []
    for c4, s4, (A, B, C) in elbows:
        # eq. 25 with eqs. 29-31: R_0^3 = sin(psi) As + cos(psi) Bs + Cs.
        m = [sp * A[i] + cp * B[i] + C[i] for i in range(9)]
        m11, m12, m13, m21, m22, m23, m31, m32, m33 = m
        # eqs. 32-33: -R_0^3[:, 1] = (c1 s2, s1 s2, c2).
        x1, y1, z2 = -m12, -m22, -m32
        c1, s1 = ns.unit2(x1, y1)
        rho2 = ns.sqrt(x1 * x1 + y1 * y1)
        # q3 from (Rz1 e_y)^T R_0^3 = (s3, 0, c3) (departure from eq. 34: exact when s2 ~ 0).
        y3 = c1 * m21 - s1 * m11
        x3 = c1 * m23 - s1 * m13
        # R_0^4 = R_0^3 R_3^4, R_3^4 = [[c4, 0, s4], [s4, 0, -c4], [0, 1, 0]] (eq. 4).
        a1 = c4 * m11 + s4 * m12
        a2 = c4 * m21 + s4 * m22
        a3 = c4 * m31 + s4 * m32
        b1, b2, b3 = m13, m23, m33
        e1 = s4 * m11 - c4 * m12
        e2 = s4 * m21 - c4 * m22
        e3 = s4 * m31 - c4 * m32
        # M = R_4^7 = (R_0^4)^T R_0^7 = Rz5 Ry6 Rz7 (= sin(psi) A_w + cos(psi) B_w + C_w).
        M11 = a1 * t11 + a2 * t21 + a3 * t31
        M12 = a1 * t12 + a2 * t22 + a3 * t32
        M13 = a1 * t13 + a2 * t23 + a3 * t33
        M21 = b1 * t11 + b2 * t21 + b3 * t31
        M22 = b1 * t12 + b2 * t22 + b3 * t32
        M23 = b1 * t13 + b2 * t23 + b3 * t33
        M33 = e1 * t13 + e2 * t23 + e3 * t33
        # eqs. 35-36 (signs re-derived): M[:, 2] = (c5 s6, s5 s6, c6).
        c5, s5 = ns.unit2(M13, M23)
        rho6 = ns.sqrt(M13 * M13 + M23 * M23)
        # q7 from (Rz5 e_y)^T M = (s7, c7, 0) (departure from eq. 37: exact when s6 ~ 0).
        y7 = c5 * M21 - s5 * M11
        x7 = c5 * M22 - s5 * M12
        out.append([(s1, c1), (rho2, z2), (y3, x3), (s4, c4), (s5, c5), (rho6, M33), (y7, x7)])
    return out


# The b = 1 partner of a joint is atan2(-y, -x) = theta -+ pi for q1, q3, q5, q7 and
# atan2(-y, x) = -theta for q2, q6 (q4's sign is the elbow choice, made before).  Both paths form
# it from theta by these identities (4x fewer atan2 calls; <= 1 ulp of pi from the atan2 value).
_PLUS_PI_FLIP = (True, False, True, False, True, False, True)


def _gather_index() -> np.ndarray:
    """Map (branch, joint) -> index into [theta(e=0), theta(e=1), flip(e=0), flip(e=1)] (28)."""
    idx = []
    for b2 in range(2):
        for e in range(2):
            for b6 in range(2):
                for j in range(7):
                    flip = b2 if j < 3 else (b6 if j > 3 else 0)
                    idx.append(14 * flip + 7 * e + j)
    return np.array(idx, dtype=np.intp)


_GATHER = _gather_index()
_GATHER_PY = tuple(_GATHER.tolist())
_FLIP_ROWS = np.array(_PLUS_PI_FLIP * 2)[:, None]


def _assemble_np(pairs: list, shape: tuple) -> np.ndarray:
    """atan2 of the 14 distinct arguments, expanded to all branches: (*shape, 8, 7)."""
    n = math.prod(shape)
    Y = np.empty((14,) + shape)
    X = np.empty((14,) + shape)
    for e in range(2):
        for j in range(7):
            Y[7 * e + j], X[7 * e + j] = pairs[e][j]
    both = np.empty((28, n))
    th = both[:14]
    np.arctan2(Y.reshape(14, n), X.reshape(14, n), out=th)
    _wrap_in_place(th)
    both[14:] = np.where(_FLIP_ROWS, np.where(th > 0.0, th - math.pi, th + math.pi), -th)
    _wrap_in_place(both[14:])
    # Contiguous transpose of the 28 distinct values, then one gather (fast in numpy).
    out = np.take(np.ascontiguousarray(both.T), _GATHER, axis=1)
    return out.reshape(shape + (8, 7))


def _assemble_branch_np(pair: list, shape: tuple, b2: int, b6: int) -> np.ndarray:
    """atan2 of one elbow's 7 arguments, flipped for shoulder ``b2`` and wrist ``b6``: (*shape, 7).

    The same formulas as :func:`_assemble_np`, evaluated for one branch only (identical values).
    """
    n = math.prod(shape)
    Y = np.empty((7,) + shape)
    X = np.empty((7,) + shape)
    for j in range(7):
        Y[j], X[j] = pair[j]
    th = np.arctan2(Y.reshape(7, n), X.reshape(7, n))
    _wrap_in_place(th)
    rows = [j for j in range(7) if (b2 and j < 3) or (b6 and j > 3)]
    if rows:
        sub = th[rows]
        flip = np.where(_FLIP_ROWS[rows], np.where(sub > 0.0, sub - math.pi, sub + math.pi), -sub)
        th[rows] = _wrap_in_place(flip)
    return np.ascontiguousarray(th.T).reshape(shape + (7,))


def _assemble_py(pairs: list) -> np.ndarray:
    """Scalar-path twin of :func:`_assemble_np` (one numpy atan2 call, identical values)."""
    ys = [pairs[e][j][0] for e in range(2) for j in range(7)]
    xs = [pairs[e][j][1] for e in range(2) for j in range(7)]
    th = np.arctan2(np.array(ys), np.array(xs)).tolist()
    th = [math.pi if t <= -math.pi else t for t in th]
    fl = []
    for k, t in enumerate(th):
        if _PLUS_PI_FLIP[k % 7]:
            f = t - math.pi if t > 0.0 else t + math.pi
        else:
            f = -t
        fl.append(math.pi if f <= -math.pi else f)
    both = th + fl
    return np.array([both[i] for i in _GATHER_PY]).reshape(8, 7)


def _wrap_in_place(q: np.ndarray) -> np.ndarray:
    """atan2 gives [-pi, pi]; map the single value -pi to +pi so angles lie in (-pi, pi]."""
    q[q <= -math.pi] = math.pi
    return q


def _rot_components(T: np.ndarray) -> tuple[tuple, tuple]:
    """Contiguous 9 rotation and 3 position component arrays of a (..., 4, 4) batch."""
    c = np.ascontiguousarray(np.moveaxis(T[..., :3, :], (-2, -1), (0, 1)))
    R = (c[0, 0], c[0, 1], c[0, 2], c[1, 0], c[1, 1], c[1, 2], c[2, 0], c[2, 1], c[2, 2])
    return R, (c[0, 3], c[1, 3], c[2, 3])


# ----------------------------------------------------------------------------------------------
# Public API
# ----------------------------------------------------------------------------------------------


def ik(
    geom: SRSGeometry, T: Any, psi: Any, branch: int | None = None, *, check: bool = True
) -> np.ndarray:
    """Closed-form arm-angle inverse kinematics, all 8 branches (seed 000, eqs. 18-37).

    Parameters
    ----------
    geom
        Link lengths.
    T
        Flange pose(s) in the DH base frame, shape (..., 4, 4) (m).
    psi
        Arm angle(s) (rad), broadcast against the batch shape of ``T``.
    branch
        ``None``: every branch.  An index ``4*b2 + 2*b4 + b6``: that branch only (one elbow is
        solved instead of two: what a path follower holding its configuration needs).
    check
        Validate ``T`` (shape, finite, proper rigid transform).  ``False`` is for a caller that
        built ``T`` from transforms it has validated itself (:class:`robots.model.Robot`).

    Returns
    -------
    numpy.ndarray
        Joint angles, shape (*batch, 8, 7) (rad) in (-pi, pi]; row ``4*b2 + 2*b4 + b6`` is the
        branch (see module docstring).  All rows are NaN when the wrist point is out of reach.
        With ``branch``: shape (*batch, 7), equal to that row.

    Raises
    ------
    PoseError
        ``T`` is not a finite proper homogeneous transform of shape (..., 4, 4).
    InputError
        ``psi`` is not finite or does not broadcast with ``T``.
    """
    g = _check_geom(geom)
    try:
        Ta = np.asarray(T, dtype=float)
    except (TypeError, ValueError):
        raise PoseError(
            f"expected a real array of shape (..., 4, 4), found {T!r}", where="T"
        ) from None
    psa = _as_psi(psi)
    b = check_branch(branch)
    if Ta.shape == (4, 4) and psa.ndim == 0:
        q1 = _ik_single(g, Ta, float(psa))
        return q1 if b is None else q1[b].copy()
    if check:
        Ta = _as_pose(Ta)
    try:
        shape = np.broadcast_shapes(Ta.shape[:-2], psa.shape)
    except ValueError:
        raise InputError(
            f"expected psi broadcastable to the pose batch shape {Ta.shape[:-2]}, "
            f"found shape {psa.shape}",
            where="psi",
        ) from None
    R, p = _rot_components(Ta)
    if b is not None:
        valid, elbows = _pre(_NumpyOps, g, R, p, (-1.0,) if (b >> 1) & 1 else (1.0,))
        pairs = _post(_NumpyOps, elbows, np.sin(psa), np.cos(psa), R)
        q = _assemble_branch_np(pairs[0], shape, (b >> 2) & 1, b & 1)
        if not np.all(valid):
            q[~np.broadcast_to(valid, shape)] = np.nan
        return q
    valid, elbows = _pre(_NumpyOps, g, R, p)
    pairs = _post(_NumpyOps, elbows, np.sin(psa), np.cos(psa), R)
    q = _assemble_np(pairs, shape)
    if not np.all(valid):
        q[~np.broadcast_to(valid, shape)] = np.nan
    return q


def _ik_single(g: SRSGeometry, T: np.ndarray, psi: float) -> np.ndarray:
    """Single-pose fast path of :func:`ik` (Python floats; identical results)."""
    t = _pose_py(T)
    R = (t[0][0], t[0][1], t[0][2], t[1][0], t[1][1], t[1][2], t[2][0], t[2][1], t[2][2])
    p = (t[0][3], t[1][3], t[2][3])
    valid, elbows = _pre(_ScalarOps, g, R, p)
    if not valid:
        return np.full((8, 7), np.nan)
    sc = np.array([psi, psi])
    sp = float(np.sin(sc[:1])[0])  # numpy sin/cos as in the batched path
    cp = float(np.cos(sc[1:])[0])
    pairs = _post(_ScalarOps, elbows, sp, cp, R)
    return _assemble_py(pairs)


def branch_of(q: Any) -> np.ndarray:
    """Branch index ``4*b2 + 2*b4 + b6`` of configuration(s) ``q`` (..., 7) (rad).

    The signs are taken after wrapping each angle to (-pi, pi]; ``b = 0`` for an angle >= 0.
    """
    a = _as_q(q)
    w = math.pi - np.mod(math.pi - a[..., 1:6:2], 2.0 * math.pi)
    neg = (w < 0.0).astype(np.int64)
    return 4 * neg[..., 0] + 2 * neg[..., 1] + neg[..., 2]


def _chain(q: np.ndarray) -> tuple[list, np.ndarray, np.ndarray]:
    """Columns of P_i = Rz1 Ry2 ... (i factors), i = 1..7, each as a (..., 3, 3) array."""
    c = np.cos(q)
    s = np.sin(q)
    Ps = []
    # P_1 = Rz(q1)
    c1, s1 = c[..., 0], s[..., 0]
    z = np.zeros_like(c1)
    o = np.ones_like(c1)
    P = np.stack(
        [np.stack([c1, -s1, z], -1), np.stack([s1, c1, z], -1), np.stack([z, z, o], -1)], -2
    )
    Ps.append(P)
    for i in range(1, 7):
        ci = c[..., i, None]
        si = s[..., i, None]
        Q = np.empty_like(P)
        if i % 2 == 1:  # P Ry: col1' = c P1 - s P3, col3' = s P1 + c P3
            Q[..., 0] = ci * P[..., 0] - si * P[..., 2]
            Q[..., 1] = P[..., 1]
            Q[..., 2] = si * P[..., 0] + ci * P[..., 2]
        else:  # P Rz: col1' = c P1 + s P2, col2' = -s P1 + c P2
            Q[..., 0] = ci * P[..., 0] + si * P[..., 1]
            Q[..., 1] = ci * P[..., 1] - si * P[..., 0]
            Q[..., 2] = P[..., 2]
        P = Q
        Ps.append(P)
    return Ps, c, s


def fk(geom: SRSGeometry, q: Any) -> np.ndarray:
    """Flange pose in the DH base frame (seed 000, eq. 5), batched.

    Parameters
    ----------
    geom
        Link lengths.
    q
        Joint angles, shape (..., 7) (rad).

    Returns
    -------
    numpy.ndarray
        ``T_0^7``, shape (..., 4, 4) (m).
    """
    g = _check_geom(geom)
    a = _as_q(q)
    c = np.cos(a)
    s = np.sin(a)
    c1, s1, c2, s2 = c[..., 0], s[..., 0], c[..., 1], s[..., 1]
    shape = a.shape[:-1]
    # Rz1 Ry2 in closed form, then right-multiply the remaining factors column-wise.
    P1 = np.stack([c1 * c2, s1 * c2, -s2], -1)
    P2 = np.stack([-s1, c1, np.zeros_like(c1)], -1)
    P3 = np.stack([c1 * s2, s1 * s2, c2], -1)
    z2 = P3
    pos = g.l_se * z2
    z4 = None
    for i in range(2, 7):
        ci = c[..., i, None]
        si = s[..., i, None]
        if i % 2 == 0:  # Rz(q3), Rz(q5), Rz(q7)
            P1, P2 = ci * P1 + si * P2, ci * P2 - si * P1
        else:  # Ry(q4), Ry(q6)
            P1, P3 = ci * P1 - si * P3, si * P1 + ci * P3
            if z4 is None:
                z4 = P3
                pos = pos + g.l_ew * z4
            else:
                pos = pos + g.l_wt * P3  # z6 = z7
    out = np.zeros(shape + (4, 4))
    out[..., :3, 0] = P1
    out[..., :3, 1] = P2
    out[..., :3, 2] = P3
    out[..., :3, 3] = pos
    out[..., 2, 3] += g.l_bs
    out[..., 3, 3] = 1.0
    return out


def frames(geom: SRSGeometry, q: Any) -> np.ndarray:
    """All DH frames 0..7 w.r.t. frame 0 (seed 000, eqs. 3-4, Table 4).

    Parameters
    ----------
    geom
        Link lengths.
    q
        Joint angles, shape (..., 7) (rad).

    Returns
    -------
    numpy.ndarray
        ``T_0^i`` for i = 0..7, shape (..., 8, 4, 4) (m); frame 0 is the identity.
    """
    g = _check_geom(geom)
    a = _as_q(q)
    Ps, _, _ = _chain(a)
    shape = a.shape[:-1]
    out = np.zeros(shape + (8, 4, 4))
    out[..., :, 3, 3] = 1.0
    out[..., 0, :3, :3] = np.eye(3)
    origin = np.zeros(shape + (3,))
    origin[..., 2] = g.l_bs
    d_next = {2: g.l_se, 4: g.l_ew, 6: g.l_wt}  # Table 4: d_3, d_5, d_7 along z_2, z_4, z_6
    for i in range(1, 8):
        P = Ps[i - 1]
        if i in (1, 3, 5):  # alpha_i = -pi/2 leaves an extra Rx(-pi/2): columns [P1, -P3, P2]
            out[..., i, :3, 0] = P[..., 0]
            out[..., i, :3, 1] = -P[..., 2]
            out[..., i, :3, 2] = P[..., 1]
        else:
            out[..., i, :3, :3] = P
        out[..., i, :3, 3] = origin
        if i in d_next:  # o_{i+1} = o_i + d_{i+1} z_i
            origin = origin + d_next[i] * P[..., 2]
    return out


def elbow_wrist_points(geom: SRSGeometry, q: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Shoulder, elbow and wrist centres in the DH base frame.

    Parameters
    ----------
    geom
        Link lengths.
    q
        Joint angles, shape (..., 7) (rad).

    Returns
    -------
    (shoulder, elbow, wrist)
        Each of shape (..., 3) (m): DH origins of frames 1, 3 and 5.
    """
    g = _check_geom(geom)
    a = _as_q(q)
    c = np.cos(a[..., :4])
    s = np.sin(a[..., :4])
    c1, c2, c3, c4 = (c[..., i] for i in range(4))
    s1, s2, s3, s4 = (s[..., i] for i in range(4))
    shoulder = np.zeros(a.shape[:-1] + (3,))
    shoulder[..., 2] = g.l_bs
    z2 = np.stack([c1 * s2, s1 * s2, c2], -1)
    elbow = shoulder + g.l_se * z2
    # z4 = Rz1 Ry2 Rz3 (s4, 0, c4)
    x, y, zz = c3 * s4, s3 * s4, c4
    X = c2 * x + s2 * zz
    Z = -s2 * x + c2 * zz
    z4 = np.stack([c1 * X - s1 * y, s1 * X + c1 * y, Z], -1)
    wrist = elbow + g.l_ew * z4
    return shoulder, elbow, wrist


def arm_angle(geom: SRSGeometry, q: Any) -> np.ndarray:
    """Arm angle psi of configuration(s) ``q``, consistent with :func:`ik` (rad).

    With ``R_0^3(psi) = sin(psi) As + cos(psi) Bs + Cs`` (eqs. 25, 29-31) and the Frobenius
    relations ``<As, As> = <Bs, Bs> = 2``, ``<As, Bs> = <As, Cs> = <Bs, Cs> = 0`` (``K^3 = -K``),
    ``psi = atan2(<R_0^3, As>, <R_0^3, Bs>)``.  The reference plane uses the configuration's own q4.

    Parameters
    ----------
    geom
        Link lengths.
    q
        Joint angles, shape (..., 7) (rad).

    Returns
    -------
    numpy.ndarray
        psi, shape (...) (rad) in (-pi, pi].  Undefined (but finite) when the wrist is on the
        joint-1 axis (fallback reference) or at the shoulder.
    """
    g = _check_geom(geom)
    a = _as_q(q)
    shoulder, elbow, wrist = elbow_wrist_points(g, a)
    Lv = wrist - shoulder
    L = (Lv[..., 0], Lv[..., 1], Lv[..., 2])
    d = _NumpyOps.safe(np.sqrt(L[0] * L[0] + L[1] * L[1] + L[2] * L[2]))
    u = (L[0] / d, L[1] / d, L[2] / d)
    A, B, _ = _abc(_NumpyOps, g.l_se, g.l_ew, L, u, np.cos(a[..., 3]), np.sin(a[..., 3]))
    # DH R_0^3 = [P1, -P3, P2] with P = Rz1 Ry2 Rz3.
    c = np.cos(a[..., :3])
    s = np.sin(a[..., :3])
    c1, c2, c3 = c[..., 0], c[..., 1], c[..., 2]
    s1, s2, s3 = s[..., 0], s[..., 1], s[..., 2]
    P1 = (c1 * c2 * c3 - s1 * s3, s1 * c2 * c3 + c1 * s3, -s2 * c3)
    P2 = (-c1 * c2 * s3 - s1 * c3, -s1 * c2 * s3 + c1 * c3, s2 * s3)
    P3 = (c1 * s2, s1 * s2, c2)
    m = (P1[0], -P3[0], P2[0], P1[1], -P3[1], P2[1], P1[2], -P3[2], P2[2])
    sa = sum(m[i] * A[i] for i in range(9))
    cb = sum(m[i] * B[i] for i in range(9))
    psi = np.arctan2(sa, cb)
    psi = np.where(psi <= -math.pi, math.pi, psi)
    return psi


def psi_intervals(
    geom: SRSGeometry, T: Any, lower: Any, upper: Any, branch: int, tol: float = 1e-9
) -> list[tuple[float, float]]:
    """Arm-angle intervals where one IK branch exists and respects joint limits, for ONE pose.

    A dense grid of ``_PSI_GRID + 1`` arm angles over [-pi, pi] is evaluated with the seed's
    psi-independent A/B/C matrices (eqs. 29-31) computed once; each feasibility change is then
    located by bisection to ``tol``.  Features narrower than one grid cell (~3e-3 rad) can be
    missed.  Returned endpoints are on the feasible side of each boundary (within ``tol``).  A
    feasible set that wraps through psi = +-pi is returned as two pieces ending at -pi and pi
    (a zero-length piece at one end, already covered at the other, is dropped).

    Parameters
    ----------
    geom
        Link lengths.
    T
        Flange pose in the DH base frame, shape (4, 4) (m).
    lower, upper
        Joint limits, shape (7,) (rad); angles are compared in (-pi, pi].
    branch
        Branch index 0..7 (``4*b2 + 2*b4 + b6``).
    tol
        Bisection tolerance on psi (rad), > 0.

    Returns
    -------
    list of (float, float)
        Sorted, disjoint closed intervals ``(psi_lo, psi_hi)`` (rad), possibly empty.
    """
    g = _check_geom(geom)
    Ta = _as_pose(T)
    if Ta.shape != (4, 4):
        raise PoseError(f"expected one pose of shape (4, 4), found shape {Ta.shape}", where="T")
    lo = np.asarray(lower, dtype=float)
    hi = np.asarray(upper, dtype=float)
    for name, arr in (("lower", lo), ("upper", hi)):
        if arr.shape != (7,) or np.any(np.isnan(arr)):
            raise InputError(
                f"expected shape (7,) without NaN (rad), found shape {arr.shape}", where=name
            )
    if np.any(lo > hi):
        raise InputError(
            f"expected lower <= upper for every joint, found lower={lo.tolist()}, "
            f"upper={hi.tolist()}",
            where="lower",
        )
    if (
        isinstance(branch, bool)
        or not isinstance(branch, (int, np.integer))
        or not 0 <= int(branch) <= 7
    ):
        raise InputError(f"expected an integer branch in 0..7, found {branch!r}", where="branch")
    if not (isinstance(tol, (int, float)) and math.isfinite(tol) and tol > 0.0):
        raise InputError(f"expected a positive finite tolerance in rad, found {tol!r}", where="tol")
    br = int(branch)
    R, p = _rot_components(Ta)
    valid, elbows = _pre(_NumpyOps, g, R, p)
    if not bool(valid):
        return []

    def feasible(ps: np.ndarray) -> np.ndarray:
        pairs = _post(_NumpyOps, elbows, np.sin(ps), np.cos(ps), R)
        q = _assemble_np(pairs, ps.shape)[..., br, :]
        return np.all((q >= lo) & (q <= hi), axis=-1)

    grid = np.linspace(-math.pi, math.pi, _PSI_GRID + 1)
    f = feasible(grid)
    if not np.any(f):
        return []
    if np.all(f):
        return [(-math.pi, math.pi)]
    change = np.flatnonzero(f[1:] != f[:-1])  # boundary inside (grid[k], grid[k+1])
    good = np.where(f[change], grid[change], grid[change + 1])
    bad = np.where(f[change], grid[change + 1], grid[change])
    for _ in range(200):  # halving from ~3e-3 rad; the cap only guards against tol < ulp(psi)
        if np.max(np.abs(good - bad)) <= tol:
            break
        mid = 0.5 * (good + bad)
        fm = feasible(mid)
        good = np.where(fm, mid, good)
        bad = np.where(fm, bad, mid)
    # Assemble runs: a run starts at -pi or at a rising boundary, ends at a falling one or pi.
    starts: list[float] = [-math.pi] if f[0] else []
    ends: list[float] = []
    for k, b in zip(change.tolist(), good.tolist()):
        if f[k]:
            ends.append(b)
        else:
            starts.append(b)
    if f[-1]:
        ends.append(math.pi)
    iv = [(float(a), float(b)) for a, b in zip(starts, ends)]
    # psi = -pi and pi are the same arm angle: drop a zero-length end piece already covered by
    # the interval at the other end.
    if len(iv) >= 2 and iv[-1][1] == math.pi and iv[0][0] == -math.pi:
        if iv[0][1] + math.pi <= tol:
            iv = iv[1:]
        elif math.pi - iv[-1][0] <= tol:
            iv = iv[:-1]
    return iv

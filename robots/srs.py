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

from typing import Any

import numpy as np

from robots.arrays import float_array
from robots.branches import check_branch
from robots.errors import InputError, PoseError
from robots.srs_core import (
    _arm_angle_parts,
    _assemble_branch_np,
    _assemble_np,
    _assemble_py,
    _elbow_wrist_axes,
    _NumpyOps,
    _post,
    _pre,
    _rot_components,
    _ScalarOps,
)
from robots.srs_geometry import (
    NOT_A_POSE,
    SEED_000_GEOMETRY,
    SRSGeometry,
    _as_pose,
    _as_psi,
    _as_q,
    _check_geom,
    _pose_py,
)
from robots.srs_intervals import psi_intervals
from robots.transforms import wrap_angle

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
        Validate ``T``; ``False`` as in :meth:`robots.arm.ArmKinematics.ik_flange`.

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
    Ta = float_array(T, NOT_A_POSE, where="T", error=PoseError)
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
    neg = (wrap_angle(a[..., 1:6:2]) < 0.0).astype(np.int64)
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

    ``geom`` and ``q`` as in :func:`fk`.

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

    ``geom`` and ``q`` as in :func:`fk`.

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
    z2, z4 = (np.stack(z, -1) for z in _elbow_wrist_axes((c1, c2, c3, c4), (s1, s2, s3, s4)))
    elbow = shoulder + g.l_se * z2
    wrist = elbow + g.l_ew * z4
    return shoulder, elbow, wrist


def arm_angle(geom: SRSGeometry, q: Any) -> np.ndarray:
    """Arm angle psi of configuration(s) ``q``, consistent with :func:`ik` (rad).

    With ``R_0^3(psi) = sin(psi) As + cos(psi) Bs + Cs`` (eqs. 25, 29-31) and the Frobenius
    relations ``<As, As> = <Bs, Bs> = 2``, ``<As, Bs> = <As, Cs> = <Bs, Cs> = 0`` (``K^3 = -K``),
    ``psi = atan2(<R_0^3, As>, <R_0^3, Bs>)``.  The reference plane uses the configuration's own q4.

    ``geom`` and ``q`` as in :func:`fk`.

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
    c, s = np.cos(a[..., :4]), np.sin(a[..., :4])
    sa, cb = _arm_angle_parts(
        _NumpyOps,
        g.l_se,
        g.l_ew,
        L,
        u,
        tuple(c[..., k] for k in range(4)),
        tuple(s[..., k] for k in range(4)),
    )
    return wrap_angle(np.arctan2(sa, cb))  # atan2 gives [-pi, pi]: -pi becomes pi

"""Compiled (numba) twins of the UR-type (:mod:`robots.ur`) and OPW (:mod:`robots.opw`) closed
forms, one pose at a time.

What enters: the base <- flange pose (4, 4) (m), the family's parameters as a float array (m,
rad) and an output block (8, >= 6).  What leaves: the 8 branches in the family's fixed order
(rad in (-pi, pi]), a row NaN where the branch does not exist or does not reproduce the pose to
``robots.ur.IK_POS_TOL`` / ``IK_ROT_TOL`` under the family's forward kinematics (the same check
as the numpy path).  Formulas and their order are those of the numpy modules, element by
element (see their docstrings); ``tests/test_ik_compiled.py`` checks the two against each other.

Parameter layouts: UR ``(d1, a2, a3, d4, d5, d6, offset1..offset6)``; OPW ``(a1, a2, b, c1, c2,
c3, c4, psi3, k)``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from robots.ik_kernels_base import PI, clip_radicand, wrap
from robots.opw import WRIST_EPS as OPW_WRIST_EPS
from robots.ur import _RADICAND_TOL, IK_POS_TOL, IK_ROT_TOL, WRIST_EPS

#: Squared Frobenius bound of the rotation check (``robots.branches.rows_on_pose``).
ROT_LIM2 = (2.0 * math.sqrt(2.0) * math.sin(0.5 * IK_ROT_TOL)) ** 2
POS_LIM2 = IK_POS_TOL**2


@njit(cache=True, inline="always")
def _on_pose(F: np.ndarray, T: np.ndarray) -> bool:
    """``robots.branches.rows_on_pose`` of one row's pose ``F`` against ``T`` (NaN fails)."""
    pos2 = 0.0
    fro2 = 0.0
    for i in range(3):
        d = F[i, 3] - T[i, 3]
        pos2 += d * d
    for i in range(3):
        for j in range(3):
            d = F[i, j] - T[i, j]
            fro2 += d * d
    return pos2 <= POS_LIM2 and fro2 <= ROT_LIM2


# ---------------------------------------------------------------------------------------- UR
@njit(cache=True, inline="always")
def _cs(w: np.ndarray, k: int, t: float) -> tuple[float, float]:
    """cos and sin of t (rad), reused from ``w[k : k + 3] = (t, cos t, sin t)`` when t is the same.

    The rows of one pose share angles (theta1 in 4 rows, theta5 and theta6 in 2): the same
    argument gives the same value, so this skips repeated work without changing a bit.
    """
    if w[k] == t:
        return w[k + 1], w[k + 2]
    if w[k] == -t:  # cos is even, sin odd
        return w[k + 1], -w[k + 2]
    c, s = math.cos(t), math.sin(t)
    w[k], w[k + 1], w[k + 2] = t, c, s
    return c, s


@njit(cache=True, inline="always")
def _ur_fk(g: np.ndarray, th: np.ndarray, out: np.ndarray) -> None:
    """``robots.ur._fk_theta`` of DH angles th[0:6] (rad) into out (4, 4); th[8:17] the memo of
    :func:`_cs` (NaN-filled for a new pose)."""
    a2, a3, d1, d4, d5, d6 = g[1], g[2], g[0], g[3], g[4], g[5]
    t1, t2, t5, t6 = th[0], th[1], th[4], th[5]
    t23 = t2 + th[2]
    t234 = t23 + th[3]
    c1, s1 = _cs(th, 8, t1)
    c, s = math.cos(t234), math.sin(t234)
    c5, s5 = _cs(th, 11, t5)
    c6, s6 = _cs(th, 14, t6)
    x = a2 * math.cos(t2) + a3 * math.cos(t23)
    y = a2 * math.sin(t2) + a3 * math.sin(t23)
    h0 = c * c5 * c6 - s * s6
    b0 = s5 * c6
    out[0, 0] = c1 * h0 + s1 * b0
    out[1, 0] = s1 * h0 - c1 * b0
    out[2, 0] = s * c5 * c6 + c * s6
    h1 = -(c * c5 * s6 + s * c6)
    b1 = -s5 * s6
    out[0, 1] = c1 * h1 + s1 * b1
    out[1, 1] = s1 * h1 - c1 * b1
    out[2, 1] = c * c6 - s * c5 * s6
    h2 = -c * s5
    out[0, 2] = c1 * h2 + s1 * c5
    out[1, 2] = s1 * h2 - c1 * c5
    out[2, 2] = -s * s5
    u = x - d6 * s5 * c + d5 * s
    v = d4 + d6 * c5
    out[0, 3] = c1 * u + s1 * v
    out[1, 3] = s1 * u - c1 * v
    out[2, 3] = d1 + y - d6 * s5 * s - d5 * c


@njit(cache=True)
def _ur_fallback_theta6(g: np.ndarray, p05: tuple, c1: float, s1: float, T: np.ndarray):
    """``robots.ur._wrist_fallback_theta6`` for one theta1 (rad)."""
    d1, d4, d5 = g[0], g[3], g[4]
    n0, n1 = s1, -c1
    wp0 = p05[0] - d4 * n0
    wp1 = p05[1] - d4 * n1
    wp2 = p05[2] - d1
    L = math.sqrt(wp0 * wp0 + wp1 * wp1 + wp2 * wp2)
    target = g[1] ** 2 + g[2] ** 2
    D = min(max(target, (L - abs(d5)) ** 2), (L + abs(d5)) ** 2)
    safe_L = L if L > 1e-12 else 1.0  # robots.ur: L < 1e-12 m means w_p = 0
    m = (L * L + d5 * d5 - D) / (2.0 * d5)
    cg = min(max(m / safe_L, -1.0), 1.0)
    sg = math.sqrt(1.0 - cg * cg)
    wh0, wh1, wh2 = wp0 / safe_L, wp1 / safe_L, wp2 / safe_L
    # n x wh with n = (n0, n1, 0)
    wq0 = n1 * wh2
    wq1 = -n0 * wh2
    wq2 = n0 * wh1 - n1 * wh0
    if L > 1e-12:
        z0, z1, z2 = cg * wh0 + sg * wq0, cg * wh1 + sg * wq1, cg * wh2 + sg * wq2
    else:
        z0, z1, z2 = -T[0, 1], -T[1, 1], -T[2, 1]
    zx = z0 * T[0, 0] + z1 * T[1, 0] + z2 * T[2, 0]
    zy = z0 * T[0, 1] + z1 * T[1, 1] + z2 * T[2, 1]
    return math.atan2(-zx, -zy)


@njit(cache=True)
def _ur_arm(g, T, p05, c1, s1, c6, s6, out, row0) -> None:
    """``robots.ur._arm_angles`` for one (theta1, theta5): theta2..4 of rows row0 (b3 = 0) and
    row0 + 1 (b3 = 1).

    The b3 = 1 elbow is the mirror: theta3 = atan2(-S, X) = -atan2(S, X) (atan2 is odd in its
    first argument), so its cosine is the same and its sine the negative (no second call).
    """
    a2, a3, d1, d5 = g[1], g[2], g[0], g[4]
    z0 = -s6 * T[0, 0] - c6 * T[0, 1]
    z1 = -s6 * T[1, 0] - c6 * T[1, 1]
    z2 = -s6 * T[2, 0] - c6 * T[2, 1]
    th234 = math.atan2(c1 * z0 + s1 * z1, -z2)
    xp = c1 * (p05[0] - d5 * z0) + s1 * (p05[1] - d5 * z1)
    yp = (p05[2] - d5 * z2) - d1
    D = xp * xp + yp * yp
    prod = ((a2 + a3) ** 2 - D) * (D - (a2 - a3) ** 2)
    S = math.sqrt(clip_radicand(prod, (D + (abs(a2) + abs(a3)) ** 2) ** 2, _RADICAND_TOL))
    k = math.copysign(1.0, a2 * a3)
    th3 = math.atan2(S, k * (D - a2 * a2 - a3 * a3))
    c3, s3 = math.cos(th3), math.sin(th3)
    for b3 in range(2):
        if b3 == 1:
            th3, s3 = -th3, -s3
        k1 = a2 + a3 * c3
        k2 = a3 * s3
        th2 = math.atan2(yp * k1 - xp * k2, xp * k1 + yp * k2)
        r = row0 + b3
        out[r, 1] = th2
        out[r, 2] = th3
        out[r, 3] = th234 - th2 - th3


@njit(cache=True)
def ur_pose(g: np.ndarray, T: np.ndarray, out: np.ndarray, w: np.ndarray, F: np.ndarray) -> None:
    """All 8 UR branches ``4*b1 + 2*b5 + b3`` of the pose ``T`` into ``out`` (8, >= 6) (rad).

    ``w`` a float64 workspace (>= 17 values), ``F`` a (4, 4) one.  Each row is checked right
    after its pair is solved, with the sines and cosines of theta1 and theta6 seeded into the
    check's memo (:func:`_cs`) from the solve (the same arguments, so the same values).
    """
    d4, d6 = g[3], g[5]
    p05 = (T[0, 3] - d6 * T[0, 2], T[1, 3] - d6 * T[1, 2], T[2, 3] - d6 * T[2, 2])
    px, py = p05[0], p05[1]
    rho2 = px * px + py * py
    r_abs = math.sqrt(clip_radicand(rho2 - d4 * d4, rho2 + d4 * d4, _RADICAND_TOL))
    th = w
    for i in range(8, 17):
        th[i] = np.nan  # the memo of _cs
    for b1 in range(2):
        r = r_abs if b1 == 0 else -r_abs
        th1 = math.atan2(r * py + d4 * px, r * px - d4 * py)
        c1, s1 = math.cos(th1), math.sin(th1)
        th[8], th[9], th[10] = th1, c1, s1
        xn = s1 * T[0, 0] - c1 * T[1, 0]
        yn = s1 * T[0, 1] - c1 * T[1, 1]
        zn = s1 * T[0, 2] - c1 * T[1, 2]
        h = math.hypot(xn, yn)
        singular = h < WRIST_EPS
        fallback = _ur_fallback_theta6(g, p05, c1, s1, T) if singular else 0.0
        th5 = math.atan2(h, zn)
        for b5 in range(2):
            sg = 1.0 if b5 == 0 else -1.0
            if b5 == 1:
                th5 = -th5  # atan2(-h, zn): atan2 is odd in its first argument
            th6 = fallback if singular else math.atan2(-yn * sg, xn * sg)
            c6, s6 = math.cos(th6), math.sin(th6)
            th[14], th[15], th[16] = th6, c6, s6
            row0 = 4 * b1 + 2 * b5
            _ur_arm(g, T, p05, c1, s1, c6, s6, out, row0)
            for rr in range(row0, row0 + 2):
                out[rr, 0], out[rr, 4], out[rr, 5] = th1, th5, th6
                # q = wrap(theta - offsets), then the fk check on q + offsets
                for j in range(6):
                    out[rr, j] = wrap(out[rr, j] - g[6 + j])
                    th[j] = out[rr, j] + g[6 + j]
                _ur_fk(g, th, F)
                if not _on_pose(F, T):
                    for j in range(6):
                        out[rr, j] = np.nan


# --------------------------------------------------------------------------------------- OPW
@njit(cache=True, inline="always")
def _opw_fk(g: np.ndarray, th: np.ndarray, out: np.ndarray) -> None:
    """``robots.opw._fk_theta`` of angles th[0:6] (rad) into out (4, 4); th[8:14] the memo of
    :func:`_cs` holding the solve's theta1 and theta2 + theta3 (reused where they are equal)."""
    a1, a2, b, c1_, c2, c3, c4_ = g[0], g[1], g[2], g[3], g[4], g[5], g[6]
    t2 = th[1]
    t23 = t2 + th[2]
    c1, s1 = _cs(th, 8, th[0])
    c23, s23 = _cs(th, 11, t23)
    c4, s4 = math.cos(th[3]), math.sin(th[3])
    c5, s5 = math.cos(th[4]), math.sin(th[4])
    c6, s6 = math.cos(th[5]), math.sin(th[5])
    e0 = (c4 * c5 * c6 - s4 * s6, -c4 * c5 * s6 - s4 * c6, c4 * s5)
    e1 = (s4 * c5 * c6 + c4 * s6, -s4 * c5 * s6 + c4 * c6, s4 * s5)
    e2 = (-s5 * c6, s5 * s6, c5)
    for j in range(3):
        f0 = c23 * e0[j] + s23 * e2[j]
        out[0, j] = c1 * f0 - s1 * e1[j]
        out[1, j] = s1 * f0 + c1 * e1[j]
        out[2, j] = c23 * e2[j] - s23 * e0[j]
    cx1 = c2 * math.sin(t2) + c3 * s23 + a2 * c23 + a1
    cz1 = c2 * math.cos(t2) + c3 * c23 - a2 * s23
    out[0, 3] = c1 * cx1 - s1 * b + c4_ * out[0, 2]
    out[1, 3] = s1 * cx1 + c1 * b + c4_ * out[1, 2]
    out[2, 3] = cz1 + c1_ + c4_ * out[2, 2]


@njit(cache=True)
def _opw_wrist(T: np.ndarray, th1: float, th23: float, w: np.ndarray):
    """``robots.opw._wrist`` (unflipped): theta4, theta5, theta6 (rad); ``w`` the memo."""
    c1, s1 = _cs(w, 8, th1)
    c23, s23 = _cs(w, 11, th23)
    a0 = c1 * T[0, 2] + s1 * T[1, 2]
    e12 = c1 * T[1, 2] - s1 * T[0, 2]
    r2 = T[2, 2]
    e02 = c23 * a0 - s23 * r2
    e22 = s23 * a0 + c23 * r2
    b0 = c1 * T[0, 0] + s1 * T[1, 0]
    b1 = c1 * T[1, 0] - s1 * T[0, 0]
    e20 = s23 * b0 + c23 * T[2, 0]
    d0 = c1 * T[0, 1] + s1 * T[1, 1]
    d1 = c1 * T[1, 1] - s1 * T[0, 1]
    e21 = s23 * d0 + c23 * T[2, 1]
    hyp = math.hypot(e02, e12)
    t5 = math.atan2(hyp, e22)
    if hyp < OPW_WRIST_EPS:  # th4 = 0: E = Ry(th5) Rz(th6), row 1 = (s6, c6, 0)
        return 0.0, t5, math.atan2(b1, d1)
    return math.atan2(e12, e02), t5, math.atan2(e21, -e20)


@njit(cache=True)
def opw_pose(g: np.ndarray, T: np.ndarray, out: np.ndarray, w: np.ndarray, F: np.ndarray) -> None:
    """All 8 OPW branches ``4*b_wrist + 2*b_shoulder + b_elbow`` of ``T`` into out (8, >= 6).

    ``w`` a float64 workspace (>= 14 values), ``F`` a (4, 4) one.
    """
    a1, b, c1_, c2, c4_, psi3, k = g[0], g[2], g[3], g[4], g[6], g[7], g[8]
    cx = T[0, 3] - c4_ * T[0, 2]
    cy = T[1, 3] - c4_ * T[1, 2]
    cz = T[2, 3] - c4_ * T[2, 2]
    rho2 = cx * cx + cy * cy
    m = math.sqrt(clip_radicand(rho2 - b * b, rho2 + b * b, _RADICAND_TOL))
    phi = math.atan2(cy, cx)
    t = math.atan2(b, m)
    h = cz - c1_
    th = w
    for i in range(8, 14):
        th[i] = np.nan  # the memo of _cs
    for bs in range(2):
        th1 = phi - t if bs == 0 else phi + t - PI
        u = m - a1 if bs == 0 else -(m + a1)
        D = u * u + h * h
        prod = ((c2 + k) ** 2 - D) * (D - (c2 - k) ** 2)
        S = math.sqrt(clip_radicand(prod, (D + (c2 + k) ** 2) ** 2, _RADICAND_TOL))
        beta = math.atan2(S, D - c2 * c2 - k * k)
        cb, sb = math.cos(beta), math.sin(beta)
        for be in range(2):
            if be == 1:  # atan2(-S, .) = -atan2(S, .): atan2 is odd, cos even, sin odd
                beta, sb = -beta, -sb
            k1 = c2 + k * cb
            k2 = k * sb
            th2 = math.atan2(u * k1 - h * k2, h * k1 + u * k2)
            th3 = beta - psi3
            t4, t5, t6 = _opw_wrist(T, th1, th2 + th3, w)
            th[0], th[1], th[2] = wrap(th1), wrap(th2), wrap(th3)
            th[3], th[4], th[5] = wrap(t4), wrap(t5), wrap(t6)
            _opw_fk(g, th, F)
            ok = _on_pose(F, T)
            r0 = 2 * bs + be
            for j in range(6):
                out[r0, j] = th[j] if ok else np.nan
            out[r0 + 4, 0], out[r0 + 4, 1], out[r0 + 4, 2] = th[0], th[1], th[2]
            out[r0 + 4, 3] = wrap(t4 + PI)
            out[r0 + 4, 4] = wrap(-t5)
            out[r0 + 4, 5] = wrap(t6 + PI)
            if not ok:
                for j in range(6):
                    out[r0 + 4, j] = np.nan

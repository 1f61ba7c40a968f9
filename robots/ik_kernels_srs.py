"""Compiled (numba) twin of the SRS arm-angle IK of :mod:`robots.srs_core`, one pose at a time.

What enters: the flange pose in the DH base frame (4, 4) (m), the arm angle psi (rad), the link
lengths (m) and an output block (8, >= 7).  What leaves: the 8 branches ``4*b2 + 2*b4 + b6``
(rad in (-pi, pi]) in its first 7 columns, NaN rows when the wrist point is out of reach.  The
formulas, their order and their departures from seed 000's printed equations are those of
:mod:`robots.srs_core` (derivation in :mod:`robots.srs`), element by element;
``tests/test_ik_compiled.py`` checks the two against each other.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from robots.ik_kernels_base import PI, wrap
from robots.srs_core import _GATHER, _PLUS_PI_FLIP, _REACH_TOL

#: (branch, joint) -> index into [theta(e=0), theta(e=1), flip(e=0), flip(e=1)] (28 values).
GATHER = _GATHER.reshape(8, 7).copy()
#: Joints whose b = 1 partner is theta -+ pi (else -theta).
PLUS_PI = np.array(_PLUS_PI_FLIP, dtype=np.bool_)


@njit(cache=True)
def _unit2(x: float, y: float) -> tuple[float, float]:
    r = math.sqrt(x * x + y * y)
    if r > 0.0:
        return x / r, y / r
    return 1.0, 0.0


#: Workspace layout of :func:`srs_pose` (float64, >= WORK): As, Bs, Cs at 0, 9, 18 (row-major,
#: one elbow at a time), the 28 distinct angles at 27, the matrix R_0^3(psi) at 55.
_ANG, _M03 = 27, 55
WORK = 64


@njit(cache=True)
def _abc(l_se, l_ew, Lx, Ly, Lz, ux, uy, uz, c4, s4, w) -> None:
    """``robots.srs_core._abc``: As, Bs, Cs into w[0:9], w[9:18], w[18:27] (row-major)."""
    c1, s1 = _unit2(Lx, Ly)
    rho = math.sqrt(Lx * Lx + Ly * Ly)
    vx = l_ew * s4
    vz = l_se + l_ew * c4
    c2, s2 = _unit2(rho * vx + Lz * vz, rho * vz - Lz * vx)
    R = (c1 * c2, -c1 * s2, -s1, s1 * c2, -s1 * s2, c1, -s2, -c2, 0.0)
    for j in range(3):
        vx_, vy_, vz_ = R[j], R[3 + j], R[6 + j]
        ax = uy * vz_ - uz * vy_
        ay = uz * vx_ - ux * vz_
        az = ux * vy_ - uy * vx_
        w[j], w[3 + j], w[6 + j] = ax, ay, az
        w[9 + j] = uz * ay - uy * az
        w[12 + j] = ux * az - uz * ax
        w[15 + j] = uy * ax - ux * ay
    for k in range(9):
        w[18 + k] = R[k] - w[9 + k]


@njit(cache=True)
def _post(T: np.ndarray, c4: float, s4: float, sp: float, cp: float, w: np.ndarray, e: int):
    """``robots.srs_core._post`` for one elbow (As, Bs, Cs in w[0:27]): the 7 wrapped atan2
    values into w[27 + 7 e : 27 + 7 e + 7]."""
    for i in range(9):
        w[_M03 + i] = sp * w[i] + cp * w[9 + i] + w[18 + i]
    m11, m12, m13 = w[_M03], w[_M03 + 1], w[_M03 + 2]
    m21, m22, m23 = w[_M03 + 3], w[_M03 + 4], w[_M03 + 5]
    m31, m32, m33 = w[_M03 + 6], w[_M03 + 7], w[_M03 + 8]
    x1, y1, z2 = -m12, -m22, -m32
    c1, s1 = _unit2(x1, y1)
    rho2 = math.sqrt(x1 * x1 + y1 * y1)
    y3 = c1 * m21 - s1 * m11
    x3 = c1 * m23 - s1 * m13
    a1 = c4 * m11 + s4 * m12
    a2 = c4 * m21 + s4 * m22
    a3 = c4 * m31 + s4 * m32
    b1, b2, b3 = m13, m23, m33
    e1 = s4 * m11 - c4 * m12
    e2 = s4 * m21 - c4 * m22
    e3 = s4 * m31 - c4 * m32
    t11, t12, t13 = T[0, 0], T[0, 1], T[0, 2]
    t21, t22, t23 = T[1, 0], T[1, 1], T[1, 2]
    t31, t32, t33 = T[2, 0], T[2, 1], T[2, 2]
    M11 = a1 * t11 + a2 * t21 + a3 * t31
    M12 = a1 * t12 + a2 * t22 + a3 * t32
    M13 = a1 * t13 + a2 * t23 + a3 * t33
    M21 = b1 * t11 + b2 * t21 + b3 * t31
    M22 = b1 * t12 + b2 * t22 + b3 * t32
    M23 = b1 * t13 + b2 * t23 + b3 * t33
    M33 = e1 * t13 + e2 * t23 + e3 * t33
    c5, s5 = _unit2(M13, M23)
    rho6 = math.sqrt(M13 * M13 + M23 * M23)
    y7 = c5 * M21 - s5 * M11
    x7 = c5 * M22 - s5 * M12
    o = _ANG + 7 * e
    w[o + 0] = wrap(math.atan2(s1, c1))
    w[o + 1] = wrap(math.atan2(rho2, z2))
    w[o + 2] = wrap(math.atan2(y3, x3))
    w[o + 3] = wrap(math.atan2(s4, c4))
    w[o + 4] = wrap(math.atan2(s5, c5))
    w[o + 5] = wrap(math.atan2(rho6, M33))
    w[o + 6] = wrap(math.atan2(y7, x7))


@njit(cache=True)
def srs_pose(g: np.ndarray, T: np.ndarray, psi: float, out: np.ndarray, w: np.ndarray) -> None:
    """All 8 SRS branches of the base <- flange pose ``T`` at arm angle ``psi`` into ``out``.

    ``g`` = (l_bs, l_se, l_ew, l_wt) (m); ``out`` (8, >= 7), columns 0..6 written (rad);
    ``w`` a float64 workspace of at least :data:`WORK` values.
    """
    l_bs, l_se, l_ew, l_wt = g[0], g[1], g[2], g[3]
    Lx = T[0, 3] - l_wt * T[0, 2]
    Ly = T[1, 3] - l_wt * T[1, 2]
    Lz = T[2, 3] - l_wt * T[2, 2] - l_bs
    d2 = Lx * Lx + Ly * Ly + Lz * Lz
    d = math.sqrt(d2)
    k = 2.0 * l_se * l_ew
    lsum = l_se + l_ew
    ldif = l_se - l_ew
    c4 = (d2 - l_se * l_se - l_ew * l_ew) / k
    s4sq = ((lsum - d) * (lsum + d)) * ((d - ldif) * (d + ldif)) / (k * k)
    if not (s4sq >= -_REACH_TOL and d > 0.0):
        for b in range(8):
            for j in range(7):
                out[b, j] = np.nan
        return
    s4 = math.sqrt(s4sq if s4sq > 0.0 else 0.0)
    c4, s4 = _unit2(c4, s4)
    ux, uy, uz = Lx / d, Ly / d, Lz / d
    sp = math.sin(psi)
    cp = math.cos(psi)
    for e in range(2):  # b4 = 0 (q4 >= 0), b4 = 1 (q4 < 0)
        s4e = s4 if e == 0 else -s4
        _abc(l_se, l_ew, Lx, Ly, Lz, ux, uy, uz, c4, s4e, w)
        _post(T, c4, s4e, sp, cp, w, e)
    for i in range(14):
        t = w[_ANG + i]
        if PLUS_PI[i % 7]:
            f = t - PI if t > 0.0 else t + PI
        else:
            f = -t
        w[_ANG + 14 + i] = wrap(f)
    for b in range(8):
        for j in range(7):
            out[b, j] = w[_ANG + GATHER[b, j]]

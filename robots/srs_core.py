"""The arm-angle IK core of the SRS arm (seed 000, eqs. 18-37), shared by IK and psi intervals.

What enters: a target rotation and position as component tuples (9 + 3, numpy arrays or Python
floats) and the arm angle psi (rad).  What leaves: the atan2 arguments of the 7 joint angles
per elbow, and their expansion to the 8 branches ``4*b2 + 2*b4 + b6`` (rad in (-pi, pi]).  The
derivation and the departures from the printed equations are in :mod:`robots.srs`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from robots.srs_geometry import SRSGeometry
from robots.transforms import wrap_angle

# assumption: a wrist point outside reach by less than this in sin^2(q4) (dimensionless, ~3e-13 m
# in distance for the seed-000 lengths) is treated as on the boundary, so that FK poses of
# fully stretched/folded configurations stay solvable despite rounding.
_REACH_TOL = 1e-12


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


def _elbow_wrist_axes(c: tuple, s: tuple) -> tuple[tuple, tuple]:
    """z2 (the upper arm's direction, shoulder to elbow) and z4 (the forearm's, elbow to wrist)
    of a configuration, 3-tuples in the DH base frame, from the cosines ``c`` and sines ``s`` of
    q1..q4 (4-tuples of any number type: numpy arrays, CasADi SX): the wrist centre is
    shoulder + l_se z2 + l_ew z4."""
    c1, c2, c3, c4 = c
    s1, s2, s3, s4 = s
    # z4 = Rz1 Ry2 Rz3 (s4, 0, c4)
    x, y, zz = c3 * s4, s3 * s4, c4
    X = c2 * x + s2 * zz
    Z = -s2 * x + c2 * zz
    return (c1 * s2, s1 * s2, c2), (c1 * X - s1 * y, s1 * X + c1 * y, Z)


def _arm_angle_parts(ns: Any, l_se: float, l_ew: float, L: tuple, u: tuple, c: tuple, s: tuple):
    """<R_0^3, As> and <R_0^3, Bs> of a configuration, whose atan2 is the arm angle psi
    (:func:`robots.srs.arm_angle`): ``L``, ``u`` the shoulder-wrist vector (m) and its unit
    vector, ``c``, ``s`` the cosines and sines of q1..q4 (4-tuples), any number type ``ns``
    serves (numpy arrays, CasADi SX in ``planner.redundancy.arm_angle_gradient``)."""
    c1, c2, c3, c4 = c
    s1, s2, s3, s4 = s
    A, B, _ = _abc(ns, l_se, l_ew, L, u, c4, s4)
    # DH R_0^3 = [P1, -P3, P2] with P = Rz1 Ry2 Rz3.
    P1 = (c1 * c2 * c3 - s1 * s3, s1 * c2 * c3 + c1 * s3, -s2 * c3)
    P2 = (-c1 * c2 * s3 - s1 * c3, -s1 * c2 * s3 + c1 * c3, s2 * s3)
    P3 = (c1 * s2, s1 * s2, c2)
    m = (P1[0], -P3[0], P2[0], P1[1], -P3[1], P2[1], P1[2], -P3[2], P2[2])
    return sum(m[i] * A[i] for i in range(9)), sum(m[i] * B[i] for i in range(9))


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
    wrap_angle(th, out=th)  # atan2 gives [-pi, pi]: -pi becomes pi
    flipped = both[14:]
    flipped[...] = np.where(_FLIP_ROWS, np.where(th > 0.0, th - math.pi, th + math.pi), -th)
    wrap_angle(flipped, out=flipped)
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
    wrap_angle(th, out=th)  # atan2 gives [-pi, pi]: -pi becomes pi
    rows = [j for j in range(7) if (b2 and j < 3) or (b6 and j > 3)]
    if rows:
        sub = th[rows]
        flip = np.where(_FLIP_ROWS[rows], np.where(sub > 0.0, sub - math.pi, sub + math.pi), -sub)
        th[rows] = wrap_angle(flip, out=flip)
    return np.ascontiguousarray(th.T).reshape(shape + (7,))


def _assemble_py(pairs: list) -> np.ndarray:
    """Scalar-path twin of :func:`_assemble_np` (one numpy atan2 call, identical values)."""
    ys = [pairs[e][j][0] for e in range(2) for j in range(7)]
    xs = [pairs[e][j][1] for e in range(2) for j in range(7)]
    th = wrap_angle(np.arctan2(np.array(ys), np.array(xs))).tolist()
    fl = []
    for k, t in enumerate(th):
        if _PLUS_PI_FLIP[k % 7]:
            fl.append(t - math.pi if t > 0.0 else t + math.pi)
        else:
            fl.append(-t)
    both = th + wrap_angle(np.array(fl)).tolist()
    return np.array([both[i] for i in _GATHER_PY]).reshape(8, 7)


def _rot_components(T: np.ndarray) -> tuple[tuple, tuple]:
    """Contiguous 9 rotation and 3 position component arrays of a (..., 4, 4) batch."""
    c = np.ascontiguousarray(np.moveaxis(T[..., :3, :], (-2, -1), (0, 1)))
    R = (c[0, 0], c[0, 1], c[0, 2], c[1, 0], c[1, 1], c[1, 2], c[2, 0], c[2, 1], c[2, 2])
    return R, (c[0, 3], c[1, 3], c[2, 3])


# ----------------------------------------------------------------------------------------------
# Singular splits: at sin(q_m) = 0 the closed form fixes only q_a + sign q_b (SRS: q1 + q3 at
# sin q2 = 0, q5 + q7 at sin q6 = 0; sign = cos q_m); the atan2 of rounding noise then picks an
# arbitrary split, which may leave the joint limits although a split within them exists.
# ----------------------------------------------------------------------------------------------

# assumption: |sin q_m| <= 1e-10 is the singular split; moving the split there changes the pose by
# at most 2 |sin q_m| l (2e-10 m for a 1 m link), within the 1e-9 round trip of the closed forms.
SPLIT_TOL = 1e-10
#: The SRS arm's splits: q1 + q3 at sin q2 = 0, q5 + q7 at sin q6 = 0 (R = Rz Ry Rz Ry Rz Ry Rz).
SRS_SPLITS = ((0, 1, 2, 1.0), (4, 5, 6, 1.0))
_TWO_PI = 2.0 * math.pi


def fits_limits(x: np.ndarray, lo: Any, hi: Any) -> np.ndarray:
    """Whether x (rad, in (-pi, pi]) or x -+ 2 pi lies in [lo, hi] (what the limit shift tries)."""
    return (
        ((x >= lo) & (x <= hi))
        | ((x + _TWO_PI >= lo) & (x + _TWO_PI <= hi))
        | ((x - _TWO_PI >= lo) & (x - _TWO_PI <= hi))
    )


def _best_split(
    total: np.ndarray, lo_a: float, hi_a: float, lo_y: float, hi_y: float
) -> np.ndarray:
    """q_a with q_a + y = total (mod 2 pi), both within limits, nearest the range centres.

    For each 2 pi shift k the feasible q_a form an interval; the least-squares distance to the
    centres is minimised on it in closed form; NaN where no split fits.
    """
    ca, cy = 0.5 * (lo_a + hi_a), 0.5 * (lo_y + hi_y)
    best_a = np.full(total.shape, np.nan)
    best_cost = np.full(total.shape, np.inf)
    for k in range(-3, 4):  # |total| <= pi and ranges within [-2 pi, 2 pi] need |k| <= 3
        s = total + _TWO_PI * k
        a_lo = np.maximum(lo_a, s - hi_y)
        a_hi = np.minimum(hi_a, s - lo_y)
        a = np.clip(0.5 * (ca + s - cy), a_lo, a_hi)
        cost = (a - ca) ** 2 + (s - a - cy) ** 2
        take = (a_lo <= a_hi) & (cost < best_cost)
        best_a = np.where(take, a, best_a)
        best_cost = np.where(take, cost, best_cost)
    return best_a


def split_within_limits(
    q: np.ndarray, lower: Any, upper: Any, splits: tuple, tol: float = SPLIT_TOL
) -> np.ndarray:
    """Configurations q (..., dof) with every singular split moved within the limits if it can be.

    ``splits`` lists ``(a, m, b, sign)``: at ``|sin q_m| <= tol`` only ``q_a + sign cos(q_m) q_b``
    is fixed by the pose.  A row whose split leaves the limits of ``a`` or ``b`` (modulo 2 pi)
    gets the split within them nearest the centres of both ranges; every other row is unchanged
    (so regular poses, and singular ones already within limits, keep their values).
    """
    q0 = np.asarray(q, dtype=float)
    q = np.array(q0.reshape(-1, q0.shape[-1]), copy=True)
    lo = np.asarray(lower, dtype=float)
    hi = np.asarray(upper, dtype=float)
    for a, m, b, sign in splits:
        qa, qm, qb = q[:, a], q[:, m], q[:, b]
        with np.errstate(invalid="ignore"):
            singular = np.abs(np.sin(qm)) <= tol
        if not singular.any():  # regular poses (nearly all): nothing to move, no limit tests
            continue
        with np.errstate(invalid="ignore"):
            move = singular & ~(fits_limits(qa, lo[a], hi[a]) & fits_limits(qb, lo[b], hi[b]))
        if not move.any():
            continue
        flip = np.where(np.cos(qm[move]) >= 0.0, 1.0, -1.0) * sign
        total = wrap_angle(qa[move] + flip * qb[move])
        new_a = np.empty_like(total)
        new_y = np.empty_like(total)
        for f in (1.0, -1.0):  # y = f q_b: its range is [lo_b, hi_b] or [-hi_b, -lo_b]
            rows = flip == f
            ylo, yhi = (lo[b], hi[b]) if f > 0 else (-hi[b], -lo[b])
            new_a[rows] = _best_split(total[rows], lo[a], hi[a], ylo, yhi)
            new_y[rows] = total[rows] - new_a[rows]
        ok = ~np.isnan(new_a)
        rows_ok = np.flatnonzero(move)[ok]
        q[rows_ok, a] = new_a[ok]
        q[rows_ok, b] = wrap_angle(flip[ok] * new_y[ok])  # the limit shift adds the 2 pi back
    return q.reshape(q0.shape)

"""Scalar building blocks of the compiled IK kernels (numba ``@njit(cache=True)``).

What enters: Python floats and small float64 arrays (one pose, one row of joint values), SI
units (m, rad).  What leaves: the same arithmetic as the numpy reference paths
(:mod:`robots.transforms`, :mod:`robots.model`, :mod:`robots.srs_core`), written per element so
that a kernel can solve one pose without temporaries.  Nothing here validates user input beyond
the pose checks of :func:`pose_ok` (a pre-screen: the caller runs the numpy reference when it
fails, which raises the exact error).
"""

from __future__ import annotations

import math

import numpy as np

from robots import ik_cache

ik_cache.sync()  # before any kernel below is defined: a stale cache is removed first

from numba import njit  # noqa: E402

from robots.srs_core import SPLIT_TOL  # noqa: E402
from robots.transforms import ORTHONORMAL_TOL  # noqa: E402

PI = math.pi
TWO_PI = 2.0 * math.pi
#: The limit band of ``Robot.apply_limits`` (rad or m): the same 1e-12 as ``Robot._limit_bands``.
LIMIT_BAND = 1e-12
#: |q| in (1e-8, pi - 1e-8) rad has |sin q| > 9.9e-9, far above ``SPLIT_TOL`` (1e-10): such a
#: joint is surely not at a singular split, so :func:`split_row` skips its sine (same decisions).
_SURELY_REGULAR = 1e-8


@njit(cache=True)
def wrap(a: float) -> float:
    """``robots.transforms.wrap_angle`` of one angle (rad): (-pi, pi], in-range values unchanged."""
    if a > PI or a <= -PI:
        x = PI - a
        # numpy's mod(x, 2 pi): fmod (exact), moved to the divisor's sign by adding 2 pi.  For
        # x in (-2 pi, 0) fmod is x itself; for x in [2 pi, 4 pi) it is x - 2 pi, exact (Sterbenz)
        if -TWO_PI < x < 0.0:
            m = x + TWO_PI
        elif TWO_PI <= x < 2.0 * TWO_PI:
            m = x - TWO_PI
        else:
            m = np.fmod(x, TWO_PI)
            if m < 0.0:
                m += TWO_PI
        w = PI - m
        return PI if w <= -PI else w
    return a


@njit(cache=True)
def clip_radicand(v: float, scale: float, tol: float) -> float:
    """``robots.ur._clip_radicand`` of one value: 0 for rounding-level negatives, NaN below."""
    if v >= -tol * scale:
        return v if v > 0.0 else 0.0
    return np.nan


@njit(cache=True)
def pose_ok(T: np.ndarray, n: int) -> bool:
    """Whether ``robots.transforms.check_pose`` accepts pose ``T[n]`` of a (N, 4, 4) batch.

    Finite, last row [0, 0, 0, 1] and ``|R^T R - I|`` within ``ORTHONORMAL_TOL``, det >= 0.
    """
    for i in range(4):
        for j in range(4):
            if not math.isfinite(T[n, i, j]):
                return False
    tol = ORTHONORMAL_TOL
    if (
        abs(T[n, 3, 0]) > tol
        or abs(T[n, 3, 1]) > tol
        or abs(T[n, 3, 2]) > tol
        or abs(T[n, 3, 3] - 1.0) > tol
    ):
        return False
    for i in range(3):
        for j in range(3):
            g = T[n, 0, i] * T[n, 0, j] + T[n, 1, i] * T[n, 1, j] + T[n, 2, i] * T[n, 2, j]
            if abs(g - (1.0 if i == j else 0.0)) > tol:
                return False
    det = (
        T[n, 0, 0] * (T[n, 1, 1] * T[n, 2, 2] - T[n, 1, 2] * T[n, 2, 1])
        - T[n, 0, 1] * (T[n, 1, 0] * T[n, 2, 2] - T[n, 1, 2] * T[n, 2, 0])
        + T[n, 0, 2] * (T[n, 1, 0] * T[n, 2, 1] - T[n, 1, 1] * T[n, 2, 0])
    )
    return det >= 0.0


@njit(cache=True)
def matmul4(A: np.ndarray, B: np.ndarray, out: np.ndarray) -> None:
    """``out = A @ B`` for (4, 4) rigid transforms (last rows [0, 0, 0, 1])."""
    for i in range(3):
        for j in range(4):
            out[i, j] = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]
        out[i, 3] += A[i, 3]
    out[3, 0] = 0.0
    out[3, 1] = 0.0
    out[3, 2] = 0.0
    out[3, 3] = 1.0


@njit(cache=True)
def _fits(x: float, lo: float, hi: float) -> bool:
    """``robots.srs_core.fits_limits`` of one value."""
    return (
        (x >= lo and x <= hi)
        or (x + TWO_PI >= lo and x + TWO_PI <= hi)
        or (x - TWO_PI >= lo and x - TWO_PI <= hi)
    )


@njit(cache=True)
def _best_split(total: float, lo_a: float, hi_a: float, lo_y: float, hi_y: float) -> float:
    """``robots.srs_core._best_split`` of one value (NaN where no split fits)."""
    ca = 0.5 * (lo_a + hi_a)
    cy = 0.5 * (lo_y + hi_y)
    best_a = np.nan
    best_cost = np.inf
    for k in range(-3, 4):
        s = total + TWO_PI * k
        a_lo = max(lo_a, s - hi_y)
        a_hi = min(hi_a, s - lo_y)
        a = min(max(0.5 * (ca + s - cy), a_lo), a_hi)
        cost = (a - ca) ** 2 + (s - a - cy) ** 2
        if a_lo <= a_hi and cost < best_cost:
            best_a = a
            best_cost = cost
    return best_a


@njit(cache=True, inline="always")
def split_row(q: np.ndarray, k: int, lower: np.ndarray, upper: np.ndarray, splits) -> None:
    """``robots.srs_core.split_within_limits`` of row ``q[k]`` (its arm joints), in place."""
    for t in range(splits.shape[0]):
        a = int(splits[t, 0])
        m = int(splits[t, 1])
        b = int(splits[t, 2])
        sign = splits[t, 3]
        qa, qm, qb = q[k, a], q[k, m], q[k, b]
        if _SURELY_REGULAR < abs(qm) < PI - _SURELY_REGULAR:  # |sin qm| > 1e-9 > SPLIT_TOL
            continue
        if not abs(math.sin(qm)) <= SPLIT_TOL:  # regular, or NaN
            continue
        if _fits(qa, lower[a], upper[a]) and _fits(qb, lower[b], upper[b]):
            continue
        flip = (1.0 if math.cos(qm) >= 0.0 else -1.0) * sign
        total = wrap(qa + flip * qb)
        if flip > 0:
            ylo, yhi = lower[b], upper[b]
        else:
            ylo, yhi = -upper[b], -lower[b]
        new_a = _best_split(total, lower[a], upper[a], ylo, yhi)
        if math.isnan(new_a):
            continue
        q[k, a] = new_a
        q[k, b] = wrap(flip * (total - new_a))


@njit(cache=True, inline="always")
def limit_row(q: np.ndarray, k: int, lower: np.ndarray, upper: np.ndarray, revolute) -> None:
    """``Robot.apply_limits`` of row ``q[k]``, in place: 2 pi shifts into the limits, NaN outside."""
    n = q.shape[1]
    bad = False
    for j in range(n):
        if math.isnan(q[k, j]):
            bad = True
            break
    if not bad:
        for j in range(n):
            lo, hi = lower[j], upper[j]
            x = q[k, j]
            if revolute[j] and (x < lo or x > hi):
                y = x + TWO_PI
                if y >= lo and y <= hi:
                    x = y
                elif x < lo or x > hi:
                    y = x - TWO_PI
                    if y >= lo and y <= hi:
                        x = y
            if x < lo - LIMIT_BAND or x > hi + LIMIT_BAND:
                bad = True
                break
            q[k, j] = min(max(x, lo), hi)
    if bad:
        for j in range(n):
            q[k, j] = np.nan


@njit(cache=True)
def limit_rows(q: np.ndarray, lower: np.ndarray, upper: np.ndarray, revolute, splits) -> None:
    """:func:`split_row` then :func:`limit_row` on every row of ``q`` (rows, dof), in place (one
    call per pose: the arrays are passed once, not once per row)."""
    for k in range(q.shape[0]):
        split_row(q, k, lower, upper, splits)
        limit_row(q, k, lower, upper, revolute)

"""The joint reference of a verification run: checked, put on the control grid, spans masked.

In: sample times [s] and the reference joints, rates and accelerations (rad, rad/s, rad/s^2;
rail m, m/s, m/s^2), robot joint order, and the spraying spans ``[(t0, t1), ...]`` [s].
Out: the reference on the uniform control grid and a mask of the samples inside the spans.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import CubicHermiteSpline

from planner.sim.plants.validation import sample_times
from robots.arrays import float_array
from robots.errors import InputError
from robots.model import Robot

FloatArray = NDArray[np.float64]


def control_grid_reference(
    robot: Robot, t: ArrayLike, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, h: float
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """The checked reference on the uniform grid of period ``h`` [s] (:func:`resample_to_grid`).

    Raises
    ------
    InputError
        Wrong shapes, non-finite values, non-increasing ``t`` (:func:`check_references`), or a
        trajectory shorter than two control periods.
    """
    tt, qq, qqd, qqdd = check_references(robot, t, q, qd, qdd)
    if (tt[-1] - tt[0]) < 2.0 * h:
        raise InputError(
            f"expected a trajectory of at least two control periods ({2 * h:g} s), found "
            f"{tt[-1] - tt[0]:g} s",
            where="t",
        )
    return resample_to_grid(tt, qq, qqd, qqdd, h)


def check_references(
    robot: Robot, t: ArrayLike, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Validate shapes, finiteness and strictly increasing time."""
    if not isinstance(robot, Robot):
        raise InputError(f"expected a robots.Robot, found {type(robot).__name__}", where="robot")
    tt = sample_times(
        float_array(t, "expected a numeric 1-D array of times in s", where="t"),
        "expected a 1-D array of at least 2 times in s, found shape {shape}",
        "expected finite times, found NaN or Inf",
    )
    dt = np.diff(tt)
    if np.any(dt <= 0.0):
        k = int(np.argmax(dt <= 0.0))
        raise InputError(
            f"expected strictly increasing times, found t[{k + 1}] = {tt[k + 1]:.9g} s after "
            f"t[{k}] = {tt[k]:.9g} s",
            where="t",
        )
    out = []
    for name, arr in (("q", q), ("qd", qd), ("qdd", qdd)):
        a = float_array(arr, f"expected a numeric ({tt.size}, {robot.dof}) array", where=name)
        if a.shape != (tt.size, robot.dof):
            raise InputError(
                f"expected shape ({tt.size}, {robot.dof}) for robot {robot.name!r}, found {a.shape}",
                where=name,
            )
        if not np.all(np.isfinite(a)):
            k = int(np.argmax(~np.all(np.isfinite(a), axis=1)))
            raise InputError(f"expected finite values, found NaN or Inf in row {k}", where=name)
        out.append(a)
    return tt, out[0], out[1], out[2]


def resample_to_grid(
    t: FloatArray, q: FloatArray, qd: FloatArray, qdd: FloatArray, h: float
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """The reference on the uniform grid ``t[0] + k h`` covering ``[t[0], t[-1]]``.

    Unchanged if ``t`` already is that grid.  Otherwise ``q``, ``q'`` come from a cubic Hermite
    spline through ``(t, q, qd)`` and ``q''`` is interpolated linearly (the Hermite spline's own
    second derivative jumps at every knot).  A last grid point beyond ``t[-1]`` (less than one
    period, e.g. a trajectory whose last step is shorter) is extrapolated, ``q''`` held.
    """
    dt = np.diff(t)
    tol = 1e-9 * max(1.0, float(np.max(np.abs(t))))
    if np.max(np.abs(dt - h)) <= tol:
        return t, q, qd, qdd
    n = int(math.ceil((t[-1] - t[0]) / h - 1e-9)) + 1
    tg = t[0] + h * np.arange(n)
    spline = CubicHermiteSpline(t, q, qd, axis=0, extrapolate=True)
    qg, qdg = spline(tg), spline(tg, 1)
    qddg = np.stack([np.interp(tg, t, qdd[:, j]) for j in range(q.shape[1])], axis=1)
    return tg, qg, qdg, qddg


def span_mask(spans: Sequence[tuple[float, float]] | None, t: FloatArray) -> FloatArray:
    """Boolean mask of the samples inside any span (all samples for ``None``)."""
    if spans is None:
        return np.ones(t.size, dtype=bool)
    s = float_array(spans, "expected a sequence of (t0, t1) pairs in s", where="spans")
    if s.size == 0:
        raise InputError("expected at least one (t0, t1) pair, found none", where="spans")
    if s.ndim != 2 or s.shape[1] != 2:
        raise InputError(f"expected shape (k, 2), found {s.shape}", where="spans")
    if not np.all(np.isfinite(s)) or np.any(s[:, 1] < s[:, 0]):
        raise InputError("expected finite pairs with t0 <= t1", where="spans")
    mask = np.any(
        (t[:, None] >= s[None, :, 0] - 1e-12) & (t[:, None] <= s[None, :, 1] + 1e-12), axis=1
    )
    if not mask.any():
        raise InputError(
            f"expected spans overlapping the trajectory [{t[0]:g}, {t[-1]:g}] s, found none inside",
            where="spans",
        )
    return mask

"""The joint path q(s) through a stroke's samples (quintic Hermite or cubic spline)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import CubicSpline

from planner.timing.checks import FloatArray
from robots.errors import InputError


class _JointPath:
    """Joint path q(s) through the samples: quintic Hermite (given q_s, q_ss) or cubic spline.

    Implements the part of ``toppra.interpolator.AbstractGeometricPath`` that toppra uses
    (``dof``, ``path_interval``, ``get_duration``, ``__call__(s, order)``).
    """

    def __init__(
        self, s: FloatArray, q: FloatArray, q_s: FloatArray | None, q_ss: FloatArray | None
    ) -> None:
        self.s = s
        self._dof = q.shape[1]
        if q_s is None or q_ss is None:
            self._spline: CubicSpline | None = CubicSpline(s, q, axis=0, bc_type="not-a-knot")
            return
        self._spline = None
        h = np.diff(s)[:, None]
        p0, p1 = q[:-1], q[1:]
        v0, v1 = h * q_s[:-1], h * q_s[1:]  # derivatives w.r.t. tau = (s - s_k) / h
        a0, a1 = h * h * q_ss[:-1], h * h * q_ss[1:]
        e1 = p1 - p0 - v0 - 0.5 * a0
        e2 = v1 - v0 - a0
        e3 = a1 - a0
        # quintic coefficients c0..c5 in tau that match value, slope and curvature at both ends
        self._c = np.stack(
            [
                p0,
                v0,
                0.5 * a0,
                10.0 * e1 - 4.0 * e2 + 0.5 * e3,
                -15.0 * e1 + 7.0 * e2 - e3,
                6.0 * e1 - 3.0 * e2 + 0.5 * e3,
            ],
            axis=0,
        )  # (6, N-1, dof)
        self._h = h

    @property
    def dof(self) -> int:
        return self._dof

    @property
    def path_interval(self) -> FloatArray:
        return np.array([self.s[0], self.s[-1]])

    def get_duration(self) -> float:
        return float(self.s[-1] - self.s[0])

    def __call__(self, s: ArrayLike, order: int = 0) -> FloatArray:
        """Evaluate q (order 0), dq/ds (1) or d2q/ds2 (2) at arc lengths ``s``: shape (M, dof)."""
        ss = np.atleast_1d(np.asarray(s, dtype=float))
        if self._spline is not None:
            return np.asarray(self._spline(ss, order))
        k = np.clip(np.searchsorted(self.s, ss, side="right") - 1, 0, len(self.s) - 2)
        h = self._h[k]
        tau = (ss - self.s[k])[:, None] / h
        c = self._c[:, k]
        if order == 0:
            return c[0] + tau * (c[1] + tau * (c[2] + tau * (c[3] + tau * (c[4] + tau * c[5]))))
        if order == 1:
            d = c[1] + tau * (2 * c[2] + tau * (3 * c[3] + tau * (4 * c[4] + tau * 5 * c[5])))
            return d / h
        if order == 2:
            d = 2 * c[2] + tau * (6 * c[3] + tau * (12 * c[4] + tau * 20 * c[5]))
            return d / (h * h)
        raise InputError(f"expected order 0, 1 or 2, found {order}", where="order")

    def eval(self, s: ArrayLike) -> FloatArray:
        return self(s, 0)

    def evald(self, s: ArrayLike) -> FloatArray:
        return self(s, 1)

    def evaldd(self, s: ArrayLike) -> FloatArray:
        return self(s, 2)

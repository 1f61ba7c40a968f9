"""The PID baseline: a parallel PID per axis with a derivative filter and anti-windup.

In: gains per axis (or a pole for :meth:`PID.pole_placement` on eq. 41) and, per sample, the
measured joints and the reference.  Out: the command held over the sample (plant units).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner.sim.controllers.interfaces import Reference
from planner.sim.controllers.validation import check_period, command_limits
from planner.sim.plants import axis_vector
from robots.errors import InputError

FloatArray = NDArray[np.float64]


class PID:
    """Parallel PID per axis with a first-order derivative filter and anti-windup.

    ``u = kp e + ki int(e) + kd D``, ``tf D' + D = e'``, ``e = q_ref - q``; discretised with
    backward Euler.  Anti-windup by conditional integration: while the output is clipped by
    ``u_limit`` and the error would drive it further out, the integrator is frozen.

    Parameters
    ----------
    kp, ki, kd
        Gains per axis (scalar or ``(n,)``), in units of u per rad, per rad s, per rad/s.
    tf
        Derivative filter time constant, s; ``None`` -> ``2 h``.  # assumption: 2 control periods
    u_limit
        Optional symmetric output limit.
    """

    def __init__(
        self,
        kp: ArrayLike,
        ki: ArrayLike,
        kd: ArrayLike,
        *,
        tf: float | None = None,
        u_limit: ArrayLike | None = None,
    ) -> None:
        self._kp, self._ki, self._kd, self._tf, self._u_limit = kp, ki, kd, tf, u_limit
        self.h = 0.0

    @classmethod
    def pole_placement(
        cls, a1: ArrayLike, a2: ArrayLike, b: ArrayLike, pole: float, **kwargs: object
    ) -> PID:
        """Gains placing a triple closed-loop pole at ``-pole`` [rad/s] for plant eq. 41.

        Closed loop ``s^3 + (a2 + b kd) s^2 + (a1 + b kp) s + b ki = (s + p)^3``; a negative
        ``kd`` (plant already more damped than asked) is clipped to zero.
        """
        a1v, a2v, bv = (np.asarray(x, dtype=float) for x in (a1, a2, b))
        p = float(pole)
        kp = (3.0 * p**2 - a1v) / bv
        ki = p**3 / bv
        kd = np.maximum((3.0 * p - a2v) / bv, 0.0)
        return cls(kp, ki, kd, **kwargs)  # type: ignore[arg-type]

    def reset(self, h: float, n_axes: int) -> None:
        """Clear the integrator and the derivative filter."""
        self.h = check_period(h)
        n = int(n_axes)
        self.kp = axis_vector("kp", self._kp, n)
        self.ki = axis_vector("ki", self._ki, n)
        self.kd = axis_vector("kd", self._kd, n)
        self.tf = 2.0 * self.h if self._tf is None else float(self._tf)
        if not np.isfinite(self.tf) or self.tf < 0:
            raise InputError(
                f"expected a finite non-negative time constant in s, found {self._tf!r}", where="tf"
            )
        self.u_limit = command_limits("u_limit", self._u_limit, n)
        self._limited = bool(np.any(np.isfinite(self.u_limit)))
        self._filter = 1.0 / (self.tf + self.h)
        self.integral = np.zeros(n)
        self._e_prev: FloatArray | None = None
        self.deriv = np.zeros(n)

    def command(
        self, k: int, y_meas: FloatArray, yd_meas: FloatArray | None, ref: Reference
    ) -> FloatArray:
        """PID output at sample ``k``."""
        e = ref.q - y_meas
        if self._e_prev is None:
            # start the filter at the true error rate if it is measured (no derivative kick)
            self.deriv = (ref.qd - yd_meas) if yd_meas is not None else np.zeros_like(e)
        else:
            self.deriv = (self.tf * self.deriv + (e - self._e_prev)) * self._filter
        self._e_prev = e
        i_new = self.integral + self.h * e
        u = self.kp * e + self.ki * i_new + self.kd * self.deriv
        # the clipping branch is rare: test for it with one comparison (this runs every sample)
        if not (self._limited and (np.abs(u) > self.u_limit).any()):
            self.integral = i_new
            return u
        lim = self.u_limit
        u_sat = np.minimum(np.maximum(u, -lim), lim)
        winding = (u != u_sat) & (
            self.ki * e * u > 0.0
        )  # clipped, and the error pushes further out
        self.integral = np.where(winding, self.integral, i_new)
        u = self.kp * e + self.ki * self.integral + self.kd * self.deriv
        return np.minimum(np.maximum(u, -lim), lim)

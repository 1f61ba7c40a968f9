"""Manifold deformation control (MDC), seed 000 eqs. 45-47, for tracking a time-varying reference.

In: the per-axis model of eq. 41 (``a1, a2, b``), the manifold coefficient ``c`` and, per sample,
the measured ``y`` [rad], ``y'`` [rad/s] and the reference.  Out: the input of eq. 41 held over
the sample.
"""

from __future__ import annotations

from typing import Final

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner.sim.controllers.interfaces import Reference
from planner.sim.controllers.validation import check_period, command_limits
from planner.sim.plants import AXIS_TABLE6, axis_vector
from robots.errors import InputError

FloatArray = NDArray[np.float64]

MDC_C: Final[float] = 20.0  # seed 000 Table 7: manifold deformation control parameter 20


class MDC:
    r"""Manifold deformation control of seed 000 eqs. 45-47 for tracking a time-varying reference.

    Derivation (one axis, ``n = 2``).  Plant, eq. 41 with an unknown disturbance ``d``:
    ``y'' = -a2 y' - a1 y + b u + d``.  States (eq. 40 as read in SEED-NOTES):
    ``x1 = y_d - y`` (tracking error), ``x2 = x1' = y_d' - y'``.  Then

    ``x1' = x2``,
    ``x2' = y_d'' - y'' = f(x, t) + beta u + Delta``, with
    ``f = y_d'' + a2 y' + a1 y = y_d'' + a2 (y_d' - x2) + a1 (y_d - x1)`` (the plant's known part
    including the reference feedforward), ``beta = -b`` and ``Delta = -d`` unknown.

    This is the chain form the seed's law is written for (eq. 39: ``x_i' = x_{i+1}``,
    ``x_n' = f(x) + beta u``).  Manifold: ``x_n + sum_i c_i x_i = 0`` (here ``x2 + c x1 = 0``:
    the error decays like ``exp(-c t)``).  One Euler step predicts ``x_i(kh + h) = x_i + h
    x_{i+1}`` and ``x_n(kh + h) = x_n + h (f + beta u)``.  Asking the next sample to lie on the
    manifold, ``x_n(kh + h) = -sum_i c_i [x_i + h x_{i+1}] =: x_n^*(kh + h)`` (eq. 47), and solving
    for ``u`` gives

    ``u(kh) = -f/beta - (sum_i c_i [x_i + h x_{i+1}] + x_n) / (beta h) + u_es(kh)``  (eq. 45)

    where ``u_es`` collects what the model missed (``Delta``, the Euler error, parameter error):
    the one-step miss ``x_n(kh) - x_n^*(kh)`` equals ``h beta`` times the missing input, so

    ``u_es(kh) = u_es(kh - h) - (x_n(kh) - x_n^*(kh)) / (beta h)``  (eq. 46).

    With ``beta = -b`` this reads, in plant terms,
    ``u = (y_d'' + a2 y' + a1 y)/b + (c (x1 + h x2) + x2)/(b h) + u_es``,
    ``u_es(k) = u_es(k-1) + (x2(k) - x2^*(k))/(b h)``, ``x2^*(k+1) = -c (x1(k) + h x2(k))``.
    (Eq. 45's sum is printed ``sum_{n=1}^{n-1}``; it is ``sum_{i=1}^{n-1}``.)
    At the first sample there is no prediction yet: ``x2^*(0) = x2(0)``, ``u_es(0) = 0``.

    Measured limit at Table 7's 250 Hz (benchmarks/tracking_sweep.py, issue 18): on the moves
    between strokes, at suspended7's joint acceleration limits (10 rad/s^2, jerk 120 rad/s^3),
    the held input cannot follow the input ramp that Table 6's damping asks (``a2 h`` up to
    0.97) and the TCP error reaches 0.25 mm (0.23 mm without the disturbance, 0.014 mm at
    1 kHz: sampling, not the disturbance); on the strokes it stays <= 0.17 mm.  The law is kept
    as the seed gives it; :class:`~planner.sim.controllers.MDCFeedforward` removes the ramp.

    If ``u_limit`` clips the command, the prediction uses the applied input,
    ``x2^*(k+1) = x2 + h (f + beta (u_applied - u_es))``, which is eq. 47 when nothing is
    clipped and keeps ``u_es`` from winding up when it is.

    Parameters
    ----------
    a1, a2, b
        Model parameters of eq. 41 per axis (1/s^2, 1/s, rad/s^2 per unit u); ``None`` takes the
        averages of seed 000 Table 6.  They may differ from the plant's (robustness).
    c
        Manifold coefficient ``c_1``, 1/s (seed 000 Table 7: 20).
    u_limit
        Optional symmetric limit on ``u`` (units of eq. 41).
    lead
        Beyond the seed (0 = eq. 46 as printed): the input applied adds ``lead`` times the last
        step of ``u_es``, i.e. extrapolates the estimate of what the model missed by one sample
        (``lead = 1`` is exact for a disturbance that ramps); the prediction of eq. 47 and the
        update of eq. 46 keep ``u_es`` itself, so the estimate stays the seed's.
    """

    def __init__(
        self,
        a1: ArrayLike | None = None,
        a2: ArrayLike | None = None,
        b: ArrayLike | None = None,
        *,
        c: ArrayLike = MDC_C,
        u_limit: ArrayLike | None = None,
        lead: float = 0.0,
    ) -> None:
        self._a1, self._a2, self._b = a1, a2, b
        self._c, self._u_limit = c, u_limit
        self.lead = float(lead)
        self.h = 0.0
        self.n_axes = 0

    def reset(self, h: float, n_axes: int) -> None:
        """Clear ``u_es`` and the prediction for period ``h`` [s] and ``n_axes`` axes."""
        self.h = check_period(h)
        n = int(n_axes)
        self.n_axes = n
        if (self._a1 is None or self._a2 is None or self._b is None) and n != AXIS_TABLE6.shape[0]:
            raise InputError(f"expected a1, a2, b for {n} axes (Table 6 gives 7)", where="MDC")
        self.a1 = axis_vector("a1", AXIS_TABLE6[:, 0] if self._a1 is None else self._a1, n)
        self.a2 = axis_vector("a2", AXIS_TABLE6[:, 1] if self._a2 is None else self._a2, n)
        self.b = axis_vector("b", AXIS_TABLE6[:, 2] if self._b is None else self._b, n)
        if np.any(self.b == 0.0):
            raise InputError(f"expected non-zero input gains, found {self.b!r}", where="b")
        self.c = axis_vector("c", self._c, n)
        self.u_limit = command_limits("u_limit", self._u_limit, n)
        self.u_es = np.zeros(n)
        self._es_step = np.zeros(n)
        self._x2_star: FloatArray | None = None

    def command(
        self, k: int, y_meas: FloatArray, yd_meas: FloatArray | None, ref: Reference
    ) -> FloatArray:
        """Eq. 45 input at sample ``k`` from measured ``y`` [rad], ``y'`` [rad/s] and the reference."""
        if yd_meas is None:
            raise InputError("MDC needs the measured rate, found None", where="yd_meas")
        h, beta = self.h, -self.b
        x1 = ref.q - y_meas
        x2 = ref.qd - yd_meas
        f = ref.qdd + self.a2 * yd_meas + self.a1 * y_meas
        if self._x2_star is not None:
            u_es = self.u_es - (x2 - self._x2_star) / (beta * h)  # eq. 46
            self._es_step = u_es - self.u_es
            self.u_es = u_es
        s_next = self.c * (x1 + h * x2)  # sum_i c_i [x_i + h x_{i+1}]
        u_est = self.u_es + self.lead * self._es_step if self.lead else self.u_es
        u = -f / beta - (s_next + x2) / (beta * h) + u_est  # eq. 45
        u_app = np.clip(u, -self.u_limit, self.u_limit)
        # eq. 47 (identical to -s_next when u is not clipped)
        self._x2_star = x2 + h * (f + beta * (u_app - self.u_es))
        return u_app

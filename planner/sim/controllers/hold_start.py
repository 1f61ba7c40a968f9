"""A controller that starts from holding the first reference sample, as on a real cell.

In: one of :class:`~planner.sim.controllers.MDC`, :class:`~planner.sim.controllers.PID`,
:class:`~planner.sim.controllers.DualLoop`, the input that held the plant at rest (plant units)
and the first reference sample (rad, rail m).  Out: the same controller with its integrator
preloaded, optionally blind to the reference rate (seed 001's PID strategy).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from planner.sim.controllers.dual_loop import DualLoop
from planner.sim.controllers.interfaces import Reference
from planner.sim.controllers.mdc import MDC
from planner.sim.controllers.pid import PID

FloatArray = NDArray[np.float64]


class HoldStart:
    """A controller that starts from holding ``q_hold`` and optionally ignores the reference rate.

    Parameters
    ----------
    inner
        :class:`MDC`, :class:`PID` or :class:`DualLoop`.
    u_hold
        Input that held the plant at rest at ``q_hold`` before ``t[0]`` (plant units).
    q_hold
        First reference sample (rad, rail m).
    drop_reference_rate
        Pass ``q_ref' = q_ref'' = 0`` to ``inner``: turns the dual loop (without feedforward) into
        seed 001's PID strategy, i.e. removes ``Gc(s) = s``.
    """

    def __init__(
        self,
        inner: MDC | PID | DualLoop,
        u_hold: FloatArray,
        q_hold: FloatArray,
        drop_reference_rate: bool = False,
    ) -> None:
        self.inner = inner
        self.u_hold = u_hold
        self.q_hold = q_hold
        self.drop_reference_rate = drop_reference_rate
        self._zero = np.zeros_like(np.asarray(q_hold, dtype=float))

    def reset(self, h: float, n_axes: int) -> None:
        """Reset ``inner`` and load its integrator with the holding input."""
        c = self.inner
        c.reset(h, n_axes)
        self._zero = np.zeros(n_axes)
        if isinstance(c, DualLoop):
            c.integral = c.holding_integral(self.u_hold, self.q_hold)
        elif isinstance(c, PID):
            c.integral = np.divide(
                self.u_hold, c.ki, out=np.zeros_like(self.u_hold), where=c.ki != 0.0
            )
        elif isinstance(c, MDC):
            # at rest on the reference: u = a1 y / b + u_es
            c.u_es = self.u_hold - c.a1 * self.q_hold / c.b

    def command(
        self, k: int, y_meas: FloatArray, yd_meas: FloatArray | None, ref: Reference
    ) -> FloatArray:
        """The inner controller's command (reference rate removed if asked)."""
        if self.drop_reference_rate:
            ref = Reference(ref.q, self._zero, self._zero)
        return self.inner.command(k, y_meas, yd_meas, ref)

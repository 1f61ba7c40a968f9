"""The time law of one stroke: :class:`StrokeTiming` and its :class:`SlowSection` records."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner.timing.checks import FloatArray, _times

# spec (task brief): a stroke section is reported as slow where sd < 0.99 v.
SLOW_RATIO = 0.99


class SlowSection(NamedTuple):
    """A part of a stroke where the path speed is below ``SLOW_RATIO`` of the commanded speed.

    Attributes
    ----------
    s_start, s_end
        Arc length (m) where the speed falls below and rises back above 0.99 v.
    speed_ratio
        Lowest sd / v in the section (-).
    joint
        Index of the joint whose limit is active at the slowest point.
    limit
        Which limit of that joint: ``'velocity'``, ``'acceleration'`` or ``'torque'``.
    """

    s_start: float
    s_end: float
    speed_ratio: float
    joint: int
    limit: str


@dataclass(frozen=True, eq=False)
class StrokeTiming:
    """Time law s(t) of one stroke: piecewise constant path acceleration on a grid.

    Attributes
    ----------
    duration
        Stroke duration (s).
    speed
        Commanded TCP speed v (m/s).
    start_speed, end_speed
        Path speed at the first and last sample (m/s).
    min_speed_ratio
        Lowest sd / v over the stroke (-); 1 when the stroke runs at v everywhere.
    slow_sections
        Sections with sd < 0.99 v, with the joint limit that binds (see :class:`SlowSection`).
    grid_s, grid_sd, grid_t
        TOPP-RA grid (m), path speed there (m/s) and the time it is reached (s): (M+1,).
    grid_sdd
        Path acceleration on each grid interval (m/s^2): (M,).
    """

    duration: float
    speed: float
    start_speed: float
    end_speed: float
    min_speed_ratio: float
    slow_sections: tuple[SlowSection, ...]
    grid_s: FloatArray
    grid_sd: FloatArray
    grid_t: FloatArray
    grid_sdd: FloatArray

    def _interval(self, t: ArrayLike) -> tuple[NDArray[np.intp], FloatArray]:
        tt = _times(t, self.duration)
        k = np.clip(np.searchsorted(self.grid_t, tt, side="right") - 1, 0, len(self.grid_sdd) - 1)
        return k, tt - self.grid_t[k]

    def s_of_t(self, t: ArrayLike) -> FloatArray:
        """Arc length s (m) at times ``t`` (s) in [0, duration]; same shape as ``t``."""
        k, tau = self._interval(t)
        s = self.grid_s[k] + tau * (self.grid_sd[k] + 0.5 * self.grid_sdd[k] * tau)
        # rounding must not carry s outside the path (q(s) is only defined on it)
        return np.clip(s, self.grid_s[0], self.grid_s[-1])

    def sd_of_t(self, t: ArrayLike) -> FloatArray:
        """Path speed ds/dt (m/s) at times ``t`` (s); same shape as ``t``."""
        k, tau = self._interval(t)
        return np.maximum(self.grid_sd[k] + self.grid_sdd[k] * tau, 0.0)

    def sdd_of_t(self, t: ArrayLike) -> FloatArray:
        """Path acceleration d2s/dt2 (m/s^2) at times ``t`` (s); same shape as ``t``."""
        k, _ = self._interval(t)
        return self.grid_sdd[k]

"""The jerk-limited time law of a stroke piece that rests at an end (a stop corner): stop and go.

In: the piece's joint spline q(s) (m -> rad), its length, commanded speed, which ends rest, the
joint velocity, acceleration and jerk limits and the largest flying speed at an open end.  Out: a
:class:`RestLaw` (a :class:`~planner.timing.stroke_timing.StrokeTiming`): from rest the path speed
rises to a cruise speed V along sd = V h(t / T), h(u) = 3 u^2 - 2 u^3 (the path acceleration is
continuous and 0 at both ends of the ramp, the path jerk bounded), cruises at V and falls back to
rest the same way.  A ramp covers V T / 2 of the path.

V is the commanded speed when the limits allow it, else the largest of ``_CRUISE_SHARES`` of it
that does; T the shortest of ``_RAMP_TIMES`` that keeps every joint within its velocity,
acceleration and jerk limits, checked on a dense time grid of the whole law.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike

from planner.timing.checks import FloatArray
from planner.timing.stroke_timing import SLOW_RATIO, SlowSection, StrokeTiming

#: Shares of the commanded speed tried as the cruise speed. assumption: 1 % steps to 0.9, then
#: coarser (below 0.9 the stroke is reported slow anyway).
_CRUISE_SHARES = (1.0, 0.99, 0.98, 0.97, 0.96, 0.95, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3, 0.2, 0.1)
#: Ramp durations tried (s). assumption: a doubling ladder from 50 ms to 3.2 s.
_RAMP_TIMES = (0.05, 0.1, 0.2, 0.4, 0.8, 1.6, 3.2)
#: Time samples per ramp and per metre of cruise for the limit check. assumption: dense enough
#: that the smooth law's extrema are seen to well under 1 %.
_RAMP_SAMPLES = 64
_CRUISE_SAMPLES_PER_M = 2000


@dataclass(frozen=True, eq=False)
class RestLaw(StrokeTiming):
    """Ramp, cruise, ramp: ``ramps`` (T0, T1) s (0 at a flying end), ``cruise`` V m/s, ``length``
    of the piece m.  ``stops`` lists the ramps as (s_start, s_end) m."""

    cruise: float = 0.0
    ramps: tuple[float, float] = (0.0, 0.0)
    length: float = 0.0
    stops: tuple[tuple[float, float], ...] = ()

    def _parts(self, t: ArrayLike) -> tuple[FloatArray, ...]:
        """s, sd, sdd, sddd at times t (s): (M,) each."""
        tt = np.clip(np.asarray(t, float), 0.0, self.duration)
        V, (T0, T1), L = self.cruise, self.ramps, self.length
        d0, d1 = V * T0 / 2.0, V * T1 / 2.0
        t_cruise_end = T0 + (L - d0 - d1) / V
        s = d0 + V * (tt - T0)
        sd = np.full(tt.shape, V)
        sdd = np.zeros(tt.shape)
        sddd = np.zeros(tt.shape)
        if T0 > 0:
            up = tt < T0
            u = tt[up] / T0
            s[up] = V * T0 * (u**3 - 0.5 * u**4)
            sd[up] = V * (3 * u**2 - 2 * u**3)
            sdd[up] = V / T0 * 6 * u * (1 - u)
            sddd[up] = V / T0**2 * 6 * (1 - 2 * u)
        if T1 > 0:
            down = tt > t_cruise_end
            u = (self.duration - tt[down]) / T1
            s[down] = L - V * T1 * (u**3 - 0.5 * u**4)
            sd[down] = V * (3 * u**2 - 2 * u**3)
            sdd[down] = -V / T1 * 6 * u * (1 - u)
            sddd[down] = V / T1**2 * 6 * (1 - 2 * u)
        return np.clip(s, 0.0, L), sd, sdd, sddd

    def s_of_t(self, t: ArrayLike) -> FloatArray:
        return self._parts(t)[0]

    def sd_of_t(self, t: ArrayLike) -> FloatArray:
        return self._parts(t)[1]

    def sdd_of_t(self, t: ArrayLike) -> FloatArray:
        return self._parts(t)[2]


def _law(length: float, speed: float, cruise: float, ramps: tuple[float, float]) -> RestLaw:
    """The law of a piece of ``length`` m cruising at ``cruise`` m/s (commanded ``speed``)."""
    T0, T1 = ramps
    d0, d1 = cruise * T0 / 2.0, cruise * T1 / 2.0
    duration = T0 + T1 + (length - d0 - d1) / cruise
    stops = tuple(x for x in ((0.0, d0), (length - d1, length)) if x[1] > x[0])
    grid_s = np.array([0.0, length])
    sd_ends = np.array([0.0 if T0 > 0 else cruise, 0.0 if T1 > 0 else cruise])
    return RestLaw(
        duration=float(duration),
        speed=speed,
        start_speed=float(sd_ends[0]),
        end_speed=float(sd_ends[1]),
        min_speed_ratio=cruise / speed,
        slow_sections=(),
        grid_s=grid_s,
        grid_sd=sd_ends,
        grid_t=np.array([0.0, duration]),
        grid_sdd=np.zeros(1),
        cruise=cruise,
        ramps=(T0, T1),
        length=length,
        stops=stops,
    )


def _excess(
    law: RestLaw, derivatives: tuple[Callable, Callable, Callable], limits: tuple[FloatArray, ...]
) -> tuple[float, int, str]:
    """Largest joint rate / its limit over the law (dense time grid), the joint and the kind."""
    n = _RAMP_SAMPLES * 2 + int(_CRUISE_SAMPLES_PER_M * law.length) + 2
    t = np.linspace(0.0, law.duration, n)
    s, sd, sdd, sddd = law._parts(t)
    d1, d2, d3 = (np.asarray(f(s)) for f in derivatives)
    vel = d1 * sd[:, None]
    acc = d2 * (sd**2)[:, None] + d1 * sdd[:, None]
    jerk = d3 * (sd**3)[:, None] + 3 * d2 * (sd * sdd)[:, None] + d1 * sddd[:, None]
    worst = (0.0, 0, "velocity")
    for kind, value, lim in zip(("velocity", "acceleration", "jerk"), (vel, acc, jerk), limits):
        ratio = np.abs(value) / lim
        j = int(np.argmax(ratio.max(axis=0)))
        if ratio[:, j].max() > worst[0]:
            worst = (float(ratio[:, j].max()), j, kind)
    return worst


def rest_law(
    length: float,
    speed: float,
    rests: tuple[bool, bool],
    derivatives: tuple[Callable, Callable, Callable],
    limits: tuple[FloatArray, FloatArray, FloatArray],
    flying_cap: float,
) -> RestLaw | None:
    """The stop-and-go law of a piece (see the module docstring), None when no cruise speed
    and ramp of the ladders keeps the limits.

    Parameters
    ----------
    length
        Piece length, m.
    speed
        Commanded TCP speed, m/s.
    rests
        Whether the piece rests at its start and at its end.
    derivatives
        q_s, q_ss, q_sss of the joint spline: arc lengths (M,) m -> (M, dof).
    limits
        Joint velocity, acceleration and jerk limits (dof,) each.
    flying_cap
        Largest path speed (m/s) at an open (flying) end.
    """
    last: tuple[float, int, str] | None = None
    for share in _CRUISE_SHARES:
        cruise = speed * share
        if not rests[0] or not rests[1]:
            if cruise > flying_cap:
                continue
        for T in _RAMP_TIMES:
            ramps = (T if rests[0] else 0.0, T if rests[1] else 0.0)
            if cruise * (ramps[0] + ramps[1]) / 2.0 > length:
                break  # no room to reach the cruise speed and stop again
            law = _law(length, speed, cruise, ramps)
            ratio, j, kind = _excess(law, derivatives, limits)
            if ratio <= 1.0:
                return _with_sections(law, last)
            last = (ratio, j, kind)
    return None


def _with_sections(law: RestLaw, refused: tuple[float, int, str] | None) -> RestLaw:
    """The law with its cruise listed as a slow section when it is below 99 % of the commanded
    speed (named by the limit that refused the next faster cruise)."""
    if law.cruise >= SLOW_RATIO * law.speed or refused is None:
        return law
    a = law.stops[0][1] if law.ramps[0] > 0 else 0.0
    b = law.length - (law.cruise * law.ramps[1] / 2.0)
    slow = (SlowSection(a, b, law.cruise / law.speed, refused[1], refused[2]),)
    return replace(law, slow_sections=slow)

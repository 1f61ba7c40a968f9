"""The jerk-limited time law of a stroke piece that rests at an end (a stop corner): stop and go.

In: the piece's joint spline q(s) (m -> rad), its length, commanded speed, which ends rest, the
joint velocity, acceleration and jerk limits and the largest flying speed at an open end.  Out: a
:class:`RestLaw` (a :class:`~planner.timing.stroke_timing.StrokeTiming`): from rest the path speed
rises to a cruise speed V along sd = V h(t / T), h(u) = 3 u^2 - 2 u^3 (the path acceleration is
continuous and 0 at both ends of the ramp, the path jerk bounded), cruises at V and falls back to
rest the same way.  A ramp covers V T / 2 of the path.

A family of such laws is one ramp length d = V T / 2 (m of path) time-scaled: s(t) -> s(c t)
keeps the path and d and scales every joint velocity by c, acceleration by c^2 and jerk by c^3,
so the largest c that keeps the limits is exact from one evaluation (the peaks on a dense time
grid of the whole law).  The law is the fastest over d (the shortest duration; its cruise speed V
at most the commanded speed and, at a flying end, the flying cap), found over a halving ladder of
d refined by golden-section search.  A cruise below 99 % of the commanded speed is a slow section named by the
joint and limit that bind (brought to 1 - ``_LIMIT_MARGIN`` of it).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike

from planner.timing.checks import FloatArray
from planner.timing.stroke_timing import SLOW_RATIO, SlowSection, StrokeTiming

#: Rungs of the halving ladder of ramp lengths d (from the longest the piece allows down).
#: assumption: 14 rungs reach 1/8192 of it (0.05 mm on a 400 mm piece).
_D_LADDER = 14
#: Golden-section steps refining d. assumption: 24 steps shrink the bracket
#: (a factor 4 in d) to ~1e-5 relative, far below what changes the speed.
_REFINE_STEPS = 24
#: Share of every limit the scaled law leaves unused. assumption: 0.1 %, for the peaks between
#: the grid samples (the grid sees them to well under that).
_LIMIT_MARGIN = 1e-3
_KINDS = ("velocity", "acceleration", "jerk")
#: Time samples per ramp (at least) and per metre of path for the limit check: each ramp has its
#: own grid, as dense in s as the cruise's at its fastest, so a short ramp is seen as well as a
#: long one. assumption: 2000 / m = 0.5 mm, a few samples per interval of the joint spline (its
#: q_sss is piecewise constant, the jerk's spikes are per interval); the ramp's jerk peaks at its
#: ends, which are samples.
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


def _peaks(
    law: RestLaw, derivatives: tuple[Callable, Callable, Callable], limits: tuple[FloatArray, ...]
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Per kind (velocity, acceleration, jerk) the largest joint rate / its limit over the law
    (dense time grid), the joint where it is reached and the arc length there (m): (3,) each."""
    T0, T1 = law.ramps
    n_cruise = int(_CRUISE_SAMPLES_PER_M * law.length) + 2
    # a ramp of T s runs at most 1.5 V: n samples uniform in time are 1.5 V T / n apart in s
    n0, n1 = (
        max(_RAMP_SAMPLES, int(1.5 * _CRUISE_SAMPLES_PER_M * law.cruise * T) + 2) for T in (T0, T1)
    )
    # the jerk steps where a ramp meets the cruise: both one-sided values are samples (the
    # ramp's grid ends a hair inside it, the cruise's starts at the step)
    inside = 1.0 - 1e-12
    t_down = law.duration - T1 * inside
    t = np.concatenate(
        [
            np.linspace(0.0, T0 * inside, n0 if T0 > 0 else 1),
            np.linspace(T0, law.duration - T1, n_cruise),
            np.linspace(t_down, law.duration, n1 if T1 > 0 else 1),
        ]
    )
    s, sd, sdd, sddd = law._parts(t)
    d1, d2, d3 = (np.asarray(f(s)) for f in derivatives)
    vel = d1 * sd[:, None]
    acc = d2 * (sd**2)[:, None] + d1 * sdd[:, None]
    jerk = d3 * (sd**3)[:, None] + 3 * d2 * (sd * sdd)[:, None] + d1 * sddd[:, None]
    ratio, joint, where = np.zeros(3), np.zeros(3, int), np.zeros(3)
    for k, (value, lim) in enumerate(zip((vel, acc, jerk), limits)):
        r = np.abs(value) / lim
        i, j = np.unravel_index(int(np.argmax(r)), r.shape)
        ratio[k], joint[k], where[k] = r[i, j], j, s[i]
    return ratio, joint, where


def _scale(ratio: FloatArray) -> tuple[float, int]:
    """The time scale c that brings the peaks ``ratio`` (velocity, acceleration, jerk) to
    1 - _LIMIT_MARGIN of their limits (they go as c, c^2, c^3) and the kind that binds."""
    top = 1.0 - _LIMIT_MARGIN
    c = [(top / r) ** (1.0 / (k + 1)) if r > 0 else np.inf for k, r in enumerate(ratio)]
    k = int(np.argmin(c))
    return float(c[k]), k


class _Family:
    """The stop-and-go laws of a piece with ramps of ``d`` m of path each: the law at the
    commanded speed, time-scaled by the largest c <= ``top`` that keeps the limits."""

    def __init__(
        self,
        length: float,
        speed: float,
        rests: tuple[bool, bool],
        derivatives: tuple[Callable, Callable, Callable],
        limits: tuple[FloatArray, FloatArray, FloatArray],
        top: float,
    ) -> None:
        self.length, self.speed, self.rests, self.top = length, speed, rests, top
        self.derivatives, self.limits = derivatives, limits

    def scale(self, d: float) -> float:
        """The largest cruise share (<= top) of a law with ramps of ``d`` m."""
        return min(self.top, _scale(self._peaks(d)[0])[0])

    def _peaks(self, d: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        return _peaks(self.law(d, 1.0), self.derivatives, self.limits)

    def law(self, d: float, c: float) -> RestLaw:
        """The law with ramps of ``d`` m cruising at c times the commanded speed."""
        cruise = c * self.speed
        T = 2.0 * d / cruise
        ramps = (T if self.rests[0] else 0.0, T if self.rests[1] else 0.0)
        return _law(self.length, self.speed, cruise, ramps)


def _best_ramp(family: _Family) -> tuple[float, float]:
    """The ramp length d (m) of the fastest law (the shortest duration, (L + d n) / (c v) with
    n resting ends) and its cruise share c: the best rung of a halving ladder of d, refined by
    golden-section search on log d between its neighbours."""
    n_rest = sum(family.rests)
    d_max = family.length / (2.0 if n_rest == 2 else 1.0)

    def duration(log_d: float) -> tuple[float, float]:
        c = family.scale(float(np.exp(log_d)))
        return (family.length + n_rest * np.exp(log_d)) / max(c, 1e-300), c

    x = np.log(d_max) - np.log(2.0) * np.arange(_D_LADDER)
    best = [duration(v) for v in x]
    i = int(np.argmin([b[0] for b in best]))
    a, b = x[min(i + 1, x.size - 1)], x[max(i - 1, 0)]
    g = (np.sqrt(5.0) - 1.0) / 2.0
    x1, x2 = b - g * (b - a), a + g * (b - a)
    f1, f2 = duration(x1), duration(x2)
    for _ in range(_REFINE_STEPS):
        if f1[0] <= f2[0]:
            b, x2, f2 = x2, x1, f1
            x1 = b - g * (b - a)
            f1 = duration(x1)
        else:
            a, x1, f1 = x1, x2, f2
            x2 = a + g * (b - a)
            f2 = duration(x2)
    candidates = [(best[i], x[i]), (f1, x1), (f2, x2)]
    (_, c), log_d = min(candidates, key=lambda item: item[0][0])
    return float(np.exp(log_d)), float(c)


def rest_law(
    length: float,
    speed: float,
    rests: tuple[bool, bool],
    derivatives: tuple[Callable, Callable, Callable],
    limits: tuple[FloatArray, FloatArray, FloatArray],
    flying_cap: float,
    flying_limit: tuple[int, str] = (0, "velocity"),
) -> RestLaw | None:
    """The fastest stop-and-go law of a piece (see the module docstring), None when none keeps
    the limits at a cruise speed above 0.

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
        Largest path speed (m/s) at an open (flying) end (ignored when both ends rest).
    flying_limit
        The joint and limit that set ``flying_cap`` (they name a cruise it slows).
    """
    top = 1.0 if all(rests) else min(1.0, flying_cap / speed)
    if not top > 0.0 or length <= 0.0:
        return None
    family = _Family(length, speed, rests, derivatives, limits, top)
    d, c = _best_ramp(family)
    if not (np.isfinite(c) and c > 0.0):
        return None
    law = family.law(d, c)
    ratio, joint, where = _peaks(law, derivatives, limits)
    if ratio.max() > 1.0:  # pragma: no cover - the time scaling is exact on the same grid
        return None
    if law.cruise >= SLOW_RATIO * speed:
        return law
    # slow: named by the limit that binds (the one the time scaling brought to its limit), or
    # by the one of the flying end's cap when that is what holds the cruise
    k = _scale(ratio)[1]
    named = (int(joint[k]), _KINDS[k]) if c < top * (1.0 - 1e-9) else flying_limit
    a = law.stops[0][1] if law.ramps[0] > 0 else 0.0
    b = length - law.cruise * law.ramps[1] / 2.0
    slow = SlowSection(a, b, law.cruise / speed, *named)
    return replace(law, slow_sections=(slow,))

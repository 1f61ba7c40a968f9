"""The jerk-limited stroke time law: TOPP-RA's path-speed profile smoothed where it changes.

In: a TOPP-RA :class:`~planner.timing.stroke_timing.StrokeTiming`, the stroke's joint spline
q(s) and its derivatives, the joint velocity, acceleration and jerk limits.  Out: a
:class:`SmoothStrokeTiming` whose s(t) is a C2 cubic spline (or the TOPP-RA law unchanged when
it runs at constant speed, rests at an end, or no smoothing width meets the limits).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import CubicSpline

from planner.timing.checks import FloatArray
from planner.timing.stroke_timing import SlowSection, StrokeTiming

#: q(s) derivative of a joint spline: arc lengths (M,) (m) -> (M, dof).
PathDerivative = Callable[[FloatArray], FloatArray]


@dataclass(frozen=True)
class SmoothStrokeTiming(StrokeTiming):
    """A stroke time law whose s(t) is a C2 cubic spline (see :func:`_smooth_time_law`)."""

    law: CubicSpline | None = None

    def s_of_t(self, t: ArrayLike) -> FloatArray:
        return np.clip(self.law(np.clip(t, 0.0, self.duration)), self.grid_s[0], self.grid_s[-1])

    def sd_of_t(self, t: ArrayLike) -> FloatArray:
        return np.maximum(self.law(np.clip(t, 0.0, self.duration), 1), 0.0)

    def sdd_of_t(self, t: ArrayLike) -> FloatArray:
        return self.law(np.clip(t, 0.0, self.duration), 2)


def _constant_speed(timing: StrokeTiming) -> bool:
    """The stroke runs at its commanded speed everywhere, flying start and end included."""
    v = timing.speed * (1.0 - 1e-9)
    return timing.min_speed_ratio > 1.0 - 1e-9 and timing.start_speed >= v and timing.end_speed >= v


#: Widths (m) of the smoothing window tried on a stroke's path-speed profile. assumption.
SMOOTHING_WIDTHS = (0.01, 0.02, 0.04, 0.08, 0.16, 0.32)


def _smooth_time_law(
    timing: StrokeTiming,
    s: FloatArray,
    spline: CubicSpline,
    d1: PathDerivative,
    d2: PathDerivative,
    vlim: FloatArray,
    alim: FloatArray,
    jlim: FloatArray,
    rate_hz: float,
) -> StrokeTiming:
    """Make a TOPP-RA time law jerk-limited where its path speed is not constant.

    TOPP-RA's path acceleration is piecewise constant, so the joint acceleration steps where the
    profile switches (slow sections, capped flying ends) and the jerk limit is broken there.  The
    path-speed profile x(s) = sd^2 is replaced by a smoothed lower envelope: a running minimum of
    width 2w, then a Hann window of the same width.  Every value of the result is an average of
    values <= x(s) (the minimum over a window that contains s), so it never exceeds TOPP-RA's
    profile and the joint velocity limits keep holding; the acceleration and jerk limits are
    checked on the output rate's grid and the smallest width that meets both is kept (the TOPP-RA
    law when none does).  Any monotonic time law keeps the TCP exactly on the path.
    """
    if timing.start_speed <= 0.0 or timing.end_speed <= 0.0 or s.size < 5:
        return timing  # rest ends (stop corners) keep TOPP-RA's law
    x = np.interp(s, timing.grid_s, timing.grid_sd**2)  # exact: x is linear per interval
    qsss = spline.derivative(3)(s)
    # at constant path speed the joint jerk is q_sss sd^3: cap sd there as well
    # (assumption: 90 % of the jerk limit, the rest for the speed changes)
    caps = (0.9 * jlim / np.maximum(np.abs(qsss), 1e-12)) ** (2.0 / 3.0)
    if _constant_speed(timing) and np.all(caps.min(axis=1) >= x):
        return timing  # constant speed within the jerk limits: no switch, nothing to smooth
    qs, qss = d1(s), d2(s)
    x_topp = x
    x = np.minimum(x, caps.min(axis=1))
    best = _smallest_admissible_smoothing(s, x, (qs, qss, qsss), (vlim, alim, jlim))
    if best is None:
        return timing
    xs, sd = best
    return _smooth_timing(timing, s, xs, sd, x_topp, caps)


def _smallest_admissible_smoothing(
    s: FloatArray,
    x: FloatArray,
    derivatives: tuple[FloatArray, FloatArray, FloatArray],
    limits: tuple[FloatArray, FloatArray, FloatArray],
) -> tuple[FloatArray, FloatArray] | None:
    """The smoothed profile (x, sd) of the smallest width that meets the limits, or None.

    ``x`` (m^2/s^2) is the capped TOPP-RA profile at the samples ``s`` (m); ``derivatives`` are
    q_s, q_ss, q_sss there and ``limits`` the joint velocity, acceleration and jerk limits.
    """
    from scipy.ndimage import convolve1d, minimum_filter1d

    ds = float(np.median(np.diff(s)))
    for w in SMOOTHING_WIDTHS:
        half = int(round(w / ds))
        if half < 1 or 2 * half + 1 > s.size:
            continue
        xm = minimum_filter1d(x, 2 * half + 1, mode="nearest")
        k = np.hanning(2 * half + 3)[1:-1]
        xs = convolve1d(xm, k / k.sum(), mode="nearest")
        xs = np.minimum(xs, x)  # rounding only
        sd = np.sqrt(np.maximum(xs, 0.0))
        if sd.min() <= 0.0:
            continue
        if _within_limits(s, xs, sd, derivatives, limits):
            return xs, sd
    return None


def _within_limits(
    s: FloatArray,
    xs: FloatArray,
    sd: FloatArray,
    derivatives: tuple[FloatArray, FloatArray, FloatArray],
    limits: tuple[FloatArray, FloatArray, FloatArray],
) -> bool:
    """The joint acceleration and jerk of profile ``xs`` within the limits, and its end states
    leavable by a jerk-limited move."""
    qs, qss, qsss = derivatives
    vlim, alim, jlim = limits
    sdd = np.gradient(xs, s) / 2.0
    sddd = np.gradient(sdd, s) * sd  # d(sdd)/dt
    acc = qss * xs[:, None] + qs * sdd[:, None]
    jerk = qsss * (sd**3)[:, None] + 3 * qss * (sd * sdd)[:, None] + qs * sddd[:, None]
    # the Ruckig moves must reach (leave) the end states within the jerk limit: from a state
    # (qd, qdd) the speed still changes by qdd^2 / (2 j) before the acceleration is zero
    ends = np.abs(qs[[0, -1]] * sd[[0, -1], None]) + acc[[0, -1]] ** 2 / (2.0 * jlim)
    return bool(
        np.all(np.abs(acc) <= alim) and np.all(np.abs(jerk) <= jlim) and np.all(ends <= vlim)
    )


def _smooth_timing(
    timing: StrokeTiming,
    s: FloatArray,
    xs: FloatArray,
    sd: FloatArray,
    x_topp: FloatArray,
    caps: FloatArray,
) -> SmoothStrokeTiming:
    """The time law of the smoothed profile ``xs`` (m^2/s^2), ``sd`` (m/s) at the samples ``s``."""
    dt = 2.0 * np.diff(s) / (sd[1:] + sd[:-1])
    grid_t = np.concatenate([[0.0], np.cumsum(dt)])
    # s(t) as a C2 cubic spline through the grid (end slopes = the end speeds): the path
    # acceleration is continuous, so the joint acceleration has no steps
    law = CubicSpline(grid_t, s, bc_type=((1, float(sd[0])), (1, float(sd[-1]))))
    # the spline's speed between its knots may dip below the knots' (by ~1e-4): the lowest
    # speed and each section's are taken on a grid 8 times finer than the knots
    t_fine = np.linspace(0.0, grid_t[-1], 8 * (grid_t.size - 1) + 1)
    s_fine, sd_fine = law(t_fine), law(t_fine, 1)
    sections = [
        x._replace(
            speed_ratio=min(
                x.speed_ratio,
                float(sd_fine[(s_fine >= x.s_start) & (s_fine <= x.s_end)].min(initial=np.inf))
                / timing.speed,
            )
        )
        for x in _slow_sections(s, sd, timing, x_topp, caps)
    ]
    return SmoothStrokeTiming(
        duration=float(grid_t[-1]),
        speed=timing.speed,
        start_speed=float(sd[0]),
        end_speed=float(sd[-1]),
        min_speed_ratio=float(min(sd.min(), sd_fine.min()) / timing.speed),
        slow_sections=tuple(sections),
        grid_s=s.copy(),
        grid_sd=sd,
        grid_t=grid_t,
        grid_sdd=np.diff(xs) / (2.0 * np.diff(s)),
        law=law,
    )


def _slow_sections(
    s: FloatArray, sd: FloatArray, timing: StrokeTiming, x_topp: FloatArray, caps: FloatArray
) -> tuple[SlowSection, ...]:
    """Sections below 99 % of the commanded speed of a smoothed law, naming the binding limit:
    the jerk cap where it is below TOPP-RA's profile at the slowest point, else TOPP-RA's own
    section there."""
    slow = sd < 0.99 * timing.speed
    out = []
    edges = np.flatnonzero(np.diff(np.concatenate([[0], slow.astype(int), [0]])))
    for a, b in zip(edges[::2], edges[1::2]):
        k = a + int(np.argmin(sd[a:b]))
        ratio = float(sd[k] / timing.speed)
        j = int(np.argmin(caps[k]))
        if caps[k, j] < x_topp[k] * (1.0 - 1e-9):
            out.append(SlowSection(float(s[a]), float(s[b - 1]), ratio, j, "jerk"))
            continue
        near = [x for x in timing.slow_sections if x.s_start <= s[k] <= x.s_end]
        src = (
            near[0]
            if near
            else min(
                timing.slow_sections,
                default=None,
                key=lambda x: abs(0.5 * (x.s_start + x.s_end) - s[k]),
            )
        )
        out.append(
            SlowSection(
                float(s[a]),
                float(s[b - 1]),
                ratio,
                src.joint if src else j,
                src.limit if src else "jerk",
            )
        )
    return tuple(out)

"""The jerk-limited stroke time law (planner.timing.jerk_law) against independent oracles.

Oracles: finite differences of q(s(t)) sampled densely (not the law's own derivatives), the
exact time-dilation identity s_c(t) = s(c t), and the stop-and-go ramp's own parametric form.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from planner.timing.jerk_law import (
    SmoothStrokeTiming,
    _law_of,
    _ramp_shape,
    _smooth_time_law,
)
from planner.timing.stroke import time_stroke

#: A two-joint path (rad) over 0.3 m: a ramp and a wiggle whose q_sss is large (jerk-bound).
S = np.linspace(0.0, 0.3, 301)
Q = np.column_stack([2.0 * S, 0.05 * np.sin(40.0 * S)])
VLIM, ALIM = np.array([1.5, 1.5]), np.array([4.0, 4.0])
SPEED = 0.5  # m/s


def _fd_rates(timing, spline: CubicSpline, rate: float = 2000.0) -> tuple[np.ndarray, ...]:
    """1st, 2nd, 3rd divided differences (times k!) of q(s(t)) sampled at ``rate`` Hz."""
    t = np.arange(0.0, timing.duration, 1.0 / rate)
    q = spline(timing.s_of_t(t))
    h = 1.0 / rate
    d1 = np.diff(q, axis=0) / h
    return d1, np.diff(d1, axis=0) / h, np.diff(q, 3, axis=0) / h**3


@pytest.mark.parametrize("jerk", [60.0, 5.0, 0.5])
@pytest.mark.parametrize("ends", ["flying", "rest"])
def test_smoothed_law_holds_every_limit_by_finite_differences(jerk: float, ends: str) -> None:
    jlim = np.array([jerk, jerk])
    spline = CubicSpline(S, Q, axis=0)
    end = None if ends == "flying" else 0.0
    topp = time_stroke(S, Q, SPEED, VLIM, ALIM, start_speed=end, end_speed=end)
    law = _smooth_time_law(
        topp, S, spline, spline.derivative(1), spline.derivative(2), VLIM, ALIM, jlim, 250.0
    )
    assert isinstance(law, SmoothStrokeTiming)  # never TOPP-RA's law, whose jerk is unbounded
    v, a, j = _fd_rates(law, spline)
    keep = 1.0 + 1e-6
    assert np.all(np.abs(v) <= VLIM * keep)
    assert np.all(np.abs(a) <= ALIM * keep)
    assert np.all(np.abs(j) <= jlim * keep), np.abs(j).max(axis=0) / jlim
    if ends == "rest":
        assert law.start_speed == 0.0 and law.end_speed == 0.0
        assert law.s_of_t(np.array([law.duration]))[0] == pytest.approx(S[-1], abs=1e-12)
    # the tighter the jerk limit the slower: a limit that binds is reported as a slow section
    if jerk <= 0.5:
        assert law.min_speed_ratio < 0.99 and law.slow_sections
        assert {x.limit for x in law.slow_sections} <= {"velocity", "acceleration", "jerk"}


def test_time_dilation_scales_the_law_exactly() -> None:
    base = np.full(S.size, 0.25) - 0.1 * np.sin(10.0 * S) ** 2  # a profile x = sd^2, m^2/s^2
    law = _law_of(S, base, None)
    c = 0.37
    slowed = _law_of(S, base * c**2, None)
    t = np.linspace(0.0, slowed.grid_t[-1], 997)
    # s_c(t) = s(c t): the k-th derivative is c^k times the original's (to the rounding of the
    # two spline solves, amplified in the third derivative: 1e-8 of its largest value)
    for nu in range(4):
        want = c**nu * law.law(c * t, nu)
        np.testing.assert_allclose(slowed.law(t, nu), want, rtol=0, atol=1e-8 * np.abs(want).max())


def test_rest_ramp_is_the_stop_and_go_ramp() -> None:
    # the stop-and-go ramp in its own parameter u = t / T: s / d = 2 u^3 - u^4, sd / V = h(u)
    u = np.linspace(0.0, 1.0, 2001)
    r = 2.0 * u**3 - u**4
    np.testing.assert_allclose(_ramp_shape(r), (3.0 * u**2 - 2.0 * u**3) ** 2, atol=1e-12)
    # from rest as s^(4/3) (s ~ t^3: bounded jerk), flat where it meets the cruise
    small = np.array([1e-15, 1e-13, 1e-11])
    np.testing.assert_allclose(_ramp_shape(small), 9.0 * (small / 2.0) ** (4.0 / 3.0), rtol=1e-3)
    assert _ramp_shape(np.array([1.0, 2.0])).tolist() == [1.0, 1.0]
    assert 1.0 - _ramp_shape(np.array([1.0 - 1e-4]))[0] < 1e-6


def test_a_piece_shorter_than_the_smallest_window_is_smoothed_too() -> None:
    s = S[:13]  # 12 mm: shorter than the 10 mm window's 21 samples
    q = Q[:13]
    jlim = np.array([5.0, 5.0])
    spline = CubicSpline(s, q, axis=0)
    topp = time_stroke(s, q, SPEED, VLIM, ALIM, start_speed=0.0, end_speed=0.0)
    law = _smooth_time_law(
        topp, s, spline, spline.derivative(1), spline.derivative(2), VLIM, ALIM, jlim, 250.0
    )
    assert isinstance(law, SmoothStrokeTiming)
    v, a, j = _fd_rates(law, spline)
    assert np.all(np.abs(v) <= VLIM) and np.all(np.abs(a) <= ALIM)
    assert np.all(np.abs(j) <= jlim * (1.0 + 1e-6))

"""The stop-and-go law (planner.timing.rest_law) and the flying-end cap (planner.timing.join).

Oracles: an analytic joint path q(s) with exact derivatives; the law's joint rates from its own
s(t) by finite differences; a brute-force grid over (ramp length, cruise speed) of laws checked
against the limits (the fastest of them can be no faster than the law found); a brute-force
scan of the path speed for the first flying-end state a jerk-limited move cannot take, and the
Ruckig move itself leaving / reaching the state at the cap.
"""

from __future__ import annotations

import numpy as np
import pytest

from planner.timing.join import BOUNDARY_HEADROOM, JointLimits, _boundary_cap, _Piece
from planner.timing.moves import JointState, connect
from planner.timing.rest_law import _LIMIT_MARGIN, _law, _peaks, rest_law

#: An analytic 2-joint path (rad) over a 0.3 m piece, with its 1st-3rd s-derivatives.
K = (3.0, 7.0)


def _q(s):
    s = np.asarray(s, float)
    return np.stack([np.sin(K[0] * s), 0.5 * np.cos(K[1] * s) + s**2], axis=-1)


DERIVS = (
    lambda s: np.stack([K[0] * np.cos(K[0] * s), -0.5 * K[1] * np.sin(K[1] * s) + 2 * s], -1),
    lambda s: np.stack(
        [-(K[0] ** 2) * np.sin(K[0] * s), -0.5 * K[1] ** 2 * np.cos(K[1] * s) + 2], -1
    ),
    lambda s: np.stack([-(K[0] ** 3) * np.cos(K[0] * s), 0.5 * K[1] ** 3 * np.sin(K[1] * s)], -1),
)
LIMITS = (np.array([1.2, 1.0]), np.array([6.0, 5.0]), np.array([40.0, 30.0]))
LENGTH = 0.3


def _fd_ratios(law) -> np.ndarray:
    """Joint velocity, acceleration, jerk / limits from finite differences of q(s(t))."""
    t = np.linspace(0.0, law.duration, 40001)
    h = t[1] - t[0]
    q = _q(law.s_of_t(t))
    return np.array(
        [np.abs(np.diff(q, k, axis=0) / h**k / lim).max() for k, lim in zip((1, 2, 3), LIMITS)]
    )


def test_time_scaling_is_exact() -> None:
    base = _law(LENGTH, 0.5, 0.5, (0.4, 0.4))
    for c in (0.3, 0.77, 1.6):
        scaled = _law(LENGTH, 0.5, 0.5 * c, (0.4 / c, 0.4 / c))
        np.testing.assert_allclose(
            _peaks(scaled, DERIVS, LIMITS)[0],
            _peaks(base, DERIVS, LIMITS)[0] * np.array([c, c**2, c**3]),
            rtol=1e-9,
        )


@pytest.mark.parametrize(
    "speed, rests", [(2.0, (True, True)), (2.0, (True, False)), (0.05, (True, True))]
)
def test_law_is_the_fastest_within_the_limits(speed: float, rests) -> None:
    law = rest_law(LENGTH, speed, rests, DERIVS, LIMITS, np.inf)
    assert law is not None
    # within every limit by finite differences of q(s(t)); the binding one is used up
    fd = _fd_ratios(law)
    assert fd.max() <= 1.0 + 1e-3
    peaks = _peaks(law, DERIVS, LIMITS)[0]
    assert peaks.max() <= 1.0
    if law.cruise < speed:  # slowed: a limit binds and is the one named
        assert peaks.max() >= 1.0 - 2 * _LIMIT_MARGIN
        (x,) = law.slow_sections
        kind = ("velocity", "acceleration", "jerk").index(x.limit)
        assert peaks[kind] >= 1.0 - 2 * _LIMIT_MARGIN
        assert x.speed_ratio == pytest.approx(law.cruise / speed)
        assert fd[kind] >= 0.95
    # brute force: no law of a (ramp length, cruise) grid within the limits is faster
    n_rest = sum(rests)
    d_max = LENGTH / (2 if n_rest == 2 else 1)
    best = np.inf
    for d in np.linspace(d_max / 60, d_max, 60):
        for v in np.linspace(speed / 80, speed, 80):
            T = 2 * d / v
            trial = _law(LENGTH, speed, v, (T if rests[0] else 0.0, T if rests[1] else 0.0))
            if _peaks(trial, DERIVS, LIMITS)[0].max() <= 1.0:
                best = min(best, trial.duration)
    assert law.duration <= best * (1 + 1e-6)
    assert law.duration >= 0.9 * best  # and not absurdly faster (a sanity bound on the grid)


def test_flying_cap_limits_the_cruise() -> None:
    law = rest_law(LENGTH, 2.0, (True, False), DERIVS, LIMITS, 0.1, (1, "acceleration"))
    assert law.cruise == pytest.approx(0.1)
    assert law.end_speed == pytest.approx(0.1)
    # the cap holds the cruise (the ramp is as short as the jerk limit lets it be): the cap's
    # joint and limit name it
    assert _peaks(law, DERIVS, LIMITS)[0][2] >= 1.0 - 2 * _LIMIT_MARGIN
    (x,) = law.slow_sections
    assert (x.joint, x.limit) == (1, "acceleration")


def _piece(q_s: np.ndarray, q_ss: np.ndarray) -> _Piece:
    s = np.array([0.0, 0.1])
    z = np.zeros((2, q_s.size))
    return _Piece(s, z, 1.0, np.stack([q_s, q_s]), np.stack([q_ss, q_ss]), True, True, z[0], z[0])


@pytest.mark.parametrize("k", [0, -1])
@pytest.mark.parametrize("seed", range(6))
def test_boundary_cap_is_a_state_the_move_can_take(k: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    q_s = rng.uniform(-3.0, 3.0, 3)
    q_ss = rng.uniform(-60.0, 60.0, 3)
    limits = JointLimits(
        np.array([1.5, 1.2, 2.0]),
        np.array([8.0, 6.0, 9.0]),
        np.array([60.0, 40.0, 80.0]),
        ("a", "b", "c"),
    )
    cap = _boundary_cap(_piece(q_s, q_ss), k, limits)
    sign = 1.0 if k == -1 else -1.0

    def ok(c: float) -> bool:
        qd, qdd = q_s * c, q_ss * c**2
        peak = qd + sign * qdd * np.abs(qdd) / (2 * limits.jerk)
        top = BOUNDARY_HEADROOM * limits.velocity
        return bool(
            (np.abs(qd) <= top * (1 + 1e-9)).all()
            and (np.abs(qdd) <= BOUNDARY_HEADROOM * limits.acceleration * (1 + 1e-9)).all()
            and (np.abs(peak) <= top * (1 + 1e-9)).all()
        )

    # brute force: every speed up to the cap keeps the head-room, a little above it does not
    scan = np.linspace(0.0, cap, 2001)
    assert all(ok(c) for c in scan)
    assert not ok(cap * (1 + 1e-6))
    # and Ruckig leaves the stroke end (reaches the stroke start) at the cap
    state = JointState(np.zeros(3), q_s * cap, q_ss * cap**2)
    rest = JointState(np.full(3, 0.5), np.zeros(3), np.zeros(3))
    lims = (limits.velocity, limits.acceleration, limits.jerk)
    move = connect(state, rest, *lims) if k == -1 else connect(rest, state, *lims)
    _, v, _ = move.sample(np.linspace(0.0, move.duration, 2001))
    assert (np.abs(v) <= limits.velocity * (1 + 1e-6)).all()

"""Robot.apply_limits against the whole-array formulation it replaced (the oracle, kept here):
seeded random joint values with NaN rows, values 2 pi outside the limits either way, values just
beyond the limits' 1e-12 band, on revolute arms and a rail (prismatic), in several shapes."""

from __future__ import annotations

import numpy as np
import pytest

import robots


def _whole_array(robot, q):
    """The formulation before: every step over the whole array."""
    q = np.array(q, dtype=float, copy=True)
    lo, hi = robot.lower, robot.upper
    nan = np.isnan(q)
    any_nan = nan.any(axis=-1)
    if any_nan.any():
        np.copyto(q, 0.5 * (lo + hi), where=nan)
    for shift in (2.0 * np.pi, -2.0 * np.pi):
        out = (q < lo) | (q > hi)
        if not out.any():
            break
        shifted = q + shift
        move = out & robot.revolute & (shifted >= lo) & (shifted <= hi)
        np.copyto(q, shifted, where=move)
    bad = ((q < lo - 1e-12) | (q > hi + 1e-12)).any(axis=-1) | any_nan
    np.clip(q, lo, hi, out=q)
    q[bad] = np.nan
    return q


@pytest.mark.parametrize("name", ["suspended7", "puma-rail", "spray6"])
@pytest.mark.parametrize("shape", [(), (5,), (40, 8), (6, 5, 3)])
@pytest.mark.parametrize("seed", [0, 1])
def test_apply_limits_equals_the_whole_array_formulation(name, shape, seed):
    robot = robots.load(name)
    rng = np.random.default_rng(seed)
    lo, hi = robot.lower, robot.upper
    mid, span = 0.5 * (lo + hi), hi - lo
    q = mid + span * rng.uniform(-0.7, 0.7, shape + (robot.dof,))
    pick = rng.uniform(size=q.shape)
    q = np.where(pick < 0.1, q + 2 * np.pi, q)
    q = np.where((pick >= 0.1) & (pick < 0.2), q - 2 * np.pi, q)
    q = np.where((pick >= 0.2) & (pick < 0.25), hi + rng.choice([5e-13, 5e-12], q.shape), q)
    q = np.where((pick >= 0.25) & (pick < 0.3), lo - rng.choice([5e-13, 5e-12], q.shape), q)
    q = np.where(pick > 0.97, np.nan, q)
    got, want = robot.apply_limits(q), _whole_array(robot, q)
    assert got.shape == want.shape
    assert np.array_equal(got, want, equal_nan=True)
    if q.size >= 200:  # the larger batches hold rows of both kinds
        assert np.isnan(got).any() and np.isfinite(got).any()

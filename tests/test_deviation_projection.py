"""The nearest point of a stroke's spline by Newton's method (planner.path.deviation).

Oracle: a brute-force search of the same spline on a grid 1e-4 of a sample spacing fine, for
seeded random points near a curved, a straight and a cornered (two-piece) path."""

from __future__ import annotations

import numpy as np
import pytest

from planner.path.deviation import _COARSE, _newton_projection, _Piecewise


def _paths():
    s = np.linspace(0.0, 0.3, 301)  # 1 mm samples
    r = 0.05  # m: a 50 mm radius arc, curvature well above the samples' spacing
    arc = np.c_[r * np.cos(s / r), r * np.sin(s / r), 0.002 * np.sin(40 * s)]
    line = np.c_[s, 0.5 * s, np.zeros_like(s)]
    corner = np.where(
        s[:, None] <= 0.15, np.c_[s, 0 * s, 0 * s], np.c_[0.15 + 0 * s, s - 0.15, 0 * s]
    )
    yield "arc", s, arc, [(0, s.size)]
    yield "line", s, line, [(0, s.size)]
    yield "corner", s, corner, [(0, 151), (150, s.size)]


@pytest.mark.parametrize("case", list(_paths()), ids=lambda c: c[0])
def test_newton_projection_finds_the_brute_force_nearest_point(case):
    _, s, pts, segs = case
    path = _Piecewise(s, pts, segs)
    rng = np.random.default_rng(17)
    k = rng.integers(5, s.size - 5, 60)
    c_true = s[k] + rng.uniform(-0.5, 0.5, k.size) * 1e-3
    normal = rng.normal(size=(k.size, 3))
    tangent = path(c_true, 1)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    normal -= np.sum(normal * tangent, axis=1, keepdims=True) * tangent
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    p = path(c_true) + rng.uniform(0.0, 2e-4, (k.size, 1)) * normal  # up to 0.2 mm off
    ds = 1e-3
    u = np.linspace(-1.0, 1.0, _COARSE)
    cand = s[k][:, None] + u[None, :] * ds
    d = np.linalg.norm(path(cand) - p[:, None, :], axis=2)
    start = cand[np.arange(k.size), np.argmin(d, axis=1)]
    got = _newton_projection(path, p, start, s[k] - ds, s[k] + ds)
    fine = s[k][:, None] + np.linspace(-1.0, 1.0, 20001)[None, :] * ds
    brute = np.linalg.norm(path(fine) - p[:, None, :], axis=2).min(axis=1)
    dist = np.linalg.norm(path(got) - p, axis=1)
    # Newton's point is at least as near as the best of the fine grid (1e-7 m steps), and that
    # grid's best is at most half a step along the path from the true nearest point
    assert np.all(dist <= brute + 1e-13)
    assert np.all(brute - dist <= 0.5e-7)

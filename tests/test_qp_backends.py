"""QP backends agree on a long stroke's QP, beyond the size where proxsuite goes matrix-free.

Oracle: two independent solvers (proxqp with its sparse Cholesky backend, OSQP) on the same
stroke QP: the same objective, both feasible, the same step.
"""

from __future__ import annotations

import math

import numpy as np

import robots
from planner.path.poses import tcp_poses
from planner.redundancy import RedundancyOptions
from planner.redundancy.common import best_start
from planner.redundancy.qp import _Knots
from solvers.qp import available_backends, solve


def _helix_knots(knots: int, spacing: float = 0.02) -> tuple[np.ndarray, np.ndarray]:
    """Poses (K, 4, 4) and arc length (K,) of knots on an 80 mm helix in suspended7's reach."""
    s = spacing * np.arange(knots)
    radius, pitch = 0.08, 0.005  # m; 5 mm rise per turn
    phi = s / math.hypot(2 * math.pi * radius, pitch) * 2 * math.pi
    n = np.array([math.sqrt(0.5), 0.0, math.sqrt(0.5)])
    e1 = np.array([0.0, -1.0, 0.0])
    e2 = np.cross(n, e1)
    centre = np.array([-0.75, 0.0, -1.4])
    pts = (
        centre
        + radius * (np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2)
        + (pitch * phi / (2 * math.pi) - 0.05)[:, None] * n
    )
    return tcp_poses(pts, np.tile(-n, (knots, 1))), s


def test_backends_agree_on_a_long_stroke_qp() -> None:
    # 450 knots (a 9 m stroke at the default 20 mm knot spacing): 900 unknowns, ~4600 rows,
    # past proxsuite's automatic switch to its matrix-free backend
    robot = robots.load("suspended7")
    T, s = _helix_knots(450)
    branch, r0 = best_start(robot, T[0])
    opts = RedundancyOptions()
    knots = _Knots(robot, T, s, np.full(s.size, 0.2), branch, opts)
    r = np.full(s.size, r0)
    q, f = knots.evaluate(r)
    assert np.isfinite(f)
    problem = knots.linearise(r, q, opts.trust)
    assert problem is not None and problem.G.shape[0] > 4000
    sols = {b: solve(problem, b) for b in available_backends() if b != "daqp"}
    assert {"proxqp", "osqp"} <= set(sols)
    assert all(x.found for x in sols.values())
    ref = sols["osqp"]
    n = s.size
    for sol in sols.values():
        assert problem.max_violation(sol.x) < 1e-5
        # the same step; the objective compared with every slack on its bound side (a solver may
        # leave each of 450 slacks 3e-8 below 0, within its tolerance, at 1e3 per unit)
        assert np.max(np.abs(sol.x[:n] - ref.x[:n])) < 1e-5
        f, f_ref = (problem.objective(np.clip(x.x, problem.lb, problem.ub)) for x in (sol, ref))
        assert abs(f - f_ref) <= 1e-6 * (1 + abs(f_ref))

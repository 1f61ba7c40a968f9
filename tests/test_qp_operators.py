"""The QP's difference operators, built once per set of knots: the same QPs and the same plans."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

import robots
from benchmarks.cases import build_case
from planner.pipeline import PlanOptions, plan
from planner.redundancy import RedundancyOptions
from planner.redundancy.terms import RedundancyAcceleration, RedundancyRate, base
from planner.redundancy.terms.base import Linearisation


def _fresh(s: np.ndarray) -> base._Operators:
    return base._Operators(np.array(s, dtype=float))


def test_cached_grams_equal_the_products_built_afresh():
    """The rate and acceleration Hessians from the cache equal the old expressions
    2 w (D' W D) on freshly built operators, entry for entry and bit for bit."""
    rng = np.random.default_rng(2)
    s = np.cumsum(rng.uniform(0.01, 0.03, 40))
    n, opts = s.size, RedundancyOptions()
    lin = Linearisation(
        robots.load("suspended7"),
        np.zeros((n, 7)),
        np.zeros((n, 7)),
        np.zeros((n, 3)),
        np.zeros((n, 3)),
        rng.normal(size=n),
        s,
        np.full(n, 0.2),
        opts,
        0.1,
    )
    op = _fresh(s)
    for term, old in (
        (RedundancyRate(), 2.0 * opts.w_rate * (op.D1.T @ op.W1 @ op.D1)),
        (RedundancyAcceleration(), 2.0 * opts.w_accel * (op.D2.T @ op.W2 @ op.D2)),
    ):
        for _ in range(2):  # the first call fills the cache, the second reads it
            new = sp.csr_matrix(term.quadratic(lin).P)
            ref = sp.csr_matrix(old)
            assert np.array_equal(new.indptr, ref.indptr)
            assert np.array_equal(new.indices, ref.indices)
            assert new.data.tobytes() == ref.data.tobytes()


def test_plans_with_and_without_the_cache_are_identical(monkeypatch):
    case = build_case("shell", quick=True)
    robot = robots.load(case.robot)
    opts = PlanOptions(speed=case.speed)
    from planner.path import SprayPath

    path = SprayPath(case.path.strokes[:2], "two shell strokes")
    cached = plan(path, robot, opts)
    monkeypatch.setattr(base, "operators", _fresh)  # every QP builds its operators again
    fresh = plan(path, robot, opts)
    assert cached.feasible == fresh.feasible
    for a, b in zip(cached.strokes, fresh.strokes):
        assert a.redundancy.q.tobytes() == b.redundancy.q.tobytes()
    if cached.q is not None:
        assert cached.q.tobytes() == fresh.q.tobytes()

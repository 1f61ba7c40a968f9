"""Issue 15, the library: wrong types give the project's InputError naming the argument, never an
AttributeError/TypeError from deep inside, and never a silent NaN answer."""

from __future__ import annotations

import numpy as np
import pytest

import robots
from planner.path import patterns
from planner.pipeline import PlanOptions, plan
from robots.errors import InputError

ROBOT = robots.load("suspended7")
Q = 0.5 * (ROBOT.lower + ROBOT.upper)
T = ROBOT.fk(Q)


@pytest.mark.parametrize(
    ("call", "where"),
    [
        (lambda: plan(None, ROBOT), "path"),
        (lambda: plan(patterns.circle(), "suspended7"), "robot"),
        (lambda: plan(patterns.circle(), ROBOT, {"speed": 0.2}), "options"),
        (lambda: PlanOptions(speed="0.2"), "speed"),
        (lambda: PlanOptions(rate_hz=None), "rate_hz"),
        (lambda: PlanOptions(tolerance=True), "tolerance"),
        (lambda: PlanOptions(redundancy="qp"), "redundancy"),
        (lambda: ROBOT.ik(T, "0"), "redundancy"),
        (lambda: ROBOT.ik(T, 0.1 + 0.0j), "redundancy"),
        (lambda: ROBOT.ik(T, np.array([0.1, 0.2])), "redundancy"),
        (lambda: ROBOT.ik(T.astype(complex), 0.1), "T"),
        (lambda: ROBOT.fk(Q + 0.0j), "q"),
        (lambda: ROBOT.fk(Q.astype(str)), "q"),
        (lambda: ROBOT.fk([True] * 7), "q"),
    ],
)
def test_wrong_types_are_input_errors(call, where):
    with pytest.raises(InputError) as exc:
        call()
    assert exc.value.where == where


def test_valid_calls_still_work():
    sols = ROBOT.ik(T, float(ROBOT.redundancy_of(Q)))
    assert len(sols) >= 1 and np.isfinite(sols).all()
    assert np.allclose(ROBOT.fk(sols[0]), T, atol=1e-9)  # FK of the IK: the same pose
    batch = ROBOT.ik(np.stack([T, T]), np.array([0.1, 0.2]))  # a batch takes one value per pose
    assert batch.shape == (2, ROBOT.n_branches, ROBOT.dof)
    assert PlanOptions(speed=np.float64(0.2), rate_hz=250).speed == 0.2

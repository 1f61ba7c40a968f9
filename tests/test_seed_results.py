"""Seed 000 Table 7/8 reproduced on the planner's own references (issue: verify in simulation).

The rectangle and circle of Table 7 are planned by the planner for suspended7, then tracked by
MDC (eqs. 45-47, c = 20, 250 Hz) on the identified per-axis plant of Table 6 with the disturbance
4 sin(4 pi t); seed 000 Table 8: the largest absolute error on each of x, y, z is at most 0.20 mm.
"""

from __future__ import annotations

import pytest

import robots
from planner.path import patterns
from planner.pipeline import PlanOptions, plan
from planner.sim import VerifyOptions, simulate_references

TABLE8_MAX_MM = 0.20  # seed 000 Table 8: simulated max error per axis below 0.20 mm


@pytest.fixture(scope="module")
def s7():
    return robots.load("suspended7")


@pytest.mark.parametrize("shape", ["rectangle", "circle"])
def test_mdc_tracks_planned_table7_paths_within_table8(s7, shape):
    path = getattr(patterns, shape)()
    result = plan(path, s7, PlanOptions(speed=0.2))
    assert result.feasible
    spans = [(sp_.t_start, sp_.t_end) for sp_ in result.strokes]

    def track(controller: str):
        options = VerifyOptions(controller=controller, plant="axis")
        return simulate_references(
            s7, result.t, result.q, result.qd, result.qdd, options, spans=spans
        )

    m = track("mdc").metrics
    for axis in "xyz":
        assert m["max_abs_error_mm"][axis] <= TABLE8_MAX_MM, m["max_abs_error_mm"]
    # the baseline PID on the same plant does worse (it has no disturbance estimate)
    pid = track("pid")
    assert pid.metrics["mean_tcp_error_mm"] > m["mean_tcp_error_mm"]

"""The ``speed`` method (planner.redundancy.speed): the QP's result refined by a CasADi NLP.
Oracles: the speed cap of a joint path with known derivatives, and the method never worse than
the QP it starts from (its fallback) on the same stroke."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import robots
from planner.path import patterns
from planner.pipeline import PlanOptions, plan
from planner.redundancy import RedundancyOptions
from planner.redundancy.speed import LIMIT_SHARE, speed_cap


@pytest.fixture(scope="module")
def s7():
    return robots.load("suspended7")


def test_speed_cap_of_a_parabola_is_the_acceleration_bound(s7):
    s = np.linspace(0.0, 1.0, 2001)
    a = 3.0  # q1 = a s^2: q' = 2 a s, q'' = 2 a, q''' = 0
    q = np.zeros((s.size, s7.dof))
    q[:, 0] = a * s**2
    v = np.full(s.size, 0.3)
    cap = speed_cap(s, q, s7, v)
    inner = slice(10, -10)  # away from the one-sided end differences
    expect = np.minimum.reduce(
        [
            np.ones(s.size),
            LIMIT_SHARE * s7.velocity_limit[0] / (2 * a * np.maximum(s, 1e-300)) / 0.3,
            np.full(s.size, np.sqrt(LIMIT_SHARE * s7.acceleration_limit[0] / (2 * a)) / 0.3),
        ]
    )
    assert np.allclose(cap[inner], expect[inner], rtol=1e-6)


def test_speed_method_is_never_worse_than_the_qp(s7):
    path = patterns.circle()
    # a lenient speed requirement, so that both plans are complete and their speeds compared
    lenient = PlanOptions(speed=0.3, min_speed_ratio=0.05)
    qp = plan(path, s7, replace(lenient, redundancy=RedundancyOptions(method="qp")))
    sp = plan(path, s7, replace(lenient, redundancy=RedundancyOptions(method="speed")))
    assert qp.feasible and sp.feasible
    assert sp.report["min_speed_ratio"] >= qp.report["min_speed_ratio"] - 1e-9
    assert sp.report["max_indicator"] <= qp.report["max_indicator"] + 0.02 + 1e-9
    stage = sp.report["strokes"][0]["redundancy_stats"]["speed_stage"]
    assert stage.split(":")[0] in (
        "refined by the whole-stroke NLP",
        "kept the QP result",
        "undone",
        "not needed",
    )
    for st in sp.strokes:  # whichever result stands, its joints reach its own poses
        assert np.abs(s7.fk(st.redundancy.q) - st.poses).max() < 1e-9


def test_the_default_method_is_speed():
    # issue 12: `plan` without --redundancy uses the method that holds the spray speed
    assert RedundancyOptions().method == "speed"
    assert PlanOptions().redundancy.method == "speed"


def test_speed_raises_the_qp_s_spray_speed_on_the_table7_rectangle(s7):
    # the qp plan of seed 000 Table 7's rectangle at 200 mm/s falls just short of the commanded
    # speed at a corner (bench_speed: 0.992); the NLP's redundancy holds it there
    path = patterns.rectangle()
    qp = plan(path, s7, PlanOptions(speed=0.2, redundancy=RedundancyOptions(method="qp")))
    sp = plan(path, s7, PlanOptions(speed=0.2))
    assert qp.feasible and sp.feasible
    assert qp.report["min_speed_ratio"] < 1.0 - 1e-6
    assert sp.report["min_speed_ratio"] > qp.report["min_speed_ratio"] + 1e-3
    assert sp.report["max_indicator"] <= qp.report["max_indicator"] + 0.02 + 1e-9
    stages = [st["redundancy_stats"]["speed_stage"] for st in sp.report["strokes"]]
    assert "refined by the whole-stroke NLP" in stages
    for st in sp.strokes:
        assert np.abs(s7.fk(st.redundancy.q) - st.poses).max() < 1e-9


def test_a_corner_with_no_room_skips_the_nlp_and_matches_the_qp(s7):
    # a tight serpentine: 50 mm steps leave the corner blends no room to grow; the NLP is not
    # run there, and the plan is the qp plan (the oracle: the qp method on the same path)
    from benchmarks.cases import serpentine_path
    from planner.corners import roomless

    path = serpentine_path(0.2, 0.1, 0.05)
    opts = PlanOptions(speed=0.3)  # the corners are sized (and stop at their room), then refused
    qp = plan(path, s7, replace(opts, redundancy=RedundancyOptions(method="qp")))
    sp = plan(path, s7, opts)
    st = sp.strokes[0]
    assert st.slow_sections and all(roomless(st, x) for x in st.slow_sections)
    stage = sp.report["strokes"][0]["redundancy_stats"]["speed_stage"]
    assert stage.startswith("skipped: every slow section lies at a corner with no room")
    assert sp.report["min_speed_ratio"] == qp.report["min_speed_ratio"]
    assert np.array_equal(sp.strokes[0].redundancy.q, qp.strokes[0].redundancy.q)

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
    for st in sp.report["strokes"]:  # the solve time counts the NLP's where it ran
        rs = st["redundancy_stats"]
        if "speed_time_s" in rs:
            assert rs["time_s"] >= rs["speed_time_s"] > 0.0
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


def test_with_a_scene_the_nlp_keeps_the_clearance_margin(s7):
    # a box beside the elbow, within the clearance rows' influence distance of the stroke: the
    # NLP refines the slow corner of the Table 7 rectangle with the clearance rows in place, and
    # the output keeps the margin, as certify (every sample and the motion bound between) and
    # fcl (against the box grown by the margin, a superset of its margin zone) check
    from planner.collision import validate
    from planner.collision.obstacles import box_obstacle
    from planner.collision.scene import Scene

    centre, edge = [-0.499, 0.49, -0.926], 0.2
    box = box_obstacle([edge] * 3, centre, name="cube")
    res = plan(patterns.rectangle(), s7, PlanOptions(speed=0.2, obstacles=(box,)))
    assert res.feasible
    red = res.strokes[0].redundancy
    assert red.stats["speed_stage"] == "refined by the whole-stroke NLP"
    opts = RedundancyOptions()
    scene = Scene(s7, [box])
    assert scene.distances(red.q)[0].min() < opts.clearance_influence  # the rows are in play
    margin = opts.clearance_margin
    val = validate(s7, res.t, res.q, scene, margin=margin, qd=res.qd, qdd=res.qdd)
    assert val.collision_free and val.lower_bound >= margin
    grown = Scene(s7, [box_obstacle([edge + 2 * margin] * 3, centre, name="cube+margin")])
    assert not grown.collides_fcl(res.q).any()


def test_the_nlp_clearance_rows_predict_the_distances_to_first_order(s7):
    # oracle: the scene's own distances after the redundancy moves by B z (an independent
    # evaluation); the rows' prediction d + C z must agree to second order in the step
    from planner.collision.obstacles import box_obstacle
    from planner.collision.scene import Scene
    from planner.redundancy.speed import _basis, _clearance_rows
    from planner.redundancy.speed_derivatives import dq_dr

    path = patterns.rectangle()
    res = plan(path, s7, PlanOptions(speed=0.2, redundancy=RedundancyOptions(method="qp")))
    st = res.strokes[0]
    red = st.redundancy
    keep = slice(200, 320)  # a stretch of the first side
    T, r, q = st.poses[keep], red.r[keep], red.q[keep]
    s = st.sampled.s[: st.poses.shape[0]][keep]
    scene = Scene(s7, [box_obstacle([0.2] * 3, [-0.499, 0.49, -0.926], name="cube")])
    opts = RedundancyOptions()
    B = _basis(s, opts.knot_spacing)
    Q = dq_dr(s7, q, T)
    C, low = _clearance_rows(scene, opts, q, [(Q, B)])
    rows = scene.distance_rows(q, opts.clearance_influence, opts.clearance_margin, dq_dr=Q)
    assert C.shape[0] == rows.sample.size > 0
    assert np.all(low <= 0.0)  # the QP's path is clear of the margin here: no pair must move
    z = 1e-3 * np.random.default_rng(5).standard_normal(B.shape[1])
    errors = []
    for eps in (1.0, 0.5):
        q_new = s7.ik_branch(T, r + eps * (B @ z), red.branch)
        q_new += np.round((q - q_new) / (2 * np.pi)) * 2 * np.pi * s7.revolute
        moved = scene.distance_rows(q_new, 1.0, 0.0)
        true = {(k, p): d for k, p, d in zip(moved.sample, moved.pair, moved.d)}
        pred = rows.d + eps * (C @ z)
        errors.append(max(abs(true[(k, p)] - e) for k, p, e in zip(rows.sample, rows.pair, pred)))
    assert errors[0] < 1e-5  # m, for a change of r of about 1 mrad
    assert errors[1] < 0.35 * errors[0]  # second order: halving the step quarters the error


def test_speed_cap_of_a_cubic_is_the_jerk_bound_to_its_ends(s7):
    """q1 = a s^3 has q''' = 6 a everywhere and q', q'' small near s = 0: the cap there is the
    jerk bound, the first samples included (np.gradient's one-sided end differences would read
    them otherwise)."""
    s = np.linspace(0.0, 0.5, 501)
    a = 500.0
    q = np.zeros((s.size, s7.dof))
    q[:, 0] = a * s**3
    v = np.full(s.size, 0.3)
    cap = speed_cap(s, q, s7, v)
    jerk_bound = np.cbrt(LIMIT_SHARE * s7.jerk_limit[0] / (6 * a)) / 0.3
    assert jerk_bound < 1.0  # the jerk binds (velocity and acceleration bind later along s)
    assert np.allclose(cap[:6], jerk_bound, rtol=1e-6)
    d1 = np.gradient(q, s, axis=0)
    d3 = np.gradient(np.gradient(d1, s, axis=0), s, axis=0)
    assert abs(d3[0, 0] - 6 * a) > 0.1 * 6 * a  # the one-sided differences there are off


def test_slow_windows_reach_the_stroke_end_they_come_near():
    """A slow stretch 30 mm from the start (within the 60 mm widening) gives a window from the
    first sample; one in the middle of a long stroke stays inside it."""
    from planner.redundancy.speed import WINDOW_WIDENING, _slow_windows

    s = np.linspace(0.0, 1.0, 1001)
    cap = np.ones(s.size)
    cap[(s > 0.03) & (s < 0.05)] = 0.8
    cap[(s > 0.5) & (s < 0.52)] = 0.9
    windows = _slow_windows(s, cap)
    assert len(windows) == 2
    assert windows[0][0] == 0 and s[windows[0][-1]] == pytest.approx(
        0.05 + WINDOW_WIDENING, abs=2e-3
    )
    assert s[windows[1][0]] == pytest.approx(0.5 - WINDOW_WIDENING, abs=2e-3)
    assert s[windows[1][-1]] == pytest.approx(0.52 + WINDOW_WIDENING, abs=2e-3)
    assert windows[1][-1] < s.size - 1


@pytest.mark.parametrize("shape", ["square", "circle"])
def test_the_refined_plan_chosen_without_the_qp_report_is_the_one_chosen_with_it(
    s7, shape, monkeypatch
):
    """The speed method skips the qp plan's report when the refined plan is feasible with a
    better time law (it wins whatever that report says): the same plan as when the qp plan's
    report is always built and both ranked (the shortcut switched off)."""
    import planner.pipeline as pipeline
    from benchmarks.cases import SPEED_S7, scaling_path

    path = scaling_path(1, shape)
    quick = plan(path, s7, PlanOptions(speed=SPEED_S7))
    monkeypatch.setattr(pipeline, "_timed_law", lambda timed: (np.inf, np.inf))
    full = plan(path, s7, PlanOptions(speed=SPEED_S7))
    assert quick.feasible == full.feasible
    assert np.array_equal(quick.q, full.q) and np.array_equal(quick.t, full.t)
    for key in ("min_speed_ratio", "duration_s", "max_indicator", "max_tcp_deviation_mm"):
        assert quick.report[key] == full.report[key]
    stages = [e["redundancy_stats"]["speed_stage"] for e in quick.report["strokes"]]
    assert stages == [e["redundancy_stats"]["speed_stage"] for e in full.report["strokes"]]


@pytest.mark.parametrize("trust", [0.5, 0.01])
def test_a_further_step_follows_only_a_step_that_reached_its_trust_region(s7, trust, monkeypatch):
    """On the Table 7 rectangle the NLP's first step is the linearised problem's interior optimum
    with the default trust region (no second step); with a trust region of 0.01 rad it reaches
    its bound and the window takes a second step."""
    import planner.redundancy.speed as speed

    real, calls = speed._refined, []

    def spy(*args, **kwargs):
        made = real(*args, **kwargs)
        calls.append((tuple(args[5][[0, -1]]), None if isinstance(made, str) else made[1]))
        return made

    monkeypatch.setattr(speed, "_refined", spy)
    opts = PlanOptions(speed=0.2, redundancy=RedundancyOptions(trust=trust))
    plan(patterns.rectangle(), s7, opts)
    assert calls
    windows = [w for w, _ in calls]
    for i, (window, reached) in enumerate(calls):
        again = i + 1 < len(calls) and windows[i + 1] == window
        if not reached:
            assert not again  # an interior optimum is not stepped from again
    assert any(reached for _, reached in calls) == (trust < 0.1)
    if trust < 0.1:  # the step that reached its bound was followed by another on its window
        first = next(i for i, (_, reached) in enumerate(calls) if reached)
        assert first + 1 < len(calls) and windows[first + 1] == windows[first]


def test_when_both_plans_fail_the_speed_requirement_the_choice_needs_one_report(s7, monkeypatch):
    """The shell raster's 10th pass at 200 mm/s: the NLP raises its speed but not to the
    required 95 %, so the qp plan and the refined one both fail the speed requirement; the plan
    chosen by their time laws alone (one report built) is the one chosen with both reports."""
    import planner.pipeline as pipeline
    from benchmarks.cases import SPEED_S7
    from planner.path.stroke import SprayPath

    path = SprayPath([patterns.shell_raster().strokes[9]], "shell pass 10")
    built = []
    real = pipeline.build_report
    monkeypatch.setattr(pipeline, "build_report", lambda *a, **k: built.append(1) or real(*a, **k))
    quick = plan(path, s7, PlanOptions(speed=SPEED_S7))
    assert not quick.feasible and len(built) == 1
    stage = quick.report["strokes"][0]["redundancy_stats"]["speed_stage"]
    assert stage == "refined by the whole-stroke NLP"
    monkeypatch.setattr(pipeline, "_fails_speed", lambda timed, opts: False)
    full = plan(path, s7, PlanOptions(speed=SPEED_S7))
    assert len(built) == 3  # both reports
    assert np.array_equal(quick.q, full.q) and np.array_equal(quick.t, full.t)
    for key in ("feasible", "min_speed_ratio", "duration_s", "max_indicator", "failure"):
        assert quick.report[key] == full.report[key]


def test_a_window_slow_only_where_the_elbow_binds_is_skipped(s7, monkeypatch):
    """The shell raster's 2nd pass at 200 mm/s is slow at its two ends, where q4's velocity
    binds: on an SRS arm the elbow angle is fixed by the pose (the wrist-shoulder distance), so
    no arm angle speeds it up.  Those windows are skipped; the oracle: solved anyway, the NLP's
    steps are refused and the plan is the same."""
    import planner.redundancy.speed_nlp as speed_nlp
    from benchmarks.cases import SPEED_S7
    from planner.path.stroke import SprayPath

    path = SprayPath([patterns.shell_raster().strokes[1]], "shell pass 2")
    opts = PlanOptions(speed=SPEED_S7, min_speed_ratio=0.5)
    skipped = plan(path, s7, opts)
    entry = skipped.report["strokes"][0]
    assert {x["joint"] for x in entry["slow_sections"]} == {"q4"}
    stage = entry["redundancy_stats"]["speed_stage"]
    assert (
        stage
        == "kept the QP result: its slow samples are bound by joints the redundancy does not move"
    )
    monkeypatch.setattr(speed_nlp, "_raisable", lambda *args: True)
    solved = plan(path, s7, opts)
    stage = solved.report["strokes"][0]["redundancy_stats"]["speed_stage"]
    assert stage == "kept the QP result: no step raised the speed cap"
    assert np.array_equal(solved.q, skipped.q) and np.array_equal(solved.t, skipped.t)

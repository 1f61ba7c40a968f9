"""The independent trajectory checker (planner.check, ``cli.py check``).

Oracles: analytic trajectories q_j(t) = c + A sin(w t - k pi / 2) whose k-th derivative is
A w^k sin(w t), so the first time it exceeds a limit is known in closed form; planted NaN, time
and consistency faults at known samples; a trajectory the planner calls feasible.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import cli
import robots
from planner.check import (
    CheckOptions,
    CheckReport,
    check_file,
    check_trajectory,
    parse_trajectory_csv,
)
from planner.io.trajio import trajectory_text
from planner.path import SprayPath, make_stroke, patterns, write_waypoints_csv
from planner.pipeline import PlanOptions, plan
from robots.errors import InputError

DT = 0.004  # seed 000 Table 7: 250 Hz
ROBOT = robots.load("suspended7")
J = 2  # the joint the faults are planted on (q3: +-170 deg, 2 rad/s, 8 rad/s^2, 80 rad/s^3)
S2 = 1.0 / math.sqrt(2.0)


def analytic(
    robot,
    joint: int,
    k: int,
    ratio: float,
    w: float,
    *,
    t: np.ndarray | None = None,
    duration: float = 2.0,
):
    """All joints at mid-range, ``joint`` moving so that its k-th derivative peaks at ratio x limit.

    Returns t, q, qd, qdd and the first time t* at which the k-th derivative exceeds the limit.
    """
    if t is None:
        t = np.arange(int(round(duration / DT)) + 1) * DT
    lim = [None, robot.velocity_limit, robot.acceleration_limit, robot.jerk_limit]
    mid = 0.5 * (robot.lower + robot.upper)
    if k == 0:
        A = 0.3
        c = robot.upper[joint] - A / ratio  # q exceeds the upper limit where sin(w t) > 1/ratio
    else:
        A = ratio * lim[k][joint] / w**k
        c = mid[joint]
    phase = w * t - k * math.pi / 2
    q = np.tile(mid, (t.size, 1))
    qd = np.zeros_like(q)
    qdd = np.zeros_like(q)
    q[:, joint] = c + A * np.sin(phase)
    qd[:, joint] = A * w * np.cos(phase)
    qdd[:, joint] = -A * w * w * np.sin(phase)
    t_star = math.asin(1.0 / ratio) / w if ratio > 1 else math.inf
    return t, q, qd, qdd, t_star


# amplitudes chosen so that only the planted quantity is over its limit (module docstring)
PLANTED = [("position", 0, 1.0), ("velocity", 1, 2.0), ("acceleration", 2, 6.0), ("jerk", 3, 16.0)]


@pytest.mark.parametrize("quantity,k,w", PLANTED)
def test_planted_limit_violation_found_at_the_right_time_and_joint(quantity, k, w):
    t, q, qd, qdd, t_star = analytic(ROBOT, J, k, 1.2, w)
    rep = check_trajectory(t, q, qd, qdd, ROBOT)
    assert not rep.safe
    name = ROBOT.joint_names[J]
    assert {v.joint for v in rep.violations} == {name}  # nothing on the joints at rest
    mine = [v for v in rep.violations if v.quantity == quantity]
    assert mine, [v.message for v in rep.violations]
    first = min(v.time for v in mine)
    # the first sample strictly after t* (given columns); differences within 3 samples of it
    assert t_star <= first + 1e-12 and first <= t_star + 3 * DT
    if quantity != "jerk":  # a given column: exactly the first sample beyond t*
        given = [v for v in mine if v.method == "given"]
        assert given and abs(given[0].time - DT * math.ceil(t_star / DT)) < 1e-9
        # the derivative above it is within its limit, so q, qd, qdd stay consistent
        assert not [v for v in rep.violations if v.quantity == "consistency"]
    worst = max(abs(v.value) / abs(v.limit) for v in mine if v.method in ("given", "fd(qdd)"))
    if quantity != "position":
        assert worst == pytest.approx(1.2, rel=2e-3)  # the peak of A w^k sin is 1.2 x the limit
    for v in mine:
        assert v.joint_index == J and name in v.message


def test_below_the_limits_is_safe():
    for quantity, k, w in PLANTED:
        t, q, qd, qdd, _ = analytic(ROBOT, J, k, 0.999, w)
        rep = check_trajectory(t, q, qd, qdd, ROBOT)
        assert rep.safe, (quantity, [v.message for v in rep.violations][:3])


def test_non_uniform_time_found_and_differences_stay_exact():
    t = np.arange(501) * DT
    t[100] += 0.3 * DT  # one late sample: steps 1.3 dt then 0.7 dt
    t, q, qd, qdd, _ = analytic(ROBOT, J, 2, 0.9, 6.0, t=t)
    rep = check_trajectory(t, q, qd, qdd, ROBOT)
    assert not rep.safe
    assert {v.quantity for v in rep.violations} == {"time"}  # divided differences need no grid
    first = rep.violations[0]
    assert first.time == pytest.approx(t[100]) and first.joint is None
    assert first.value == pytest.approx(1.3 * DT) and first.limit == pytest.approx(DT)


def test_shorter_last_step_is_allowed_and_non_increasing_time_is_not():
    t = np.arange(301) * DT
    t[-1] -= 0.6 * DT
    t, q, qd, qdd, _ = analytic(ROBOT, J, 1, 0.5, 2.0, t=t)
    assert check_trajectory(t, q, qd, qdd, ROBOT).safe
    t2 = t.copy()
    t2[50] = t2[49]
    rep = check_trajectory(t2, q, qd, qdd, ROBOT)
    v = [v for v in rep.violations if v.quantity == "time"]
    assert v and v[0].time == pytest.approx(t2[50]) and "not increasing" in v[0].message
    assert rep.checks["differences"].startswith("skipped")


def test_nan_found_with_time_and_joint():
    t, q, qd, qdd, _ = analytic(ROBOT, J, 1, 0.5, 2.0)
    q[200, 4] = np.nan
    qdd[300, 1] = np.inf
    rep = check_trajectory(t, q, qd, qdd, ROBOT)
    fin = [v for v in rep.violations if v.quantity == "finite"]
    assert [(v.joint, round(v.time, 9)) for v in fin] == [
        ("q5", round(t[200], 9)),
        ("q2", round(t[300], 9)),
    ]
    assert not rep.safe


def test_inconsistent_qd_and_qdd_found():
    t, q, qd, qdd, _ = analytic(ROBOT, J, 1, 0.5, 2.0)
    qd[300, 1] += 0.01  # rad/s: 40x the trapezoid bound h^2 j_max / 4 at 60 rad/s^3
    rep = check_trajectory(t, q, qd, qdd, ROBOT)
    assert {v.quantity for v in rep.violations} == {"consistency"}
    assert rep.violations[0].time == pytest.approx(t[300]) and rep.violations[0].joint == "q2"
    assert {v.method for v in rep.violations} == {"q~qd", "qd~qdd"}
    t, q, qd, qdd, _ = analytic(ROBOT, J, 1, 0.5, 2.0)
    qdd[400, 5] += 0.3  # rad/s^2: above h j_max / 2 = 0.24, below the jerk step h j_max = 0.48
    rep = check_trajectory(t, q, qd, qdd, ROBOT)
    cons = [v for v in rep.violations if v.quantity == "consistency"]
    assert cons and cons[0].time == pytest.approx(t[400]) and cons[0].joint == "q6"
    assert cons[0].method == "qd~qdd" and {v.quantity for v in rep.violations} == {"consistency"}
    # a larger spike is a jerk in the qdd column: reported as that, once
    qdd[400, 5] += 1.0
    rep = check_trajectory(t, q, qd, qdd, ROBOT)
    assert {v.quantity for v in rep.violations} == {"jerk"}
    assert rep.violations[0].time == pytest.approx(t[400]) and rep.violations[0].joint == "q6"


def test_fd_of_positions_catch_what_the_columns_hide():
    # q moves faster than its qd column says: the given qd is within limits, q is not
    t, q, qd, qdd, t_star = analytic(ROBOT, J, 1, 1.5, 2.0)
    qd[:, J] *= 0.5
    qdd[:, J] *= 0.5
    rep = check_trajectory(t, q, qd, qdd, ROBOT)
    vel = [v for v in rep.violations if v.quantity == "velocity"]
    assert vel and {v.method for v in vel} == {"fd(q)"}
    assert abs(vel[0].time - t_star) <= 2 * DT
    assert any(v.quantity == "consistency" for v in rep.violations)


def test_bad_arguments_raise_input_error():
    t, q, qd, qdd, _ = analytic(ROBOT, J, 1, 0.5, 2.0)
    with pytest.raises(InputError, match="qd of shape"):
        check_trajectory(t, q, qd[:, :3], qdd, ROBOT)
    with pytest.raises(InputError, match="t of shape"):
        check_trajectory(t[:1], q[:1], qd[:1], qdd[:1], ROBOT)
    with pytest.raises(InputError, match="robot"):
        check_trajectory(t, q, qd, qdd, "suspended7")
    with pytest.raises(InputError, match="path_tol"):
        check_trajectory(t, q, qd, qdd, ROBOT, options=CheckOptions(path_tol=-1.0))


# ------------------------------------------------------------------------- planned trajectory
@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    """A small circle planned on suspended7, written as trajectory.csv and waypoints.csv."""
    spray = patterns.circle(start=(-0.75, -0.1, -1.3), radius=0.1, speed=0.2)
    result = plan(spray, ROBOT, PlanOptions())
    assert result.feasible
    d = tmp_path_factory.mktemp("planned")
    (d / "trajectory.csv").write_text(
        trajectory_text(result.t, result.q, result.qd, result.qdd, ROBOT.name)
    )
    write_waypoints_csv(d / "path.csv", spray)
    return result, spray, d


def test_feasible_plan_passes(planned):
    result, spray, _ = planned
    rep = check_trajectory(result.t, result.q, result.qd, result.qdd, ROBOT, path=spray)
    assert rep.safe, rep.summary()
    assert rep.path_max_deviation < 0.01e-3 and rep.path_worst_visit < 0.01e-3  # < 0.01 mm
    assert rep.step == pytest.approx(DT)
    assert all(0.0 < r <= 1.0 + 1e-6 for r in rep.peak_ratio.values())


def test_file_round_trip_equals_library_call(planned):
    result, _, d = planned
    t, q, qd, qdd = parse_trajectory_csv(d / "trajectory.csv", ROBOT.dof)
    assert np.array_equal(t, result.t) and np.array_equal(q, result.q)  # 17 digits: exact
    rep = check_file(d / "trajectory.csv", "suspended7", d / "path.csv")
    assert isinstance(rep, CheckReport) and rep.safe


def test_cli_exit_0_when_safe(planned, capsys):
    _, _, d = planned
    code = cli.main(
        ["check", str(d / "trajectory.csv"), "--robot", "suspended7", "--path", str(d / "path.csv")]
    )
    out = capsys.readouterr().out
    assert code == 0 and out.startswith("SAFE")


def test_cli_exit_1_names_time_joint_value_limit(tmp_path, capsys):
    t, q, qd, qdd, t_star = analytic(ROBOT, J, 1, 1.2, 2.0)
    f = tmp_path / "fast.csv"
    f.write_text(trajectory_text(t, q, qd, qdd, ROBOT.name))
    code = cli.main(["check", str(f), "--robot", "suspended7"])
    out = capsys.readouterr().out
    assert code == 1 and out.startswith("UNSAFE")
    t_first = DT * math.ceil(t_star / DT)
    line = next(l for l in out.splitlines() if "velocity" in l and "given" in l)
    assert f"{t_first:.6f}" in line and " q3 " in line
    assert "114.592" in line  # the limit, 2 rad/s, in deg/s
    assert "deg/s" in line


def test_path_deviation_and_unvisited_waypoint_are_violations(planned, tmp_path):
    result, spray, _ = planned
    # 3 mm along the circle's plane normal: no waypoint is visited
    shifted = SprayPath(
        tuple(
            make_stroke(s.points + 0.003 * np.array([S2, 0.0, S2]), s.axes) for s in spray.strokes
        ),
        name="shifted",
    )
    rep = check_trajectory(result.t, result.q, result.qd, result.qdd, ROBOT, path=shifted)
    miss = [v for v in rep.violations if v.quantity == "path"]
    assert not rep.safe and len(miss) == 1 and miss[0].method == "waypoint"
    assert f"waypoints 1..{len(spray.strokes[0].points)}" in miss[0].message
    assert miss[0].value == pytest.approx(3e-3, rel=0.02)
    # an extra stroke the TCP never goes to
    extra = SprayPath(
        spray.strokes + (make_stroke([[-0.9, 0.3, -1.0], [-0.9, 0.4, -1.0]], [-S2, 0.0, -S2]),),
        name="extra",
    )
    rep = check_trajectory(result.t, result.q, result.qd, result.qdd, ROBOT, path=extra)
    miss = [v for v in rep.violations if v.method == "waypoint"]
    assert len(miss) == 1 and "stroke 2 waypoints 1..2 (of 2)" in miss[0].message
    # within the tolerance: 0.5 mm off is still on the path
    near = SprayPath(
        tuple(make_stroke(s.points + [0.0, 0.0005, 0.0], s.axes) for s in spray.strokes),
        name="near",
    )
    rep = check_trajectory(result.t, result.q, result.qd, result.qdd, ROBOT, path=near)
    assert rep.safe and 0.4e-3 < rep.path_max_deviation < 0.6e-3


def test_deviation_between_waypoints_is_found(capsys):
    # the TCP follows a stroke bent 3 mm off the straight line between the same end points: both
    # waypoints of the line are visited, the samples between them are off the line
    ends = [[-0.8, -0.1, -1.3], [-0.8, 0.1, -1.3]]
    bent = make_stroke([ends[0], [-0.8, 0.0, -1.3 + 0.003], ends[1]], [-S2, 0.0, -S2])
    res = plan(SprayPath((bent,)), ROBOT, PlanOptions(speed=0.2))
    assert res.feasible
    line = SprayPath((make_stroke(ends, [-S2, 0.0, -S2]),))
    rep = check_trajectory(res.t, res.q, res.qd, res.qdd, ROBOT, path=line)
    dev = [v for v in rep.violations if v.quantity == "path"]
    assert [v.method for v in dev] == ["deviation"]
    assert dev[0].value == pytest.approx(3e-3, rel=0.05)  # the spline's peak is the middle point
    assert rep.path_max_deviation == pytest.approx(dev[0].value)
    assert check_trajectory(res.t, res.q, res.qd, res.qdd, ROBOT, path=SprayPath((bent,))).safe
    print(rep.summary(revolute=list(ROBOT.revolute)))
    out = capsys.readouterr().out
    assert "path" in out and "deviation" in out and "mm" in out


@pytest.mark.parametrize(
    "content,match",
    [
        ("t,q1,q2\n0,1,2\n", "expected the header"),
        ("", "no header"),
        (
            "t,"
            + ",".join(f"q{i}" for i in range(1, 8))
            + ","
            + ",".join(f"qd{i}" for i in range(1, 8))
            + ","
            + ",".join(f"qdd{i}" for i in range(1, 8))
            + "\n"
            + ",".join(["0"] * 22)
            + "\n"
            + ",".join(["0.004"] * 21 + ["x"])
            + "\n",
            "column 'qdd7'",
        ),
    ],
)
def test_cli_exit_2_on_malformed_trajectory(tmp_path, capsys, content, match):
    f = tmp_path / "bad.csv"
    f.write_text(content)
    code = cli.main(["check", str(f), "--robot", "suspended7"])
    err = capsys.readouterr().err
    assert code == 2 and match in err and "bad.csv" in err and "Traceback" not in err


def test_cli_exit_2_on_missing_files(planned, tmp_path, capsys):
    _, _, d = planned
    assert cli.main(["check", str(tmp_path / "none.csv"), "--robot", "suspended7"]) == 2
    assert cli.main(["check", str(d / "trajectory.csv"), "--robot", "nosuch"]) == 2
    assert (
        cli.main(
            [
                "check",
                str(d / "trajectory.csv"),
                "--robot",
                "suspended7",
                "--path",
                str(tmp_path / "none.csv"),
            ]
        )
        == 2
    )
    assert cli.main(["check", str(d / "trajectory.csv"), "--robot", "spray6"]) == 2  # 6 joints
    err = capsys.readouterr().err
    assert "not found" in err and "unknown robot" in err and "19 columns" in err


def test_scene_collisions(planned, tmp_path, capsys):
    pytest.importorskip("planner.collision")
    _, _, d = planned
    far = tmp_path / "far.toml"
    far.write_text(
        'robot = "suspended7"\n[[scene.box]]\nsize = [100.0, 100.0, 100.0]\n'
        "position = [-1500.0, 800.0, -1800.0]\n"
    )
    rep = check_file(d / "trajectory.csv", ROBOT, scene=far)
    assert rep.safe and "min clearance" in rep.checks["scene"] and rep.min_clearance > 0.1
    # a 200 mm box around the circle's start point: the gun body enters it
    hit = tmp_path / "hit.toml"
    hit.write_text(
        'robot = "suspended7"\n[[scene.box]]\nsize = [200.0, 200.0, 200.0]\n'
        'position = [-750.0, -100.0, -1300.0]\nname = "part"\n'
    )
    rep = check_file(d / "trajectory.csv", ROBOT, scene=hit)
    col = [v for v in rep.violations if v.quantity == "collision"]
    assert not rep.safe and col and "part" in col[0].message and rep.min_clearance < 0
    code = cli.main(
        ["check", str(d / "trajectory.csv"), "--robot", "suspended7", "--scene", str(hit)]
    )
    assert code == 1 and "collision" in capsys.readouterr().out
    with pytest.raises(InputError, match="scene job file not found"):
        check_file(d / "trajectory.csv", ROBOT, scene=tmp_path / "none.toml")


def test_position_below_a_positive_lower_limit_reports_the_deepest_sample():
    # joint 1 of suspended7 spans 10..350 deg: going below 10 deg, the worst sample is the lowest
    t = np.arange(201) * DT
    w = 1.0
    _, q, qd, qdd, _ = analytic(ROBOT, 0, 1, 0.5, w, t=t)
    lo = ROBOT.lower[0]
    q[:, 0] = lo + 0.05 - 0.1 * np.sin(w * t)  # below lo where sin > 0.5, deepest at t = 0.8 s
    qd[:, 0] = -0.1 * w * np.cos(w * t)
    qdd[:, 0] = 0.1 * w * w * np.sin(w * t)
    rep = check_trajectory(t, q, qd, qdd, ROBOT)
    pos = [v for v in rep.violations if v.quantity == "position"]
    assert len(pos) == 1 and pos[0].limit == lo
    assert pos[0].value == pytest.approx(lo + 0.05 - 0.1 * np.sin(w * t).max())
    assert pos[0].time == pytest.approx(DT * math.ceil(math.asin(0.5) / w / DT))


# ------------------------------------------------------------------------- the list of checks
def test_report_is_the_merge_of_the_checks_in_order():
    from planner.check import CHECKS
    from planner.checks import Finding, checked_trajectory

    t, q, qd, qdd, _ = analytic(ROBOT, J, 1, 1.2, 2.0)
    qd[300, 1] += 0.01  # a consistency fault beside the velocity one
    rep = check_trajectory(t, q, qd, qdd, ROBOT)
    traj = checked_trajectory(t, q, qd, qdd, ROBOT)
    findings = [check.run(traj) for check in CHECKS]
    assert all(isinstance(f, Finding) for f in findings)
    found = [v for f in findings for v in f.violations]
    assert sorted(found, key=lambda v: (v.time, v.quantity, v.joint_index)) == rep.violations
    # every line of the report's table comes from a check, in the order of CHECKS
    lines = [k for f in findings for k in (*f.counts, *f.statuses)]
    assert list(rep.checks) == list(dict.fromkeys(lines))
    n_velocity = sum(f.counts.get("velocity", 0) for f in findings)
    assert rep.checks["velocity"] == f"{n_velocity} violation(s)" and n_velocity >= 2


def test_scene_not_checked_without_the_collision_code(tmp_path, monkeypatch):
    from planner.checks import scene_clearance

    def missing() -> dict:
        raise ImportError("no collision code")

    monkeypatch.setattr(scene_clearance, "_collision_api", missing)
    job = tmp_path / "job.toml"
    job.write_text('robot = "suspended7"\n')
    t, q, qd, qdd, _ = analytic(ROBOT, J, 1, 0.5, 2.0)
    rep = check_trajectory(t, q, qd, qdd, ROBOT, scene=job)
    assert rep.safe and rep.checks["scene"] == "NOT CHECKED" and rep.min_clearance is None
    assert rep.notes == [
        f"collisions with the scene {job} were NOT checked: planner.io.scene or "
        "planner.collision is not available in this installation"
    ]


# ------------------------------------------------------------------ issue 14: clearance margin
def _box_job(tmp_path, z_top_mm: float, extra: str = "", name: str = "box.toml"):
    job = tmp_path / name
    job.write_text(
        'robot = "suspended7"\n' + extra + "\n"
        '[[scene.box]]\nname = "floor"\nsize = [3000.0, 3000.0, 100.0]\n'
        f"position = [-750.0, 0.0, {z_top_mm - 50.0}]\n"
    )
    return job


def test_scene_clearance_below_the_margin(planned, tmp_path, capsys):
    """A floor at a known clearance (the oracle: the distance of the lowest capsule point, from
    the FK of the trajectory): a margin above it is UNSAFE (or a warning under the rule warn),
    one below it SAFE; the margin comes from --clearance-margin or the job's [scene] key."""
    from planner.collision import Scene

    _, _, d = planned
    t, q, qd, qdd = parse_trajectory_csv(d / "trajectory.csv", ROBOT.dof)
    bare = Scene(ROBOT)
    A, B, _ = bare.segments(q)
    lowest = float((np.minimum(A[..., 2], B[..., 2]) - bare.radii).min())  # m
    clearance = 0.030  # m
    job = _box_job(tmp_path, (lowest - clearance) * 1000.0)
    traj = str(d / "trajectory.csv")
    rep = check_file(traj, ROBOT, scene=job)  # default margin 20 mm < 30 mm
    assert rep.safe and rep.min_clearance == pytest.approx(clearance, abs=1e-6)
    assert "margin 20 mm" in rep.checks["scene"]
    rep = check_file(traj, ROBOT, scene=job, options=CheckOptions(clearance_margin=0.05))
    (v,) = rep.violations
    assert not rep.safe and v.quantity == "clearance" and v.limit == 0.05
    assert v.value == pytest.approx(clearance, abs=1e-6) and "floor" in v.message
    code = cli.main(
        ["check", traj, "--robot", "suspended7", "--scene", str(job)] + ["--clearance-margin", "50"]
    )
    out = capsys.readouterr().out
    assert code == 1 and "UNSAFE" in out and "margin 50 mm" in out
    assert " clearance " in out and "30" in out.splitlines()[-1]
    in_job = _box_job(
        tmp_path, (lowest - clearance) * 1000.0, "[scene]\nclearance_margin = 50.0", "margin.toml"
    )
    assert cli.main(["check", traj, "--robot", "suspended7", "--scene", str(in_job)]) == 1
    warn = _box_job(
        tmp_path,
        (lowest - clearance) * 1000.0,
        '[scene]\nclearance_margin = 50.0\nclearance_rule = "warn"',
        "warn.toml",
    )
    capsys.readouterr()
    assert cli.main(["check", traj, "--robot", "suspended7", "--scene", str(warn)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("SAFE") and "WARNING: clearance" in out
    with pytest.raises(InputError, match="clearance_margin"):
        check_file(traj, ROBOT, scene=job, options=CheckOptions(clearance_margin=-1.0))

"""Planner: path following, limits from trajectory.csv alone, constant speed, seed 002 scenario."""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np
import pytest
import tomllib

import robots
from benchmarks.cases import seed002_puma_path
from planner.io.trajio import trajectory_text
from planner.path import SampledStroke, SprayPath, make_stroke, patterns, resample
from planner.path.poses import tcp_poses
from planner.pipeline import PlanOptions, plan
from planner.redundancy import (
    RedundancyOptions,
    branch_solutions,
    build_qp,
    make_continuous,
)
from planner.redundancy import residuals as _residuals
from planner.redundancy.dynamic_programme import dynamic_programme as _dynamic_programme
from robots.errors import InputError
from solvers.qp import available_backends, solve

ROBOT_DIR = Path(robots.__file__).parent
SPEED = 0.2  # m/s


class DPStart(NamedTuple):
    """puma-rail on the seed 002 path: the dynamic programme's branch and rail, the joint path."""

    robot: robots.Robot
    stroke: SampledStroke
    T: np.ndarray
    opts: RedundancyOptions
    branch: np.ndarray
    r: np.ndarray
    q: np.ndarray


def seed002_dp_start(spacing: float) -> DPStart:
    """The seed 002 path resampled every ``spacing`` m at 0.25 m/s, started by the dynamic
    programme for puma-rail with the default options (what the QP then refines)."""
    pr = robots.load("puma-rail")
    st = resample(seed002_puma_path().strokes[0], spacing, default_speed=0.25)
    T = tcp_poses(st.points, st.axes)
    opts = RedundancyOptions()
    branch, r = _dynamic_programme(pr, T, st.s, st.speed, opts)
    q = make_continuous(pr, branch_solutions(pr, T, r, branch))
    return DPStart(pr, st, T, opts, branch, r, q)


@pytest.fixture(scope="module")
def s7():
    return robots.load("suspended7")


@pytest.fixture(scope="module")
def table7_plans(s7):
    """seed 000 Table 7: the rectangle and the circle, planned for suspended7."""
    return {
        name: (path, plan(path, s7, PlanOptions(speed=SPEED)))
        for name, path in (("rectangle", patterns.rectangle()), ("circle", patterns.circle()))
    }


def read_csv_independently(text: str) -> np.ndarray:
    rows = [line for line in text.splitlines() if line and not line.startswith("#")]
    assert rows[0].startswith("t,q1,")
    return np.array([[float(x) for x in r.split(",")] for r in rows[1:]])


def limits_from_file(name: str) -> dict[str, np.ndarray]:
    """Limits read from the robot TOML with tomllib (not through the planner's robot model)."""
    data = tomllib.loads((ROBOT_DIR / f"{name}.toml").read_text())
    out = {k: np.array(data[k], float) for k in ("lower", "upper", "velocity", "acceleration")}
    if "rail" in data:
        r = data["rail"]
        out = {
            "lower": np.append(out["lower"], r["lower"]),
            "upper": np.append(out["upper"], r["upper"]),
            "velocity": np.append(out["velocity"], r["velocity"]),
            "acceleration": np.append(out["acceleration"], r["acceleration"]),
        }
    return out


@pytest.mark.parametrize("name", ["rectangle", "circle"])
def test_table7_paths_followed_exactly(table7_plans, s7, name):
    path, result = table7_plans[name]
    assert result.feasible, result.report["failure"]
    # the resampled path is followed exactly; the user's polyline up to each corner blend's own
    # deviation R (1 - cos(turn / 2)) (the rectangle's 10 mm blends at 90 deg: 2.93 mm)
    rep = result.report
    assert rep["max_tcp_deviation_from_resampled_mm"] <= 0.01
    corners = rep["strokes"][0]["corners"]
    bound = max([c["blend_bound_mm"] for c in corners], default=0.0)
    assert rep["max_tcp_deviation_mm"] <= bound + rep["tcp_tolerance_mm"]
    assert rep["max_axis_deviation_deg"] <= 0.05
    # independent check: FK of every output sample on the stroke against a dense (0.05 mm)
    # resampling of the same stroke (chord error < 1e-7 m even on the 10 mm corner blends)
    sp_ = result.strokes[0]
    dense = resample(path.strokes[0], 5e-5, default_speed=SPEED)
    on = (result.t >= sp_.t_start) & (result.t <= sp_.t_end)
    T = s7.fk(result.q[on])
    from scipy.spatial import cKDTree

    P = T[:, :3, 3]
    _, kk = cKDTree(dense.points).query(P, k=3)  # k > 1: a closed stroke ends where it starts
    dist = np.full(len(P), np.inf)
    for k in kk.T:
        for a in (np.clip(k - 1, 0, len(dense.s) - 2), np.clip(k, 0, len(dense.s) - 2)):
            A, B = dense.points[a], dense.points[a + 1]
            u = np.clip(np.sum((P - A) * (B - A), axis=1) / np.sum((B - A) ** 2, axis=1), 0, 1)
            dist = np.minimum(dist, np.linalg.norm(P - (A + u[:, None] * (B - A)), axis=1))
    assert dist.max() <= 1e-5  # 0.01 mm
    cos = np.sum(T[:, :3, 2] * dense.axes[k], axis=1)
    assert np.degrees(np.arccos(np.clip(cos, -1, 1))).max() <= 0.05


@pytest.mark.parametrize("name", ["rectangle", "circle"])
def test_limits_hold_from_trajectory_csv_alone(table7_plans, name):
    _, result = table7_plans[name]
    data = read_csv_independently(
        trajectory_text(result.t, result.q, result.qd, result.qdd, "suspended7")
    )
    lim = limits_from_file("suspended7")
    n = lim["lower"].size
    t, q, qd, qdd = data[:, 0], data[:, 1 : 1 + n], data[:, 1 + n : 1 + 2 * n], data[:, 1 + 2 * n :]
    assert np.all(np.diff(t) > 0)
    assert np.all(q >= lim["lower"] - 1e-9) and np.all(q <= lim["upper"] + 1e-9)
    # the written rates
    assert np.all(np.abs(qd) <= lim["velocity"] * (1 + 1e-6))
    assert np.all(np.abs(qdd) <= lim["acceleration"] * (1 + 1e-6))
    # finite differences of the positions alone (uniform step; the last may be shorter)
    dt = np.diff(t)
    v_fd = np.diff(q, axis=0) / dt[:, None]
    assert np.all(np.abs(v_fd) <= lim["velocity"] * 1.005)
    a_fd = np.diff(v_fd[:-1], axis=0) / dt[1:-1, None]
    assert np.all(np.abs(a_fd) <= lim["acceleration"] * 1.02)
    # and positions consistent with the written velocities (trapezoid rule)
    assert np.abs(np.diff(q, axis=0) - 0.5 * (qd[1:] + qd[:-1]) * dt[:, None]).max() < 1e-4


def test_constant_speed_on_the_circle(table7_plans, s7):
    _, result = table7_plans["circle"]
    sp_ = result.strokes[0]
    assert result.report["min_speed_ratio"] > 0.99
    on = np.nonzero((result.t >= sp_.t_start) & (result.t <= sp_.t_end))[0]
    p = s7.fk(result.q[on])[:, :3, 3]
    v = np.linalg.norm(np.diff(p, axis=0), axis=1) / np.diff(result.t[on])
    core = slice(len(v) // 20, len(v) - len(v) // 20)  # away from the stroke ends
    assert np.abs(v[core] / SPEED - 1.0).max() <= 0.01


def test_constant_speed_on_rectangle_edges_away_from_corners(table7_plans, s7):
    _, result = table7_plans["rectangle"]
    sp_ = result.strokes[0]
    slow = [
        (x["s_start_mm"] / 1000, x["s_end_mm"] / 1000)
        for x in result.report["strokes"][0]["slow_sections"]
    ]
    on = np.nonzero((result.t >= sp_.t_start) & (result.t <= sp_.t_end))[0]
    p = s7.fk(result.q[on])[:, :3, 3]
    v = np.linalg.norm(np.diff(p, axis=0), axis=1) / np.diff(result.t[on])
    s_along = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])[1:]
    ok = np.ones(v.size, bool)
    for a, b in slow:
        ok &= ~((s_along > a - 0.02) & (s_along < b + 0.02))
    length = s_along[-1]
    ok &= (s_along > 0.05 * length) & (s_along < 0.95 * length)
    assert ok.sum() > 0.5 * v.size
    assert np.abs(v[ok] / SPEED - 1.0).max() <= 0.01


def test_branch_held_no_joint_jump(table7_plans):
    for _, result in table7_plans.values():
        q = result.strokes[0].redundancy.q
        assert not np.isnan(q).any()
        assert np.abs(np.diff(q, axis=0)).max() < 0.02  # rad per 1 mm sample


@pytest.fixture(scope="module")
def seed002_plans():
    pr = robots.load("puma-rail")
    path = seed002_puma_path()
    return {
        m: plan(path, pr, PlanOptions(speed=0.25, redundancy=RedundancyOptions(method=m)))
        for m in ("fixed", "relay", "qp")
    }


def test_seed002_fixed_rail_fails_honestly(seed002_plans):
    fixed = seed002_plans["fixed"]
    assert not fixed.feasible and fixed.q is None
    (failure,) = fixed.report["failure"]
    assert failure["reason"].startswith("sample ")
    assert (
        "out of reach" in failure["reason"]
        or "outside its limits" in failure["reason"]
        or "jumps" in failure["reason"]
    )


def test_seed002_relay_and_qp_complete_and_qp_is_better(seed002_plans):
    relay, qp = seed002_plans["relay"], seed002_plans["qp"]
    assert relay.feasible and qp.feasible
    assert qp.report["max_indicator"] < relay.report["max_indicator"]
    acc_qp = qp.report["strokes"][0]["peak_rail_acceleration_mm_s2"]
    acc_relay = relay.report["strokes"][0]["peak_rail_acceleration_mm_s2"]
    assert acc_qp < acc_relay
    # both move the rail away from 0 (the fixed value that failed)
    assert np.ptp(qp.strokes[0].redundancy.r) > 0.3


def test_qp_is_data_and_backends_agree():
    pr, st, T, opts, branch, r, q = seed002_dp_start(0.02)
    h = 1e-6
    qp_ = make_continuous(pr, branch_solutions(pr, T, r + h, branch))
    qm = make_continuous(pr, branch_solutions(pr, T, r - h, branch))
    Q = (qp_ - qm) / (2 * h)
    assert np.allclose(Q[:, -1], 1.0)  # the rail column: dq7/dr = 1
    e = _residuals(pr, q, opts)
    de = (_residuals(pr, qp_, opts) - _residuals(pr, qm, opts)) / (2 * h)
    problem = build_qp(pr, q, Q, e, de, r, st.s, st.speed, opts, trust=0.2)
    P = problem.P.toarray()
    assert np.allclose(P, P.T) and np.linalg.eigvalsh(P).min() > 0
    assert problem.G.shape[1] == problem.n == 2 * st.s.size
    sols = {b: solve(problem, b, eps_abs=1e-9) for b in available_backends()}
    assert all(s.found for s in sols.values())
    ref = sols["proxqp"]
    for _b, s in sols.items():
        assert problem.max_violation(s.x) < 1e-5
        assert abs(problem.objective(s.x) - problem.objective(ref.x)) <= 1e-4 * (
            1 + abs(problem.objective(ref.x))
        )


def test_methods_registry_dispatches_and_names_the_choices(s7):
    from planner.redundancy import METHODS, resolve

    assert list(METHODS) == ["qp", "relay", "fixed"]
    st = resample(patterns.circle().strokes[0], 0.05, default_speed=SPEED)
    T = tcp_poses(st.points, st.axes)
    res = resolve(s7, T, st.s, st.speed, RedundancyOptions(method="fixed"))
    assert res.indicators.shape[0] == st.s.size
    with pytest.raises(InputError, match="expected qp, relay or fixed"):
        resolve(s7, T, st.s, st.speed, RedundancyOptions(method="nope"))


def test_objective_is_the_sum_of_the_cost_terms():
    """The same term objects give the QP's blocks and the objective's value."""
    from planner.redundancy import objective
    from planner.redundancy.terms import COSTS, PathState

    pr, st, _, opts, _, r, q = seed002_dp_start(0.05)
    path = PathState(pr, q, r, st.s, opts)
    values = [v for v in (t.value(path) for t in COSTS) if v is not None]
    assert len(values) == 3 and all(v >= 0.0 for v in values)
    assert objective(pr, q, r, st.s, opts) == pytest.approx(sum(values), rel=1e-12)


def test_unreachable_waypoint_is_bad_input(s7):
    far = SprayPath((make_stroke([[-3.0, 0.0, -1.0], [-3.1, 0.0, -1.0]], (0, 0, -1.0)),), "far")
    with pytest.raises(InputError, match="outside the reach"):
        plan(far, s7, PlanOptions(speed=SPEED))


@pytest.mark.parametrize("speed", [0.0, -0.1, float("nan")])
def test_bad_speed_is_bad_input(s7, speed):
    with pytest.raises(InputError, match="speed"):
        plan(patterns.circle(), s7, PlanOptions(speed=speed))


def test_report_fields(table7_plans):
    rep = table7_plans["circle"][1].report
    for key in (
        "feasible",
        "duration_s",
        "max_tcp_deviation_mm",
        "max_axis_deviation_deg",
        "max_indicator",
        "min_speed_ratio",
        "redundancy",
        "strokes",
    ):
        assert key in rep
    st = rep["strokes"][0]
    assert st["t_end"] > st["t_start"] >= 0.0
    assert rep["redundancy"]["method"] == "qp" and len(rep["redundancy"]["range"]) == 2


def _urdf_of(robot, path) -> None:
    """Write a robot's chain as a URDF (an independent description of the same arm)."""

    def rpy(R):
        pitch = np.arctan2(-R[2, 0], np.hypot(R[0, 0], R[1, 0]))
        return np.arctan2(R[2, 1], R[2, 2]), pitch, np.arctan2(R[1, 0], R[0, 0])

    links, joints, parent = ['<link name="base"/>'], [], "base"
    inertial = (
        '<inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" '
        'ixz="0" iyz="0"/></inertial>'
    )
    for k, j in enumerate(robot.chain.joints):
        P = j.placement
        r, p, y = rpy(P[:3, :3])
        links.append(f'<link name="l{k + 1}">{inertial}</link>')
        joints.append(
            f'<joint name="j{k + 1}" type="revolute"><parent link="{parent}"/>'
            f'<child link="l{k + 1}"/><origin xyz="{P[0, 3]} {P[1, 3]} {P[2, 3]}" '
            f'rpy="{r} {p} {y}"/><axis xyz="{j.axis[0]} {j.axis[1]} {j.axis[2]}"/>'
            f'<limit lower="{robot.lower[k]}" upper="{robot.upper[k]}" effort="50" '
            f'velocity="3"/></joint>'
        )
        parent = f"l{k + 1}"
    F = robot.chain.flange @ robot.tool
    r, p, y = rpy(F[:3, :3])
    links.append('<link name="tcp"/>')
    joints.append(
        f'<joint name="fix" type="fixed"><parent link="{parent}"/><child link="tcp"/>'
        f'<origin xyz="{F[0, 3]} {F[1, 3]} {F[2, 3]}" rpy="{r} {p} {y}"/></joint>'
    )
    path.write_text(
        '<?xml version="1.0"?><robot name="arm">' + "".join(links + joints) + "</robot>"
    )


def test_urdf_arm_plans_numerically(tmp_path):
    """spray6 written as a URDF: same FK, and the planner follows a line with numerical IK."""
    s6 = robots.load("spray6")
    _urdf_of(s6, tmp_path / "arm.urdf")
    (tmp_path / "arm.toml").write_text(
        'kind = "urdf"\nurdf = "arm.urdf"\ntcp_frame = "tcp"\n'
        f"velocity = {s6.velocity_limit.tolist()}\nacceleration = {s6.acceleration_limit.tolist()}\n"
        f"jerk = {s6.jerk_limit.tolist()}\n"
    )
    arm = robots.load(tmp_path / "arm.toml")
    q = np.array([0.3, -1.0, 1.2, -0.5, 0.8, 0.2])
    assert np.abs(arm.fk(q) - s6.fk(q)).max() < 1e-12
    line = SprayPath((make_stroke([[0.30, -0.15, 0.15], [0.30, 0.15, 0.15]], (0, 0, -1.0)),), "l")
    result = plan(line, arm, PlanOptions(speed=0.1))
    assert result.feasible, result.report["failure"]
    assert result.report["max_tcp_deviation_mm"] <= 0.01

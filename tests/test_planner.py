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
from planner.path.blends import clothoid_shape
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
    # deviation (the clothoid pair's midpoint offset; blends sized to the robot)
    rep = result.report
    assert rep["max_tcp_deviation_from_resampled_mm"] <= 0.01
    corners = rep["strokes"][0]["corners"]
    bound = max([c["blend_bound_mm"] for c in corners], default=0.0)
    assert rep["max_tcp_deviation_mm"] <= bound + rep["tcp_tolerance_mm"]
    assert rep["max_axis_deviation_deg"] <= 0.05
    # independent check: FK of every output sample on the stroke against a dense (0.05 mm)
    # resampling of the same stroke with the corner radii the plan chose (chord error < 1e-7 m
    # even on the 10 mm corner blends)
    sp_ = result.strokes[0]
    radii = {k: c.radius for k, c in enumerate(sp_.sampled.corners)}
    dense = resample(path.strokes[0], 5e-5, default_speed=SPEED, blend_radii=radii)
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

    assert list(METHODS) == ["qp", "relay", "fixed", "speed"]
    st = resample(patterns.circle().strokes[0], 0.05, default_speed=SPEED)
    T = tcp_poses(st.points, st.axes)
    res = resolve(s7, T, st.s, st.speed, RedundancyOptions(method="fixed"))
    assert res.indicators.shape[0] == st.s.size
    with pytest.raises(InputError, match="expected qp, relay, fixed or speed"):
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
    assert st["t_end_s"] > st["t_start_s"] >= 0.0  # issue 14: keys carry their unit
    # issue 12: the default method is the one that holds the spray speed
    assert rep["redundancy"]["method"] == "speed" and len(rep["redundancy"]["range_deg"]) == 2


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
    """spray6 written as a URDF: same FK, found to be a UR-type arm (closed form, proven at load),
    and the planner follows a line with it."""
    s6 = robots.load("spray6")
    _urdf_of(s6, tmp_path / "arm.urdf")
    (tmp_path / "arm.toml").write_text(
        'kind = "urdf"\nurdf = "arm.urdf"\ntcp_frame = "tcp"\n'
        f"velocity = {s6.velocity_limit.tolist()}\nacceleration = {s6.acceleration_limit.tolist()}\n"
        f"jerk = {s6.jerk_limit.tolist()}\n"
    )
    arm = robots.load(tmp_path / "arm.toml")
    assert arm.solver.startswith("closed form (ur)")
    q = np.array([0.3, -1.0, 1.2, -0.5, 0.8, 0.2])  # the URDF's joint values (= spray6's)
    assert np.abs(arm.fk(arm.joint_convention.to_family(q)) - s6.fk(q)).max() < 1e-12
    line = SprayPath((make_stroke([[0.30, -0.15, 0.15], [0.30, 0.15, 0.15]], (0, 0, -1.0)),), "l")
    result = plan(line, arm, PlanOptions(speed=0.1))
    assert result.feasible, result.report["failure"]
    assert result.report["max_tcp_deviation_mm"] <= 0.01


# ---- issue 14: one convention at the edges (deg, mm), joint values read like their limits ----


def test_joint_shown_in_the_window_of_its_limits(s7):
    """A revolute value is shown shifted by whole turns into its limits when that fits, else
    nearest to them: q1 in [10, 350] deg shows -156.4 deg as 203.6 deg."""
    from robots.display import format_joint, joint_in_window

    lo, hi = s7.lower[0], s7.upper[0]
    assert format_joint(s7, 0, np.radians(-156.4)) == "203.6 deg"
    rng = np.random.default_rng(14)
    for v in rng.uniform(-3 * np.pi, 3 * np.pi, 2000):
        w = joint_in_window(v, lo, hi)
        turns = (w - v) / (2 * np.pi)
        assert abs(turns - round(turns)) < 1e-9
        cands = v + 2 * np.pi * np.arange(-3, 4)
        dist = np.maximum(np.maximum(lo - cands, cands - hi), 0.0)
        assert max(lo - w, w - hi, 0.0) <= dist.min() + 1e-12


def test_failure_names_the_joint_really_outside_in_degrees(s7):
    """The held branch fails at a pose whose q4 is 160 deg (limit 150 deg) and whose q1 is
    203.6 deg (inside [10, 350] deg, -156.4 deg as the closed form returns it): the message
    names q4, in degrees, and gives the arm angle wrapped to (-180, 180] deg, s in mm."""
    from planner.redundancy.common import first_failure

    q = np.radians([203.6, 40.0, 20.0, 160.0, 30.0, 40.0, 10.0])
    psi = float(s7.redundancy_of(q))
    f = first_failure(
        s7,
        s7.fk(q)[None],
        np.array([psi + 4 * np.pi]),  # an unwrapped arm angle, as a method may carry it
        int(s7.branch_of(q)),
        np.full((1, 7), np.nan),
        np.array([0.1234]),
    )
    j4 = s7.joint_names[3]
    reason = f["reason"]
    assert f"joint {j4} = 160.0 deg outside its limits [-150.0 deg, 150.0 deg]" in reason
    assert f"arm_angle = {np.degrees(psi):.1f} deg" in reason
    assert "s = 123.4 mm" in reason


def test_report_arm_angle_range_wrapped_and_failure_s_in_mm(seed002_plans, s7):
    """redundancy.range_deg lies in (-180, 180] even for an arm angle carried unwrapped (-416 ..
    193 deg seen on main); a failure's path position is ``s_mm`` (mm), matching its message."""
    from types import SimpleNamespace

    from planner.plan_report import _add_redundancy_range

    r = np.radians(np.linspace(-416.0, 193.0, 50))
    rep = {"redundancy": {}}
    _add_redundancy_range(rep, s7, [SimpleNamespace(redundancy=SimpleNamespace(r=r))])
    lo, hi = rep["redundancy"]["range_deg"]
    assert -180.0 < lo <= hi <= 180.0
    shown = np.degrees(np.angle(np.exp(1j * r)))
    assert lo == pytest.approx(shown.min()) and hi == pytest.approx(shown.max())
    (failure,) = seed002_plans["fixed"].report["failure"]
    assert "s" not in failure
    assert f"(s = {failure['s_mm']:.1f} mm)" in failure["reason"]
    assert "rail = " in failure["reason"] and " mm" in failure["reason"]


def test_divergence_message_in_degrees(s7):
    """A diverged closed loop names the joint's error in deg (mm on a rail), not rad."""
    from types import SimpleNamespace

    from planner.sim.metrics import check_divergence
    from robots.errors import InfeasibleError

    err = np.zeros((5, 7))
    err[3, 2] = 2.0  # rad
    with pytest.raises(InfeasibleError, match=f"{s7.joint_names[2]} {np.degrees(2.0):.1f} deg"):
        check_divergence(s7, SimpleNamespace(error=err), "pid", "axis", 250.0)


# ------------------------------------------------------------ deviation from the user's path
#: A sharp 500 mm square at z = -1700 mm (m), closed, sprayed straight down.
SQUARE = (
    np.array(
        [
            (-250, -250, -1700),
            (250, -250, -1700),
            (250, 250, -1700),
            (-250, 250, -1700),
            (-250, -250, -1700),
        ],
        float,
    )
    / 1000.0
)


def _brute_polyline_distance(p: np.ndarray, V: np.ndarray) -> np.ndarray:
    """Oracle: the distance of every point to every segment, the least (no tree, no windows)."""
    best = np.full(p.shape[0], np.inf)
    for a, b in zip(V[:-1], V[1:]):
        ab = b - a
        u = np.clip((p - a) @ ab / (ab @ ab), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(a + u[:, None] * ab - p, axis=1))
    return best


def _stroke_tcp(result, robot, extra: int = 0) -> np.ndarray:
    """TCP positions of the output samples on stroke 1 (and ``extra`` samples either side)."""
    sp_ = result.strokes[0]
    idx = np.nonzero((result.t >= sp_.t_start - 1e-12) & (result.t <= sp_.t_end + 1e-12))[0]
    lo, hi = max(idx[0] - extra, 0), min(idx[-1] + 1 + extra, result.t.size)
    return robot.fk(result.q[lo:hi])[:, :3, 3]


def _circle_job(tmp_path: Path, spacing_mm: float, extra: str = "") -> Path:
    job = tmp_path / f"circle_{spacing_mm:g}.toml"
    job.write_text(
        'robot = "suspended7"\nspeed = 200.0\n[pattern]\nkind = "circle"\n'
        f"[path_options]\nspacing = {spacing_mm}\n{extra}"
    )
    return job


@pytest.fixture(scope="module")
def square_plan(s7):
    stroke = make_stroke(SQUARE, (0, 0, -1.0), speed=SPEED, source="square")
    return plan(SprayPath((stroke,), "square"), s7, PlanOptions())


def test_polyline_distance_is_exact_against_brute_force():
    from planner.path.deviation import polyline_distance

    rng = np.random.default_rng(14)
    # long straight segments next to densely sampled curve (the windows must not miss any)
    arc = np.c_[np.cos(np.linspace(0, 3, 200)), np.sin(np.linspace(0, 3, 200)), np.zeros(200)]
    V = np.vstack([[[3.0, -2.0, 0.0]], arc, [[-4.0, 5.0, 1.0]], rng.normal(size=(20, 3))])
    p = np.vstack([rng.normal(scale=3.0, size=(500, 3)), V[::7] + 1e-4 * rng.normal(size=(32, 3))])
    d, s, seg = polyline_distance(p, V)
    np.testing.assert_allclose(d, _brute_polyline_distance(p, V), rtol=0, atol=1e-12)
    # s is the arc length of the nearest point, on segment seg
    cum = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(V, axis=0), axis=1))]
    assert np.all((s >= cum[seg] - 1e-12) & (s <= cum[seg + 1] + 1e-12))
    f = (s - cum[seg]) / (cum[seg + 1] - cum[seg])
    nearest = V[seg] + f[:, None] * (V[seg + 1] - V[seg])
    np.testing.assert_allclose(np.linalg.norm(nearest - p, axis=1), d, atol=1e-12)


def test_corners_kept_with_the_resampled_stroke():
    stroke = make_stroke(SQUARE, (0, 0, -1.0), speed=SPEED)
    blend = resample(stroke, corner_rule="blend", blend_radius=0.010)
    stop = resample(stroke, corner_rule="stop")
    np.testing.assert_array_equal(blend.polyline, SQUARE)
    for sampled, kind, radius in ((blend, "blend", 0.010), (stop, "stop", 0.0)):
        assert [c.kind for c in sampled.corners] == [kind] * 3
        np.testing.assert_allclose([c.s for c in sampled.corners], [0.5, 1.0, 1.5])
        np.testing.assert_allclose([c.radius for c in sampled.corners], radius)
    # the resampled blend (a clothoid pair, L_h = R theta) leaves the polyline by its midpoint's
    # offset g L_h at most, and reaches it to within the kink of the distance at the midpoint
    d = _brute_polyline_distance(blend.points, SQUARE)
    bound = clothoid_shape(np.pi / 2)[1] * 0.010 * np.pi / 2
    assert blend.corners[0].bound == pytest.approx(bound)
    assert bound - np.sin(np.pi / 4) * 0.0005 < d.max() <= bound + 1e-12


def test_sharp_square_deviation_is_measured_from_the_users_polyline(square_plan, s7):
    rep = square_plan.report
    assert rep["feasible"], rep["failure"]
    p = _stroke_tcp(square_plan, s7)
    d = _brute_polyline_distance(p, SQUARE)
    # the blends leave the user's polyline by mm: the report says so (it said 1e-4 mm before,
    # measured against the planner's own resampled path)
    assert rep["max_tcp_deviation_mm"] == pytest.approx(d.max() * 1000, abs=1e-6)
    assert rep["strokes"][0]["max_tcp_deviation_mm"] == pytest.approx(d.max() * 1000, abs=1e-6)
    assert rep["max_tcp_deviation_mm"] > 1.0
    assert rep["max_tcp_deviation_from_resampled_mm"] <= 0.01
    corners = rep["strokes"][0]["corners"]
    assert [c["s_mm"] for c in corners] == pytest.approx([500.0, 1000.0, 1500.0])
    f, g = clothoid_shape(np.pi / 2)
    reach = []
    for c, vertex in zip(corners, SQUARE[1:4]):
        # a clothoid pair of the radius the sizing chose, within the corner tolerance
        bound_mm = g * c["blend_radius_mm"] * np.pi / 2
        assert c["kind"] == "blend" and c["blend_radius_mm"] >= 10.0 - 1e-9
        assert c["blend_bound_mm"] == pytest.approx(bound_mm)
        assert bound_mm <= rep["corner_tolerance_mm"] * (1 + 1e-9)
        t_mm = f * c["blend_radius_mm"] * np.pi / 2  # the blend: within its tangent distance
        reach.append(t_mm / 1000 + 1e-4)
        near = np.linalg.norm(p - vertex, axis=1) <= t_mm / 1000 + 1e-4
        assert c["deviation_mm"] == pytest.approx(d[near].max() * 1000, abs=1e-6)
        assert 0.9 * bound_mm < c["deviation_mm"] <= bound_mm + rep["tcp_tolerance_mm"]
    # away from the blends the TCP stays within the tolerance of the straight sides
    far = np.min(np.linalg.norm(p[:, None] - SQUARE[None, 1:4], axis=2), axis=1) > max(reach)
    assert d[far].max() * 1000 <= rep["tcp_tolerance_mm"] == pytest.approx(0.01)


def test_coarse_resampling_of_a_circle_is_infeasible(s7):
    path = patterns.circle()
    result = plan(path, s7, PlanOptions(speed=SPEED, spacing=0.2))
    rep = result.report
    assert not result.feasible and rep["feasible"] is False
    # the oracle: the output samples against the circle's own dense points
    d = _brute_polyline_distance(_stroke_tcp(result, s7), path.strokes[0].points)
    assert rep["max_tcp_deviation_mm"] == pytest.approx(d.max() * 1000, rel=1e-9)
    assert (
        d.max() > 0.01
    )  # tens of mm: the joints interpolated between 200 mm samples leave the circle
    (fail,) = [f for f in rep["failure"] if "s_mm" in f]
    assert fail["stroke"] == 1 and fail["tolerance_mm"] == pytest.approx(0.01)
    assert fail["deviation_mm"] > fail["allowed_mm"] >= fail["tolerance_mm"]
    assert 0.0 <= fail["s_mm"] <= 2 * np.pi * 400.0 + 1e-6
    assert "stroke 1" in fail["reason"] and "tolerance 0.01 mm" in fail["reason"]
    assert f"s = {fail['s_mm']:.1f} mm" in fail["reason"]


def test_coarse_circle_through_the_cli_writes_only_the_report(tmp_path, capsys):
    import json

    import cli

    out = tmp_path / "out"
    code = cli.main(["plan", str(_circle_job(tmp_path, 200)), "-o", str(out), "--no-plots"])
    assert code == 1
    assert {q.name for q in out.iterdir()} == {"report.json"}
    rep = json.loads((out / "report.json").read_text())
    (fail,) = [f for f in rep["failure"] if "s_mm" in f]
    text = capsys.readouterr().out
    assert "INFEASIBLE" in text and f"by {fail['deviation_mm']:.3g} mm" in text
    assert "stroke 1" in text and "tolerance 0.01 mm" in text


@pytest.mark.parametrize("how", ["default", "job key", "flag"])
def test_tolerance_option(tmp_path, how):
    """spacing 50 mm: the TCP leaves the circle by ~0.5 mm between samples; infeasible at the
    default 0.01 mm, feasible when the user allows 1 mm (job key or flag)."""
    import json

    import cli

    extra = "tolerance = 1.0\n" if how == "job key" else ""
    args = ["plan", str(_circle_job(tmp_path, 50, extra)), "-o", str(tmp_path / "o"), "--no-plots"]
    code = cli.main(args + (["--path-tolerance-mm", "1"] if how == "flag" else []))
    rep = json.loads((tmp_path / "o" / "report.json").read_text())
    assert 0.1 < rep["max_tcp_deviation_mm"] < 1.0
    if how == "default":
        assert code == 1 and rep["tcp_tolerance_mm"] == pytest.approx(0.01)
    else:
        assert code == 0 and rep["feasible"] and rep["tcp_tolerance_mm"] == pytest.approx(1.0)


def test_bad_tolerance_is_bad_input(s7, tmp_path):
    import cli

    with pytest.raises(InputError, match="tolerance"):
        plan(patterns.circle(), s7, PlanOptions(speed=SPEED, tolerance=0.0))
    job = _circle_job(tmp_path, 1, "tolerance = -1.0\n")
    assert cli.main(["plan", str(job), "-o", str(tmp_path / "o")]) == 2


def test_rate_too_low_skips_the_path_and_is_infeasible(table7_plans, s7):
    """At 1 Hz the samples lie on the circle but 200 mm apart: between them the output cuts
    across it.  The same check (the user's path against the output samples' polyline) fails it;
    at 250 Hz the same measure is within the tolerance."""
    path = table7_plans["circle"][0]
    dense = path.strokes[0].points
    fine_rep = table7_plans["circle"][1].report["strokes"][0]
    assert fine_rep["max_path_missed_mm"] <= 0.01 and fine_rep["off_path"] is None
    result = plan(path, s7, PlanOptions(speed=SPEED, rate_hz=1.0))
    rep = result.report
    assert not result.feasible
    oracle = _brute_polyline_distance(dense, _stroke_tcp(result, s7, extra=1))
    st = rep["strokes"][0]
    assert st["max_path_missed_mm"] == pytest.approx(oracle.max() * 1000, rel=0.05)
    assert oracle.max() > 1e-3  # mm off the circle between samples
    assert st["off_path"]["deviation_mm"] > 1.0 and st["off_path"] in [
        {k: v for k, v in f.items() if k != "stroke"} for f in rep["failure"]
    ]

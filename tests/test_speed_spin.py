"""The spin about the spray axis as an unknown of the ``speed`` method's NLP, for a tool off the
last joint's axis (tests/fixtures/spray6-offset-tool.toml: spray6 with its TCP 60 mm off the
last joint axis, where the wrist pin of planner.redundancy.spin does not apply).

Oracles: the same stroke planned with the spin held at the reference (the NLP with one unknown
less), the forward kinematics of the output against the path, and central differences of the
closed-form IK for the NLP's linear maps of the spin coefficients."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import robots
from benchmarks.cases import seed001_paths, seed002_puma_path
from planner.path import patterns, resample
from planner.path.poses import tcp_poses
from planner.pipeline import PlanOptions, plan, unique_samples
from planner.redundancy import RedundancyOptions
from planner.redundancy.common import branch_solutions, make_continuous
from planner.redundancy.dispatch import resolve
from planner.redundancy.speed import _basis, _step_for, spin_unknown
from planner.redundancy.speed_derivatives import dq_dspin
from planner.redundancy.spin import rotate_about_z, wrist_pin

FIXTURE = Path(__file__).parent / "fixtures" / "spray6-offset-tool.toml"


@pytest.fixture(scope="module")
def offset6():
    return robots.load(FIXTURE)


@pytest.fixture(scope="module")
def circle_plans(offset6):
    """seed 001's circle at twice its speed (q1 jerk-limited): spin held, spin free."""
    path, v = seed001_paths()["s001-circle"]
    out = {}
    for spin in ("reference", "free"):
        opts = PlanOptions(
            speed=2 * v,
            min_speed_ratio=0.05,  # lenient: both plans complete, their speeds compared
            redundancy=RedundancyOptions(method="speed", spin=spin),
        )
        out[spin] = plan(path, offset6, opts)
    return path, out


def test_the_fixture_tool_is_off_the_last_axis(offset6):
    path, _ = seed001_paths()["s001-circle"]
    st = resample(path.strokes[0], 0.005, default_speed=0.3)
    T = tcp_poses(st.points, st.axes)
    assert wrist_pin(offset6, T[0], None) is None  # the spin moves more than the last joint
    assert np.linalg.norm(offset6.tool[:2, 3]) == pytest.approx(0.06)


def test_free_spin_is_at_least_as_fast_as_the_held_one(circle_plans):
    _, p = circle_plans
    held, free = p["reference"], p["free"]
    assert held.feasible and free.feasible
    assert free.report["min_speed_ratio"] >= held.report["min_speed_ratio"]
    # on this case the spin helps: the NLP's step is kept and the stroke is faster
    entry = free.report["strokes"][0]
    assert entry["redundancy_stats"]["speed_stage"] == "refined by the whole-stroke NLP"
    assert free.report["min_speed_ratio"] > held.report["min_speed_ratio"] + 1e-3
    lo, hi = entry["spin_range_deg"]
    assert hi - lo > 1.0  # degrees: the spin moved
    assert held.report["strokes"][0]["spin_range_deg"] == [0.0, 0.0]


def test_free_spin_keeps_the_tcp_and_spray_axis_exact(offset6, circle_plans):
    _, p = circle_plans
    for sp_ in p["free"].strokes:
        keep, _ = unique_samples(sp_.sampled)
        points, axes = sp_.sampled.points[keep], sp_.sampled.axes[keep]
        axes = axes / np.linalg.norm(axes, axis=1, keepdims=True)
        F = offset6.fk(sp_.redundancy.q)  # the output joint path, sample by sample
        assert np.abs(F[:, :3, 3] - points).max() < 1e-9  # m
        angle = np.arctan2(
            np.linalg.norm(np.cross(F[:, :3, 2], axes), axis=1), np.sum(F[:, :3, 2] * axes, axis=1)
        )
        assert angle.max() < 1e-9  # rad
        # and the gun frame turned by the reported spin about the axis
        assert np.abs(rotate_about_z(tcp_poses(points, axes), sp_.spin) - F).max() < 1e-9
        assert np.ptp(sp_.spin) > 0.0


@pytest.mark.parametrize(
    "fixture",
    ["spray6-offset-tool.toml", "puma-rail-offset-tool.toml", "suspended7-offset-tool.toml"],
)
def test_spin_columns_of_the_nlp_agree_with_finite_differences(fixture):
    """The NLP's constraints are the joint path q and its path derivatives q', q'', q''' (times
    powers of sd), linear in the unknowns: their columns for the spin coefficients against
    central differences of the closed-form IK of the turned poses (the rail or arm angle held)."""
    robot = robots.load(Path(__file__).parent / "fixtures" / fixture)
    if robot.redundancy is None:
        path, v = seed001_paths()["s001-circle"]
    elif robot.redundancy == "arm_angle":
        path, v = patterns.circle(), 0.2
    else:
        path, v = seed002_puma_path(), 0.25
    st = resample(path.strokes[0], 0.005, default_speed=v)
    T = tcp_poses(st.points, st.axes)
    opts = RedundancyOptions(method="qp", spin="free")
    base = resolve(robot, T, st.s, st.speed, opts, free_spin=True)
    assert base.feasible and spin_unknown(robot, opts, base)
    rng = np.random.default_rng(12)
    phi0 = 0.2 * np.sin(3 * st.s)  # rad: a turned start, not the reference
    turned = rotate_about_z(T, phi0)
    q0 = make_continuous(robot, branch_solutions(robot, turned, base.r, base.branch))
    best = replace(base, spin=phi0, q=q0)
    basis = _basis(st.s, opts.knot_spacing)
    window = np.arange(20, st.s.size - 20)
    made = _step_for(robot, T, st.s, best, basis, window, v, True)
    step, (lo, hi), (cols, spin_cols), blocks = made
    assert len(blocks) == (1 if robot.redundancy is None else 2) and spin_cols.size
    first = 0 if robot.redundancy is None else cols.size  # the spin's follow the redundancy's
    h = 1e-6  # rad  assumption: central differences good to ~5e-9 relative here (measured)
    for k in rng.choice(spin_cols.size, size=4, replace=False):
        sides = []
        for sign in (1.0, -1.0):
            phi = phi0 + sign * h * basis[:, spin_cols[k]]
            q = branch_solutions(robot, rotate_about_z(T, phi), base.r, base.branch)
            q = q0 + (q - q0 + np.pi) % (2 * np.pi) - np.pi  # the same turn as q0
            d1 = np.gradient(q, st.s, axis=0)
            d2 = np.gradient(d1, st.s, axis=0)
            d3 = np.gradient(d2, st.s, axis=0)
            sides.append([x[lo:hi] for x in (q, d1, d2, d3)])
        fd = [(a - b) / (2 * h) for a, b in zip(*sides)]
        got = [step.Mq[:, :, first + k].T, *(A[:, :, first + k].T for A in step.A)]
        for order, (g, f) in enumerate(zip(got, fd)):
            f = f[step.grid]
            scale = max(1.0, np.abs(f).max())
            assert np.abs(g - f).max() <= 1e-7 * scale, (order, np.abs(g - f).max(), scale)


def test_dq_dspin_of_a_rail_robot_holds_the_rail():
    pr = robots.load(Path(__file__).parent / "fixtures" / "puma-rail-offset-tool.toml")
    q = np.array([[0.3, -0.4, 0.5, 0.2, 0.7, -0.3, 0.25]])
    T = pr.fk(q)
    d = dq_dspin(pr, q, T)
    assert d[0, -1] == 0.0
    h = 1e-6
    for sign in (1.0, -1.0):
        got = pr.fk(q + sign * h * d)
        want = rotate_about_z(T, np.array([sign * h]))
        assert np.abs(got - want).max() < 1e-11

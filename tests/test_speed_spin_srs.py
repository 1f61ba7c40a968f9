"""The spin about the spray axis as an unknown of the ``speed`` method's NLP on an SRS arm (the
arm angle held by dq/dphi) and with a collision scene (the clearance rows' spin columns), on
tests/fixtures/suspended7-offset-tool.toml: suspended7 with its TCP 60 mm off the flange axis and
the spray axis tilted 10 deg, where the wrist pin of planner.redundancy.spin does not apply.

The stroke: pass 7 (index 6) of the bundled shell raster (planner.patterns.shell_raster) at
300 mm/s, on which the qp plan with the reference spin falls to 0.655 of the commanded speed and
the NLP, turning the spin by some 17 deg, raises it (0.717).  (At 200 mm/s the qp plan is slow
over the first 9 mm only, 0.983, and a turn of 1 deg holds the speed: too small a turn for the
clearance tests; the profile test uses that case, whose step changes a window only.)  Oracles: the qp plan
of the same stroke (the speed method never worse), the report's TCP and spray-axis deviation
from the resampled path and the forward kinematics of the joint path, the scene's own distances
after a spin step (the clearance rows' prediction) and of the results (the margin held), and the
collision validation of the timed output (certify)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import robots
from planner.io.scene import scene_from_job
from planner.path import patterns
from planner.path.stroke import SprayPath
from planner.pipeline import PlanOptions, plan, unique_samples
from planner.redundancy import RedundancyOptions
from planner.redundancy.speed import _basis, _clearance_rows, speed_cap
from planner.redundancy.speed_derivatives import dq_dspin
from planner.redundancy.speed_nlp import rows_with_variables
from planner.redundancy.spin import rotate_about_z

ROOT = Path(__file__).resolve().parent.parent
FIXTURE = Path(__file__).parent / "fixtures" / "suspended7-offset-tool.toml"
#: The shell raster's pass whose reference spin is slow on the fixture (found by planning the
#: passes with spin "reference" and "free"). assumption: that pass, at 300 mm/s.
PASS, SPEED = 6, 0.3
#: What the report must show of the TCP and spray axis (the brief's figures): mm, deg.
TCP_MM, AXIS_DEG = 0.01, 0.05
SPIN_UNKNOWN = "free (an unknown of the whole-stroke NLP)"


@pytest.fixture(scope="module")
def offset7():
    return robots.load(FIXTURE)


@pytest.fixture(scope="module")
def stroke_path():
    return SprayPath((patterns.shell_raster().strokes[PASS],), "shell pass")


@pytest.fixture(scope="module")
def obstacles():
    return scene_from_job(ROOT / "planner" / "examples" / "shell_scene.toml")


def _plans(robot, path, obstacles=(), speed=SPEED):
    lenient = PlanOptions(speed=speed, min_speed_ratio=0.05, obstacles=tuple(obstacles))
    return {
        m: plan(path, robot, replace(lenient, redundancy=RedundancyOptions(method=m)))
        for m in ("qp", "speed")
    }


def _exact(robot, p) -> None:
    """The plan's TCP on the resampled path and its spray axis kept (report and FK)."""
    assert p.report["max_tcp_deviation_from_resampled_mm"] <= TCP_MM
    assert p.report["max_axis_deviation_deg"] <= AXIS_DEG
    for sp_ in p.strokes:
        keep, _ = unique_samples(sp_.sampled)
        points, axes = sp_.sampled.points[keep], sp_.sampled.axes[keep]
        axes = axes / np.linalg.norm(axes, axis=1, keepdims=True)
        F = robot.fk(sp_.redundancy.q)
        assert np.abs(F[:, :3, 3] - points).max() <= 1e-3 * TCP_MM  # m
        cos = np.clip(np.sum(F[:, :3, 2] * axes, axis=1), -1.0, 1.0)
        assert np.degrees(np.arccos(cos)).max() <= AXIS_DEG


def _spin_was_an_unknown(p) -> None:
    entry = p.report["strokes"][0]
    stats = entry["redundancy_stats"]
    assert stats["spin"] == SPIN_UNKNOWN
    assert stats["speed_stage"] == "refined by the whole-stroke NLP"
    lo, hi = entry["spin_range_deg"]
    assert hi - lo > 1.0  # degrees: the NLP turned the spin


@pytest.fixture(scope="module")
def free_plans(offset7, stroke_path):
    return _plans(offset7, stroke_path)


def test_the_nlp_turns_the_spin_of_an_srs_arm_and_holds_the_speed(offset7, free_plans):
    qp, sp = free_plans["qp"], free_plans["speed"]
    assert qp.feasible and sp.feasible
    assert qp.report["strokes"][0]["redundancy_stats"]["spin"] == "reference"
    assert np.ptp(qp.report["strokes"][0]["spin_range_deg"]) < 1e-9  # degrees: held
    assert qp.report["min_speed_ratio"] < 1.0 - 1e-3  # the reference spin is slow here
    _spin_was_an_unknown(sp)
    assert sp.report["min_speed_ratio"] >= qp.report["min_speed_ratio"]
    assert sp.report["min_speed_ratio"] > qp.report["min_speed_ratio"] + 1e-3  # the spin helps
    assert sp.report["max_indicator"] <= qp.report["max_indicator"] + 0.02 + 1e-9
    _exact(offset7, sp)
    # the arm angle is the redundancy the NLP moved with the spin: the output joints are the
    # closed form's at the reported arm angle and the turned poses
    sp_ = sp.strokes[0]
    red = sp_.redundancy
    again = offset7.ik_branch(sp_.poses, red.r, red.branch, limits=False)
    wrapped = (again - red.q + np.pi) % (2 * np.pi) - np.pi
    assert np.abs(wrapped).max() < 1e-9


def test_with_the_booth_scene_the_spin_is_an_unknown_and_the_plan_clear(
    offset7, stroke_path, obstacles
):
    # the whole pipeline with planner/examples/shell_scene.toml's booth and shell: the spin is
    # turned as without the scene, and the timed output keeps the margin (certify)
    from planner.collision import validate
    from planner.collision.scene import Scene

    plans = _plans(offset7, stroke_path, obstacles)
    qp, sp = plans["qp"], plans["speed"]
    assert qp.feasible and sp.feasible
    _spin_was_an_unknown(sp)
    assert sp.report["min_speed_ratio"] >= qp.report["min_speed_ratio"]
    _exact(offset7, sp)
    margin = RedundancyOptions().clearance_margin
    scene = Scene(offset7, obstacles)
    d = scene.distances(sp.strokes[0].redundancy.q)[0]
    assert d.min() >= margin
    val = validate(offset7, sp.t, sp.q, scene, margin=margin, qd=sp.qd, qdd=sp.qdd)
    assert val.collision_free and val.lower_bound >= margin


def test_the_clearance_rows_spin_columns_predict_the_distances(offset7, free_plans, obstacles):
    # oracle: the scene's own distances after the spin moves by B z at the held arm angle and
    # branch (the closed-form IK of the turned poses); the rows' prediction d + C z must agree to
    # second order in the step
    from planner.collision.scene import Scene

    sp_ = free_plans["qp"].strokes[0]
    red = sp_.redundancy
    keep = slice(150, 450)
    T, psi, q = sp_.poses[keep], red.r[keep], red.q[keep]
    s = sp_.sampled.s[: sp_.poses.shape[0]][keep]
    opts = RedundancyOptions(clearance_influence=0.3)  # many pairs: gun body, links, booth
    scene = Scene(offset7, obstacles)
    B = _basis(s, opts.knot_spacing)
    P = dq_dspin(offset7, q, T)
    assert np.isfinite(P).all()
    C, low = _clearance_rows(scene, opts, q, [(P, B)])
    rows = scene.distance_rows(q, opts.clearance_influence, opts.clearance_margin)
    assert C.shape == (rows.sample.size, B.shape[1]) and C.shape[0] > 20
    z = 2e-3 * np.random.default_rng(5).standard_normal(B.shape[1])  # rad
    assert np.abs(C @ z).max() > 1e-5  # m: the spin moves the pairs measurably
    errors = []
    for eps in (1.0, 0.5):
        q_new = offset7.ik_branch(rotate_about_z(T, eps * (B @ z)), psi, red.branch)
        q_new += np.round((q - q_new) / (2 * np.pi)) * 2 * np.pi * offset7.revolute
        moved = scene.distance_rows(q_new, 1.0, 0.0)
        true = {(k, p): d for k, p, d in zip(moved.sample, moved.pair, moved.d)}
        pred = rows.d + eps * (C @ z)
        errors.append(max(abs(true[(k, p)] - e) for k, p, e in zip(rows.sample, rows.pair, pred)))
    assert errors[0] < 1e-5  # m, for a spin change of about 2 mrad
    assert errors[1] < 0.35 * errors[0]  # second order: halving the step quarters the error
    # rows of pairs the unknowns do not move are left out of the NLP (CasADi refuses a row
    # without a variable): none of a path whose unknowns move nothing, some here (the column)
    Z, zlow = _clearance_rows(scene, opts, q, [(np.zeros_like(P), B)])
    assert Z.shape == C.shape and rows_with_variables(Z, zlow) is None
    kept = rows_with_variables(C, low)
    assert 0 < kept[0].shape[0] <= C.shape[0]
    assert np.all(np.abs(kept[0]).max(axis=1) > 0.0)


def test_the_spin_s_clearance_columns_hold_the_margin_against_a_box_by_the_gun(offset7, free_plans):
    """A box beside the gun body where the spin step made without a scene brings it within the
    margin: with the box as the scene the NLP still turns the spin, and the true clearance along
    the stroke stays at the margin (the rows' spin columns bind; the oracle: the scene's own
    distances of the result)."""
    from planner.collision.obstacles import box_obstacle
    from planner.collision.scene import Scene
    from planner.redundancy.dispatch import refine

    sp_ = free_plans["qp"].strokes[0]
    red = sp_.redundancy
    keep, _ = unique_samples(sp_.sampled)
    s, speed, T = sp_.sampled.s[keep], sp_.sampled.speed[keep], sp_.poses
    within = tuple((x["s_start_mm"] / 1e3, x["s_end_mm"] / 1e3) for x in sp_.slow_sections)
    opts = RedundancyOptions(method="speed")
    free = refine(offset7, T, s, speed, opts, red, None, within=within)
    assert free.stats["spin"] == SPIN_UNKNOWN and np.ptp(free.spin) > np.radians(1.0)
    # the box: beside the gun body where the free spin moved it most, across the stroke
    probe = Scene(offset7, [box_obstacle([0.05] * 3, [0.0, 0.0, 5.0])])
    gun = [c.name for c in probe.capsules].index("gun")
    A0, B0, _ = probe.segments(red.q)
    A1, B1, _ = probe.segments(free.q)
    mid0, mid1 = 0.5 * (A0[:, gun] + B0[:, gun]), 0.5 * (A1[:, gun] + B1[:, gun])
    k = int(np.argmax(np.linalg.norm(mid1 - mid0, axis=1)))
    tangent = sp_.sampled.points[keep][k + 5] - sp_.sampled.points[keep][k]
    tangent /= np.linalg.norm(tangent)
    away = mid1[k] - mid0[k]
    away -= (away @ tangent) * tangent
    away /= np.linalg.norm(away)
    # assumption: 35 mm from the gun's surface at the QP's spin, a 50 mm cube
    centre = mid0[k] + away * (probe.capsules[gun].radius + 0.035 + 0.025)
    scene = Scene(offset7, [box_obstacle([0.05] * 3, centre.tolist(), name="block")])
    margin = opts.clearance_margin
    assert scene.distances(red.q)[0].min() > margin  # the QP's path is clear
    assert scene.distances(free.q)[0].min() < margin  # the step made blind to the box is not
    held = refine(offset7, T, s, speed, opts, red, scene, within=within)
    assert held.stats["spin"] == SPIN_UNKNOWN
    assert held.stats["speed_stage"] == "refined by the whole-stroke NLP"
    assert np.ptp(held.spin) > np.radians(1.0)  # still turned, less far
    assert scene.distances(held.q)[0].min() >= margin
    assert held.stats["speed_cap_min"] >= speed_cap(s, red.q, offset7, speed).min()
    # the poses are the given ones turned by the spin, reached exactly
    assert np.abs(rotate_about_z(T, held.spin) - held.poses).max() < 1e-12
    assert np.abs(offset7.fk(held.q) - held.poses).max() < 1e-9


def test_the_step_s_clearance_profile_is_the_full_evaluation_s(offset7, stroke_path, obstacles):
    # the speed stage evaluates a step's clearances again only where its joints changed: the
    # profile must be the one a full evaluation gives (the oracle), bit for bit.  At 200 mm/s
    # the pass is slow over its first 9 mm only: the step changes a window, not the stroke
    from planner.collision.scene import Scene
    from planner.redundancy.speed import _clearance

    plans = _plans(offset7, stroke_path, speed=0.2)
    scene = Scene(offset7, obstacles)
    q_base = plans["qp"].strokes[0].redundancy.q
    q_step = plans["speed"].strokes[0].redundancy.q  # the refined path: a window changed
    changed = np.any(q_step != q_base, axis=1)
    assert 0 < changed.sum() < changed.size
    known = _clearance(scene, q_base)
    assert np.array_equal(_clearance(scene, q_step, known, q_base), _clearance(scene, q_step))

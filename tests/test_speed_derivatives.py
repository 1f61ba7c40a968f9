"""Exact dq/dr and dq/dphi (planner.redundancy.speed_derivatives) against the oracle: central
differences of the closed-form IK on the held branch, on seeded random poses of every family
(SRS arm angle; PUMA and OPW arms on a rail; UR-type and OPW arms and an SRS arm at a held arm
angle for the spin), with the spin free (the last joint pinned) and not; the SRS arm angle's
CasADi gradient against central differences of robots.srs.arm_angle."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import robots
from planner.redundancy.arm_angle_gradient import arm_angle_and_gradient
from planner.redundancy.speed_derivatives import (
    dq_dr,
    dq_dr_differences,
    dq_dspin,
    has_dq_dspin,
    has_exact_dq_dr,
    jacobians,
)
from planner.redundancy.spin import pinned_robot, rotate_about_z, wrist_pin
from robots.srs import arm_angle, elbow_wrist_points

#: Samples per robot and the oracle's step.  A central difference D(h) has an error of about
#: h^2 q''' / 6, which D(h) - D(h / 2) estimates (3/4 of D(h)'s error): the exact value must lie
#: within twice that estimate of D(h / 2) plus a rounding allowance of 1e-8 of the derivative's
#: size (1e-16 |q| / h); near a singular position the oracle itself is poor, and says so by its
#: estimate. assumption: h = 1e-5 (rad or m).
SAMPLES = 24
H = 1e-5
ROUNDING = 1e-8


def _random_configurations(robot, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    lo, hi = np.maximum(robot.lower, -np.pi), np.minimum(robot.upper, np.pi)
    return lo + (hi - lo) * rng.uniform(0.15, 0.85, (SAMPLES, robot.dof))


def _agree(exact: np.ndarray, coarse: np.ndarray, fine: np.ndarray) -> None:
    """The exact derivative within the oracle's own error estimate (module constants)."""
    ok = np.isfinite(coarse).all(axis=1) & np.isfinite(fine).all(axis=1)
    assert ok.sum() >= SAMPLES // 2  # most random poses have both sides of the difference
    assert np.isfinite(exact[ok]).all()
    scale = 1.0 + np.abs(fine[ok]).max(axis=1, keepdims=True)
    allowed = 2.0 * np.abs(coarse[ok] - fine[ok]) + ROUNDING * scale
    assert np.all(np.abs(exact[ok] - fine[ok]) <= allowed)
    # and the estimate is small on most poses: the comparison is not vacuous
    assert np.median((allowed / scale).max(axis=1)) < 1e-6


def _spin_differences(robot, T: np.ndarray, branch: int, h: float, r=None) -> np.ndarray:
    """dq/dphi by central differences: the poses turned by +-h about their z axis (the
    redundancy ``r`` held)."""
    n = T.shape[0]
    up = robot.ik_branch(rotate_about_z(T, np.full(n, h)), r, branch, limits=False)
    down = robot.ik_branch(rotate_about_z(T, np.full(n, -h)), r, branch, limits=False)
    return ((up - down + np.pi) % (2 * np.pi) - np.pi) / (2 * h)


@pytest.mark.parametrize("name", ["suspended7", "puma-rail", "rv2fb-rail", "kr6r700"])
@pytest.mark.parametrize("pinned", [False, True])
def test_dq_dr_matches_central_differences(name, pinned):
    robot = robots.load(name)
    assert has_exact_dq_dr(robot)
    q = _random_configurations(robot, 12 + int(pinned))
    T, r, br = robot.fk(q), robot.redundancy_of(q), robot.branch_of(q)
    if pinned:  # the free spin: the last arm joint held, the poses turn about their z axis
        pin = wrist_pin(robot, T[0], float(r[0]))
        assert pin is not None
        robot = pinned_robot(robot, pin)
    exact, coarse, fine = (np.full(q.shape, np.nan) for _ in range(3))
    for b in np.unique(br):
        k = br == b
        qk = robot.ik_branch(T[k], r[k], int(b), limits=False)
        exact[k] = dq_dr(robot, qk, T[k])
        coarse[k] = dq_dr_differences(robot, T[k], r[k], int(b), H)
        fine[k] = dq_dr_differences(robot, T[k], r[k], int(b), H / 2)
    _agree(exact, coarse, fine)
    if pinned:
        assert np.all(exact[np.isfinite(exact).all(axis=1), robot.arm_dof - 1] == 0.0)


@pytest.mark.parametrize("name", ["spray6", "irb2400"])
def test_dq_dspin_matches_central_differences(name):
    robot = robots.load(name)
    q = _random_configurations(robot, 7)
    T, br = robot.fk(q), robot.branch_of(q)
    exact = dq_dspin(robot, q, T)
    coarse, fine = np.full(q.shape, np.nan), np.full(q.shape, np.nan)
    for b in np.unique(br):
        k = br == b
        coarse[k] = _spin_differences(robot, T[k], int(b), H)
        fine[k] = _spin_differences(robot, T[k], int(b), H / 2)
    _agree(exact, coarse, fine)


def test_a_stretched_arm_has_no_arm_angle_derivative():
    # the elbow on the shoulder-wrist line: the arm angle is undefined, so is dq/dpsi
    robot = robots.load("suspended7")
    q = np.zeros((1, robot.dof))
    assert np.isnan(dq_dr(robot, q, robot.fk(q))).all()


@pytest.mark.parametrize("name", ["suspended7", "puma-rail", "rv2fb-rail", "kr6r700", "spray6"])
def test_batched_jacobians_match_pinocchio(name):
    # the oracle: pinocchio's frame Jacobian (Robot.jacobian), sample by sample
    robot = robots.load(name)
    q = _random_configurations(robot, 3)
    J = jacobians(robot, q)
    assert J.shape == (SAMPLES, 6, robot.dof)
    assert np.abs(J - np.stack([robot.jacobian(qk) for qk in q])).max() < 1e-12


OFFSET_SRS = Path(__file__).parent / "fixtures" / "suspended7-offset-tool.toml"


@pytest.mark.parametrize("seed", [7, 8, 9])
def test_dq_dspin_of_an_srs_arm_at_a_held_arm_angle_matches_central_differences(seed):
    # suspended7 with its TCP 60 mm off the flange axis and tilted: the spin moves every joint
    # and the wrist (so the arm angle's reference plane); the oracle is the closed-form IK of the
    # turned poses at the same arm angle, on the held branch
    robot = robots.load(OFFSET_SRS)
    assert has_dq_dspin(robot)
    q = _random_configurations(robot, seed)
    T, psi, br = robot.fk(q), robot.redundancy_of(q), robot.branch_of(q)
    exact = dq_dspin(robot, q, T)
    coarse, fine = np.full(q.shape, np.nan), np.full(q.shape, np.nan)
    for b in np.unique(br):
        k = br == b
        coarse[k] = _spin_differences(robot, T[k], int(b), H, psi[k])
        fine[k] = _spin_differences(robot, T[k], int(b), H / 2, psi[k])
    _agree(exact, coarse, fine)
    ok = np.isfinite(exact).all(axis=1)
    # the defining equations: the TCP stays, the frame turns about its z axis, psi stays
    J = jacobians(robot, q[ok])
    twist = np.einsum("nij,nj->ni", J, exact[ok])
    assert np.abs(twist[:, :3]).max() < 1e-12
    assert np.abs(twist[:, 3:] - T[ok, :3, 2]).max() < 1e-12
    _, grad = arm_angle_and_gradient(robot.arm.geom, q[ok])
    assert np.abs(np.sum(grad * exact[ok, :4], axis=1)).max() < 1e-12
    # and the wrist does move (the reference plane's motion is exercised, not only the elbow's)
    geom = robot.arm.geom
    _, _, w0 = elbow_wrist_points(geom, q[ok] - 1e-6 * exact[ok])
    _, _, w1 = elbow_wrist_points(geom, q[ok] + 1e-6 * exact[ok])
    assert np.median(np.linalg.norm(w1 - w0, axis=1) / 2e-6) > 0.01  # m/rad


def test_arm_angle_gradient_is_the_closed_form_s_and_its_derivative():
    # the CasADi expression against robots.srs.arm_angle (the same value) and its central
    # differences (the derivative), on seeded random configurations away from the fallback
    robot = robots.load("suspended7")
    geom = robot.arm.geom
    q = _random_configurations(robot, 21)
    psi, grad = arm_angle_and_gradient(geom, q)
    ref = arm_angle(geom, q)
    assert np.abs(np.angle(np.exp(1j * (psi - ref)))).max() < 1e-12
    for j in range(4):
        e = np.zeros(robot.dof)
        e[j] = 1.0
        sides = [arm_angle(geom, q + sign * H * e) for sign in (1.0, -1.0)]
        halves = [arm_angle(geom, q + sign * 0.5 * H * e) for sign in (1.0, -1.0)]
        coarse = ((sides[0] - sides[1] + np.pi) % (2 * np.pi) - np.pi) / (2 * H)
        fine = ((halves[0] - halves[1] + np.pi) % (2 * np.pi) - np.pi) / H
        allowed = 2.0 * np.abs(coarse - fine) + ROUNDING * (1.0 + np.abs(fine))
        assert np.all(np.abs(grad[:, j] - fine) <= allowed)
    # joints 5-7 do not enter psi
    moved = q.copy()
    moved[:, 4:] += 0.3
    assert np.array_equal(arm_angle_and_gradient(geom, moved)[1], grad)

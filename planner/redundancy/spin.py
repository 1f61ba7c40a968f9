"""The spin about the spray axis: a redundancy of every robot whose gun is round.

A round gun paints the same whatever the rotation phi of its TCP frame about the spray axis (the
TCP z axis), so the TCP position and spray axis alone are the task and phi is free.  When the
TCP lies on the last arm joint's axis with z along it (every bundled robot's tool, and most spray
guns), turning phi turns the last joint alone, by +-phi, and leaves every other joint where it
is.  The spin is then resolved exactly by pinning that joint: the redundancy methods solve on a
:class:`PinnedWristRobot` whose last arm joint is held at one value (the centre of its range, the
same for every stroke, so no move between strokes turns it), and the spin is what the pin
implies, phi(s) = sigma (c - q_last(s)).  The last joint then never moves while spraying, never
meets its limits, and the other joints are untouched.

``spin`` option (:class:`planner.redundancy.options.RedundancyOptions`):

``"free"``
    round gun: the pin above where the tool allows it; otherwise the spin starts at the
    reference (TCP x held near one world axis, :func:`planner.path.poses.reference_x`) and the
    report says so, and the ``speed`` method's NLP takes it as an unknown (a 6-joint arm alone
    or on a rail, an SRS arm at its arm angle, with or without a collision scene:
    :func:`planner.redundancy.speed.spin_unknown`).
``"fixed"``
    flat-fan gun: TCP x held across the stroke (90 deg from the stroke direction about the spray
    axis, the fan across the stroke).
``"reference"``
    TCP x held near one world axis (:func:`planner.path.poses.reference_x`), as before the spin
    was free; the pipeline falls back to it when a free spin's plan collides (the gun body
    turns with the spin).
a number (rad)
    TCP x held at that angle from the stroke direction about the spray axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from robots.arm import ArmKinematics
from robots.model import Robot

#: Turn used to test whether the spin is the last joint alone, rad. assumption: 0.3 rad, large
#: enough to tell a joint's motion from rounding, far from a wrap of pi.
_PROBE = 0.3
#: Agreement asked of that test, rad or m. assumption: 1e-9 (the closed forms agree to 1e-12).
_SAME = 1e-9
#: Spin modes besides a number (rad).
SPIN_MODES = ("free", "fixed", "reference")
#: Angle of "fixed": TCP x across the stroke. assumption: the fan is held across the stroke, as
#: the coat model's default (planner.coat.gun, fan "across").
FIXED_ANGLE = 0.5 * math.pi


def rotate_about_z(T: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """Poses T (N, 4, 4) turned by phi (N,) rad about their own z axis: T Rz(phi)."""
    c, s = np.cos(phi), np.sin(phi)
    out = np.array(T, dtype=float, copy=True)
    x, y = T[:, :3, 0], T[:, :3, 1]
    out[:, :3, 0] = c[:, None] * x + s[:, None] * y
    out[:, :3, 1] = -s[:, None] * x + c[:, None] * y
    return out


def spin_angle(T: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """The spin (N,) rad of poses T about their z axis from ``reference`` poses, unwrapped."""
    x = T[:, :3, 0]
    phi = np.arctan2(
        np.sum(x * reference[:, :3, 1], axis=1), np.sum(x * reference[:, :3, 0], axis=1)
    )
    return np.unwrap(phi)


class _PinnedArm(ArmKinematics):
    """An arm whose IK holds the last arm joint at ``value`` (rad); everything else delegated."""

    def __init__(self, arm: ArmKinematics, value: float) -> None:
        self._arm = arm
        self.pinned_last = float(value)  # the compiled IK pins it too (robots.ik_compiled)

    def unpinned(self) -> ArmKinematics:
        return self._arm

    def __getattr__(self, name: str):
        return getattr(self._arm, name)

    def fk_flange(self, q: np.ndarray) -> np.ndarray:
        return self._arm.fk_flange(q)

    def ik_flange(self, T, psi, branch=None, *, check: bool = True) -> np.ndarray:
        q = np.array(self._arm.ik_flange(T, psi, branch, check=check), copy=True)
        last = q[..., -1]
        last[~np.isnan(last)] = self.pinned_last
        return q

    def branch_of(self, q: np.ndarray) -> np.ndarray:
        return self._arm.branch_of(q)

    def arm_angle(self, q: np.ndarray) -> np.ndarray:
        return self._arm.arm_angle(q)

    def chain_joints(self):
        return self._arm.chain_joints()

    def indicator_parts(self, q: np.ndarray) -> dict[str, np.ndarray]:
        return self._arm.indicator_parts(q)


@dataclass(frozen=True)
class WristPin:
    """How the spin is the last arm joint: joint index, held value c (rad), and sigma = +-1 with
    q_last(T Rz(phi)) = q_last(T) + sigma phi."""

    joint: int
    value: float
    sigma: float


def wrist_pin(robot: Robot, T: np.ndarray, r: float | None) -> WristPin | None:
    """The pin of the last arm joint, when turning the TCP about its z axis turns that joint
    alone (tested at pose ``T`` (4, 4) on every branch that exists there); else None."""
    j = robot.arm_dof - 1
    if j < 0 or not robot.revolute[j]:
        return None
    probe = rotate_about_z(T[None], np.array([_PROBE]))[0]
    q0 = robot.ik_all(T, r, limits=False)
    q1 = robot.ik_all(probe, r, limits=False)
    good = ~(np.isnan(q0).any(axis=-1) | np.isnan(q1).any(axis=-1))
    if not good.any():
        return None
    d = q1[good] - q0[good]
    others = np.delete(d, j, axis=1)
    if np.abs(others).max() > _SAME:
        return None
    turn = (d[:, j] + math.pi) % (2 * math.pi) - math.pi
    for sigma in (1.0, -1.0):
        if np.allclose(turn, sigma * _PROBE, atol=_SAME):
            lo, hi = robot.lower[j], robot.upper[j]
            return WristPin(j, float(0.5 * (lo + hi)), sigma)
    return None


def pinned_robot(robot: Robot, pin: WristPin) -> Robot:
    """``robot`` with its last arm joint held at ``pin.value`` by the IK (same FK, limits,
    capsules; the kinematic caches of ``robot`` are shared, they do not depend on the IK)."""
    out = replace(robot, arm=_PinnedArm(robot.arm, pin.value))
    for key, value in robot.__dict__.items():
        if key not in out.__dict__:  # cached properties: chain, pinocchio model, inverses
            out.__dict__[key] = value
    return out


def pinned_joint(robot: Robot) -> int | None:
    """The arm joint a :func:`pinned_robot` holds (its last), or None for a robot not pinned."""
    return robot.arm_dof - 1 if isinstance(robot.arm, _PinnedArm) else None


def pinned_spin(
    robot: Robot, T: np.ndarray, r: np.ndarray | None, branch: int, pin: WristPin
) -> np.ndarray:
    """The spin phi (N,) rad that the pin implies along poses T at redundancy r on ``branch``:
    phi = sigma (c - q_last), with q_last the free last joint at spin 0, unwrapped."""
    q = robot.ik_branch(T, r, branch, limits=False)[:, pin.joint]
    good = ~np.isnan(q)
    if not good.any():  # the branch reaches no pose (an infeasible stroke): the poses as given
        return np.zeros(q.size)
    # gaps (a pose unreachable) take the nearest good value: the stroke fails there anyway
    q = np.interp(np.arange(q.size), np.nonzero(good)[0], np.unwrap(q[good]))
    phi = pin.sigma * (pin.value - q)
    return phi - 2 * math.pi * np.round(phi[0] / (2 * math.pi))


def stroke_spin_poses(T: np.ndarray, angle: float) -> np.ndarray:
    """Poses T (N, 4, 4) turned so that TCP x lies ``angle`` rad from the stroke direction about
    the spray axis (the direction from sample to sample; one-sided at the ends)."""
    p = T[:, :3, 3]
    z = T[:, :3, 2]
    if p.shape[0] < 2:
        return np.array(T, copy=True)
    d = np.gradient(p, axis=0)
    d -= np.sum(d * z, axis=1, keepdims=True) * z
    n = np.linalg.norm(d, axis=1)
    ok = n > 1e-12
    if not ok.any():
        return np.array(T, copy=True)
    idx = np.arange(n.size)
    nearest = np.nonzero(ok)[0]
    pick = nearest[np.clip(np.searchsorted(nearest, idx), 0, nearest.size - 1)]
    d = d[pick] / n[pick, None]
    # the direction's angle in each pose's own x-y plane, then turned by `angle`
    theta = np.arctan2(np.sum(d * T[:, :3, 1], axis=1), np.sum(d * T[:, :3, 0], axis=1))
    return rotate_about_z(T, np.unwrap(theta) + angle)


def spin_label(spin) -> str:
    """The spin option as the report shows it."""
    if isinstance(spin, str):
        return spin
    return f"{math.degrees(float(spin)):g} deg from the stroke direction"

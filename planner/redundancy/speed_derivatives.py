"""Exact derivatives of the held branch's joint path by the redundancy and by the spin.

Along a stroke the TCP pose T is given and the IK of the held branch is a function
q(T, r) of the redundancy r (the SRS arm angle psi, or the rail position).  At a configuration
q the implicit function theorem gives dq/dr from the kinematic Jacobian J (6 x dof, world-aligned
at the TCP, :meth:`robots.model.Robot.jacobian`) alone, since the pose does not move:

- rail: J_arm dq_arm + J_rail = 0, so dq_arm/dr = -J_arm^-1 J_rail (and dq_rail/dr = 1);
- SRS arm angle: J dq = 0 (a 7-joint arm, one null direction n), normalised so that the arm
  angle grows by one: dq/dpsi = n / (dpsi/dq . n).  The arm angle is the rotation of the elbow
  E about the shoulder-wrist axis u (seed 000 eqs. 25, 29-31: R_0^3(psi) = R_u(psi) R_0^3(0)),
  and E moves with joints 1-3 only, which turn about lines through the shoulder S, so
  dpsi/dq . n = (u x (E - S)) . ((sum_{i<=3} a_i n_i) x (E - S)) / |u x (E - S)|^2 with a_i the
  joint axes (J's angular rows);
- with the spin free and the last arm joint pinned (:mod:`planner.redundancy.spin`), the pose may
  turn about its own z axis z_tool by the spin phi, and the pinned joint stays: the unknowns are
  the other joints and dphi, in J_free dq_free - [0; z_tool] dphi = -(the redundancy's own column);
- the spin of a 6-joint arm (no redundancy in the arm): J dq = [0; z_tool] dphi, so
  dq/dphi = J^-1 [0; z_tool] (:func:`dq_dspin`);
- the spin of an SRS arm at a held arm angle (a tool off the flange axis, no pin): the wrist
  moves with the spin and the arm angle's reference plane with it, so the elbow's rate above is
  not enough; the exact gradient of psi(q) (``planner.redundancy.arm_angle_gradient``) closes the
  system [J; dpsi/dq] dq = [0; z_tool; 0] (:func:`dq_dspin`).

Where J (or the augmented system) is singular the rows are NaN, as the central differences of the
closed form (:func:`dq_dr_differences`, kept as the oracle of the tests) are where a side has no
solution.
"""

from __future__ import annotations

import numpy as np

from planner.redundancy.common import branch_solutions
from planner.redundancy.options import FD_STEP
from robots.model import Robot

#: Smallest |u x (E - S)| (m) at which the arm angle has a derivative: the elbow on the
#: shoulder-wrist line (arm stretched) leaves psi undefined. assumption: 1e-9 m.
_ELBOW_OFF_AXIS = 1e-9


def dq_dr_differences(
    robot: Robot, T: np.ndarray, r: np.ndarray, branch: int, step: float = FD_STEP
) -> np.ndarray:
    """dq/dr (N, dof) on the held branch by central differences of the closed form, NaN where a
    side is missing (the oracle of :func:`dq_dr`)."""
    qp = branch_solutions(robot, T, r + step, branch, limits=False)
    qm = branch_solutions(robot, T, r - step, branch, limits=False)
    d = qp - qm
    d[:, robot.revolute] = (d[:, robot.revolute] + np.pi) % (2 * np.pi) - np.pi
    return d / (2 * step)


def _pinned(robot: Robot) -> int | None:
    """The arm joint the free spin pins (:func:`planner.redundancy.spin.pinned_robot`), or None."""
    from planner.redundancy.spin import pinned_joint

    return pinned_joint(robot)


def _srs_geometry(robot: Robot):
    """The SRS geometry of a closed-form SRS arm (pinned or not), else None."""
    from robots.families import SRSArm

    arm = robot.arm.unpinned()
    return arm.geom if isinstance(arm, SRSArm) else None


def has_exact_dq_dr(robot: Robot) -> bool:
    """Whether :func:`dq_dr` is exact for this robot: a rail, or a closed-form SRS arm angle."""
    return robot.redundancy == "rail" or _closed_form_arm_angle(robot)


def _closed_form_arm_angle(robot: Robot) -> bool:
    """An arm-angle robot whose arm is a closed-form SRS arm (pinned or not)."""
    return robot.redundancy == "arm_angle" and _srs_geometry(robot) is not None


def jacobians(robot: Robot, q: np.ndarray) -> np.ndarray:
    """TCP Jacobians (N, 6, dof) at configurations q (N, dof), as :meth:`Robot.jacobian` (world
    aligned at the TCP, robot joint order), batched from the chain's joint frames: column j is
    [a_j x (p - o_j); a_j] for a revolute joint and [a_j; 0] for a prismatic one (a URDF arm,
    which brings its own pinocchio model, is taken sample by sample from pinocchio)."""
    q = np.asarray(q, float)
    if hasattr(robot.arm.unpinned(), "pinocchio_model"):
        return np.stack([robot.jacobian(qk) for qk in q]) if q.size else np.zeros((0, 6, robot.dof))
    chain = robot.chain
    frames = chain.joint_frames(q)  # (N, nj + 2, 4, 4)
    p = frames[:, -1, :3, 3]
    J = np.zeros((q.shape[0], 6, robot.dof))
    for k, joint in enumerate(chain.joints):
        a = frames[:, k, :3, :3] @ np.asarray(joint.axis, float)
        if joint.kind == "revolute":
            J[:, :3, joint.q_index] = np.cross(a, p - frames[:, k, :3, 3])
            J[:, 3:, joint.q_index] = a
        else:
            J[:, :3, joint.q_index] = a
    return J


def tcp_speed(robot: Robot, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """TCP speed |J(q)[:3] qd| (m/s) of samples (M, dof), the Jacobians batched
    (:func:`jacobians`: pinocchio's Jacobian to ~1e-15, one pass over the chain instead of one
    pinocchio call per sample)."""
    q, qd = np.asarray(q, float), np.asarray(qd, float)
    if q.shape[0] == 0:
        return np.zeros(0)
    J = jacobians(robot, q)[:, :3, :]
    return np.linalg.norm(np.einsum("kij,kj->ki", J, qd), axis=1)


def dq_dr(robot: Robot, q: np.ndarray, T: np.ndarray) -> np.ndarray:
    """Exact dq/dr (N, dof) at configurations q (N, dof) reaching poses T (N, 4, 4) (module
    notes); NaN rows where q is NaN or the system is singular.

    Raises
    ------
    ValueError
        A robot without a rail or a closed-form SRS arm angle (see :func:`has_exact_dq_dr`).
    """
    if not has_exact_dq_dr(robot):
        raise ValueError(f"no exact dq/dr for robot {robot.name!r} ({robot.redundancy})")
    q = np.asarray(q, float)
    out = np.full(q.shape, np.nan)
    good = np.nonzero(np.isfinite(q).all(axis=1))[0]
    if not good.size:
        return out
    pin = _pinned(robot)
    J = jacobians(robot, q[good])
    A, joints = _free_system(robot, J, T[good], pin)
    if robot.redundancy == "rail":
        out[good] = _rail_columns(robot, J, A, joints)
    else:
        out[good] = _arm_angle_columns(robot, J, A, joints, q[good])
    return out


def _free_system(robot: Robot, J: np.ndarray, T: np.ndarray, pin: int | None):
    """(N, 6, 6 or 7) columns of the unknowns: the arm joints less the pinned one, and with a pin
    the spin (-[0; z_tool]); and the joint indices of the joint columns."""
    joints = [j for j in range(robot.arm_dof) if j != pin]
    cols = [J[:, :, joints]]
    if pin is not None:
        spin = np.zeros((J.shape[0], 6, 1))
        spin[:, 3:, 0] = -T[:, :3, 2]
        cols.append(spin)
    return np.concatenate(cols, axis=2), joints


def _rail_columns(robot: Robot, J: np.ndarray, A: np.ndarray, joints: list[int]) -> np.ndarray:
    """dq/dr of a rail robot: A x = -J_rail (the rail's own derivative is 1); NaN if singular."""
    out = np.zeros((J.shape[0], robot.dof))
    out[:, -1] = 1.0
    cond = np.linalg.cond(A)
    ok = np.isfinite(cond) & (cond < 1e12)  # assumption: beyond 1e12 the solve is noise
    x = np.full((J.shape[0], A.shape[2]), np.nan)
    if ok.any():
        x[ok] = np.linalg.solve(A[ok], -J[ok, :, -1][..., None])[..., 0]
    out[:, joints] = x[:, : len(joints)]
    out[~ok] = np.nan
    return out


def _arm_angle_columns(
    robot: Robot, J: np.ndarray, A: np.ndarray, joints: list[int], q: np.ndarray
) -> np.ndarray:
    """dq/dpsi of an SRS arm: the null direction of A, scaled by the arm angle's rate."""
    from robots.srs import elbow_wrist_points

    n_s = J.shape[0]
    _, sv, vt = np.linalg.svd(A)
    n = vt[:, -1, :]
    dq = np.zeros((n_s, robot.dof))
    dq[:, joints] = n[:, : len(joints)]
    rail = q[:, -1] if robot.rail is not None else None
    R = np.broadcast_to(robot.base_pose(rail)[..., :3, :3], (n_s, 3, 3))
    S, E, W = (
        np.einsum("nij,nj->ni", R, x)
        for x in elbow_wrist_points(_srs_geometry(robot), q[:, : robot.arm_dof])
    )
    u = (W - S) / np.linalg.norm(W - S, axis=1, keepdims=True)
    tangent = np.cross(u, E - S)  # the elbow's velocity per unit psi
    t2 = np.sum(tangent * tangent, axis=1)
    omega = np.einsum("nij,nj->ni", J[:, 3:, :3], dq[:, :3])  # joints 1-3 turn about S
    with np.errstate(divide="ignore", invalid="ignore"):
        rate = np.sum(tangent * np.cross(omega, E - S), axis=1) / t2
        out = dq / rate[:, None]
    # rank below 6 (no unique null direction) or the elbow on the shoulder-wrist line
    bad = (sv[:, -1] < 1e-12 * np.maximum(sv[:, 0], 1e-300)) | (t2 < _ELBOW_OFF_AXIS**2)
    bad |= np.abs(rate) < 1e-12
    out[bad] = np.nan
    return out


def dq_dspin(robot: Robot, q: np.ndarray, T: np.ndarray) -> np.ndarray:
    """Exact dq/dphi (N, dof) of the spin phi about the spray axis at configurations q (N, dof)
    (the TCP stays, the frame turns about its own z axis z_tool, the redundancy held):

    - a 6-joint arm, alone or on a rail (the rail held): J_arm dq_arm = [0; z_tool];
    - a closed-form SRS arm at a held arm angle psi: [J; dpsi/dq] dq = [0; z_tool; 0], with the
      exact gradient of psi (:func:`planner.redundancy.arm_angle_gradient.arm_angle_and_gradient`:
      the wrist moves with the spin of an off-axis tool, and the reference plane with it).

    NaN rows where q is NaN or the system is singular (or psi has no gradient).

    Raises
    ------
    ValueError
        A robot :func:`has_dq_dspin` does not cover.
    """
    if not has_dq_dspin(robot):
        raise ValueError(
            f"dq/dphi needs a 6-joint arm (alone or on a rail) or a closed-form SRS arm, "
            f"not {robot.name!r}"
        )
    q = np.asarray(q, float)
    out = np.full(q.shape, np.nan)
    good = np.nonzero(np.isfinite(q).all(axis=1))[0]
    if not good.size:
        return out
    n_arm = robot.arm_dof
    J = jacobians(robot, q[good])[:, :, :n_arm]
    rhs = np.zeros((good.size, J.shape[1], 1))
    rhs[:, 3:6, 0] = T[good, :3, 2]
    if robot.redundancy == "arm_angle":  # the row dpsi/dq . dq = 0 below J
        from planner.redundancy.arm_angle_gradient import arm_angle_and_gradient

        _, grad = arm_angle_and_gradient(_srs_geometry(robot), q[good])
        row = np.zeros((good.size, 1, n_arm))
        row[:, 0, :4] = grad
        J = np.concatenate([J, row], axis=1)
        rhs = np.concatenate([rhs, np.zeros((good.size, 1, 1))], axis=1)
    with np.errstate(invalid="ignore"):
        cond = np.linalg.cond(np.where(np.isfinite(J), J, 0.0))
    ok = np.isfinite(cond) & (cond < 1e12) & np.isfinite(J).all(axis=(1, 2))
    # assumption: beyond a condition of 1e12 the solve is noise
    if ok.any():
        x = np.zeros((int(ok.sum()), robot.dof))
        x[:, :n_arm] = np.linalg.solve(J[ok], rhs[ok])[..., 0]
        out[good[ok]] = x
    return out


def has_dq_dspin(robot: Robot) -> bool:
    """Whether :func:`dq_dspin` applies: a 6-joint arm, alone or on a rail, or a closed-form SRS
    arm (arm angle held), not pinned (:mod:`planner.redundancy.spin`: there the spin is the
    pinned joint's)."""
    if _pinned(robot) is not None:
        return False
    if robot.arm_dof == 6 and robot.redundancy in (None, "rail"):
        return True
    return _closed_form_arm_angle(robot)

"""Clearance derivatives: dq/dr along an IK branch, and the capsules' motion levers.

In: a robot with redundancy and fixed TCP poses (:func:`clearance_slope`), or a built
:class:`~planner.collision.scene.Scene` (:func:`motion_levers`).  Out: dq/dr (rad or m per unit
of r) for the QP's ``dd/dr`` rows, and configuration-independent lever arms (m per rad/s) for the
motion bound of :func:`planner.collision.certify.validate`.
"""

from __future__ import annotations

import numpy as np

from planner.collision.scene import Scene
from robots.errors import InputError
from robots.model import Robot

__all__ = ["clearance_slope", "motion_levers"]

#: Central-difference step for dq/dr (rad or m); same reasoning as
#: robots.indicators.REDUNDANCY_FD_STEP (truncation O(h^2) vs round-off O(eps/h)).
SLOPE_STEP = 1e-6


def clearance_slope(
    robot: Robot,
    T: np.ndarray,
    r: np.ndarray,
    branch: int | np.ndarray,
    *,
    step: float = SLOPE_STEP,
) -> np.ndarray:
    """dq/dr along one IK branch for fixed TCP poses, by central differences of ``robot.ik_all``.

    The QP varies the redundancy r (arm angle or rail position) with the TCP pose held; the
    clearance changes by ``dd/dr = (dd/dq) (dq/dr)`` (pass the result as ``dq_dr`` to
    :meth:`Scene.distance_rows`).

    Parameters
    ----------
    robot : Robot
        A robot with redundancy.
    T : np.ndarray
        (N, 4, 4) world <- TCP poses.
    r : np.ndarray
        (N,) redundancy values (rad or m).
    branch : int | np.ndarray
        IK branch index (or (N,) indices).
    step : float
        Difference step (rad or m).

    Returns
    -------
    np.ndarray
        (N, dof); NaN rows where the branch does not exist at r - step or r + step.
    """
    if robot.redundancy is None:
        raise InputError(f"robot {robot.name!r} has no redundancy", where="robot")
    T = np.asarray(T, dtype=float)
    if T.ndim == 2:
        T = T[None]
    r = np.broadcast_to(np.asarray(r, dtype=float), T.shape[:1])
    idx = np.arange(T.shape[0])
    br = np.broadcast_to(np.asarray(branch, dtype=int), T.shape[:1])
    if np.any(br < 0) or np.any(br >= robot.n_branches):
        raise InputError(
            f"expected a branch in 0..{robot.n_branches - 1}, found {branch!r}", where="branch"
        )
    if np.ndim(branch) == 0:  # one branch held: solve only it
        qp = robot.ik_branch(T, r + step, int(branch))
        qm = robot.ik_branch(T, r - step, int(branch))
    else:
        qp = robot.ik_all(T, r + step)[idx, br]
        qm = robot.ik_all(T, r - step)[idx, br]
    dq = qp - qm
    rev = robot.revolute
    dq[:, rev] = (dq[:, rev] + np.pi) % (2.0 * np.pi) - np.pi  # why: ik_all wraps the angles
    return dq / (2.0 * step)


def motion_levers(scene: Scene) -> np.ndarray:
    """Configuration-independent lever arms lambda (C, dof) of every capsule, m per (rad/s).

    Any core point p of capsule c moves at most at ``sum_j |qd_j| lambda[c, j]`` (m/s):
    revolute joint j moves p at ``|z_j x (p - o_j)| <= |p - o_j|``, and by the triangle
    inequality along the chain ``|p - o_j| <= sum_{k=j+1..m} |t_k| + max |p - o_m|``, where t_k
    is the translation of joint k's placement (the distance between consecutive joint origins,
    constant for revolute joints; prismatic joints between add their largest travel) and o_m the
    origin of the capsule's chain frame; a prismatic joint moves every point at |qd_j| (lambda = 1).
    """
    robot = scene.robot
    joints = robot.chain.joints
    trans = np.array([np.linalg.norm(j.placement[:3, 3]) for j in joints])
    travel = np.array(
        [
            0.0
            if j.kind == "revolute"
            else max(abs(robot.lower[j.q_index]), abs(robot.upper[j.q_index]))
            for j in joints
        ]
    )
    lev = np.zeros((len(scene.capsules), robot.dof))
    flange_t = np.linalg.norm(robot.chain.flange[:3, 3])
    for ci in range(len(scene.capsules)):
        k = scene._cap_index[ci]
        if k < 0:
            continue
        m = scene._cap_last_joint[ci]
        extra = flange_t if k == robot.chain.dof else 0.0
        # capsule points in the frame of chain joint m (the flange frame sits flange_t beyond it)
        rho = max(np.linalg.norm(scene._cap_p0[ci]), np.linalg.norm(scene._cap_p1[ci])) + extra
        for j in range(m + 1):
            if joints[j].kind == "prismatic":
                lev[ci, joints[j].q_index] = 1.0
            else:
                lev[ci, joints[j].q_index] = float(
                    np.sum(trans[j + 1 : m + 1]) + np.sum(travel[j + 1 : m + 1]) + rho
                )
    return lev

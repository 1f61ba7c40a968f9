"""Indicators of undesirable configurations (seed 002 Sec. 4 and 6.2), vectorised over samples.

Each indicator lies in [0, 1], 1 being the undesirable position:

- J1, joint limits, seed 002 eq. 22 (every joint including the rail): max_i 2|q_i - q_ci| / range_i;
- J2, the wrist point near the base axis (eq. 17 and its SRS / UR analogues);
- J3, the wrist singularity (eq. 18);
- J4, the workspace edge (eq. 19, eq. 23 for the RV-2FB-D);

plus Yoshikawa's manipulability sqrt(det(J J^T)) of the TCP Jacobian (not normalised).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robots.model import Robot

#: Step of the central difference d(indicator)/d(redundancy).  The indicators are smooth in the
#: redundancy away from the switch of the max in J1, so the truncation error is O(h^2) ~ 1e-12 and
#: the round-off O(eps / h) ~ 1e-10: h = 1e-6 (rad or m) balances the two.
REDUNDANCY_FD_STEP = 1e-6


@dataclass(frozen=True)
class Indicators:
    """Indicator values, each (...) in [0, 1] (``per_joint`` (..., dof))."""

    J1: np.ndarray
    J2: np.ndarray
    J3: np.ndarray
    J4: np.ndarray
    per_joint: np.ndarray

    @property
    def stacked(self) -> np.ndarray:
        """(..., 4) array [J1, J2, J3, J4]."""
        return np.stack([self.J1, self.J2, self.J3, self.J4], axis=-1)

    @property
    def largest(self) -> np.ndarray:
        """J = max(J1..J4) (seed 002 Fig. 5, blocks C)."""
        return self.stacked.max(axis=-1)


def joint_limit_terms(robot: Robot, q: np.ndarray) -> np.ndarray:
    """Per-joint terms of seed 002 eq. 22: 2 |q_i - q_ci| / |q_imax - q_imin|, (..., dof).

    A joint with zero range (locked) contributes 0.
    """
    q = np.asarray(q, dtype=float)
    centre = 0.5 * (robot.lower + robot.upper)
    width = robot.upper - robot.lower
    safe = np.where(width > 0, width, 1.0)
    return np.where(width > 0, 2.0 * np.abs(q - centre) / safe, 0.0)


def indicators(robot: Robot, q: np.ndarray) -> Indicators:
    """J1..J4 of configurations q (..., dof) in robot joint order.

    NaN rows (missing IK branches) give NaN indicators.
    """
    q = np.asarray(q, dtype=float)
    missing = np.isnan(q).any(axis=-1)
    if missing.any():  # the family modules reject NaN: evaluate at zeros, then mask
        q = np.where(missing[..., None], 0.0, q)
    per_joint = joint_limit_terms(robot, q)
    parts = robot.arm.indicator_parts(q[..., : robot.arm_dof])
    J1 = per_joint.max(axis=-1)
    if missing.any():
        per_joint = np.where(missing[..., None], np.nan, per_joint)
        J1 = np.where(missing, np.nan, J1)
        parts = {k: np.where(missing, np.nan, v) for k, v in parts.items()}
    return Indicators(J1=J1, J2=parts["J2"], J3=parts["J3"], J4=parts["J4"], per_joint=per_joint)


def manipulability(robot: Robot, q: np.ndarray) -> np.ndarray:
    """Yoshikawa manipulability sqrt(det(J J^T)) of the 6 x dof TCP Jacobian, (...)."""
    q = np.asarray(q, dtype=float)
    J = robot.jacobian(q.reshape(-1, robot.dof))
    w = np.sqrt(np.clip(np.linalg.det(J @ np.swapaxes(J, -1, -2)), 0.0, None))
    return w.reshape(q.shape[:-1])


def branch_indicators(robot: Robot, T: np.ndarray, redundancy: np.ndarray) -> np.ndarray:
    """Largest indicator J of every IK branch at given redundancy values.

    Returns
    -------
    np.ndarray
        (..., n_branches); +inf where a branch does not exist within limits.
    """
    q = robot.ik_all(T, redundancy)
    J = indicators(robot, q).largest
    return np.where(np.isnan(J), np.inf, J)


def indicator_slope(
    robot: Robot,
    T: np.ndarray,
    redundancy: np.ndarray,
    branch: np.ndarray,
    h: float = REDUNDANCY_FD_STEP,
) -> tuple[np.ndarray, np.ndarray]:
    """J1..J4 and their derivatives with respect to the redundancy along one branch.

    Central differences with step ``h`` (see :data:`REDUNDANCY_FD_STEP`).

    Parameters
    ----------
    T : np.ndarray
        (N, 4, 4) world <- TCP poses.
    redundancy : np.ndarray
        (N,) arm angle (rad) or rail position (m).
    branch : np.ndarray
        (N,) branch index per sample.

    Returns
    -------
    values, slopes
        (N, 4) each; NaN where the branch does not exist at r - h, r or r + h.
    """
    r = np.asarray(redundancy, dtype=float)
    idx = np.arange(r.shape[0])
    out = []
    for rr in (r - h, r, r + h):
        q = robot.ik_all(T, rr)[idx, branch]
        out.append(indicators(robot, q).stacked)
    return out[1], (out[2] - out[0]) / (2.0 * h)

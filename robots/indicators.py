"""Indicators of undesirable configurations (seed 002 Sec. 4 and 6.2), vectorised over samples.

Each indicator lies in [0, 1], 1 being the undesirable position, and is one small class in
:data:`INDICATORS` (a new indicator is one class appended there; every consumer, from the QP's
cost to the report and the plots, takes the number and the names from that list):

- J1, joint limits, seed 002 eq. 22 (every joint including the rail): max_i 2|q_i - q_ci| / range_i;
- J2, the wrist point near the base axis (eq. 17 and its SRS / UR analogues);
- J3, the wrist singularity (eq. 18);
- J4, the workspace edge (eq. 19, eq. 23 for the RV-2FB-D);

plus Yoshikawa's manipulability sqrt(det(J J^T)) of the TCP Jacobian (not normalised).
The family-specific J2-J4 come from the arm's ``indicator_parts`` (``robots.families``).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import ClassVar

import numpy as np

from robots.model import Robot

#: Step of the central difference d(indicator)/d(redundancy).  The indicators are smooth in the
#: redundancy away from the switch of the max in J1, so the truncation error is O(h^2) ~ 1e-12 and
#: the round-off O(eps / h) ~ 1e-10: h = 1e-6 (rad or m) balances the two.
REDUNDANCY_FD_STEP = 1e-6


def joint_limit_terms(robot: Robot, q: np.ndarray) -> np.ndarray:
    """Per-joint terms of seed 002 eq. 22: 2 |q_i - q_ci| / |q_imax - q_imin|, (..., dof).

    A joint with zero range (locked) contributes 0.
    """
    q = np.asarray(q, dtype=float)
    centre = 0.5 * (robot.lower + robot.upper)
    width = robot.upper - robot.lower
    safe = np.where(width > 0, width, 1.0)
    return np.where(width > 0, 2.0 * np.abs(q - centre) / safe, 0.0)


@dataclass(frozen=True)
class Configurations:
    """Configurations q (..., dof) of one robot, without NaN rows, and what indicators share.

    The family's ``indicator_parts`` and the per-joint limit terms are evaluated once, on first
    use, for all indicators.
    """

    robot: Robot
    q: np.ndarray

    @cached_property
    def per_joint(self) -> np.ndarray:
        """(..., dof) per-joint terms of seed 002 eq. 22 (:func:`joint_limit_terms`)."""
        return joint_limit_terms(self.robot, self.q)

    @cached_property
    def parts(self) -> dict[str, np.ndarray]:
        """The arm family's indicators by name, each (...) (``ArmKinematics.indicator_parts``)."""
        return self.robot.arm.indicator_parts(self.q[..., : self.robot.arm_dof])


class Indicator:
    """One indicator of undesirable configurations, (...) in [0, 1], 1 = undesirable.

    Attributes
    ----------
    name : str
        Short name (``"J1"``), the key in reports.
    description : str
        What it measures, for plot legends.
    singular : bool
        A singular-position indicator (named in the reason of a joint jump).
    default_threshold : float
        J_th of a robot file without ``[indicators]`` (seed 002 Sec. 6.3).
    """

    name: ClassVar[str]
    description: ClassVar[str]
    singular: ClassVar[bool] = False
    #: seed 002 Sec. 6.3: J_th = 0.8 for J1-J3, 0.7 for J4.
    default_threshold: ClassVar[float] = 0.8

    @property
    def label(self) -> str:
        """Legend label: name and description (``"J1 joint limits"``)."""
        return f"{self.name} {self.description}"

    def of(self, configs: Configurations) -> np.ndarray:
        """Values (...) at configurations without NaN rows."""
        raise NotImplementedError

    def value(self, robot: Robot, q: np.ndarray) -> np.ndarray:
        """Values (...) at configurations q (..., dof) without NaN rows."""
        return self.of(Configurations(robot, np.asarray(q, dtype=float)))

    def terms(self, robot: Robot, q: np.ndarray, values: Indicators) -> np.ndarray:
        """The columns (N, m) this indicator puts into the redundancy QP's residuals.

        ``values`` are the indicators of q (:func:`indicators`); one column, the value itself,
        unless the indicator is a maximum over terms the QP should see one by one.
        """
        return values[self.name][:, None]

    def threshold(self, robot: Robot) -> float:
        """J_th of this indicator for ``robot`` (``Robot.indicator_thresholds``, seed 002 Sec. 6.3)."""
        return float(robot.indicator_thresholds[INDICATOR_NAMES.index(self.name)])


class JointLimits(Indicator):
    """J1, seed 002 eq. 22: the largest per-joint term 2 |q_i - q_ci| / range_i (rail included)."""

    name = "J1"
    description = "joint limits"

    def of(self, configs: Configurations) -> np.ndarray:
        return configs.per_joint.max(axis=-1)

    def terms(self, robot: Robot, q: np.ndarray, values: Indicators) -> np.ndarray:
        """Every joint's term (N, dof), so the QP sees the joints below the maximum too."""
        return joint_limit_terms(robot, q)


class FamilyIndicator(Indicator):
    """An indicator given by the arm family's ``indicator_parts`` under its name."""

    singular = True

    def of(self, configs: Configurations) -> np.ndarray:
        return configs.parts[self.name]


class BaseAxis(FamilyIndicator):
    """J2, the wrist point near the base axis (seed 002 eq. 17 and its SRS / UR analogues)."""

    name = "J2"
    description = "wrist near base axis"


class WristSingularity(FamilyIndicator):
    """J3, the wrist singularity (seed 002 eq. 18)."""

    name = "J3"
    description = "wrist singularity"


class WorkspaceEdge(FamilyIndicator):
    """J4, the workspace edge (seed 002 eq. 19, eq. 23 for the RV-2FB-D)."""

    name = "J4"
    description = "workspace edge"
    default_threshold = 0.7  # seed 002 Sec. 6.3


#: The indicators, in the order of every (..., K) array, report and plot.
INDICATORS: tuple[Indicator, ...] = (JointLimits(), BaseAxis(), WristSingularity(), WorkspaceEdge())
#: Their names (``"J1"``, ...), in the same order.
INDICATOR_NAMES: tuple[str, ...] = tuple(i.name for i in INDICATORS)
#: Their legend labels (``"J1 joint limits"``, ...), in the same order.
INDICATOR_LABELS: tuple[str, ...] = tuple(i.label for i in INDICATORS)


@dataclass(frozen=True)
class Indicators:
    """Indicator values by name (:data:`INDICATORS`), each (...) in [0, 1]; ``per_joint`` (..., dof).

    ``ind.J2`` and ``ind["J2"]`` are the values of one indicator.
    """

    values: dict[str, np.ndarray]
    per_joint: np.ndarray

    def __getattr__(self, name: str) -> np.ndarray:
        values = self.__dict__.get("values")
        if values is not None and name in values:
            return values[name]
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def __getitem__(self, name: str) -> np.ndarray:
        return self.values[name]

    @property
    def names(self) -> tuple[str, ...]:
        """The indicators' names, in the order of :attr:`stacked`."""
        return tuple(self.values)

    @property
    def stacked(self) -> np.ndarray:
        """(..., K) array, one column per indicator of :data:`INDICATORS`."""
        return np.stack(list(self.values.values()), axis=-1)

    @property
    def largest(self) -> np.ndarray:
        """J = the largest indicator (seed 002 Fig. 5, blocks C)."""
        return self.stacked.max(axis=-1)


def indicators(robot: Robot, q: np.ndarray) -> Indicators:
    """Every indicator of :data:`INDICATORS` at configurations q (..., dof) in robot joint order.

    NaN rows (missing IK branches) give NaN indicators.
    """
    q = np.asarray(q, dtype=float)
    missing = np.isnan(q).any(axis=-1)
    if missing.any():  # the family modules reject NaN: evaluate at zeros, then mask
        q = np.where(missing[..., None], 0.0, q)
    configs = Configurations(robot, q)
    values = {ind.name: ind.of(configs) for ind in INDICATORS}
    per_joint = configs.per_joint
    if missing.any():
        per_joint = np.where(missing[..., None], np.nan, per_joint)
        values = {k: np.where(missing, np.nan, v) for k, v in values.items()}
    return Indicators(values=values, per_joint=per_joint)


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
    """Every indicator and its derivative with respect to the redundancy along one branch.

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
        (N, K) each, one column per indicator of :data:`INDICATORS`; NaN where the branch does
        not exist at r - h, r or r + h.
    """
    r = np.asarray(redundancy, dtype=float)
    idx = np.arange(r.shape[0])
    out = []
    for rr in (r - h, r, r + h):
        q = robot.ik_all(T, rr)[idx, branch]
        out.append(indicators(robot, q).stacked)
    return out[1], (out[2] - out[0]) / (2.0 * h)

"""Adapters that give each closed-form kinematic family the one interface ``Robot`` uses.

Each adapter wraps a pure-numpy module (``robots.srs``, ``robots.puma``, ``robots.ur``,
``robots.opw``) and adds
the family's chain (for pinocchio) and its singularity / workspace-edge indicators (seed 002
eqs. 17-19 and 23, and their SRS / UR analogues).  Indicators are in [0, 1], 1 = undesirable;
``indicator_parts`` returns them under the names of their classes in
``robots.indicators.INDICATORS`` (J2, J3, J4).
"""

from __future__ import annotations

from dataclasses import dataclass
from types import ModuleType
from typing import ClassVar

import numpy as np

from robots import opw, puma, srs, ur
from robots.arm import ArmKinematics
from robots.chain import ChainJoint, chain_from_standard_dh
from robots.srs_core import SRS_SPLITS
from robots.transforms import wrap_angle


def _unit_axis(name: str) -> np.ndarray:
    return {
        "x": np.array([1.0, 0.0, 0.0]),
        "y": np.array([0.0, 1.0, 0.0]),
        "z": np.array([0.0, 0.0, 1.0]),
    }[name]


def _revolute_joints(
    placements: list[np.ndarray], axes: list[np.ndarray], flange: np.ndarray
) -> tuple[list[ChainJoint], np.ndarray]:
    """Joints ``q1..qn`` (revolute, in robot joint order) and the flange placement."""
    joints = [
        ChainJoint(f"q{i + 1}", "revolute", np.asarray(P, float), axis, i)
        for i, (P, axis) in enumerate(zip(placements, axes, strict=True))
    ]
    return joints, np.asarray(flange, float)


class _ClosedForm(ArmKinematics):
    """What the adapters share: the family module's ``fk``, ``ik`` and ``branch_of`` on ``geom``.

    A subclass names its module and (for the message of :meth:`arm_angle`) its title in the class
    statement: ``class URArm(_ClosedForm, family=ur, title="a UR-type arm")``.
    """

    #: The pure-numpy module of the family.
    family: ClassVar[ModuleType]
    #: The family's name in the message of :meth:`arm_angle`.
    title: ClassVar[str]
    arm_dof: ClassVar[int] = 6
    n_branches: ClassVar[int] = 8
    internal_redundancy: ClassVar[str | None] = None

    def __init_subclass__(cls, *, family: ModuleType, title: str = "", **kwargs: object) -> None:
        super().__init_subclass__(**kwargs)
        cls.family = family
        cls.title = title

    def fk_flange(self, q: np.ndarray) -> np.ndarray:
        return self.family.fk(self.geom, q)

    def _ik(
        self, T: np.ndarray, psi: np.ndarray | None, branch: int | None, check: bool
    ) -> np.ndarray:
        return self.family.ik(self.geom, T, branch, check=check)

    def branch_of(self, q: np.ndarray) -> np.ndarray:
        return self.family.branch_of(self.geom, q)

    def arm_angle(self, q: np.ndarray) -> np.ndarray:
        raise NotImplementedError(f"{self.title} has no internal redundancy")


@dataclass(frozen=True)
class SRSArm(_ClosedForm, family=srs):
    """Seed 000's SRS arm: standard DH of Table 4, arm-angle IK of eqs. 18-37."""

    arm_dof = 7
    internal_redundancy = "arm_angle"
    singular_splits = SRS_SPLITS  # q1 + q3 at sin q2 = 0, q5 + q7 at sin q6 = 0
    geom: srs.SRSGeometry

    def _ik(
        self, T: np.ndarray, psi: np.ndarray | None, branch: int | None, check: bool
    ) -> np.ndarray:
        return srs.ik(self.geom, T, psi, branch, check=check)

    def branch_of(self, q: np.ndarray) -> np.ndarray:
        return srs.branch_of(q)

    def arm_angle(self, q: np.ndarray) -> np.ndarray:
        return srs.arm_angle(self.geom, q)

    def chain_joints(self) -> tuple[list[ChainJoint], np.ndarray]:
        g = self.geom
        # seed 000 Table 4: alpha, a = 0, d = l_bs, 0, l_se, 0, l_ew, 0, l_wt
        alpha = np.array([-1, 1, -1, 1, -1, 1, 0]) * np.pi / 2
        d = np.array([g.l_bs, 0.0, g.l_se, 0.0, g.l_ew, 0.0, g.l_wt])
        return chain_from_standard_dh(d, np.zeros(7), alpha)

    def indicator_parts(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """SRS analogues of seed 002's J2-J4.

        J2: the shoulder's singular positions, the larger of (a) the wrist point near the joint-1
        axis (the reference plane of the arm angle is undefined there), 1 - rho_w / (l_se + l_ew)
        with rho_w the wrist's distance from that axis, and (b) the elbow on that axis
        (theta2 = 0: theta1 and theta3 turn about one line), 1 - |sin theta2|.
        J3: wrist aligned, 1 - |theta6| / pi (theta6 = 0 couples theta5 and theta7, cf. eq. 18).
        J4: elbow stretched (workspace edge), 1 - |theta4| / pi (cf. eq. 19).
        """
        _, _, wrist = srs.elbow_wrist_points(self.geom, q)
        rho = np.hypot(wrist[..., 0], wrist[..., 1])
        reach = self.geom.l_se + self.geom.l_ew
        shoulder = 1.0 - np.abs(np.sin(q[..., 1]))
        return {
            "J2": np.clip(np.maximum(1.0 - rho / reach, shoulder), 0.0, 1.0),
            "J3": 1.0 - np.abs(wrap_angle(q[..., 5])) / np.pi,
            "J4": 1.0 - np.abs(wrap_angle(q[..., 3])) / np.pi,
        }


@dataclass(frozen=True)
class PumaArm(_ClosedForm, family=puma, title="a PUMA arm"):
    """Seed 002's PUMA-type arm (eqs. 2-15; RV-2FB-D with eqs. 20-21)."""

    singular_splits = ((3, 4, 5, 1.0),)  # q4 + q6 at sin q5 = 0 (the IK falls back to q4 = 0)
    geom: puma.PumaGeometry
    q3_min: float = -np.pi

    def chain_joints(self) -> tuple[list[ChainJoint], np.ndarray]:
        entries = puma.chain(self.geom)  # 6 joints (placement, axis name), then the end frame
        return _revolute_joints(
            [P for P, _ in entries[:6]], [_unit_axis(a) for _, a in entries[:6]], entries[6][0]
        )

    def indicator_parts(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """Seed 002 eq. 17 (J2), eq. 18 (J3), eq. 19 or, with a two-segment forearm, eq. 23 (J4)."""
        g = self.geom
        R = puma.wrist_point(g, puma.fk(g, q))
        J2 = 1.0 - np.hypot(R[..., 0], R[..., 1]) / (g.L2 + g.L3)  # eq. 17 (L3 by eq. 20)
        J3 = 1.0 - np.abs(wrap_angle(q[..., 4])) / np.pi  # eq. 18
        if g.d23 > 0.0:
            # eq. 23: the workspace edge is q3 = -theta; q3 > -theta is past it (clipped to 1).
            J4 = 1.0 - (q[..., 2] + g.theta) / (self.q3_min + g.theta)
        else:
            J4 = 1.0 - np.abs(wrap_angle(q[..., 2])) / np.pi  # eq. 19
        return {"J2": np.clip(J2, 0.0, 1.0), "J3": J3, "J4": np.clip(J4, 0.0, 1.0)}


@dataclass(frozen=True)
class URArm(_ClosedForm, family=ur, title="a UR-type arm"):
    """Seed 001's 6-DoF spraying robot: modified DH of Table 4, UR-type closed form."""

    geom: ur.URGeometry

    def chain_joints(self) -> tuple[list[ChainJoint], np.ndarray]:
        entries = ur.chain(self.geom)  # 6 joint placements (rotation about local z), then flange
        return _revolute_joints(entries[:6], [np.array([0.0, 0.0, 1.0])] * 6, entries[6])

    def indicator_parts(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """UR-type analogues of seed 002's J2-J4.

        J2: shoulder singularity - the wrist point p05 = p - d6 z6 on the plane through the
        joint-1 axis normal to the joint-2 axis, where the two theta1 branches merge:
        1 - |r| / (|a2| + |a3|), r = +-sqrt(rho^2 - d4^2) and rho its distance from the axis.
        J3: wrist singularity, 1 - |theta5| / pi (cf. seed 002 eq. 18).
        J4: elbow stretched (workspace edge), 1 - |theta3| / pi (cf. eq. 19).
        """
        g = self.geom
        T = ur.fk(g, q)
        p05 = T[..., :3, 3] - g.d6 * T[..., :3, 2]
        r = np.sqrt(np.clip(p05[..., 0] ** 2 + p05[..., 1] ** 2 - g.d4**2, 0.0, None))
        J2 = 1.0 - r / (abs(g.a2) + abs(g.a3))
        return {
            "J2": np.clip(J2, 0.0, 1.0),
            "J3": 1.0 - np.abs(wrap_angle(q[..., 4])) / np.pi,
            "J4": 1.0 - np.abs(wrap_angle(q[..., 2])) / np.pi,
        }


@dataclass(frozen=True)
class OPWArm(_ClosedForm, family=opw, title="an OPW arm"):
    """An ortho-parallel arm with a spherical wrist (Brandstötter et al. 2014; ``robots.opw``)."""

    singular_splits = ((3, 4, 5, 1.0),)  # q4 + q6 at sin q5 = 0 (the IK falls back to q4 = 0)
    geom: opw.OPWGeometry

    def chain_joints(self) -> tuple[list[ChainJoint], np.ndarray]:
        places, axes, flange = opw.chain(self.geom)
        return _revolute_joints(places, [_unit_axis(a) for a in axes], flange)

    def indicator_parts(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """OPW analogues of seed 002's J2-J4 (eqs. 17-19).

        J2: shoulder singularity, the wrist centre on the joint-1 axis where the two theta1
        branches merge: 1 - m / (|a1| + c2 + k), m = sqrt(Cx^2 + Cy^2 - b^2) the wrist centre's
        distance from that axis in the arm plane (cf. eq. 17).
        J3: wrist singularity, 1 - |theta5| / pi (cf. eq. 18).
        J4: elbow stretched (workspace edge), 1 - |theta3 + psi3| / pi, psi3 = atan2(a2, c3): the
        upper arm and the elbow-to-wrist line aligned (cf. eq. 19).
        """
        g = self.geom
        C = opw.wrist_centre(g, opw.fk(g, q))
        m = np.sqrt(np.clip(C[..., 0] ** 2 + C[..., 1] ** 2 - g.b**2, 0.0, None))
        J2 = 1.0 - m / (abs(g.a1) + g.c2 + g.k)
        return {
            "J2": np.clip(J2, 0.0, 1.0),
            "J3": 1.0 - np.abs(wrap_angle(q[..., 4])) / np.pi,
            "J4": 1.0 - np.abs(wrap_angle(q[..., 2] + g.psi3)) / np.pi,
        }

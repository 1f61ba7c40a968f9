"""A serial chain as data: joint placements and axes, generic FK, and its pinocchio model.

The closed-form families (SRS, PUMA, UR) each describe their geometry as a :class:`Chain`; the
pinocchio model used for Jacobians, dynamics and frame placements is built from that one chain,
so closed-form FK, the generic product below and pinocchio must agree (and the tests check it).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from robots.transforms import homogeneous, rodrigues

#: Names of the frames sprayplan adds to every pinocchio model (unlikely to clash with a URDF's).
FLANGE_FRAME = "sprayplan_flange"
TCP_FRAME = "sprayplan_tcp"


@dataclass(frozen=True)
class LinkInertia:
    """Rigid-body inertia of the body that moves with one joint, in that joint's frame.

    Attributes
    ----------
    mass : float
        kg.
    com : np.ndarray
        Centre of mass (3,), m, in the joint frame.
    inertia : np.ndarray
        Rotational inertia about the centre of mass (3, 3), kg m^2, joint-frame axes.
    """

    mass: float
    com: np.ndarray
    inertia: np.ndarray


@dataclass(frozen=True)
class ChainJoint:
    """One joint of a serial chain.

    Attributes
    ----------
    name : str
        Joint name.
    kind : str
        ``"revolute"`` (rad) or ``"prismatic"`` (m).
    placement : np.ndarray
        (4, 4) pose of this joint's frame in the previous joint's (moving) frame at zero joint
        value; for the first joint, in the world frame.
    axis : np.ndarray
        (3,) unit axis of motion in this joint's frame.
    q_index : int
        Position of this joint's value in the robot's joint order (q1..qN, rail last).
    """

    name: str
    kind: str
    placement: np.ndarray
    axis: np.ndarray
    q_index: int


@dataclass(frozen=True)
class Chain:
    """A serial chain ending at the flange, plus the tool (flange <- TCP).

    Attributes
    ----------
    joints : tuple[ChainJoint, ...]
        In kinematic order (base to tip); for rail robots the rail comes first.
    flange : np.ndarray
        (4, 4) flange pose in the last joint's frame.
    tool : np.ndarray
        (4, 4) TCP pose in the flange frame.
    inertias : tuple[LinkInertia | None, ...]
        One entry per joint (kinematic order) or empty when unknown.
    """

    joints: tuple[ChainJoint, ...]
    flange: np.ndarray
    tool: np.ndarray = field(default_factory=lambda: np.eye(4))
    inertias: tuple[LinkInertia | None, ...] = ()

    @property
    def dof(self) -> int:
        return len(self.joints)

    def joint_frames(self, q: np.ndarray) -> np.ndarray:
        """World poses of every joint frame (after its motion), then flange and TCP.

        Parameters
        ----------
        q : np.ndarray
            (..., dof) joint values in the robot's joint order (rad, m).

        Returns
        -------
        np.ndarray
            (..., dof + 2, 4, 4).
        """
        q = np.asarray(q, dtype=float)
        out = np.empty(q.shape[:-1] + (self.dof + 2, 4, 4))
        T = np.broadcast_to(np.eye(4), q.shape[:-1] + (4, 4))
        for k, joint in enumerate(self.joints):
            value = q[..., joint.q_index]
            if joint.kind == "revolute":
                motion = homogeneous(rodrigues(joint.axis, value))
            else:
                motion = homogeneous(None, value[..., None] * joint.axis)
            T = T @ joint.placement @ motion
            out[..., k, :, :] = T
        T = T @ self.flange
        out[..., self.dof, :, :] = T
        out[..., self.dof + 1, :, :] = T @ self.tool
        return out

    def fk(self, q: np.ndarray) -> np.ndarray:
        """World <- TCP (..., 4, 4) by the generic product of placements and joint motions."""
        return self.joint_frames(q)[..., -1, :, :]

    def pinocchio_model(self):
        """Build a pinocchio ``Model`` with frames :data:`FLANGE_FRAME` and :data:`TCP_FRAME`.

        Joint order in pinocchio is the kinematic order; use :meth:`to_pinocchio` and
        :meth:`from_pinocchio` to reorder configuration vectors.
        """
        import pinocchio as pin

        model = pin.Model()
        parent = 0
        for k, joint in enumerate(self.joints):
            axis = np.asarray(joint.axis, dtype=float)
            if joint.kind == "revolute":
                jm = pin.JointModelRevoluteUnaligned(axis)
            else:
                jm = pin.JointModelPrismaticUnaligned(axis)
            placement = pin.SE3(joint.placement[:3, :3].copy(), joint.placement[:3, 3].copy())
            parent = model.addJoint(parent, jm, placement, joint.name)
            inertia = self.inertias[k] if k < len(self.inertias) else None
            if inertia is not None:
                model.appendBodyToJoint(
                    parent,
                    pin.Inertia(
                        float(inertia.mass),
                        np.asarray(inertia.com, float),
                        np.asarray(inertia.inertia, float),
                    ),
                    pin.SE3.Identity(),
                )
        flange = pin.SE3(self.flange[:3, :3].copy(), self.flange[:3, 3].copy())
        fid = model.addFrame(pin.Frame(FLANGE_FRAME, parent, 0, flange, pin.FrameType.OP_FRAME))
        T_tcp = self.flange @ self.tool
        tcp = pin.SE3(T_tcp[:3, :3].copy(), T_tcp[:3, 3].copy())
        model.addFrame(pin.Frame(TCP_FRAME, parent, fid, tcp, pin.FrameType.OP_FRAME))
        return model

    @cached_property
    def kinematic_order(self) -> np.ndarray:
        """Robot joint index of each pinocchio joint (kinematic order)."""
        return np.array([j.q_index for j in self.joints], dtype=int)

    @cached_property
    def _identity_order(self) -> bool:
        return bool(np.all(self.kinematic_order == np.arange(self.dof)))

    def to_pinocchio(self, q: np.ndarray) -> np.ndarray:
        """Reorder (..., dof) from robot order to pinocchio (kinematic) order (a copy)."""
        q = np.asarray(q, dtype=float)
        return q.copy() if self._identity_order else q[..., self.kinematic_order]

    def from_pinocchio(self, qp: np.ndarray) -> np.ndarray:
        """Reorder (..., dof) from pinocchio (kinematic) order to robot order (a copy)."""
        qp = np.asarray(qp, dtype=float)
        if self._identity_order:
            return qp.copy()
        out = np.empty_like(qp)
        out[..., self.kinematic_order] = qp
        return out


def dh_standard(theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    """Standard DH transform (seed 000 eq. 3): Rz(theta) Tz(d) Tx(a) Rx(alpha)."""
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def chain_from_standard_dh(
    d: np.ndarray,
    a: np.ndarray,
    alpha: np.ndarray,
    offsets: np.ndarray | None = None,
    names: list[str] | None = None,
    first_q_index: int = 0,
) -> tuple[list[ChainJoint], np.ndarray]:
    """Joints of a standard-DH chain (revolute about local z) and the flange placement.

    Joint i moves by Rz(q_i + offset_i) in frame i-1; the fixed part Tz(d) Tx(a) Rx(alpha) of row i
    becomes the placement of joint i+1 (and of the flange after the last row).

    Returns
    -------
    joints, flange
        ``joints`` with placements relative to the previous joint frame (the first joint's
        placement is the identity: prepend the mount yourself), and the (4, 4) flange placement.
    """
    n = len(d)
    offsets = np.zeros(n) if offsets is None else np.asarray(offsets, dtype=float)
    names = names or [f"q{i + 1}" for i in range(n)]
    joints: list[ChainJoint] = []
    placement = np.eye(4)
    z = np.array([0.0, 0.0, 1.0])
    for i in range(n):
        # The offset rotates the joint frame before the joint motion.
        joints.append(
            ChainJoint(
                names[i],
                "revolute",
                placement @ dh_standard(offsets[i], 0, 0, 0),
                z,
                first_q_index + i,
            )
        )
        placement = dh_standard(0.0, d[i], a[i], alpha[i])
    return joints, placement

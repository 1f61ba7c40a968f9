"""The one ``Robot`` model every part of sprayplan uses.

A robot is an arm of one kinematic family (closed-form SRS, PUMA or UR-type, or a URDF arm
solved numerically), a mount (world <- DH base), a tool (flange <- TCP), optionally a linear rail
that carries the mount, joint limits, collision capsules, inertias, and the identified per-axis
plant where a seed gives one.  Joint order in every array: the arm joints q1..qn, then the rail.
SI units throughout: m, rad, s.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from robots.arm import ArmKinematics
from robots.arrays import float_array
from robots.branches import check_branch
from robots.chain import TCP_FRAME, Chain, ChainJoint, LinkInertia
from robots.errors import InputError
from robots.joint_convention import JointConvention
from robots.srs_core import split_within_limits
from robots.transforms import check_pose, homogeneous, inverse

#: ``robots.ik_compiled``, imported on the first IK call (it imports numba).
_ik_compiled = None


@dataclass(frozen=True)
class Rail:
    """A linear axis carrying the robot's mount (seed 002: q7 along world x).

    Attributes
    ----------
    axis : np.ndarray
        (3,) unit direction in the world frame.
    lower, upper : float
        Travel (m).
    velocity, acceleration, jerk : float
        Symmetric limits (m/s, m/s^2, m/s^3).
    home : float
        Value used by the ``fixed`` baseline (m); seed 002 compares against q7 = 0.
    relay_speed : float
        Constant speed of the relay scheme of seed 002 Fig. 5 (m/s).
    """

    axis: np.ndarray
    lower: float
    upper: float
    velocity: float
    acceleration: float
    jerk: float
    home: float = 0.0
    relay_speed: float = 0.0

    def transform(self, value: np.ndarray) -> np.ndarray:
        """World <- rail carriage (..., 4, 4) at rail position ``value`` (m)."""
        value = np.asarray(value, dtype=float)
        return homogeneous(None, value[..., None] * self.axis)


@dataclass(frozen=True)
class Capsule:
    """A collision capsule moving with one chain frame.

    Attributes
    ----------
    frame : int
        0 = the DH base (carried by the rail on rail robots), k = the frame of arm joint k after
        its motion (1-based), ``arm_dof + 1`` = the flange.
    p0, p1 : np.ndarray
        (3,) segment end points in that frame (m).
    radius : float
        m.
    name : str
        Label used in collision reports.
    """

    frame: int
    p0: np.ndarray
    p1: np.ndarray
    radius: float
    name: str = ""


@dataclass(frozen=True)
class AxisPlant:
    """Identified per-axis plant y'' + a2 y' + a1 y = b u (seed 000 eq. 41), one entry per joint."""

    a1: np.ndarray
    a2: np.ndarray
    b: np.ndarray


@dataclass(frozen=True)
class Robot:
    """A robot: arm family, mount, tool, optional rail, limits, capsules and inertias.

    Attributes
    ----------
    name : str
        Bundled name or file stem.
    kind : str
        ``"srs"``, ``"puma"``, ``"ur"`` or ``"urdf"``.
    arm : ArmKinematics
        The family's closed-form (or numerical) kinematics.
    joint_names : tuple[str, ...]
        Robot joint order: arm joints, then the rail.
    lower, upper : np.ndarray
        Position limits (dof,), rad or m.
    velocity_limit, acceleration_limit, jerk_limit : np.ndarray
        Symmetric limits (dof,), rad/s (m/s), rad/s^2, rad/s^3.
    torque_limit : np.ndarray | None
        Symmetric actuator torque (force) limits (dof,), N m (N), if known.
    mount : np.ndarray
        (4, 4) world <- DH base (on the rail carriage for rail robots).
    tool : np.ndarray
        (4, 4) flange <- TCP.
    rail : Rail | None
        The linear base axis, if any.
    capsules : tuple[Capsule, ...]
        Collision capsules.
    inertias : tuple[LinkInertia | None, ...]
        Per joint in kinematic order (rail first), or empty.
    armature : np.ndarray | None
        Reflected rotor inertia per joint (kinematic order), kg m^2 (kg).
    axis_plant : AxisPlant | None
        Seed 000 Table 6 style identified plant, if given.
    indicator_thresholds : np.ndarray
        (K,) J_th, one per indicator of ``robots.indicators.INDICATORS`` (seed 002 Sec. 6.3:
        0.8, 0.8, 0.8, 0.7 for J1..J4).
    redundancy_home : float
        Default value of the redundancy for the ``fixed`` baseline (rad or m).
    collision_exclude : tuple[tuple[str, str], ...]
        Pairs of capsule (or capsule and obstacle) names that can never touch, listed once in the
        robot file (adjacent links) and skipped by every collision query.
    source : str
        Where the description came from (file path), for messages.
    convention : JointConvention | None
        The controller's per-joint signs and offsets (``robots.joint_convention``); every array
        here is in the family's convention, files and commands convert at the edges.  ``None``:
        the family's own (:attr:`joint_convention` gives the identity then).
    solver : str
        How the IK is solved, for the user: ``"closed form (srs)"``, or for a URDF arm whether a
        closed form was found in it (and proven) or it is solved numerically, and why.
    defaulted_keys : tuple[str, ...]
        Keys of the robot file that were missing and took the loader's defaults (e.g.
        ``"velocity"``), for the plausibility warnings (``planner.io.plausibility``).
    """

    name: str
    kind: str
    arm: ArmKinematics
    joint_names: tuple[str, ...]
    joint_kinds: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    velocity_limit: np.ndarray
    acceleration_limit: np.ndarray
    jerk_limit: np.ndarray
    torque_limit: np.ndarray | None = None
    mount: np.ndarray = field(default_factory=lambda: np.eye(4))
    tool: np.ndarray = field(default_factory=lambda: np.eye(4))
    rail: Rail | None = None
    capsules: tuple[Capsule, ...] = ()
    inertias: tuple[LinkInertia | None, ...] = ()
    armature: np.ndarray | None = None
    axis_plant: AxisPlant | None = None
    indicator_thresholds: np.ndarray = field(
        default_factory=lambda: np.array([0.8, 0.8, 0.8, 0.7])
    )  # seed 002 Sec. 6.3
    redundancy_home: float | None = None
    collision_exclude: tuple[tuple[str, str], ...] = ()
    source: str = ""
    convention: JointConvention | None = None
    solver: str = ""
    defaulted_keys: tuple[str, ...] = ()

    # ------------------------------------------------------------------ structure
    @property
    def dof(self) -> int:
        """Number of joints including the rail."""
        return len(self.joint_names)

    @cached_property
    def joint_convention(self) -> JointConvention:
        """The controller's joint convention (identity when the robot file gives none)."""
        return self.convention or JointConvention.identity(self.dof)

    @property
    def arm_dof(self) -> int:
        return self.arm.arm_dof

    @property
    def n_branches(self) -> int:
        return self.arm.n_branches

    @property
    def redundancy(self) -> str | None:
        """``"arm_angle"`` (SRS), ``"rail"`` (rail robots) or ``None``."""
        if self.rail is not None:
            return "rail"
        return self.arm.internal_redundancy

    @property
    def redundancy_range(self) -> tuple[float, float] | None:
        """Range of the redundancy parameter (rad or m), ``None`` without redundancy."""
        if self.rail is not None:
            return (self.rail.lower, self.rail.upper)
        if self.arm.internal_redundancy == "arm_angle":
            return (-np.pi, np.pi)
        return None

    @cached_property
    def revolute(self) -> np.ndarray:
        """Boolean mask (dof,) of revolute joints."""
        return np.array([k == "revolute" for k in self.joint_kinds])

    @cached_property
    def chain(self) -> Chain:
        """The full chain (rail, mount, arm, flange, tool) used for pinocchio and generic FK."""
        arm_joints, flange = self.arm.chain_joints()
        joints: list[ChainJoint] = []
        if self.rail is not None:
            joints.append(
                ChainJoint(
                    self.joint_names[-1],
                    "prismatic",
                    np.eye(4),
                    np.asarray(self.rail.axis, float),
                    self.dof - 1,
                )
            )
        first = arm_joints[0]
        arm_joints = [
            ChainJoint(
                first.name, first.kind, self.mount @ first.placement, first.axis, first.q_index
            )
        ] + list(arm_joints[1:])
        joints.extend(arm_joints)
        return Chain(tuple(joints), flange, self.tool, self.inertias)

    @cached_property
    def model(self):
        """pinocchio ``Model`` (kinematic joint order; see :meth:`to_pinocchio`)."""
        if hasattr(self.arm, "pinocchio_model"):  # URDF arms bring their own model
            model = self.arm.pinocchio_model(self.tool, self.mount)
        else:
            model = self.chain.pinocchio_model()
        if self.armature is not None:
            model.armature = np.asarray(self.armature, dtype=float).copy()
        model.velocityLimit = self.to_pinocchio(self.velocity_limit).copy()
        model.lowerPositionLimit = self.to_pinocchio(self.lower).copy()
        model.upperPositionLimit = self.to_pinocchio(self.upper).copy()
        if self.torque_limit is not None:
            model.effortLimit = self.to_pinocchio(self.torque_limit).copy()
        return model

    def to_pinocchio(self, q: np.ndarray) -> np.ndarray:
        """Robot joint order -> pinocchio order (..., dof)."""
        if hasattr(self.arm, "pinocchio_model"):
            return np.asarray(q, dtype=float)
        return self.chain.to_pinocchio(q)

    def from_pinocchio(self, qp: np.ndarray) -> np.ndarray:
        """pinocchio order -> robot joint order (..., dof)."""
        if hasattr(self.arm, "pinocchio_model"):
            return np.asarray(qp, dtype=float)
        return self.chain.from_pinocchio(qp)

    # ------------------------------------------------------------------ kinematics
    def check_q(self, q: np.ndarray, name: str = "q") -> np.ndarray:
        """Validate joint arrays (..., dof): real numbers (not strings, not complex), finite."""
        _require_real(q, name)
        q = float_array(q, f"expected a numeric (..., {self.dof}) array", where=name)
        if q.ndim < 1 or q.shape[-1] != self.dof:
            raise InputError(
                f"expected shape (..., {self.dof}) for robot {self.name!r}, found {q.shape}",
                where=name,
            )
        if not np.all(np.isfinite(q)):
            raise InputError("expected finite joint values, found NaN or Inf", where=name)
        return q

    def base_pose(self, q_or_rail: np.ndarray | float | None = None) -> np.ndarray:
        """World <- DH base (..., 4, 4) for a rail value (m); the mount for robots without rail."""
        if self.rail is None:
            return self.mount
        return self.rail.transform(0.0 if q_or_rail is None else q_or_rail) @ self.mount

    def fk(self, q: np.ndarray) -> np.ndarray:
        """World <- TCP pose (..., 4, 4) of joint values (..., dof) (rad; rail m)."""
        q = self.check_q(q)
        T = self.arm.fk_flange(q[..., : self.arm_dof]) @ self.tool
        if self.rail is not None:
            return self.base_pose(q[..., -1]) @ T
        return self.mount @ T

    def fk_flange_world(self, q: np.ndarray) -> np.ndarray:
        """World <- flange pose (..., 4, 4)."""
        q = self.check_q(q)
        T = self.arm.fk_flange(q[..., : self.arm_dof])
        if self.rail is not None:
            return self.base_pose(q[..., -1]) @ T
        return self.mount @ T

    @cached_property
    def _tool_inv(self) -> np.ndarray:
        return inverse(self.tool)

    @cached_property
    def _mount_inv(self) -> np.ndarray:
        return inverse(self.mount)

    def _target_in_base(self, T: np.ndarray, rail_value: np.ndarray | None) -> np.ndarray:
        """Base <- flange targets for world <- TCP poses at the given rail value."""
        T_flange = T @ self._tool_inv
        if self.rail is None:
            return self._mount_inv @ T_flange
        return self._mount_inv @ inverse(self.rail.transform(rail_value)) @ T_flange

    def _check_redundancy(self, T: np.ndarray, redundancy) -> np.ndarray | None:
        if self.redundancy is None:
            if redundancy is not None:
                raise InputError(
                    f"robot {self.name!r} has no redundancy; pass None", where="redundancy"
                )
            return None
        if redundancy is None:
            raise InputError(
                f"robot {self.name!r} needs a redundancy value "
                f"({self.redundancy}: {'rad' if self.rail is None else 'm'})",
                where="redundancy",
            )
        _require_real(redundancy, "redundancy")
        r = float_array(redundancy, "expected a number or array", where="redundancy")
        if not np.all(np.isfinite(r)):
            raise InputError("expected a finite value, found NaN or Inf", where="redundancy")
        try:
            np.broadcast_shapes(r.shape, T.shape[:-2])
        except ValueError as exc:
            raise InputError(
                f"shape {r.shape} does not broadcast with poses {T.shape[:-2]}", where="redundancy"
            ) from exc
        return r

    def ik_all(self, T: np.ndarray, redundancy=None, *, limits: bool = True) -> np.ndarray:
        """Every IK branch at a redundancy value, limits applied, in the fixed branch order.

        Parameters
        ----------
        T : np.ndarray
            World <- TCP poses (..., 4, 4), m.
        redundancy : float | np.ndarray | None
            Arm angle psi (rad) for SRS arms, rail position (m) for rail robots, ``None`` for a
            robot without redundancy; broadcast with the leading axes of ``T``.

        Returns
        -------
        np.ndarray
            (..., n_branches, dof); a row is NaN where the branch does not exist or leaves the
            joint limits (with ``limits=False``: every solution, angles wrapped to (-pi, pi]).
            The rail value is copied into the last column of rail robots.
        """
        return self._solve(T, redundancy, None, limits)

    def ik_branch(
        self, T: np.ndarray, redundancy=None, branch: int = 0, *, limits: bool = True
    ) -> np.ndarray:
        """The IK of one branch held along a path: row ``branch`` of :meth:`ik_all`, solved alone.

        A path follower keeps its configuration, so it needs one branch per sample, not all of
        them; the closed-form families then solve only that one (same values, less work).

        Parameters
        ----------
        T : np.ndarray
            World <- TCP poses (..., 4, 4), m.
        redundancy : float | np.ndarray | None
            As in :meth:`ik_all` (arm angle rad, rail m, or ``None``).
        branch : int
            Branch index ``0 .. n_branches - 1`` (see :meth:`branch_of`).

        Returns
        -------
        np.ndarray
            (..., dof); NaN where the branch does not exist or leaves the joint limits.
        """
        return self._solve(T, redundancy, check_branch(branch, self.n_branches), limits)

    @property
    def _compiled(self) -> np.ndarray | None:
        """The constants of ``robots.ik_compiled`` for this robot, or None (no kernel, or the
        kernels not loaded yet: :func:`_load_compiled`).

        Keyed on the arm object: a robot copied with another arm (e.g. the planner's pinned
        wrist, which also copies cached properties) never runs the original arm's kernel.
        """
        mod = _ik_compiled or _load_compiled(0.0)
        if mod is None:
            return None
        cached = self.__dict__.get("_ik_pack")
        if cached is None or cached[0] is not self.arm:
            cached = (self.arm, mod.pack(self) if _has_kernel(self.arm) else None)
            self.__dict__["_ik_pack"] = cached  # frozen dataclass: as cached_property does
        return cached[1]

    def _compiled_after(self, cost_s: float) -> np.ndarray | None:
        """:attr:`_compiled`, after counting ``cost_s`` (s) of reference IK work for this arm."""
        if _ik_compiled is None and _has_kernel(self.arm):
            _load_compiled(cost_s)
        return self._compiled

    def _solve(self, T: np.ndarray, redundancy, branch: int | None, limits: bool) -> np.ndarray:
        """:meth:`ik_all` (``branch=None``) or :meth:`ik_branch`: the compiled kernels where they
        apply (same values as :meth:`_solve_reference`, checked by ``tests/test_ik_compiled.py``),
        else the reference."""
        P = self._compiled_after(_REF_SINGLE_S + _REF_POSE_S * max(np.size(T) // 16 - 1, 0))
        if P is not None:
            q = _ik_compiled.solve(P, T, redundancy, branch, limits)
            if q is not None:
                return q
        return self._solve_reference(T, redundancy, branch, limits)

    def _solve_reference(
        self, T: np.ndarray, redundancy, branch: int | None, limits: bool
    ) -> np.ndarray:
        """The numpy reference of :meth:`_solve`: the family's closed form on base targets."""
        _require_real(T, "T")
        T = check_pose(T, "T")
        r = self._check_redundancy(T, redundancy)
        if self.rail is not None:
            rb = np.broadcast_to(r, T.shape[:-2])
            q_arm = self.arm.ik_flange(
                self._target_in_base(T, rb), None, branch, check=False
            )  # T checked above
            rail = np.broadcast_to(
                np.asarray(rb, dtype=float).reshape(rb.shape + (1,) * (q_arm.ndim - rb.ndim)),
                q_arm.shape[:-1] + (1,),
            )
            q = np.concatenate([q_arm, rail], axis=-1)
        else:
            q = self.arm.ik_flange(
                self._target_in_base(T, None), r, branch, check=False
            )  # T checked above
        if not limits:
            return q
        if self.arm.singular_splits:
            n = self.arm_dof
            q[..., :n] = split_within_limits(
                q[..., :n], self.lower[:n], self.upper[:n], self.arm.singular_splits
            )
        return self.apply_limits(q)

    def ik(self, T: np.ndarray, redundancy=None) -> np.ndarray:
        """IK solutions within limits.

        For one pose ``(4, 4)`` returns ``(k, dof)`` with every solution (k may be 0), in branch
        order.  For batched poses ``(..., 4, 4)`` returns ``(..., n_branches, dof)`` with NaN rows
        for missing branches (see :meth:`ik_all`).
        """
        P = self._compiled_after(_REF_SINGLE_S)
        if P is not None:  # one float64 pose: the compiled kernel, no temporaries
            q = _ik_compiled.single(P, T, redundancy)
            if q is not None:
                return q
        if np.ndim(T) == 2 and redundancy is not None and np.size(redundancy) != 1:
            raise InputError(
                f"expected one redundancy value for one pose, found {np.size(redundancy)} "
                "(use ik_all with a batch of poses)",
                where="redundancy",
            )
        q = self.ik_all(T, redundancy)
        if q.ndim == 2:
            return q[~np.isnan(q).any(axis=-1)]
        return q

    def apply_limits(self, q: np.ndarray) -> np.ndarray:
        """Shift revolute angles by 2 pi into the limits where that fits; NaN rows outside.

        Only the values outside the limits are shifted, checked and clipped (a value inside
        needs none of it): the full array is read a few times, not once per step."""
        q = np.array(q, dtype=float, copy=True)
        lo, hi = self.lower, self.upper
        nan = np.isnan(q)
        any_nan = nan.any(axis=-1)
        if any_nan.any():  # missing branches: placeholders, so the comparisons below stay quiet
            np.copyto(q, self._limit_bands[0], where=nan)
        flat = q.reshape(-1)  # a view: q is a fresh contiguous copy
        at = np.flatnonzero((q < lo) | (q > hi))
        if at.size:
            joint = at % q.shape[-1]
            v, lo_j, hi_j = flat[at], lo[joint], hi[joint]
            turn = self.revolute[joint]
            for shift in (2.0 * np.pi, -2.0 * np.pi):  # +2 pi first, then -2 pi where still out
                out = (v < lo_j) | (v > hi_j)
                shifted = v + shift
                v = np.where(out & turn & (shifted >= lo_j) & (shifted <= hi_j), shifted, v)
            _, lo_tol, hi_tol = self._limit_bands
            outside = (v < lo_tol[joint]) | (v > hi_tol[joint])
            flat[at] = np.clip(v, lo_j, hi_j)
            bad = np.array(any_nan).reshape(-1)  # a copy, one flag per row (one for one row)
            bad[at[outside] // q.shape[-1]] = True
            bad = bad.reshape(np.shape(any_nan))
        else:
            bad = any_nan
        q[bad] = np.nan
        return q

    @cached_property
    def _limit_bands(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Mid-range (a NaN placeholder) and the limits widened by 1e-12 (rad or m), once."""
        return 0.5 * (self.lower + self.upper), self.lower - 1e-12, self.upper + 1e-12

    def within_limits(self, q: np.ndarray, tol: float = 0.0) -> np.ndarray:
        """Boolean (...) whether every joint lies within its position limits (+ tol)."""
        q = np.asarray(q, dtype=float)
        return ((q >= self.lower - tol) & (q <= self.upper + tol)).all(axis=-1)

    def psi_intervals(self, T: np.ndarray, branch: int) -> list[tuple[float, float]]:
        """Feasible arm-angle intervals (rad) of one world <- TCP pose on one branch (SRS arms).

        The sub-intervals of [-pi, pi] where the branch exists and every joint lies within its
        limits (seed 000 arm-angle parameterisation; boundaries bisected to 1e-9 rad).
        """
        if self.arm.internal_redundancy != "arm_angle":
            raise InputError(f"robot {self.name!r} has no arm angle", where="psi_intervals")
        from robots import srs

        T = check_pose(T, "T")
        if T.shape != (4, 4):
            raise InputError(f"expected one pose (4, 4), found {T.shape}", where="T")
        return srs.psi_intervals(
            self.arm.geom,
            self._target_in_base(T, None),
            self.lower[: self.arm_dof],
            self.upper[: self.arm_dof],
            int(branch),
        )

    def branch_of(self, q: np.ndarray) -> np.ndarray:
        """Branch index (...) of configurations (..., dof)."""
        q = self.check_q(q)
        return self.arm.branch_of(q[..., : self.arm_dof])

    def redundancy_of(self, q: np.ndarray) -> np.ndarray | None:
        """Arm angle (rad, SRS) or rail position (m) of configurations; ``None`` otherwise."""
        q = self.check_q(q)
        if self.rail is not None:
            return q[..., -1].copy()
        if self.arm.internal_redundancy == "arm_angle":
            return self.arm.arm_angle(q[..., : self.arm_dof])
        return None

    # ------------------------------------------------------------------ differential
    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """TCP Jacobian (6, dof) in the world-aligned frame at the TCP, robot joint order.

        Rows: linear velocity (m/s) then angular velocity (rad/s).
        """
        import pinocchio as pin

        q = self.check_q(q)
        if q.ndim != 1:
            return np.stack([self.jacobian(qi) for qi in q.reshape(-1, self.dof)]).reshape(
                q.shape[:-1] + (6, self.dof)
            )
        model, data = self.model, self._data
        qp = self.to_pinocchio(q)
        fid = model.getFrameId(TCP_FRAME)
        J = pin.computeFrameJacobian(model, data, qp, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        if hasattr(self.arm, "pinocchio_model"):
            from robots.urdf import mount_jacobian

            J = mount_jacobian(J, self.mount)
        return self.from_pinocchio(J)

    @cached_property
    def _data(self):
        return self.model.createData()

    def __repr__(self) -> str:  # short: the arrays would flood a traceback
        return f"Robot(name={self.name!r}, kind={self.kind!r}, dof={self.dof})"


def _ik_switched_off() -> bool:
    """``SPRAYPLAN_IK=numpy``: the numpy reference IK only (``robots.ik_compiled`` unused)."""
    return os.environ.get("SPRAYPLAN_IK", "").strip().lower() == "numpy"


#: Reference IK work (s) after which the compiled kernels are loaded although numba is not
#: imported yet.  assumption: about what loading them costs (numba's import and the kernel cache,
#: 0.6-1 s CPU measured with ``benchmarks.bench_ik``), so that a process spends at most about
#: twice the better of the two choices (the rent-or-buy rule); a short command (``ik``, a small
#: plan) stays on the numpy path, a long one switches.  With numba imported they load at once.
COMPILE_AFTER_S = 1.0
#: Estimated reference costs (s): one call (``Robot.ik``, or a batch's first pose), each further
#: pose of a batch (measured on this machine class with ``benchmarks.bench_ik``: 230-350 us and
#: 3-9 us).  assumption: rounded down.
_REF_SINGLE_S = 250e-6
_REF_POSE_S = 3e-6
_ref_spent_s = 0.0


def _has_kernel(arm: ArmKinematics) -> bool:
    """Whether the arm's family has a compiled kernel (SRS, UR, OPW; not subclasses), itself or
    under a pinned last joint (:attr:`robots.arm.ArmKinematics.pinned_last`)."""
    from robots.families import OPWArm, SRSArm, URArm

    base = arm.unpinned()
    return type(base) in (SRSArm, URArm, OPWArm)


def _load_compiled(cost_s: float):
    """``robots.ik_compiled`` once it is worth loading (numba already imported, or
    :data:`COMPILE_AFTER_S` of reference work done), else None; ``cost_s`` is counted first."""
    global _ik_compiled, _ref_spent_s
    if _ik_compiled is not None:
        return _ik_compiled
    if _ik_switched_off():
        return None
    _ref_spent_s += cost_s
    if "numba" not in sys.modules and _ref_spent_s < COMPILE_AFTER_S:
        return None
    from robots import ik_compiled

    _ik_compiled = ik_compiled
    return _ik_compiled


def _require_real(value: object, where: str) -> None:
    """InputError unless ``value`` holds real numbers: no strings (numpy would parse ``"0"``), no
    complex numbers (numpy would drop the imaginary part), no booleans."""
    try:
        kind = np.asarray(value).dtype.kind
    except (TypeError, ValueError):  # ragged nesting: float_array names it
        return
    if kind not in "iuf":
        found = {"U": "text", "S": "bytes", "c": "complex numbers", "b": "booleans"}.get(
            kind, f"{type(value).__name__} values"
        )
        raise InputError(f"expected real numbers, found {found}", where=where)

"""What the verification reads from the robot model: limits, friction, inertia, gravity, axes.

In: a ``Robot`` and its joint reference (rad, rail m), robot joint order.  Out: per-joint torque
limits (N m, rail N), the assumed friction, samples of the joint-space inertia along the
reference and their mean diagonal (kg m^2, rail kg), the gravity torque, and the per-axis model
``(a1, a2, b)`` of seed 000 eq. 41 (the robot's ``axis_plant`` or an equivalent decoupled axis).
"""

from __future__ import annotations

from typing import Final

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from robots.errors import InputError
from robots.model import Robot

FloatArray = NDArray[np.float64]

# assumption: viscous friction per joint = 0.01 s/rad times its torque limit (N m s/rad), Coulomb
# friction = 0.02 times its torque limit (N m); zero when the robot gives no limit.
VISCOUS_PER_TORQUE: Final[float] = 0.01
COULOMB_PER_TORQUE: Final[float] = 0.02
COULOMB_VELOCITY: Final[float] = 0.02  # assumption: tanh smoothing of Coulomb friction, rad/s
INERTIA_SAMPLES: Final[int] = 50  # samples of M(q) along the reference for the mean joint inertia


def torque_limit(robot: Robot) -> FloatArray:
    """Per-joint torque (force) limit in robot order, ``inf`` where unknown."""
    if robot.torque_limit is None:
        return np.full(robot.dof, np.inf)
    lim = np.asarray(robot.torque_limit, dtype=float)
    return np.where(np.isfinite(lim) & (lim > 0.0), lim, np.inf)


def friction(robot: Robot) -> tuple[FloatArray, FloatArray]:
    """Assumed viscous [N m s/rad] and Coulomb [N m] friction per joint, robot order."""
    lim = torque_limit(robot)
    known = np.isfinite(lim)
    viscous = np.where(known, VISCOUS_PER_TORQUE * np.where(known, lim, 0.0), 0.0)  # assumption
    coulomb = np.where(known, COULOMB_PER_TORQUE * np.where(known, lim, 0.0), 0.0)  # assumption
    return viscous, coulomb


class JointInertia:
    """``q -> M(q) diag(scale)``: the joint-space inertia (with armature), robot order.

    One pinocchio ``crba`` per call on a data object of its own (for a controller's hot loop).
    The compiled closed loop (:mod:`planner.sim.controllers.closed_loop_compiled`) recognises this
    class and evaluates the same matrix with its own CRBA.

    Parameters
    ----------
    robot
        The robot whose ``model`` (armature included) is used.
    scale
        Optional per-column factor (``M(q) * scale``, robot order), e.g. a velocity loop's ``J``
        per unit inertia; ``None``: ``M(q)`` itself.
    """

    def __init__(self, robot: Robot, scale: FloatArray | None = None) -> None:
        self.robot = robot
        self.model = robot.model
        self._data = self.model.createData()
        self.to_pin = np.asarray(robot.to_pinocchio(np.arange(robot.dof, dtype=float)), dtype=int)
        self._order = np.argsort(self.to_pin)  # robot index -> pinocchio index
        self.identity = bool(np.all(self._order == np.arange(robot.dof)))
        self._lower = np.tril_indices(robot.dof, -1)
        self._upper = (self._lower[1], self._lower[0])
        self.scale = None if scale is None else np.asarray(scale, dtype=float)

    def scaled(self, scale: FloatArray) -> JointInertia:
        """The same arm's ``q -> M(q) * scale`` (columns scaled)."""
        return JointInertia(self.robot, scale)

    def unscaled(self, q: FloatArray) -> FloatArray:
        """``M(q)`` [kg m^2; kg on a rail] at ``q`` (robot order)."""
        mp = np.array(pin.crba(self.model, self._data, q if self.identity else q[self.to_pin]))
        mp[self._lower] = mp[self._upper]  # crba fills the upper triangle only
        return mp if self.identity else mp[np.ix_(self._order, self._order)]

    def __call__(self, q: FloatArray) -> FloatArray:
        """``M(q) * scale`` at ``q`` (robot order)."""
        mp = self.unscaled(q)
        return mp if self.scale is None else mp * self.scale


def inertia_function(robot: Robot) -> JointInertia:
    """``q -> M(q)``: the joint-space inertia (with armature) at one configuration, robot order."""
    return JointInertia(robot)


def inertia_samples(robot: Robot, q: FloatArray) -> FloatArray:
    """Joint-space inertia (with armature) at up to INERTIA_SAMPLES samples of ``q``, robot order.

    Returns shape ``(S, dof, dof)``.
    """
    idx = np.unique(np.linspace(0, q.shape[0] - 1, min(INERTIA_SAMPLES, q.shape[0])).astype(int))
    inertia = inertia_function(robot)
    mr = np.stack([inertia(qi) for qi in np.asarray(q, dtype=float)[idx]])
    diag = np.diagonal(mr, axis1=-2, axis2=-1)
    if not np.all(np.isfinite(mr)) or np.any(diag <= 0.0):
        raise InputError(_inertia_message(robot, diag), source=robot.source, where="inertia")
    return mr


def _inertia_message(robot: Robot, diag: FloatArray) -> str:
    """What a simulation lacks when a joint moves no inertia: per joint, in the file's terms."""
    low = np.where(np.isfinite(diag), diag, np.nan).min(axis=0)
    unit = ["kg m^2" if kind == "revolute" else "kg" for kind in robot.joint_kinds]
    bad = [
        f"{name} {v:.3g} {u}"
        for name, v, u in zip(robot.joint_names, low, unit)
        if not (np.isfinite(v) and v > 0.0)
    ]
    if not np.any(low > 0.0):
        found = "no link masses at all (no [[inertia]] tables, nor a URDF's <inertial>)"
    else:
        found = f"none on {', '.join(bad)}"
    return (
        f"expected a positive joint-space inertia on every joint to simulate (the robot file's "
        f"[[inertia]] tables with mass, and armature; docs/robot-toml.md), found {found}"
    )


def mean_inertia(mats: FloatArray) -> FloatArray:
    """Mean diagonal of inertia samples ``(S, dof, dof)`` (kg m^2, kg on a rail)."""
    return np.diagonal(mats, axis1=-2, axis2=-1).mean(axis=0)


def gravity(robot: Robot, q0: FloatArray) -> FloatArray:
    """Gravity torque at ``q0`` (robot order), N m (N on the rail)."""
    model = robot.model
    data = model.createData()
    return robot.from_pinocchio(
        np.array(pin.computeGeneralizedGravity(model, data, robot.to_pinocchio(q0)))
    )


def equivalent_axis(robot: Robot, m: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Axis model ``y'' + (Fv/m) y' = u/m`` per joint (a1, a2, b) for inertias ``m``, ``u`` in N m / N."""
    viscous, _ = friction(robot)
    return np.zeros(robot.dof), viscous / m, 1.0 / m


def axis_model(
    robot: Robot, q: FloatArray
) -> tuple[tuple[FloatArray, FloatArray, FloatArray], str]:
    """``(a1, a2, b)`` of eq. 41 per joint and where they came from."""
    ap = robot.axis_plant
    if ap is None:
        m = mean_inertia(inertia_samples(robot, q))
        return equivalent_axis(
            robot, m
        ), "equivalent axis from the rigid model (no axis_plant in the robot file)"
    params = []
    for name in ("a1", "a2", "b"):
        arr = np.asarray(getattr(ap, name), dtype=float)
        if arr.shape != (robot.dof,) or not np.all(np.isfinite(arr)):
            raise InputError(
                f"expected {robot.dof} finite values, found shape {arr.shape}",
                source=robot.source,
                where=f"axis_plant.{name}",
            )
        params.append(arr)
    if np.any(params[2] == 0.0):
        raise InputError("expected non-zero input gains", source=robot.source, where="axis_plant.b")
    return (params[0], params[1], params[2]), "robot axis_plant (seed 000 Table 6)"

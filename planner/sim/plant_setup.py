"""Plant set-up of the verification run: the plant, and what the controllers are designed from.

In: the ``Robot``, the reference joints on the control grid (rad, rail m), the control period
[s], the controller's name and the encoder resolution.  Out: a :class:`PlantSetup` -- the plant
in robot joint order, the per-axis model, the nominal joint inertias, the linearised plant, the
holding input and limits, and the assumptions it rests on.  :data:`PLANTS` maps the user-facing
names ``"axis"`` and ``"rigid"`` to the set-up functions.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Final

import numpy as np
from numpy.typing import NDArray

from planner.sim.controllers import Plant
from planner.sim.plants import AxisPlant, RigidBodyPlant, RobotOrderPlant
from planner.sim.rates import rigid_integrator
from planner.sim.robot_model import (
    COULOMB_PER_TORQUE,
    COULOMB_VELOCITY,
    VISCOUS_PER_TORQUE,
    axis_model,
    equivalent_axis,
    friction,
    gravity,
    inertia_function,
    inertia_samples,
    mean_inertia,
    torque_limit,
)
from robots.model import Robot

FloatArray = NDArray[np.float64]
AxisModel = tuple[FloatArray, FloatArray, FloatArray]


@dataclass(frozen=True)
class PlantSetup:
    """The plant of a verification run and the quantities the controllers are built from.

    Attributes
    ----------
    kind
        ``"axis"`` or ``"rigid"``.
    plant
        The plant, robot joint order.
    model_axis
        ``(a1, a2, b)`` of eq. 41 per joint, the model MDC and the axis-plant PID are designed on.
    nominal
        Nominal inertia per joint for the dual loop's ``J`` (mean diagonal of ``M(q)`` along the
        reference; ``1 / |b|`` on the axis plant), kg m^2 (rail kg) or eq. 41 units.
    linearised
        ``(B, A1, D)`` of the linearised plant ``q'' = -A1 q - D q' + B u`` at reference samples:
        ``B`` and ``D`` ``(S, n, n)``, ``A1`` ``(n,)``.
    u_hold
        Input holding the plant at rest at the first reference sample (plant units).
    u_limit
        Command limit per joint (the rigid plant's torque limits) or ``None``.
    axis_source
        Where the per-axis model came from (the metrics' ``axis_model``).
    assumptions
        The assumptions of this set-up, in words.
    inertia_at
        ``q -> M(q)`` in robot order (rigid plant; ``None`` on the axis plant), for a dual loop
        whose velocity loop is scaled by the arm's inertia (:mod:`planner.sim.dual_loop_design`).
    """

    kind: str
    plant: Plant
    model_axis: AxisModel
    nominal: FloatArray
    linearised: tuple[FloatArray, FloatArray, FloatArray]
    u_hold: FloatArray
    u_limit: FloatArray | None
    axis_source: str
    assumptions: tuple[str, ...]
    inertia_at: Callable[[FloatArray], FloatArray] | None = None


def setup_axis_plant(
    robot: Robot, q_ref: FloatArray, h: float, controller: str, counts_per_rev: int | None
) -> PlantSetup:
    """The decoupled per-axis plant of seed 000 eq. 41 (the robot's or an equivalent one)."""
    (a1, a2, b), axis_source = axis_model(robot, q_ref)
    plant = AxisPlant(a1, a2, b, counts_per_rev=counts_per_rev)
    assumptions = []
    if robot.axis_plant is None:
        assumptions.append(
            "axis plant: equivalent decoupled axis y'' + (Fv/m) y' = u/m from the rigid model "
            "(gravity and coupling left out)"
        )
    return PlantSetup(
        kind="axis",
        plant=plant,
        model_axis=(a1, a2, b),
        nominal=1.0 / np.abs(b),  # input per unit acceleration: the axis plant's "inertia"
        linearised=(np.diag(b)[None], a1, np.diag(a2)[None]),
        u_hold=a1 * q_ref[0] / b,
        u_limit=None,
        axis_source=axis_source,
        assumptions=tuple(assumptions),
    )


def setup_rigid_plant(
    robot: Robot, q_ref: FloatArray, h: float, controller: str, counts_per_rev: int | None
) -> PlantSetup:
    """The coupled rigid-body plant with the assumed friction, the robot's torque limits."""
    lim = torque_limit(robot)
    viscous, coulomb = friction(robot)
    integrator, substeps = rigid_integrator(h)
    rigid = RigidBodyPlant(
        robot.model,  # carries robot.armature and the model's gravity
        viscous=robot.to_pinocchio(viscous),
        coulomb=robot.to_pinocchio(coulomb),
        coulomb_velocity=COULOMB_VELOCITY,
        torque_limit=robot.to_pinocchio(lim),
        integrator=integrator,
        substeps=substeps,
        counts_per_rev=counts_per_rev,
    )
    mats = inertia_samples(robot, q_ref)
    inv_m = np.linalg.inv(mats)
    return PlantSetup(
        kind="rigid",
        # pinocchio order = robot order (no rail): the plant itself, one wrapper call less per step
        plant=rigid if RobotOrderPlant.is_identity(robot) else RobotOrderPlant(rigid, robot),
        model_axis=equivalent_axis(robot, mean_inertia(mats)),  # MDC is refused on this plant
        nominal=mean_inertia(mats),
        linearised=(
            inv_m,
            np.zeros(robot.dof),
            inv_m * viscous[None, None, :],
        ),  # M^-1, A1 = 0, M^-1 Fv
        u_hold=np.clip(gravity(robot, q_ref[0]), -lim, lim),
        u_limit=lim,
        axis_source="none (the rigid plant takes the dual loop or pid)",
        assumptions=(
            f"rigid plant: viscous {VISCOUS_PER_TORQUE} s/rad and Coulomb {COULOMB_PER_TORQUE} "
            f"x torque limit, tanh {COULOMB_VELOCITY} rad/s",
        ),
        inertia_at=inertia_function(robot),
    )


#: Plant set-up by user-facing name: ``(robot, q_ref, h, controller, counts_per_rev) -> PlantSetup``.
PLANTS: Final[dict[str, Callable[[Robot, FloatArray, float, str, int | None], PlantSetup]]] = {
    "axis": setup_axis_plant,
    "rigid": setup_rigid_plant,
}

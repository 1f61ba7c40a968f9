"""A rigid-body plant seen in the robot's joint order instead of pinocchio's.

In: a :class:`~planner.sim.plants.RigidBodyPlant` and the ``Robot`` it was built from.  Out: the
same plant interface with every joint vector (rad, rail m; N m, rail N) in robot order.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner.sim.plants.disturbance import Disturbance
from planner.sim.plants.interface import Plant
from planner.sim.plants.rigid import RigidBodyPlant
from robots.model import Robot

FloatArray = NDArray[np.float64]


class RobotOrderPlant(Plant):
    """A :class:`~planner.sim.plants.RigidBodyPlant` seen in robot joint order (rail last).

    pinocchio orders the joints kinematically (rail first); the controllers' per-joint gains
    (seed 001 Table 1 by joint index) and the references use the robot order.
    """

    def __init__(self, plant: RigidBodyPlant, robot: Robot) -> None:
        self.plant = plant
        # q_pin = q_robot[to_pin] and q_robot = q_pin[from_pin] (index arrays: cheap in the hot loop)
        to_pin = np.asarray(robot.to_pinocchio(np.arange(robot.dof, dtype=float)), dtype=int)
        self._identity = bool(np.all(to_pin == np.arange(robot.dof)))
        self._to_pin = to_pin
        self._from_pin = np.argsort(to_pin)

    @staticmethod
    def is_identity(robot: Robot) -> bool:
        """Whether the robot's joint order is pinocchio's (then no wrapper is needed)."""
        to_pin = np.asarray(robot.to_pinocchio(np.arange(robot.dof, dtype=float)), dtype=int)
        return bool(np.all(to_pin == np.arange(robot.dof)))

    def _to(self, x: ArrayLike) -> FloatArray:
        xx = np.asarray(x, dtype=float)
        return xx if self._identity else xx[..., self._to_pin]

    def _from(self, x: FloatArray) -> FloatArray:
        return x if self._identity else x[..., self._from_pin]

    @property
    def n_axes(self) -> int:
        return self.plant.n_axes

    @property
    def state(self) -> tuple[FloatArray, FloatArray]:
        q, v = self.plant.state
        return self._from(q), self._from(v)

    @property
    def position(self) -> FloatArray:
        return self._from(self.plant.position)

    def reset(self, q0: ArrayLike, qd0: ArrayLike) -> None:
        self.plant.reset(self._to(q0), self._to(qd0))

    def measure(self) -> tuple[FloatArray, FloatArray]:
        q, v = self.plant.measure()
        return self._from(q), self._from(v)

    def applied_input(self, u: ArrayLike) -> FloatArray:
        return self._from(self.plant.applied_input(self._to(u)))

    def _advance(
        self, uu: FloatArray, t0: float, h: float, disturbance: Disturbance | None
    ) -> None:
        # Table 7's disturbance is the same on every axis, so its order needs no mapping.
        self.plant.step(self._to(uu), t0, h, disturbance, checked=True)

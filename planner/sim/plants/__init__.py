"""Plants that a joint reference is simulated through.

In: per-axis parameters (seed 000 eq. 41, Table 6) or a pinocchio model, a held input per control
period and an optional disturbance.  Out: the plant state after each step and what a controller
measures.  Two plants, both stepped once per control period with the command held (zero-order hold):

* :class:`AxisPlant` -- the identified, decoupled per-axis plant of seed 000 eq. 41,
  ``y'' + a2 y' + a1 y = b u (+ d)``, integrated *exactly* between control samples with
  the matrix exponential of an augmented linear system (the state, the held input, a
  first-order-hold of a generic disturbance and a sinusoidal exosystem).
* :class:`RigidBodyPlant` -- a coupled rigid-body arm from a pinocchio ``Model``
  (``pinocchio.aba``), with rotor inertia (armature), viscous and smooth Coulomb friction,
  torque saturation and the model's gravity, integrated with fixed sub-steps of RK4 or of the
  explicit midpoint rule (:class:`RobotOrderPlant` shows it in robot joint order).

Both plants share one small interface used by :func:`planner.sim.controllers.simulate`:
``reset(q0, qd0)``, ``measure() -> (q, qd)``, ``position`` (the exact position),
``applied_input(u) -> u_applied`` (also for a stack of commands) and
``step(u, t0, h, disturbance, checked=False)`` -- :class:`Plant`
(:mod:`planner.sim.plants.interface`), whose ``step`` the plants inherit.

Units: joint positions rad, rates rad/s, time s.  The axis plant's input ``u`` is the input
of seed 000 eq. 41 (``b u`` is an acceleration in rad/s^2; the seed does not name the
physical unit of ``u``).  The rigid plant's input is a joint torque in N m.
"""

from planner.sim.plants.axis import AXIS_TABLE6, AXIS_TABLE6_ORIGIN, AXIS_TABLE6_OTHER, AxisPlant
from planner.sim.plants.disturbance import Disturbance, SineDisturbance, table7_disturbance
from planner.sim.plants.interface import Plant
from planner.sim.plants.rigid import RigidBodyPlant
from planner.sim.plants.robot_order import RobotOrderPlant
from planner.sim.plants.validation import axis_vector

__all__ = [
    "AXIS_TABLE6",
    "AXIS_TABLE6_ORIGIN",
    "AXIS_TABLE6_OTHER",
    "AxisPlant",
    "Disturbance",
    "Plant",
    "RigidBodyPlant",
    "RobotOrderPlant",
    "SineDisturbance",
    "axis_vector",
    "table7_disturbance",
]

"""Joint controllers and the closed-loop simulation that verifies a joint reference.

In: a joint reference per sample (q rad, q' rad/s, q'' rad/s^2) and the measured joints.
Out: the command held over each sample; :func:`simulate` runs a plant of
:mod:`planner.sim.plants` against a controller and returns a :class:`Tracking`.

Every controller is sample-and-hold at the control rate and vectorised over axes:

* ``reset(h, n_axes)`` -- clear the internal state for control period ``h`` [s];
* ``command(k, y_meas, yd_meas, ref) -> u`` -- the input held over sample ``k``.

Controllers: :class:`MDC` (manifold deformation control, seed 000 eqs. 45-47), :class:`PID`
(parallel PID baseline) and :class:`DualLoop` (seed 001's position-PI / velocity-P cascade with
internal error compensation and linearised dynamic feedforward, eqs. 9-13),
:class:`MDCFeedforward` (beyond the seed: MDC on the exact sampled model with the model's
feedforward of the reference); :class:`HoldStart`
starts any of them from holding the first reference sample.

Units: joint quantities rad, rad/s, rad/s^2; time s.  ``u`` is whatever the plant takes: the
input of seed 000 eq. 41 for :class:`~planner.sim.plants.AxisPlant`, joint torque N m for
:class:`~planner.sim.plants.RigidBodyPlant`.
"""

from planner.sim.controllers.closed_loop import Tracking, simulate
from planner.sim.controllers.dual_loop import (
    DUAL_LOOP_DISTAL,
    DUAL_LOOP_TABLE1,
    DualLoop,
    table1_gains,
)
from planner.sim.controllers.hold_start import HoldStart
from planner.sim.controllers.interfaces import Controller, Plant, Reference
from planner.sim.controllers.mdc import MDC, MDC_C
from planner.sim.controllers.mdc_feedforward import MDCFeedforward
from planner.sim.controllers.pid import PID

__all__ = [
    "DUAL_LOOP_DISTAL",
    "DUAL_LOOP_TABLE1",
    "MDC",
    "MDC_C",
    "MDCFeedforward",
    "PID",
    "Controller",
    "DualLoop",
    "HoldStart",
    "Plant",
    "Reference",
    "Tracking",
    "simulate",
    "table1_gains",
]

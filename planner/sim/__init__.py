"""Simulation: plants, controllers and the verification run of planned references.

In: joint references (t, q, qd, qdd) and a ``Robot``.  Out: tracking results (joint and TCP
errors, torques, warnings) from the seeds' controllers (MDC, PID, dual loop with identified
feedforward) on the per-axis (seed 000) or rigid-body (pinocchio) plant.

:func:`simulate_references` is the verification run (options :class:`VerifyOptions`, result
:class:`Verification`, whose :class:`Verdict` says whether it passed); it takes the plant and
the controller by name from :data:`PLANTS` and :data:`CONTROLLERS`.  :func:`identify_feedforward` is seed 001's identification procedure and
:func:`seed001_trajectories` gives seed 001's task trajectories.  The plants and controllers
themselves are in :mod:`planner.sim.plants` and :mod:`planner.sim.controllers`; the files of a
run are written by :mod:`planner.io.tracking`.
"""

from planner.sim.controller_setup import CONTROLLERS, INNER_LOOP_RATIO
from planner.sim.controllers import (
    MDC,
    PID,
    Controller,
    DualLoop,
    HoldStart,
    MDCFeedforward,
    Plant,
    Reference,
    Tracking,
    simulate,
)
from planner.sim.identify import FIT_MAX_SAMPLES, FeedforwardIdentification, identify_feedforward
from planner.sim.options import MAX_SATURATION_PERCENT, TOLERANCE_MM, VerifyOptions
from planner.sim.plant_setup import PLANTS
from planner.sim.plants import (
    AxisPlant,
    Disturbance,
    RigidBodyPlant,
    SineDisturbance,
    table7_disturbance,
)
from planner.sim.rates import DUAL_LOOP_RATE_HZ, MDC_RATE_HZ, rigid_integrator
from planner.sim.run import Verification, simulate_references
from planner.sim.seed001 import (
    SEED001_CIRCLE_CENTER,
    SEED001_CIRCLE_RADIUS,
    SEED001_DURATION_S,
    SEED001_LINE,
    SEED001_TOOL_ROTATION,
    seed001_trajectories,
)
from planner.sim.verdict import Verdict

__all__ = [
    "CONTROLLERS",
    "DUAL_LOOP_RATE_HZ",
    "FIT_MAX_SAMPLES",
    "INNER_LOOP_RATIO",
    "MAX_SATURATION_PERCENT",
    "MDC",
    "MDC_RATE_HZ",
    "MDCFeedforward",
    "PID",
    "PLANTS",
    "SEED001_CIRCLE_CENTER",
    "SEED001_CIRCLE_RADIUS",
    "SEED001_DURATION_S",
    "SEED001_LINE",
    "SEED001_TOOL_ROTATION",
    "TOLERANCE_MM",
    "AxisPlant",
    "Controller",
    "Disturbance",
    "DualLoop",
    "FeedforwardIdentification",
    "HoldStart",
    "Plant",
    "Reference",
    "RigidBodyPlant",
    "SineDisturbance",
    "Tracking",
    "Verdict",
    "Verification",
    "VerifyOptions",
    "identify_feedforward",
    "rigid_integrator",
    "seed001_trajectories",
    "simulate",
    "simulate_references",
    "table7_disturbance",
]

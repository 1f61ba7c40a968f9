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

The package imports its modules on first use of a name (PEP 562): ``from planner.sim.names
import CONTROLLER_NAMES`` or ``planner.sim.options`` do not load scipy.signal, pinocchio and the
plants, which only a simulation needs.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the names for type checkers; at run time __getattr__ imports them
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
    from planner.sim.identify import (
        FIT_MAX_SAMPLES,
        FeedforwardIdentification,
        identify_feedforward,
    )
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

#: Each name of the package -> the module that defines it.
_EXPORTS: dict[str, str] = {
    "CONTROLLERS": "planner.sim.controller_setup",
    "DUAL_LOOP_RATE_HZ": "planner.sim.rates",
    "FIT_MAX_SAMPLES": "planner.sim.identify",
    "INNER_LOOP_RATIO": "planner.sim.controller_setup",
    "MAX_SATURATION_PERCENT": "planner.sim.options",
    "MDC": "planner.sim.controllers",
    "MDC_RATE_HZ": "planner.sim.rates",
    "MDCFeedforward": "planner.sim.controllers",
    "PID": "planner.sim.controllers",
    "PLANTS": "planner.sim.plant_setup",
    "SEED001_CIRCLE_CENTER": "planner.sim.seed001",
    "SEED001_CIRCLE_RADIUS": "planner.sim.seed001",
    "SEED001_DURATION_S": "planner.sim.seed001",
    "SEED001_LINE": "planner.sim.seed001",
    "SEED001_TOOL_ROTATION": "planner.sim.seed001",
    "TOLERANCE_MM": "planner.sim.options",
    "AxisPlant": "planner.sim.plants",
    "Controller": "planner.sim.controllers",
    "Disturbance": "planner.sim.plants",
    "DualLoop": "planner.sim.controllers",
    "FeedforwardIdentification": "planner.sim.identify",
    "HoldStart": "planner.sim.controllers",
    "Plant": "planner.sim.controllers",
    "Reference": "planner.sim.controllers",
    "RigidBodyPlant": "planner.sim.plants",
    "SineDisturbance": "planner.sim.plants",
    "Tracking": "planner.sim.controllers",
    "Verdict": "planner.sim.verdict",
    "Verification": "planner.sim.run",
    "VerifyOptions": "planner.sim.options",
    "identify_feedforward": "planner.sim.identify",
    "rigid_integrator": "planner.sim.rates",
    "seed001_trajectories": "planner.sim.seed001",
    "simulate": "planner.sim.controllers",
    "simulate_references": "planner.sim.run",
    "table7_disturbance": "planner.sim.plants",
}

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


def __getattr__(name: str) -> Any:
    """The package's name ``name`` (or its sub-module), imported on first use and kept."""
    if name in _EXPORTS:
        value = getattr(importlib.import_module(_EXPORTS[name]), name)
    else:
        try:
            value = importlib.import_module(f"{__name__}.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"{__name__}.{name}":
                raise
            raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))

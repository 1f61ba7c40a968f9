"""Seed 001's identification of the dynamic feedforward: PID pre-run, filtered torque, LAD/PSO fit.

In: the plant, the feedback-only controller of the pre-run (seed 001's PID strategy) and the task
reference on the control grid (t s; q rad, q' rad/s, q'' rad/s^2).  Out: the coefficients
``(M, V, G)`` of eq. 13 per joint, the better of the LAD and PSO fits of eq. 14 per joint
(:mod:`solvers.identification` does the optimisation), with the pre-run it came from.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Final, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner.sim.controllers import Controller, Plant, Tracking, simulate
from planner.sim.plants import Disturbance
from solvers.identification import (
    FILTER_CUTOFF_HZ,
    FitResult,
    lad_fit,
    lowpass,
    pick_better,
    pso_fit,
)

FloatArray = NDArray[np.float64]

# assumption: the feedforward fit uses at most this many samples (the filtered torque is smooth
# below 20 Hz, so decimating a 4 kHz record to >= 1 kHz loses nothing and keeps the LP small).
FIT_MAX_SAMPLES: Final[int] = 2000


@dataclass(frozen=True)
class FeedforwardIdentification:
    """Result of :func:`identify_feedforward`.

    Attributes
    ----------
    fit
        The chosen coefficients per joint (:func:`~solvers.identification.pick_better` of LAD
        and PSO).
    lad, pso
        The two fits.
    prerun
        The pre-run simulation.
    stride
        Decimation of the pre-run record for the fit (every ``stride``-th sample).
    """

    fit: FitResult
    lad: FitResult
    pso: FitResult
    prerun: Tracking
    stride: int


def identify_feedforward(
    plant: Plant,
    prerun_controller: Controller,
    t: ArrayLike,
    q: ArrayLike,
    qd: ArrayLike,
    qdd: ArrayLike,
    *,
    rng: np.random.Generator,
    disturbance: Disturbance | None = None,
    engine: Literal["auto", "python", "compiled"] = "auto",
) -> FeedforwardIdentification:
    """Seed 001 Sec. 4: PID pre-run, filtered torque, LAD and PSO fits of eq. 14, the better kept.

    The recorded input is low-pass filtered without phase lag (``FILTER_CUTOFF_HZ``, assumption:
    20 Hz), decimated to at most :data:`FIT_MAX_SAMPLES` samples and fitted on the reference
    (the feedforward is evaluated on the reference).

    Parameters
    ----------
    plant, prerun_controller
        The plant and the feedback-only controller of the pre-run (seed 001 uses PID with the
        feedback gains of Table 1; e.g. :class:`~planner.sim.controllers.DualLoop` without
        feedforward or :class:`~planner.sim.controllers.PID`).
    t, q, qd, qdd
        The task trajectory on a uniform grid (see :func:`planner.sim.controllers.simulate`).
    rng
        Generator for PSO (never global seeding).
    disturbance
        Passed to the pre-run simulation.
    engine
        The pre-run's closed-loop engine (:func:`planner.sim.controllers.simulate`).
    """
    t, q, qd, qdd = (np.asarray(a, dtype=float) for a in (t, q, qd, qdd))
    pre = simulate(plant, prerun_controller, t, q, qd, qdd, disturbance=disturbance, engine=engine)
    h = float(t[1] - t[0])
    tau = lowpass(pre.u_applied, h, FILTER_CUTOFF_HZ)  # zero-phase: the fit sees no filter lag
    stride = max(1, int(math.ceil(t.size / FIT_MAX_SAMPLES)))
    sl = slice(None, None, stride)
    lad = lad_fit(q[sl], qd[sl], qdd[sl], tau[sl])
    pso = pso_fit(q[sl], qd[sl], qdd[sl], tau[sl], rng)
    return FeedforwardIdentification(
        fit=pick_better(lad, pso), lad=lad, pso=pso, prerun=pre, stride=stride
    )


def identification_summary(ident: FeedforwardIdentification) -> dict[str, Any]:
    """The metrics entry ``feedforward``: objectives, chosen fits, ``M, V, G``, pre-run error."""
    return {
        "lad_objective": [float(x) for x in ident.lad.objective],
        "pso_objective": [float(x) for x in ident.pso.objective],
        "chosen": list(ident.fit.method),
        "coefficients_MVG": [[float(x) for x in row] for row in ident.fit.coef],
        "prerun_mean_abs_joint_error": [float(x) for x in ident.prerun.mean_abs_error],
        "fit_samples": int(math.ceil(ident.prerun.t.size / ident.stride)),
        "objective_units": "plant input (N m, N on a rail; eq. 41 units on the axis plant)",
    }

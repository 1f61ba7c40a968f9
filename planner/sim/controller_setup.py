"""Controller set-up of the verification run, picked by name from :data:`CONTROLLERS`.

In: the :class:`~planner.sim.plant_setup.PlantSetup` and a :class:`ControlRequest` (the reference
on the control grid, the period, the disturbance, the PSO seed).  Out: a :class:`ControllerSetup`
-- the controller started from holding the first sample, the feedforward identification (dff),
the linearised loop's spectral radius, assumptions and warnings:

* ``"mdc"`` -- manifold deformation control, seed 000 eqs. 45-47 with the Table 7 conditions
  (250 Hz, c = 20, disturbance ``4 sin(4 pi t)``);
* ``"mdc-ff"`` -- beyond the seed: MDC with the model's feedforward of the reference
  (:class:`~planner.sim.controllers.MDCFeedforward`, the exact sampled inverse of eq. 41), same
  Table 7 conditions.  Both MDC variants run on the per-axis plant only: on the rigid plant
  they are refused (``InputError``, exit 2) with a message naming the plant they were designed for;
* ``"pid"`` -- the PID baseline.  On the per-axis plant: a parallel PID placing a triple pole at
  -100 rad/s on the identified plant (assumption, see :data:`~planner.sim.stability.PID_AXIS_POLE`).
  On the rigid plant: seed 001's PID strategy, i.e. the dual loop's feedback gains (Table 1)
  without the internal error compensation ``Gc(s) = s`` and without the dynamic feedforward (seed
  001 Sec. 5.2: "we set the parameters in the PID strategy to be the same as the feedback
  parameters");
* ``"dff"`` -- seed 001's dual loop (outer position PI, inner velocity P, ``Gc(s) = s``) with the
  linearised dynamic feedforward of eq. 13, identified as in seed 001 Sec. 4: a pre-run with the
  PID strategy, the recorded torque low-pass filtered, eq. 14 fitted per joint by LAD (exact LP)
  and by PSO (eqs. 15-16), the better of the two kept per joint.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Final, Literal

import numpy as np
from numpy.typing import NDArray

from planner.sim.controllers import (
    MDC,
    MDC_C,
    PID,
    Controller,
    DualLoop,
    HoldStart,
    MDCFeedforward,
)
from planner.sim.dual_loop_design import INNER_LOOP_RATIO, DualLoopGains, design_gains
from planner.sim.identify import FeedforwardIdentification, identify_feedforward
from planner.sim.plant_setup import PlantSetup
from planner.sim.plants import Disturbance
from planner.sim.robot_model import JointInertia
from planner.sim.stability import pid_pole
from robots.errors import InputError

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class ControlRequest:
    """What a controller of the verification run is built for.

    Attributes
    ----------
    t
        Control sample times, s, ``(M,)`` (uniform).
    q, qd, qdd
        The reference on ``t`` (rad, rad/s, rad/s^2; rail m, m/s, m/s^2), ``(M, dof)``.
    h, rate_hz
        Control period, s, and rate, Hz.
    disturbance
        The disturbance of the run (also of the identification pre-run), or ``None``.
    rng_seed
        Seed of the PSO generator (dff).
    engine
        The closed loop's engine (``"auto"``, ``"python"``, ``"compiled"``; also the dff pre-run's).
    """

    t: FloatArray
    q: FloatArray
    qd: FloatArray
    qdd: FloatArray
    h: float
    rate_hz: float
    disturbance: Disturbance | None
    rng_seed: int
    engine: Literal["auto", "python", "compiled"] = "auto"


@dataclass(frozen=True)
class ControllerSetup:
    """A controller ready to run, and what its set-up found.

    Attributes
    ----------
    controller
        The controller, started from holding the first reference sample.
    identification
        The feedforward identification (dff) or ``None``.
    spectral_radius
        Largest spectral radius of the linearised sampled dual loop (pid on the rigid plant, dff)
        or ``None``.
    assumptions, warnings
        In words.
    """

    controller: Controller
    identification: FeedforwardIdentification | None = None
    spectral_radius: float | None = None
    assumptions: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()


def _axis_plant_only(name: str, setup: PlantSetup) -> None:
    """Refuse an MDC variant on any plant but seed 000's identified per-axis plant."""
    if setup.kind != "axis":
        raise InputError(
            f"controller {name!r} is designed for seed 000's identified per-axis plant (eq. 41, "
            f"plant 'axis', Table 7: 250 Hz, c = 20), found plant {setup.kind!r}; on the "
            f"{setup.kind} plant its one-step law meets the arm's joint coupling and oscillates: "
            "use --plant axis, or --controller dff (or pid) on the rigid plant",
            where="controller",
        )


def build_mdc(setup: PlantSetup, request: ControlRequest) -> ControllerSetup:
    """MDC (seed 000 eqs. 45-47) on the set-up's per-axis model (the axis plant only)."""
    _axis_plant_only("mdc", setup)
    a1m, a2m, bm = setup.model_axis
    mdc = MDC(a1m, a2m, bm, c=MDC_C, u_limit=setup.u_limit)  # seed 000 Table 7: c = 20
    return ControllerSetup(HoldStart(mdc, setup.u_hold, request.q[0]))


def build_mdc_ff(setup: PlantSetup, request: ControlRequest) -> ControllerSetup:
    """MDC with the model's feedforward of the reference (beyond the seed; the axis plant only)."""
    _axis_plant_only("mdc-ff", setup)
    a1m, a2m, bm = setup.model_axis
    ctl = MDCFeedforward(
        request.q, request.qd[0], a1m, a2m, bm, c=MDC_C, u_limit=setup.u_limit
    )  # seed 000 Table 7: c = 20
    return ControllerSetup(
        HoldStart(ctl, setup.u_hold, request.q[0]),
        assumptions=(
            "mdc-ff (beyond seed 000): MDC eqs. 45-47 on the model's exact sampled inverse of "
            "the reference (ZOH of eq. 41), u_es led by one sample",
        ),
    )


def build_pid(setup: PlantSetup, request: ControlRequest) -> ControllerSetup:
    """The PID baseline: pole placement on the axis plant, seed 001's PID strategy on the rigid one."""
    if setup.kind != "axis":
        return _dual_loop_feedback(setup, request)[1]
    a1m, a2m, bm = setup.model_axis
    pole = pid_pole(a1m, a2m, bm, request.h)
    pid = PID.pole_placement(a1m, a2m, bm, pole, u_limit=setup.u_limit)
    return ControllerSetup(
        HoldStart(pid, setup.u_hold, request.q[0]),
        assumptions=(f"PID baseline: triple pole at -{pole:g} rad/s",),
    )


def build_dff(setup: PlantSetup, request: ControlRequest) -> ControllerSetup:
    """Seed 001's dual loop with the feedforward identified on a pre-run of its PID strategy."""
    gains, seed_pid = _dual_loop_feedback(setup, request)
    r = request
    if r.t.size <= 30:
        raise InputError(
            f"expected more than 30 control samples to identify the feedforward, found {r.t.size}",
            where="t",
        )
    ident = identify_feedforward(
        setup.plant,
        seed_pid.controller,
        r.t,
        r.q,
        r.qd,
        r.qdd,
        rng=np.random.default_rng(r.rng_seed),
        disturbance=r.disturbance,
        engine=r.engine,
    )
    ff = ident.fit
    loop = _dual_loop(setup, gains).with_feedforward(ff.m, ff.v, ff.g)
    return ControllerSetup(
        HoldStart(loop, setup.u_hold, r.q[0]),
        identification=ident,
        spectral_radius=seed_pid.spectral_radius,
        assumptions=seed_pid.assumptions,
        warnings=seed_pid.warnings,
    )


def _dual_loop(setup: PlantSetup, gains: DualLoopGains) -> DualLoop:
    """The dual loop (no feedforward) with the designed gains of :func:`design_gains`."""
    if not gains.coupled:
        return DualLoop(
            kv=gains.kv, kp=gains.kp, ti=gains.ti, inertia=gains.inertia, u_limit=setup.u_limit
        )
    inertia_at, scale = setup.inertia_at, gains.inertia
    if inertia_at is None:  # coupled gains are designed only where M(q) is known
        raise InputError("expected the plant's M(q) for coupled gains, found none", where="plant")

    if isinstance(inertia_at, JointInertia):
        # M(q) diag(J per unit inertia), in a form the compiled closed loop recognises
        matrix: Callable[[FloatArray], FloatArray] = inertia_at.scaled(scale)
    else:

        def matrix(q: FloatArray) -> FloatArray:
            return inertia_at(q) * scale  # M(q) diag(J per unit inertia)

    return DualLoop(
        kv=gains.kv, kp=gains.kp, ti=gains.ti, inertia_matrix=matrix, u_limit=setup.u_limit
    )


def _dual_loop_feedback(
    setup: PlantSetup, request: ControlRequest
) -> tuple[DualLoopGains, ControllerSetup]:
    """The dual loop's gains (:mod:`planner.sim.dual_loop_design`) and seed 001's PID strategy
    (those gains, no ``Gc``, no feedforward).

    The spectral radius of the linearised sampled loop is reported, with a warning when >= 1.
    """
    b, a1, damping = setup.linearised
    gains = design_gains(
        b, a1, damping, setup.nominal, request.h, coupled=setup.inertia_at is not None
    )
    warnings: tuple[str, ...] = ()
    if gains.radius >= 1.0:
        warnings = (
            f"the linearised sampled dual loop is unstable at {request.rate_hz:g} Hz on this "
            f"reference (spectral radius {gains.radius:.3f}); raise rate_hz",
        )
    seed_pid = HoldStart(
        _dual_loop(setup, gains), setup.u_hold, request.q[0], drop_reference_rate=True
    )
    return gains, ControllerSetup(
        seed_pid,
        spectral_radius=gains.radius,
        assumptions=(
            f"dual loop: {gains.source}; inner bandwidth J Kv / m = {INNER_LOOP_RATIO:g} Kp",
        ),
        warnings=warnings,
    )


#: Controller set-up by user-facing name: ``(PlantSetup, ControlRequest) -> ControllerSetup``.
CONTROLLERS: Final[dict[str, Callable[[PlantSetup, ControlRequest], ControllerSetup]]] = {
    "mdc": build_mdc,
    "mdc-ff": build_mdc_ff,
    "pid": build_pid,
    "dff": build_dff,
}

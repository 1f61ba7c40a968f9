"""Verify joint references by simulating the controllers of seeds 000 and 001.

:func:`simulate_references` runs a sampled joint reference (e.g. a plan's ``trajectory.csv``)
through a plant of :mod:`planner.sim.plants` under a controller of :mod:`planner.sim.controllers` and
measures the tracking by forward kinematics of the simulated against the reference joints.
The controllers ``"mdc"``, ``"mdc-ff"``, ``"pid"`` and ``"dff"`` (described at
:data:`~planner.sim.controller_setup.CONTROLLERS`) run on the ``"axis"`` or ``"rigid"`` plant
(:data:`~planner.sim.plant_setup.PLANTS`).  The run goes along its steps: reference on the control grid (:mod:`planner.sim.reference`), plant set-up,
controller set-up (with the feedforward identification of :mod:`planner.sim.identify` for dff),
the closed loop (:func:`planner.sim.controllers.simulate`), metrics (:mod:`planner.sim.metrics`).

:func:`planner.io.tracking.write_tracking` writes ``tracking.csv``, ``tracking.json`` and two PNG
plots; :func:`planner.sim.seed001.seed001_trajectories` builds seed 001's two 2-second task
trajectories for ``spray6``.

Assumptions that shape the numbers (each also next to its constant in this package)
-------------------------------------------------------------------------------
* Dual-loop rate :data:`~planner.sim.rates.DUAL_LOOP_RATE_HZ` = 4 kHz.  Seed 001 gives no rate.  Table 1's joint 4
  (and joints 5.., which take joint 4's gains) has ``Kp = 2000 1/s``: the sampled outer loop is
  unstable for ``h Kp >= 1.46`` (:meth:`planner.sim.controllers.DualLoop.outer_loop_spectral_radius`),
  so 1 kHz (``h Kp = 2``) is not possible; and the inner loop must be faster still (next item).
* Inner velocity loop.  Seed 001's ``Kv = 100`` acts on motor current in drive units; the
  cascade only reduces to the integrator the seed designs with (eq. 8) when the inner loop is much
  faster than the outer one.  Read as a bandwidth of 100 1/s, ``Kv = 100`` makes joints 2-4 of
  Table 1 unstable even in continuous time (Routh: the inner bandwidth must exceed
  ``1/T = Kp/2`` = 200-1000 1/s); read as N m s/rad it depends on the arm (on spray6 joints 2
  and 3 would be unstable).  The unit conversion ``J`` of :class:`~planner.sim.controllers.DualLoop`
  is therefore chosen per joint so that the inner bandwidth is ``J Kv / m = 3 Kp`` with ``m`` the
  joint's mean inertia along the reference (:data:`~planner.sim.controller_setup.INNER_LOOP_RATIO`); at 4 kHz this gives
  ``h * 3 * 2000 = 1.5 < 2`` for the fastest joint.  Joint coupling destabilises this
  decoupled sampled loop on suspended7 (spectral radius 3.7-8.3 on the bundled examples: its
  roll joints 1 and 3 share an axis near ``q2 = 0``); there the velocity loop is scaled by the
  arm's inertia ``M(q)`` instead (:mod:`planner.sim.dual_loop_design`: radius 0.994, no
  saturation), and Table 1's gains stay; spray6 keeps the decoupled ``J``.  A radius >= 1 is
  reported with a warning and fails the verification (:mod:`planner.sim.verdict`).
* Verdict: the run fails on an unstable linearised loop, on more than
  :data:`~planner.sim.options.MAX_SATURATION_PERCENT` % of samples at a torque limit, or on a
  largest per-axis TCP error on the spraying strokes above
  :data:`~planner.sim.options.TOLERANCE_MM` (seed 000 Table 8, used for every controller; the
  moves between strokes are reported, not judged: gun off, at the joints' acceleration limits,
  where MDC at 250 Hz reaches 0.23 mm from sampling alone -- benchmarks/tracking_sweep.py);
  both bounds are :class:`~planner.sim.options.VerifyOptions` fields.
* Rigid plant: viscous friction 0.01 s/rad and Coulomb friction 0.02 times the joint's torque limit
  (none when the robot file gives no limit), ``tanh`` smoothing 0.02 rad/s; RK4 sub-steps of at
  most 1 ms or midpoint sub-steps of at most 0.25 ms, whichever is cheaper (:func:`~planner.sim.rates.rigid_integrator`:
  midpoint at 4 kHz); gravity of the robot model; torques saturated at ``robot.torque_limit``.
* Hold start: the robot stood still at the first reference sample before ``t[0]`` under the same
  controller, so the integrators start with the holding input (gravity on the rigid plant,
  ``a1 q0 / b`` on the axis plant), as on a real cell; the plant starts on the reference.
* Axis plant without ``robot.axis_plant`` (puma-rail, rv2fb-rail, spray6): an equivalent
  decoupled axis per joint from the rigid model, ``y'' + (Fv/m) y' = u/m`` (``a1 = 0``,
  ``a2 = Fv/m``, ``b = 1/m``, ``u`` in N m or N), ``m`` the mean diagonal of the joint-space
  inertia (with armature) along the reference; gravity and coupling are left out.
* MDC (and mdc-ff) on the rigid plant is refused (``InputError``, exit 2): the seed designs it
  for its identified per-axis plant, and on the coupled arm its one-step law with the ``u_es``
  estimator is stable only for a true-to-model gain ratio of about 0.07-1.29 (250 Hz, c = 20),
  which the joint coupling exceeds (measured on main: +-65-71 mm oscillation on suspended7).
* PID baseline on the axis plant: triple pole at -100 rad/s, or the fastest slower pole of
  :data:`~planner.sim.stability.PID_POLES` for which every sampled axis loop has spectral radius <= 0.98.
* Disturbance: Table 7's ``4 sin(4 pi t)`` entered as an acceleration (rad/s^2, m/s^2 on a rail;
  SEED-NOTES) on every axis, on by default on the axis plant, off on the rigid plant (seed 001's
  Tables 5-10 compare the controllers without an injected disturbance).
* Encoder quantisation (``counts_per_rev``) applies ``2 pi / counts`` to every joint, so on a rail
  it is a resolution of ``2 pi / counts`` metres.
* Metrics use the exact simulated plant position (what coats the part); with an encoder the
  controller sees the quantised one.  TCP velocities are central differences of the TCP positions.

Units: SI inside (m, rad, s, N m); metrics in mm, deg, mm/s as their keys say.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner.sim.controller_setup import CONTROLLERS, ControlRequest
from planner.sim.controllers import Tracking, simulate
from planner.sim.identify import identification_summary
from planner.sim.metrics import check_divergence, torque_saturation, tracking_metrics
from planner.sim.options import VerifyOptions
from planner.sim.plant_setup import PLANTS, PlantSetup
from planner.sim.plants import Disturbance, table7_disturbance
from planner.sim.rates import DUAL_LOOP_RATE_HZ
from planner.sim.reference import control_grid_reference, span_mask
from planner.sim.verdict import Verdict, judge
from robots.errors import InputError
from robots.model import Robot

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Verification:
    """Result of :func:`simulate_references`.

    Attributes
    ----------
    t
        Control sample times, s, shape ``(M,)`` (uniform at the control rate).
    q_ref
        Reference joints at ``t`` (rad, rail m), ``(M, dof)``, robot joint order.
    q_meas
        Simulated plant joints (exact plant position), ``(M, dof)``.
    tcp_err
        TCP position error ``fk(q_meas) - fk(q_ref)`` along world x, y, z, m, ``(M, 3)``.
    metrics
        JSON-ready dictionary (see :func:`simulate_references`).
    tracking
        The raw closed-loop run (commands, applied inputs, measured rates).
    verdict
        Whether the run passed :class:`~planner.sim.options.VerifyOptions`' criteria (stable
        loop, torque saturation, tolerance) and, if not, which failed; also ``metrics["verdict"]``.
    """

    t: FloatArray
    q_ref: FloatArray
    q_meas: FloatArray
    tcp_err: FloatArray
    metrics: dict[str, Any]
    tracking: Tracking
    verdict: Verdict

    @property
    def passed(self) -> bool:
        """``True`` when the verification met every criterion (``verdict.passed``)."""
        return self.verdict.passed


def simulate_references(
    robot: Robot,
    t: ArrayLike,
    q: ArrayLike,
    qd: ArrayLike,
    qdd: ArrayLike,
    options: VerifyOptions | None = None,
    spans: Sequence[tuple[float, float]] | None = None,
) -> Verification:
    """Simulate a controller tracking a joint reference and measure the TCP tracking error.

    Parameters
    ----------
    robot
        The robot (``robots.load``).
    t
        Sample times, s, shape ``(N,)``, strictly increasing (resampled to the control rate if
        not already on its grid).
    q, qd, qdd
        Reference joints (rad, rail m), rates (rad/s, m/s), accelerations (rad/s^2, m/s^2),
        shape ``(N, dof)``, robot joint order.
    options
        :class:`VerifyOptions` (default: MDC on the axis plant at 250 Hz with the Table 7
        disturbance).
    spans
        Spraying strokes ``[(t0, t1), ...]`` in s over which the speed error is averaged and
        ``max_abs_error_strokes_mm`` measured;
        ``None``: the whole trajectory.

    Returns
    -------
    Verification
        ``metrics`` holds: ``controller``, ``plant``, ``rate_hz``, ``disturbance``,
        ``axis_model`` (axis plant / MDC model source), ``max_abs_error_mm`` ``{x, y, z}`` (largest
        absolute TCP error per world axis over the whole run), ``max_abs_error_strokes_mm`` (the
        same over ``spans``: seed 000 Table 8's figure, judged by the verdict), ``mean_tcp_error_mm``,
        ``max_tcp_error_mm`` (Euclidean), ``max_joint_error_deg`` and ``mean_joint_error_deg``
        (per joint; mm on a prismatic joint, see ``joint_error_units``),
        ``mean_speed_error_mm_s`` (mean ``| |v_meas| - |v_ref| |`` of the TCP over ``spans``),
        ``mean_signed_speed_error_mm_s`` (mean of ``|v_meas| - |v_ref|``), ``feedforward``
        (dff: LAD and PSO objectives of eq. 14 per joint, the chosen method and ``M, V, G``),
        ``dual_loop_spectral_radius`` (pid on the rigid plant and dff: the largest spectral radius
        of the linearised sampled loop over the reference, < 1 stable),
        ``torque_saturation_fraction`` (rigid plant: share of samples with a joint at its torque
        limit), ``warnings``, ``verdict`` (:meth:`~planner.sim.verdict.Verdict.as_dict`: ``passed``,
        ``failed`` criteria, ``reasons``, ``tolerance_mm``, ``max_saturation_percent``),
        ``realtime_factor`` (simulated s per wall-clock s of the final run), ``wall_time_s``
        (everything, identification included) and ``assumptions``.

    Raises
    ------
    InputError
        Wrong shapes, non-finite values, non-increasing ``t``, bad ``spans``, a robot file
        whose axis plant or inertias are unusable.
    InfeasibleError
        The closed loop diverged (a joint 1 rad off); an unstable loop, torque saturation or an
        error above the tolerance are not raised: ``verdict`` reports them.
    """
    start = time.perf_counter()
    opts = _checked_options(options)
    rate = opts.control_rate_hz
    h = 1.0 / rate
    tt, qr, qdr, qddr = control_grid_reference(robot, t, q, qd, qdd, h)
    mask = span_mask(spans, tt)
    dist = (
        table7_disturbance() if opts.with_disturbance else None
    )  # seed 000 Table 7: 4 sin(4 pi t)
    setup = PLANTS[opts.plant_kind](robot, qr, h, opts.controller, opts.counts_per_rev)
    request = ControlRequest(tt, qr, qdr, qddr, h, rate, dist, int(opts.rng_seed), opts.engine)
    control = CONTROLLERS[opts.controller](setup, request)
    run = simulate(
        setup.plant, control.controller, tt, qr, qdr, qddr, disturbance=dist, engine=opts.engine
    )
    check_divergence(robot, run, opts.controller, setup.kind, rate)
    errors, tcp_err = tracking_metrics(robot, run, qr, mask)
    saturated, saturation_warning = (
        torque_saturation(robot, run) if setup.kind == "rigid" else (None, None)
    )
    warnings = list(control.warnings)
    if saturation_warning is not None:
        warnings.append(saturation_warning)
    ident = control.identification
    metrics = {
        **_run_description(robot, opts, setup, tt, dist),
        **errors,
        "feedforward": None if ident is None else identification_summary(ident),
        "dual_loop_spectral_radius": control.spectral_radius,
        "torque_saturation_fraction": saturated,
        "warnings": warnings,
        "realtime_factor": float(run.realtime_factor),
        "wall_time_s": float(time.perf_counter() - start),
        "assumptions": [*setup.assumptions, *_run_assumptions(opts), *control.assumptions],
    }
    verdict = judge(metrics, opts)
    metrics["verdict"] = verdict.as_dict()
    return Verification(tt, qr, run.q_true, tcp_err, metrics, run, verdict)


def _checked_options(options: VerifyOptions | None) -> VerifyOptions:
    """``options``, or the defaults for ``None``; anything else is refused."""
    opts = VerifyOptions() if options is None else options
    if not isinstance(opts, VerifyOptions):
        raise InputError(
            f"expected VerifyOptions or None, found {type(opts).__name__}", where="options"
        )
    return opts


def _run_description(
    robot: Robot,
    opts: VerifyOptions,
    setup: PlantSetup,
    t: FloatArray,
    disturbance: Disturbance | None,
) -> dict[str, Any]:
    """The head of the metrics: what was simulated, on which plant, how long."""
    return {
        "robot": robot.name,
        "controller": opts.controller,
        "plant": setup.kind,
        "rate_hz": opts.control_rate_hz,
        "disturbance": "4 sin(4 pi t) rad/s^2 on every axis (seed 000 Table 7)"
        if disturbance is not None
        else None,
        "axis_model": setup.axis_source,
        "samples": int(t.size),
        "duration_s": float(t[-1] - t[0]),
    }


def _run_assumptions(opts: VerifyOptions) -> list[str]:
    """The assumptions of the run itself (after the plant's, before the controller's)."""
    assumptions = [
        "hold start: integrators preloaded with the input holding the first reference sample"
    ]
    if opts.rate_hz is None and opts.control_rate_hz == DUAL_LOOP_RATE_HZ:
        assumptions.append(f"dual-loop rate {DUAL_LOOP_RATE_HZ:g} Hz (seed 001 gives none)")
    return assumptions

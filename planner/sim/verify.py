"""Verify joint references by simulating the controllers of seeds 000 and 001.

:func:`simulate_references` runs a sampled joint reference (e.g. a plan's ``trajectory.csv``)
through a plant of :mod:`planner.sim.plants` under a controller of :mod:`planner.sim.controllers` and
measures the tracking by forward kinematics of the simulated against the reference joints:

* ``"mdc"`` -- manifold deformation control, seed 000 eqs. 45-47 with the Table 7 conditions
  (250 Hz, c = 20, disturbance ``4 sin(4 pi t)``);
* ``"pid"`` -- the PID baseline.  On the per-axis plant: a parallel PID placing a triple pole at
  -100 rad/s on the identified plant (assumption, see :data:`PID_AXIS_POLE`).  On the rigid
  plant: seed 001's PID strategy, i.e. the dual loop's feedback gains (Table 1) without the
  internal error compensation ``Gc(s) = s`` and without the dynamic feedforward (seed 001 Sec. 5.2:
  "we set the parameters in the PID strategy to be the same as the feedback parameters");
* ``"dff"`` -- seed 001's dual loop (outer position PI, inner velocity P, ``Gc(s) = s``) with the
  linearised dynamic feedforward of eq. 13, identified as in seed 001 Sec. 4: a pre-run with the
  PID strategy, the recorded torque low-pass filtered, eq. 14 fitted per joint by LAD (exact LP)
  and by PSO (eqs. 15-16), the better of the two kept per joint.

:func:`write_tracking` writes ``tracking.csv``, ``tracking.json`` and two PNG plots;
:func:`seed001_trajectories` builds seed 001's two 2-second task trajectories for ``spray6``.

Assumptions that shape the numbers (each also next to its constant below)
--------------------------------------------------------------------------
* Dual-loop rate :data:`DUAL_LOOP_RATE_HZ` = 4 kHz.  Seed 001 gives no rate.  Table 1's joint 4
  (and joints 5.., which take joint 4's gains) has ``Kp = 2000 1/s``: the sampled outer loop is
  unstable for ``h Kp >= 1.46`` (:meth:`planner.controllers.DualLoop.outer_loop_spectral_radius`),
  so 1 kHz (``h Kp = 2``) is not possible; and the inner loop must be faster still (next item).
* Inner velocity loop.  Seed 001's ``Kv = 100`` acts on motor current in drive units; the
  cascade only reduces to the integrator the seed designs with (eq. 8) when the inner loop is much
  faster than the outer one.  Read as a bandwidth of 100 1/s, ``Kv = 100`` makes joints 2-4 of
  Table 1 unstable even in continuous time (Routh: the inner bandwidth must exceed
  ``1/T = Kp/2`` = 200-1000 1/s); read as N m s/rad it depends on the arm (on spray6 joints 2
  and 3 would be unstable).  The unit conversion ``J`` of :class:`~planner.controllers.DualLoop`
  is therefore chosen per joint so that the inner bandwidth is ``J Kv / m = 3 Kp`` with ``m`` the
  joint's mean inertia along the reference (:data:`INNER_LOOP_RATIO`); at 4 kHz this gives
  ``h * 3 * 2000 = 1.5 < 2`` for the fastest joint.  Joint coupling can still destabilise the
  decoupled sampled loop (suspended7's roll joints: the linearised loop needs about 16 kHz); the
  spectral radius of the linearised loop is reported, with a warning when it is >= 1.
* Rigid plant: viscous friction 0.01 s/rad and Coulomb friction 0.02 times the joint's torque limit
  (none when the robot file gives no limit), ``tanh`` smoothing 0.02 rad/s; RK4 sub-steps of at
  most 1 ms or midpoint sub-steps of at most 0.25 ms, whichever is cheaper (:func:`rigid_integrator`:
  midpoint at 4 kHz); gravity of the robot model; torques saturated at ``robot.torque_limit``.
* Hold start: the robot stood still at the first reference sample before ``t[0]`` under the same
  controller, so the integrators start with the holding input (gravity on the rigid plant,
  ``a1 q0 / b`` on the axis plant), as on a real cell; the plant starts on the reference.
* Axis plant without ``robot.axis_plant`` (puma-rail, rv2fb-rail, spray6): an equivalent
  decoupled axis per joint from the rigid model, ``y'' + (Fv/m) y' = u/m`` (``a1 = 0``,
  ``a2 = Fv/m``, ``b = 1/m``, ``u`` in N m or N), ``m`` the mean diagonal of the joint-space
  inertia (with armature) along the reference; gravity and coupling are left out.
* MDC on the rigid plant uses the same decoupled axis model with ``m`` scaled by
  ``kappa = min(1, 1 / max lambda(M(q)^-1 diag m))`` along the reference: the one-step law with
  its ``u_es`` estimator is stable only for a true-to-model gain ratio of about 0.07-1.29 (250 Hz,
  c = 20), and joint coupling pushes the plain diagonal beyond that.
* PID baseline on the axis plant: triple pole at -100 rad/s, or the fastest slower pole of
  :data:`PID_POLES` for which every sampled axis loop has spectral radius <= 0.98.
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

import json
import math
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final, Literal

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import CubicHermiteSpline
from scipy.linalg import expm

from planner.io.trajio import atomic_write_text
from planner.sim.controllers import (
    MDC,
    MDC_C,
    PID,
    DualLoop,
    Reference,
    Tracking,
    simulate,
    table1_gains,
)
from planner.sim.plants import (
    CONTROL_RATE_HZ,
    AxisPlant,
    Disturbance,
    RigidBodyPlant,
    table7_disturbance,
)
from robots.errors import InfeasibleError, InputError
from robots.model import Robot
from solvers.identification import (
    FILTER_CUTOFF_HZ,
    FitResult,
    lad_fit,
    lowpass,
    pick_better,
    pso_fit,
)

FloatArray = NDArray[np.float64]

__all__ = [
    "DUAL_LOOP_RATE_HZ",
    "MDC_RATE_HZ",
    "Verification",
    "VerifyOptions",
    "rigid_integrator",
    "seed001_trajectories",
    "simulate_references",
    "write_tracking",
]

CONTROLLERS: Final[tuple[str, ...]] = ("mdc", "pid", "dff")
PLANTS: Final[tuple[str, ...]] = ("axis", "rigid")

MDC_RATE_HZ: Final[float] = CONTROL_RATE_HZ  # seed 000 Table 7: control sampling rate 250 Hz
# assumption: 4 kHz for seed 001's dual loop (the seed gives no rate; Table 1's Kp = 2000 needs
# h Kp < 1.46 in the outer loop and h * INNER_LOOP_RATIO * Kp < 2 in the inner loop).
DUAL_LOOP_RATE_HZ: Final[float] = 4000.0
# assumption: inner velocity-loop bandwidth J Kv / m = 3 Kp per joint (continuous closed loop
# s^3 + 3 s^2 + 3 s + 1.5 in units of Kp: poles -1.79 and -0.60 +- 0.69j, damping 0.66).
INNER_LOOP_RATIO: Final[float] = 3.0
# assumption: the axis-plant PID baseline places a triple pole at -100 rad/s (a faster pole is
# unstable at 250 Hz on seed 000 Table 6, tests/test_control.py) or, where the sampled loop of an
# axis would not be stable with margin (spectral radius <= PID_RADIUS_MAX), the fastest of
# PID_POLES that is (e.g. 50 rad/s on the nearly undamped equivalent axes of the puma robots).
PID_AXIS_POLE: Final[float] = 100.0
PID_POLES: Final[tuple[float, ...]] = (
    PID_AXIS_POLE,
    70.0,
    50.0,
    35.0,
    25.0,
    18.0,
    12.0,
    8.0,
    5.0,
)  # rad/s, assumption
PID_RADIUS_MAX: Final[float] = 0.98  # assumption: stability margin of the sampled PID loop
# assumption: a joint error above 1 rad (1 m on a rail) is a diverged loop, not a tracking result.
DIVERGED_JOINT_ERROR: Final[float] = 1.0
# assumption: viscous friction per joint = 0.01 s/rad times its torque limit (N m s/rad), Coulomb
# friction = 0.02 times its torque limit (N m); zero when the robot gives no limit.
VISCOUS_PER_TORQUE: Final[float] = 0.01
COULOMB_PER_TORQUE: Final[float] = 0.02
COULOMB_VELOCITY: Final[float] = 0.02  # assumption: tanh smoothing of Coulomb friction, rad/s
RK4_MAX_SUBSTEP_S: Final[float] = (
    1e-3  # assumption: the plant's default accuracy at 250 Hz (4 x 1 ms)
)
# assumption: explicit-midpoint sub-steps of at most 0.25 ms; at 4 kHz (one sub-step, two aba calls
# instead of RK4's four) a closed loop differs from RK4 with four sub-steps by 7e-8 rad against a
# 2e-3 rad tracking error (tests/test_control.py::test_rigid_plant_midpoint_closed_loop_matches_rk4).
MIDPOINT_MAX_SUBSTEP_S: Final[float] = 0.25e-3
# assumption: the feedforward fit uses at most this many samples (the filtered torque is smooth
# below 20 Hz, so decimating a 4 kHz record to >= 1 kHz loses nothing and keeps the LP small).
FIT_MAX_SAMPLES: Final[int] = 2000
INERTIA_SAMPLES: Final[int] = 50  # samples of M(q) along the reference for the mean joint inertia

# --- seed 001 task trajectories on spray6 (Sec. 5.2: two 2-second high-speed trajectories) ---------
SEED001_DURATION_S: Final[float] = 2.0  # seed 001 Sec. 5.2: "Both ... took only 2 s to complete"
# assumption: the back-and-forth line, 0.335 m long, sloping down 0.1 m, out in 1 s and back in 1 s
# (peak TCP speed 1.875 * 0.335 m / 1 s = 0.63 m/s); joints 1-4 all move, as in seed 001 Fig. 12.
SEED001_LINE: Final[tuple[tuple[float, float, float], tuple[float, float, float]]] = (
    (0.45, 0.00, 0.25),
    (0.20, -0.20, 0.15),
)
# assumption: the circle, radius 0.10 m about (0.30, -0.15, 0.20) m, one turn in 2 s
# (peak TCP speed 1.875 * 2 pi * 0.1 m / 2 s = 0.59 m/s).
SEED001_CIRCLE_CENTER: Final[tuple[float, float, float]] = (0.30, -0.15, 0.20)
SEED001_CIRCLE_RADIUS: Final[float] = 0.10
# assumption: the spray gun points straight down (world -z) along both paths.
SEED001_TOOL_ROTATION: Final[FloatArray] = np.diag([1.0, -1.0, -1.0])


# ------------------------------------------------------------------------------------------------
# options and result
# ------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class VerifyOptions:
    """What to simulate.

    Attributes
    ----------
    controller
        ``"mdc"``, ``"pid"`` or ``"dff"`` (see the module docstring).
    plant
        ``"axis"`` (seed 000 eq. 41 per axis) or ``"rigid"`` (coupled rigid body); ``None``:
        ``"axis"`` for mdc/pid, ``"rigid"`` for dff.
    rate_hz
        Control rate, Hz; ``None``: 250 Hz for mdc (seed 000 Table 7) and for pid on the axis
        plant, :data:`DUAL_LOOP_RATE_HZ` for dff and for pid on the rigid plant (same gains).
    disturbance
        Apply seed 000 Table 7's ``4 sin(4 pi t)`` (rad/s^2) to every axis; ``None``: on for the
        axis plant, off for the rigid plant.
    rng_seed
        Seed of the PSO generator (dff).
    counts_per_rev
        Encoder counts per revolution (``None``: ideal measurement).
    """

    controller: str = "mdc"
    plant: str | None = None
    rate_hz: float | None = None
    disturbance: bool | None = None
    rng_seed: int = 0
    counts_per_rev: int | None = None

    def __post_init__(self) -> None:
        if self.controller not in CONTROLLERS:
            raise InputError(
                f"expected one of {CONTROLLERS}, found {self.controller!r}", where="controller"
            )
        if self.plant is not None and self.plant not in PLANTS:
            raise InputError(
                f"expected one of {PLANTS} or None, found {self.plant!r}", where="plant"
            )
        if self.rate_hz is not None:
            try:
                rate = float(self.rate_hz)
            except (TypeError, ValueError):
                raise InputError(
                    f"expected a positive number of Hz, found {self.rate_hz!r}", where="rate_hz"
                ) from None
            if not math.isfinite(rate) or rate <= 0.0:
                raise InputError(
                    f"expected a finite positive rate in Hz, found {self.rate_hz!r}",
                    where="rate_hz",
                )
        if self.disturbance is not None and not isinstance(self.disturbance, (bool, np.bool_)):
            raise InputError(
                f"expected True, False or None, found {self.disturbance!r}", where="disturbance"
            )
        if (
            isinstance(self.rng_seed, bool)
            or not isinstance(self.rng_seed, (int, np.integer))
            or self.rng_seed < 0
        ):
            raise InputError(
                f"expected a non-negative integer, found {self.rng_seed!r}", where="rng_seed"
            )
        if self.counts_per_rev is not None and (
            isinstance(self.counts_per_rev, bool)
            or not isinstance(self.counts_per_rev, (int, np.integer))
            or self.counts_per_rev <= 0
        ):
            raise InputError(
                f"expected a positive integer or None, found {self.counts_per_rev!r}",
                where="counts_per_rev",
            )

    @property
    def plant_kind(self) -> str:
        """The plant after defaults: ``"axis"`` or ``"rigid"``."""
        if self.plant is not None:
            return self.plant
        return "rigid" if self.controller == "dff" else "axis"

    @property
    def control_rate_hz(self) -> float:
        """The control rate after defaults, Hz."""
        if self.rate_hz is not None:
            return float(self.rate_hz)
        if self.controller == "mdc" or (self.controller == "pid" and self.plant_kind == "axis"):
            return MDC_RATE_HZ
        return DUAL_LOOP_RATE_HZ

    @property
    def with_disturbance(self) -> bool:
        """Whether the Table 7 disturbance is applied (after defaults)."""
        if self.disturbance is not None:
            return bool(self.disturbance)
        return self.plant_kind == "axis"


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
    """

    t: FloatArray
    q_ref: FloatArray
    q_meas: FloatArray
    tcp_err: FloatArray
    metrics: dict[str, Any]
    tracking: Tracking


# ------------------------------------------------------------------------------------------------
# input checks and resampling
# ------------------------------------------------------------------------------------------------
def _check_references(
    robot: Robot, t: ArrayLike, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Validate shapes, finiteness and strictly increasing time."""
    if not isinstance(robot, Robot):
        raise InputError(f"expected a robots.Robot, found {type(robot).__name__}", where="robot")
    try:
        tt = np.asarray(t, dtype=float)
    except (TypeError, ValueError):
        raise InputError("expected a numeric 1-D array of times in s", where="t") from None
    if tt.ndim != 1 or tt.size < 2:
        raise InputError(
            f"expected a 1-D array of at least 2 times in s, found shape {tt.shape}", where="t"
        )
    if not np.all(np.isfinite(tt)):
        raise InputError("expected finite times, found NaN or Inf", where="t")
    dt = np.diff(tt)
    if np.any(dt <= 0.0):
        k = int(np.argmax(dt <= 0.0))
        raise InputError(
            f"expected strictly increasing times, found t[{k + 1}] = {tt[k + 1]:.9g} s after "
            f"t[{k}] = {tt[k]:.9g} s",
            where="t",
        )
    out = []
    for name, arr in (("q", q), ("qd", qd), ("qdd", qdd)):
        try:
            a = np.asarray(arr, dtype=float)
        except (TypeError, ValueError):
            raise InputError(
                f"expected a numeric ({tt.size}, {robot.dof}) array", where=name
            ) from None
        if a.shape != (tt.size, robot.dof):
            raise InputError(
                f"expected shape ({tt.size}, {robot.dof}) for robot {robot.name!r}, found {a.shape}",
                where=name,
            )
        if not np.all(np.isfinite(a)):
            k = int(np.argmax(~np.all(np.isfinite(a), axis=1)))
            raise InputError(f"expected finite values, found NaN or Inf in row {k}", where=name)
        out.append(a)
    return tt, out[0], out[1], out[2]


def _resample(
    t: FloatArray, q: FloatArray, qd: FloatArray, qdd: FloatArray, h: float
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """The reference on the uniform grid ``t[0] + k h`` covering ``[t[0], t[-1]]``.

    Unchanged if ``t`` already is that grid.  Otherwise ``q``, ``q'`` come from a cubic Hermite
    spline through ``(t, q, qd)`` and ``q''`` is interpolated linearly (the Hermite spline's own
    second derivative jumps at every knot).  A last grid point beyond ``t[-1]`` (less than one
    period, e.g. a trajectory whose last step is shorter) is extrapolated, ``q''`` held.
    """
    dt = np.diff(t)
    tol = 1e-9 * max(1.0, float(np.max(np.abs(t))))
    if np.max(np.abs(dt - h)) <= tol:
        return t, q, qd, qdd
    n = int(math.ceil((t[-1] - t[0]) / h - 1e-9)) + 1
    tg = t[0] + h * np.arange(n)
    spline = CubicHermiteSpline(t, q, qd, axis=0, extrapolate=True)
    qg, qdg = spline(tg), spline(tg, 1)
    qddg = np.stack([np.interp(tg, t, qdd[:, j]) for j in range(q.shape[1])], axis=1)
    return tg, qg, qdg, qddg


# ------------------------------------------------------------------------------------------------
# plants
# ------------------------------------------------------------------------------------------------
class _RobotOrderPlant:
    """A :class:`~planner.plants.RigidBodyPlant` seen in robot joint order (rail last).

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

    def step(
        self,
        u: ArrayLike,
        t0: float,
        h: float,
        disturbance: Disturbance | None = None,
        *,
        checked: bool = False,
    ) -> None:
        # Table 7's disturbance is the same on every axis, so its order needs no mapping.
        self.plant.step(self._to(u), t0, h, disturbance, checked=checked)


def rigid_integrator(h: float) -> tuple[Literal["rk4", "midpoint"], int]:
    """Integrator and sub-steps for the rigid plant at control period ``h`` [s].

    RK4 with sub-steps of at most :data:`RK4_MAX_SUBSTEP_S` or the midpoint rule with sub-steps
    of at most :data:`MIDPOINT_MAX_SUBSTEP_S`, whichever calls ``pinocchio.aba`` fewer times
    (midpoint at 4 kHz, RK4 at 250 Hz); both are far more accurate than the tracking errors.
    """
    rk4 = max(1, int(math.ceil(h / RK4_MAX_SUBSTEP_S - 1e-9)))
    mid = max(1, int(math.ceil(h / MIDPOINT_MAX_SUBSTEP_S - 1e-9)))
    return ("midpoint", mid) if 2 * mid < 4 * rk4 else ("rk4", rk4)


def _torque_limit(robot: Robot) -> FloatArray:
    """Per-joint torque (force) limit in robot order, ``inf`` where unknown."""
    if robot.torque_limit is None:
        return np.full(robot.dof, np.inf)
    lim = np.asarray(robot.torque_limit, dtype=float)
    return np.where(np.isfinite(lim) & (lim > 0.0), lim, np.inf)


def _friction(robot: Robot) -> tuple[FloatArray, FloatArray]:
    """Assumed viscous [N m s/rad] and Coulomb [N m] friction per joint, robot order."""
    lim = _torque_limit(robot)
    known = np.isfinite(lim)
    viscous = np.where(known, VISCOUS_PER_TORQUE * np.where(known, lim, 0.0), 0.0)  # assumption
    coulomb = np.where(known, COULOMB_PER_TORQUE * np.where(known, lim, 0.0), 0.0)  # assumption
    return viscous, coulomb


def _inertia_samples(robot: Robot, q: FloatArray) -> FloatArray:
    """Joint-space inertia (with armature) at up to INERTIA_SAMPLES samples of ``q``, robot order.

    Returns shape ``(S, dof, dof)``.
    """
    model = robot.model
    data = model.createData()
    idx = np.unique(np.linspace(0, q.shape[0] - 1, min(INERTIA_SAMPLES, q.shape[0])).astype(int))
    mats = []
    for qi in robot.to_pinocchio(q[idx]):
        mp = pin.crba(model, data, qi)  # upper triangle; crba adds model.armature on the diagonal
        mp = np.triu(mp) + np.triu(mp, 1).T
        mats.append(mp)
    mp = np.stack(mats)
    # reorder rows and columns from pinocchio (kinematic) to robot order
    mr = np.swapaxes(robot.from_pinocchio(np.swapaxes(robot.from_pinocchio(mp), -1, -2)), -1, -2)
    diag = np.diagonal(mr, axis1=-2, axis2=-1)
    if not np.all(np.isfinite(mr)) or np.any(diag <= 0.0):
        raise InputError(
            f"expected a positive joint-space inertia on every joint, found diagonal "
            f"{diag.min(axis=0)!r} "
            "(check the robot's [[inertia]] and armature)",
            source=robot.source,
            where="inertia",
        )
    return mr


def _mean_inertia(mats: FloatArray) -> FloatArray:
    """Mean diagonal of inertia samples ``(S, dof, dof)`` (kg m^2, kg on a rail)."""
    return np.diagonal(mats, axis1=-2, axis2=-1).mean(axis=0)


def _decoupled_inertia(mats: FloatArray) -> tuple[FloatArray, float]:
    """Per-joint inertia for a decoupled controller on the coupled arm, and its scale ``kappa``.

    ``m = kappa * mean diag M`` with ``kappa = min(1, 1 / max_s lambda_max(M_s^-1 D))``, so that
    every eigenvalue of ``M(q)^-1 diag(m)`` along the reference is at most 1.  A one-step (dead-beat)
    law such as MDC eqs. 45-47 built on a per-axis model is only stable while the true-to-model
    gain ratio stays below about 1.29 at 250 Hz (c = 20, with the u_es estimator of eq. 46); the
    plain diagonal overshoots that where joints are strongly coupled (e.g. an SRS arm near
    its shoulder singularity, where joints 1 and 3 roll about almost the same axis).
    """
    d0 = _mean_inertia(mats)
    lam = np.linalg.eigvals(np.linalg.solve(mats, np.broadcast_to(np.diag(d0), mats.shape))).real
    kappa = float(min(1.0, 1.0 / float(np.max(lam))))
    return kappa * d0, kappa


def _gravity(robot: Robot, q0: FloatArray) -> FloatArray:
    """Gravity torque at ``q0`` (robot order), N m (N on the rail)."""
    model = robot.model
    data = model.createData()
    return robot.from_pinocchio(
        np.array(pin.computeGeneralizedGravity(model, data, robot.to_pinocchio(q0)))
    )


def _equivalent_axis(robot: Robot, m: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Axis model ``y'' + (Fv/m) y' = u/m`` per joint (a1, a2, b) for inertias ``m``, ``u`` in N m / N."""
    viscous, _ = _friction(robot)
    return np.zeros(robot.dof), viscous / m, 1.0 / m


def _axis_model(
    robot: Robot, q: FloatArray
) -> tuple[tuple[FloatArray, FloatArray, FloatArray], str]:
    """``(a1, a2, b)`` of eq. 41 per joint and where they came from."""
    ap = robot.axis_plant
    if ap is None:
        m = _mean_inertia(_inertia_samples(robot, q))
        return _equivalent_axis(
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


# ------------------------------------------------------------------------------------------------
# controllers
# ------------------------------------------------------------------------------------------------
class _Prepared:
    """A controller that starts from holding ``q_hold`` and optionally ignores the reference rate.

    Parameters
    ----------
    inner
        :class:`MDC`, :class:`PID` or :class:`DualLoop`.
    u_hold
        Input that held the plant at rest at ``q_hold`` before ``t[0]`` (plant units).
    q_hold
        First reference sample (rad, rail m).
    drop_reference_rate
        Pass ``q_ref' = q_ref'' = 0`` to ``inner``: turns the dual loop (without feedforward) into
        seed 001's PID strategy, i.e. removes ``Gc(s) = s``.
    """

    def __init__(
        self,
        inner: MDC | PID | DualLoop,
        u_hold: FloatArray,
        q_hold: FloatArray,
        drop_reference_rate: bool = False,
    ) -> None:
        self.inner = inner
        self.u_hold = u_hold
        self.q_hold = q_hold
        self.drop_reference_rate = drop_reference_rate
        self._zero = np.zeros_like(np.asarray(q_hold, dtype=float))

    def reset(self, h: float, n_axes: int) -> None:
        """Reset ``inner`` and load its integrator with the holding input."""
        c = self.inner
        c.reset(h, n_axes)
        self._zero = np.zeros(n_axes)
        if isinstance(c, DualLoop):
            # at rest on the reference: u = J Kv Kp I / T + G q  ->  I
            gain = c.inertia_ * c.kv_ * c.kp_ / c.ti_
            c.integral = (self.u_hold - c.ff_[2] * self.q_hold) / gain
        elif isinstance(c, PID):
            c.integral = np.divide(
                self.u_hold, c.ki, out=np.zeros_like(self.u_hold), where=c.ki != 0.0
            )
        elif isinstance(c, MDC):
            # at rest on the reference: u = a1 y / b + u_es
            c.u_es = self.u_hold - c.a1 * self.q_hold / c.b

    def command(
        self, k: int, y_meas: FloatArray, yd_meas: FloatArray | None, ref: Reference
    ) -> FloatArray:
        """The inner controller's command (reference rate removed if asked)."""
        if self.drop_reference_rate:
            ref = Reference(ref.q, self._zero, self._zero)
        return self.inner.command(k, y_meas, yd_meas, ref)


def _pid_radius(a1: FloatArray, a2: FloatArray, b: FloatArray, pole: float, h: float) -> FloatArray:
    """Spectral radius per axis of :meth:`PID.pole_placement` on eq. 41 sampled at ``h`` (ZOH).

    State ``[y, y', integral, filtered derivative, previous error]``, reference zero, the
    derivative filter ``tf = 2 h`` of :class:`~planner.controllers.PID`.
    """
    out = np.empty(a1.size)
    tf = 2.0 * h
    for i in range(a1.size):
        kp = (3.0 * pole**2 - a1[i]) / b[i]
        ki = pole**3 / b[i]
        kd = max((3.0 * pole - a2[i]) / b[i], 0.0)
        e = expm(np.array([[0.0, 1.0, 0.0], [-a1[i], -a2[i], b[i]], [0.0, 0.0, 0.0]]) * h)
        phi, gam = e[:2, :2], e[:2, 2]
        cl = np.zeros((5, 5))
        for j in range(5):  # the loop is linear: build its matrix column by column
            y, yd, integ, der, e_prev = np.eye(5)[j]
            err = -y
            der_n = (tf * der + err - e_prev) / (tf + h)
            int_n = integ + h * err
            u = kp * err + ki * int_n + kd * der_n
            z = phi @ np.array([y, yd]) + gam * u
            cl[:, j] = [z[0], z[1], int_n, der_n, err]
        out[i] = np.max(np.abs(np.linalg.eigvals(cl)))
    return out


def _pid_pole(a1: FloatArray, a2: FloatArray, b: FloatArray, h: float) -> float:
    """The fastest pole of :data:`PID_POLES` whose sampled loop is stable with margin on every axis."""
    for pole in PID_POLES:
        if np.all(_pid_radius(a1, a2, b, pole, h) <= PID_RADIUS_MAX):
            return pole
    raise InfeasibleError(
        f"no PID pole in {PID_POLES} rad/s gives a stable sampled loop at {1.0 / h:g} Hz; "
        "raise rate_hz"
    )


def _dual_loop_inertia(nominal: FloatArray) -> FloatArray:
    """``J`` per joint such that the inner bandwidth ``J Kv / m`` is ``INNER_LOOP_RATIO Kp``."""
    kv, kp, _ = table1_gains(nominal.size)  # seed 001 Table 1 (joints 5.. assumed)
    return INNER_LOOP_RATIO * kp * nominal / kv


def _dual_loop_radius(
    inv_mass: FloatArray, a1: FloatArray, damping: FloatArray, inertia: FloatArray, h: float
) -> float:
    """Largest spectral radius of the linearised sampled dual loop over reference samples.

    Plant per sample ``q'' = -A1 q - D q' + B u`` (``B = M(q)^-1``, ``D = M^-1 Fv``, ``A1 = 0`` on the
    rigid plant without the gravity gradient and Coriolis terms; diagonal on the axis plant),
    zero-order hold at ``h``; controller :class:`~planner.controllers.DualLoop` with Table 1 gains
    and ``J = inertia``; reference zero.  ``< 1`` means the loop is stable at this rate.

    Parameters
    ----------
    inv_mass, damping
        ``(S, n, n)`` input and damping matrices per sample.
    a1
        ``(n,)`` stiffness per axis (1/s^2).
    inertia
        ``(n,)`` the loop's ``J``.
    h
        Control period, s.
    """
    n = inertia.size
    kv, kp, ti = table1_gains(n)  # seed 001 Table 1 (joints 5.. assumed)
    gain = inertia * kv
    k = np.zeros((n, 3 * n))  # u = J Kv (Kp (e (1 + h/T) + I/T) - q'), e = -q
    k[:, :n] = np.diag(-gain * kp * (1.0 + h / ti))
    k[:, n : 2 * n] = np.diag(-gain)
    k[:, 2 * n :] = np.diag(gain * kp / ti)
    worst = 0.0
    for b, d in zip(inv_mass, damping):
        aug = np.zeros((3 * n, 3 * n))
        aug[:n, n : 2 * n] = np.eye(n)
        aug[n : 2 * n, :n] = -np.diag(a1)
        aug[n : 2 * n, n : 2 * n] = -d
        aug[n : 2 * n, 2 * n :] = b
        e = expm(aug * h)
        cl = np.zeros((3 * n, 3 * n))
        cl[: 2 * n, : 2 * n] = e[: 2 * n, : 2 * n]
        cl[: 2 * n] += e[: 2 * n, 2 * n :] @ k
        cl[2 * n :, :n] = -h * np.eye(n)
        cl[2 * n :, 2 * n :] = np.eye(n)
        worst = max(worst, float(np.max(np.abs(np.linalg.eigvals(cl)))))
    return worst


@dataclass(frozen=True)
class _Identified:
    fit: FitResult
    lad: FitResult
    pso: FitResult
    prerun: Tracking
    stride: int


def _identify(
    plant: Any,
    prerun_controller: _Prepared,
    t: FloatArray,
    q: FloatArray,
    qd: FloatArray,
    qdd: FloatArray,
    disturbance: Disturbance | None,
    rng_seed: int,
) -> _Identified:
    """Seed 001 Sec. 4: PID pre-run, filtered torque, LAD and PSO fits of eq. 14, the better kept."""
    pre = simulate(plant, prerun_controller, t, q, qd, qdd, disturbance=disturbance)
    h = float(t[1] - t[0])
    tau = lowpass(pre.u_applied, h, FILTER_CUTOFF_HZ)  # zero-phase: the fit sees no filter lag
    stride = max(1, int(math.ceil(t.size / FIT_MAX_SAMPLES)))
    sl = slice(None, None, stride)
    lad = lad_fit(q[sl], qd[sl], qdd[sl], tau[sl])
    pso = pso_fit(q[sl], qd[sl], qdd[sl], tau[sl], np.random.default_rng(rng_seed))
    return _Identified(fit=pick_better(lad, pso), lad=lad, pso=pso, prerun=pre, stride=stride)


# ------------------------------------------------------------------------------------------------
# the verification
# ------------------------------------------------------------------------------------------------
def _check_spans(spans: Sequence[tuple[float, float]] | None, t: FloatArray) -> FloatArray:
    """Boolean mask of the samples inside any span (all samples for ``None``)."""
    if spans is None:
        return np.ones(t.size, dtype=bool)
    try:
        s = np.asarray(spans, dtype=float)
    except (TypeError, ValueError):
        raise InputError("expected a sequence of (t0, t1) pairs in s", where="spans") from None
    if s.size == 0:
        raise InputError("expected at least one (t0, t1) pair, found none", where="spans")
    if s.ndim != 2 or s.shape[1] != 2:
        raise InputError(f"expected shape (k, 2), found {s.shape}", where="spans")
    if not np.all(np.isfinite(s)) or np.any(s[:, 1] < s[:, 0]):
        raise InputError("expected finite pairs with t0 <= t1", where="spans")
    mask = np.any(
        (t[:, None] >= s[None, :, 0] - 1e-12) & (t[:, None] <= s[None, :, 1] + 1e-12), axis=1
    )
    if not mask.any():
        raise InputError(
            f"expected spans overlapping the trajectory [{t[0]:g}, {t[-1]:g}] s, found none inside",
            where="spans",
        )
    return mask


def _fit_summary(ident: _Identified) -> dict[str, Any]:
    return {
        "lad_objective": [float(x) for x in ident.lad.objective],
        "pso_objective": [float(x) for x in ident.pso.objective],
        "chosen": list(ident.fit.method),
        "coefficients_MVG": [[float(x) for x in row] for row in ident.fit.coef],
        "prerun_mean_abs_joint_error": [float(x) for x in ident.prerun.mean_abs_error],
        "fit_samples": int(math.ceil(ident.prerun.t.size / ident.stride)),
        "objective_units": "plant input (N m, N on a rail; eq. 41 units on the axis plant)",
    }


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
        Spraying strokes ``[(t0, t1), ...]`` in s over which the speed error is averaged;
        ``None``: the whole trajectory.

    Returns
    -------
    Verification
        ``metrics`` holds: ``controller``, ``plant``, ``rate_hz``, ``disturbance``,
        ``axis_model`` (axis plant / MDC model source), ``max_abs_error_mm`` ``{x, y, z}`` (largest
        absolute TCP error per world axis, as seed 000 Table 8), ``mean_tcp_error_mm``,
        ``max_tcp_error_mm`` (Euclidean), ``max_joint_error_deg`` and ``mean_joint_error_deg``
        (per joint; mm on a prismatic joint, see ``joint_error_units``),
        ``mean_speed_error_mm_s`` (mean ``| |v_meas| - |v_ref| |`` of the TCP over ``spans``),
        ``mean_signed_speed_error_mm_s`` (mean of ``|v_meas| - |v_ref|``), ``feedforward``
        (dff: LAD and PSO objectives of eq. 14 per joint, the chosen method and ``M, V, G``),
        ``dual_loop_spectral_radius`` (pid on the rigid plant and dff: the largest spectral radius
        of the linearised sampled loop over the reference, < 1 stable),
        ``torque_saturation_fraction`` (rigid plant: share of samples with a joint at its torque
        limit), ``warnings``,
        ``realtime_factor`` (simulated s per wall-clock s of the final run), ``wall_time_s``
        (everything, identification included) and ``assumptions``.

    Raises
    ------
    InputError
        Wrong shapes, non-finite values, non-increasing ``t``, bad ``spans``, a robot file
        whose axis plant or inertias are unusable.
    InfeasibleError
        The closed loop diverged, or the dual loop's gains are unstable at the chosen rate.
    """
    start = time.perf_counter()
    opts = VerifyOptions() if options is None else options
    if not isinstance(opts, VerifyOptions):
        raise InputError(
            f"expected VerifyOptions or None, found {type(opts).__name__}", where="options"
        )
    tt, qq, qqd, qqdd = _check_references(robot, t, q, qd, qdd)
    rate = opts.control_rate_hz
    h = 1.0 / rate
    if (tt[-1] - tt[0]) < 2.0 * h:
        raise InputError(
            f"expected a trajectory of at least two control periods ({2 * h:g} s), found "
            f"{tt[-1] - tt[0]:g} s",
            where="t",
        )
    tt, qr, qdr, qddr = _resample(tt, qq, qqd, qqdd, h)
    mask = _check_spans(spans, tt)
    plant_kind = opts.plant_kind
    dist = (
        table7_disturbance() if opts.with_disturbance else None
    )  # seed 000 Table 7: 4 sin(4 pi t)
    q0 = qr[0]
    assumptions: list[str] = []

    if plant_kind == "axis":
        (a1, a2, b), axis_source = _axis_model(robot, qr)
        plant: Any = AxisPlant(a1, a2, b, counts_per_rev=opts.counts_per_rev)
        model_axis = (a1, a2, b)
        nominal = 1.0 / np.abs(b)  # input per unit acceleration: the axis plant's "inertia"
        u_hold = a1 * q0 / b
        u_limit = None
        lin = (np.diag(b)[None], a1, np.diag(a2)[None])
        if robot.axis_plant is None:
            assumptions.append(
                "axis plant: equivalent decoupled axis y'' + (Fv/m) y' = u/m from the rigid model "
                "(gravity and coupling left out)"
            )
    else:
        lim = _torque_limit(robot)
        viscous, coulomb = _friction(robot)
        integrator, substeps = rigid_integrator(h)
        rigid = RigidBodyPlant(
            robot.model,  # carries robot.armature and the model's gravity
            viscous=robot.to_pinocchio(viscous),
            coulomb=robot.to_pinocchio(coulomb),
            coulomb_velocity=COULOMB_VELOCITY,
            torque_limit=robot.to_pinocchio(lim),
            integrator=integrator,
            substeps=substeps,
            counts_per_rev=opts.counts_per_rev,
        )
        plant = _RobotOrderPlant(rigid, robot)
        mats = _inertia_samples(robot, qr)
        nominal = _mean_inertia(mats)
        inv_m = np.linalg.inv(mats)
        lin = (inv_m, np.zeros(robot.dof), inv_m * viscous[None, None, :])  # M^-1, A1 = 0, M^-1 Fv
        m_dec, kappa = _decoupled_inertia(mats)
        model_axis = _equivalent_axis(robot, m_dec)  # used by MDC only
        if opts.controller == "mdc":
            axis_source = (
                f"MDC model: decoupled axis y'' + (Fv/m) y' = u/m from the rigid model, "
                f"m = {kappa:.3g} x mean diag M (coupling margin)"
            )
        else:
            axis_source = "none (dual loop on the rigid plant)"
        u_hold = np.clip(_gravity(robot, q0), -lim, lim)
        u_limit = lim
        assumptions.append(
            f"rigid plant: viscous {VISCOUS_PER_TORQUE} s/rad and Coulomb {COULOMB_PER_TORQUE} "
            f"x torque limit, tanh {COULOMB_VELOCITY} rad/s"
        )
    assumptions.append(
        "hold start: integrators preloaded with the input holding the first reference sample"
    )
    if opts.rate_hz is None and opts.control_rate_hz == DUAL_LOOP_RATE_HZ:
        assumptions.append(f"dual-loop rate {DUAL_LOOP_RATE_HZ:g} Hz (seed 001 gives none)")

    ident: _Identified | None = None
    warnings: list[str] = []
    radius: float | None = None
    if opts.controller == "mdc":
        a1m, a2m, bm = model_axis
        ctrl = _Prepared(
            MDC(a1m, a2m, bm, c=MDC_C, u_limit=u_limit), u_hold, q0
        )  # seed 000 Table 7: c = 20
    elif opts.controller == "pid" and plant_kind == "axis":
        a1m, a2m, bm = model_axis
        pole = _pid_pole(a1m, a2m, bm, h)
        ctrl = _Prepared(PID.pole_placement(a1m, a2m, bm, pole, u_limit=u_limit), u_hold, q0)
        assumptions.append(f"PID baseline: triple pole at -{pole:g} rad/s")
    else:
        inertia = _dual_loop_inertia(nominal)
        assumptions.append(
            f"dual loop: Table 1 gains, inner bandwidth J Kv / m = {INNER_LOOP_RATIO:g} Kp"
        )
        radius = _dual_loop_radius(lin[0], lin[1], lin[2], inertia, h)
        if radius >= 1.0:
            # joint coupling (off-diagonal inertia) can destabilise the decoupled sampled loop even
            # when every joint alone is stable; the nonlinear run may still stay bounded (friction)
            warnings.append(
                f"the linearised sampled dual loop is unstable at {rate:g} Hz on this reference "
                f"(spectral radius {radius:.3f}, joint coupling); raise rate_hz"
            )
        seed_pid = _Prepared(
            DualLoop(inertia=inertia, u_limit=u_limit), u_hold, q0, drop_reference_rate=True
        )
        if opts.controller == "pid":
            ctrl = seed_pid
        else:
            if tt.size <= 30:
                raise InputError(
                    f"expected more than 30 control samples to identify the feedforward, found "
                    f"{tt.size}",
                    where="t",
                )
            ident = _identify(plant, seed_pid, tt, qr, qdr, qddr, dist, int(opts.rng_seed))
            ff = ident.fit
            loop = DualLoop(inertia=inertia, u_limit=u_limit).with_feedforward(ff.m, ff.v, ff.g)
            ctrl = _Prepared(loop, u_hold, q0)

    run = simulate(plant, ctrl, tt, qr, qdr, qddr, disturbance=dist)
    worst = np.max(np.abs(run.error), axis=0)
    if np.any(worst > DIVERGED_JOINT_ERROR):
        j = int(np.argmax(worst))
        raise InfeasibleError(
            f"closed loop diverged: {opts.controller} on the {plant_kind} plant at {rate:g} Hz "
            f"left "
            f"joint {robot.joint_names[j]} {worst[j]:.3g} {'rad' if robot.revolute[j] else 'm'} "
            "off the reference"
        )
    metrics = _metrics(robot, run, qr, mask)
    saturated: float | None = None
    if plant_kind == "rigid":
        at_limit = np.abs(run.u_applied) >= (1.0 - 1e-9) * _torque_limit(robot)
        saturated = float(np.mean(np.any(at_limit, axis=1)))
        if saturated > 0.0:
            names = [robot.joint_names[j] for j in np.flatnonzero(at_limit.any(axis=0))]
            warnings.append(
                f"torque limit reached in {100 * saturated:.1f} % of the samples (joints "
                f"{', '.join(names)}): the reference asks more than the actuators give"
            )
    metrics = {
        "robot": robot.name,
        "controller": opts.controller,
        "plant": plant_kind,
        "rate_hz": rate,
        "disturbance": "4 sin(4 pi t) rad/s^2 on every axis (seed 000 Table 7)"
        if dist is not None
        else None,
        "axis_model": axis_source,
        "samples": int(tt.size),
        "duration_s": float(tt[-1] - tt[0]),
        **metrics,
        "feedforward": None if ident is None else _fit_summary(ident),
        "dual_loop_spectral_radius": radius,
        "torque_saturation_fraction": saturated,
        "warnings": warnings,
        "realtime_factor": float(run.realtime_factor),
        "wall_time_s": float(time.perf_counter() - start),
        "assumptions": assumptions,
    }
    tcp_err = metrics.pop("_tcp_err")
    return Verification(
        t=tt, q_ref=qr, q_meas=run.q_true, tcp_err=tcp_err, metrics=metrics, tracking=run
    )


def _metrics(robot: Robot, run: Tracking, q_ref: FloatArray, mask: FloatArray) -> dict[str, Any]:
    """TCP and joint error metrics (mm, deg, mm/s) of a run against its reference."""
    t = run.t
    p_ref = robot.fk(q_ref)[..., :3, 3]
    p_meas = robot.fk(run.q_true)[..., :3, 3]
    err = p_meas - p_ref
    dist = np.linalg.norm(err, axis=1)
    rev = robot.revolute
    scale = np.where(rev, 180.0 / np.pi, 1e3)
    jerr = np.abs(run.q_true - q_ref) * scale
    # TCP speed by central differences of the positions (both treated alike)
    v_ref = np.linalg.norm(np.gradient(p_ref, t, axis=0), axis=1)
    v_meas = np.linalg.norm(np.gradient(p_meas, t, axis=0), axis=1)
    dv = (v_meas - v_ref)[mask]
    return {
        "max_abs_error_mm": {
            ax: float(1e3 * np.max(np.abs(err[:, i]))) for i, ax in enumerate("xyz")
        },
        "mean_tcp_error_mm": float(1e3 * dist.mean()),
        "max_tcp_error_mm": float(1e3 * dist.max()),
        "max_joint_error_deg": [float(x) for x in jerr.max(axis=0)],
        "mean_joint_error_deg": [float(x) for x in jerr.mean(axis=0)],
        "joint_error_units": ["deg" if r else "mm" for r in rev],
        "mean_speed_error_mm_s": float(1e3 * np.mean(np.abs(dv))),
        "mean_signed_speed_error_mm_s": float(1e3 * np.mean(dv)),
        "_tcp_err": err,
    }


# ------------------------------------------------------------------------------------------------
# output files
# ------------------------------------------------------------------------------------------------
def write_tracking(
    simdir: str | os.PathLike[str], verification: Verification, robot: Robot
) -> list[Path]:
    """Write ``tracking.csv``, ``tracking.json`` and the error plots into ``simdir``.

    ``tracking.csv``: a ``#`` comment with the units, the header ``t,q1_ref,...,qN_ref,q1,...,qN``
    and one row per control sample (s; rad, rail m; ``%.9g``).  ``tracking.json``: the metrics.
    PNGs (``tracking_error.png``, ``joint_errors.png``) via :mod:`planner.io.plots`, skipped if that
    module cannot be imported.  Every file is written atomically.

    Parameters
    ----------
    simdir
        Output directory (created if missing).
    verification
        Result of :func:`simulate_references`.
    robot
        The robot simulated (joint names and kinds for the plot).

    Returns
    -------
    list[pathlib.Path]
        The files written.
    """
    if not isinstance(verification, Verification):
        raise InputError(
            f"expected a Verification, found {type(verification).__name__}", where="verification"
        )
    if not isinstance(robot, Robot) or robot.dof != verification.q_ref.shape[1]:
        raise InputError(
            f"expected the robot of the verification ({verification.q_ref.shape[1]} joints)",
            where="robot",
        )
    out = Path(os.fspath(simdir))
    if out.exists() and not out.is_dir():
        raise InputError("expected a directory, found a file", source=str(out))
    out.mkdir(parents=True, exist_ok=True)
    n = robot.dof
    v = verification
    header = ",".join(["t"] + [f"q{j + 1}_ref" for j in range(n)] + [f"q{j + 1}" for j in range(n)])
    m = v.metrics
    comment = (
        f"# sprayplan tracking; robot={robot.name}; controller={m.get('controller')}; plant={m.get('plant')}; "
        f"rate={m.get('rate_hz')} Hz; t [s], qj_ref reference and qj simulated joint [rad, rail m]"
    )
    rows = np.column_stack([v.t, v.q_ref, v.q_meas])
    body = "\n".join(",".join(f"{x:.9g}" for x in row) for row in rows)
    written = []
    csv_path = out / "tracking.csv"
    atomic_write_text(csv_path, f"{comment}\n{header}\n{body}\n")
    written.append(csv_path)
    json_path = out / "tracking.json"
    atomic_write_text(json_path, json.dumps(m, indent=2, allow_nan=False) + "\n")
    written.append(json_path)
    from planner.io import plots

    title = f"{robot.name}: TCP tracking error ({m.get('controller')}, {m.get('plant')} plant)"
    written.append(plots.plot_tracking_error(out / "tracking_error.png", v.t, v.tcp_err, title))
    written.append(
        plots.plot_joint_errors(
            out / "joint_errors.png",
            v.t,
            v.q_meas - v.q_ref,
            list(robot.joint_names),
            robot.revolute,
        )
    )
    return written


# ------------------------------------------------------------------------------------------------
# seed 001 task trajectories
# ------------------------------------------------------------------------------------------------
def _min_jerk(s: FloatArray) -> FloatArray:
    """Quintic rest-to-rest time law ``10 s^3 - 15 s^4 + 6 s^5`` on ``[0, 1]``."""
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10.0 - 15.0 * s + 6.0 * s**2)


def _joint_path(
    robot: Robot, t: FloatArray, p: FloatArray, rot: FloatArray, name: str
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """IK of TCP positions ``p`` (M, 3) with fixed orientation on one branch; rates by differences."""
    poses = np.broadcast_to(np.eye(4), (p.shape[0], 4, 4)).copy()
    poses[:, :3, :3] = rot
    poses[:, :3, 3] = p
    sols = robot.ik_all(poses, None)  # (M, branches, dof); NaN rows outside the limits
    valid = ~np.isnan(sols).any(axis=2)
    order = []
    for b in np.flatnonzero(valid.all(axis=0)):
        # the most dexterous branch at the start: largest smallest singular value of J
        order.append(
            (-float(np.linalg.svd(robot.jacobian(sols[0, b]), compute_uv=False).min()), int(b))
        )
    h = float(t[1] - t[0])
    for _, b in sorted(order):
        q = sols[:, b, :].copy()
        q[:, robot.revolute] = np.unwrap(q[:, robot.revolute], axis=0)
        if not robot.within_limits(q).all():
            continue
        if np.max(np.abs(np.diff(q, axis=0))) > 0.05:  # a branch flip, not a motion
            continue
        qd = np.gradient(q, h, axis=0, edge_order=2)
        qdd = np.gradient(qd, h, axis=0, edge_order=2)
        return t, q, qd, qdd
    raise InfeasibleError(
        f"seed 001 {name} trajectory: no IK branch of robot {robot.name!r} stays continuous "
        "and within its limits along the whole path"
    )


def seed001_trajectories(
    robot: Robot, rate_hz: float = DUAL_LOOP_RATE_HZ
) -> dict[str, tuple[FloatArray, FloatArray, FloatArray, FloatArray]]:
    """Seed 001's two 2-second high-speed task trajectories (Sec. 5.2), in simulation.

    ``"line"``: back and forth along :data:`SEED001_LINE` (1 s out, 1 s back); ``"circle"``: one
    turn of :data:`SEED001_CIRCLE_RADIUS` about :data:`SEED001_CIRCLE_CENTER`.  Both with the gun
    pointing down, a quintic rest-to-rest time law per leg, closed-form IK
    (``robot.ik_all(T, None)``) on one branch held along the path (the most dexterous one at the
    start that stays continuous), rates and accelerations by second-order central differences.
    Sizes and placement are assumptions (the seed shows them only in Figs. 12-13) chosen inside the
    reach of ``spray6``.

    Parameters
    ----------
    robot
        A robot without redundancy (``spray6``).
    rate_hz
        Sample rate, Hz (default :data:`DUAL_LOOP_RATE_HZ`).

    Returns
    -------
    dict
        ``{"line": (t, q, qd, qdd), "circle": (t, q, qd, qdd)}``, ``t`` (M,) s, the rest (M, dof).

    Raises
    ------
    InputError
        A robot with redundancy, a bad rate.
    InfeasibleError
        The paths leave the robot's reach or limits.
    """
    if not isinstance(robot, Robot):
        raise InputError(f"expected a robots.Robot, found {type(robot).__name__}", where="robot")
    if robot.redundancy is not None:
        raise InputError(
            f"expected a robot without redundancy (spray6), found {robot.name!r} "
            f"({robot.redundancy})",
            where="robot",
        )
    rate = float(rate_hz)
    if not math.isfinite(rate) or rate <= 0.0:
        raise InputError(
            f"expected a finite positive rate in Hz, found {rate_hz!r}", where="rate_hz"
        )
    dur = SEED001_DURATION_S
    n = int(round(dur * rate)) + 1
    t = np.linspace(0.0, dur, n)
    a, b = np.array(SEED001_LINE[0]), np.array(SEED001_LINE[1])
    half = 0.5 * dur
    s = np.where(t <= half, _min_jerk(t / half), 1.0 - _min_jerk((t - half) / half))
    line = a + s[:, None] * (b - a)
    phi = 2.0 * np.pi * _min_jerk(t / dur)
    c = np.array(SEED001_CIRCLE_CENTER)
    circle = c + SEED001_CIRCLE_RADIUS * np.stack(
        [np.cos(phi), np.sin(phi), np.zeros_like(phi)], axis=1
    )
    return {
        "line": _joint_path(robot, t, line, SEED001_TOOL_ROTATION, "line"),
        "circle": _joint_path(robot, t, circle, SEED001_TOOL_ROTATION, "circle"),
    }

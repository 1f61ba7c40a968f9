"""Plants that a joint reference is simulated through.

Two plants, both stepped once per control period with the command held (zero-order hold):

* :class:`AxisPlant` -- the identified, decoupled per-axis plant of seed 000 eq. 41,
  ``y'' + a2 y' + a1 y = b u (+ d)``, integrated *exactly* between control samples with
  the matrix exponential of an augmented linear system (the state, the held input, a
  first-order-hold of a generic disturbance and a sinusoidal exosystem).
* :class:`RigidBodyPlant` -- a coupled rigid-body arm from a pinocchio ``Model``
  (``pinocchio.aba``), with rotor inertia (armature), viscous and smooth Coulomb friction,
  torque saturation and the model's gravity, integrated with fixed sub-steps of RK4 or of the
  explicit midpoint rule.

Both plants share one small interface used by :func:`planner.controllers.simulate`:
``reset(q0, qd0)``, ``measure() -> (q, qd)``, ``position`` (the exact position),
``applied_input(u) -> u_applied`` (also for a stack of commands) and
``step(u, t0, h, disturbance, checked=False)``.

Units: joint positions rad, rates rad/s, time s.  The axis plant's input ``u`` is the input
of seed 000 eq. 41 (``b u`` is an acceleration in rad/s^2; the seed does not name the
physical unit of ``u``).  The rigid plant's input is a joint torque in N m.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Final, Literal

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import expm

from planner.conventions import DEFAULT_RATE_HZ
from robots.errors import InputError

FloatArray = NDArray[np.float64]

# --- seed 000 Table 6: identified per-axis plant parameters of eq. 41 --------------------------
# Columns: a1 [1/s^2], a2 [1/s], b [(rad/s^2) per unit u]; rows: axes 1..7.
# seed 000 Table 6, "The origin position" rows.
AXIS_TABLE6_ORIGIN: Final[FloatArray] = np.array(
    [
        [27.49, 51.61, 11040.38],
        [30.27, 118.80, 12778.80],
        [32.08, 172.41, 15161.34],
        [26.85, 199.16, 13076.1],
        [24.96, 212.36, 9965.6],
        [10.11, 82.94, 5278.8],
        [9.80, 109.18, 5843.03],
    ]
)
# seed 000 Table 6, "Another position" rows.  (Axis 6 there repeats axis 7's origin a2 and b,
# 109.18 and 5843.03 -- probably a copy slip in the seed, kept as printed.)
AXIS_TABLE6_OTHER: Final[FloatArray] = np.array(
    [
        [47.82, 336.44, 21973.4],
        [28.41, 71.96, 2078.33],
        [30.83, 262.84, 16473.30],
        [24.09, 287.34, 12901.37],
        [25.44, 240.94, 13842.1],
        [14.83, 109.18, 5843.03],
        [11.89, 115.27, 9083.61],
    ]
)
# seed 000 Table 6, "The average values" rows -- the parameters the seed (and this project) uses.
AXIS_TABLE6: Final[FloatArray] = np.array(
    [
        [37.66, 194.03, 16506.89],
        [29.34, 95.38, 7428.57],
        [31.46, 217.635, 15817.32],
        [25.47, 243.25, 12988.74],
        [25.20, 226.65, 11433.49],
        [12.47, 96.06, 5560.92],
        [10.85, 112.23, 7463.32],
    ]
)

CONTROL_RATE_HZ: Final[float] = DEFAULT_RATE_HZ  # seed 000 Table 7: control sampling rate 250 Hz


# ------------------------------------------------------------------------------------------------
# validation helpers (shared with planner.sim.controllers)
# ------------------------------------------------------------------------------------------------
def axis_vector(name: str, value: ArrayLike, n: int) -> FloatArray:
    """Broadcast a scalar or per-axis value to a finite float vector of length ``n``.

    Parameters
    ----------
    name
        Argument name used in the error message.
    value
        Scalar or array of shape ``(n,)``.
    n
        Number of axes.

    Returns
    -------
    numpy.ndarray
        Float array of shape ``(n,)`` (a fresh copy).

    Raises
    ------
    InputError
        If the value is not broadcastable to ``(n,)`` or not finite.
    """
    arr = np.asarray(value, dtype=float)
    if arr.ndim > 1 or (arr.ndim == 1 and arr.shape[0] not in (1, n)):
        raise InputError(
            f"expected a scalar or an array of shape ({n},), found shape {arr.shape}", where=name
        )
    if not np.all(np.isfinite(arr)):
        raise InputError(f"expected finite values, found {arr!r}", where=name)
    return np.array(np.broadcast_to(arr, (n,)), dtype=float)


def _limit_vector(name: str, value: ArrayLike | None, n: int) -> FloatArray:
    """Per-axis positive limit; ``None`` or ``inf`` means unlimited."""
    if value is None:
        return np.full(n, np.inf)
    arr = np.asarray(value, dtype=float)
    if arr.ndim > 1 or (arr.ndim == 1 and arr.shape[0] not in (1, n)):
        raise InputError(
            f"expected a scalar or an array of shape ({n},), found shape {arr.shape}", where=name
        )
    if np.any(np.isnan(arr)) or np.any(arr <= 0.0):
        raise InputError(f"expected positive limits (inf allowed), found {arr!r}", where=name)
    return np.array(np.broadcast_to(arr, (n,)), dtype=float)


def _positive_scalar(name: str, value: float) -> float:
    v = float(value)
    if not np.isfinite(v) or v <= 0.0:
        raise InputError(f"expected a finite positive number, found {value!r}", where=name)
    return v


def _check_state(name: str, value: ArrayLike, n: int) -> FloatArray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (n,):
        raise InputError(f"expected shape ({n},), found {arr.shape}", where=name)
    if not np.all(np.isfinite(arr)):
        raise InputError(f"expected finite values, found {arr!r}", where=name)
    return arr.copy()


def _quantise(q: FloatArray, resolution: float | None) -> FloatArray:
    if resolution is None:
        return q.copy()
    return np.round(q / resolution) * resolution


# ------------------------------------------------------------------------------------------------
# disturbances
# ------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SineDisturbance:
    """A sinusoidal disturbance ``d(t) = amplitude * sin(omega t + phase)`` per axis.

    The axis plant integrates this disturbance exactly (sinusoidal exosystem inside the
    matrix exponential); other callables are integrated with a first-order hold.

    Parameters
    ----------
    amplitude
        Scalar or per-axis amplitude.  Unit: rad/s^2 when entered as an acceleration,
        units of ``u`` when entered at the plant input, N m when entered as a torque.
    omega
        Angular frequency, rad/s (one for all axes).
    phase
        Scalar or per-axis phase, rad.
    """

    amplitude: ArrayLike = 4.0
    omega: float = 4.0 * np.pi
    phase: ArrayLike = 0.0

    def __post_init__(self) -> None:
        amp = np.atleast_1d(np.asarray(self.amplitude, dtype=float))
        ph = np.atleast_1d(np.asarray(self.phase, dtype=float))
        if (
            amp.ndim != 1
            or ph.ndim != 1
            or not (np.all(np.isfinite(amp)) and np.all(np.isfinite(ph)))
        ):
            raise InputError(
                f"expected finite scalars or 1-D arrays, found amplitude {amp!r}, phase {ph!r}",
                where="SineDisturbance",
            )
        if not np.isfinite(float(self.omega)):
            raise InputError(
                f"expected a finite angular frequency, found {self.omega!r}", where="omega"
            )
        try:
            np.broadcast_shapes(amp.shape, ph.shape)
        except ValueError as exc:
            raise InputError(
                f"amplitude shape {amp.shape} and phase shape {ph.shape} do not broadcast",
                where="SineDisturbance",
            ) from exc
        object.__setattr__(self, "amplitude", amp)
        object.__setattr__(self, "phase", ph)

    def __call__(self, t: ArrayLike) -> FloatArray:
        """Disturbance at time(s) ``t`` [s]; shape ``t.shape + (m,)`` with ``m`` 1 or n_axes."""
        tt = np.asarray(t, dtype=float)[..., None]
        return np.asarray(self.amplitude) * np.sin(float(self.omega) * tt + np.asarray(self.phase))


def table7_disturbance() -> SineDisturbance:
    """The simulation disturbance of seed 000 Table 7: ``4 sin(4 pi t)`` on every axis."""
    return SineDisturbance(amplitude=4.0, omega=4.0 * np.pi)  # seed 000 Table 7: 4 sin(4 pi t)


Disturbance = SineDisturbance | Callable[[float], ArrayLike]


def _eval_disturbance(disturbance: Disturbance, t: float, n: int) -> FloatArray:
    val = np.asarray(disturbance(t), dtype=float)
    if val.ndim == 0:
        val = val[None]
    if val.ndim != 1 or val.shape[0] not in (1, n):
        raise InputError(
            f"expected disturbance(t) of shape () or ({n},), found {val.shape}", where="disturbance"
        )
    if not np.all(np.isfinite(val)):
        raise InputError(
            f"expected finite disturbance values at t={t}, found {val!r}", where="disturbance"
        )
    return np.broadcast_to(val, (n,))


# ------------------------------------------------------------------------------------------------
# per-axis plant, seed 000 eq. 41
# ------------------------------------------------------------------------------------------------
class AxisPlant:
    """Decoupled per-axis plant ``y'' + a2 y' + a1 y = b u + g d(t)`` (seed 000 eq. 41).

    One second-order system per axis, state ``z = [y, y']`` (rad, rad/s).  Between control
    samples ``u`` is held (ZOH) and the step is exact: for each axis the linear system over
    ``xi = (z, u, d, d', s, c)``

    ``z' = A z + B u + g E (d + s)``, ``u' = 0``, ``d'' = 0`` (first-order-hold ramp of a generic
    disturbance), ``s' = omega c``, ``c' = -omega s`` (sinusoidal exosystem),

    with ``A = [[0, 1], [-a1, -a2]]``, ``B = [0, b]``, ``E = [0, 1]``, has a 7x7 matrix that is
    exponentiated once per axis and step size (``scipy.linalg.expm``, cached).  Hence a :class:`SineDisturbance` (seed 000 Table 7) is integrated exactly;
    a generic callable ``d(t)`` is integrated exactly for its linear interpolation between
    the samples ``d(t0)`` and ``d(t0 + h)`` (first-order hold; the error is bounded by
    ``h^2/8 max|d''|`` on the disturbance, measured in the tests).

    Parameters
    ----------
    a1, a2, b
        Per-axis parameters of eq. 41 (1/s^2, 1/s, rad/s^2 per unit u).  ``None`` takes the
        averages of seed 000 Table 6 (seven axes).
    disturbance_entry
        Where ``d`` enters (seed 000 does not say; SEED-NOTES fix "acceleration"):
        ``"acceleration"``: ``g = 1``, ``d`` in rad/s^2 added to ``y''``;
        ``"input"``: ``g = b``, ``d`` in units of ``u`` added to ``u``.
    counts_per_rev
        Optional encoder resolution (counts per joint revolution) applied to the measured
        position; the measured rate is then the backward difference of the quantised
        positions.  ``None`` (default) measures the exact state.  # assumption: the encoder
        sits on the joint side; the seed gives no resolution.
    """

    def __init__(
        self,
        a1: ArrayLike | None = None,
        a2: ArrayLike | None = None,
        b: ArrayLike | None = None,
        *,
        disturbance_entry: Literal["acceleration", "input"] = "acceleration",
        counts_per_rev: int | None = None,
    ) -> None:
        sizes = [np.asarray(v).size for v in (a1, a2, b) if v is not None and np.ndim(v) == 1]
        n = max(sizes) if sizes else AXIS_TABLE6.shape[0]
        if (a1 is None or a2 is None or b is None) and n != AXIS_TABLE6.shape[0]:
            raise InputError(
                f"expected all of a1, a2, b for {n} axes (Table 6 has 7), found some missing",
                where="AxisPlant",
            )
        self.a1 = axis_vector("a1", AXIS_TABLE6[:, 0] if a1 is None else a1, n)
        self.a2 = axis_vector("a2", AXIS_TABLE6[:, 1] if a2 is None else a2, n)
        self.b = axis_vector("b", AXIS_TABLE6[:, 2] if b is None else b, n)
        if np.any(self.b == 0.0):
            raise InputError(f"expected non-zero input gains, found {self.b!r}", where="b")
        if disturbance_entry not in ("acceleration", "input"):
            raise InputError(
                f"expected 'acceleration' or 'input', found {disturbance_entry!r}",
                where="disturbance_entry",
            )
        self.disturbance_entry = disturbance_entry
        self._gd = np.ones(n) if disturbance_entry == "acceleration" else self.b.copy()
        self._resolution: float | None = None
        if counts_per_rev is not None:
            if int(counts_per_rev) != counts_per_rev or counts_per_rev <= 0:
                raise InputError(
                    f"expected a positive integer, found {counts_per_rev!r}", where="counts_per_rev"
                )
            self._resolution = 2.0 * np.pi / int(counts_per_rev)
        self._cache: dict[tuple[float, float], FloatArray] = {}
        self._z = np.zeros((n, 2))
        self._yq_prev = np.zeros(n)
        self._h_last: float | None = None

    # -- interface --------------------------------------------------------------------------------
    @property
    def n_axes(self) -> int:
        """Number of axes."""
        return int(self.a1.shape[0])

    @property
    def state(self) -> tuple[FloatArray, FloatArray]:
        """Exact ``(y, y')`` in rad and rad/s (copies)."""
        return self._z[:, 0].copy(), self._z[:, 1].copy()

    @property
    def position(self) -> FloatArray:
        """Exact ``y`` [rad], a view: read it, do not write into it (a step replaces the state)."""
        return self._z[:, 0]

    def reset(self, q0: ArrayLike, qd0: ArrayLike) -> None:
        """Set the state to ``q0`` [rad], ``qd0`` [rad/s] (each shape ``(n_axes,)``)."""
        n = self.n_axes
        self._z = np.stack([_check_state("q0", q0, n), _check_state("qd0", qd0, n)], axis=1)
        self._yq_prev = _quantise(self._z[:, 0], self._resolution)
        self._h_last = None

    def measure(self) -> tuple[FloatArray, FloatArray]:
        """Measured position [rad] and rate [rad/s] at the current sample."""
        y = self._z[:, 0]
        if self._resolution is None:
            return y.copy(), self._z[:, 1].copy()
        yq = _quantise(y, self._resolution)
        # A drive differentiates its encoder; before the first step there is no difference yet.
        yd = self._z[:, 1].copy() if self._h_last is None else (yq - self._yq_prev) / self._h_last
        return yq, yd

    def applied_input(self, u: ArrayLike) -> FloatArray:
        """The input that acts on the plant (no saturation in eq. 41)."""
        return np.asarray(u, dtype=float)

    def transition(self, h: float, omega: float = 0.0) -> FloatArray:
        """Exact ZOH/FOH/exosystem transition blocks for step ``h`` [s].

        Returns
        -------
        numpy.ndarray
            Shape ``(n_axes, 2, 7)``: columns ``0:2`` the state transition ``Phi``, column 2
            the input column ``Gamma_u``, 3-4 the FOH disturbance level/slope columns and
            5-6 the sine/cosine exosystem columns (for unit amplitude, already times ``g``).
        """
        key = (float(h), float(omega))
        blk = self._cache.get(key)
        if blk is None:
            n = self.n_axes
            m = np.zeros((n, 7, 7))
            m[:, 0, 1] = 1.0
            m[:, 1, 0] = -self.a1
            m[:, 1, 1] = -self.a2
            m[:, 1, 2] = self.b
            m[:, 1, 3] = self._gd
            m[:, 3, 4] = 1.0  # d' = slope of the first-order hold
            m[:, 1, 5] = self._gd
            m[:, 5, 6] = omega
            m[:, 6, 5] = -omega
            blk = expm(m * h)[:, :2, :]  # one 7x7 exponential per axis (stacked)
            self._cache[key] = blk
        return blk

    def step(
        self,
        u: ArrayLike,
        t0: float,
        h: float,
        disturbance: Disturbance | None = None,
        *,
        checked: bool = False,
    ) -> None:
        """Advance the state exactly from ``t0`` to ``t0 + h`` with ``u`` held.

        Parameters
        ----------
        u
            Input per axis, shape ``(n_axes,)`` (units of eq. 41).
        t0
            Start time of the step, s (used by the disturbance).
        h
            Step length, s.
        disturbance
            ``None``, a :class:`SineDisturbance` (exact) or a callable ``d(t)`` (first-order hold).
        checked
            Skip the shape and finiteness check of ``u`` (the caller checked it).
        """
        n = self.n_axes
        uu = np.asarray(u, dtype=float)
        if not checked and (uu.shape != (n,) or not np.all(np.isfinite(uu))):
            raise InputError(f"expected a finite array of shape ({n},), found {uu!r}", where="u")
        y_prev_q = _quantise(self._z[:, 0], self._resolution)
        omega = float(disturbance.omega) if isinstance(disturbance, SineDisturbance) else 0.0
        blk = self.transition(h, omega)
        z = np.einsum("nij,nj->ni", blk[:, :, 0:2], self._z) + blk[:, :, 2] * uu[:, None]
        if isinstance(disturbance, SineDisturbance):
            for name, val in (("amplitude", disturbance.amplitude), ("phase", disturbance.phase)):
                if np.size(val) not in (1, n):
                    raise InputError(
                        f"expected 1 or {n} values, found {np.size(val)}",
                        where=f"disturbance.{name}",
                    )
            arg = omega * t0 + np.broadcast_to(np.asarray(disturbance.phase), (n,))
            amp = np.broadcast_to(np.asarray(disturbance.amplitude), (n,))
            z += (amp * np.sin(arg))[:, None] * blk[:, :, 5] + (amp * np.cos(arg))[:, None] * blk[
                :, :, 6
            ]
        elif disturbance is not None:
            d0 = _eval_disturbance(disturbance, t0, n)
            d1 = _eval_disturbance(disturbance, t0 + h, n)
            z += d0[:, None] * blk[:, :, 3] + ((d1 - d0) / h)[:, None] * blk[:, :, 4]
        self._z = z
        self._yq_prev = y_prev_q
        self._h_last = float(h)


# ------------------------------------------------------------------------------------------------
# coupled rigid-body plant
# ------------------------------------------------------------------------------------------------
def _no_disturbance(t: float) -> None:
    return None


class RigidBodyPlant:
    """Coupled rigid-body arm: ``(M(q) + Ja) q'' + h(q, q') = sat(tau) - tau_f(q') + tau_d``.

    Forward dynamics by ``pinocchio.aba`` (which includes ``model.armature``, the reflected
    rotor inertia ``Ja``); gravity is ``model.gravity`` (set it for a suspended mount before
    constructing the plant).  Friction ``tau_f = Fv q' + Fc tanh(q' / v_c)`` (smooth Coulomb).
    The torque command is saturated to ``+-torque_limit``.  The command is held over the
    control period, which is integrated with ``substeps`` fixed sub-steps of classical RK4
    (four ``aba`` calls per sub-step) or of the explicit midpoint rule (two calls).

    Parameters
    ----------
    model
        pinocchio model with ``nq == nv`` (revolute/prismatic joints); it is copied.
    armature
        Rotor inertia per joint, kg m^2 (``None``: keep ``model.armature``).
    viscous
        Viscous friction per joint, N m s/rad.
    coulomb
        Coulomb friction per joint, N m.
    coulomb_velocity
        Smoothing rate ``v_c`` of ``tanh``, rad/s.  # assumption: 0.01 rad/s default
    torque_limit
        Per-joint saturation, N m; ``None`` takes ``model.effortLimit``; ``inf`` is unlimited.
    substeps
        Sub-steps per control period (default 4).
    integrator
        ``"rk4"`` (default, 4th order) or ``"midpoint"`` (2nd order, half the ``aba`` calls;
        its difference to RK4 is measured in the tests and in ``benchmarks/bench_sim.py``).
    disturbance_entry
        ``"acceleration"`` (rad/s^2 added to ``q''``, SEED-NOTES) or ``"torque"`` (N m).
    counts_per_rev
        Optional encoder quantisation as in :class:`AxisPlant`.
    """

    def __init__(
        self,
        model: pin.Model,
        *,
        armature: ArrayLike | None = None,
        viscous: ArrayLike = 0.0,
        coulomb: ArrayLike = 0.0,
        coulomb_velocity: float = 0.01,  # assumption: tanh smoothing 0.01 rad/s
        torque_limit: ArrayLike | None = None,
        substeps: int = 4,  # assumption: 4 RK4 sub-steps per control period (accuracy measured)
        integrator: Literal["rk4", "midpoint"] = "rk4",
        disturbance_entry: Literal["acceleration", "torque"] = "acceleration",
        counts_per_rev: int | None = None,
    ) -> None:
        if not isinstance(model, pin.Model):
            raise InputError(
                f"expected a pinocchio.Model, found {type(model).__name__}", where="model"
            )
        if model.nq != model.nv:
            raise InputError(
                f"expected a model with nq == nv (no free-flyer/continuous joints), "
                f"found nq={model.nq}, nv={model.nv}",
                where="model",
            )
        self.model = model.copy()
        n = self.model.nv
        if armature is not None:
            arm = axis_vector("armature", armature, n)
            if np.any(arm < 0):
                raise InputError(
                    f"expected non-negative rotor inertias, found {arm!r}", where="armature"
                )
            self.model.armature = arm
        self.data = self.model.createData()
        self.viscous = axis_vector("viscous", viscous, n)
        self.coulomb = axis_vector("coulomb", coulomb, n)
        self.coulomb_velocity = _positive_scalar("coulomb_velocity", coulomb_velocity)
        self.torque_limit = _limit_vector(
            "torque_limit",
            np.asarray(self.model.effortLimit) if torque_limit is None else torque_limit,
            n,
        )
        if int(substeps) != substeps or substeps < 1:
            raise InputError(f"expected a positive integer, found {substeps!r}", where="substeps")
        self.substeps = int(substeps)
        if integrator not in ("rk4", "midpoint"):
            raise InputError(
                f"expected 'rk4' or 'midpoint', found {integrator!r}", where="integrator"
            )
        self.integrator = integrator
        if disturbance_entry not in ("acceleration", "torque"):
            raise InputError(
                f"expected 'acceleration' or 'torque', found {disturbance_entry!r}",
                where="disturbance_entry",
            )
        self.disturbance_entry = disturbance_entry
        self._resolution: float | None = None
        if counts_per_rev is not None:
            if int(counts_per_rev) != counts_per_rev or counts_per_rev <= 0:
                raise InputError(
                    f"expected a positive integer, found {counts_per_rev!r}", where="counts_per_rev"
                )
            self._resolution = 2.0 * np.pi / int(counts_per_rev)
        self._inv_vc = 1.0 / self.coulomb_velocity
        self._q = pin.neutral(self.model).astype(float)
        self._v = np.zeros(n)
        self._qq_prev = self._q.copy()
        self._h_last: float | None = None

    @property
    def n_axes(self) -> int:
        """Number of joints (``model.nv``)."""
        return int(self.model.nv)

    @property
    def state(self) -> tuple[FloatArray, FloatArray]:
        """Exact ``(q, q')`` in rad and rad/s (copies)."""
        return self._q.copy(), self._v.copy()

    @property
    def position(self) -> FloatArray:
        """Exact ``q`` [rad], not a copy: read it, do not write into it (a step replaces it)."""
        return self._q

    def reset(self, q0: ArrayLike, qd0: ArrayLike) -> None:
        """Set the state to ``q0`` [rad], ``qd0`` [rad/s]."""
        n = self.n_axes
        self._q = _check_state("q0", q0, n)
        self._v = _check_state("qd0", qd0, n)
        self._qq_prev = _quantise(self._q, self._resolution)
        self._h_last = None

    def measure(self) -> tuple[FloatArray, FloatArray]:
        """Measured position [rad] and rate [rad/s] (optionally encoder-quantised).

        Without quantisation these are the state arrays themselves, not copies: a step replaces
        them, it never writes into them, so a caller may keep them.
        """
        if self._resolution is None:
            return self._q, self._v
        qq = _quantise(self._q, self._resolution)
        qd = self._v.copy() if self._h_last is None else (qq - self._qq_prev) / self._h_last
        return qq, qd

    def applied_input(self, u: ArrayLike) -> FloatArray:
        """The torque that acts on the arm: the command saturated to ``+-torque_limit`` [N m].

        ``u`` may be one command ``(n,)`` or a stack of them ``(..., n)``.
        """
        return np.clip(np.asarray(u, dtype=float), -self.torque_limit, self.torque_limit)

    def friction(self, v: FloatArray) -> FloatArray:
        """Friction torque ``Fv v + Fc tanh(v / v_c)`` [N m] at joint rates ``v`` [rad/s]."""
        return self.viscous * v + self.coulomb * np.tanh(v * self._inv_vc)

    def acceleration(
        self, q: FloatArray, v: FloatArray, tau: FloatArray, dist: FloatArray | float | None = None
    ) -> FloatArray:
        """Joint acceleration [rad/s^2] for applied torque ``tau`` [N m] and disturbance ``dist``."""
        tau_net = tau - self.friction(v)
        if dist is None:
            return pin.aba(self.model, self.data, q, v, tau_net)  # a fresh array, not data.ddq
        if self.disturbance_entry == "torque":
            return pin.aba(self.model, self.data, q, v, tau_net + dist)
        return pin.aba(self.model, self.data, q, v, tau_net) + dist

    def energy(self, q: ArrayLike | None = None, v: ArrayLike | None = None) -> float:
        """Mechanical energy ``1/2 v^T (M + Ja) v + P(q)`` [J] (current state by default)."""
        qq = self._q if q is None else np.asarray(q, dtype=float)
        vv = self._v if v is None else np.asarray(v, dtype=float)
        mass = pin.crba(self.model, self.data, qq)  # includes the armature on the diagonal
        mass = np.triu(mass) + np.triu(mass, 1).T
        return float(0.5 * vv @ mass @ vv + pin.computePotentialEnergy(self.model, self.data, qq))

    def _disturbance_at(
        self, disturbance: Disturbance | None, n: int
    ) -> Callable[[float], FloatArray | float | None]:
        """``t -> d(t)``: ``None`` without a disturbance; a scalar for a uniform sine (cheap)."""
        if disturbance is None:
            return _no_disturbance
        if isinstance(disturbance, SineDisturbance):
            amp, phase, omega = (
                np.asarray(disturbance.amplitude),
                np.asarray(disturbance.phase),
                disturbance.omega,
            )
            if amp.size == 1 and phase.size == 1:
                a0, p0, w0 = float(amp[0]), float(phase[0]), float(omega)
                return lambda t: a0 * math.sin(w0 * t + p0)
            if amp.size not in (1, n) or phase.size not in (1, n):
                raise InputError(
                    f"expected 1 or {n} amplitudes and phases, found {amp.size} and {phase.size}",
                    where="disturbance",
                )
        return lambda t: _eval_disturbance(disturbance, t, n)

    def step(
        self,
        u: ArrayLike,
        t0: float,
        h: float,
        disturbance: Disturbance | None = None,
        *,
        checked: bool = False,
    ) -> None:
        """Advance from ``t0`` to ``t0 + h`` [s] with the saturated torque ``u`` [N m] held.

        ``checked=True`` skips the shape and finiteness check of ``u`` (for a caller that
        checks its commands itself, such as :func:`planner.controllers.simulate`).
        """
        n = self.n_axes
        if checked:
            uu = u
        else:
            uu = np.asarray(u, dtype=float)
            if uu.shape != (n,) or not np.all(np.isfinite(uu)):
                raise InputError(
                    f"expected a finite array of shape ({n},), found {uu!r}", where="u"
                )
        lim = self.torque_limit
        tau = np.minimum(np.maximum(uu, -lim), lim)
        qq_prev = self._q if self._resolution is None else _quantise(self._q, self._resolution)
        dt = h / self.substeps
        half = 0.5 * dt
        q, v = self._q, self._v
        acc = self.acceleration
        dist = self._disturbance_at(disturbance, n)
        t = t0
        if self.integrator == "midpoint":
            for _ in range(self.substeps):
                k1v = acc(q, v, tau, dist(t))
                v_mid = v + half * k1v
                k2v = acc(q + half * v, v_mid, tau, dist(t + half))
                q = q + dt * v_mid
                v = v + dt * k2v
                t += dt
        else:
            sixth = dt / 6.0
            for _ in range(self.substeps):
                d_mid = dist(t + half)
                k1v = acc(q, v, tau, dist(t))
                k2q = v + half * k1v
                k2v = acc(q + half * v, k2q, tau, d_mid)
                k3q = v + half * k2v
                k3v = acc(q + half * k2q, k3q, tau, d_mid)
                k4q = v + dt * k3v
                k4v = acc(q + dt * k3q, k4q, tau, dist(t + dt))
                q = q + sixth * (v + 2.0 * (k2q + k3q) + k4q)
                v = v + sixth * (k1v + 2.0 * (k2v + k3v) + k4v)
                t += dt
        self._q, self._v = q, v
        self._qq_prev = qq_prev
        self._h_last = float(h)

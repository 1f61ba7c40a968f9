"""Plants that a joint reference is simulated through.

Two plants, both stepped once per control period with the command held (zero-order hold):

* :class:`AxisPlant` -- the identified, decoupled per-axis plant of seed 000 eq. 41,
  ``y'' + a2 y' + a1 y = b u (+ d)``, integrated *exactly* between control samples with
  the matrix exponential of an augmented linear system (the state, the held input, a
  first-order-hold of a generic disturbance and a sinusoidal exosystem).
* :class:`RigidBodyPlant` -- a coupled rigid-body arm from a pinocchio ``Model``
  (``pinocchio.aba``), with rotor inertia (armature), viscous and smooth Coulomb friction,
  torque saturation and the model's gravity, integrated with fixed-sub-step RK4.

Both plants share one small interface used by :func:`planner.controllers.simulate`:
``reset(q0, qd0)``, ``measure() -> (q, qd)``, ``applied_input(u) -> u_applied`` and
``step(u, t0, h, disturbance)``.

Units: joint positions rad, rates rad/s, time s.  The axis plant's input ``u`` is the input
of seed 000 eq. 41 (``b u`` is an acceleration in rad/s^2; the seed does not name the
physical unit of ``u``).  The rigid plant's input is a joint torque in N m.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Final, Literal

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import expm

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

CONTROL_RATE_HZ: Final[float] = 250.0  # seed 000 Table 7: control sampling rate 250 Hz



# ------------------------------------------------------------------------------------------------
# validation helpers (shared with planner.controllers)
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
        raise InputError(f"expected a scalar or an array of shape ({n},), found shape {arr.shape}", where=name)
    if not np.all(np.isfinite(arr)):
        raise InputError(f"expected finite values, found {arr!r}", where=name)
    return np.array(np.broadcast_to(arr, (n,)), dtype=float)


def _limit_vector(name: str, value: ArrayLike | None, n: int) -> FloatArray:
    """Per-axis positive limit; ``None`` or ``inf`` means unlimited."""
    if value is None:
        return np.full(n, np.inf)
    arr = np.asarray(value, dtype=float)
    if arr.ndim > 1 or (arr.ndim == 1 and arr.shape[0] not in (1, n)):
        raise InputError(f"expected a scalar or an array of shape ({n},), found shape {arr.shape}", where=name)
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
        if amp.ndim != 1 or ph.ndim != 1 or not (np.all(np.isfinite(amp)) and np.all(np.isfinite(ph))):
            raise InputError(f"expected finite scalars or 1-D arrays, found amplitude {amp!r}, phase {ph!r}",
                             where="SineDisturbance")
        if not np.isfinite(float(self.omega)):
            raise InputError(f"expected a finite angular frequency, found {self.omega!r}", where="omega")
        try:
            np.broadcast_shapes(amp.shape, ph.shape)
        except ValueError as exc:
            raise InputError(f"amplitude shape {amp.shape} and phase shape {ph.shape} do not broadcast",
                             where="SineDisturbance") from exc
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
        raise InputError(f"expected disturbance(t) of shape () or ({n},), found {val.shape}", where="disturbance")
    if not np.all(np.isfinite(val)):
        raise InputError(f"expected finite disturbance values at t={t}, found {val!r}", where="disturbance")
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
            raise InputError(f"expected all of a1, a2, b for {n} axes (Table 6 has 7), found some missing",
                             where="AxisPlant")
        self.a1 = axis_vector("a1", AXIS_TABLE6[:, 0] if a1 is None else a1, n)
        self.a2 = axis_vector("a2", AXIS_TABLE6[:, 1] if a2 is None else a2, n)
        self.b = axis_vector("b", AXIS_TABLE6[:, 2] if b is None else b, n)
        if np.any(self.b == 0.0):
            raise InputError(f"expected non-zero input gains, found {self.b!r}", where="b")
        if disturbance_entry not in ("acceleration", "input"):
            raise InputError(f"expected 'acceleration' or 'input', found {disturbance_entry!r}",
                             where="disturbance_entry")
        self.disturbance_entry = disturbance_entry
        self._gd = np.ones(n) if disturbance_entry == "acceleration" else self.b.copy()
        self._resolution: float | None = None
        if counts_per_rev is not None:
            if int(counts_per_rev) != counts_per_rev or counts_per_rev <= 0:
                raise InputError(f"expected a positive integer, found {counts_per_rev!r}", where="counts_per_rev")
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

    def step(self, u: ArrayLike, t0: float, h: float, disturbance: Disturbance | None = None) -> None:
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
        """
        n = self.n_axes
        uu = np.asarray(u, dtype=float)
        if uu.shape != (n,) or not np.all(np.isfinite(uu)):
            raise InputError(f"expected a finite array of shape ({n},), found {uu!r}", where="u")
        y_prev_q = _quantise(self._z[:, 0], self._resolution)
        omega = float(disturbance.omega) if isinstance(disturbance, SineDisturbance) else 0.0
        blk = self.transition(h, omega)
        z = np.einsum("nij,nj->ni", blk[:, :, 0:2], self._z) + blk[:, :, 2] * uu[:, None]
        if isinstance(disturbance, SineDisturbance):
            for name, val in (("amplitude", disturbance.amplitude), ("phase", disturbance.phase)):
                if np.size(val) not in (1, n):
                    raise InputError(f"expected 1 or {n} values, found {np.size(val)}", where=f"disturbance.{name}")
            arg = omega * t0 + np.broadcast_to(np.asarray(disturbance.phase), (n,))
            amp = np.broadcast_to(np.asarray(disturbance.amplitude), (n,))
            z += (amp * np.sin(arg))[:, None] * blk[:, :, 5] + (amp * np.cos(arg))[:, None] * blk[:, :, 6]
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
class RigidBodyPlant:
    """Coupled rigid-body arm: ``(M(q) + Ja) q'' + h(q, q') = sat(tau) - tau_f(q') + tau_d``.

    Forward dynamics by ``pinocchio.aba`` (which includes ``model.armature``, the reflected
    rotor inertia ``Ja``); gravity is ``model.gravity`` (set it for a suspended mount before
    constructing the plant).  Friction ``tau_f = Fv q' + Fc tanh(q' / v_c)`` (smooth Coulomb).
    The torque command is saturated to ``+-torque_limit``.  The command is held over the
    control period, which is integrated with ``substeps`` classical RK4 sub-steps.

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
        RK4 sub-steps per control period (default 4).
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
        disturbance_entry: Literal["acceleration", "torque"] = "acceleration",
        counts_per_rev: int | None = None,
    ) -> None:
        if not isinstance(model, pin.Model):
            raise InputError(f"expected a pinocchio.Model, found {type(model).__name__}", where="model")
        if model.nq != model.nv:
            raise InputError(f"expected a model with nq == nv (no free-flyer/continuous joints), "
                             f"found nq={model.nq}, nv={model.nv}", where="model")
        self.model = model.copy()
        n = self.model.nv
        if armature is not None:
            arm = axis_vector("armature", armature, n)
            if np.any(arm < 0):
                raise InputError(f"expected non-negative rotor inertias, found {arm!r}", where="armature")
            self.model.armature = arm
        self.data = self.model.createData()
        self.viscous = axis_vector("viscous", viscous, n)
        self.coulomb = axis_vector("coulomb", coulomb, n)
        self.coulomb_velocity = _positive_scalar("coulomb_velocity", coulomb_velocity)
        self.torque_limit = _limit_vector(
            "torque_limit", np.asarray(self.model.effortLimit) if torque_limit is None else torque_limit, n
        )
        if int(substeps) != substeps or substeps < 1:
            raise InputError(f"expected a positive integer, found {substeps!r}", where="substeps")
        self.substeps = int(substeps)
        if disturbance_entry not in ("acceleration", "torque"):
            raise InputError(f"expected 'acceleration' or 'torque', found {disturbance_entry!r}",
                             where="disturbance_entry")
        self.disturbance_entry = disturbance_entry
        self._resolution: float | None = None
        if counts_per_rev is not None:
            if int(counts_per_rev) != counts_per_rev or counts_per_rev <= 0:
                raise InputError(f"expected a positive integer, found {counts_per_rev!r}", where="counts_per_rev")
            self._resolution = 2.0 * np.pi / int(counts_per_rev)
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

    def reset(self, q0: ArrayLike, qd0: ArrayLike) -> None:
        """Set the state to ``q0`` [rad], ``qd0`` [rad/s]."""
        n = self.n_axes
        self._q = _check_state("q0", q0, n)
        self._v = _check_state("qd0", qd0, n)
        self._qq_prev = _quantise(self._q, self._resolution)
        self._h_last = None

    def measure(self) -> tuple[FloatArray, FloatArray]:
        """Measured position [rad] and rate [rad/s] (optionally encoder-quantised)."""
        if self._resolution is None:
            return self._q.copy(), self._v.copy()
        qq = _quantise(self._q, self._resolution)
        qd = self._v.copy() if self._h_last is None else (qq - self._qq_prev) / self._h_last
        return qq, qd

    def applied_input(self, u: ArrayLike) -> FloatArray:
        """The torque that acts on the arm: the command saturated to ``+-torque_limit`` [N m]."""
        return np.clip(np.asarray(u, dtype=float), -self.torque_limit, self.torque_limit)

    def friction(self, v: FloatArray) -> FloatArray:
        """Friction torque ``Fv v + Fc tanh(v / v_c)`` [N m] at joint rates ``v`` [rad/s]."""
        return self.viscous * v + self.coulomb * np.tanh(v / self.coulomb_velocity)

    def acceleration(self, q: FloatArray, v: FloatArray, tau: FloatArray, dist: FloatArray | None = None) -> FloatArray:
        """Joint acceleration [rad/s^2] for applied torque ``tau`` [N m] and disturbance ``dist``."""
        tau_net = tau - self.friction(v)
        if dist is not None and self.disturbance_entry == "torque":
            tau_net = tau_net + dist
        a = np.array(pin.aba(self.model, self.data, q, v, tau_net))
        if dist is not None and self.disturbance_entry == "acceleration":
            a += dist
        return a

    def energy(self, q: ArrayLike | None = None, v: ArrayLike | None = None) -> float:
        """Mechanical energy ``1/2 v^T (M + Ja) v + P(q)`` [J] (current state by default)."""
        qq = self._q if q is None else np.asarray(q, dtype=float)
        vv = self._v if v is None else np.asarray(v, dtype=float)
        mass = pin.crba(self.model, self.data, qq)  # includes the armature on the diagonal
        mass = np.triu(mass) + np.triu(mass, 1).T
        return float(0.5 * vv @ mass @ vv + pin.computePotentialEnergy(self.model, self.data, qq))

    def step(self, u: ArrayLike, t0: float, h: float, disturbance: Disturbance | None = None) -> None:
        """Advance from ``t0`` to ``t0 + h`` with the saturated torque ``u`` [N m] held (RK4)."""
        n = self.n_axes
        uu = np.asarray(u, dtype=float)
        if uu.shape != (n,) or not np.all(np.isfinite(uu)):
            raise InputError(f"expected a finite array of shape ({n},), found {uu!r}", where="u")
        tau = self.applied_input(uu)
        qq_prev = _quantise(self._q, self._resolution)
        dt = h / self.substeps
        q, v = self._q, self._v
        acc = self.acceleration

        def dist(t: float) -> FloatArray | None:
            return None if disturbance is None else _eval_disturbance(disturbance, t, n)

        t = t0
        for _ in range(self.substeps):
            d0, dm, d1 = dist(t), dist(t + 0.5 * dt), dist(t + dt)
            k1v = acc(q, v, tau, d0)
            k1q = v
            k2q = v + 0.5 * dt * k1v
            k2v = acc(q + 0.5 * dt * k1q, k2q, tau, dm)
            k3q = v + 0.5 * dt * k2v
            k3v = acc(q + 0.5 * dt * k2q, k3q, tau, dm)
            k4q = v + dt * k3v
            k4v = acc(q + dt * k3q, k4q, tau, d1)
            q = q + dt / 6.0 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q)
            v = v + dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
            t += dt
        self._q, self._v = q, v
        self._qq_prev = qq_prev
        self._h_last = float(h)

"""Joint controllers and the closed-loop simulation that verifies a joint reference.

Every controller is sample-and-hold at the control rate and vectorised over axes:

* ``reset(h, n_axes)`` -- clear the internal state for control period ``h`` [s];
* ``command(k, y_meas, yd_meas, ref) -> u`` -- the input held over sample ``k``.

Controllers: :class:`MDC` (manifold deformation control, seed 000 eqs. 45-47), :class:`PID`
(parallel PID baseline) and :class:`DualLoop` (seed 001's position-PI / velocity-P cascade with
internal error compensation and linearised dynamic feedforward, eqs. 9-13).
:func:`simulate` runs a plant of :mod:`planner.sim.plants` against a controller.

Units: joint quantities rad, rad/s, rad/s^2; time s.  ``u`` is whatever the plant takes: the
input of seed 000 eq. 41 for :class:`~planner.plants.AxisPlant`, joint torque N m for
:class:`~planner.plants.RigidBodyPlant`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Final, NamedTuple, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner.sim.plants import AXIS_TABLE6, Disturbance, axis_vector
from robots.errors import InfeasibleError, InputError

FloatArray = NDArray[np.float64]

_CHECK_BLOCK: Final[int] = 256  # samples between finiteness checks of the commands (speed)

MDC_C: Final[float] = 20.0  # seed 000 Table 7: manifold deformation control parameter 20

# seed 001 Table 1, joints 1-4: Kv, Kp, T (integral time, s).
DUAL_LOOP_TABLE1: Final[FloatArray] = np.array(
    [
        [100.0, 40.0, 0.050],
        [100.0, 400.0, 0.005],
        [100.0, 1000.0, 0.002],
        [100.0, 2000.0, 0.001],
    ]
)
# assumption: joints 5.. (not in seed 001 Table 1) take joint 4's gains (the table's gains grow
# toward the lighter distal joints; joint 4's are the highest given).
DUAL_LOOP_DISTAL: Final[FloatArray] = DUAL_LOOP_TABLE1[3]


class Reference(NamedTuple):
    """Reference at one sample: position [rad], rate [rad/s], acceleration [rad/s^2]."""

    q: FloatArray
    qd: FloatArray
    qdd: FloatArray


class Controller(Protocol):
    """Interface every controller follows."""

    def reset(self, h: float, n_axes: int) -> None: ...

    def command(
        self, k: int, y_meas: FloatArray, yd_meas: FloatArray | None, ref: Reference
    ) -> FloatArray: ...


class Plant(Protocol):
    """Interface every plant of :mod:`planner.sim.plants` follows."""

    @property
    def n_axes(self) -> int: ...

    def reset(self, q0: ArrayLike, qd0: ArrayLike) -> None: ...

    def measure(self) -> tuple[FloatArray, FloatArray]: ...

    @property
    def position(self) -> FloatArray: ...

    def applied_input(self, u: ArrayLike) -> FloatArray: ...

    def step(
        self,
        u: ArrayLike,
        t0: float,
        h: float,
        disturbance: Disturbance | None = None,
        *,
        checked: bool = False,
    ) -> None: ...

    @property
    def state(self) -> tuple[FloatArray, FloatArray]: ...


def _check_h(h: float) -> float:
    hh = float(h)
    if not np.isfinite(hh) or hh <= 0.0:
        raise InputError(f"expected a finite positive control period in s, found {h!r}", where="h")
    return hh


def _limits(name: str, value: ArrayLike | None, n: int) -> FloatArray:
    if value is None:
        return np.full(n, np.inf)
    arr = np.asarray(value, dtype=float)
    if (
        arr.ndim > 1
        or (arr.ndim == 1 and arr.shape[0] not in (1, n))
        or np.any(np.isnan(arr))
        or np.any(arr <= 0)
    ):
        raise InputError(
            f"expected a positive scalar or ({n},) array (inf allowed), found {arr!r}", where=name
        )
    return np.array(np.broadcast_to(arr, (n,)), dtype=float)


# ------------------------------------------------------------------------------------------------
# manifold deformation control, seed 000 eqs. 45-47
# ------------------------------------------------------------------------------------------------
class MDC:
    r"""Manifold deformation control of seed 000 eqs. 45-47 for tracking a time-varying reference.

    Derivation (one axis, ``n = 2``).  Plant, eq. 41 with an unknown disturbance ``d``:
    ``y'' = -a2 y' - a1 y + b u + d``.  States (eq. 40 as read in SEED-NOTES):
    ``x1 = y_d - y`` (tracking error), ``x2 = x1' = y_d' - y'``.  Then

    ``x1' = x2``,
    ``x2' = y_d'' - y'' = f(x, t) + beta u + Delta``, with
    ``f = y_d'' + a2 y' + a1 y = y_d'' + a2 (y_d' - x2) + a1 (y_d - x1)`` (the plant's known part
    including the reference feedforward), ``beta = -b`` and ``Delta = -d`` unknown.

    This is the chain form the seed's law is written for (eq. 39: ``x_i' = x_{i+1}``,
    ``x_n' = f(x) + beta u``).  Manifold: ``x_n + sum_i c_i x_i = 0`` (here ``x2 + c x1 = 0``:
    the error decays like ``exp(-c t)``).  One Euler step predicts ``x_i(kh + h) = x_i + h
    x_{i+1}`` and ``x_n(kh + h) = x_n + h (f + beta u)``.  Asking the next sample to lie on the
    manifold, ``x_n(kh + h) = -sum_i c_i [x_i + h x_{i+1}] =: x_n^*(kh + h)`` (eq. 47), and solving
    for ``u`` gives

    ``u(kh) = -f/beta - (sum_i c_i [x_i + h x_{i+1}] + x_n) / (beta h) + u_es(kh)``  (eq. 45)

    where ``u_es`` collects what the model missed (``Delta``, the Euler error, parameter error):
    the one-step miss ``x_n(kh) - x_n^*(kh)`` equals ``h beta`` times the missing input, so

    ``u_es(kh) = u_es(kh - h) - (x_n(kh) - x_n^*(kh)) / (beta h)``  (eq. 46).

    With ``beta = -b`` this reads, in plant terms,
    ``u = (y_d'' + a2 y' + a1 y)/b + (c (x1 + h x2) + x2)/(b h) + u_es``,
    ``u_es(k) = u_es(k-1) + (x2(k) - x2^*(k))/(b h)``, ``x2^*(k+1) = -c (x1(k) + h x2(k))``.
    (Eq. 45's sum is printed ``sum_{n=1}^{n-1}``; it is ``sum_{i=1}^{n-1}``.)
    At the first sample there is no prediction yet: ``x2^*(0) = x2(0)``, ``u_es(0) = 0``.

    If ``u_limit`` clips the command, the prediction uses the applied input,
    ``x2^*(k+1) = x2 + h (f + beta (u_applied - u_es))``, which is eq. 47 when nothing is
    clipped and keeps ``u_es`` from winding up when it is.

    Parameters
    ----------
    a1, a2, b
        Model parameters of eq. 41 per axis (1/s^2, 1/s, rad/s^2 per unit u); ``None`` takes the
        averages of seed 000 Table 6.  They may differ from the plant's (robustness).
    c
        Manifold coefficient ``c_1``, 1/s (seed 000 Table 7: 20).
    u_limit
        Optional symmetric limit on ``u`` (units of eq. 41).
    """

    def __init__(
        self,
        a1: ArrayLike | None = None,
        a2: ArrayLike | None = None,
        b: ArrayLike | None = None,
        *,
        c: ArrayLike = MDC_C,
        u_limit: ArrayLike | None = None,
    ) -> None:
        self._a1, self._a2, self._b = a1, a2, b
        self._c, self._u_limit = c, u_limit
        self.h = 0.0
        self.n_axes = 0

    def reset(self, h: float, n_axes: int) -> None:
        """Clear ``u_es`` and the prediction for period ``h`` [s] and ``n_axes`` axes."""
        self.h = _check_h(h)
        n = int(n_axes)
        self.n_axes = n
        if (self._a1 is None or self._a2 is None or self._b is None) and n != AXIS_TABLE6.shape[0]:
            raise InputError(f"expected a1, a2, b for {n} axes (Table 6 gives 7)", where="MDC")
        self.a1 = axis_vector("a1", AXIS_TABLE6[:, 0] if self._a1 is None else self._a1, n)
        self.a2 = axis_vector("a2", AXIS_TABLE6[:, 1] if self._a2 is None else self._a2, n)
        self.b = axis_vector("b", AXIS_TABLE6[:, 2] if self._b is None else self._b, n)
        if np.any(self.b == 0.0):
            raise InputError(f"expected non-zero input gains, found {self.b!r}", where="b")
        self.c = axis_vector("c", self._c, n)
        self.u_limit = _limits("u_limit", self._u_limit, n)
        self.u_es = np.zeros(n)
        self._x2_star: FloatArray | None = None

    def command(
        self, k: int, y_meas: FloatArray, yd_meas: FloatArray | None, ref: Reference
    ) -> FloatArray:
        """Eq. 45 input at sample ``k`` from measured ``y`` [rad], ``y'`` [rad/s] and the reference."""
        if yd_meas is None:
            raise InputError("MDC needs the measured rate, found None", where="yd_meas")
        h, beta = self.h, -self.b
        x1 = ref.q - y_meas
        x2 = ref.qd - yd_meas
        f = ref.qdd + self.a2 * yd_meas + self.a1 * y_meas
        if self._x2_star is not None:
            self.u_es = self.u_es - (x2 - self._x2_star) / (beta * h)  # eq. 46
        s_next = self.c * (x1 + h * x2)  # sum_i c_i [x_i + h x_{i+1}]
        u = -f / beta - (s_next + x2) / (beta * h) + self.u_es  # eq. 45
        u_app = np.clip(u, -self.u_limit, self.u_limit)
        # eq. 47 (identical to -s_next when u is not clipped)
        self._x2_star = x2 + h * (f + beta * (u_app - self.u_es))
        return u_app


# ------------------------------------------------------------------------------------------------
# PID baseline
# ------------------------------------------------------------------------------------------------
class PID:
    """Parallel PID per axis with a first-order derivative filter and anti-windup.

    ``u = kp e + ki int(e) + kd D``, ``tf D' + D = e'``, ``e = q_ref - q``; discretised with
    backward Euler.  Anti-windup by conditional integration: while the output is clipped by
    ``u_limit`` and the error would drive it further out, the integrator is frozen.

    Parameters
    ----------
    kp, ki, kd
        Gains per axis (scalar or ``(n,)``), in units of u per rad, per rad s, per rad/s.
    tf
        Derivative filter time constant, s; ``None`` -> ``2 h``.  # assumption: 2 control periods
    u_limit
        Optional symmetric output limit.
    """

    def __init__(
        self,
        kp: ArrayLike,
        ki: ArrayLike,
        kd: ArrayLike,
        *,
        tf: float | None = None,
        u_limit: ArrayLike | None = None,
    ) -> None:
        self._kp, self._ki, self._kd, self._tf, self._u_limit = kp, ki, kd, tf, u_limit
        self.h = 0.0

    @classmethod
    def pole_placement(
        cls, a1: ArrayLike, a2: ArrayLike, b: ArrayLike, pole: float, **kwargs: object
    ) -> PID:
        """Gains placing a triple closed-loop pole at ``-pole`` [rad/s] for plant eq. 41.

        Closed loop ``s^3 + (a2 + b kd) s^2 + (a1 + b kp) s + b ki = (s + p)^3``; a negative
        ``kd`` (plant already more damped than asked) is clipped to zero.
        """
        a1v, a2v, bv = (np.asarray(x, dtype=float) for x in (a1, a2, b))
        p = float(pole)
        kp = (3.0 * p**2 - a1v) / bv
        ki = p**3 / bv
        kd = np.maximum((3.0 * p - a2v) / bv, 0.0)
        return cls(kp, ki, kd, **kwargs)  # type: ignore[arg-type]

    def reset(self, h: float, n_axes: int) -> None:
        """Clear the integrator and the derivative filter."""
        self.h = _check_h(h)
        n = int(n_axes)
        self.kp = axis_vector("kp", self._kp, n)
        self.ki = axis_vector("ki", self._ki, n)
        self.kd = axis_vector("kd", self._kd, n)
        self.tf = 2.0 * self.h if self._tf is None else float(self._tf)
        if not np.isfinite(self.tf) or self.tf < 0:
            raise InputError(
                f"expected a finite non-negative time constant in s, found {self._tf!r}", where="tf"
            )
        self.u_limit = _limits("u_limit", self._u_limit, n)
        self._limited = bool(np.any(np.isfinite(self.u_limit)))
        self._filter = 1.0 / (self.tf + self.h)
        self.integral = np.zeros(n)
        self._e_prev: FloatArray | None = None
        self.deriv = np.zeros(n)

    def command(
        self, k: int, y_meas: FloatArray, yd_meas: FloatArray | None, ref: Reference
    ) -> FloatArray:
        """PID output at sample ``k``."""
        e = ref.q - y_meas
        if self._e_prev is None:
            # start the filter at the true error rate if it is measured (no derivative kick)
            self.deriv = (ref.qd - yd_meas) if yd_meas is not None else np.zeros_like(e)
        else:
            self.deriv = (self.tf * self.deriv + (e - self._e_prev)) * self._filter
        self._e_prev = e
        i_new = self.integral + self.h * e
        u = self.kp * e + self.ki * i_new + self.kd * self.deriv
        # the clipping branch is rare: test for it with one comparison (this runs every sample)
        if not (self._limited and (np.abs(u) > self.u_limit).any()):
            self.integral = i_new
            return u
        lim = self.u_limit
        u_sat = np.minimum(np.maximum(u, -lim), lim)
        winding = (u != u_sat) & (
            self.ki * e * u > 0.0
        )  # clipped, and the error pushes further out
        self.integral = np.where(winding, self.integral, i_new)
        u = self.kp * e + self.ki * self.integral + self.kd * self.deriv
        return np.minimum(np.maximum(u, -lim), lim)


# ------------------------------------------------------------------------------------------------
# seed 001 dual loop with dynamic feedforward
# ------------------------------------------------------------------------------------------------
def table1_gains(n_axes: int) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(Kv, Kp, T)`` per joint: seed 001 Table 1 for joints 1-4, joint 4's for the rest.

    Kv in (torque unit) per rad/s, Kp in 1/s, T in s.  Joints 5.. are an assumption
    (:data:`DUAL_LOOP_DISTAL`).
    """
    n = int(n_axes)
    rows = np.vstack([DUAL_LOOP_TABLE1, np.tile(DUAL_LOOP_DISTAL, (max(n - 4, 0), 1))])[:n]
    return rows[:, 0].copy(), rows[:, 1].copy(), rows[:, 2].copy()


@dataclass
class DualLoop:
    """Seed 001's dual-loop control with internal error compensation and dynamic feedforward.

    Per joint, sampled at ``h`` (backward-Euler integral):

    ``v_cmd = Kp (e + (1/T) int(e)) + q_ref'``   outer position PI (eq. 9) plus ``Gc(s) = s``
    (eq. 12: the reference velocity is fed into the velocity loop),
    ``u = J Kv (v_cmd - q') + (M q_ref'' + V q_ref' + G q_ref)``  inner velocity P plus the
    linearised dynamic feedforward of eq. 13.

    Units: ``u`` is a joint torque [N m] on the rigid plant (``J`` in N m s^2/rad, default 1, so
    ``Kv`` is in N m s/rad) or the input of eq. 41 on the axis plant.  Seed 001 drives a current
    loop; the conversion to torque (torque constant, gear) is folded into ``J Kv`` and into the
    identified ``M, V, G``.  ``J`` lets ``Kv = 100`` be read as an inner-loop bandwidth in 1/s
    (``J`` = nominal joint inertia).

    Parameters
    ----------
    kv, kp, ti
        Velocity gain, position gain [1/s], integral time [s] per joint.  If only one of
        ``kp``/``ti`` is given the other follows from ``Kp = 2/T`` (eq. 10, damping sqrt(2)/2);
        if both are ``None``, seed 001 Table 1 (joints 5.. assumed, see :func:`table1_gains`).
        ``kv = None`` -> 100 (seed 001 Sec. 4.1).
    inertia
        Scale ``J`` of the velocity loop, per joint (default 1).
    feedforward
        ``(M, V, G)`` per joint (eq. 13) or ``None`` for no dynamic feedforward.
    u_limit
        Optional symmetric command limit; the integrator is frozen while clipped (anti-windup).
    check_rate
        If true, :meth:`reset` rejects gains whose outer loop is unstable at the sample rate
        even with an ideal inner loop (``q' = v_cmd``): spectral radius of
        ``[[1 - h Kp (1 + h/T), -h Kp/T], [h, 1]]`` must be < 1 (with ``T = 2/Kp``:
        ``h Kp < 2 sqrt(3) - 2 = 1.46``).
    """

    kv: ArrayLike | None = None
    kp: ArrayLike | None = None
    ti: ArrayLike | None = None
    inertia: ArrayLike = 1.0
    feedforward: tuple[ArrayLike, ArrayLike, ArrayLike] | None = None
    u_limit: ArrayLike | None = None
    check_rate: bool = True
    h: float = field(default=0.0, init=False)

    def with_feedforward(self, m: ArrayLike, v: ArrayLike, g: ArrayLike) -> DualLoop:
        """A copy of this controller with dynamic feedforward ``(M, V, G)`` (eq. 13)."""
        return replace(self, feedforward=(m, v, g))

    def reset(self, h: float, n_axes: int) -> None:
        """Resolve gains for ``n_axes`` joints, check them at period ``h`` [s], clear the integral."""
        self.h = _check_h(h)
        n = int(n_axes)
        kv0, kp0, ti0 = table1_gains(n)
        self.kv_ = axis_vector(
            "kv", 100.0 if self.kv is None else self.kv, n
        )  # seed 001 Sec. 4.1: Kv = 100
        if self.kp is None and self.ti is None:
            kp, ti = kp0, ti0
        elif self.kp is None:
            ti = axis_vector("ti", self.ti, n)
            kp = 2.0 / ti  # seed 001 eq. 10
        elif self.ti is None:
            kp = axis_vector("kp", self.kp, n)
            ti = 2.0 / kp  # seed 001 eq. 10
        else:
            kp, ti = axis_vector("kp", self.kp, n), axis_vector("ti", self.ti, n)
        if np.any(kp <= 0) or np.any(ti <= 0):
            raise InputError(
                f"expected positive Kp and T, found Kp={kp!r}, T={ti!r}", where="DualLoop"
            )
        self.kp_, self.ti_ = kp, ti
        self.inertia_ = axis_vector("inertia", self.inertia, n)
        if self.feedforward is None:
            self.ff_ = np.zeros((3, n))
        else:
            if len(self.feedforward) != 3:
                raise InputError(
                    f"expected (M, V, G), found {len(self.feedforward)} items", where="feedforward"
                )
            self.ff_ = np.stack(
                [axis_vector(nm, x, n) for nm, x in zip(("M", "V", "G"), self.feedforward)]
            )
        self.u_limit_ = _limits("u_limit", self.u_limit, n)
        self._limited = bool(np.any(np.isfinite(self.u_limit_)))
        self._gain = self.inertia_ * self.kv_
        self._has_ff = bool(np.any(self.ff_ != 0.0))
        if self.check_rate:
            rho = self.outer_loop_spectral_radius(self.h)
            bad = np.flatnonzero(rho >= 1.0)
            if bad.size:
                j = int(bad[0])
                raise InfeasibleError(
                    f"DualLoop: outer position loop of joint {j + 1} (Kp={kp[j]:g} 1/s, T={ti[j]:g} s) is unstable "
                    f"at h={self.h:g} s (spectral radius {rho[j]:.3f}); raise the control rate (h*Kp < 1.46 for "
                    f"T = 2/Kp) or lower Kp"
                )
        self.integral = np.zeros(n)

    def outer_loop_spectral_radius(self, h: float) -> FloatArray:
        """Spectral radius per joint of the sampled outer loop with an ideal inner loop."""
        hk, hi = h * self.kp_, h / self.ti_
        a = np.zeros((self.kp_.size, 2, 2))
        a[:, 0, 0] = 1.0 - hk * (1.0 + hi)
        a[:, 0, 1] = -hk / self.ti_
        a[:, 1, 0] = h
        a[:, 1, 1] = 1.0
        return np.max(np.abs(np.linalg.eigvals(a)), axis=-1)

    def feedforward_torque(self, ref: Reference) -> FloatArray:
        """Eq. 13: ``M q_ref'' + V q_ref' + G q_ref`` per joint."""
        return self.ff_[0] * ref.qdd + self.ff_[1] * ref.qd + self.ff_[2] * ref.q

    def command(
        self, k: int, y_meas: FloatArray, yd_meas: FloatArray | None, ref: Reference
    ) -> FloatArray:
        """Torque (or eq. 41 input) at sample ``k``."""
        if yd_meas is None:
            raise InputError("DualLoop needs the measured rate, found None", where="yd_meas")
        e = ref.q - y_meas
        i_new = self.integral + self.h * e
        gain = self._gain
        u = gain * (self.kp_ * (e + i_new / self.ti_) + ref.qd - yd_meas)
        if self._has_ff:
            ff = self.feedforward_torque(ref)
            u += ff
        else:
            ff = 0.0
        # the clipping branch is rare: test for it with one comparison (this runs every sample)
        if not (self._limited and (np.abs(u) > self.u_limit_).any()):
            self.integral = i_new
            return u
        lim = self.u_limit_
        u_sat = np.minimum(np.maximum(u, -lim), lim)
        winding = (u != u_sat) & (e * u > 0.0)  # clipped, and the error pushes further out
        if winding.any():
            self.integral = np.where(winding, self.integral, i_new)
            u = gain * (self.kp_ * (e + self.integral / self.ti_) + ref.qd - yd_meas) + ff
            return np.minimum(np.maximum(u, -lim), lim)
        self.integral = i_new
        return u_sat


# ------------------------------------------------------------------------------------------------
# closed-loop simulation
# ------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Tracking:
    """Result of :func:`simulate` (arrays of shape ``(N, n_axes)`` unless noted).

    Attributes
    ----------
    t
        Sample times, s, shape ``(N,)``.
    q, qd
        Measured joint positions [rad] and rates [rad/s] at each sample.
    q_true
        Exact plant positions [rad] (differs from ``q`` only with encoder quantisation).
    u
        Controller command held over each sample (plant units).
    u_applied
        The input that acted on the plant (after the plant's saturation).
    error
        Joint tracking error ``q_ref - q_true`` [rad].
    wall_time
        Wall-clock seconds spent in the time loop.
    """

    t: FloatArray
    q: FloatArray
    qd: FloatArray
    q_true: FloatArray
    u: FloatArray
    u_applied: FloatArray
    error: FloatArray
    wall_time: float

    @property
    def max_abs_error(self) -> FloatArray:
        """Largest ``|error|`` per axis, rad."""
        return np.max(np.abs(self.error), axis=0)

    @property
    def mean_abs_error(self) -> FloatArray:
        """Mean ``|error|`` per axis, rad."""
        return np.mean(np.abs(self.error), axis=0)

    @property
    def realtime_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return float((self.t[-1] - self.t[0]) / max(self.wall_time, 1e-12))


def _check_trajectory(
    t: ArrayLike, refs: dict[str, ArrayLike], n: int
) -> tuple[FloatArray, list[FloatArray], float]:
    tt = np.asarray(t, dtype=float)
    if tt.ndim != 1 or tt.size < 2:
        raise InputError(
            f"expected a 1-D array of at least 2 sample times, found shape {tt.shape}", where="t"
        )
    if not np.all(np.isfinite(tt)):
        raise InputError("expected finite sample times, found non-finite values", where="t")
    dt = np.diff(tt)
    h = float(dt[0])
    if h <= 0 or np.max(np.abs(dt - h)) > 1e-9 * max(1.0, float(np.max(np.abs(tt)))):
        raise InputError(
            f"expected uniformly spaced increasing samples, found steps in "
            f"[{dt.min():.3g}, {dt.max():.3g}] s",
            where="t",
        )
    out = []
    for name, r in refs.items():
        arr = np.asarray(r, dtype=float)
        if arr.shape != (tt.size, n):
            raise InputError(f"expected shape ({tt.size}, {n}), found {arr.shape}", where=name)
        if not np.all(np.isfinite(arr)):
            raise InputError("expected finite values, found non-finite entries", where=name)
        out.append(arr)
    return tt, out, h


def simulate(
    plant: Plant,
    controller: Controller,
    t: ArrayLike,
    q_ref: ArrayLike,
    qd_ref: ArrayLike,
    qdd_ref: ArrayLike,
    *,
    disturbance: Disturbance | None = None,
    q0: ArrayLike | None = None,
    qd0: ArrayLike | None = None,
) -> Tracking:
    """Run ``controller`` against ``plant`` along a sampled joint reference.

    At each sample ``k`` the plant is measured, the controller computes ``u_k``, and the plant
    is stepped from ``t_k`` to ``t_{k+1}`` with ``u_k`` held (no computation delay).

    Parameters
    ----------
    plant
        An :class:`~planner.plants.AxisPlant`, :class:`~planner.plants.RigidBodyPlant` or alike.
    controller
        :class:`MDC`, :class:`PID`, :class:`DualLoop` or alike.
    t
        Uniform sample times, s, shape ``(N,)``; the control period is ``t[1] - t[0]``.
    q_ref, qd_ref, qdd_ref
        Reference positions [rad], rates [rad/s], accelerations [rad/s^2], shape ``(N, n_axes)``.
    disturbance
        Passed to ``plant.step`` (e.g. :func:`planner.plants.table7_disturbance`).
    q0, qd0
        Initial plant state; default the reference's first sample.

    Returns
    -------
    Tracking

    Raises
    ------
    InputError
        Non-uniform or non-finite ``t``, reference arrays of the wrong shape or non-finite.
    InfeasibleError
        The closed loop diverged (overflow or a non-finite command), or a controller rejects
        its gains at this rate (:class:`DualLoop`).
    """
    n = plant.n_axes
    tt, (qr, qdr, qddr), h = _check_trajectory(
        t, {"q_ref": q_ref, "qd_ref": qd_ref, "qdd_ref": qdd_ref}, n
    )
    plant.reset(qr[0] if q0 is None else q0, qdr[0] if qd0 is None else qd0)
    controller.reset(h, n)
    nt = tt.size
    q_m, qd_m, q_t, u_c, u_a = (np.empty((nt, n)) for _ in range(5))
    start = time.perf_counter()
    with np.errstate(over="raise", invalid="raise"):
        try:
            _run(plant, controller, tt, qr, qdr, qddr, h, disturbance, q_m, qd_m, q_t, u_c, u_a)
        except FloatingPointError as exc:
            raise InfeasibleError(f"closed loop diverged: {exc}") from exc
    wall = time.perf_counter() - start
    return Tracking(
        t=tt, q=q_m, qd=qd_m, q_true=q_t, u=u_c, u_applied=u_a, error=qr - q_t, wall_time=wall
    )


def _check_commands(u_c: FloatArray, start: int, stop: int, tt: FloatArray) -> None:
    """Raise for the first non-finite command among samples ``start..stop-1``."""
    block = u_c[start:stop]
    if not np.all(np.isfinite(block)):
        k = start + int(np.flatnonzero(~np.all(np.isfinite(block), axis=1))[0])
        raise InfeasibleError(
            f"closed loop diverged: non-finite command at sample {k} (t={tt[k]:g} s)"
        )


def _run(
    plant: Plant,
    controller: Controller,
    tt: FloatArray,
    qr: FloatArray,
    qdr: FloatArray,
    qddr: FloatArray,
    h: float,
    disturbance: Disturbance | None,
    q_m: FloatArray,
    qd_m: FloatArray,
    q_t: FloatArray,
    u_c: FloatArray,
    u_a: FloatArray,
) -> None:
    """The time loop of :func:`simulate` (fills the output arrays in place).

    This is the hot loop (one pass per control period, 240,000 for a minute at 4 kHz), so the
    commands are checked for finiteness in blocks rather than one by one: a non-finite command
    is still reported at its own sample, with the plant stepped at most one block past it.
    """
    nt = tt.size
    measure, command, step = plant.measure, controller.command, plant.step
    checked_to = 0
    for k in range(nt):
        y, yd = measure()
        u_c[k] = command(k, y, yd, Reference(qr[k], qdr[k], qddr[k]))
        q_m[k] = y
        qd_m[k] = yd
        q_t[k] = plant.position
        if k - checked_to >= _CHECK_BLOCK:
            _check_commands(u_c, checked_to, k + 1, tt)
            checked_to = k + 1
        if k + 1 < nt:
            step(u_c[k], tt[k], h, disturbance, checked=True)
    _check_commands(u_c, checked_to, nt, tt)
    u_a[:] = plant.applied_input(u_c)

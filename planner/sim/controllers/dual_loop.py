"""Seed 001's dual loop: outer position PI, inner velocity P, ``Gc(s) = s``, dynamic feedforward.

In: seed 001 Table 1 gains (or given ``Kv, Kp, T``), the velocity-loop scale ``J``, optionally the
identified feedforward ``(M, V, G)`` of eq. 13 and, per sample, the measured joints and the
reference.  Out: the joint torque (N m) or eq. 41 input held over the sample.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Final

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner.sim.controllers.interfaces import Reference
from planner.sim.controllers.validation import check_period, command_limits
from planner.sim.plants import axis_vector
from robots.errors import InfeasibleError, InputError

FloatArray = NDArray[np.float64]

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
# assumption: with ``inertia_matrix`` the velocity loop's M(q) is refreshed every 4 samples (1 ms at
# 4 kHz: at joint rates of ~1 rad/s M changes by ~0.1 % in that time; one crba call saved in 4).
INERTIA_EVERY: Final[int] = 4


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
    inertia_matrix
        Optional ``q -> M(q)`` (robot order, ``(n, n)``): the velocity loop's scale becomes the
        joint-space inertia at the measured joints, ``u = M(q) Kv (v_cmd - q') + ff`` (a
        decoupled inner loop on a coupled arm; ``inertia`` is then ignored), evaluated every
        ``inertia_every`` samples.
    inertia_every
        Samples between evaluations of ``inertia_matrix`` (default :data:`INERTIA_EVERY`).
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
    inertia_matrix: Callable[[FloatArray], FloatArray] | None = None
    inertia_every: int = INERTIA_EVERY
    feedforward: tuple[ArrayLike, ArrayLike, ArrayLike] | None = None
    u_limit: ArrayLike | None = None
    check_rate: bool = True
    h: float = field(default=0.0, init=False)

    def with_feedforward(self, m: ArrayLike, v: ArrayLike, g: ArrayLike) -> DualLoop:
        """A copy of this controller with dynamic feedforward ``(M, V, G)`` (eq. 13)."""
        return replace(self, feedforward=(m, v, g))

    def reset(self, h: float, n_axes: int) -> None:
        """Resolve gains for ``n_axes`` joints, check them at period ``h`` [s], clear the integral."""
        self.h = check_period(h)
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
        self.u_limit_ = command_limits("u_limit", self.u_limit, n)
        self._limited = bool(np.any(np.isfinite(self.u_limit_)))
        self._gain = self.inertia_ * self.kv_
        if int(self.inertia_every) != self.inertia_every or self.inertia_every < 1:
            raise InputError(
                f"expected a positive integer, found {self.inertia_every!r}", where="inertia_every"
            )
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

    @staticmethod
    def inner_loop(gain: FloatArray, v_err: FloatArray) -> FloatArray:
        """The velocity loop's output: ``J Kv v_err`` (per joint) or ``M(q) Kv v_err`` (matrix)."""
        return gain * v_err if gain.ndim == 1 else gain @ v_err

    def holding_integral(self, u_hold: FloatArray, q_hold: FloatArray) -> FloatArray:
        """The integral that holds the plant at rest at ``q_hold`` with input ``u_hold``.

        At rest on the reference ``u = J Kv Kp I / T + G q`` (``M(q) Kv Kp I / T`` with the matrix).
        """
        rest = u_hold - self.ff_[2] * q_hold
        if self.inertia_matrix is not None:
            rest = np.linalg.solve(self.inertia_matrix(q_hold), rest)
            return rest / (self.kv_ * self.kp_ / self.ti_)
        return rest / (self.inertia_ * self.kv_ * self.kp_ / self.ti_)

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
        if self.inertia_matrix is not None:
            if k % self.inertia_every == 0 or self._gain.ndim == 1:
                self._gain = self.inertia_matrix(y_meas) * self.kv_  # M(q) diag(Kv)
            gain = self._gain
        u = self.inner_loop(gain, self.kp_ * (e + i_new / self.ti_) + ref.qd - yd_meas)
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
            w = self.kp_ * (e + self.integral / self.ti_) + ref.qd - yd_meas
            u = self.inner_loop(gain, w) + ff
            return np.minimum(np.maximum(u, -lim), lim)
        self.integral = i_new
        return u_sat

"""The coupled rigid-body plant: a pinocchio arm with armature, friction and torque saturation.

In: a pinocchio ``Model``, friction and torque limits per joint, a torque per control period
(N m, held) and an optional disturbance.  Out: the joint state ``(q, q')`` in rad and rad/s after
fixed sub-steps of RK4 or of the explicit midpoint rule (``pinocchio.aba``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Literal

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from planner.sim.plants.disturbance import Disturbance, SineDisturbance, eval_disturbance
from planner.sim.plants.interface import Plant
from planner.sim.plants.validation import (
    axis_vector,
    check_state,
    encoder_resolution,
    limit_vector,
    positive_scalar,
    quantise,
)
from robots.errors import InputError

FloatArray = NDArray[np.float64]


def _no_disturbance(t: float) -> None:
    return None


class RigidBodyPlant(Plant):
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
        self.coulomb_velocity = positive_scalar("coulomb_velocity", coulomb_velocity)
        self.torque_limit = limit_vector(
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
        self._resolution = encoder_resolution(counts_per_rev)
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
        self._q = check_state("q0", q0, n)
        self._v = check_state("qd0", qd0, n)
        self._qq_prev = quantise(self._q, self._resolution)
        self._h_last = None

    def measure(self) -> tuple[FloatArray, FloatArray]:
        """Measured position [rad] and rate [rad/s] (optionally encoder-quantised).

        Without quantisation these are the state arrays themselves, not copies: a step replaces
        them, it never writes into them, so a caller may keep them.
        """
        if self._resolution is None:
            return self._q, self._v
        qq = quantise(self._q, self._resolution)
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
        return lambda t: eval_disturbance(disturbance, t, n)

    def _midpoint_undisturbed(
        self, q: FloatArray, v: FloatArray, tau: FloatArray, dt: float
    ) -> tuple[FloatArray, FloatArray]:
        """``substeps`` explicit-midpoint sub-steps of ``dt`` [s] without a disturbance.

        The same arithmetic as the general branch of :meth:`_advance` with the friction inlined
        and no per-call dispatch: this is the rigid plant's hot loop at 4 kHz (profiled: the
        method calls and the disturbance closure cost as much as the two ``aba`` calls).
        """
        aba, model, data = pin.aba, self.model, self.data
        fv, fc, inv_vc = self.viscous, self.coulomb, self._inv_vc
        tanh = np.tanh
        half = 0.5 * dt
        for _ in range(self.substeps):
            k1v = aba(model, data, q, v, tau - (fv * v + fc * tanh(v * inv_vc)))
            v_mid = v + half * k1v
            k2v = aba(
                model, data, q + half * v, v_mid, tau - (fv * v_mid + fc * tanh(v_mid * inv_vc))
            )
            q = q + dt * v_mid
            v = v + dt * k2v
        return q, v

    def _advance(
        self, uu: FloatArray, t0: float, h: float, disturbance: Disturbance | None
    ) -> None:
        """Advance from ``t0`` to ``t0 + h`` [s] with the saturated torque ``u`` [N m] held.

        The step of :meth:`step` (``checked=True`` there skips the shape and finiteness check
        of ``u``, for a caller that checks its commands itself, such as
        :func:`planner.sim.controllers.simulate`).
        """
        n = self.n_axes
        lim = self.torque_limit
        tau = np.minimum(np.maximum(uu, -lim), lim)
        qq_prev = self._q if self._resolution is None else quantise(self._q, self._resolution)
        dt = h / self.substeps
        half = 0.5 * dt
        q, v = self._q, self._v
        acc = self.acceleration
        t = t0
        if disturbance is None and self.integrator == "midpoint":
            q, v = self._midpoint_undisturbed(q, v, tau, dt)
            self._q, self._v = q, v
            self._qq_prev = qq_prev
            self._h_last = float(h)
            return
        dist = self._disturbance_at(disturbance, n)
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

"""Stability of the sampled loops: spectral radii of the PID baseline and of the dual loop.

In: the per-axis model of eq. 41 (``a1, a2, b``) or the linearised arm (``M(q)^-1``, damping) at
reference samples, the gains and the control period ``h`` [s].  Out: spectral radii of the
closed loops sampled with a zero-order hold (< 1: stable) and the PID baseline's pole (rad/s).
"""

from __future__ import annotations

from typing import Final

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import expm

from planner.sim.controllers import table1_gains
from robots.errors import InfeasibleError

FloatArray = NDArray[np.float64]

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


def pid_radius(a1: FloatArray, a2: FloatArray, b: FloatArray, pole: float, h: float) -> FloatArray:
    """Spectral radius per axis of :meth:`PID.pole_placement` on eq. 41 sampled at ``h`` (ZOH).

    State ``[y, y', integral, filtered derivative, previous error]``, reference zero, the
    derivative filter ``tf = 2 h`` of :class:`~planner.sim.controllers.PID`.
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


def pid_pole(a1: FloatArray, a2: FloatArray, b: FloatArray, h: float) -> float:
    """The fastest pole of :data:`PID_POLES` whose sampled loop is stable with margin on every axis."""
    for pole in PID_POLES:
        if np.all(pid_radius(a1, a2, b, pole, h) <= PID_RADIUS_MAX):
            return pole
    raise InfeasibleError(
        f"no PID pole in {PID_POLES} rad/s gives a stable sampled loop at {1.0 / h:g} Hz; "
        "raise rate_hz"
    )


def dual_loop_radius(
    inv_mass: FloatArray,
    a1: FloatArray,
    damping: FloatArray,
    inertia: FloatArray,
    h: float,
    gains: tuple[FloatArray, FloatArray, FloatArray] | None = None,
) -> float:
    """Largest spectral radius of the linearised sampled dual loop over reference samples.

    Plant per sample ``q'' = -A1 q - D q' + B u`` (``B = M(q)^-1``, ``D = M^-1 Fv``, ``A1 = 0`` on the
    rigid plant without the gravity gradient and Coriolis terms; diagonal on the axis plant),
    zero-order hold at ``h``; controller :class:`~planner.sim.controllers.DualLoop` with ``gains``
    (default seed 001 Table 1) and ``J = inertia``; reference zero.  ``< 1`` means the loop is
    stable at this rate.

    Parameters
    ----------
    inv_mass, damping
        ``(S, n, n)`` input and damping matrices per sample.
    a1
        ``(n,)`` stiffness per axis (1/s^2).
    inertia
        ``(n,)`` the loop's ``J``, or ``(S, n, n)`` the matrix ``M(q)`` per sample of a
        :class:`~planner.sim.controllers.DualLoop` with ``inertia_matrix``.
    h
        Control period, s.
    gains
        ``(Kv, Kp, T)`` per joint (N m s/rad per unit J, 1/s, s); ``None``: seed 001 Table 1.
    """
    n = inv_mass.shape[-1]
    kv, kp, ti = table1_gains(n) if gains is None else gains  # seed 001 Table 1 (5.. assumed)
    per_sample = inertia.ndim == 3
    worst = 0.0
    for s, (b, d) in enumerate(zip(inv_mass, damping)):
        # u = G (Kp (e (1 + h/T) + I/T) - q'), e = -q; G = diag(J Kv) or M(q_s) diag(Kv)
        g = inertia[s] * kv[None, :] if per_sample else np.diag(inertia * kv)
        k = np.hstack([-g * (kp * (1.0 + h / ti))[None, :], -g, g * (kp / ti)[None, :]])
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

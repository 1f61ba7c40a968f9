"""Disturbances that act on the plants: a sine integrated exactly, or any callable ``d(t)``.

In: amplitude, angular frequency and phase (or a callable of time in s).  Out: per-axis values
at a time, which the plants add as an acceleration (rad/s^2) or at their input.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robots.errors import InputError

FloatArray = NDArray[np.float64]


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


#: What a plant accepts as a disturbance: a :class:`SineDisturbance` or any ``t -> d(t)``.
Disturbance = SineDisturbance | Callable[[float], ArrayLike]


def eval_disturbance(disturbance: Disturbance, t: float, n: int) -> FloatArray:
    """``disturbance(t)`` at time ``t`` [s] as a finite vector of ``n`` axes (a broadcast view)."""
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

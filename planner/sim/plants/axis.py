"""The identified, decoupled per-axis plant of seed 000 eq. 41 and its Table 6 parameters.

In: ``a1, a2, b`` per axis (or seed 000 Table 6), a held input per control period and an optional
disturbance.  Out: the exact state ``(y, y')`` in rad and rad/s after each step (matrix
exponential of an augmented linear system), optionally encoder-quantised when measured.
"""

from __future__ import annotations

from typing import Final, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import expm

from planner.sim.plants.disturbance import Disturbance, SineDisturbance, eval_disturbance
from planner.sim.plants.interface import Plant
from planner.sim.plants.validation import (
    axis_vector,
    check_state,
    encoder_resolution,
    quantise,
)
from robots.errors import InputError

FloatArray = NDArray[np.float64]

# --- seed 000 Table 6: identified per-axis plant parameters of eq. 41 --------------------------
# Rows: axes 1..7.  Columns: a1 [1/s^2], a2 [1/s], b [(rad/s^2) per unit u], three times: at
# "The origin position", at "Another position" and "The average values".  (Axis 6 at the other
# position repeats axis 7's origin a2 and b, 109.18 and 5843.03 -- probably a copy slip in the
# seed, kept as printed.)
_TABLE6: Final[FloatArray] = np.array(
    [
        [27.49, 51.61, 11040.38, 47.82, 336.44, 21973.4, 37.66, 194.03, 16506.89],
        [30.27, 118.80, 12778.80, 28.41, 71.96, 2078.33, 29.34, 95.38, 7428.57],
        [32.08, 172.41, 15161.34, 30.83, 262.84, 16473.30, 31.46, 217.635, 15817.32],
        [26.85, 199.16, 13076.1, 24.09, 287.34, 12901.37, 25.47, 243.25, 12988.74],
        [24.96, 212.36, 9965.6, 25.44, 240.94, 13842.1, 25.20, 226.65, 11433.49],
        [10.11, 82.94, 5278.8, 14.83, 109.18, 5843.03, 12.47, 96.06, 5560.92],
        [9.80, 109.18, 5843.03, 11.89, 115.27, 9083.61, 10.85, 112.23, 7463.32],
    ]
)
# seed 000 Table 6, "The origin position" rows, ``(7, 3)``: a1, a2, b.
AXIS_TABLE6_ORIGIN: Final[FloatArray] = _TABLE6[:, 0:3].copy()
# seed 000 Table 6, "Another position" rows.
AXIS_TABLE6_OTHER: Final[FloatArray] = _TABLE6[:, 3:6].copy()
# seed 000 Table 6, "The average values" rows -- the parameters the seed (and this project) uses.
AXIS_TABLE6: Final[FloatArray] = _TABLE6[:, 6:9].copy()


# ------------------------------------------------------------------------------------------------
# per-axis plant, seed 000 eq. 41
# ------------------------------------------------------------------------------------------------
class AxisPlant(Plant):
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
        self._resolution = encoder_resolution(counts_per_rev)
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
        self._z = np.stack([check_state("q0", q0, n), check_state("qd0", qd0, n)], axis=1)
        self._yq_prev = quantise(self._z[:, 0], self._resolution)
        self._h_last = None

    def measure(self) -> tuple[FloatArray, FloatArray]:
        """Measured position [rad] and rate [rad/s] at the current sample."""
        y = self._z[:, 0]
        if self._resolution is None:
            return y.copy(), self._z[:, 1].copy()
        yq = quantise(y, self._resolution)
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

    def _advance(
        self, uu: FloatArray, t0: float, h: float, disturbance: Disturbance | None
    ) -> None:
        """Advance the state exactly from ``t0`` to ``t0 + h`` with ``u`` held (:meth:`step`).

        Parameters
        ----------
        uu
            Input per axis, shape ``(n_axes,)`` (units of eq. 41).
        t0
            Start time of the step, s (used by the disturbance).
        h
            Step length, s.
        disturbance
            ``None``, a :class:`SineDisturbance` (exact) or a callable ``d(t)`` (first-order hold).
        """
        n = self.n_axes
        y_prev_q = quantise(self._z[:, 0], self._resolution)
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
            d0 = eval_disturbance(disturbance, t0, n)
            d1 = eval_disturbance(disturbance, t0 + h, n)
            z += d0[:, None] * blk[:, :, 3] + ((d1 - d0) / h)[:, None] * blk[:, :, 4]
        self._z = z
        self._yq_prev = y_prev_q
        self._h_last = float(h)

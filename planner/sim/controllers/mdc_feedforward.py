"""MDC with model feedforward: the exact sampled inverse of eq. 41 along the reference (beyond the seed).

In: the per-axis model of eq. 41 (``a1, a2, b``), the manifold coefficient ``c``, the whole
reference position ``q_ref`` [rad] (and its first rate [rad/s]) and, per sample, the measured
``y`` [rad], ``y'`` [rad/s].  Out: the input of eq. 41 held over the sample.
"""

from __future__ import annotations

from typing import Final

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import expm
from scipy.signal import lfilter

from planner.sim.controllers.interfaces import Reference
from planner.sim.controllers.mdc import MDC, MDC_C
from robots.errors import InfeasibleError, InputError

FloatArray = NDArray[np.float64]

#: Largest magnitude of the feedforward's internal (zero) dynamics accepted, per sample.
#: assumption: 0.99 -- the zero tends to -1 as h -> 0 (relative degree 2); it rings in the
#: rate only (the position meets the reference at every sample), decaying by 1 % per sample.
ZERO_RADIUS_MAX: Final[float] = 0.99


def zoh_model(
    a1: FloatArray, a2: FloatArray, b: FloatArray, h: float
) -> tuple[FloatArray, FloatArray]:
    """Exact zero-order-hold discretisation of eq. 41 per axis at period ``h`` [s].

    Returns ``Phi`` ``(n, 2, 2)`` and ``Gamma`` ``(n, 2)``: ``x(k+1) = Phi x(k) + Gamma u(k)`` for
    ``x = [y, y']`` (rad, rad/s) and ``u`` held over the sample.
    """
    n = a1.size
    m = np.zeros((n, 3, 3))
    m[:, 0, 1] = 1.0
    m[:, 1, 0] = -a1
    m[:, 1, 1] = -a2
    m[:, 1, 2] = b
    e = expm(m * h)
    return e[:, :2, :2].copy(), e[:, :2, 2].copy()


class MDCFeedforward(MDC):
    r"""Seed 000's manifold law on the exact sampled model, plus the model's feedforward of the reference.

    Beyond the seed (issue 18).  Two departures from :class:`MDC`, each removing one error the
    seed's law keeps at 250 Hz:

    1. *Feedforward by the exact sampled inverse of eq. 41.*  A held input cannot follow a
       reference whose required input ramps within the sample (with Table 6's damping,
       ``a2 h`` = 0.4-0.97 at 250 Hz, the input ``(y_d'' + a2 y_d' + a1 y_d)/b`` ramps by
       ``a2 y_d'' h / b`` per sample wherever the reference accelerates).  The feedforward is the
       model's own trajectory ``z(k)`` driven by ``u_ff(k)`` chosen so that its position meets the
       reference at every sample: ``z(k+1) = Phi z(k) + Gamma u_ff(k)`` with
       ``z_1(k+1) = y_d(k+1)``, ``z(0) = (y_d(0), y_d'(0))`` (``Phi, Gamma``: :func:`zoh_model`).
       Hence ``u_ff(k) = (y_d(k+1) - Phi_11 y_d(k) - Phi_12 z_2(k)) / Gamma_1`` and the rate obeys
       ``z_2(k+1) = p z_2(k) + ...`` with the sampled zero ``p = Phi_22 - Gamma_2 Phi_12 / Gamma_1``
       (|p| < 1 checked).  For a slow reference ``u_ff`` is eq. 41's inverse
       ``(y_d'' + a2 y_d' + a1 y_d)/b`` averaged over the sample, ``z_2`` the reference's rate.
    2. *Manifold law on the exact model.*  With ``e = z - x`` (``x = [y, y']`` measured), eq. 47's
       Euler prediction becomes exact: ``e(k+1) = Phi e - Gamma v`` for the feedback part ``v`` of
       ``u = u_ff + v + u_es``; ``v = w Phi e / (w Gamma)`` with ``w = [c, 1]`` puts the next
       sample on the manifold ``e_2 + c e_1 = 0`` (eq. 47's ``x_2^* = -c x_1``), and eq. 46's
       estimator reads ``u_es(k) = u_es(k-1) + (e_2(k) - e_2^*(k)) / Gamma_2``.

    On the exact plant without disturbance, started on the reference, ``e`` stays zero: the
    position is exact at every sample (tests).  What remains is the disturbance, seen one sample
    late by ``u_es``, and the model error.

    Parameters
    ----------
    q_ref
        Reference positions on the control grid, ``(N, n_axes)`` [rad]; ``command(k, ...)`` uses
        sample ``k`` and ``k + 1``.
    qd0
        Reference rate at the first sample, ``(n_axes,)`` [rad/s].
    a1, a2, b, c, u_limit
        As :class:`MDC` (``None`` model parameters: seed 000 Table 6 averages; ``c`` seed 000
        Table 7: 20).
    """

    def __init__(
        self,
        q_ref: ArrayLike,
        qd0: ArrayLike,
        a1: ArrayLike | None = None,
        a2: ArrayLike | None = None,
        b: ArrayLike | None = None,
        *,
        c: ArrayLike = MDC_C,
        u_limit: ArrayLike | None = None,
    ) -> None:
        super().__init__(a1, a2, b, c=c, u_limit=u_limit)
        qr = np.asarray(q_ref, dtype=float)
        if qr.ndim != 2 or qr.shape[0] < 2 or not np.all(np.isfinite(qr)):
            raise InputError(
                f"expected a finite (N >= 2, n_axes) reference, found shape {qr.shape}",
                where="q_ref",
            )
        v0 = np.asarray(qd0, dtype=float)
        if v0.shape != (qr.shape[1],) or not np.all(np.isfinite(v0)):
            raise InputError(
                f"expected a finite rate of shape ({qr.shape[1]},), found {v0.shape}", where="qd0"
            )
        self._q_ref, self._qd0 = qr, v0

    def reset(self, h: float, n_axes: int) -> None:
        """Resolve the model, discretise it at ``h`` [s], compute the feedforward, clear ``u_es``."""
        super().reset(h, n_axes)
        if self._q_ref.shape[1] != self.n_axes:
            raise InputError(
                f"expected a reference of {self.n_axes} axes, found {self._q_ref.shape[1]}",
                where="q_ref",
            )
        self.phi, self.gamma = zoh_model(self.a1, self.a2, self.b, self.h)
        self.zero = self.phi[:, 1, 1] - self.gamma[:, 1] * self.phi[:, 0, 1] / self.gamma[:, 0]
        bad = np.flatnonzero(np.abs(self.zero) >= ZERO_RADIUS_MAX)
        if bad.size:
            j = int(bad[0])
            raise InfeasibleError(
                f"MDCFeedforward: the sampled zero of axis {j + 1} is {self.zero[j]:.3f} at "
                f"h={self.h:g} s (|p| >= {ZERO_RADIUS_MAX}): the exact inverse rings; change the rate"
            )
        self.z, self.u_ff = self._feedforward()
        self._w = np.stack([self.c, np.ones(self.n_axes)], axis=1)
        self._wg = np.sum(self._w * self.gamma, axis=1)
        self._e2_star: FloatArray | None = None
        self._slope = np.zeros(self.n_axes)

    def _feedforward(self) -> tuple[FloatArray, FloatArray]:
        """The model trajectory ``z`` ``(N, n, 2)`` and the input ``u_ff`` ``(N, n)`` (vectorised)."""
        r = self._q_ref
        phi, gam, p = self.phi, self.gamma, self.zero
        ratio = gam[:, 1] / gam[:, 0]
        # z_2(k+1) = p z_2(k) + g(k), g(k) = Phi_21 r(k) + (Gamma_2/Gamma_1)(r(k+1) - Phi_11 r(k))
        g = phi[:, 1, 0] * r[:-1] + ratio * (r[1:] - phi[:, 0, 0] * r[:-1])
        z2 = np.empty_like(r)
        z2[0] = self._qd0
        for j in range(r.shape[1]):  # one first-order recursion per axis (scipy's C loop)
            zi = np.array([p[j] * self._qd0[j]])
            z2[1:, j] = lfilter([1.0], [1.0, -p[j]], g[:, j], zi=zi)[0]
        u = np.empty_like(r)
        u[:-1] = (r[1:] - phi[:, 0, 0] * r[:-1] - phi[:, 0, 1] * z2[:-1]) / gam[:, 0]
        u[-1] = u[-2]  # the last command is never held over a sample
        return np.stack([r, z2], axis=-1), u

    def command(
        self, k: int, y_meas: FloatArray, yd_meas: FloatArray | None, ref: Reference
    ) -> FloatArray:
        """Input at sample ``k``: feedforward, manifold feedback on the exact model, ``u_es``."""
        if yd_meas is None:
            raise InputError("MDCFeedforward needs the measured rate, found None", where="yd_meas")
        z = self.z[k]
        e1 = z[:, 0] - y_meas
        e2 = z[:, 1] - yd_meas
        if self._e2_star is not None:
            u_es_new = self.u_es + (e2 - self._e2_star) / self.gamma[:, 1]  # eq. 46, exact model
            self._slope = u_es_new - self.u_es
            self.u_es = u_es_new
        phi = self.phi
        pe1 = phi[:, 0, 0] * e1 + phi[:, 0, 1] * e2
        pe2 = phi[:, 1, 0] * e1 + phi[:, 1, 1] * e2
        v = (self.c * pe1 + pe2) / self._wg  # next sample on the manifold (eq. 47)
        u_ff = self.u_ff[k]
        u_es = self.u_es + self._slope
        u = u_ff + v + u_es
        u_app = np.clip(u, -self.u_limit, self.u_limit)
        self._e2_star = pe2 - self.gamma[:, 1] * (u_app - u_ff - self.u_es)
        return u_app


__all__ = ["MDCFeedforward", "ZERO_RADIUS_MAX", "zoh_model"]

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
    r"""Seed 000's MDC (eqs. 45-47) fed with the model's exact sampled inverse of the reference.

    Beyond the seed (issue 18).  MDC's law contains eq. 41's continuous inverse of the reference,
    ``(y_d'' + a2 y_d' + a1 y_d)/b``, held over the sample.  A held input cannot follow a
    reference whose required input ramps within the sample: with Table 6's damping (``a2 h`` =
    0.4-0.97 at 250 Hz) it ramps by about ``a2 y_d'' h / b`` per sample wherever the reference
    accelerates, and the manifold law (``c`` = 20: a 50 ms time constant) accumulates the miss --
    0.2 mm at the TCP on moves at suspended7's joint acceleration limits.  This controller feeds
    MDC a reference the held input *can* follow, with its exact input:

    * the model's own trajectory ``z(k)`` driven by ``u_ff(k)`` chosen so that its position meets
      the reference at every sample: ``z(k+1) = Phi z(k) + Gamma u_ff(k)`` (exact ZOH of eq. 41,
      :func:`zoh_model`) with ``z_1(k+1) = y_d(k+1)``, ``z(0) = (y_d(0), y_d'(0))``.  Hence
      ``u_ff(k) = (y_d(k+1) - Phi_11 y_d(k) - Phi_12 z_2(k)) / Gamma_1``, and the rate obeys
      ``z_2(k+1) = p z_2(k) + ...`` with the sampled zero ``p = Phi_22 - Gamma_2 Phi_12 / Gamma_1``
      (``|p| <`` :data:`ZERO_RADIUS_MAX` checked; -0.72 .. -0.88 on Table 6 at 250 Hz).  For a slow
      reference ``u_ff`` is eq. 41's inverse averaged over the sample and ``z_2`` the reference rate;
    * MDC's law unchanged (eqs. 45-47, ``c`` of Table 7) on the reference ``(z_1, z_2)`` with the
      acceleration ``b u_ff - a2 z_2 - a1 z_1``, so that its model inverse is ``u_ff``;
    * ``u_es`` of eq. 46 led by one sample (:class:`MDC` ``lead``, default 1): the disturbance is
      seen one sample late, the lead extrapolates it.

    On the exact plant without disturbance, started on the reference, the error stays zero: the
    position is exact at every sample (tests).  What remains is the disturbance (as sampled by
    ``u_es``) and the model error.

    Robustness (measured on issue 18's known circle, largest TCP error per axis): with the plant
    at Table 6's "origin" / "another position" rows and the model at the averages (input-gain
    ratios 0.28-1.72), ``lead = 0`` stays bounded like the seed's MDC (0.76 / 1.57 mm against
    MDC's 0.91 / 1.40 mm), while ``lead = 1`` diverges (``lead >= 0.25`` on the origin row): the
    lead doubles the loop gain of eq. 46's estimator.  The verification's plant is the model
    itself, where ``lead = 1`` gives 0.011 mm against 0.098 mm with ``lead = 0`` (MDC: 0.229 mm);
    on a real cell whose model is off by more than ~25 % use ``lead = 0``.

    Parameters
    ----------
    q_ref
        Reference positions on the control grid, ``(N, n_axes)`` [rad]; ``command(k, ...)`` uses
        samples ``k`` and ``k + 1`` (the planned reference is known ahead).
    qd0
        Reference rate at the first sample, ``(n_axes,)`` [rad/s].
    a1, a2, b, c, u_limit
        As :class:`MDC` (``None`` model parameters: seed 000 Table 6 averages; ``c`` seed 000
        Table 7: 20).
    lead
        As :class:`MDC` (default 1: one sample of extrapolation of ``u_es``).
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
        lead: float = 1.0,
    ) -> None:
        super().__init__(a1, a2, b, c=c, u_limit=u_limit, lead=lead)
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
                f"controller mdc-ff: the sampled zero of axis {j + 1} is {self.zero[j]:.3f} at "
                f"the sample time h = {self.h:g} s (|p| >= {ZERO_RADIUS_MAX}): the model's exact "
                "inverse rings; change the reference's rate (plan --rate, Hz) or use mdc"
            )
        self.z, self.u_ff = self._feedforward()
        # the acceleration whose model inverse (y'' + a2 y' + a1 y)/b is u_ff along z
        self.qdd_ff = self.b * self.u_ff - self.a2 * self.z[..., 1] - self.a1 * self.z[..., 0]

    def _feedforward(self) -> tuple[FloatArray, FloatArray]:
        """The model trajectory ``z`` ``(N, n, 2)`` and the input ``u_ff`` ``(N, n)`` (vectorised)."""
        from scipy.signal import lfilter  # here: scipy.signal costs ~1.4 s of start-up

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
        """MDC's input at sample ``k`` on the model trajectory (``ref`` itself is not used)."""
        z = self.z[k]
        return super().command(k, y_meas, yd_meas, Reference(z[:, 0], z[:, 1], self.qdd_ff[k]))


__all__ = ["MDCFeedforward", "ZERO_RADIUS_MAX", "zoh_model"]

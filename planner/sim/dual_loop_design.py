"""Gains of seed 001's dual loop for an arm: Table 1 where it is stable, else a design for the arm.

In: the linearised arm along the reference (``M(q)^-1``, damping ``M^-1 Fv`` per sample, the
stiffness per axis), the nominal joint inertias (mean diagonal of ``M``, kg m^2) and the control
period ``h`` [s].  Out: :class:`DualLoopGains` -- ``Kv``, ``Kp``, ``T`` and the velocity-loop scale
``J`` per joint, with the spectral radius of the sampled loop they give and where they came from.

Design rule
-----------
1. Seed 001's gains: Table 1 (joints 5.. take joint 4's), ``J = INNER_LOOP_RATIO Kp m / Kv`` with
   ``m`` the mean diagonal of ``M(q)``.  Kept whenever the linearised sampled loop is stable at the
   control rate (spectral radius < 1): spray6, the seed's own class of arm, keeps Table 1.
2. Otherwise (suspended7: radius 6.9 on the bundled panel) a design for the arm.  The decoupled
   ``J`` fails there through joint coupling: near ``q2 = 0`` joints 1 and 3 of the SRS arm roll
   about nearly the same axis, and the inertia joint 1 alone sees with the others free,
   ``1 / (M^-1)_11``, is 14x below ``M_11``, so ``M^-1 diag(J Kv)`` has eigenvalues far beyond the
   ``h lambda < 2`` the sampled velocity loop allows.  Each joint's velocity loop is therefore
   scaled by the arm's inertia where it stands: ``J = M(q)`` at the measured joints
   (:class:`~planner.sim.controllers.DualLoop` ``inertia_matrix``), i.e. ``u = M(q) diag(Kv_bw)
   (v_cmd - q')`` with the inner bandwidth ``Kv_bw = INNER_LOOP_RATIO Kp`` of rule 1 (``Kv`` of
   Table 1 times ``J = INNER_LOOP_RATIO Kp / Kv`` per unit inertia).  The inner loops decouple, and
   Table 1's ``Kp``, ``T`` are kept while the sampled loop stays stable; where it does not (a low
   control rate), Table 1's position gains are scaled by one factor ``sigma < 1``
   (``Kp = sigma Kp_T1``, ``T = 2 / Kp``, seed 001 eq. 10), the largest (bisection on
   ``log sigma``) whose spectral radius is below 1
   (:func:`~planner.sim.stability.dual_loop_radius`).

The same gains serve the PID strategy (seed 001 Sec. 5.2: the PID uses the dual loop's feedback
parameters), so the comparison of the two stays the seed's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Final

import numpy as np
from numpy.typing import NDArray

from planner.sim.controllers import table1_gains
from planner.sim.stability import dual_loop_radius

FloatArray = NDArray[np.float64]

# assumption: inner velocity-loop bandwidth J Kv / m = 3 Kp per joint (continuous closed loop
# s^3 + 3 s^2 + 3 s + 1.5 in units of Kp: poles -1.79 and -0.60 +- 0.69j, damping 0.66).
INNER_LOOP_RATIO: Final[float] = 3.0
# assumption: the design scales Table 1 down by at most 1e-3 (bisection bounds, 12 halvings).
SIGMA_MIN: Final[float] = 1e-3
_BISECTIONS: Final[int] = 12


@dataclass(frozen=True)
class DualLoopGains:
    """The dual loop's gains per joint and the stability they give.

    Attributes
    ----------
    kv, kp, ti
        Velocity gain (N m s/rad per unit ``J``), position gain [1/s], integral time [s].
    inertia
        The velocity loop's scale ``J`` per joint (kg m^2; kg on a rail), or with
        ``coupled`` its scale per unit inertia (``J = M(q) diag(inertia)``, 1/s per ``Kv``).
    coupled
        Whether the velocity loop is scaled by ``M(q)`` (rule 2 on the rigid plant).
    sigma
        Scale of Table 1's position gains (1: seed 001 Table 1).
    radius
        Largest spectral radius of the linearised sampled loop along the reference (< 1 stable).
    source
        ``"seed 001 Table 1"`` or the arm design, in words (with ``sigma``).
    """

    kv: FloatArray
    kp: FloatArray
    ti: FloatArray
    inertia: FloatArray
    coupled: bool
    sigma: float
    radius: float
    source: str


def design_gains(
    inv_mass: FloatArray,
    a1: FloatArray,
    damping: FloatArray,
    nominal: FloatArray,
    h: float,
    coupled: bool = True,
) -> DualLoopGains:
    """Seed 001 Table 1 where its sampled loop is stable, else the arm design (module docstring).

    Parameters
    ----------
    inv_mass, damping
        ``(S, n, n)``: ``M(q)^-1`` and ``M^-1 Fv`` at reference samples.
    a1
        ``(n,)`` stiffness per axis, 1/s^2 (zero on the rigid plant).
    nominal
        ``(n,)`` mean diagonal of ``M(q)`` along the reference (kg m^2; kg on a rail).
    h
        Control period, s.
    coupled
        Whether the controller can scale its velocity loop by ``M(q)`` (rigid plant); if not,
        rule 2 scales Table 1 with the decoupled ``J`` of rule 1.
    """
    kv, kp1, ti1 = table1_gains(nominal.size)  # seed 001 Table 1 (joints 5.. assumed)
    inertia = INNER_LOOP_RATIO * kp1 * nominal / kv
    radius = dual_loop_radius(inv_mass, a1, damping, inertia, h, (kv, kp1, ti1))
    if radius < 1.0:
        return DualLoopGains(kv, kp1, ti1, inertia, False, 1.0, radius, "seed 001 Table 1")
    mats = np.linalg.inv(inv_mass) if coupled else None

    def trial(sigma: float) -> tuple[FloatArray, FloatArray, FloatArray, float]:
        kp = sigma * kp1
        ti = 2.0 / kp  # seed 001 eq. 10: Kp = 2 / T
        scale = INNER_LOOP_RATIO * kp / kv  # J per unit inertia: inner bandwidth 3 Kp
        j = mats * scale[None, None, :] if mats is not None else scale * nominal
        return kp, ti, scale, dual_loop_radius(inv_mass, a1, damping, j, h, (kv, kp, ti))

    best, log_sigma = trial(1.0), 0.0
    if best[3] >= 1.0:
        lo, hi = math.log(SIGMA_MIN), 0.0
        best = trial(SIGMA_MIN)
        for _ in range(_BISECTIONS):
            mid = 0.5 * (lo + hi)
            t = trial(math.exp(mid))
            if t[3] < 1.0:
                lo, best = mid, t
            else:
                hi = mid
        log_sigma = lo
    sigma = math.exp(log_sigma)
    kp, ti, scale, rad = best
    j = scale if coupled else scale * nominal
    how = "J = M(q) (velocity loop scaled by the arm's inertia)" if coupled else "decoupled J"
    source = (
        f"arm design: {how}, Table 1 Kp x {sigma:.3g} (T = 2/Kp), spectral radius {rad:.4f} "
        f"at {1.0 / h:g} Hz (Table 1 with the decoupled J: {radius:.3f})"
    )
    return DualLoopGains(kv, kp, ti, j, coupled, sigma, rad, source)


__all__ = ["INNER_LOOP_RATIO", "SIGMA_MIN", "DualLoopGains", "design_gains"]

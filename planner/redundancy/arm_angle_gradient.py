"""The exact gradient dpsi/dq of the SRS arm angle, by CasADi's algorithmic differentiation.

The arm angle psi of :func:`robots.srs.arm_angle` is a closed-form function of the first four
joints: the shoulder-wrist vector L = l_se z2 + l_ew z4 (:func:`robots.srs.elbow_wrist_points`),
its unit vector u, the reference plane (q3 = 0, the same q4, q1' = atan2(L_y, L_x): seed 000 eqs.
25, 29-31 as corrected in ``robots.srs``, through the very same
:func:`robots.srs_core._arm_angle_parts`) and psi = atan2(<R_0^3, A_s>, <R_0^3, B_s>).  Along a spin of the
TCP about its spray axis the wrist W moves (a tool off the flange axis), so the reference plane
moves too, and the elbow's turn about u alone (the rate in
``planner.redundancy.speed_derivatives``) is not the arm angle's change: here psi(q1..q4) is
built once as a CasADi SX expression and its Jacobian taken exactly, evaluated over a batch of
samples by one mapped call.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

import numpy as np

from robots.srs_core import _arm_angle_parts, _elbow_wrist_axes


class _CasadiOps:
    """The operations ``_abc`` asks of its number type, on CasADi SX scalars.  ``unit2`` has no
    fallback: at a zero norm (the wrist on the joint-1 axis, where ``robots.srs`` falls back to
    q1' = 0 and psi jumps) the gradient is NaN, which the callers treat as undefined."""

    @staticmethod
    def sqrt(x: Any) -> Any:
        import casadi as ca

        return ca.sqrt(x)

    @staticmethod
    def unit2(x: Any, y: Any) -> tuple[Any, Any]:
        import casadi as ca

        r = ca.sqrt(x * x + y * y)
        return x / r, y / r


def _arm_angle_sx(l_se: float, l_ew: float, q: Any) -> Any:
    """psi (SX) of the SX joint values q (4,) as :func:`robots.srs.arm_angle` computes it."""
    import casadi as ca

    c1, c2, c3, c4 = (ca.cos(q[i]) for i in range(4))
    s1, s2, s3, s4 = (ca.sin(q[i]) for i in range(4))
    # L = W - S = l_se z2 + l_ew z4 (robots.srs.elbow_wrist_points)
    z2, z4 = _elbow_wrist_axes((c1, c2, c3, c4), (s1, s2, s3, s4))
    L = tuple(l_se * z2[i] + l_ew * z4[i] for i in range(3))
    d = ca.sqrt(L[0] * L[0] + L[1] * L[1] + L[2] * L[2])
    u = (L[0] / d, L[1] / d, L[2] / d)
    sa, cb = _arm_angle_parts(_CasadiOps, l_se, l_ew, L, u, (c1, c2, c3, c4), (s1, s2, s3, s4))
    return ca.atan2(sa, cb)


@lru_cache(maxsize=8)
def _function(l_se: float, l_ew: float):
    """The CasADi function q (4,) -> (psi, dpsi/dq (1, 4)) of one SRS geometry (built once)."""
    import casadi as ca

    q = ca.SX.sym("q", 4)
    psi = _arm_angle_sx(l_se, l_ew, q)
    return ca.Function("arm_angle_gradient", [q], [psi, ca.jacobian(psi, q)])


def arm_angle_and_gradient(geom, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """psi (N,) rad and its exact gradient dpsi/dq (N, 4) rad/rad over joints 1-4 at
    configurations q (N, >= 4) of an SRS arm of geometry ``geom`` (:class:`robots.srs.SRSGeometry`;
    psi does not depend on joints 5-7 nor on l_bs, l_wt).  NaN rows where q is NaN or the gradient
    is undefined (the wrist on the joint-1 axis, the wrist at the shoulder)."""
    q = np.asarray(q, float)
    n = q.shape[0]
    if n == 0:
        return np.zeros(0), np.zeros((0, 4))
    f = _function(float(geom.l_se), float(geom.l_ew))
    psi, grad = f.map(n)(np.ascontiguousarray(q[:, :4].T))
    psi = np.asarray(psi, float).reshape(n)
    grad = np.asarray(grad, float).reshape(n, 4)  # (1, 4 n): one 1 x 4 block per sample
    bad = ~np.isfinite(grad).all(axis=1) | ~np.isfinite(psi)
    grad[bad] = np.nan
    psi[bad] = np.nan
    return psi, grad

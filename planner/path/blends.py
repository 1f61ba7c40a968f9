"""Curvature-continuous (G2) corner blends: a symmetric pair of clothoids (Euler spirals).

A corner of turn angle theta between two straight segments is replaced by two clothoids that meet
on the corner's bisector: along the first the curvature grows linearly with arc length from 0 to
kappa_max = 1 / R, along the second it falls back to 0.  The curvature is continuous everywhere
(0 where the blend meets the lines), so at a constant path speed v the TCP's acceleration v^2 kappa
is continuous and its jerk v^3 dkappa/ds = v^3 / (R L_h) is bounded, unlike a circular arc whose
curvature jumps from 0 to 1 / R at the tangent points.

Geometry of one half (length L_h, turning theta / 2): heading phi(s) = a s^2 with
a = theta / (2 L_h^2), so kappa(s) = 2 a s and kappa_max = theta / L_h; the position is given by
the Fresnel integrals, x = c C(s / c), y = c S(s / c) with c = sqrt(pi / (2 a)) (scipy's
``fresnel``).  The shape is self-similar in L_h for a given turn: the tangent distance from the
vertex t = x + y tan(theta / 2) and the largest distance from the polyline (at the midpoint,
the distance to either line) d = y are both proportional to L_h (:func:`clothoid_shape`).

In: turn angle (rad), smallest radius of curvature R (m) or half length L_h (m).  Out:
:class:`ClothoidPair` pieces (evaluated like the other pieces of :mod:`planner.path.curves`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.special import fresnel

from planner.path.curves import PieceSamples, _Ends, unit_rows

__all__ = [
    "ClothoidPair",
    "blend_deviation",
    "clothoid_shape",
    "half_length_for_deviation",
]


def clothoid_shape(turn: float) -> tuple[float, float]:
    """Tangent distance and largest polyline distance of a clothoid pair per metre of L_h.

    Parameters
    ----------
    turn
        Turn angle theta of the corner, rad, in (0, pi).

    Returns
    -------
    f, g
        t = f L_h (m, from the vertex to where the blend begins) and d = g L_h (m, the midpoint's
        distance from either line) for a pair of half length L_h.
    """
    half = 0.5 * turn
    u = math.sqrt(turn / math.pi)  # the Fresnel argument at the end of a half of L_h = 1
    c = math.sqrt(math.pi / turn)
    s_u, c_u = fresnel(u)
    x, y = c * float(c_u), c * float(s_u)
    return x + y * math.tan(half), y


def blend_deviation(radius: float, turn: float) -> float:
    """Largest distance (m) of the clothoid pair of smallest radius ``radius`` (m) at a turn
    ``turn`` (rad) from the corner's polyline (its midpoint's distance from either line)."""
    if radius <= 0.0 or turn <= 0.0:
        return 0.0
    return radius * turn * clothoid_shape(turn)[1]


def half_length_for_deviation(deviation: float, turn: float) -> float:
    """Half length L_h (m) of the clothoid pair that leaves the polyline by ``deviation`` (m)."""
    return deviation / clothoid_shape(turn)[1]


@dataclass
class ClothoidPair(_Ends):
    """G2 blend from the line p0 + s d1 into the line of direction d2 (a turn of ``turn`` rad),
    two clothoids of ``half`` m each (total length 2 ``half``)."""

    p0: np.ndarray
    d1: np.ndarray
    d2: np.ndarray
    turn: float
    half: float

    def __post_init__(self) -> None:
        self.length = 2.0 * self.half
        self._n1 = unit_rows(self.d2 - float(self.d2 @ self.d1) * self.d1)
        self._n2 = -unit_rows(self.d1 - float(self.d1 @ self.d2) * self.d2)
        f, _ = clothoid_shape(self.turn)
        t = f * self.half
        self._p1 = self.p0 + t * self.d1 + t * self.d2  # end: the vertex plus t along d2

    def _half(self, s: np.ndarray) -> tuple[np.ndarray, ...]:
        """Fresnel coordinates (x, y), heading phi and curvature kappa at s from a half's start."""
        a = self.turn / (2.0 * self.half**2)
        c = math.sqrt(math.pi / (2.0 * a))
        sf, cf = fresnel(s / c)
        return c * cf, c * sf, a * s**2, 2.0 * a * s

    def eval(self, sl: np.ndarray) -> PieceSamples:
        """Samples at arc lengths ``sl`` (M,) from the blend start, m (clipped to the blend)."""
        s = np.clip(np.asarray(sl, float), 0.0, self.length)
        first = s <= self.half
        s_loc = np.where(first, s, self.length - s)  # the second half from its own end
        x, y, phi, kap = (v[:, None] for v in self._half(s_loc))
        cp, sp = np.cos(phi), np.sin(phi)
        d1, d2, n1, n2 = self.d1, self.d2, self._n1, self._n2
        f = first[:, None]
        p = np.where(f, self.p0 + x * d1 + y * n1, self._p1 - x * d2 + y * n2)
        t = np.where(f, cp * d1 + sp * n1, cp * d2 - sp * n2)
        k = kap * np.where(f, -sp * d1 + cp * n1, sp * d2 + cp * n2)
        a, v, xa = self._between(self._fraction(s))
        return PieceSamples(p, a, t, k, v, xa)

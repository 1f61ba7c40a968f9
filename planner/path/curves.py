"""The pieces a resampled stroke is made of: exact lines and C2 spline runs (the corner blends,
G2 clothoid pairs, are in :mod:`planner.path.blends`).

Each piece is evaluated at arc lengths (m, from its start) and returns positions, unit spray axes,
unit tangents, curvature vectors (1/m), speeds (m/s) and, if the stroke fixes it, the gun x axis
(:class:`PieceSamples`).  Unit vectors between two ends are interpolated by :func:`slerp`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import CubicSpline

__all__ = [
    "PieceSamples",
    "LinePiece",
    "SplinePiece",
    "Piece",
    "slerp",
    "unit_rows",
    "orthonormal_x",
]

# assumption: Gauss-Legendre quadrature with 8 nodes on panels of at most 20 mm gives the arc length
# of a cubic-spline piece to ~1e-15 relative for any path a spray cell uses.
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_PANEL = 0.02


def slerp(a: np.ndarray, b: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Spherical linear interpolation of unit vectors a -> b (rows) at fractions f (falls back to
    normalised lerp when a ~ b, where slerp is ill-conditioned)."""
    a = np.broadcast_to(a, (f.shape[0], 3))
    b = np.broadcast_to(b, (f.shape[0], 3))
    cos = np.clip(np.einsum("ij,ij->i", a, b), -1.0, 1.0)
    ang = np.arccos(cos)
    sin = np.sin(ang)
    small = sin < 1e-6
    safe = np.where(small, 1.0, sin)
    wa = np.where(small, 1.0 - f, np.sin((1.0 - f) * ang) / safe)
    wb = np.where(small, f, np.sin(f * ang) / safe)
    v = wa[:, None] * a + wb[:, None] * b
    n = np.linalg.norm(v, axis=1)
    # why: antiparallel a, b (n -> 0) cannot happen for sane input; keep a then.
    return np.where(n[:, None] > 1e-12, v / np.where(n > 1e-12, n, 1.0)[:, None], a)


def unit_rows(v: np.ndarray) -> np.ndarray:
    """Rows of ``v`` scaled to unit length (zero rows stay zero)."""
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 0.0, n, 1.0)


def orthonormal_x(x: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """Remove the component of x along the (unit) axes and normalise (Gram-Schmidt)."""
    x = x - np.einsum("ij,ij->i", x, axes)[:, None] * axes
    return unit_rows(x)


@dataclass
class PieceSamples:
    """Evaluated samples of one piece: positions ``p`` (M, 3) m, unit spray axes ``a``, unit
    tangents ``t``, curvature vectors ``k`` (1/m), speeds ``v`` (M,) m/s, gun x axes ``x`` or
    None."""

    p: np.ndarray
    a: np.ndarray
    t: np.ndarray
    k: np.ndarray
    v: np.ndarray
    x: np.ndarray | None


@dataclass(kw_only=True)
class _Ends:
    """The ends of a line or arc piece: unit spray axes a0, a1, speeds v0, v1 (m/s) and gun x
    axes x0, x1 (or None), interpolated at fractions of the piece's ``length`` (m)."""

    a0: np.ndarray
    a1: np.ndarray
    v0: float
    v1: float
    x0: np.ndarray | None
    x1: np.ndarray | None
    length: float = field(init=False)

    def _fraction(self, sl: np.ndarray) -> np.ndarray:
        """Fractions of the piece at arc lengths ``sl`` (M,) m, clipped to [0, 1]."""
        return np.clip(sl / self.length, 0.0, 1.0)

    def _between(self, f: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """Spray axes (slerp), speeds (linear) and gun x axes (slerp, made perpendicular to the
        axes; None if free) at fractions ``f`` (M,)."""
        a = slerp(self.a0, self.a1, f)
        x = None if self.x0 is None else orthonormal_x(slerp(self.x0, self.x1, f), a)
        return a, self.v0 + f * (self.v1 - self.v0), x


@dataclass
class LinePiece(_Ends):
    """Straight piece p0 -> p1 (exact)."""

    p0: np.ndarray
    p1: np.ndarray

    def __post_init__(self) -> None:
        self.length = float(np.linalg.norm(self.p1 - self.p0))

    def eval(self, sl: np.ndarray) -> PieceSamples:
        """Samples at arc lengths ``sl`` (M,) from the piece start, m (clipped to the piece)."""
        f = self._fraction(sl)
        d = (self.p1 - self.p0) / self.length
        p = self.p0 + f[:, None] * (self.p1 - self.p0)
        a, v, x = self._between(f)
        n = f.shape[0]
        return PieceSamples(p, a, np.broadcast_to(d, (n, 3)).copy(), np.zeros((n, 3)), v, x)


class SplinePiece:
    """C2 cubic spline through a smooth run, chord-length parameter u, with arc-length inversion."""

    def __init__(
        self,
        P: np.ndarray,
        A: np.ndarray,
        V: np.ndarray,
        X: np.ndarray | None,
        bc_start: np.ndarray | None,
        bc_end: np.ndarray | None,
        periodic: bool,
    ) -> None:
        h = np.linalg.norm(np.diff(P, axis=0), axis=1)
        self.u = np.r_[0.0, np.cumsum(h)]
        if periodic:
            bc: object = "periodic"
        else:
            # why: clamp the unit tangent where a blend arc joins (exact G1); elsewhere not-a-knot.
            bc = (
                ("not-a-knot" if bc_start is None else (1, bc_start)),
                ("not-a-knot" if bc_end is None else (1, bc_end)),
            )
        self.sp = CubicSpline(self.u, P, bc_type=bc)
        self.d1 = self.sp.derivative(1)
        self.d2 = self.sp.derivative(2)
        a_periodic = periodic and np.allclose(A[0], A[-1], atol=1e-12, rtol=0.0)
        if periodic and a_periodic:
            A = A.copy()
            A[-1] = A[0]
        self.sa = CubicSpline(self.u, A, bc_type="periodic" if a_periodic else "not-a-knot")
        self.V = V
        self.sx = None
        if X is not None:
            x_periodic = periodic and np.allclose(X[0], X[-1], atol=1e-12, rtol=0.0)
            if x_periodic:
                X = X.copy()
                X[-1] = X[0]
            self.sx = CubicSpline(self.u, X, bc_type="periodic" if x_periodic else "not-a-knot")
        # Arc-length table over panels (knot intervals subdivided to <= _PANEL).
        m = np.maximum(1, np.ceil(h / _PANEL).astype(np.int64))
        iv = np.repeat(np.arange(len(h)), m)
        j = np.arange(int(m.sum())) - np.repeat(np.cumsum(m) - m, m)
        edges = np.r_[self.u[iv] + h[iv] * j / m[iv], self.u[-1]]
        self.ue = edges
        self.se = np.r_[0.0, np.cumsum(self._integral(edges[:-1], edges[1:]))]
        self.length = float(self.se[-1])

    def _speed(self, u: np.ndarray) -> np.ndarray:
        """|dp/du| at parameters u (1 for an arc-length parameter)."""
        return np.linalg.norm(self.d1(u), axis=-1)

    def _integral(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Arc length between parameters lo and hi (vectorised Gauss-Legendre)."""
        half = 0.5 * (hi - lo)
        nodes = 0.5 * (hi + lo)[:, None] + half[:, None] * _GL_X[None, :]
        return half * (self._speed(nodes.ravel()).reshape(nodes.shape) @ _GL_W)

    def u_of_s(self, s: np.ndarray) -> np.ndarray:
        """Invert s(u) by safeguarded Newton inside each panel (vectorised)."""
        k = np.clip(np.searchsorted(self.se, s, side="right") - 1, 0, len(self.ue) - 2)
        lo, hi = self.ue[k].copy(), self.ue[k + 1].copy()
        s0, s1 = self.se[k], self.se[k + 1]
        u = lo + (s - s0) / np.where(s1 > s0, s1 - s0, 1.0) * (hi - lo)
        tol = 1e-14 * max(self.length, 1.0)
        for _ in range(30):
            g = s0 + self._integral(self.ue[k], u) - s
            lo = np.where(g < 0.0, u, lo)
            hi = np.where(g > 0.0, u, hi)
            if np.max(np.abs(g)) <= tol:
                break
            step = g / np.maximum(self._speed(u), 1e-300)
            un = u - step
            bad = (un < lo) | (un > hi)
            # why: converged samples stay put; a step leaving the bracket falls back to bisection
            u = np.where(np.abs(g) <= tol, u, np.where(bad, 0.5 * (lo + hi), un))
        return u

    def eval(self, sl: np.ndarray) -> PieceSamples:
        """Samples at arc lengths ``sl`` (M,) from the piece start, m (clipped to the piece)."""
        u = self.u_of_s(np.clip(sl, 0.0, self.length))
        d1 = self.d1(u)
        d2 = self.d2(u)
        nd = np.linalg.norm(d1, axis=1)
        t = d1 / nd[:, None]
        kv = (d2 - np.einsum("ij,ij->i", d2, t)[:, None] * t) / (nd**2)[:, None]
        a = unit_rows(self.sa(u))
        x = None if self.sx is None else orthonormal_x(self.sx(u), a)
        return PieceSamples(self.sp(u), a, t, kv, np.interp(u, self.u, self.V), x)


#: Any piece of a resampled stroke.
Piece = LinePiece | SplinePiece

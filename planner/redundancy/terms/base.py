"""What every QP term sees: the stroke linearised at r (for the QP) or the path at r (its cost).

A cost term returns its quadratic model in the step delta (a ``Quadratic``) and its value on a
path; a row term returns its linearised limit rows (``RowBlock``s: coefficients on delta, bound,
sample of each row).  The shared finite-difference operators live here, built once per QP.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any, Protocol

import numpy as np
import scipy.sparse as sp

from planner.redundancy.options import RedundancyOptions
from robots.model import Robot


def trapezoid_weights(ds: np.ndarray) -> np.ndarray:
    """(N,) trapezoid weights of the path integral from the (N - 1,) sample spacings ds (m)."""
    w = np.empty(ds.size + 1)
    w[0], w[-1] = ds[0] / 2, ds[-1] / 2
    w[1:-1] = 0.5 * (ds[1:] + ds[:-1])
    return w


class _Spacings:
    """Knot spacings and path-integral weights of a class with knot arc lengths ``s`` (N,), m."""

    s: np.ndarray

    @cached_property
    def ds(self) -> np.ndarray:
        """(N - 1,) knot spacings (m)."""
        return np.diff(self.s)

    @cached_property
    def weights(self) -> np.ndarray:
        """(N,) trapezoid weights of the path integral (m)."""
        return trapezoid_weights(self.ds)


@dataclass(frozen=True)
class Linearisation(_Spacings):
    """The stroke QP's data: the knots linearised at their current redundancy values.

    Attributes
    ----------
    robot : Robot
    q, Q : np.ndarray
        (N, dof) joint values at r and their derivative dq/dr.
    e, de : np.ndarray
        (N, m) indicator residuals and their derivatives d e / d r.
    r : np.ndarray
        (N,) current redundancy values.
    s, speed : np.ndarray
        (N,) arc length (m) and commanded speed (m/s).
    opts : RedundancyOptions
    trust : float
        Trust region on delta (rad or m).
    clearance : planner.collision.DistanceRows | None
        Linearised link / gun-body distances with their slope dd/dr (``dr``), per sample.
    """

    robot: Robot
    q: np.ndarray
    Q: np.ndarray
    e: np.ndarray
    de: np.ndarray
    r: np.ndarray
    s: np.ndarray
    speed: np.ndarray
    opts: RedundancyOptions
    trust: float
    clearance: Any = None

    @property
    def n(self) -> int:
        """Number of knots (unknowns delta)."""
        return self.q.shape[0]

    @property
    def D1(self) -> sp.spmatrix:
        """(N - 1, N) first difference d/ds."""
        return operators(self.s).D1

    @property
    def W1(self) -> sp.spmatrix:
        """(N - 1, N - 1) weights of the first differences (m)."""
        return operators(self.s).W1

    @property
    def h2(self) -> np.ndarray:
        """(N - 2,) spacings of the second differences (m)."""
        return operators(self.s).h2

    @property
    def D2(self) -> sp.spmatrix:
        """(N - 2, N) second difference d2/ds2 (only for N > 2)."""
        return operators(self.s).D2

    @property
    def W2(self) -> sp.spmatrix:
        """(N - 2, N - 2) weights of the second differences (m)."""
        return operators(self.s).W2

    @property
    def gram1(self) -> sp.spmatrix:
        """(N, N) D1' W1 D1: the rate term's Hessian up to its weight."""
        return operators(self.s).gram1

    @property
    def gram2(self) -> sp.spmatrix:
        """(N, N) D2' W2 D2: the acceleration term's Hessian up to its weight."""
        return operators(self.s).gram2


class _Operators(_Spacings):
    """The difference operators of one set of knots ``s`` (N,), m: they depend on s alone, so the
    sequential QPs of a stroke (and its line search) build them once (:func:`operators`)."""

    def __init__(self, s: np.ndarray) -> None:
        self.s = s
        self.n = s.size

    @cached_property
    def D1(self) -> sp.spmatrix:
        ds = self.ds
        return sp.diags([-1.0 / ds, 1.0 / ds], [0, 1], shape=(self.n - 1, self.n))

    @cached_property
    def W1(self) -> sp.spmatrix:
        return sp.diags(self.ds)

    @cached_property
    def h2(self) -> np.ndarray:
        ds = self.ds
        return 0.5 * (ds[1:] + ds[:-1])

    @cached_property
    def D2(self) -> sp.spmatrix:
        ds, h2 = self.ds, self.h2
        return sp.diags(
            [
                1.0 / (ds[:-1] * h2),
                -1.0 / (ds[:-1] * h2) - 1.0 / (ds[1:] * h2),
                1.0 / (ds[1:] * h2),
            ],
            [0, 1, 2],
            shape=(self.n - 2, self.n),
        )

    @cached_property
    def W2(self) -> sp.spmatrix:
        return sp.diags(self.h2)

    @cached_property
    def gram1(self) -> sp.spmatrix:
        return self.D1.T @ self.W1 @ self.D1

    @cached_property
    def gram2(self) -> sp.spmatrix:
        return self.D2.T @ self.W2 @ self.D2


#: The operators of the last few knot sets, by the bytes of s (bounded: cleared past a few).
_OPERATORS: dict[bytes, _Operators] = {}


def operators(s: np.ndarray) -> _Operators:
    """The (cached) difference operators of knots ``s`` (N,), m.  The matrices are shared: terms
    use them in products only, never change them in place."""
    key = s.tobytes()
    op = _OPERATORS.get(key)
    if op is None:
        if len(_OPERATORS) >= 8:
            _OPERATORS.clear()
        op = _OPERATORS[key] = _Operators(np.array(s, dtype=float))
    return op


@dataclass(frozen=True)
class PathState(_Spacings):
    """A candidate path at the knots: joint values q (N, dof) at redundancy r (N,) on s (N,)."""

    robot: Robot
    q: np.ndarray
    r: np.ndarray
    s: np.ndarray
    opts: RedundancyOptions

    @cached_property
    def d1(self) -> np.ndarray:
        """(N - 1,) dr/ds by first differences."""
        return np.diff(self.r) / self.ds

    @cached_property
    def h2(self) -> np.ndarray:
        """(N - 2,) spacings of the second differences (m)."""
        ds = self.ds
        return 0.5 * (ds[1:] + ds[:-1])


@dataclass(frozen=True)
class Quadratic:
    """A cost's quadratic model 1/2 delta' P delta + g' delta (``g`` None: no linear part)."""

    P: sp.spmatrix
    g: np.ndarray | None = None


@dataclass(frozen=True)
class RowBlock:
    """Linearised limit rows ``coef @ delta <= bound``, one sample index per row."""

    coef: sp.spmatrix
    bound: np.ndarray
    sample: np.ndarray


class CostTerm(Protocol):
    """A term of the stroke objective: its quadratic model and its value on a path."""

    def quadratic(self, lin: Linearisation) -> Quadratic | None:
        """The term's model in delta, or None when it does not apply."""

    def value(self, path: PathState) -> float | None:
        """The term's cost on a path, or None when it is not part of the objective's value."""


class RowTerm(Protocol):
    """A family of linearised limit rows of the stroke QP."""

    def rows(self, lin: Linearisation) -> list[RowBlock]:
        """The term's rows (none when it does not apply)."""

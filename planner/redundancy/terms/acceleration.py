"""The redundancy's acceleration cost: w_accel times the path integral of (d2r/ds2)^2."""

from __future__ import annotations

import numpy as np

from planner.redundancy.terms.base import Linearisation, PathState, Quadratic


class RedundancyAcceleration:
    """w_accel sum h2 (d2r/ds2)^2 in r = r0 + delta (second differences; three knots or more)."""

    def quadratic(self, lin: Linearisation) -> Quadratic | None:
        if lin.n <= 2:
            return None
        w_accel, D2, W2 = lin.opts.w_accel, lin.D2, lin.W2
        return Quadratic(2.0 * w_accel * lin.gram2, 2.0 * w_accel * (D2.T @ (W2 @ (D2 @ lin.r))))

    def value(self, path: PathState) -> float | None:
        if path.s.size <= 2:
            return None
        d2 = np.diff(path.d1) / path.h2
        return path.opts.w_accel * np.sum(path.h2 * d2**2)

"""The redundancy's rate cost: w_rate times the path integral of (dr/ds)^2."""

from __future__ import annotations

import numpy as np

from planner.redundancy.terms.base import Linearisation, PathState, Quadratic


class RedundancyRate:
    """w_rate sum ds (dr/ds)^2 in r = r0 + delta (first differences)."""

    def quadratic(self, lin: Linearisation) -> Quadratic:
        w_rate, D1, W1 = lin.opts.w_rate, lin.D1, lin.W1
        return Quadratic(2.0 * w_rate * lin.gram1, 2.0 * w_rate * (D1.T @ (W1 @ (D1 @ lin.r))))

    def value(self, path: PathState) -> float:
        return path.opts.w_rate * np.sum(path.ds * path.d1**2)

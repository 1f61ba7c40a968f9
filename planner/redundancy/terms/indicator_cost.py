"""The indicator cost: w_indicator times the path integral of the squared residuals."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from planner.redundancy.terms.base import Linearisation, PathState, Quadratic
from planner.redundancy.terms.indicator_residuals import residuals


class IndicatorCost:
    """sum_k w_k sum_i (e + de delta)^2, weighted by ``w_indicator`` (trapezoid weights w_k)."""

    def quadratic(self, lin: Linearisation) -> Quadratic:
        opts, w, e, de = lin.opts, lin.weights, lin.e, lin.de
        h_ind = 2.0 * opts.w_indicator * w * np.sum(de**2, axis=1)
        g_ind = 2.0 * opts.w_indicator * w * np.sum(e * de, axis=1)
        return Quadratic(sp.diags(h_ind), g_ind)

    def value(self, path: PathState) -> float:
        res = residuals(path.robot, path.q, path.opts)
        return path.opts.w_indicator * np.sum(path.weights * (res**2).sum(axis=1))

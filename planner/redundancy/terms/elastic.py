"""Elastic rows: one slack per sample makes every limit row soft, so every QP is feasible."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from planner.redundancy.options import RedundancyOptions
from planner.redundancy.terms.base import Linearisation, Quadratic


class ElasticSlack:
    """The slack variables (N,) after delta: cost rho (slack + slack^2), rho = w_elastic w_indicator.

    Every row is elastic: one slack per sample, so the QP is feasible from any start and a
    positive slack at the solution says which samples still violate a limit.
    """

    def weight(self, opts: RedundancyOptions) -> float:
        """rho: the cost of a unit violation.  assumption: rho = 1e3 makes a violation of 1e-3
        (rad/s, m/s^2, ...) cost as much as the whole indicator objective of a typical stroke."""
        return opts.w_elastic * opts.w_indicator

    def extend(self, lin: Linearisation, cost: Quadratic) -> Quadratic:
        """The objective in (delta, slack): the slack's block appended to ``cost``."""
        n = lin.n
        rho = self.weight(lin.opts)
        P_full = sp.block_diag([cost.P, sp.identity(n) * 2.0 * rho], format="csc")
        g_full = np.concatenate([cost.g, np.full(n, rho)])
        return Quadratic(P_full, g_full)

    def columns(self, sample: np.ndarray, n: int) -> sp.spmatrix:
        """(rows, n) slack coefficients: -1 on each row's sample."""
        return sp.csr_matrix(
            (-np.ones(sample.size), (np.arange(sample.size), sample)), shape=(sample.size, n)
        )

    def bounds(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """slack >= 0."""
        return np.zeros(n), np.full(n, np.inf)

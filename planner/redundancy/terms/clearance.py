"""Clearance to the collision scene: d + (dd/dr) delta >= margin for every close pair."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from planner.redundancy.options import RedundancyOptions
from planner.redundancy.terms.base import Linearisation, RowBlock
from planner.redundancy.terms.elastic import ElasticSlack


class ClearanceRows:
    """Rows from ``planner.collision.DistanceRows`` (link / gun-body pairs closer than the
    influence distance), and the shortfall cost of a candidate path."""

    def rows(self, lin: Linearisation) -> list[RowBlock]:
        clearance = lin.clearance
        if clearance is None or not clearance.sample.size:
            return []
        # d + (dd/dr) delta >= margin  <=>  -(dd/dr) delta <= d - margin
        k = clearance.sample
        return [
            RowBlock(
                sp.csr_matrix((-clearance.dr, (np.arange(k.size), k)), shape=(k.size, lin.n)),
                clearance.d - lin.opts.clearance_margin,
                k,
            )
        ]

    def shortfall_cost(self, d: np.ndarray, opts: RedundancyOptions) -> float:
        """The clearance shortfall below the margin costs like an elastic row (distances d, m)."""
        return ElasticSlack().weight(opts) * float(
            np.sum(np.maximum(opts.clearance_margin - d, 0.0) ** 2)
        )

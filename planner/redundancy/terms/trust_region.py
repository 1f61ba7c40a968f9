"""The trust region on the step delta of the redundancy."""

from __future__ import annotations

import numpy as np

from planner.redundancy.terms.base import Linearisation


class TrustRegion:
    """|delta| <= trust (rad or m) at every knot."""

    def bounds(self, lin: Linearisation) -> tuple[np.ndarray, np.ndarray]:
        return np.full(lin.n, -lin.trust), np.full(lin.n, lin.trust)

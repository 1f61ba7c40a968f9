"""The rail's travel as bounds on the step delta of the redundancy."""

from __future__ import annotations

import numpy as np

from planner.redundancy.terms.base import Linearisation


class RailRange:
    """r + delta within the rail's travel (a rail robot), never excluding delta = 0."""

    def clip(self, lin: Linearisation, lb: np.ndarray, ub: np.ndarray) -> None:
        """Narrow the bounds lb, ub (N,) on delta in place."""
        if lin.robot.redundancy != "rail":
            return
        lo, hi = lin.robot.redundancy_range
        lb[:] = np.maximum(lb, lo - lin.r)
        ub[:] = np.minimum(ub, hi - lin.r)
        lb[:] = np.minimum(lb, 0.0)
        ub[:] = np.maximum(ub, 0.0)

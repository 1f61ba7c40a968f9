"""The indicator residuals of the redundancy objective, whose squares sum to the indicator cost.

In: configurations q (N, dof).  Out: (N, m) residuals, the blocks of :data:`RESIDUALS` side by
side, each over the indicator terms (every indicator of ``robots.indicators.INDICATORS``, J1 per
joint).
"""

from __future__ import annotations

import numpy as np

from planner.redundancy.options import RedundancyOptions
from planner.redundancy.terms.indicator_squares import IndicatorSquares
from planner.redundancy.terms.soft_threshold import SoftThresholdHinge
from robots.indicators import INDICATORS, indicators
from robots.model import Robot

#: The residual blocks, in column order.
RESIDUALS = (IndicatorSquares(), SoftThresholdHinge())


def indicator_terms(robot: Robot, q: np.ndarray) -> np.ndarray:
    """Indicator terms per sample: (N, m), each indicator's columns (J1: one per joint)."""
    ind = indicators(robot, q)
    return np.concatenate([i.terms(robot, q, ind) for i in INDICATORS], axis=1)


def residuals(robot: Robot, q: np.ndarray, opts: RedundancyOptions) -> np.ndarray:
    """Residuals whose squares sum to the indicator cost: J^2 per term (so sum J^4) and
    sqrt(w_excess) (J - soft)_+ per term."""
    J = indicator_terms(robot, q)
    return np.concatenate([block.block(J, opts) for block in RESIDUALS], axis=1)

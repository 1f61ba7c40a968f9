"""The soft-threshold hinge: above ``soft_threshold`` an indicator also costs w_excess (J - soft)^2."""

from __future__ import annotations

import numpy as np

from planner.redundancy.options import RedundancyOptions


class SoftThresholdHinge:
    """Residuals sqrt(w_excess) (J - soft)_+ per indicator term, so the QP pushes hardest on the
    largest indicators (``RedundancyOptions.soft_threshold``, ``w_excess``)."""

    def block(self, J: np.ndarray, opts: RedundancyOptions) -> np.ndarray:
        """(N, m) residuals of the (N, m) indicator terms J."""
        return np.sqrt(opts.w_excess) * np.maximum(J - opts.soft_threshold, 0.0)

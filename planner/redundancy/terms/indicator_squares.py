"""The indicator residual J^2: its square J^4 in the objective makes large indicators dominate."""

from __future__ import annotations

import numpy as np

from planner.redundancy.options import RedundancyOptions


class IndicatorSquares:
    """Residuals J^2 per indicator term (so the objective sums J^4)."""

    def block(self, J: np.ndarray, opts: RedundancyOptions) -> np.ndarray:
        """(N, m) residuals of the (N, m) indicator terms J."""
        return J**2

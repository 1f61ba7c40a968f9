"""A small proximal term on delta: it keeps P positive definite where no indicator depends on r."""

from __future__ import annotations

import scipy.sparse as sp

from planner.redundancy.terms.base import Linearisation, PathState, Quadratic

#: Weight of delta^2 (per knot).
PROXIMAL_WEIGHT = 1e-9


class Proximal:
    """1e-9 delta^2 per knot, in the QP only (not in the objective's value)."""

    def quadratic(self, lin: Linearisation) -> Quadratic:
        return Quadratic(sp.identity(lin.n) * PROXIMAL_WEIGHT)

    def value(self, path: PathState) -> None:
        return None

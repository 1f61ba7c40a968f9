"""The rail's own acceleration at the commanded TCP speed: |d2r/ds2| v^2 <= its limit."""

from __future__ import annotations

import numpy as np

from planner.redundancy.terms.base import Linearisation, RowBlock


class RailAcceleration:
    """Rows +-(d2r/ds2) v^2 <= a_rail on every inner knot (a rail robot, three knots or more)."""

    def rows(self, lin: Linearisation) -> list[RowBlock]:
        if lin.robot.redundancy != "rail" or lin.n <= 2:
            return []
        rail, D2, speed = lin.robot.rail, lin.D2, lin.speed
        Da = D2.multiply((speed[1:-1] ** 2)[:, None]).tocsr()
        cura = (D2 @ lin.r) * speed[1:-1] ** 2
        idx2 = np.arange(1, lin.n - 1)
        return [
            RowBlock(Da, rail.acceleration - cura, idx2),
            RowBlock(-Da, rail.acceleration + cura, idx2),
        ]

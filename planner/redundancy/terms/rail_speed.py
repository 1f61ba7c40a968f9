"""The rail's own speed at the commanded TCP speed: |dr/ds| v <= the rail's velocity limit."""

from __future__ import annotations

import numpy as np

from planner.redundancy.terms.base import Linearisation, RowBlock


class RailSpeed:
    """Rows +-(dr/ds) v <= v_rail on every knot step (a rail robot only)."""

    def rows(self, lin: Linearisation) -> list[RowBlock]:
        if lin.robot.redundancy != "rail":
            return []
        rail, D1, speed = lin.robot.rail, lin.D1, lin.speed
        Dv = D1.multiply(speed[1:, None]).tocsr()
        cur = (D1 @ lin.r) * speed[1:]
        idx1 = np.arange(1, lin.n)
        return [RowBlock(Dv, rail.velocity - cur, idx1), RowBlock(-Dv, rail.velocity + cur, idx1)]

"""Joint position limits, only for joints within reach of a limit this iteration."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from planner.redundancy.terms.base import Linearisation, RowBlock


class JointPositionLimits:
    """q + Q delta within [lower + margin, upper - margin] (``limit_margin``), for the joints
    whose limit lies within the trust region's reach (upper rows first)."""

    def rows(self, lin: Linearisation) -> list[RowBlock]:
        robot, q, Q, n = lin.robot, lin.q, lin.Q, lin.n
        margin = lin.opts.limit_margin
        band = np.abs(Q) * lin.trust + margin
        near_lo = (q - robot.lower) < band + 1e-9
        near_hi = (robot.upper - q) < band + 1e-9
        out = []
        for near, sign, bound in (
            (near_hi, 1.0, robot.upper - margin),
            (near_lo, -1.0, -(robot.lower + margin)),
        ):
            k, j = np.nonzero(near)
            if k.size:
                out.append(
                    RowBlock(
                        sp.csr_matrix((sign * Q[k, j], (np.arange(k.size), k)), shape=(k.size, n)),
                        bound[j] - sign * q[k, j],
                        k,
                    )
                )
        return out

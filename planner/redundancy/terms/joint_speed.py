"""Joint speed at the commanded TCP speed: |dq_j/ds| v <= vmax_j."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from planner.redundancy.terms.base import Linearisation, RowBlock


class JointSpeedLimits:
    """Rows for the joint steps that could come near half their speed limit within the trust
    region (both signs, the + rows first)."""

    def rows(self, lin: Linearisation) -> list[RowBlock]:
        q, Q, n, ds = lin.q, lin.Q, lin.n, lin.ds
        vlim = lin.robot.velocity_limit
        dq = np.diff(q, axis=0)
        ratio = lin.speed[1:, None] / ds[:, None]  # converts a joint step to a joint speed
        vel = dq * ratio
        reach = (np.abs(Q[1:]) + np.abs(Q[:-1])) * lin.trust * ratio
        near_v = (np.abs(vel) + reach) > 0.5 * vlim
        k, j = np.nonzero(near_v)
        out = []
        if k.size:
            for sign in (1.0, -1.0):
                data = np.concatenate(
                    [sign * Q[k + 1, j] * ratio[k, 0], -sign * Q[k, j] * ratio[k, 0]]
                )
                cols = np.concatenate([k + 1, k])
                rr = np.tile(np.arange(k.size), 2)
                out.append(
                    RowBlock(
                        sp.csr_matrix((data, (rr, cols)), shape=(k.size, n)),
                        vlim[j] - sign * vel[k, j],
                        k + 1,
                    )
                )
        return out

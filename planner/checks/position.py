"""Check: the given positions within the joint ranges (slack POSITION_ATOL plus limit_rtol)."""

from __future__ import annotations

import numpy as np

from planner.checks.episodes import episodes
from planner.checks.finding import Finding
from planner.checks.tolerances import POSITION_ATOL
from planner.checks.trajectory import Trajectory
from planner.checks.units import joint_units

__all__ = ["PositionLimits"]


class PositionLimits:
    """Runs of q below the lower or above the upper limit; the worst sample is the deepest."""

    def run(self, traj: Trajectory) -> Finding:
        """The ``position`` line and the peak position ratio (1.0 = at a limit)."""
        q, robot, rtol = traj.q, traj.robot, traj.options.limit_rtol
        lo, hi = robot.lower, robot.upper
        with np.errstate(invalid="ignore"):
            below = q < lo - POSITION_ATOL - rtol * np.abs(lo)
            above = q > hi + POSITION_ATOL + rtol * np.abs(hi)
        lim_q = np.where(below, lo, hi)
        found = episodes(
            below | above,
            traj.stamps,
            q,
            lim_q,
            "position",
            "given",
            traj.names,
            joint_units(robot, 0),
            "given q",
            severity=np.abs(q - lim_q),
        )
        # peak: distance from the middle of the range over the half range (1.0 = at a limit)
        with np.errstate(invalid="ignore"):
            used = np.abs(q - 0.5 * (lo + hi)) / np.maximum(0.5 * (hi - lo), 1e-300)
        used = used[np.isfinite(used)]
        peaks = {"position": float(used.max())} if used.size else {}
        return Finding(found, counts={"position": len(found)}, peaks=peaks)

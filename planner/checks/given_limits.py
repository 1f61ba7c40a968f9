"""Check: the given velocity (qd) or acceleration (qdd) column within its limit."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.checks.episodes import episodes
from planner.checks.finding import Finding, peak_ratio
from planner.checks.trajectory import Trajectory
from planner.checks.units import joint_units

__all__ = ["GivenColumnLimit", "VELOCITY_LIMITS", "ACCELERATION_LIMITS"]


@dataclass(frozen=True)
class GivenColumnLimit:
    """Runs of a given column beyond its limit times (1 + limit_rtol).

    Attributes
    ----------
    quantity : str
        ``velocity`` (column qd) or ``acceleration`` (column qdd): the report line.
    """

    quantity: str

    def run(self, traj: Trajectory) -> Finding:
        """The line of :attr:`quantity` and its peak ratio, from the given column."""
        robot, rtol = traj.robot, traj.options.limit_rtol
        if self.quantity == "velocity":
            a, lim, k, what = traj.qd, robot.velocity_limit, 1, "given qd"
        else:
            a, lim, k, what = traj.qdd, robot.acceleration_limit, 2, "given qdd"
        key = self.quantity
        with np.errstate(invalid="ignore"):
            bad = np.abs(a) > lim * (1.0 + rtol)
        found = episodes(
            bad, traj.stamps, a, lim, key, "given", traj.names, joint_units(robot, k), what
        )
        r = peak_ratio(a, lim)
        return Finding(found, counts={key: len(found)}, peaks={} if r is None else {key: r})


#: Velocity limits on the given qd.
VELOCITY_LIMITS = GivenColumnLimit("velocity")
#: Acceleration limits on the given qdd.
ACCELERATION_LIMITS = GivenColumnLimit("acceleration")

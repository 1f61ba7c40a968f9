"""Check: a given column (velocity qd, acceleration qdd) within its limit."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.checks.episodes import episodes
from planner.checks.finding import Finding, peak_ratio
from planner.checks.trajectory import Trajectory
from planner.checks.units import DERIVATIVE_ORDER, joint_units

__all__ = ["GivenColumnLimit", "VELOCITY_LIMITS", "ACCELERATION_LIMITS"]


@dataclass(frozen=True)
class GivenColumnLimit:
    """Runs of a given column beyond its limit times (1 + limit_rtol).

    Attributes
    ----------
    quantity : str
        ``velocity`` or ``acceleration``: the report line and the robot's ``<quantity>_limit``.
    column : str
        ``qd`` or ``qdd``: the column of the trajectory compared with it.
    """

    quantity: str
    column: str

    def run(self, traj: Trajectory) -> Finding:
        """The line of :attr:`quantity` and its peak ratio, from the given column."""
        key, robot = self.quantity, traj.robot
        a = getattr(traj, self.column)
        lim = getattr(robot, f"{key}_limit")
        with np.errstate(invalid="ignore"):
            bad = np.abs(a) > lim * (1.0 + traj.options.limit_rtol)
        units = joint_units(robot, DERIVATIVE_ORDER[key])
        what = f"given {self.column}"
        found = episodes(bad, traj.stamps, a, lim, key, "given", traj.names, units, what)
        r = peak_ratio(a, lim)
        return Finding(found, counts={key: len(found)}, peaks={} if r is None else {key: r})


#: Velocity limits on the given qd.
VELOCITY_LIMITS = GivenColumnLimit("velocity", "qd")
#: Acceleration limits on the given qdd.
ACCELERATION_LIMITS = GivenColumnLimit("acceleration", "qdd")

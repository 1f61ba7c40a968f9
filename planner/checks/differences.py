"""Check: velocity, acceleration and jerk limits on the divided differences of the columns.

The 1st, 2nd and 3rd divided differences of q (times k!) against the velocity, acceleration and
jerk limits, the 1st differences of qd against the acceleration limit and of qdd against the jerk
limit: no slack but floating-point noise (:mod:`planner.checks.tolerances`).
"""

from __future__ import annotations

import numpy as np

from planner.checks.episodes import episodes
from planner.checks.finding import Finding, add_peak, peak_ratio
from planner.checks.tolerances import FD_NOISE
from planner.checks.trajectory import Trajectory, column_scale
from planner.checks.units import DERIVATIVE_ORDER, joint_units
from planner.checks.violation import Violation

__all__ = ["DifferenceLimits", "SKIPPED_BAD_TIME"]

#: Status of the difference and consistency lines when the time column is unusable.
SKIPPED_BAD_TIME = "skipped: time not strictly increasing or not finite"


class DifferenceLimits:
    """The limits on finite differences of q, qd, qdd (needs a strictly increasing time)."""

    def run(self, traj: Trajectory) -> Finding:
        """The ``velocity``, ``acceleration``, ``jerk`` lines (added to) and ``differences``."""
        if not traj.time_ok:
            return Finding(statuses={"differences": SKIPPED_BAD_TIME})
        found: list[Violation] = []
        counts: dict[str, int] = {}
        peaks: dict[str, float] = {}
        for key, val, lim, method, stamps, what, slack in _difference_specs(traj):
            with np.errstate(invalid="ignore"):
                bad = np.abs(val) > lim * (1.0 + traj.options.limit_rtol) + slack
            units = joint_units(traj.robot, DERIVATIVE_ORDER[key])
            mine = episodes(bad, stamps, val, lim, key, method, traj.names, units, what)
            found.extend(mine)
            counts[key] = counts.get(key, 0) + len(mine)
            add_peak(peaks, key, peak_ratio(val, lim))
        notes: tuple[str, ...] = ()
        if traj.t.size < 4:
            notes = ("fewer than 4 samples: the jerk from 3rd differences of q is not checked",)
        return Finding(
            found,
            counts=counts,
            statuses={"differences": "done (fd of q, qd, qdd)"},
            notes=notes,
            peaks=peaks,
        )


def _difference_specs(
    traj: Trajectory,
) -> list[tuple[str, np.ndarray, np.ndarray, str, np.ndarray, str, np.ndarray]]:
    """(quantity, values, limit, method, stamps, description, noise slack) per difference.

    Differences without a row (the 3rd difference of fewer than 4 samples) are left out.
    """
    t, q, qd, qdd, robot = traj.t, traj.q, traj.qd, traj.qdd, traj.robot
    vmax, amax, jmax = robot.velocity_limit, robot.acceleration_limit, robot.jerk_limit
    h = np.diff(t)
    hmin = float(h.min())
    noise = FD_NOISE * column_scale(q)  # (dof,)
    with np.errstate(invalid="ignore", over="ignore"):
        d1 = np.diff(q, axis=0) / h[:, None]  # at t[1:]
        dd2 = np.diff(d1, axis=0) / (t[2:] - t[:-2])[:, None]  # at t[2:]
        dd3 = np.diff(dd2, axis=0) / (t[3:] - t[:-3])[:, None]  # at t[3:]
        a_fd, j_fd = 2.0 * dd2, 6.0 * dd3
        a_qd = np.diff(qd, axis=0) / h[:, None]
        j_qdd = np.diff(qdd, axis=0) / h[:, None]
    # (quantity, values, limit, difference order, method, stamps, description)
    fd_specs = (
        ("velocity", d1, vmax, 1, "fd(q)", t[1:], "1st difference of q"),
        ("acceleration", a_fd, amax, 2, "fd(q)", t[2:], "2nd difference of q"),
        ("jerk", j_fd, jmax, 3, "fd(q)", t[3:], "3rd difference of q"),
        ("acceleration", a_qd, amax, 1, "fd(qd)", t[1:], "1st difference of qd"),
        ("jerk", j_qdd, jmax, 1, "fd(qdd)", t[1:], "1st difference of qdd"),
    )
    out = []
    for key, val, lim, k, method, stamps, what in fd_specs:
        if val.shape[0] == 0:
            continue
        if method == "fd(q)":
            slack = (2.0**k) * noise / hmin**k
        else:  # a difference of a given column: that column's own noise
            col = qd if method == "fd(qd)" else qdd
            slack = 2.0 * FD_NOISE * column_scale(col) / hmin
        out.append((key, val, lim, method, stamps, what, slack))
    return out

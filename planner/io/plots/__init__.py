"""PNG plots for the spray-cell engineer: joints, indicators, speed, 3-D path, errors, clearance.

Every function takes plain numpy arrays in SI units (m, rad, s, m/s), converts them for display
(mm, deg, mm/s; revolute joints in deg, prismatic joints and the rail in mm), writes one PNG
atomically (a temporary file in the target directory, then :func:`os.replace`, so a reader never
sees a half-written image) and returns the written path.  Every figure is closed after saving, also
when saving fails, so long batch runs do not leak figures.

NaN samples are allowed in the plotted data (not in the abscissa, limits or thresholds): matplotlib
breaks the line there, which shows a gap (e.g. samples where the inverse kinematics failed).
Infinite values and wrong shapes raise :class:`robots.errors.InputError`.

The package selects matplotlib's non-interactive Agg backend on import (``common``) so that it
works on a headless machine (batch runs, CI).  One module per figure family.
"""

from planner.io.plots.clearance import plot_clearance
from planner.io.plots.common import plt
from planner.io.plots.indicators import plot_indicators
from planner.io.plots.joints import plot_joints
from planner.io.plots.path3d import plot_path_3d
from planner.io.plots.redundancy import plot_redundancy
from planner.io.plots.speed import plot_speed
from planner.io.plots.tracking import plot_joint_errors, plot_tracking_error

__all__ = [
    "plot_joints",
    "plot_indicators",
    "plot_speed",
    "plot_path_3d",
    "plot_tracking_error",
    "plot_joint_errors",
    "plot_redundancy",
    "plot_clearance",
    "plt",
]

"""The checker's answer (:class:`CheckReport`) and its text summary in the CLI's units."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from planner.checks.units import DERIVATIVE_ORDER
from planner.checks.violation import Violation

__all__ = ["CheckReport", "SUMMARY_COUNT"]

#: Violations named in the text summary.
SUMMARY_COUNT = 10


@dataclass
class CheckReport:
    """The checker's answer.

    Attributes
    ----------
    safe : bool
        True when no violation was found.
    violations : list[Violation]
        Sorted by time (then quantity and joint).
    n_samples : int
    duration : float
        s.
    step : float
        The median time step, s (NaN if the time column is unusable).
    checks : dict[str, str]
        Each check and what happened to it (``"ok"``, ``"N violations"``, ``"skipped: ..."``).
    notes : list[str]
        What was not checked and why.
    peak_ratio : dict[str, float]
        Largest |value| / limit per quantity (``velocity`` etc., from the given columns and the
        differences together), over all joints.
    path_max_deviation : float | None
        Largest distance of an on-path TCP sample from the path, m (None without a path).
    path_worst_visit : float | None
        Largest distance of a waypoint from the TCP polyline, m (None without a path).
    min_clearance : float | None
        Smallest signed distance robot-scene over the trajectory, m (None without a scene).
    robot : str
    source : str
    """

    safe: bool
    violations: list[Violation]
    n_samples: int
    duration: float
    step: float
    checks: dict[str, str] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    peak_ratio: dict[str, float] = field(default_factory=dict)
    path_max_deviation: float | None = None
    path_worst_visit: float | None = None
    min_clearance: float | None = None
    robot: str = ""
    source: str = ""

    def summary(self, count: int = SUMMARY_COUNT, revolute: Sequence[bool] | None = None) -> str:
        """A short text report naming the first ``count`` violations (deg and mm for joints)."""
        lines = self._status_lines()
        if self.violations:
            lines.extend(self._violation_lines(count, revolute))
        return "\n".join(lines)

    def _status_lines(self) -> list[str]:
        """The verdict, each check's status, the peak ratios, the path figures and the notes."""
        head = "SAFE" if self.safe else "UNSAFE"
        rate = f" at {1.0 / self.step:.6g} Hz" if np.isfinite(self.step) and self.step > 0 else ""
        lines = [
            f"{head}: {self.source or 'trajectory'} on robot {self.robot}: {self.n_samples} "
            f"samples, {self.duration:.6g} s{rate}"
        ]
        for name, status in self.checks.items():
            lines.append(f"  {name:12s} {status}")
        if "position" in self.peak_ratio:
            lines.append(
                f"  peak position {100.0 * self.peak_ratio['position']:.2f} % of the way "
                "from mid-range to a limit"
            )
        for key in ("velocity", "acceleration", "jerk"):
            if key in self.peak_ratio:
                lines.append(f"  peak {key} {100.0 * self.peak_ratio[key]:.2f} % of the limit")
        if self.path_max_deviation is not None:
            lines.append(
                f"  path: largest on-path deviation {self.path_max_deviation * 1e3:.4g} mm,"
                f" worst waypoint visit {self.path_worst_visit * 1e3:.4g} mm"
            )
        lines.extend(f"  note: {n}" for n in self.notes)
        return lines

    def _violation_lines(self, count: int, revolute: Sequence[bool] | None) -> list[str]:
        """The table of the first ``count`` violations (deg or mm per joint, ``revolute``)."""
        shown = min(count, len(self.violations))
        lines = [
            f"{len(self.violations)} violation(s); the first {shown}:",
            f"  {'time [s]':>12s}  {'joint':6s} {'quantity':13s} {'method':9s} "
            f"{'value':>14s} {'limit':>14s}",
        ]
        for v in self.violations[:count]:
            rev = (
                True
                if (revolute is None or v.joint_index is None)
                else bool(revolute[v.joint_index])
            )
            val, lim, unit = _display(v, rev)
            lines.append(
                f"  {v.time:12.6f}  {v.joint or '-':6s} {v.quantity:13s} {v.method:9s} "
                f"{val:>14s} {lim:>14s} {unit}"
            )
        return lines


def _display(v: Violation, revolute: bool) -> tuple[str, str, str]:
    """Value, limit and unit of a violation in CLI units (deg or mm per s^k; path mm; time s)."""
    if v.quantity == "finite":
        return f"{v.value}", "-", ""
    if v.quantity in DERIVATIVE_ORDER or (
        v.quantity == "consistency" and v.joint_index is not None
    ):
        k = DERIVATIVE_ORDER.get(v.quantity, 0 if v.method == "q~qd" else 1)
        scale, unit = (180.0 / math.pi, "deg") if revolute else (1e3, "mm")
        unit += "" if k == 0 else ("/s" if k == 1 else f"/s^{k}")
        return f"{v.value * scale:.6g}", f"{v.limit * scale:.6g}", unit
    if v.quantity in ("path", "collision", "clearance"):
        return f"{v.value * 1e3:.6g}", f"{v.limit * 1e3:.6g}", "mm"
    if v.quantity == "time":
        return f"{v.value:.6g}", f"{v.limit:.6g}", "s"
    return f"{v.value:.6g}", f"{v.limit:.6g}", ""

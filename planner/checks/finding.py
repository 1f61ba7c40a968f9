"""What one check finds (:class:`Finding`) and what a check is (:class:`Check`).

A check reads a :class:`~planner.checks.trajectory.Trajectory` and returns a Finding: its
violations, and the lines of the report it fills (the status of each check it ran, notes, peak
ratios, path and scene figures).  :func:`planner.check.check_trajectory` runs the checks in
order and merges their findings into the :class:`~planner.checks.report.CheckReport`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from planner.checks.trajectory import Trajectory
from planner.checks.violation import Violation

__all__ = ["Finding", "Check", "count_status", "peak_ratio", "add_peak"]


@dataclass(frozen=True)
class Finding:
    """The result of one check.

    Attributes
    ----------
    violations : list[Violation]
        In the order found (the report sorts them stably by time, quantity and joint).
    counts : Mapping[str, int]
        Violations per line of the report's check table, in order; added to the counts of earlier
        findings on the same line (``"N violation(s)"`` or ``"ok"``).
    statuses : Mapping[str, str]
        Literal statuses (``"skipped: ..."``, ``"not given"`` ...), set after the counts.
    notes : tuple[str, ...]
        What was not checked and why.
    peaks : Mapping[str, float]
        Largest |value| / limit per quantity; the report keeps the largest over all findings.
    path_max_deviation, path_worst_visit : float | None
        Path figures, m (see :class:`~planner.checks.report.CheckReport`).
    min_clearance : float | None
        Smallest robot-scene distance, m.
    """

    violations: list[Violation] = field(default_factory=list)
    counts: Mapping[str, int] = field(default_factory=dict)
    statuses: Mapping[str, str] = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    peaks: Mapping[str, float] = field(default_factory=dict)
    path_max_deviation: float | None = None
    path_worst_visit: float | None = None
    min_clearance: float | None = None


class Check(Protocol):
    """One check of a trajectory: a small object with one method."""

    def run(self, traj: Trajectory) -> Finding:
        """Check ``traj``; the violations found and the report lines they fill."""
        ...


def count_status(n: int) -> str:
    """The status of a check line with ``n`` violations."""
    return f"{n} violation(s)" if n else "ok"


def peak_ratio(values: np.ndarray, lim: np.ndarray) -> float | None:
    """Largest finite |values| / lim, or None when there is none."""
    with np.errstate(invalid="ignore"):
        r = np.abs(values) / lim
    r = r[np.isfinite(r)]
    return float(r.max()) if r.size else None


def add_peak(peaks: dict[str, float], key: str, ratio: float | None) -> None:
    """Keep the largest ``ratio`` per ``key`` in ``peaks`` (None: nothing to add)."""
    if ratio is not None:
        peaks[key] = max(peaks.get(key, 0.0), ratio)

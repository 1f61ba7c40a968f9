"""Check: time strictly increasing with a uniform step (the median step); the last may be shorter."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from planner.checks.episodes import MAX_EPISODES
from planner.checks.finding import Finding
from planner.checks.tolerances import TIME_RTOL
from planner.checks.trajectory import Trajectory
from planner.checks.violation import Violation

__all__ = ["TimeGrid"]


class TimeGrid:
    """Non-increasing time steps, else steps off the median step by more than TIME_RTOL."""

    def run(self, traj: Trajectory) -> Finding:
        """The ``time`` line (skipped when a time is not finite)."""
        t = traj.t
        if not traj.finite_t.all():
            return Finding(statuses={"time": "skipped: non-finite times"})
        dt = np.diff(t)
        nonpos = dt <= 0
        if nonpos.any():
            tv = _non_increasing(t, dt, nonpos)
        else:
            tv = _irregular(t, dt, traj.step)
        return Finding(tv, counts={"time": len(tv)})


def _non_increasing(t: np.ndarray, dt: np.ndarray, nonpos: np.ndarray) -> list[Violation]:
    """One record per step <= 0 (at most MAX_EPISODES)."""
    return _step_violations(
        t,
        dt,
        nonpos,
        0.0,
        lambda i: (
            f"time not increasing: t={t[i]:.9g} s then {t[i + 1]:.9g} s (samples {i}, {i + 1})"
        ),
    )


def _irregular(t: np.ndarray, dt: np.ndarray, step: float) -> list[Violation]:
    """One record per step off the uniform ``step`` (s) by more than TIME_RTOL relative."""
    tol = TIME_RTOL * step
    irregular = np.abs(dt - step) > tol
    irregular[-1] = dt[-1] > step + tol  # the last step may be shorter
    return _step_violations(
        t,
        dt,
        irregular,
        step,
        lambda i: (
            f"time step {dt[i]:.9g} s from t={t[i]:.9g} s to "
            f"{t[i + 1]:.9g} s, expected the uniform step {step:.9g} s"
        ),
    )


def _step_violations(
    t: np.ndarray, dt: np.ndarray, bad: np.ndarray, limit: float, message: Callable[[int], str]
) -> list[Violation]:
    """One record per bad step ``i`` (``t[i]`` to ``t[i + 1]``, at most MAX_EPISODES) against
    ``limit`` (s), its text ``message(i)``."""
    return [
        Violation(float(t[i + 1]), None, "time", float(dt[i]), limit, message(i), "given")
        for i in np.flatnonzero(bad)[:MAX_EPISODES]
    ]

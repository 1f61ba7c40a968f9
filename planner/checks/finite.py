"""Check: every time and every joint value (q, qd, qdd) is a finite number."""

from __future__ import annotations

import numpy as np

from planner.checks.episodes import MAX_EPISODES, episodes
from planner.checks.finding import Finding
from planner.checks.trajectory import Trajectory
from planner.checks.violation import Violation

__all__ = ["FiniteValues"]


class FiniteValues:
    """Non-finite times (one record each) and non-finite runs of q, qd, qdd per joint."""

    def run(self, traj: Trajectory) -> Finding:
        """The ``finite`` line: NaN and inf entries of t, q, qd, qdd."""
        found = _non_finite_times(traj.t, traj.finite_t)
        dof = traj.robot.dof
        for col, a in (("q", traj.q), ("qd", traj.qd), ("qdd", traj.qdd)):
            bad = ~np.isfinite(a)
            if bad.any():
                found.extend(
                    episodes(
                        bad,
                        traj.stamps,
                        a,
                        np.full(dof, np.nan),
                        "finite",
                        "given",
                        [f"{n}" for n in traj.names],
                        [col] * dof,
                        f"column {col}",
                    )
                )
        return Finding(found, counts={"finite": len(found)})


def _non_finite_times(t: np.ndarray, finite_t: np.ndarray) -> list[Violation]:
    """One record per non-finite time (at most MAX_EPISODES), stamped with the last finite one."""
    fin: list[Violation] = []
    if not finite_t.all():
        k = np.flatnonzero(~finite_t)
        stamp = np.where(finite_t, t, np.nan)
        for i in k[:MAX_EPISODES]:
            prev = stamp[:i][np.isfinite(stamp[:i])]
            tt = float(prev[-1]) if prev.size else float("nan")
            fin.append(
                Violation(
                    tt,
                    None,
                    "finite",
                    float(t[i]),
                    float("nan"),
                    f"t is {t[i]} at sample {i} (after t={tt:.6f} s)",
                    "given",
                )
            )
    return fin

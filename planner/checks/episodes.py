"""Violation episodes: runs of consecutive bad samples of one column, one record per run.

In: a boolean mask (K, n) of bad samples with their times, values and limits.  Out: one
:class:`Violation` per run and column, naming its worst sample and its extent.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from planner.checks.violation import Violation

__all__ = ["episodes", "MAX_EPISODES"]

#: Violation episodes recorded per (quantity, method, joint). assumption: enough to read.
MAX_EPISODES = 200


def episodes(
    bad: np.ndarray,
    times: np.ndarray,
    values: np.ndarray,
    limits: np.ndarray,
    quantity: str,
    method: str,
    names: Sequence[str],
    unit: Sequence[str],
    what: str,
    severity: np.ndarray | None = None,
) -> list[Violation]:
    """Violation records for the runs of consecutive True entries of ``bad`` (K, n), per column.

    ``times`` (K,) stamps each row; ``values``/``limits`` are (K, n) (limits may broadcast); the
    worst sample of a run is the largest ``severity`` (default |value| / |limit|).
    """
    out: list[Violation] = []
    limits = np.broadcast_to(limits, values.shape)

    def record(a: int, b: int, j: int) -> Violation:
        """The record of the run of rows ``a..b`` of column ``j``."""
        seg = values[a : b + 1, j]
        ratio = (
            np.abs(seg) / np.maximum(np.abs(limits[a : b + 1, j]), 1e-300)
            if severity is None
            else severity[a : b + 1, j]
        )
        ratio = np.where(np.isnan(ratio), np.inf, ratio)
        w = a + int(np.argmax(ratio))
        v, lim = float(values[w, j]), float(limits[w, j])
        n = b - a + 1
        extent = (
            f"at t={times[a]:.6f} s"
            if n == 1
            else f"{n} samples from t={times[a]:.6f} s to {times[b]:.6f} s, worst at {times[w]:.6f} s"
        )
        msg = (
            f"{names[j]} {quantity} ({what}) {v:.6g} {unit[j]} beyond the limit {lim:.6g} "
            f"{unit[j]}, {extent}"
        )
        return Violation(
            float(times[a]), names[j], quantity, v, lim, msg, method, int(j), float(times[b])
        )

    cols = np.flatnonzero(bad.any(axis=0))
    for j in cols:
        idx = np.flatnonzero(bad[:, j])
        cut = np.flatnonzero(np.diff(idx) > 1) + 1
        starts = np.r_[idx[0], idx[cut]]
        ends = np.r_[idx[cut - 1], idx[-1]] if cut.size else np.array([idx[-1]])
        for k, (a, b) in enumerate(zip(starts, ends)):
            if k >= MAX_EPISODES:
                out.append(
                    Violation(
                        float(times[a]),
                        names[j],
                        quantity,
                        float("nan"),
                        float("nan"),
                        f"{names[j]} {quantity} ({what}): more than {MAX_EPISODES} "
                        "episodes; the rest are not listed",
                        method,
                        int(j),
                        float(times[idx[-1]]),
                    )
                )
                break
            out.append(record(a, b, j))
    return out

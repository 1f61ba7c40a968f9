"""Joint values against time, one subplot per joint, with the joint limits."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.lines import Line2D

from planner.io.plots.common import (
    _ROW_IN,
    _WIDTH_IN,
    InputError,
    PathLike,
    _abscissa,
    _apply_scale,
    _joint_units,
    _limits,
    _names,
    _out_path,
    _revolute,
    _rows,
    _save,
    _shade_spans,
    _span_handles,
    _spans,
    plt,
)


def plot_joints(
    path: PathLike,
    t: np.ndarray,
    q: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    names: Sequence[str],
    revolute: np.ndarray,
    spans: Sequence[tuple[float, float]] | None = None,
) -> Path:
    """Joint values against time, one subplot per joint, with the joint limits dashed.

    Parameters
    ----------
    path
        Output PNG file; its directory must exist.
    t
        (M,) time [s], finite.
    q
        (M, n) joint values [rad for revolute, m for prismatic joints]; NaN = gap.
    lower, upper
        (n,) joint limits [rad or m]; +-inf = no limit (not drawn).
    names
        n joint names (subplot labels).
    revolute
        (n,) True for revolute joints (shown in deg), False for prismatic ones (shown in mm).
    spans
        Optional list of (t_start, t_end) [s] stroke intervals, shaded as spraying; the unshaded
        rest are moves.

    Returns
    -------
    Path
        The written file.
    """
    out = _out_path(path)
    t = _abscissa("t", t)
    q = _rows("q", q, t.size, None)
    n = q.shape[1]
    lo, hi = _checked_limits(lower, upper, n)
    labels = _names("names", names, n)
    units, scales = _joint_units(_revolute(revolute, n))
    sp = _spans(spans)

    fig, axes = plt.subplots(
        n, 1, sharex=True, squeeze=False, figsize=(_WIDTH_IN, _ROW_IN * n + 1.2)
    )
    try:
        for j, ax in enumerate(axes[:, 0]):
            _draw_joint(ax, t, q[:, j], lo[j], hi[j], scales[j], f"{labels[j]} [{units[j]}]", sp)
        axes[-1, 0].set_xlabel("time [s]")
        handles = [
            Line2D([], [], color="tab:blue", lw=1.2, label="joint value"),
            Line2D([], [], color="tab:red", ls="--", lw=1.0, label="joint limits"),
        ]
        # Legend between title and first subplot: inside an axes it would hide the curve.
        top = 1.0 - 0.75 / (_ROW_IN * n + 1.2)  # 0.75 in for title and legend
        fig.legend(
            handles=handles + _span_handles(sp),
            loc="lower center",
            fontsize=8,
            ncol=4,
            bbox_to_anchor=(0.5, top),
            frameon=False,
        )
        fig.suptitle("Joint trajectories")
        fig.tight_layout(rect=(0.0, 0.0, 1.0, top))
    except BaseException:
        plt.close(fig)
        raise
    return _save(fig, out)


def _checked_limits(lower: Any, upper: Any, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(n,) lower and upper joint limits [rad or m], lower <= upper."""
    lo, hi = _limits("lower", lower, n), _limits("upper", upper, n)
    bad = np.flatnonzero(lo > hi)
    if bad.size:
        raise InputError(
            f"expected lower <= upper, found lower {lo[bad[0]]} > upper {hi[bad[0]]}"
            f" for joint {bad[0]}",
            where="lower",
        )
    return lo, hi


def _draw_joint(
    ax: Any,
    t: np.ndarray,
    qj: np.ndarray,
    lo: float,
    hi: float,
    scale: float | None,
    ylabel: str,
    sp: np.ndarray,
) -> None:
    """One joint's subplot: the shaded strokes, its value and its finite limits dashed."""
    _shade_spans(ax, sp)
    ax.plot(t, _apply_scale(qj, scale), color="tab:blue", lw=1.2, label="value")
    for lim in (lo, hi):
        if np.isfinite(lim):
            ax.axhline(
                float(_apply_scale(np.asarray(lim), scale)),
                color="tab:red",
                ls="--",
                lw=1.0,
            )
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)

"""Joint values against time, one subplot per joint, with the joint limits."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.lines import Line2D
from matplotlib.ticker import MaxNLocator

from planner.io.plots.common import (
    InputError,
    PathLike,
    _abscissa,
    _apply_scale,
    _column_height,
    _figure,
    _joint_axes,
    _labels,
    _legend_outside,
    _limits,
    _out_path,
    _rows,
    _shade_spans,
    _shared_doc,
    _spans,
)

# assumption: 0.75 in above the first subplot for the title and one row of legend.
_TOP_IN = 0.75


@_shared_doc
def plot_joints(
    path: PathLike,
    t: np.ndarray,
    q: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    names: Sequence[str],
    revolute: np.ndarray,
    spans: Sequence[tuple[float, float]] | None = None,
    title: str = "Joint values against time",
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
        Optional list of (t_start, t_end) [s] stroke intervals, shaded as spraying and numbered;
        the unshaded rest are moves.
    title
        Figure title.

    {returns}
    """
    out = _out_path(path)
    t = _abscissa("t", t)
    q = _rows("q", q, t.size, None)
    n = q.shape[1]
    lo, hi = _checked_limits(lower, upper, n)
    labels, units, scales = _joint_axes(names, revolute, n)
    sp = _spans(spans)

    # Legend between title and first subplot: inside an axes it would hide the curve.
    top = 1.0 - _TOP_IN / _column_height(n)
    with _figure(out, str(title), rows=n, top_in=_TOP_IN) as (fig, axes):
        shading = _shade_spans(axes, sp)
        for j, ax in enumerate(axes):
            _draw_joint(ax, t, q[:, j], lo[j], hi[j], scales[j], f"{labels[j]} [{units[j]}]")
        handles = [
            Line2D([], [], color="tab:blue", lw=1.2, label="joint value"),
            Line2D([], [], color="tab:red", ls="--", lw=1.0, label="joint limits"),
        ]
        _legend_outside(fig, handles + shading, "lower center", (0.5, top), 4)
    return out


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
) -> None:
    """One joint's subplot (its strokes shaded already): its value and its finite limits dashed."""
    ax.plot(t, _apply_scale(qj, scale), color="tab:blue", lw=1.2, label="value")
    for lim in (lo, hi):
        if np.isfinite(lim):
            ax.axhline(
                float(_apply_scale(np.asarray(lim), scale)),
                color="tab:red",
                ls="--",
                lw=1.0,
            )
    _labels(ax, None, ylabel)
    # Few ticks: every tick is a costly matplotlib object, and 4 values read well on 170 px.
    ax.yaxis.set_major_locator(MaxNLocator(nbins=4))

"""The spray strokes in 3-D at equal scale, optionally with the arm."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from planner.io.plots.common import (
    _M_TO_MM,
    InputError,
    PathLike,
    _figure,
    _out_path,
    _points,
    _shared_doc,
    plt,
)

# assumption: a stroke of the 3-D plot gets its own legend entry only up to this many strokes;
# more entries would cover the plot.
_MAX_STROKE_LEGEND = 12


@_shared_doc
def plot_path_3d(
    path: PathLike,
    strokes: Sequence[np.ndarray],
    arms: Sequence[np.ndarray] | None = None,
    title: str = "",
) -> Path:
    """Spray strokes in 3-D (mm, equal scale on the three axes), optionally with the arm.

    Parameters
    ----------
    {path}
    strokes
        Non-empty list of (N_i, 3) TCP points [m, world frame]; one colour per stroke, the start
        marked with a circle and the end with a cross; NaN rows = gaps.
    arms
        Optional list of (K, 3) polylines [m] through the joint origins (the arm at a few
        samples), drawn in grey.
    title
        Figure title (default "Spray path").

    {returns}
    """
    out = _out_path(path)
    pts, arm = _checked_polylines(strokes, arms)
    lo, hi = _equal_scale_box(pts, arm)
    rng = hi - lo

    with _figure(out, title or "Spray path", height=8.0, projection="3d") as (_, ax):
        _draw_strokes(ax, pts)
        _draw_arms(ax, arm)
        ax.scatter([], [], [], color="0.5", marker="o", edgecolors="k", label="stroke start")
        ax.scatter([], [], [], color="0.5", marker="x", label="stroke end")
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_zlim(lo[2], hi[2])
        ax.set_box_aspect(tuple(rng / rng.max()))
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("y [mm]")
        ax.set_zlabel("z [mm]")
        ax.legend(loc="upper left", fontsize=8)
    return out


def _checked_polylines(strokes: Any, arms: Any) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """The strokes' (N_i, 3) points and the arms' (K, 3) polylines [m], validated."""
    if isinstance(strokes, np.ndarray) or not isinstance(strokes, Sequence) or len(strokes) == 0:
        raise InputError(
            f"expected a non-empty list of (N_i, 3) arrays, found {type(strokes).__name__}",
            where="strokes",
        )
    pts = [_points(f"strokes[{i}]", s) for i, s in enumerate(strokes)]
    if arms is None:
        arm = []
    elif isinstance(arms, np.ndarray) or not isinstance(arms, Sequence):
        raise InputError(
            f"expected a list of (K, 3) arrays, found {type(arms).__name__}", where="arms"
        )
    else:
        arm = [_points(f"arms[{i}]", a) for i, a in enumerate(arms)]
    return pts, arm


def _equal_scale_box(pts: list[np.ndarray], arm: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Axis limits lo, hi (3,) [mm] around every finite point, at equal scale."""
    allp = np.concatenate(pts + arm) * _M_TO_MM
    allp = allp[np.isfinite(allp).all(axis=1)]
    if allp.size:
        lo, hi = allp.min(axis=0), allp.max(axis=0)
    else:
        lo, hi = np.zeros(3), np.ones(3)
    # Equal scale: the axis limits are the data ranges and the box edges are proportional to them.
    # A flat path (zero range on one axis) would give a degenerate box, so every range is widened
    # to at least 5 % of the largest one, and all by a 2 % margin so the markers are not clipped.
    # assumption: 5 % keeps a planar raster readable as a thin slab; 2 % margin; 1 mm minimum
    # range for a single point.
    big = max(float((hi - lo).max()), 1.0)
    half = np.maximum(hi - lo, 0.05 * big) / 2.0 + 0.02 * big
    mid = (hi + lo) / 2.0
    return mid - half, mid + half


def _draw_strokes(ax: Any, pts: list[np.ndarray]) -> None:
    """One colour per stroke, its start marked with a circle and its end with a cross."""
    cmap = plt.get_cmap("viridis" if len(pts) > 10 else "tab10")
    for i, p in enumerate(pts):
        c = cmap(i / max(len(pts) - 1, 1)) if len(pts) > 10 else cmap(i % 10)
        mm = p * _M_TO_MM
        label = f"stroke {i + 1}" if len(pts) <= _MAX_STROKE_LEGEND else None
        ax.plot(mm[:, 0], mm[:, 1], mm[:, 2], color=c, lw=1.5, label=label)
        ok = np.flatnonzero(np.isfinite(mm).all(axis=1))
        if ok.size:
            s, e = mm[ok[0]], mm[ok[-1]]
            ax.scatter(*s, color=c, marker="o", s=30, edgecolors="k", depthshade=False)
            ax.scatter(*e, color=c, marker="x", s=30, depthshade=False)


def _draw_arms(ax: Any, arm: list[np.ndarray]) -> None:
    """The arm's joint-origin polylines in grey (one legend entry)."""
    for i, a in enumerate(arm):
        mm = a * _M_TO_MM
        ax.plot(
            mm[:, 0],
            mm[:, 1],
            mm[:, 2],
            color="0.45",
            lw=2.0,
            marker="o",
            ms=3,
            alpha=0.8,
            label="arm (joint origins)" if i == 0 else None,
        )

"""The indicators of undesirable configurations along the path, with their thresholds."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from planner.io.plots.common import (
    InputError,
    PathLike,
    _apply_scale,
    _figure,
    _float_array,
    _label_scale,
    _labels,
    _legend_outside,
    _mark_strokes,
    _names,
    _out_path,
    _rows,
    _scalar,
    _shared_doc,
    _stroke_starts,
    _x_axis,
    plt,
)
from robots.indicators import INDICATOR_LABELS

# assumption: indicator values may exceed [0, 1] by this much through round-off.
_INDICATOR_TOL = 1e-6
# assumption: 4 legend columns (the four indicators on one row) fit the width.
_LEGEND_COLUMNS = 4
# Dash patterns of the distinct threshold values (dashed, dash-dot, ...).
_DASHES = ("--", "-.", (0, (5, 2, 1, 2, 1, 2)), (0, (8, 3)))


@_shared_doc
def plot_indicators(
    path: PathLike,
    x: np.ndarray,
    J: np.ndarray,
    thresholds: Sequence[float] | np.ndarray | float,
    xlabel: str = "path length [mm]",
    names: Sequence[str] = INDICATOR_LABELS,
    *,
    stroke_starts: Sequence[float] | np.ndarray | None = None,
    title: str = "Indicators of undesirable configurations",
) -> Path:
    """Indicators of undesirable configurations (seed 002 Sec. 4) along the path.

    Parameters
    ----------
    {path}
    x
        (M,) abscissa in SI units; the unit in the final brackets of ``xlabel`` selects the display
        conversion: ``[mm]`` from m, ``[deg]`` from rad, anything else (e.g. ``[s]``) as given.
    J
        (M, K) indicator values in [0, 1], one column per name; NaN = gap.
    thresholds
        (K,) thresholds (or one for all), dashed: one line per distinct value, named with the
        indicators it applies to (in the indicator's colour when it applies to one); seed 002
        Sec. 6.2 uses 0.8 for J1-J3 and 0.7 for J4 (``Robot.indicator_thresholds``).
    xlabel
        Label of the abscissa, with its unit in brackets.
    names
        K legend names (default: the labels of ``robots.indicators.INDICATORS``).
    stroke_starts
        Optional abscissa values (SI, as ``x``) where the strokes start: dotted lines between
        strokes, numbered S1, S2, ... at the top.
    title
        Figure title.

    {returns}
    """
    out = _out_path(path)
    x, xs = _x_axis("x", x, xlabel)
    labels, J, th = _checked_indicators(x, J, thresholds, names)
    starts = _apply_scale(_stroke_starts(stroke_starts), _label_scale(str(xlabel)))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    color = [colors[i % len(colors)] for i in range(len(labels))]

    # 1.0 in below the axes for the axis label and a legend of up to three rows
    with _figure(out, str(title), height=5.3, bottom_in=1.25) as (_, ax):
        for i, lb in enumerate(labels):
            ax.plot(xs, J[:, i], color=color[i], lw=1.4, label=lb)
        for k, value in enumerate(dict.fromkeys(th.tolist())):  # distinct values, in order
            who = [i for i in range(len(labels)) if th[i] == value]
            names_ = ", ".join(labels[i].split()[0] for i in who)
            ax.axhline(
                value,
                color=color[who[0]] if len(who) == 1 else "0.2",
                ls=_DASHES[k % len(_DASHES)],
                lw=1.1,
                label=f"threshold {value:g} ({names_})",
            )
        extra = _mark_strokes(ax, starts)
        ax.set_ylim(0.0, 1.05)
        _labels(ax, str(xlabel), "indicator value [-] (1 = undesirable)")
        handles, _ = ax.get_legend_handles_labels()
        # Below the axes: the region near 1 (undesirable) must stay visible.
        _legend_outside(ax, handles + extra, "upper center", (0.5, -0.11), _LEGEND_COLUMNS)
    return out


def _checked_indicators(
    x: np.ndarray, J: Any, thresholds: Any, names: Any
) -> tuple[list[str], np.ndarray, np.ndarray]:
    """The K legend names, the (M, K) values in [0, 1] and the (K,) thresholds, validated."""
    if isinstance(names, str) or not isinstance(names, Sequence | np.ndarray) or not len(names):
        raise InputError(
            f"expected a non-empty sequence of strings, found {names!r}", where="names"
        )
    k = len(names)
    labels = _names("names", names, k)
    J = _rows("J", J, x.size, k)
    if np.ndim(thresholds) == 0:
        th = np.full(k, _scalar("thresholds", thresholds))
    else:
        th = _float_array("thresholds", thresholds, 1, allow_nan=False)
    if th.shape != (k,):
        raise InputError(f"expected {k} thresholds, found shape {th.shape}", where="thresholds")
    vals = J[~np.isnan(J)]
    if vals.size and (vals.min() < -_INDICATOR_TOL or vals.max() > 1.0 + _INDICATOR_TOL):
        raise InputError(
            f"expected values in [0, 1], found [{vals.min():.6g}, {vals.max():.6g}]", where="J"
        )
    return labels, J, th

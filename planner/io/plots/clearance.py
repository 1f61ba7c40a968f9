"""Minimum clearance between the robot and its surroundings against time, with the margin."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from planner.io.plots.common import (
    _M_TO_MM,
    PathLike,
    _abscissa,
    _figure,
    _fmt,
    _labels,
    _legend_outside,
    _names,
    _out_path,
    _scalar,
    _series,
    _shade_spans,
    _shared_doc,
    _spans,
)


@_shared_doc
def plot_clearance(
    path: PathLike,
    t: np.ndarray,
    clearance: np.ndarray,
    margin: float,
    *,
    spans: Sequence[tuple[float, float]] | None = None,
    closest_pair: Sequence[str] | None = None,
    title: str = "Minimum clearance between the robot and its surroundings",
) -> Path:
    """Minimum clearance between the robot and its surroundings against time, with the margin.

    Parameters
    ----------
    {path}
    {t}
    clearance
        (M,) minimum distance [m] (negative = penetration); NaN = gap.
    margin
        Required safety margin [m], dashed; the samples below it are shaded red.
    spans
        Optional (t_start, t_end) [s] stroke intervals, shaded as spraying; the rest are moves.
    closest_pair
        Optional names of the two bodies closest over the whole run (e.g. a link capsule and a
        booth box), named in the legend at the minimum, which is marked.
    title
        Figure title.

    {returns}
    """
    out = _out_path(path)
    t = _abscissa("t", t)
    c = _series("clearance", clearance, t.size) * _M_TO_MM
    m = _scalar("margin", margin) * _M_TO_MM
    sp = _spans(spans)
    pair = None if closest_pair is None else " - ".join(_names("closest_pair", closest_pair, 2))
    finite = ~np.isnan(c)
    at = int(np.flatnonzero(finite)[np.argmin(c[finite])]) if finite.any() else None

    # 0.55 in above the axes for the title, 0.95 in below for the axis label and the legend
    with _figure(out, str(title), bottom_in=1.05) as (_, ax):
        shading = _shade_spans([ax], sp)
        ax.plot(t, c, color="tab:blue", lw=1.3, label="minimum clearance over all body pairs")
        ax.axhline(m, color="tab:red", ls="--", lw=1.0, label=f"required margin {m:.3g} mm")
        below = np.nan_to_num(c, nan=np.inf) < m
        if below.any():
            ax.fill_between(t, c, m, where=below, color="tab:red", alpha=0.25, label="below margin")
        if at is not None:
            ax.plot(
                t[at],
                c[at],
                "v",
                color="k",
                ms=7,
                label=f"closest: {_fmt(float(c[at]), 'mm')} at {t[at]:.2f} s"
                + (f" ({pair})" if pair else ""),
            )
        _labels(ax, "time [s]", "clearance [mm]")
        handles, _ = ax.get_legend_handles_labels()
        _legend_outside(ax, handles + shading, "upper center", (0.5, -0.13), 3)
    return out

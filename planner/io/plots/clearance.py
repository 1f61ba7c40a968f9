"""Minimum clearance between the robot and its surroundings against time, with the margin."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from planner.io.plots.common import (
    _M_TO_MM,
    PathLike,
    _abscissa,
    _figure,
    _fmt,
    _labels,
    _legend,
    _out_path,
    _scalar,
    _series,
    _shared_doc,
)


@_shared_doc
def plot_clearance(path: PathLike, t: np.ndarray, clearance: np.ndarray, margin: float) -> Path:
    """Minimum clearance between the robot and its surroundings against time, with the margin.

    Parameters
    ----------
    {path}
    {t}
    clearance
        (M,) minimum distance [m] (negative = penetration); NaN = gap.
    margin
        Required safety margin [m], dashed; the samples below it are shaded red.

    {returns}
    """
    out = _out_path(path)
    t = _abscissa("t", t)
    c = _series("clearance", clearance, t.size) * _M_TO_MM
    m = _scalar("margin", margin) * _M_TO_MM
    finite = c[~np.isnan(c)]
    cmin = float(finite.min()) if finite.size else float("nan")

    with _figure(out, "Minimum clearance") as (_, ax):
        ax.plot(t, c, color="tab:blue", lw=1.3, label=f"minimum clearance (min {_fmt(cmin, 'mm')})")
        ax.axhline(m, color="tab:red", ls="--", lw=1.0, label=f"margin {m:.3g} mm")
        below = np.nan_to_num(c, nan=np.inf) < m
        if below.any():
            ax.fill_between(t, c, m, where=below, color="tab:red", alpha=0.25, label="below margin")
        _labels(ax, "time [s]", "clearance [mm]")
        _legend(ax)
    return out

"""TCP speed against time with the commanded speed."""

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
    _nanmax_abs,
    _out_path,
    _scalar,
    _series,
    _shade_spans,
    _shared_doc,
    _spans,
)


@_shared_doc
def plot_speed(
    path: PathLike,
    t: np.ndarray,
    speed: np.ndarray,
    commanded: float | np.ndarray,
    spans: Sequence[tuple[float, float]] | None = None,
    title: str = "TCP speed against time",
) -> Path:
    """TCP speed against time with the commanded speed dashed.

    Parameters
    ----------
    {path}
    {t}
    speed
        (M,) TCP speed [m/s]; NaN = gap.
    commanded
        Commanded speed [m/s], a scalar or (M,) array (NaN = no command, e.g. during moves).
    spans
        Optional (t_start, t_end) [s] stroke intervals, shaded as spraying and numbered.
    title
        Figure title.

    {returns}
    """
    out = _out_path(path)
    t = _abscissa("t", t)
    v = _series("speed", speed, t.size)
    if np.ndim(commanded) == 0:
        cmd = np.full(t.size, _scalar("commanded", commanded))
    else:
        cmd = _series("commanded", commanded, t.size)
    sp = _spans(spans)

    # 1.05 in below the axes for the time label and the legend, where it hides no curve
    with _figure(out, str(title), bottom_in=1.05) as (_, ax):
        shading = _shade_spans([ax], sp)
        ax.plot(
            t,
            v * _M_TO_MM,
            color="tab:blue",
            lw=1.3,
            label=f"TCP speed (max {_fmt(_nanmax_abs(v) * _M_TO_MM, 'mm/s')})",
        )
        ax.plot(t, cmd * _M_TO_MM, color="k", ls="--", lw=1.0, label="commanded spray speed")
        _labels(ax, "time [s]", "TCP speed [mm/s]")
        handles, _ = ax.get_legend_handles_labels()
        _legend_outside(ax, handles + shading, "upper center", (0.5, -0.13), 4)
    return out

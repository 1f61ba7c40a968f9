"""TCP speed against time with the commanded speed."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from planner.io.plots.common import (
    _M_TO_MM,
    _WIDTH_IN,
    PathLike,
    _abscissa,
    _fmt,
    _nanmax_abs,
    _out_path,
    _save,
    _scalar,
    _series,
    _shade_spans,
    _span_handles,
    _spans,
    plt,
)


def plot_speed(
    path: PathLike,
    t: np.ndarray,
    speed: np.ndarray,
    commanded: float | np.ndarray,
    spans: Sequence[tuple[float, float]] | None = None,
) -> Path:
    """TCP speed against time with the commanded speed dashed.

    Parameters
    ----------
    path
        Output PNG file.
    t
        (M,) time [s].
    speed
        (M,) TCP speed [m/s]; NaN = gap.
    commanded
        Commanded speed [m/s], a scalar or (M,) array (NaN = no command, e.g. during moves).
    spans
        Optional (t_start, t_end) [s] stroke intervals, shaded as spraying.

    Returns
    -------
    Path
        The written file.
    """
    out = _out_path(path)
    t = _abscissa("t", t)
    v = _series("speed", speed, t.size)
    if np.ndim(commanded) == 0:
        cmd = np.full(t.size, _scalar("commanded", commanded))
    else:
        cmd = _series("commanded", commanded, t.size)
    sp = _spans(spans)

    fig, ax = plt.subplots(figsize=(_WIDTH_IN, 4.5))
    try:
        _shade_spans(ax, sp)
        ax.plot(
            t,
            v * _M_TO_MM,
            color="tab:blue",
            lw=1.3,
            label=f"TCP speed (max {_fmt(_nanmax_abs(v) * _M_TO_MM, 'mm/s')})",
        )
        ax.plot(t, cmd * _M_TO_MM, color="k", ls="--", lw=1.0, label="commanded speed")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("TCP speed [mm/s]")
        ax.set_title("TCP speed")
        ax.grid(True, alpha=0.3)
        handles, _ = ax.get_legend_handles_labels()
        ax.legend(handles=handles + _span_handles(sp), loc="upper right", fontsize=8)
        fig.tight_layout()
    except BaseException:
        plt.close(fig)
        raise
    return _save(fig, out)

"""Tracking errors of a simulated run: the TCP per world axis, and every joint, strokes marked."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from planner.io.plots.common import (
    _M_TO_MM,
    PathLike,
    _abscissa,
    _apply_scale,
    _figure,
    _fmt,
    _joint_axes,
    _labels,
    _legend_outside,
    _nanmax_abs,
    _out_path,
    _rows,
    _scalar,
    _shade_spans,
    _shared_doc,
    _spans,
)

# assumption: 1.05 in below the TCP error axes for the time label and a two-row legend (as the
# clearance plot), so the legend hides no curve.
_BOTTOM_LEGEND_IN = 1.05
# assumption: 1.0 in above the first joint subplot: the title, one row of legend (its bottom
# 0.6 in below the top) and the first subplot's error figure above its corner.
_TOP_IN = 1.0
_LEGEND_BOTTOM_IN = 0.6


def _span_mask(t: np.ndarray, spans: np.ndarray) -> np.ndarray:
    """(M,) True at the samples inside any stroke interval (ends included)."""
    on = np.zeros(t.size, dtype=bool)
    for t0, t1 in spans:
        on |= (t >= t0) & (t <= t1)
    return on


def _max_label(e: np.ndarray, on: np.ndarray | None, unit: str) -> str:
    """``"max |e| = 0.19 mm"``, with the strokes' own figure when strokes are given."""
    whole = f"max |e| = {_fmt(_nanmax_abs(e), unit)}"
    if on is None:
        return whole
    return f"{whole}, on strokes {_fmt(_nanmax_abs(np.where(on, e, np.nan)), unit)}"


@_shared_doc
def plot_tracking_error(
    path: PathLike,
    t: np.ndarray,
    err_xyz: np.ndarray,
    title: str = "TCP tracking error",
    *,
    spans: Sequence[tuple[float, float]] | None = None,
    tolerance: float | None = None,
) -> Path:
    """TCP position tracking error per world axis against time (as seed 000 Fig. 12).

    Parameters
    ----------
    {path}
    {t}
    err_xyz
        (M, 3) error (actual - reference) along world x, y, z [m]; shown in mm, the largest |error|
        per axis in the legend (with ``spans`` also the largest on the strokes); NaN = gap.
    title
        Figure title.
    spans
        Optional (t_start, t_end) [s] stroke intervals, shaded as spraying and numbered; the
        rest are moves (gun off).
    tolerance
        Optional tolerance [m] on the strokes' per-axis error (the verification's), drawn as
        dotted lines at +- it.

    {returns}
    """
    out = _out_path(path)
    t = _abscissa("t", t)
    e = _rows("err_xyz", err_xyz, t.size, 3) * _M_TO_MM
    sp = _spans(spans)
    on = _span_mask(t, sp) if sp.shape[0] else None
    tol = None if tolerance is None else _scalar("tolerance", tolerance) * _M_TO_MM

    with _figure(out, str(title), bottom_in=_BOTTOM_LEGEND_IN) as (_, ax):
        shading = _shade_spans([ax], sp)
        for i, (axis, c) in enumerate(zip("xyz", ("tab:red", "tab:green", "tab:blue"))):
            ax.plot(t, e[:, i], color=c, lw=1.2, label=f"{axis} ({_max_label(e[:, i], on, 'mm')})")
        ax.axhline(0.0, color="k", lw=0.6)
        if tol is not None:
            for y in (tol, -tol):
                ax.axhline(
                    y,
                    color="0.2",
                    ls=":",
                    lw=1.0,
                    label=f"tolerance +-{tol:.3g} mm (on strokes)" if y > 0 else None,
                )
        _labels(ax, "time [s]", "tracking error [mm]")
        handles, _ = ax.get_legend_handles_labels()
        _legend_outside(ax, handles + shading, "upper center", (0.5, -0.13), 3)
    return out


@_shared_doc
def plot_joint_errors(
    path: PathLike,
    t: np.ndarray,
    err: np.ndarray,
    names: Sequence[str],
    revolute: np.ndarray,
    *,
    spans: Sequence[tuple[float, float]] | None = None,
    title: str = "Joint tracking error (simulated - reference)",
) -> Path:
    """Per-joint tracking error against time, one subplot per joint, strokes shaded.

    Parameters
    ----------
    {path}
    {t}
    err
        (M, n) joint error (actual - reference) [rad or m], in the joint values the user sees (the
        controller's convention); NaN = gap.
    names
        n joint names.
    revolute
        (n,) True for revolute joints (deg), False for prismatic ones (mm).
    spans
        Optional (t_start, t_end) [s] stroke intervals, shaded as spraying and numbered.
    title
        Figure title.

    {returns}
    """
    from matplotlib.lines import Line2D

    out = _out_path(path)
    t = _abscissa("t", t)
    e = _rows("err", err, t.size, None)
    n = e.shape[1]
    labels, units, scales = _joint_axes(names, revolute, n)
    sp = _spans(spans)
    on = _span_mask(t, sp) if sp.shape[0] else None

    with _figure(out, str(title), rows=n, top_in=_TOP_IN) as (fig, axes):
        shading = _shade_spans(axes, sp)
        for j, ax in enumerate(axes):
            ej = _apply_scale(e[:, j], scales[j])
            ax.plot(t, ej, color="tab:purple", lw=1.1)
            ax.axhline(0.0, color="k", lw=0.6)
            _labels(ax, None, f"{labels[j]} error [{units[j]}]")
            # the figure above the axes' top right corner, in the gap between subplots: no
            # legend box over the curve
            ax.text(
                1.0,
                1.01,
                _max_label(ej, on, units[j]),
                transform=ax.transAxes,
                ha="right",
                va="bottom",
                fontsize=8,
            )
        handles = [Line2D([], [], color="tab:purple", lw=1.1, label="joint error")]
        bottom = 1.0 - _LEGEND_BOTTOM_IN / fig.get_figheight()
        _legend_outside(fig, handles + shading, "lower center", (0.5, bottom), 3)
    return out

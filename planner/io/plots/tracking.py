"""Tracking errors of a simulated run: the TCP per world axis, and every joint."""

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
    _legend,
    _nanmax_abs,
    _out_path,
    _rows,
    _shared_doc,
)


@_shared_doc
def plot_tracking_error(
    path: PathLike, t: np.ndarray, err_xyz: np.ndarray, title: str = "TCP tracking error"
) -> Path:
    """TCP position tracking error per world axis against time (as seed 000 Fig. 12).

    Parameters
    ----------
    {path}
    {t}
    err_xyz
        (M, 3) error (actual - reference) along world x, y, z [m]; shown in mm, the largest |error|
        per axis in the legend; NaN = gap.
    title
        Figure title.

    {returns}
    """
    out = _out_path(path)
    t = _abscissa("t", t)
    e = _rows("err_xyz", err_xyz, t.size, 3) * _M_TO_MM

    with _figure(out, str(title)) as (_, ax):
        for i, (axis, c) in enumerate(zip("xyz", ("tab:red", "tab:green", "tab:blue"))):
            ax.plot(
                t,
                e[:, i],
                color=c,
                lw=1.2,
                label=f"{axis} (max |e| = {_fmt(_nanmax_abs(e[:, i]), 'mm')})",
            )
        ax.axhline(0.0, color="k", lw=0.6)
        _labels(ax, "time [s]", "tracking error [mm]")
        _legend(ax)
    return out


@_shared_doc
def plot_joint_errors(
    path: PathLike, t: np.ndarray, err: np.ndarray, names: Sequence[str], revolute: np.ndarray
) -> Path:
    """Per-joint tracking error against time, one subplot per joint.

    Parameters
    ----------
    {path}
    {t}
    err
        (M, n) joint error (actual - reference) [rad or m]; NaN = gap.
    names
        n joint names.
    revolute
        (n,) True for revolute joints (deg), False for prismatic ones (mm).

    {returns}
    """
    out = _out_path(path)
    t = _abscissa("t", t)
    e = _rows("err", err, t.size, None)
    n = e.shape[1]
    labels, units, scales = _joint_axes(names, revolute, n)

    with _figure(out, "Joint tracking error", rows=n) as (_, axes):
        for j, ax in enumerate(axes):
            ej = _apply_scale(e[:, j], scales[j])
            ax.plot(
                t,
                ej,
                color="tab:purple",
                lw=1.1,
                label=f"max |e| = {_fmt(_nanmax_abs(ej), units[j])}",
            )
            ax.axhline(0.0, color="k", lw=0.6)
            _labels(ax, None, f"{labels[j]} error [{units[j]}]")
            _legend(ax)
    return out

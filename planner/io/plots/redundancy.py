"""The redundancy parameter (arm angle or rail position) along the path, per method."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from planner.io.plots.common import (
    _M_TO_MM,
    InputError,
    PathLike,
    _apply_scale,
    _figure,
    _label_scale,
    _labels,
    _legend_outside,
    _mark_strokes,
    _names,
    _out_path,
    _scalar,
    _series,
    _shared_doc,
    _stroke_starts,
    _x_axis,
)
from robots.transforms import wrap_angle


@_shared_doc
def plot_redundancy(
    path: PathLike,
    x: np.ndarray,
    r: np.ndarray | Sequence[np.ndarray],
    kind: str,
    lower: float | None = None,
    upper: float | None = None,
    labels: Sequence[str] | None = None,
    xlabel: str = "path length [mm]",
    *,
    stroke_starts: Sequence[float] | np.ndarray | None = None,
    title_prefix: str = "",
) -> Path:
    """The redundancy parameter along the path, for one or several methods, with its range.

    Parameters
    ----------
    {path}
    x
        (M,) abscissa in SI units, converted as in :func:`plot_indicators` from the unit in
        ``xlabel`` (default path length, m shown in mm).
    r
        (M,) array or a list of (M,) arrays (one per method): arm angle [rad] (``kind`` =
        "arm_angle", shown in deg) or rail position [m] (``kind`` = "rail", shown in mm); NaN = gap.
    kind
        "arm_angle" or "rail".
    lower, upper
        Optional limits of the parameter [rad or m], dashed.  The arm angle is shown wrapped to
        (-180, 180] deg (its line broken where it wraps) and a bound at that window's edge
        (+-pi: the period, no limit) is not drawn.
    labels
        Method names, one per array of ``r`` (legend entries; default "method 1", ...; no legend
        entry for a single unnamed array).  Name them: a plan passes its method (qp, relay or
        fixed).
    xlabel
        Label of the abscissa with its unit in brackets.
    stroke_starts
        Optional abscissa values (SI, as ``x``) where the strokes start: dotted lines between
        strokes, numbered S1, S2, ... at the top.
    title_prefix
        Text before the title (e.g. the robot and method).

    {returns}
    """
    out = _out_path(path)
    if kind not in ("arm_angle", "rail"):
        raise InputError(f"expected 'arm_angle' or 'rail', found {kind!r}", where="kind")
    x, xs = _x_axis("x", x, xlabel)
    series = _checked_series(r, x.size)
    names = (
        _names("labels", labels, len(series))
        if labels is not None
        else [f"method {i + 1}" for i in range(len(series))]
    )
    bounds = _checked_bounds(lower, upper)
    starts = _apply_scale(_stroke_starts(stroke_starts), _label_scale(str(xlabel)))
    if kind == "arm_angle":
        scale, ylabel = None, "arm angle [deg]"
        ttl = "arm angle along the path (wrapped to (-180, 180] deg)"
        bounds = [None if b is None or abs(b) >= np.pi else float(wrap_angle(b)) for b in bounds]
    else:
        scale, ylabel, ttl = _M_TO_MM, "rail position [mm]", "rail position along the path"
    ttl = str(title_prefix) + ttl if title_prefix else ttl[0].upper() + ttl[1:]

    # 1.05 in below the axes for the path-length label and the legend
    with _figure(out, ttl, bottom_in=1.05) as (_, ax):
        for s, nm in zip(series, names):
            if kind == "arm_angle":
                ax.plot(*_wrapped_deg(xs, s), lw=1.4, label=nm)
            else:
                ax.plot(xs, _apply_scale(s, scale), lw=1.4, label=nm)
        if kind == "arm_angle":
            ax.set_ylim(-180.0, 180.0)
        shown = [float(_apply_scale(np.asarray(b), scale)) for b in bounds if b is not None]
        unit = "deg" if kind == "arm_angle" else "mm"
        for i, y in enumerate(shown):  # one legend entry for the range, its values named
            label = f"limits {', '.join(f'{v:.4g}' for v in shown)} {unit}" if i == 0 else None
            ax.axhline(y, color="tab:red", ls="--", lw=1.0, label=label)
        extra = _mark_strokes(ax, starts)
        _labels(ax, str(xlabel), ylabel)
        if len(series) > 1 or labels is not None or shown or extra:
            # below the axes, where it hides neither the curve nor a limit line
            handles, _ = ax.get_legend_handles_labels()
            _legend_outside(ax, handles + extra, "upper center", (0.5, -0.13), 4)
    return out


def _wrapped_deg(xs: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """An arm angle series (rad) as shown: deg in (-180, 180], a NaN break where it wraps."""
    y = np.degrees(wrap_angle(r))
    with np.errstate(invalid="ignore"):
        jump = np.flatnonzero(np.abs(np.diff(y)) > 180.0) + 1
    return np.insert(np.asarray(xs, float), jump, np.nan), np.insert(y, jump, np.nan)


def _checked_series(r: Any, m: int) -> list[np.ndarray]:
    """The (m,) series of every method (one array, or a flat list of numbers, is one method)."""
    # One array (or a flat list of numbers) is one method; a list of arrays is several.
    if isinstance(r, np.ndarray) or (
        isinstance(r, Sequence) and len(r) > 0 and all(np.ndim(ri) == 0 for ri in r)
    ):
        return [_series("r", r, m)]
    if isinstance(r, Sequence) and len(r) > 0:
        return [_series(f"r[{i}]", ri, m) for i, ri in enumerate(r)]
    raise InputError(
        f"expected an ({m},) array or a non-empty list of them, found {type(r).__name__}",
        where="r",
    )


def _checked_bounds(lower: Any, upper: Any) -> list[float | None]:
    """The optional range [lower, upper] of the parameter, lower <= upper."""
    bounds = [
        None if b is None else _scalar(nm, b) for nm, b in (("lower", lower), ("upper", upper))
    ]
    if bounds[0] is not None and bounds[1] is not None and bounds[0] > bounds[1]:
        raise InputError(f"expected lower <= upper, found {bounds[0]} > {bounds[1]}", where="lower")
    return bounds

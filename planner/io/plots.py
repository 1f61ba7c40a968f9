"""PNG plots for the spray-cell engineer: joints, indicators, speed, 3-D path, errors, clearance.

Every function takes plain numpy arrays in SI units (m, rad, s, m/s), converts them for display
(mm, deg, mm/s; revolute joints in deg, prismatic joints and the rail in mm), writes one PNG
atomically (a temporary file in the target directory, then :func:`os.replace`, so a reader never
sees a half-written image) and returns the written path.  Every figure is closed after saving, also
when saving fails, so long batch runs do not leak figures.

NaN samples are allowed in the plotted data (not in the abscissa, limits or thresholds): matplotlib
breaks the line there, which shows a gap (e.g. samples where the inverse kinematics failed).
Infinite values and wrong shapes raise :class:`robots.errors.InputError`.

The module selects matplotlib's non-interactive Agg backend on import so that it works on a
headless machine (batch runs, CI).
"""

from __future__ import annotations

import os
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

# Agg before pyplot: pyplot picks its backend on first import, and there is no display here.
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

from planner.io.trajio import atomic_write  # noqa: E402
from robots.errors import InputError  # noqa: E402

__all__ = [
    "plot_joints",
    "plot_indicators",
    "plot_speed",
    "plot_path_3d",
    "plot_tracking_error",
    "plot_joint_errors",
    "plot_redundancy",
    "plot_clearance",
]

PathLike = str | os.PathLike

# assumption: 100 dpi with the figure sizes below gives images of roughly 1000 px width, readable
# on a screen and in a report without being large files.
_DPI = 100
# assumption: figure width in inches (1000 px at _DPI).
_WIDTH_IN = 10.0
# assumption: height of one joint subplot in inches (170 px; 7 joints give a 1300 px tall image).
_ROW_IN = 1.7
# assumption: light green, 12 % opaque, for spraying strokes: visible but does not hide the curves.
_SPAN_COLOR = "tab:green"
_SPAN_ALPHA = 0.12
# assumption: a stroke of the 3-D plot gets its own legend entry only up to this many strokes;
# more entries would cover the plot.
_MAX_STROKE_LEGEND = 12
# assumption: indicator values may exceed [0, 1] by this much through round-off.
_INDICATOR_TOL = 1e-6

_M_TO_MM = 1e3


# --------------------------------------------------------------------------------------------------
# validation helpers
# --------------------------------------------------------------------------------------------------


def _float_array(name: str, value: Any, ndim: int, allow_nan: bool) -> np.ndarray:
    """``value`` as a float array of ``ndim`` dimensions; NaN allowed only if ``allow_nan``."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(
            f"expected a numeric array, found {type(value).__name__} ({exc})", where=name
        ) from None
    if arr.ndim != ndim:
        raise InputError(f"expected a {ndim}-D array, found shape {arr.shape}", where=name)
    if allow_nan:
        if np.isinf(arr).any():
            raise InputError(
                "expected finite values or NaN (gaps), found an infinite value", where=name
            )
    elif not np.isfinite(arr).all():
        raise InputError("expected finite values, found NaN or infinity", where=name)
    return arr


def _abscissa(name: str, value: Any) -> np.ndarray:
    """Finite 1-D abscissa (time or path length) with at least one sample."""
    arr = _float_array(name, value, 1, allow_nan=False)
    if arr.size == 0:
        raise InputError("expected at least one sample, found an empty array", where=name)
    return arr


def _rows(name: str, value: Any, m: int, cols: int | None) -> np.ndarray:
    """(m, cols) data array (NaN allowed); ``cols`` None accepts any column count >= 1."""
    arr = _float_array(name, value, 2, allow_nan=True)
    if arr.shape[0] != m or (cols is not None and arr.shape[1] != cols) or arr.shape[1] < 1:
        want = f"({m}, {cols if cols is not None else 'n'})"
        raise InputError(f"expected shape {want}, found {arr.shape}", where=name)
    return arr


def _series(name: str, value: Any, m: int) -> np.ndarray:
    """(m,) data array (NaN allowed)."""
    arr = _float_array(name, value, 1, allow_nan=True)
    if arr.shape != (m,):
        raise InputError(f"expected shape ({m},), found {arr.shape}", where=name)
    return arr


def _names(name: str, value: Any, n: int) -> list[str]:
    """A sequence of ``n`` strings (a single string is rejected: it is a sequence of characters)."""
    if isinstance(value, str) or not isinstance(value, Sequence | np.ndarray):
        raise InputError(
            f"expected a sequence of {n} strings, found {type(value).__name__}", where=name
        )
    out = [str(v) for v in value]
    if len(out) != n:
        raise InputError(f"expected {n} names, found {len(out)}", where=name)
    return out


def _revolute(value: Any, n: int) -> np.ndarray:
    arr = np.asarray(value)
    if arr.shape != (n,) or not (arr.dtype == bool or np.issubdtype(arr.dtype, np.integer)):
        raise InputError(
            f"expected {n} booleans, found shape {arr.shape} dtype {arr.dtype}", where="revolute"
        )
    return arr.astype(bool)


def _limits(name: str, value: Any, n: int) -> np.ndarray:
    """(n,) joint limits; +-inf means 'no limit' (continuous joint) and is not drawn."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(
            f"expected {n} numbers, found {type(value).__name__}", where=name
        ) from None
    if arr.shape != (n,):
        raise InputError(f"expected shape ({n},), found {arr.shape}", where=name)
    if np.isnan(arr).any():
        raise InputError("expected finite limits (or +-inf for none), found NaN", where=name)
    return arr


def _points(name: str, value: Any) -> np.ndarray:
    """(N, 3) points [m] with N >= 1 (NaN rows allowed as gaps)."""
    arr = _float_array(name, value, 2, allow_nan=True)
    if arr.shape[1] != 3 or arr.shape[0] < 1:
        raise InputError(f"expected shape (N, 3) with N >= 1, found {arr.shape}", where=name)
    return arr


def _spans(value: Any) -> np.ndarray:
    """(S, 2) finite stroke intervals [s] with start <= end; None gives no interval."""
    if value is None:
        return np.zeros((0, 2))
    try:
        arr = np.asarray(list(value), dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(
            f"expected a list of (t_start, t_end) pairs, found {exc}", where="spans"
        ) from None
    if arr.size == 0:
        return np.zeros((0, 2))
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise InputError(f"expected (t_start, t_end) pairs, found shape {arr.shape}", where="spans")
    if not np.isfinite(arr).all():
        raise InputError("expected finite times, found NaN or infinity", where="spans")
    bad = np.flatnonzero(arr[:, 1] < arr[:, 0])
    if bad.size:
        raise InputError(
            f"expected t_start <= t_end, found {tuple(arr[bad[0]])} at index {bad[0]}",
            where="spans",
        )
    return arr


def _scalar(name: str, value: Any) -> float:
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise InputError(f"expected a number, found {value!r}", where=name) from None
    if not np.isfinite(out):
        raise InputError(f"expected a finite number, found {out}", where=name)
    return out


def _out_path(path: PathLike) -> Path:
    """Target file: its directory must exist (the temporary file is created there)."""
    try:
        out = Path(os.fspath(path))
    except TypeError:
        raise InputError(
            f"expected a file path, found {type(path).__name__}", where="path"
        ) from None
    if out.is_dir():
        raise InputError(f"expected a file path, found the directory {out}", where="path")
    if not out.parent.is_dir():
        raise InputError(
            f"expected an existing directory, found none at {out.parent}", where="path"
        )
    return out


_UNIT_RE = re.compile(r"\[([^\]]*)\]\s*$")


def _label_scale(label: str) -> float | None:
    """Factor from SI to the unit in the label's final brackets: [mm] 1e3 (from m), [deg] None
    (radians to degrees), [mm/s] 1e3; anything else (s, -, ...) is shown as given (1.0)."""
    match = _UNIT_RE.search(label)
    unit = match.group(1).strip() if match else ""
    if unit in ("mm", "mm/s"):
        return _M_TO_MM
    if unit == "deg":
        return None
    return 1.0


def _apply_scale(x: np.ndarray, scale: float | None) -> np.ndarray:
    return np.degrees(x) if scale is None else x * scale


# --------------------------------------------------------------------------------------------------
# drawing helpers
# --------------------------------------------------------------------------------------------------


def _save(fig: Any, out: Path) -> Path:
    """Write ``fig`` to ``out`` atomically and close it (also on failure)."""
    try:
        return atomic_write(out, lambda fh: fig.savefig(fh, format="png", dpi=_DPI))
    finally:
        plt.close(fig)


def _shade_spans(ax: Any, spans: np.ndarray) -> None:
    for t0, t1 in spans:
        ax.axvspan(t0, t1, color=_SPAN_COLOR, alpha=_SPAN_ALPHA, lw=0, zorder=0)


def _span_handles(spans: np.ndarray) -> list[Patch]:
    """Legend entries explaining the shading (only when there is shading)."""
    if spans.shape[0] == 0:
        return []
    return [
        Patch(facecolor=_SPAN_COLOR, alpha=_SPAN_ALPHA * 2.5, label="stroke (spraying)"),
        Patch(facecolor="white", edgecolor="0.6", label="move (no spray)"),
    ]


def _nanmax_abs(a: np.ndarray) -> float:
    """Largest |a| ignoring NaN; NaN if every sample is NaN."""
    finite = np.abs(a[~np.isnan(a)])
    return float(finite.max()) if finite.size else float("nan")


def _fmt(v: float, unit: str) -> str:
    return "n/a" if np.isnan(v) else f"{v:.3g} {unit}"


def _joint_units(revolute: np.ndarray) -> tuple[list[str], list[float | None]]:
    units = ["deg" if r else "mm" for r in revolute]
    scales: list[float | None] = [None if r else _M_TO_MM for r in revolute]
    return units, scales


# --------------------------------------------------------------------------------------------------
# public plots
# --------------------------------------------------------------------------------------------------


def plot_joints(
    path: PathLike,
    t: np.ndarray,
    q: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    names: Sequence[str],
    revolute: np.ndarray,
    spans: Sequence[tuple[float, float]] | None = None,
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
        Optional list of (t_start, t_end) [s] stroke intervals, shaded as spraying; the unshaded
        rest are moves.

    Returns
    -------
    Path
        The written file.
    """
    out = _out_path(path)
    t = _abscissa("t", t)
    q = _rows("q", q, t.size, None)
    n = q.shape[1]
    lo, hi = _limits("lower", lower, n), _limits("upper", upper, n)
    bad = np.flatnonzero(lo > hi)
    if bad.size:
        raise InputError(
            f"expected lower <= upper, found lower {lo[bad[0]]} > upper {hi[bad[0]]}"
            f" for joint {bad[0]}",
            where="lower",
        )
    labels = _names("names", names, n)
    units, scales = _joint_units(_revolute(revolute, n))
    sp = _spans(spans)

    fig, axes = plt.subplots(
        n, 1, sharex=True, squeeze=False, figsize=(_WIDTH_IN, _ROW_IN * n + 1.2)
    )
    try:
        for j, ax in enumerate(axes[:, 0]):
            _shade_spans(ax, sp)
            ax.plot(t, _apply_scale(q[:, j], scales[j]), color="tab:blue", lw=1.2, label="value")
            for lim in (lo[j], hi[j]):
                if np.isfinite(lim):
                    ax.axhline(
                        float(_apply_scale(np.asarray(lim), scales[j])),
                        color="tab:red",
                        ls="--",
                        lw=1.0,
                    )
            ax.set_ylabel(f"{labels[j]} [{units[j]}]")
            ax.grid(True, alpha=0.3)
        axes[-1, 0].set_xlabel("time [s]")
        handles = [
            Line2D([], [], color="tab:blue", lw=1.2, label="joint value"),
            Line2D([], [], color="tab:red", ls="--", lw=1.0, label="joint limits"),
        ]
        # Legend between title and first subplot: inside an axes it would hide the curve.
        top = 1.0 - 0.75 / (_ROW_IN * n + 1.2)  # 0.75 in for title and legend
        fig.legend(
            handles=handles + _span_handles(sp),
            loc="lower center",
            fontsize=8,
            ncol=4,
            bbox_to_anchor=(0.5, top),
            frameon=False,
        )
        fig.suptitle("Joint trajectories")
        fig.tight_layout(rect=(0.0, 0.0, 1.0, top))
    except BaseException:
        plt.close(fig)
        raise
    return _save(fig, out)


def plot_indicators(
    path: PathLike,
    x: np.ndarray,
    J: np.ndarray,
    thresholds: Sequence[float] | np.ndarray | float,
    xlabel: str = "path length [mm]",
    names: Sequence[str] = (
        "J1 joint limits",
        "J2 wrist near base axis",
        "J3 wrist singularity",
        "J4 workspace edge",
    ),
) -> Path:
    """Indicators of undesirable configurations (seed 002 Sec. 4) along the path.

    Parameters
    ----------
    path
        Output PNG file.
    x
        (M,) abscissa in SI units; the unit in the final brackets of ``xlabel`` selects the display
        conversion: ``[mm]`` from m, ``[deg]`` from rad, anything else (e.g. ``[s]``) as given.
    J
        (M, K) indicator values in [0, 1] (K = 4 for J1..J4); NaN = gap.
    thresholds
        (K,) thresholds (or one for all), dashed in the indicator's colour; seed 002 Sec. 6.2 uses
        0.8 for J1-J3 and 0.7 for J4.
    xlabel
        Label of the abscissa, with its unit in brackets.
    names
        K legend names.

    Returns
    -------
    Path
        The written file.
    """
    out = _out_path(path)
    x = _abscissa("x", x)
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
    xs = _apply_scale(x, _label_scale(str(xlabel)))

    fig, ax = plt.subplots(figsize=(_WIDTH_IN, 5.0))
    try:
        colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
        for i in range(k):
            c = colors[i % len(colors)]
            ax.plot(xs, J[:, i], color=c, lw=1.4, label=labels[i])
            ax.axhline(
                th[i], color=c, ls="--", lw=1.0, label=f"{labels[i].split()[0]} threshold {th[i]:g}"
            )
        ax.set_ylim(0.0, 1.05)
        ax.set_xlabel(str(xlabel))
        ax.set_ylabel("indicator value [-] (1 = undesirable)")
        ax.set_title("Indicators of undesirable configurations")
        ax.grid(True, alpha=0.3)
        # Below the axes: the region near 1 (undesirable) must stay visible.
        ax.legend(
            loc="upper center", bbox_to_anchor=(0.5, -0.13), fontsize=8, ncol=4, frameon=False
        )
        fig.tight_layout()
    except BaseException:
        plt.close(fig)
        raise
    return _save(fig, out)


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


def plot_path_3d(
    path: PathLike,
    strokes: Sequence[np.ndarray],
    arms: Sequence[np.ndarray] | None = None,
    title: str = "",
) -> Path:
    """Spray strokes in 3-D (mm, equal scale on the three axes), optionally with the arm.

    Parameters
    ----------
    path
        Output PNG file.
    strokes
        Non-empty list of (N_i, 3) TCP points [m, world frame]; one colour per stroke, the start
        marked with a circle and the end with a cross; NaN rows = gaps.
    arms
        Optional list of (K, 3) polylines [m] through the joint origins (the arm at a few
        samples), drawn in grey.
    title
        Figure title (default "Spray path").

    Returns
    -------
    Path
        The written file.
    """
    out = _out_path(path)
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
    lo, hi = mid - half, mid + half
    rng = hi - lo

    fig = plt.figure(figsize=(_WIDTH_IN, 8.0))
    try:
        ax = fig.add_subplot(projection="3d")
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
        ax.scatter([], [], [], color="0.5", marker="o", edgecolors="k", label="stroke start")
        ax.scatter([], [], [], color="0.5", marker="x", label="stroke end")
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_zlim(lo[2], hi[2])
        ax.set_box_aspect(tuple(rng / rng.max()))
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("y [mm]")
        ax.set_zlabel("z [mm]")
        ax.set_title(title or "Spray path")
        ax.legend(loc="upper left", fontsize=8)
        fig.tight_layout()
    except BaseException:
        plt.close(fig)
        raise
    return _save(fig, out)


def plot_tracking_error(
    path: PathLike, t: np.ndarray, err_xyz: np.ndarray, title: str = "TCP tracking error"
) -> Path:
    """TCP position tracking error per world axis against time (as seed 000 Fig. 12).

    Parameters
    ----------
    path
        Output PNG file.
    t
        (M,) time [s].
    err_xyz
        (M, 3) error (actual - reference) along world x, y, z [m]; shown in mm, the largest |error|
        per axis in the legend; NaN = gap.
    title
        Figure title.

    Returns
    -------
    Path
        The written file.
    """
    out = _out_path(path)
    t = _abscissa("t", t)
    e = _rows("err_xyz", err_xyz, t.size, 3) * _M_TO_MM

    fig, ax = plt.subplots(figsize=(_WIDTH_IN, 4.5))
    try:
        for i, (axis, c) in enumerate(zip("xyz", ("tab:red", "tab:green", "tab:blue"))):
            ax.plot(
                t,
                e[:, i],
                color=c,
                lw=1.2,
                label=f"{axis} (max |e| = {_fmt(_nanmax_abs(e[:, i]), 'mm')})",
            )
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_xlabel("time [s]")
        ax.set_ylabel("tracking error [mm]")
        ax.set_title(str(title))
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
        fig.tight_layout()
    except BaseException:
        plt.close(fig)
        raise
    return _save(fig, out)


def plot_joint_errors(
    path: PathLike, t: np.ndarray, err: np.ndarray, names: Sequence[str], revolute: np.ndarray
) -> Path:
    """Per-joint tracking error against time, one subplot per joint.

    Parameters
    ----------
    path
        Output PNG file.
    t
        (M,) time [s].
    err
        (M, n) joint error (actual - reference) [rad or m]; NaN = gap.
    names
        n joint names.
    revolute
        (n,) True for revolute joints (deg), False for prismatic ones (mm).

    Returns
    -------
    Path
        The written file.
    """
    out = _out_path(path)
    t = _abscissa("t", t)
    e = _rows("err", err, t.size, None)
    n = e.shape[1]
    labels = _names("names", names, n)
    units, scales = _joint_units(_revolute(revolute, n))

    fig, axes = plt.subplots(
        n, 1, sharex=True, squeeze=False, figsize=(_WIDTH_IN, _ROW_IN * n + 1.2)
    )
    try:
        for j, ax in enumerate(axes[:, 0]):
            ej = _apply_scale(e[:, j], scales[j])
            ax.plot(
                t,
                ej,
                color="tab:purple",
                lw=1.1,
                label=f"max |e| = {_fmt(_nanmax_abs(ej), units[j])}",
            )
            ax.axhline(0.0, color="k", lw=0.6)
            ax.set_ylabel(f"{labels[j]} error [{units[j]}]")
            ax.grid(True, alpha=0.3)
            ax.legend(loc="upper right", fontsize=8)
        axes[-1, 0].set_xlabel("time [s]")
        fig.suptitle("Joint tracking error")
        fig.tight_layout()
    except BaseException:
        plt.close(fig)
        raise
    return _save(fig, out)


def plot_redundancy(
    path: PathLike,
    x: np.ndarray,
    r: np.ndarray | Sequence[np.ndarray],
    kind: str,
    lower: float | None = None,
    upper: float | None = None,
    labels: Sequence[str] | None = None,
    xlabel: str = "path length [mm]",
) -> Path:
    """The redundancy parameter along the path, for one or several methods, with its range.

    Parameters
    ----------
    path
        Output PNG file.
    x
        (M,) abscissa in SI units, converted as in :func:`plot_indicators` from the unit in
        ``xlabel`` (default path length, m shown in mm).
    r
        (M,) array or a list of (M,) arrays (one per method): arm angle [rad] (``kind`` =
        "arm_angle", shown in deg) or rail position [m] (``kind`` = "rail", shown in mm); NaN = gap.
    kind
        "arm_angle" or "rail".
    lower, upper
        Optional range of the parameter [rad or m], dashed.
    labels
        Method names, one per array of ``r`` (default "method 1", ...; no legend entry for a
        single unnamed array).
    xlabel
        Label of the abscissa with its unit in brackets.

    Returns
    -------
    Path
        The written file.
    """
    out = _out_path(path)
    if kind not in ("arm_angle", "rail"):
        raise InputError(f"expected 'arm_angle' or 'rail', found {kind!r}", where="kind")
    x = _abscissa("x", x)
    # One array (or a flat list of numbers) is one method; a list of arrays is several.
    if isinstance(r, np.ndarray) or (
        isinstance(r, Sequence) and len(r) > 0 and all(np.ndim(ri) == 0 for ri in r)
    ):
        series = [_series("r", r, x.size)]
    elif isinstance(r, Sequence) and len(r) > 0:
        series = [_series(f"r[{i}]", ri, x.size) for i, ri in enumerate(r)]
    else:
        raise InputError(
            f"expected an ({x.size},) array or a non-empty list of them, found {type(r).__name__}",
            where="r",
        )
    names = (
        _names("labels", labels, len(series))
        if labels is not None
        else [f"method {i + 1}" for i in range(len(series))]
    )
    bounds = [
        None if b is None else _scalar(nm, b) for nm, b in (("lower", lower), ("upper", upper))
    ]
    if bounds[0] is not None and bounds[1] is not None and bounds[0] > bounds[1]:
        raise InputError(f"expected lower <= upper, found {bounds[0]} > {bounds[1]}", where="lower")
    if kind == "arm_angle":
        scale, ylabel, ttl = None, "arm angle [deg]", "Arm angle along the path"
    else:
        scale, ylabel, ttl = _M_TO_MM, "rail position [mm]", "Rail position along the path"
    xs = _apply_scale(x, _label_scale(str(xlabel)))

    fig, ax = plt.subplots(figsize=(_WIDTH_IN, 4.5))
    try:
        for s, nm in zip(series, names):
            ax.plot(xs, _apply_scale(s, scale), lw=1.4, label=nm)
        for b, nm in zip(bounds, ("lower limit", "upper limit")):
            if b is not None:
                ax.axhline(
                    float(_apply_scale(np.asarray(b), scale)),
                    color="tab:red",
                    ls="--",
                    lw=1.0,
                    label=nm,
                )
        ax.set_xlabel(str(xlabel))
        ax.set_ylabel(ylabel)
        ax.set_title(ttl)
        ax.grid(True, alpha=0.3)
        if len(series) > 1 or labels is not None or any(b is not None for b in bounds):
            ax.legend(loc="upper right", fontsize=8)
        fig.tight_layout()
    except BaseException:
        plt.close(fig)
        raise
    return _save(fig, out)


def plot_clearance(path: PathLike, t: np.ndarray, clearance: np.ndarray, margin: float) -> Path:
    """Minimum clearance between the robot and its surroundings against time, with the margin.

    Parameters
    ----------
    path
        Output PNG file.
    t
        (M,) time [s].
    clearance
        (M,) minimum distance [m] (negative = penetration); NaN = gap.
    margin
        Required safety margin [m], dashed; the samples below it are shaded red.

    Returns
    -------
    Path
        The written file.
    """
    out = _out_path(path)
    t = _abscissa("t", t)
    c = _series("clearance", clearance, t.size) * _M_TO_MM
    m = _scalar("margin", margin) * _M_TO_MM
    finite = c[~np.isnan(c)]
    cmin = float(finite.min()) if finite.size else float("nan")

    fig, ax = plt.subplots(figsize=(_WIDTH_IN, 4.5))
    try:
        ax.plot(t, c, color="tab:blue", lw=1.3, label=f"minimum clearance (min {_fmt(cmin, 'mm')})")
        ax.axhline(m, color="tab:red", ls="--", lw=1.0, label=f"margin {m:.3g} mm")
        below = np.nan_to_num(c, nan=np.inf) < m
        if below.any():
            ax.fill_between(t, c, m, where=below, color="tab:red", alpha=0.25, label="below margin")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("clearance [mm]")
        ax.set_title("Minimum clearance")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
        fig.tight_layout()
    except BaseException:
        plt.close(fig)
        raise
    return _save(fig, out)

"""The plots' shared helpers: input validation, unit conversion, figure set-up, saving, shading.

Every plot function validates its plain numpy inputs here (SI units; NaN allowed as gaps in the
plotted data, never in the abscissa, limits or thresholds; infinite values and wrong shapes raise
:class:`robots.errors.InputError`), converts them for display and draws inside :func:`_figure`,
which lays the figure out, saves it atomically through :func:`_save` and closes it also when
drawing or saving fails.  The parts of the docstrings that the plots share (the output file,
the time axis, what is returned) stand here once, in :data:`_DOC_PARTS`; :func:`_shared_doc`
puts them into each docstring.  The leading underscores mark the package's own helpers (not part
of ``planner.io.plots``'s public API).

Importing this module selects matplotlib's non-interactive Agg backend (a headless machine).
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import matplotlib

# Agg before pyplot: pyplot picks its backend on first import, and there is no display here.
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from planner.io.trajio import atomic_write  # noqa: E402
from robots.arrays import float_array  # noqa: E402
from robots.errors import InputError  # noqa: E402

PathLike = str | os.PathLike

# assumption: 100 dpi with the figure sizes below gives images of roughly 1000 px width, readable
# on a screen and in a report without being large files.
_DPI = 100
# assumption: zlib level 1 instead of PIL's default 6: encoding took a fifth of a plot's time;
# the plots' flat colours compress nearly as well at level 1 (files about 1.3x larger).
_PNG_OPTIONS = {"compress_level": 1}
# assumption: figure width in inches (1000 px at _DPI).
_WIDTH_IN = 10.0
# assumption: height of one joint subplot in inches (170 px; 7 joints give a 1300 px tall image).
_ROW_IN = 1.7
# assumption: height in inches of a figure with one axes (450 px).
_HEIGHT_IN = 4.5
# assumption: fixed margins in inches around the axes: room for the tick labels and the axis
# label on the left (0.9 in) and below (0.6 in), the title above (0.45 in), 0.25 in on the right;
# 0.3 in between stacked subplots (their shared axis carries no labels).
_LEFT_IN, _RIGHT_IN, _BOTTOM_IN, _TITLE_IN, _GAP_IN = 0.9, 0.25, 0.6, 0.45, 0.3
# assumption: light green, 12 % opaque, for spraying strokes: visible but does not hide the curves.
_SPAN_COLOR = "tab:green"
_SPAN_ALPHA = 0.12
# assumption: up to 30 stroke numbers fit along a 1000 px axis without overlapping much.
_MAX_STROKE_NUMBERS = 30

_M_TO_MM = 1e3

#: The docstring parts the plot functions share, by the line that stands for one of them in a
#: docstring.
_DOC_PARTS = {
    "{path}": "path\n    Output PNG file.",
    "{t}": "t\n    (M,) time [s].",
    "{returns}": "Returns\n-------\nPath\n    The written file.",
}


def _shared_doc(func: Callable[..., Path]) -> Callable[..., Path]:
    """``func`` with each line of its docstring that names a part of :data:`_DOC_PARTS` replaced by
    that part, indented as the line."""
    if func.__doc__ is None:  # python -OO drops docstrings
        return func
    lines = []
    for line in func.__doc__.split("\n"):
        part = _DOC_PARTS.get(line.strip())
        if part is None:
            lines.append(line)
        else:
            indent = line[: len(line) - len(line.lstrip())]
            lines += [indent + row for row in part.split("\n")]
    func.__doc__ = "\n".join(lines)
    return func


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
    arr = float_array(value, f"expected {n} numbers, found {{type}}", where=name)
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


def _x_axis(name: str, value: Any, xlabel: str) -> tuple[np.ndarray, np.ndarray]:
    """The abscissa validated (SI) and as shown: in the unit of ``xlabel``'s final brackets."""
    x = _abscissa(name, value)
    return x, _apply_scale(x, _label_scale(str(xlabel)))


def _joint_axes(
    names: Any, revolute: Any, n: int
) -> tuple[list[str], list[str], list[float | None]]:
    """The n joints' names, display units (deg revolute, mm prismatic) and scales from SI."""
    labels = _names("names", names, n)
    units, scales = _joint_units(_revolute(revolute, n))
    return labels, units, scales


# --------------------------------------------------------------------------------------------------
# drawing helpers
# --------------------------------------------------------------------------------------------------


def _save(fig: Any, out: Path) -> Path:
    """Write ``fig`` to ``out`` atomically and close it (also on failure)."""
    try:
        return atomic_write(
            out, lambda fh: fig.savefig(fh, format="png", dpi=_DPI, pil_kwargs=_PNG_OPTIONS)
        )
    finally:
        plt.close(fig)


def _column_height(rows: int) -> float:
    """Height [in] of a figure with a column of ``rows`` joint subplots (1.2 in for title, axis)."""
    return _ROW_IN * rows + 1.2


@contextmanager
def _figure(
    out: Path,
    title: str,
    *,
    height: float = _HEIGHT_IN,
    rows: int | None = None,
    projection: str | None = None,
    top_in: float = _TITLE_IN,
    bottom_in: float = _BOTTOM_IN,
) -> Iterator[tuple[Any, Any]]:
    """A new figure with its title, for the block to draw on; then saved to ``out``.

    ``rows`` None: one axes (2-D, or of ``projection``) of the given ``height``, titled ``title``;
    else a column of ``rows`` axes sharing the time axis (labelled on the lowest) under the
    figure's title ``title``.  The block gets ``(fig, ax)``, ``ax`` the one axes or the column's
    axes from the top.  The axes fill the figure but for fixed margins: ``top_in`` inches above
    (title, a legend there) and ``bottom_in`` below (axis label, a legend there); a fixed layout
    instead of ``tight_layout``, which measures every tick label and cost about half of a
    plot's time.  The figure is closed after saving, also when drawing or saving fails.
    """
    fig_h = height if rows is None else _column_height(rows)
    fig = plt.figure(figsize=(_WIDTH_IN, fig_h))
    try:
        if rows is None:
            ax = fig.add_subplot(projection=projection)
            ax.set_title(title)
        else:
            ax = fig.subplots(rows, 1, sharex=True, squeeze=False)[:, 0]
            ax[-1].set_xlabel("time [s]")
            # few time ticks (the axes share them): each tick on each row is a costly object
            ax[-1].xaxis.set_major_locator(MaxNLocator(nbins=5))
            fig.suptitle(title, y=1.0 - 0.1 / fig_h, va="top")
        if projection is None:
            fig.subplots_adjust(
                left=_LEFT_IN / _WIDTH_IN,
                right=1.0 - _RIGHT_IN / _WIDTH_IN,
                bottom=bottom_in / fig_h,
                top=1.0 - top_in / fig_h,
                hspace=_GAP_IN / _ROW_IN,
            )
        yield fig, ax
    except BaseException:
        plt.close(fig)
        raise
    _save(fig, out)


def _labels(ax: Any, xlabel: str | None, ylabel: str) -> None:
    """The axis labels (``xlabel`` None: a column's subplot, labelled on the lowest) and grid."""
    if xlabel is not None:
        ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)


def _legend(ax: Any, extra: Sequence[Any] = ()) -> None:
    """The legend of the axes' labelled curves, then ``extra`` entries, in the upper right."""
    handles, _ = ax.get_legend_handles_labels()
    ax.legend(handles=handles + list(extra), loc="upper right", fontsize=8)


def _legend_outside(
    owner: Any, handles: list[Any] | None, loc: str, anchor: tuple[float, float], ncol: int
) -> None:
    """A frameless legend of ``owner`` (an axes or the figure) anchored outside the data, where
    it hides no curve; ``handles`` None: the axes' labelled curves."""
    owner.legend(
        handles=handles, loc=loc, fontsize=8, ncol=ncol, bbox_to_anchor=anchor, frameon=False
    )


def _shade_spans(axes: Iterable[Any], spans: np.ndarray) -> list[Patch]:
    """Shade the stroke ``spans`` on every one of ``axes`` and, for up to
    :data:`_MAX_STROKE_NUMBERS` strokes, number them (S1, S2, ...) at the top of the first;
    the legend entries explaining the shading (none when there is no shading)."""
    axes = list(axes)
    for ax in axes:
        for t0, t1 in spans:
            ax.axvspan(t0, t1, color=_SPAN_COLOR, alpha=_SPAN_ALPHA, lw=0, zorder=0)
    if spans.shape[0] == 0:
        return []
    if axes and spans.shape[0] <= _MAX_STROKE_NUMBERS:
        for i, (t0, _) in enumerate(spans):
            _stroke_number(axes[0], float(t0), i)
    return [
        Patch(
            facecolor=_SPAN_COLOR, alpha=_SPAN_ALPHA * 2.5, label="stroke S1, S2, ... (spraying)"
        ),
        Patch(facecolor="white", edgecolor="0.6", label="move (no spray)"),
    ]


def _stroke_number(ax: Any, x: float, i: int) -> None:
    """Stroke ``i + 1``'s number ("S1") at the top of ``ax``, just right of ``x`` (data units)."""
    ax.annotate(
        f"S{i + 1}",
        (x, 1.0),
        xycoords=("data", "axes fraction"),
        xytext=(3, -3),
        textcoords="offset points",
        va="top",
        fontsize=7,
        color="0.3",
        zorder=5,  # over the limit and threshold lines, on a light patch
        bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.7, "pad": 0.5},
    )


def _stroke_starts(value: Any) -> np.ndarray:
    """(S,) finite, non-decreasing abscissa values [SI] where the strokes start; None gives
    none."""
    if value is None:
        return np.zeros(0)
    arr = _float_array("stroke_starts", value, 1, allow_nan=False)
    if arr.size and np.any(np.diff(arr) < 0):
        raise InputError("expected non-decreasing stroke starts", where="stroke_starts")
    return arr


def _mark_strokes(ax: Any, starts: np.ndarray) -> list[Any]:
    """Stroke boundaries on a path-length axis (``starts`` as shown): a dotted vertical line where
    each stroke after the first starts and, for up to :data:`_MAX_STROKE_NUMBERS` strokes, each
    stroke's number at the top; the legend entry of the lines (none for one stroke)."""
    from matplotlib.lines import Line2D

    if starts.size == 0:
        return []
    for b in starts[1:]:
        ax.axvline(b, color="0.35", ls=":", lw=1.0, zorder=1)
    if starts.size <= _MAX_STROKE_NUMBERS:
        for i, b in enumerate(starts):
            _stroke_number(ax, float(b), i)
    if starts.size < 2:
        return []
    return [Line2D([], [], color="0.35", ls=":", lw=1.0, label="stroke boundary (S1, S2: strokes)")]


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

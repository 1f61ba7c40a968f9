"""Spray paths: strokes, the waypoint CSV format and arc-length resampling.

A spray path is a sequence of strokes.  Each stroke is a list of TCP positions (m, world frame:
origin at the ceiling mount of the suspended robot, z up) plus the spray axis at every point (unit
vector from the gun towards the part = z axis of the robot's TCP frame).  SI units inside; the
waypoint files are in mm and mm/s.

Resampling (:func:`resample`) turns a stroke into samples uniformly spaced in arc length:

* smooth runs of the input (turn angle between successive input segments at or below
  ``corner_angle_deg``) are interpolated by a C2 cubic spline (chord-length parameter, scipy);
  a run of two points is an exact straight line and collinear points stay collinear, because a
  cubic spline reproduces linear data exactly;
* a segment at least 4x longer than a neighbour in its smooth run is a *straight segment*: it is
  kept exactly straight and the neighbouring spline is clamped to its direction (G1 join; a C2
  spline through a line followed by a densely sampled arc would bulge the line by centimetres);
  two straight segments meeting at a small turn are joined by a blend arc;
* a *corner* (turn angle above ``corner_angle_deg``) is either replaced by a circular arc tangent to
  both neighbouring segments (rule ``"blend"``) or kept sharp and recorded as a stop (rule
  ``"stop"``; the timing stage brings the gun to rest there).

Blend sizing: a blend of radius R at a corner of turn angle theta starts and ends at the tangent
distance t = R tan(theta/2) from the corner along the two neighbouring input segments.  t is
limited to half of the shorter neighbouring segment, so that two blends never overlap and every
input segment keeps (part of) its straight line; the radius actually used is then
t / tan(theta/2), smaller than requested (so a corner next to densely sampled points gets a small
blend: its neighbouring segment is short).  A turn above ``_REVERSAL_DEG`` (a hairpin) is always a
stop: an arc tangent to two nearly opposite lines degenerates to a point.

The path is G1 everywhere inside a segment; the curvature jumps where an arc or a line meets
another piece (as any line-arc path does), and is continuous inside a spline run.
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

from robots.errors import InputError

__all__ = [
    "Stroke",
    "SprayPath",
    "SampledStroke",
    "make_stroke",
    "read_waypoints_csv",
    "write_waypoints_csv",
    "resample",
    "resample_path",
]

# assumption: points closer than 1 nm are the same point (duplicates are merged before resampling).
_DUP_TOL = 1e-9
# assumption: a vector is "unit" if its norm is within 1e-9 of one.
_UNIT_TOL = 1e-9
# assumption: the gun x axis must be perpendicular to the spray axis to 1e-6 (cosine).
_PERP_TOL = 1e-6
# assumption: a turn sharper than 175 deg is a reversal; it is always a stop corner.
_REVERSAL_DEG = 175.0
# assumption: in a smooth run, a segment 4x longer than a neighbour is a straight line, not a
# coarse sample of a curve (CAD line-arc paths; hand-picked points on a curve are rarely that uneven).
_LONG_RATIO = 4.0
# assumption: bound on samples per stroke (1e7 samples = 10 km at 1 mm) to refuse runaway spacing.
_MAX_SAMPLES = 10_000_000
# assumption: Gauss-Legendre quadrature with 8 nodes on panels of at most 20 mm gives the arc length
# of a cubic-spline piece to ~1e-15 relative for any path a spray cell uses.
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_PANEL = 0.02

# assumption: a waypoint file of 1e6 points of 11 columns at 17 digits is ~200 MB; refuse more.
MAX_WAYPOINT_BYTES = 256_000_000
# assumption: no spray cell is larger than 1 km, no gun faster than 1 km/s; the bound keeps
# squares of coordinates and direction components finite (1e300 mm would overflow to inf).
_MAX_ABS_MM = 1e6
_MAX_ABS_DIR = 1e6
_MAX_SPEED_MM_S = 1e6
# assumption: stroke ids are integers exactly representable as floats.
_MAX_STROKE_ID = 2.0**53

_REQUIRED_COLUMNS = ("x", "y", "z", "nx", "ny", "nz")
_OPTIONAL_COLUMNS = ("stroke", "speed", "gx", "gy", "gz")


# --------------------------------------------------------------------------------------------------
# data classes
# --------------------------------------------------------------------------------------------------


def _frozen(a: np.ndarray) -> np.ndarray:
    """Return a read-only float copy (the dataclasses are frozen; their arrays must be too)."""
    out = np.array(a, dtype=float, copy=True)
    out.setflags(write=False)
    return out


def _to_float(value: object, name: str, source: str) -> np.ndarray:
    """Convert ``value`` to a float array or raise InputError naming ``name``."""
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(
            f"expected a numeric array for {name}, found {type(value).__name__} ({exc})",
            source=source or None,
            where=None if source else name,
        ) from None


def _as_array(value: object, name: str, shape: tuple[int | None, ...], source: str) -> np.ndarray:
    """Convert ``value`` to a finite float array of ``shape`` (None = any length) or raise."""
    arr = _to_float(value, name, source)
    ok = arr.ndim == len(shape) and all(s is None or s == d for s, d in zip(shape, arr.shape))
    if not ok:
        want = "(" + ", ".join("N" if s is None else str(s) for s in shape) + ")"
        raise InputError(
            f"expected {name} of shape {want}, found shape {arr.shape}",
            source=source or None,
            where=None if source else name,
        )
    bad = ~np.isfinite(arr)
    if bad.any():
        idx = int(np.argwhere(bad)[0][0])
        raise InputError(
            f"expected finite values in {name}, found {arr.reshape(arr.shape[0], -1)[idx]} "
            f"at index {idx}",
            source=source or None,
            where=None if source else name,
        )
    return arr


@dataclass(frozen=True)
class Stroke:
    """One spray stroke: the gun moves along it without leaving the part.

    Parameters
    ----------
    points
        (N, 3) TCP positions in the world frame, m.  N >= 2, not all equal.
    axes
        (N, 3) unit spray axes (gun towards part = TCP z axis), dimensionless.
    speed
        (N,) TCP speed per point, m/s, > 0; None = the job's default speed.
    x_axis
        (N, 3) unit gun x axis per point, perpendicular to ``axes``: fixes the rotation about the
        spray axis (e.g. for a flat fan).  None = free (the planner may use it as redundancy).
    source
        Where the stroke came from (``file:line`` or a pattern name), for messages.

    Raises
    ------
    InputError
        Wrong shapes, non-finite values, non-unit axes, speed <= 0, x axis not perpendicular,
        fewer than two points or all points equal.  Use :func:`make_stroke` to normalise axes.
    """

    points: np.ndarray
    axes: np.ndarray
    speed: np.ndarray | None = None
    x_axis: np.ndarray | None = None
    source: str = ""

    def __post_init__(self) -> None:
        src = self.source
        pts = _as_array(self.points, "points", (None, 3), src)
        n = pts.shape[0]
        if n < 2:
            raise InputError(
                f"expected a stroke of at least 2 points, found {n}",
                source=src or None,
                where=None if src else "points",
            )
        if np.max(np.linalg.norm(pts - pts[0], axis=1)) <= _DUP_TOL:
            raise InputError(
                "expected a stroke of non-zero length, found all points equal to "
                f"{pts[0].tolist()} m",
                source=src or None,
                where=None if src else "points",
            )
        ax = _as_array(self.axes, "axes", (n, 3), src)
        dev = np.abs(np.linalg.norm(ax, axis=1) - 1.0)
        if dev.max() > _UNIT_TOL:
            i = int(np.argmax(dev))
            raise InputError(
                f"expected unit spray axes, found |axes[{i}]| = {np.linalg.norm(ax[i]):.12g} "
                "(use make_stroke to normalise)",
                source=src or None,
                where=None if src else "axes",
            )
        object.__setattr__(self, "points", _frozen(pts))
        object.__setattr__(self, "axes", _frozen(ax))
        if self.speed is not None:
            sp = _as_array(self.speed, "speed", (n,), src)
            if (sp <= 0.0).any():
                i = int(np.argmax(sp <= 0.0))
                raise InputError(
                    f"expected speed > 0 m/s, found speed[{i}] = {sp[i]:.12g}",
                    source=src or None,
                    where=None if src else "speed",
                )
            object.__setattr__(self, "speed", _frozen(sp))
        if self.x_axis is not None:
            xa = _as_array(self.x_axis, "x_axis", (n, 3), src)
            dev = np.abs(np.linalg.norm(xa, axis=1) - 1.0)
            if dev.max() > _UNIT_TOL:
                i = int(np.argmax(dev))
                raise InputError(
                    f"expected unit x axes, found |x_axis[{i}]| = {np.linalg.norm(xa[i]):.12g}",
                    source=src or None,
                    where=None if src else "x_axis",
                )
            cos = np.abs(np.einsum("ij,ij->i", xa, ax))
            if cos.max() > _PERP_TOL:
                i = int(np.argmax(cos))
                raise InputError(
                    f"expected x_axis perpendicular to the spray axis, found "
                    f"|cos| = {cos[i]:.3g} at point {i}",
                    source=src or None,
                    where=None if src else "x_axis",
                )
            object.__setattr__(self, "x_axis", _frozen(xa))

    @property
    def n_points(self) -> int:
        """Number of input points."""
        return int(self.points.shape[0])


def make_stroke(
    points: object,
    axes: object,
    *,
    speed: object | None = None,
    x_axis: object | None = None,
    source: str = "",
) -> Stroke:
    """Build a :class:`Stroke`, normalising the spray axes and the x axes.

    Parameters
    ----------
    points
        (N, 3) TCP positions, m.
    axes
        (N, 3) or (3,) spray directions (any non-zero length; a (3,) vector is used at every point).
    speed
        (N,) or scalar TCP speed, m/s, or None (job default).
    x_axis
        (N, 3) or (3,) gun x axis; its component along the spray axis is removed before
        normalising.  None = free.
    source
        Name for messages.

    Returns
    -------
    Stroke

    Raises
    ------
    InputError
        Bad shapes, non-finite values, a zero spray axis, an x axis parallel to the spray axis,
        or any check of :class:`Stroke`.
    """
    pts = _as_array(points, "points", (None, 3), source)
    n = pts.shape[0]
    ax = _to_float(axes, "axes", source)
    if ax.shape == (3,):
        ax = np.broadcast_to(ax, (n, 3))
    ax = _as_array(ax, "axes", (n, 3), source)
    norm = np.linalg.norm(ax, axis=1)
    if (norm <= 1e-12).any():
        i = int(np.argmax(norm <= 1e-12))
        raise InputError(
            f"expected a non-zero spray axis, found axes[{i}] = {ax[i].tolist()}",
            source=source or None,
            where=None if source else "axes",
        )
    ax = ax / norm[:, None]
    sp = None
    if speed is not None:
        sp = _to_float(speed, "speed", source)
        if sp.ndim == 0:
            sp = np.full(n, float(sp))
    xa = None
    if x_axis is not None:
        xa = _to_float(x_axis, "x_axis", source)
        if xa.shape == (3,):
            xa = np.broadcast_to(xa, (n, 3))
        xa = _as_array(xa, "x_axis", (n, 3), source)
        xa = (
            xa - np.einsum("ij,ij->i", xa, ax)[:, None] * ax
        )  # why: keep only the part about the axis
        xn = np.linalg.norm(xa, axis=1)
        if (xn <= 1e-9).any():
            i = int(np.argmax(xn <= 1e-9))
            raise InputError(
                f"expected x_axis not parallel to the spray axis, found parallel at point {i}",
                source=source or None,
                where=None if source else "x_axis",
            )
        xa = xa / xn[:, None]
    return Stroke(points=pts, axes=ax, speed=sp, x_axis=xa, source=source)


@dataclass(frozen=True)
class SprayPath:
    """A spray job: strokes in execution order.

    Parameters
    ----------
    strokes
        The strokes, in the order the gun sprays them.
    name
        Name for messages and reports (file name or pattern name).
    """

    strokes: tuple[Stroke, ...]
    name: str = ""

    def __post_init__(self) -> None:
        strokes = tuple(self.strokes)
        if not strokes:
            raise InputError(
                "expected at least one stroke, found none", where=self.name or "strokes"
            )
        for i, s in enumerate(strokes):
            if not isinstance(s, Stroke):
                raise InputError(
                    f"expected Stroke objects, found {type(s).__name__} at index {i}",
                    where=self.name or "strokes",
                )
        object.__setattr__(self, "strokes", strokes)


@dataclass(frozen=True)
class SampledStroke:
    """A stroke resampled uniformly in arc length.

    Attributes
    ----------
    s
        (M,) arc length from the stroke start, m; non-decreasing.  At a stop corner the corner
        sample is duplicated (same s, same point): the last sample of one segment and the first of
        the next, each with its own one-sided tangent.
    points
        (M, 3) TCP positions, m.
    axes
        (M, 3) unit spray axes.
    tangent
        (M, 3) unit tangent dp/ds.
    curvature_vec
        (M, 3) d2p/ds2, 1/m (points to the centre of curvature; norm = curvature).
    speed
        (M,) TCP speed, m/s.
    segments
        Half-open index ranges ``(start, stop)`` covering ``0..M`` without overlap; the gun is at
        rest at both ends of every segment (``points[start:stop]`` is one segment).  One segment
        unless the corner rule is ``"stop"`` (or a corner is a reversal).
    source
        The stroke's source, for messages.
    x_axis
        (M, 3) unit gun x axes perpendicular to ``axes``, or None if the stroke leaves it free.
    """

    s: np.ndarray
    points: np.ndarray
    axes: np.ndarray
    tangent: np.ndarray
    curvature_vec: np.ndarray
    speed: np.ndarray
    segments: tuple[tuple[int, int], ...]
    source: str = ""
    x_axis: np.ndarray | None = None

    def __post_init__(self) -> None:
        for name in ("s", "points", "axes", "tangent", "curvature_vec", "speed"):
            object.__setattr__(self, name, _frozen(getattr(self, name)))
        if self.x_axis is not None:
            object.__setattr__(self, "x_axis", _frozen(self.x_axis))

    @property
    def length(self) -> float:
        """Total arc length, m."""
        return float(self.s[-1])


# --------------------------------------------------------------------------------------------------
# waypoint CSV
# --------------------------------------------------------------------------------------------------


def _parse_float(text: str, column: str, src: str, line: int, bound: float | None = None) -> float:
    try:
        val = float(text)
    except ValueError:
        raise InputError(
            f"expected a number in column '{column}', found {text[:40]!r}", source=src, where=line
        ) from None
    if not math.isfinite(val):
        raise InputError(
            f"expected a finite number in column '{column}', found {text[:40]!r}",
            source=src,
            where=line,
        )
    if bound is not None and abs(val) > bound:
        raise InputError(
            f"expected |{column}| <= {bound:g}, found {text[:40]}", source=src, where=line
        )
    return val


def _line_of_offset(path: str | Path, offset: int) -> int | None:
    """1-based line of a byte offset of a file (for decoding errors), None if unreadable."""
    try:
        with open(path, "rb") as fh:
            return fh.read(offset).count(b"\n") + 1
    except OSError:
        return None


def read_waypoints_csv(path: str | Path, *, max_points: int = 1_000_000) -> SprayPath:
    """Read a spray path from a waypoint CSV file.

    Format: ``#`` comment lines and blank lines anywhere; the first other line is the header;
    columns in any order, names case-insensitive.  Required: ``x, y, z`` (TCP position, mm, world
    frame) and ``nx, ny, nz`` (spray direction, any non-zero length, normalised here).  Optional:
    ``stroke`` (integer; a change of value starts a new stroke - without it the file is one
    stroke), ``speed`` (mm/s, > 0; an empty cell means the job default, and a stroke must be all
    empty or all given), ``gx, gy, gz`` (gun x axis, all three or none; empty cells = free).

    Parameters
    ----------
    path
        The file.
    max_points
        Refuse files with more points than this (guards against runaway inputs).

    Returns
    -------
    SprayPath
        Named after the file; each stroke's ``source`` is ``file:line`` of its first point.

    Raises
    ------
    InputError
        Missing/unreadable file, missing/unknown/duplicate column, wrong field count, non-numeric or
        non-finite value, zero spray axis, speed <= 0, a stroke of fewer than two points or of zero
        length, too many points.  The error carries ``source`` = file and ``where`` = line number.
    """
    src = str(path)
    if not isinstance(max_points, int) or max_points < 2:
        raise InputError(
            f"expected max_points an integer >= 2, found {max_points!r}", where="max_points"
        )
    try:
        size = os.stat(path).st_size
        if size > MAX_WAYPOINT_BYTES:
            raise InputError(
                f"expected a waypoint file of at most {MAX_WAYPOINT_BYTES} bytes, "
                f"found {size} bytes",
                source=src,
            )
        with open(path, encoding="utf-8-sig", newline="") as fh:  # why: tolerate an Excel BOM
            lines = fh.read().splitlines()
    except InputError:
        raise
    except OSError as exc:
        raise InputError(
            f"expected a readable waypoint file, found: {exc.strerror or exc}", source=src
        ) from None
    except UnicodeDecodeError as exc:
        raise InputError(
            f"expected a UTF-8 text file, found undecodable bytes ({exc.reason})",
            source=src,
            where=_line_of_offset(path, exc.start),
        ) from None
    except (ValueError, TypeError) as exc:  # e.g. an embedded NUL byte in the file name
        raise InputError(
            f"expected a file name, found {str(path)[:80]!r} ({exc})", source=src
        ) from None

    header: list[str] | None = None
    header_line = 0
    col: dict[str, int] = {}
    # per point: line number, xyz (mm), n, speed (mm/s or None), g (or None), stroke id
    rows_line: list[int] = []
    rows_val: list[list[float]] = []
    rows_speed: list[float | None] = []
    rows_g: list[list[float] | None] = []
    rows_stroke: list[float] = []
    for lineno, raw in enumerate(lines, start=1):
        text = raw.strip()
        if not text or text.startswith("#"):
            continue
        if "\x00" in text:
            raise InputError("expected text, found a NUL byte", source=src, where=lineno)
        try:
            fields = [f.strip() for f in next(csv.reader([text]))]
        except csv.Error as exc:  # e.g. a field longer than csv.field_size_limit()
            raise InputError(
                f"expected comma-separated fields, found a malformed line ({exc})",
                source=src,
                where=lineno,
            ) from None
        if header is None:
            header, header_line = [f.lower() for f in fields], lineno
            for j, name in enumerate(header):
                if name not in _REQUIRED_COLUMNS and name not in _OPTIONAL_COLUMNS:
                    raise InputError(
                        f"expected columns from {_REQUIRED_COLUMNS + _OPTIONAL_COLUMNS}, "
                        f"found unknown column '{fields[j]}'",
                        source=src,
                        where=lineno,
                    )
                if name in col:
                    raise InputError(
                        f"expected each column once, found '{name}' twice", source=src, where=lineno
                    )
                col[name] = j
            for name in _REQUIRED_COLUMNS:
                if name not in col:
                    raise InputError(
                        f"expected column '{name}' in the header, found columns {header}",
                        source=src,
                        where=lineno,
                    )
            g_present = [g in col for g in ("gx", "gy", "gz")]
            if any(g_present) and not all(g_present):
                raise InputError(
                    "expected gun x-axis columns gx, gy, gz all together, found only "
                    f"{[g for g in ('gx', 'gy', 'gz') if g in col]}",
                    source=src,
                    where=lineno,
                )
            continue
        if len(fields) != len(header):
            raise InputError(
                f"expected {len(header)} fields, found {len(fields)}", source=src, where=lineno
            )
        if len(rows_line) >= max_points:
            raise InputError(
                f"expected at most {max_points} points, found more", source=src, where=lineno
            )
        vals = [
            _parse_float(
                fields[col[c]],
                c,
                src,
                lineno,
                _MAX_ABS_MM if c in ("x", "y", "z") else _MAX_ABS_DIR,
            )
            for c in _REQUIRED_COLUMNS
        ]
        if math.hypot(vals[3], vals[4], vals[5]) <= 1e-12:
            raise InputError(
                f"expected a non-zero spray axis (nx, ny, nz), found {vals[3:6]}",
                source=src,
                where=lineno,
            )
        sp: float | None = None
        if "speed" in col and fields[col["speed"]] != "":
            sp = _parse_float(fields[col["speed"]], "speed", src, lineno, _MAX_SPEED_MM_S)
            if sp <= 0.0:
                raise InputError(
                    f"expected speed > 0 mm/s, found {fields[col['speed']]}",
                    source=src,
                    where=lineno,
                )
        g: list[float] | None = None
        if "gx" in col:
            gtxt = [fields[col[c]] for c in ("gx", "gy", "gz")]
            if any(t != "" for t in gtxt):
                g = [
                    _parse_float(t, c, src, lineno, _MAX_ABS_DIR)
                    for t, c in zip(gtxt, ("gx", "gy", "gz"))
                ]
        sid = 0.0
        if "stroke" in col:
            sid = _parse_float(fields[col["stroke"]], "stroke", src, lineno, _MAX_STROKE_ID)
            if sid != int(sid):
                raise InputError(
                    f"expected an integer in column 'stroke', found {fields[col['stroke']]!r}",
                    source=src,
                    where=lineno,
                )
        rows_line.append(lineno)
        rows_val.append(vals)
        rows_speed.append(sp)
        rows_g.append(g)
        rows_stroke.append(sid)
    if header is None:
        raise InputError(
            f"expected a header line with columns {_REQUIRED_COLUMNS}, found an empty file",
            source=src,
            where=len(lines) or 1,
        )
    if not rows_line:
        raise InputError(
            "expected at least one stroke of two points, found no data lines",
            source=src,
            where=header_line,
        )

    vals_arr = np.asarray(rows_val, dtype=float)
    sid_arr = np.asarray(rows_stroke)
    starts = np.flatnonzero(np.r_[True, sid_arr[1:] != sid_arr[:-1]])
    stops = np.r_[starts[1:], len(rows_line)]
    strokes: list[Stroke] = []
    for a, b in zip(starts, stops):
        first = rows_line[a]
        if b - a < 2:
            raise InputError(
                f"expected a stroke of at least 2 points, found {b - a} (stroke {int(sid_arr[a])})",
                source=src,
                where=first,
            )
        pts = vals_arr[a:b, 0:3] * 1e-3  # file is mm, SI inside
        if np.max(np.linalg.norm(pts - pts[0], axis=1)) <= _DUP_TOL:
            raise InputError(
                f"expected a stroke of non-zero length, found all {b - a} points equal "
                f"(stroke {int(sid_arr[a])})",
                source=src,
                where=first,
            )
        sp_rows = rows_speed[a:b]
        given = [s is not None for s in sp_rows]
        if any(given) and not all(given):
            k = given.index(not given[0])
            raise InputError(
                "expected the speed column all given or all empty within a stroke, found a mix",
                source=src,
                where=rows_line[a + k],
            )
        speed = np.asarray(sp_rows, dtype=float) * 1e-3 if all(given) else None  # mm/s -> m/s
        g_rows = rows_g[a:b]
        g_given = [g is not None for g in g_rows]
        if any(g_given) and not all(g_given):
            k = g_given.index(not g_given[0])
            raise InputError(
                "expected gx, gy, gz all given or all empty within a stroke, found a mix",
                source=src,
                where=rows_line[a + k],
            )
        xa = np.asarray(g_rows, dtype=float) if all(g_given) else None
        try:
            strokes.append(
                make_stroke(
                    pts, vals_arr[a:b, 3:6], speed=speed, x_axis=xa, source=f"{src}:{first}"
                )
            )
        except InputError as exc:  # why: report it against the file and line, not the array index
            raise InputError(exc.detail, source=src, where=first) from None
    return SprayPath(strokes=tuple(strokes), name=Path(src).name)


def write_waypoints_csv(path: str | Path, spray_path: SprayPath) -> None:
    """Write a spray path as a waypoint CSV (mm, mm/s) that :func:`read_waypoints_csv` reads back.

    Columns ``stroke, x, y, z, nx, ny, nz, speed`` (speed empty where the stroke uses the job
    default) and ``gx, gy, gz`` if any stroke fixes the gun x axis.  Values are written with 17
    significant digits so the round trip is exact up to the mm <-> m scaling.

    Parameters
    ----------
    path
        Output file (overwritten).
    spray_path
        The path to write.

    Raises
    ------
    InputError
        ``spray_path`` is not a SprayPath, or the file cannot be written.
    """
    if not isinstance(spray_path, SprayPath):
        raise InputError(
            f"expected a SprayPath, found {type(spray_path).__name__}", where="spray_path"
        )
    with_g = any(s.x_axis is not None for s in spray_path.strokes)
    cols = ["stroke", "x", "y", "z", "nx", "ny", "nz", "speed"] + (
        ["gx", "gy", "gz"] if with_g else []
    )
    out = [
        f"# sprayplan waypoints: {spray_path.name}",
        "# x, y, z in mm (world frame), n = spray axis, speed in mm/s (empty = job default)",
        ",".join(cols),
    ]
    for k, st in enumerate(spray_path.strokes):
        n = st.n_points
        block = np.empty((n, len(cols)), dtype=object)
        block[:, 0] = str(k)
        num = np.concatenate([st.points * 1e3, st.axes], axis=1)
        block[:, 1:7] = np.vectorize(lambda v: f"{v:.17g}", otypes=[object])(num)
        block[:, 7] = (
            ""
            if st.speed is None
            else np.vectorize(lambda v: f"{v:.17g}", otypes=[object])(st.speed * 1e3)
        )
        if with_g:
            if st.x_axis is None:
                block[:, 8:11] = ""
            else:
                block[:, 8:11] = np.vectorize(lambda v: f"{v:.17g}", otypes=[object])(st.x_axis)
        out.extend(",".join(row) for row in block.tolist())
    try:
        Path(path).write_text("\n".join(out) + "\n", encoding="utf-8")
    except OSError as exc:
        raise InputError(
            f"expected a writable file, found: {exc.strerror or exc}", source=str(path)
        ) from None


# --------------------------------------------------------------------------------------------------
# resampling
# --------------------------------------------------------------------------------------------------


def _slerp(a: np.ndarray, b: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Spherical linear interpolation of unit vectors a -> b (rows) at fractions f (falls back to
    normalised lerp when a ~ b, where slerp is ill-conditioned)."""
    a = np.broadcast_to(a, (f.shape[0], 3))
    b = np.broadcast_to(b, (f.shape[0], 3))
    cos = np.clip(np.einsum("ij,ij->i", a, b), -1.0, 1.0)
    ang = np.arccos(cos)
    sin = np.sin(ang)
    small = sin < 1e-6
    safe = np.where(small, 1.0, sin)
    wa = np.where(small, 1.0 - f, np.sin((1.0 - f) * ang) / safe)
    wb = np.where(small, f, np.sin(f * ang) / safe)
    v = wa[:, None] * a + wb[:, None] * b
    n = np.linalg.norm(v, axis=1)
    # why: antiparallel a, b (n -> 0) cannot happen for sane input; keep a then.
    return np.where(n[:, None] > 1e-12, v / np.where(n > 1e-12, n, 1.0)[:, None], a)


def _unit_rows(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 0.0, n, 1.0)


def _orthonormal_x(x: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """Remove the component of x along the (unit) axes and normalise (Gram-Schmidt)."""
    x = x - np.einsum("ij,ij->i", x, axes)[:, None] * axes
    return _unit_rows(x)


@dataclass
class _Samples:
    """Evaluated samples of one piece (internal)."""

    p: np.ndarray
    a: np.ndarray
    t: np.ndarray
    k: np.ndarray
    v: np.ndarray
    x: np.ndarray | None


@dataclass
class _Line:
    """Straight piece p0 -> p1 (exact)."""

    p0: np.ndarray
    p1: np.ndarray
    a0: np.ndarray
    a1: np.ndarray
    v0: float
    v1: float
    x0: np.ndarray | None
    x1: np.ndarray | None
    length: float = field(init=False)

    def __post_init__(self) -> None:
        self.length = float(np.linalg.norm(self.p1 - self.p0))

    def eval(self, sl: np.ndarray) -> _Samples:
        f = np.clip(sl / self.length, 0.0, 1.0)
        d = (self.p1 - self.p0) / self.length
        p = self.p0 + f[:, None] * (self.p1 - self.p0)
        a = _slerp(self.a0, self.a1, f)
        x = None if self.x0 is None else _orthonormal_x(_slerp(self.x0, self.x1, f), a)
        n = f.shape[0]
        return _Samples(
            p,
            a,
            np.broadcast_to(d, (n, 3)).copy(),
            np.zeros((n, 3)),
            self.v0 + f * (self.v1 - self.v0),
            x,
        )


@dataclass
class _Arc:
    """Circular blend arc: starts at p0 with unit tangent e2, centre c, radius r, angle theta."""

    c: np.ndarray
    e1: np.ndarray
    e2: np.ndarray
    r: float
    theta: float
    a0: np.ndarray
    a1: np.ndarray
    v0: float
    v1: float
    x0: np.ndarray | None
    x1: np.ndarray | None
    length: float = field(init=False)

    def __post_init__(self) -> None:
        self.length = self.r * self.theta

    def eval(self, sl: np.ndarray) -> _Samples:
        f = np.clip(sl / self.length, 0.0, 1.0)
        al = f * self.theta
        ca, sa = np.cos(al)[:, None], np.sin(al)[:, None]
        radial = ca * self.e1 + sa * self.e2
        p = self.c + self.r * radial
        t = -sa * self.e1 + ca * self.e2
        a = _slerp(self.a0, self.a1, f)
        x = None if self.x0 is None else _orthonormal_x(_slerp(self.x0, self.x1, f), a)
        return _Samples(p, a, t, -radial / self.r, self.v0 + f * (self.v1 - self.v0), x)


class _Spline:
    """C2 cubic spline through a smooth run, chord-length parameter u, with arc-length inversion."""

    def __init__(
        self,
        P: np.ndarray,
        A: np.ndarray,
        V: np.ndarray,
        X: np.ndarray | None,
        bc_start: np.ndarray | None,
        bc_end: np.ndarray | None,
        periodic: bool,
    ) -> None:
        h = np.linalg.norm(np.diff(P, axis=0), axis=1)
        self.u = np.r_[0.0, np.cumsum(h)]
        if periodic:
            bc: object = "periodic"
        else:
            # why: clamp the unit tangent where a blend arc joins (exact G1); elsewhere not-a-knot.
            bc = (
                ("not-a-knot" if bc_start is None else (1, bc_start)),
                ("not-a-knot" if bc_end is None else (1, bc_end)),
            )
        self.sp = CubicSpline(self.u, P, bc_type=bc)
        self.d1 = self.sp.derivative(1)
        self.d2 = self.sp.derivative(2)
        a_periodic = periodic and np.allclose(A[0], A[-1], atol=1e-12, rtol=0.0)
        if periodic and a_periodic:
            A = A.copy()
            A[-1] = A[0]
        self.sa = CubicSpline(self.u, A, bc_type="periodic" if a_periodic else "not-a-knot")
        self.V = V
        self.sx = None
        if X is not None:
            x_periodic = periodic and np.allclose(X[0], X[-1], atol=1e-12, rtol=0.0)
            if x_periodic:
                X = X.copy()
                X[-1] = X[0]
            self.sx = CubicSpline(self.u, X, bc_type="periodic" if x_periodic else "not-a-knot")
        # Arc-length table over panels (knot intervals subdivided to <= _PANEL).
        m = np.maximum(1, np.ceil(h / _PANEL).astype(np.int64))
        iv = np.repeat(np.arange(len(h)), m)
        j = np.arange(int(m.sum())) - np.repeat(np.cumsum(m) - m, m)
        edges = np.r_[self.u[iv] + h[iv] * j / m[iv], self.u[-1]]
        self.ue = edges
        self.se = np.r_[0.0, np.cumsum(self._integral(edges[:-1], edges[1:]))]
        self.length = float(self.se[-1])

    def _speed(self, u: np.ndarray) -> np.ndarray:
        return np.linalg.norm(self.d1(u), axis=-1)

    def _integral(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Arc length between parameters lo and hi (vectorised Gauss-Legendre)."""
        half = 0.5 * (hi - lo)
        nodes = 0.5 * (hi + lo)[:, None] + half[:, None] * _GL_X[None, :]
        return half * (self._speed(nodes.ravel()).reshape(nodes.shape) @ _GL_W)

    def u_of_s(self, s: np.ndarray) -> np.ndarray:
        """Invert s(u) by safeguarded Newton inside each panel (vectorised)."""
        k = np.clip(np.searchsorted(self.se, s, side="right") - 1, 0, len(self.ue) - 2)
        lo, hi = self.ue[k].copy(), self.ue[k + 1].copy()
        s0, s1 = self.se[k], self.se[k + 1]
        u = lo + (s - s0) / np.where(s1 > s0, s1 - s0, 1.0) * (hi - lo)
        tol = 1e-14 * max(self.length, 1.0)
        for _ in range(30):
            g = s0 + self._integral(self.ue[k], u) - s
            lo = np.where(g < 0.0, u, lo)
            hi = np.where(g > 0.0, u, hi)
            if np.max(np.abs(g)) <= tol:
                break
            step = g / np.maximum(self._speed(u), 1e-300)
            un = u - step
            bad = (un < lo) | (un > hi)
            # why: converged samples stay put; a step leaving the bracket falls back to bisection
            u = np.where(np.abs(g) <= tol, u, np.where(bad, 0.5 * (lo + hi), un))
        return u

    def eval(self, sl: np.ndarray) -> _Samples:
        u = self.u_of_s(np.clip(sl, 0.0, self.length))
        d1 = self.d1(u)
        d2 = self.d2(u)
        nd = np.linalg.norm(d1, axis=1)
        t = d1 / nd[:, None]
        kv = (d2 - np.einsum("ij,ij->i", d2, t)[:, None] * t) / (nd**2)[:, None]
        a = _unit_rows(self.sa(u))
        x = None if self.sx is None else _orthonormal_x(self.sx(u), a)
        return _Samples(self.sp(u), a, t, kv, np.interp(u, self.u, self.V), x)


def _check_positive(value: object, name: str) -> float:
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(f"expected a number for {name}, found {value!r}", where=name) from None
    if not math.isfinite(v) or v <= 0.0:
        raise InputError(f"expected a finite {name} > 0, found {value!r}", where=name)
    return v


def _dedup(
    stroke: Stroke, v: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
    """Merge consecutive duplicate points (keep the first of each group)."""
    P = stroke.points
    keep = np.r_[True, np.linalg.norm(np.diff(P, axis=0), axis=1) > _DUP_TOL]
    X = None if stroke.x_axis is None else stroke.x_axis[keep]
    return P[keep], stroke.axes[keep], v[keep], X


def _on_segment(
    P: np.ndarray, A: np.ndarray, V: np.ndarray, X: np.ndarray | None, i: int, j: int, f: float
) -> tuple[np.ndarray, np.ndarray, float, np.ndarray | None]:
    """Point, axis, speed and x axis at fraction f from vertex i towards vertex j (linear)."""
    ff = np.array([f])
    p = P[i] + f * (P[j] - P[i])
    a = _slerp(A[i], A[j], ff)[0]
    x = None if X is None else _orthonormal_x(_slerp(X[i], X[j], ff), a[None, :])[0]
    return p, a, float(V[i] + f * (V[j] - V[i])), x


def _straight_segments(L: np.ndarray, corner: np.ndarray) -> np.ndarray:
    """Which input segments are straight lines: a segment at least ``_LONG_RATIO`` times longer
    than a neighbour in the same smooth run (corners separate runs).

    A C2 spline through a long segment next to densely sampled curve bulges the segment far off
    its chord (a line meeting an arc is only G1, which C2 cannot follow), so such a segment is kept
    exact and the neighbouring spline meets it tangentially.  A segment with a corner at an end
    has no neighbour on that side.
    """
    m = len(L)
    out = np.zeros(m, dtype=bool)
    if m < 2:
        return out
    # neighbour on the left/right within the same run (a corner vertex v separates segments v-1, v)
    left = np.r_[np.inf, L[:-1]]
    right = np.r_[L[1:], np.inf]
    left[1:][corner[1:-1]] = np.inf
    right[:-1][corner[1:-1]] = np.inf
    return L >= _LONG_RATIO * np.minimum(left, right)


def _run_piece(
    P: np.ndarray,
    A: np.ndarray,
    V: np.ndarray,
    X: np.ndarray | None,
    t_start: np.ndarray | None,
    t_end: np.ndarray | None,
    periodic: bool,
) -> _Line | _Spline:
    if len(P) == 2:
        return _Line(
            P[0],
            P[1],
            A[0],
            A[1],
            float(V[0]),
            float(V[1]),
            None if X is None else X[0],
            None if X is None else X[1],
        )
    return _Spline(P, A, V, X, t_start, t_end, periodic)


def _sample_group(
    pieces: list[_Line | _Arc | _Spline], spacing: float
) -> tuple[np.ndarray, _Samples]:
    """Uniform arc-length samples over a chain of pieces (one stop-free segment)."""
    lengths = np.array([p.length for p in pieces])
    cum = np.r_[0.0, np.cumsum(lengths)]
    total = float(cum[-1])
    m = (
        int(math.ceil(total / spacing * (1.0 - 1e-12))) + 1
    )  # why: exact multiples get no extra sample
    m = max(m, 2)
    if m > _MAX_SAMPLES:
        raise InputError(
            f"expected at most {_MAX_SAMPLES} samples per stroke, found {m} "
            f"(length {total:.6g} m at spacing {spacing:.3g} m)",
            where="spacing",
        )
    s = np.linspace(0.0, total, m)
    idx = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(pieces) - 1)
    out: list[_Samples] = []
    order: list[np.ndarray] = []
    for k, piece in enumerate(pieces):
        sel = np.flatnonzero(idx == k)
        if sel.size:
            out.append(piece.eval(s[sel] - cum[k]))
            order.append(sel)
    return s, _merge(out, order, m)


def _merge(parts: list[_Samples], order: list[np.ndarray], m: int) -> _Samples:
    p = np.empty((m, 3))
    a = np.empty((m, 3))
    t = np.empty((m, 3))
    k = np.empty((m, 3))
    v = np.empty(m)
    has_x = parts[0].x is not None
    x = np.empty((m, 3)) if has_x else None
    for part, sel in zip(parts, order):
        p[sel], a[sel], t[sel], k[sel], v[sel] = part.p, part.a, part.t, part.k, part.v
        if x is not None:
            x[sel] = part.x
    return _Samples(p, a, t, k, v, x)


def resample(
    stroke: Stroke,
    spacing: float = 0.001,
    *,
    default_speed: float | None = None,
    corner_angle_deg: float = 20.0,
    corner_rule: str = "blend",
    blend_radius: float = 0.010,
) -> SampledStroke:
    """Resample a stroke uniformly in arc length.

    Parameters
    ----------
    stroke
        The input stroke.
    spacing
        Largest arc-length step between samples, m.  # assumption: default 1 mm, fine enough for
        0.2 mm tracking tolerances (seed 000 Table 8) at spray speeds.  Within each segment the
        step actually used is length / ceil(length / spacing), uniform.
    default_speed
        TCP speed, m/s, used if the stroke gives none (then required).
    corner_angle_deg
        Turn angle between successive input segments above which a vertex is a corner, deg.
        # assumption: 20 deg - a polyline sampled from a smooth curve turns far less per vertex.
    corner_rule
        ``"blend"``: replace each corner by a tangent circular arc of ``blend_radius`` (reduced to
        fit, see module docstring); ``"stop"``: keep the sharp corner and end a segment there.
    blend_radius
        Requested blend radius, m.  # assumption: 10 mm, small against a spray fan.

    Returns
    -------
    SampledStroke

    Raises
    ------
    InputError
        Bad arguments (non-finite or non-positive spacing/speed/radius, unknown rule, angle outside
        [0, 180) deg, missing default speed, too many samples).

    Notes
    -----
    Runs, straight segments, corners and blend sizing are described in the module docstring.
    A closed stroke (last point = first point) whose closing turn is not a corner and that has no
    other join is interpolated by a periodic spline (smooth through its start).  The spray axis
    (and the gun x axis, if fixed) is interpolated by the same spline parameter and normalised;
    across a blend it is slerped from its value at the blend start to its value at the blend end.
    The speed is interpolated linearly between input points (no overshoot below zero).
    """
    if not isinstance(stroke, Stroke):
        raise InputError(f"expected a Stroke, found {type(stroke).__name__}", where="stroke")
    spacing = _check_positive(spacing, "spacing")
    blend_radius = _check_positive(blend_radius, "blend_radius")
    try:
        ang = float(corner_angle_deg)
    except (TypeError, ValueError):
        raise InputError(
            f"expected a number for corner_angle_deg, found {corner_angle_deg!r}",
            where="corner_angle_deg",
        ) from None
    if not (math.isfinite(ang) and 0.0 <= ang < 180.0):
        raise InputError(
            f"expected corner_angle_deg in [0, 180), found {corner_angle_deg!r}",
            where="corner_angle_deg",
        )
    if corner_rule not in ("blend", "stop"):
        raise InputError(
            f"expected corner_rule 'blend' or 'stop', found {corner_rule!r}", where="corner_rule"
        )
    if stroke.speed is None:
        if default_speed is None:
            raise InputError(
                f"expected default_speed (m/s) for a stroke without speeds ({stroke.source})",
                where="default_speed",
            )
        v_in = np.full(stroke.n_points, _check_positive(default_speed, "default_speed"))
    else:
        v_in = np.asarray(stroke.speed)

    P, A, V, X = _dedup(stroke, v_in)
    n = len(P)
    if n < 2:  # why: points creeping by < 1 nm each merge into one
        raise InputError(
            "expected a stroke with two points at least 1 nm apart, found a single point",
            source=stroke.source or None,
            where=None if stroke.source else "stroke",
        )
    seg = np.diff(P, axis=0)
    L = np.linalg.norm(seg, axis=1)
    D = seg / L[:, None]
    cross = np.linalg.norm(np.cross(D[:-1], D[1:]), axis=1)
    turn = np.arctan2(cross, np.einsum("ij,ij->i", D[:-1], D[1:]))  # rad, at vertices 1..n-2
    turn = np.r_[0.0, turn, 0.0]  # indexed by vertex; the stroke ends do not turn
    corner = turn > math.radians(ang)
    corner[[0, -1]] = False
    straight = _straight_segments(L, corner)

    # Joins: every vertex where one piece ends and the next begins.
    #   "stop"    sharp corner, the gun rests (segment boundary)
    #   "blend"   tangent arc (a corner under rule "blend", or two straight segments meeting)
    #   "tangent" a straight segment meets a spline run: the spline is clamped to its direction
    joins: dict[int, str] = {}
    for v in range(1, n - 1):
        if corner[v]:
            reversal = math.degrees(turn[v]) > _REVERSAL_DEG
            joins[v] = "stop" if (corner_rule == "stop" or reversal) else "blend"
        elif straight[v - 1] and straight[v]:
            joins[v] = "blend" if turn[v] > 1e-9 else "tangent"
        elif straight[v - 1] or straight[v]:
            joins[v] = "tangent"
    arcs: dict[int, tuple[float, float]] = {}  # vertex -> (tangent distance t, radius)
    for v, kind in joins.items():
        if kind == "blend":
            tan_h = math.tan(0.5 * turn[v])
            t = min(blend_radius * tan_h, 0.5 * L[v - 1], 0.5 * L[v])  # fit: see module docstring
            arcs[v] = (t, t / tan_h)

    closed = n >= 4 and np.linalg.norm(P[-1] - P[0]) <= _DUP_TOL
    periodic = False
    if closed and not joins:
        c_cross = np.linalg.norm(np.cross(D[-1], D[0]))
        periodic = math.degrees(math.atan2(c_cross, float(D[-1] @ D[0]))) <= ang
        if periodic:
            P = P.copy()
            P[-1] = P[0]  # why: scipy's periodic spline needs an exact closure

    def clamp(v: int, side: str) -> np.ndarray | None:
        """Unit tangent imposed on a run at join vertex v (``side`` of the run: start/end)."""
        kind = joins.get(v)
        if kind == "blend":
            return D[v] if side == "start" else D[v - 1]
        if kind == "tangent":
            return D[v - 1] if straight[v - 1] else D[v]
        return None

    # Build pieces run by run; a stop join closes a group (segment).
    groups: list[list[_Line | _Arc | _Spline]] = [[]]
    bounds = [0] + sorted(joins) + [n - 1]
    pending_arc_start: tuple | None = None  # (p, a, v, x) where the last blend arc begins
    for r in range(len(bounds) - 1):
        i0, i1 = bounds[r], bounds[r + 1]
        RP, RA, RV = P[i0 : i1 + 1].copy(), A[i0 : i1 + 1].copy(), V[i0 : i1 + 1].copy()
        RX = None if X is None else X[i0 : i1 + 1].copy()
        if i0 in arcs:  # run starts at the end of a blend: tangent point on segment i0 -> i0+1
            t, _ = arcs[i0]
            RP[0], RA[0], RV[0], x = _on_segment(P, A, V, X, i0, i0 + 1, t / L[i0])
            if RX is not None:
                RX[0] = x
        arc_in = None
        if i1 in arcs:  # run ends at the start of a blend: tangent point on segment i1-1 -> i1
            t, _ = arcs[i1]
            RP[-1], RA[-1], RV[-1], x = _on_segment(P, A, V, X, i1, i1 - 1, t / L[i1 - 1])
            if RX is not None:
                RX[-1] = x
            arc_in = (
                RP[-1].copy(),
                RA[-1].copy(),
                float(RV[-1]),
                None if RX is None else RX[-1].copy(),
            )
        if pending_arc_start is not None:
            # the blend arc at vertex i0 ends where this run starts
            t, rad = arcs[i0]
            p0, a0, v0, x0 = pending_arc_start
            d1, d2 = D[i0 - 1], D[i0]
            centre = P[i0] + _unit_rows(d2 - d1) * rad / math.cos(0.5 * turn[i0])
            groups[-1].append(
                _Arc(
                    centre,
                    (p0 - centre) / rad,
                    d1,
                    rad,
                    float(turn[i0]),
                    a0,
                    RA[0].copy(),
                    v0,
                    float(RV[0]),
                    x0,
                    None if RX is None else RX[0].copy(),
                )
            )
            pending_arc_start = None
        if np.linalg.norm(RP[-1] - RP[0]) > _DUP_TOL or len(RP) > 2:  # two blends may meet exactly
            groups[-1].append(
                _run_piece(
                    RP,
                    RA,
                    RV,
                    RX,
                    clamp(i0, "start") if i0 in joins else None,
                    clamp(i1, "end") if i1 in joins else None,
                    periodic,
                )
            )
        pending_arc_start = arc_in
        if joins.get(i1) == "stop":
            groups.append([])

    s_parts, samples, segments = [], [], []
    offset, start = 0.0, 0
    for pieces in groups:
        s, smp = _sample_group(pieces, spacing)
        s_parts.append(s + offset)
        samples.append(smp)
        offset += float(s[-1])
        segments.append((start, start + len(s)))
        start += len(s)
    cat = np.concatenate
    x_all = None if X is None else cat([q.x for q in samples])
    return SampledStroke(
        s=cat(s_parts),
        points=cat([q.p for q in samples]),
        axes=cat([q.a for q in samples]),
        tangent=cat([q.t for q in samples]),
        curvature_vec=cat([q.k for q in samples]),
        speed=cat([q.v for q in samples]),
        segments=tuple(segments),
        source=stroke.source,
        x_axis=x_all,
    )


def resample_path(
    spray_path: SprayPath,
    spacing: float = 0.001,
    *,
    default_speed: float | None = None,
    corner_angle_deg: float = 20.0,
    corner_rule: str = "blend",
    blend_radius: float = 0.010,
) -> tuple[SampledStroke, ...]:
    """Resample every stroke of a path (see :func:`resample` for the parameters and units).

    Returns
    -------
    tuple of SampledStroke
        One per stroke, in order.
    """
    if not isinstance(spray_path, SprayPath):
        raise InputError(
            f"expected a SprayPath, found {type(spray_path).__name__}", where="spray_path"
        )
    return tuple(
        resample(
            st,
            spacing,
            default_speed=default_speed,
            corner_angle_deg=corner_angle_deg,
            corner_rule=corner_rule,
            blend_radius=blend_radius,
        )
        for st in spray_path.strokes
    )

"""The waypoint CSV format: read a spray path from a file, write one back.

In: a CSV file of TCP positions (mm, world frame), spray directions and optional stroke ids, speeds
(mm/s) and gun x axes.  Out: a :class:`~planner.path.stroke.SprayPath` in SI units (m, m/s);
:func:`write_waypoints_csv` writes the same format so that the round trip is exact up to the
mm <-> m scaling.  Every reading error names the file and the line.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from planner.conventions import MAX_ABS_MM
from planner.path.stroke import DUPLICATE_TOL, SprayPath, Stroke, make_stroke
from robots.errors import InputError
from robots.textfile import excerpt, plain_number, read_text, text_lines

__all__ = [
    "MAX_WAYPOINT_BYTES",
    "MAX_SPEED_MM_S",
    "check_units",
    "read_waypoints_csv",
    "write_waypoints_csv",
]

# assumption: a waypoint file of 1e6 points of 11 columns at 17 digits is ~200 MB; refuse more.
MAX_WAYPOINT_BYTES = 256_000_000
# assumption: no gun faster than 1 km/s; the bounds keep squares of coordinates and direction
# components finite (1e300 mm would overflow to inf); coordinates: planner.conventions.
_MAX_ABS_MM = MAX_ABS_MM
_MAX_ABS_DIR = 1e6
MAX_SPEED_MM_S = 1e6
_MAX_SPEED_MM_S = MAX_SPEED_MM_S
# assumption: stroke ids are integers exactly representable as floats.
_MAX_STROKE_ID = 2.0**53

#: assumption: a path whose every |x|, |y| and |z| is below 5 mm, for a robot that reaches farther
#: than 0.3 m, was written in metres (a spray path is not a few millimetres around the origin).
METRES_LOOK_MM = 5.0
METRES_LOOK_REACH_M = 0.3

_REQUIRED_COLUMNS = ("x", "y", "z", "nx", "ny", "nz")
_OPTIONAL_COLUMNS = ("stroke", "speed", "gx", "gy", "gz")


def _parse_float(text: str, column: str, src: str, line: int, bound: float | None = None) -> float:
    try:
        val = plain_number(text)
    except ValueError:
        raise InputError(
            f"expected a number in column '{column}', found {excerpt(text)}",
            source=src,
            where=line,
        ) from None
    if not math.isfinite(val):
        raise InputError(
            f"expected a finite number in column '{column}', found {excerpt(text)}",
            source=src,
            where=line,
        )
    if bound is not None and abs(val) > bound:
        raise InputError(
            f"expected |{column}| <= {bound:g}, found {text.strip(' ')[:40]}",
            source=src,
            where=line,
        )
    return val


def _read_lines(path: str | Path, src: str) -> list[str]:
    """The file's lines (a regular file, size-bounded, UTF-8, an Excel BOM tolerated)."""
    return text_lines(read_text(path, "waypoint CSV", MAX_WAYPOINT_BYTES))


def _split_fields(text: str, src: str, lineno: int) -> list[str]:
    """The fields of one non-comment line (spaces and tabs around them stripped).

    ``strict``: an unterminated or misplaced quote is an error, not a field that swallows the
    rest of the line.
    """
    if "\x00" in text:
        raise InputError("expected text, found a NUL byte", source=src, where=lineno)
    try:
        return [f.strip(" \t") for f in next(csv.reader([text], strict=True))]
    except csv.Error as exc:  # an unterminated quote, a field longer than field_size_limit()
        raise InputError(
            f"expected comma-separated fields, found a malformed line ({exc})",
            source=src,
            where=lineno,
        ) from None


def _parse_header(fields: list[str], src: str, lineno: int) -> tuple[list[str], dict[str, int]]:
    """Lower-case column names and column name -> field index; checks names and completeness."""
    header = [f.lower() for f in fields]
    known = set(_REQUIRED_COLUMNS + _OPTIONAL_COLUMNS)
    if not known & set(header):  # not a waypoint file (e.g. a job's path naming a system file)
        raise InputError(
            f"expected a header line naming the columns {', '.join(_REQUIRED_COLUMNS)}, found "
            "none of them (not a waypoint CSV?)",
            source=src,
            where=lineno,
        )
    col: dict[str, int] = {}
    for j, name in enumerate(header):
        if name not in known:
            raise InputError(
                f"expected columns from {_REQUIRED_COLUMNS + _OPTIONAL_COLUMNS}, "
                f"found unknown column {excerpt(fields[j])}",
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
                f"expected column '{name}' in the header, found columns "
                f"{', '.join(h for h in header if h in known)}",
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
    return header, col


@dataclass(frozen=True)
class _Rows:
    """The data lines read so far (internal): per point its line number, ``x, y, z, nx, ny, nz``
    (mm, direction), speed (mm/s or None), gun x axis (or None) and stroke id."""

    line: list[int] = field(default_factory=list)
    val: list[list[float]] = field(default_factory=list)
    speed: list[float | None] = field(default_factory=list)
    g: list[list[float] | None] = field(default_factory=list)
    stroke: list[float] = field(default_factory=list)


def _parse_row(fields: list[str], col: dict[str, int], src: str, lineno: int, rows: _Rows) -> None:
    """Parse one data line (field count already checked) and append it to ``rows``."""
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
        if not sp * 1e-3 > 0.0:  # also a speed that underflows to 0 m/s
            raise InputError(
                f"expected speed > 0 mm/s, found {fields[col['speed']][:40]}",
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
                f"expected an integer in column 'stroke', found {excerpt(fields[col['stroke']])}",
                source=src,
                where=lineno,
            )
    rows.line.append(lineno)
    rows.val.append(vals)
    rows.speed.append(sp)
    rows.g.append(g)
    rows.stroke.append(sid)


def _parse_lines(lines: list[str], src: str, max_points: int) -> _Rows:
    """Header and data lines of the file (comments and blank lines skipped), at least one point."""
    header: list[str] | None = None
    header_line = 0
    col: dict[str, int] = {}
    rows = _Rows()
    for lineno, raw in enumerate(lines, start=1):
        text = raw.strip(" \t")
        if not text or text.startswith("#"):
            continue
        fields = _split_fields(text, src, lineno)
        if header is None:
            (header, col), header_line = _parse_header(fields, src, lineno), lineno
            continue
        if len(fields) != len(header):
            raise InputError(
                f"expected {len(header)} fields, found {len(fields)}", source=src, where=lineno
            )
        if len(rows.line) >= max_points:
            raise InputError(
                f"expected at most {max_points} points, found more", source=src, where=lineno
            )
        _parse_row(fields, col, src, lineno, rows)
    if header is None:
        raise InputError(
            f"expected a header line with columns {_REQUIRED_COLUMNS}, found an empty file",
            source=src,
            where=len(lines) or 1,
        )
    if not rows.line:
        raise InputError(
            "expected at least one stroke of two points, found no data lines",
            source=src,
            where=header_line,
        )
    return rows


def _all_or_none(given: list[bool], what: str, rows: _Rows, a: int, src: str) -> bool:
    """Whether a column group is given on all lines of the stroke starting at row ``a``; a mix
    raises InputError at the first line that differs from the stroke's first line."""
    if any(given) and not all(given):
        k = given.index(not given[0])
        raise InputError(
            f"expected {what} all given or all empty within a stroke, found a mix",
            source=src,
            where=rows.line[a + k],
        )
    return all(given)


def _stroke_of_rows(
    rows: _Rows, vals_arr: np.ndarray, sid: int, a: int, b: int, src: str
) -> Stroke:
    """The stroke of rows a..b-1 (stroke id ``sid``), converted from mm and mm/s to SI."""
    first = rows.line[a]
    if b - a < 2:
        raise InputError(
            f"expected a stroke of at least 2 points, found {b - a} (stroke {sid})",
            source=src,
            where=first,
        )
    pts = vals_arr[a:b, 0:3] * 1e-3  # file is mm, SI inside
    if np.max(np.linalg.norm(pts - pts[0], axis=1)) <= DUPLICATE_TOL:
        raise InputError(
            f"expected a stroke of non-zero length, found all {b - a} points equal (stroke {sid})",
            source=src,
            where=first,
        )
    sp_rows = rows.speed[a:b]
    given = [s is not None for s in sp_rows]
    all_speeds = _all_or_none(given, "the speed column", rows, a, src)
    speed = np.asarray(sp_rows, dtype=float) * 1e-3 if all_speeds else None  # mm/s -> m/s
    g_rows = rows.g[a:b]
    g_given = [g is not None for g in g_rows]
    all_g = _all_or_none(g_given, "gx, gy, gz", rows, a, src)
    xa = np.asarray(g_rows, dtype=float) if all_g else None
    try:
        return make_stroke(pts, vals_arr[a:b, 3:6], speed=speed, x_axis=xa, source=f"{src}:{first}")
    except InputError as exc:  # why: report it against the file and line, not the array index
        raise InputError(exc.detail, source=src, where=first) from None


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
    rows = _parse_lines(_read_lines(path, src), src, max_points)
    vals_arr = np.asarray(rows.val, dtype=float)
    sid_arr = np.asarray(rows.stroke)
    starts = np.flatnonzero(np.r_[True, sid_arr[1:] != sid_arr[:-1]])
    stops = np.r_[starts[1:], len(rows.line)]
    strokes = [
        _stroke_of_rows(rows, vals_arr, int(sid_arr[a]), a, b, src) for a, b in zip(starts, stops)
    ]
    return SprayPath(strokes=tuple(strokes), name=Path(src).name)


def check_units(spray_path: SprayPath, reach: float) -> None:
    """InputError when the path's coordinates look like metres in a file that is in mm.

    The rule (an assumption, :data:`METRES_LOOK_MM`): every |x|, |y|, |z| below 5 mm while the
    robot reaches (``reach``, m) farther than :data:`METRES_LOOK_REACH_M`.
    """
    if not spray_path.strokes or not reach > METRES_LOOK_REACH_M:
        return
    largest = max(float(np.abs(st.points).max()) for st in spray_path.strokes) * 1e3  # mm
    if largest < METRES_LOOK_MM:
        raise InputError(
            f"coordinates look like metres: the waypoint file is in mm (expected a path of the "
            f"robot's size, {reach * 1e3:.0f} mm reach; found every |x|, |y|, |z| below "
            f"{METRES_LOOK_MM:g} mm, largest {largest:.4g} mm)",
            source=spray_path.strokes[0].source or spray_path.name,
        )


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

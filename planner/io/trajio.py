"""Reading and writing joint trajectories (``trajectory.csv``) and atomic output files.

File format: optional ``#`` comment lines, then the header
``t,q1..qN,qd1..qdN,qdd1..qddN,stroke,gun``; t in s, q in rad (m for a rail), qd in rad/s (m/s),
qdd in rad/s^2 (m/s^2), stroke the 1-based stroke index (0 between strokes), gun 0 or 1; one
row per sample.  Files without the two event columns (written before them) are read too.  Joint
values are the controller's (``robots.joint_convention``): the callers convert.
"""

from __future__ import annotations

import contextlib
import io
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO

import numpy as np

from planner.conventions import (
    TRAJECTORY_EVENT_COLUMNS,
    TRAJECTORY_MAX_BYTES,
    TRAJECTORY_MAX_SAMPLES,
    trajectory_columns,
)
from robots.errors import InputError
from robots.textfile import excerpt, numeric_row_ok, read_text, text_lines

#: Largest trajectory file read, and largest number of samples (the planner writes no larger
#: file: planner.pipeline); defined once in planner.conventions.
MAX_TRAJECTORY_BYTES = TRAJECTORY_MAX_BYTES
MAX_TRAJECTORY_SAMPLES = TRAJECTORY_MAX_SAMPLES


def trajectory_header(dof: int, events: bool = True) -> list[str]:
    """Column names of a trajectory with ``dof`` joints (:func:`planner.conventions.trajectory_columns`)."""
    return trajectory_columns(dof, events)


def trajectory_text(
    t: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    robot_name: str,
    events: tuple[np.ndarray, np.ndarray] | None = None,
) -> str:
    """The CSV text of a trajectory (full double precision).

    ``events``: the ``stroke`` (1-based index, 0 between strokes) and ``gun`` (0/1) columns, one
    integer per sample; ``None`` writes the file without them (the format before them).
    """
    dof = q.shape[1]
    buf = io.StringIO()
    buf.write(
        f"# sprayplan trajectory; robot={robot_name}; t [s], q [rad; rail m], "
        "qd [rad/s; m/s], qdd [rad/s^2; m/s^2]"
        + ("; stroke [index, 0 between strokes], gun [0/1]" if events is not None else "")
        + "\n"
    )
    buf.write(",".join(trajectory_header(dof, events is not None)) + "\n")
    data = np.column_stack([t, q, qd, qdd])
    if events is None:
        np.savetxt(buf, data, delimiter=",", fmt="%.17g")
    else:
        ints = np.column_stack(events).astype(np.int64)
        fmt = ["%.17g"] * data.shape[1] + ["%d"] * ints.shape[1]
        np.savetxt(buf, np.column_stack([data, ints]), delimiter=",", fmt=fmt)
    return buf.getvalue()


def read_trajectory(
    path: str | Path, dof: int | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Read ``trajectory.csv``: (t, q, qd, qdd).

    Raises
    ------
    InputError
        Missing/unreadable file, a header that does not match ``dof`` joints, a non-numeric or
        non-finite value (with its line), fewer than two rows, or non-increasing time.
    """
    data, n, _ = _read_table(path, dof)
    return (
        data[:, 0],
        data[:, 1 : 1 + n],
        data[:, 1 + n : 1 + 2 * n],
        data[:, 1 + 2 * n : 1 + 3 * n],
    )


def read_trajectory_strokes(
    path: str | Path, dof: int | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
    """Read ``trajectory.csv``: (t, q, qd, qdd, stroke), ``stroke`` the (M,) integer column
    (1-based stroke index, 0 between strokes), None for a file without the event columns.

    Raises
    ------
    InputError
        As :func:`read_trajectory`, and a ``stroke`` value that is not a whole number >= 0.
    """
    data, n, events = _read_table(path, dof)
    t, q, qd, qdd = (data[:, 0], *(data[:, 1 + k * n : 1 + (k + 1) * n] for k in range(3)))
    if not events:
        return t, q, qd, qdd, None
    col = data[:, 1 + 3 * n]
    bad = np.flatnonzero((col < 0) | (col != np.round(col)))
    if bad.size:
        raise InputError(
            f"expected a stroke index (a whole number >= 0) in column 'stroke', found "
            f"{col[bad[0]]:g} at sample {bad[0] + 1}",
            source=str(path),
        )
    return t, q, qd, qdd, col.astype(np.int64)


def _read_table(path: str | Path, dof: int | None) -> tuple[np.ndarray, int, bool]:
    """The numbers of a trajectory file (one row per sample, every column), its joint count and
    whether it has the event columns (:func:`read_trajectory` says what is refused)."""
    src = str(path)
    lines = text_lines(read_text(path, "trajectory CSV", MAX_TRAJECTORY_BYTES))
    header_line = None
    for i, line in enumerate(lines):
        if line.strip(" \t") and not line.lstrip(" \t").startswith("#"):
            header_line = i
            break
    if header_line is None:
        raise InputError("no header line (expected t,q1..qN,qd1..qdN,qdd1..qddN)", source=src)
    header = [h.strip(" \t") for h in lines[header_line].split(",")]
    if header[0] != "t":  # not a trajectory file: quote nothing of it
        raise InputError(
            "expected the header t,q1..qN,qd1..qdN,qdd1..qddN, found a line that is not a "
            "trajectory header (not a trajectory CSV?)",
            source=src,
            where=header_line + 1,
        )
    events = header[-len(TRAJECTORY_EVENT_COLUMNS) :] == list(TRAJECTORY_EVENT_COLUMNS)
    n = (len(header) - 1 - (len(TRAJECTORY_EVENT_COLUMNS) if events else 0)) // 3
    if n < 1:
        raise InputError(
            f"expected the header t,q1..qN,qd1..qdN,qdd1..qddN (N >= 1), found "
            f"{excerpt(lines[header_line])}",
            source=src,
            where=header_line + 1,
        )
    if dof is not None and n != dof:
        raise InputError(
            f"header has {len(header)} columns; expected {len(trajectory_header(dof))} "
            f"(or {1 + 3 * dof} without stroke, gun) for a robot "
            f"with {dof} joints ({', '.join(trajectory_header(dof)[:3])}, ...)",
            source=src,
            where=header_line + 1,
        )
    if header != trajectory_header(n, events):
        raise InputError(
            f"header {excerpt(','.join(header))} does not match "
            f"{','.join(trajectory_header(n, events)[:6])}...",
            source=src,
            where=header_line + 1,
        )
    rows, numbers = [], []
    for i in range(header_line + 1, len(lines)):
        line = lines[i]
        if not line.strip(" \t") or line.lstrip(" \t").startswith("#"):
            continue
        parts = line.split(",")
        if len(parts) != len(header):
            raise InputError(
                f"expected {len(header)} values, found {len(parts)}", source=src, where=i + 1
            )
        if len(numbers) >= MAX_TRAJECTORY_SAMPLES:
            raise InputError(
                f"expected at most {MAX_TRAJECTORY_SAMPLES} samples, found more",
                source=src,
                where=i + 1,
            )
        try:
            if not numeric_row_ok(line):
                raise ValueError(line)
            vals = [float(x) for x in parts]
        except ValueError:
            col, text = next((h, x) for h, x in zip(header, parts) if not _is_float(x))
            raise InputError(
                f"expected a number in column '{col}', found {excerpt(text)}",
                source=src,
                where=i + 1,
            ) from None
        if not all(np.isfinite(vals)):
            col = header[int(np.argmin(np.isfinite(vals)))]
            raise InputError(
                f"expected finite numbers, found NaN or Inf in column '{col}'",
                source=src,
                where=i + 1,
            )
        numbers.append(vals)
        rows.append(i + 1)
    if len(numbers) < 2:
        raise InputError(f"expected at least 2 samples, found {len(numbers)}", source=src)
    data = np.asarray(numbers)
    t = data[:, 0]
    dt = np.diff(t)
    if np.any(dt <= 0):
        k = int(np.argmax(dt <= 0)) + 1
        raise InputError(
            f"time not increasing ({t[k - 1]:.6g} s then {t[k]:.6g} s)", source=src, where=rows[k]
        )
    return data, n, events


def _is_float(text: str) -> bool:
    try:
        if not numeric_row_ok(text):
            return False
        float(text)
    except ValueError:
        return False
    return True


def check_uniform_time(t: np.ndarray, source: str, tol: float = 1e-6) -> float:
    """The time step of ``t`` (s); InputError when it is not uniform (the last step may be shorter)."""
    dt = np.diff(t)
    step = float(np.median(dt))
    bad = np.abs(dt[:-1] - step) > tol * max(step, 1e-9) + 1e-9
    if bad.any() or dt[-1] > step * (1 + tol) + 1e-9:
        k = int(np.argmax(bad)) + 1 if bad.any() else len(dt)
        raise InputError(
            f"time step not uniform: {dt[k - 1]:.6g} s at sample {k}, expected {step:.6g} s",
            source=source,
        )
    return step


#: assumption: output files are readable by everyone and writable by the owner (mkstemp gives 0600).
FILE_MODE = 0o644


def atomic_write(path: Path, write: Callable[[BinaryIO], object]) -> Path:
    """Write a file through ``write(fh)`` into a temporary file beside ``path``, then rename it.

    A reader never sees a half-written file: ``os.replace`` is atomic within one file system,
    hence the temporary file in the target's own directory.  It is removed if ``write`` fails.
    """
    tmp: str | None = None
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        with os.fdopen(fd, "wb") as fh:
            write(fh)
        os.chmod(tmp, FILE_MODE)
        os.replace(tmp, path)
        tmp = None
    finally:
        if tmp is not None:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
    return path


def atomic_write_text(path: Path, text: str) -> Path:
    """:func:`atomic_write` of UTF-8 ``text`` (newlines as given)."""
    data = text.encode("utf-8")
    return atomic_write(path, lambda fh: fh.write(data))


# The atomic output directory lives in its own module; re-exported here for its many importers.
from planner.io.outdir import PLANNER_NAMES, OutputDir, jsonable  # noqa: E402, F401

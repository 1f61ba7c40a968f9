"""The checker's own reader of ``trajectory.csv`` (csv/numpy, not :mod:`planner.io.trajio`).

In: a file path and the robot's joint count.  Out: the arrays (t, q, qd, qdd) in SI units, or an
:class:`~robots.errors.InputError` naming the file, the line and the column.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from planner.conventions import TRAJECTORY_MAX_BYTES, TRAJECTORY_MAX_SAMPLES, trajectory_columns
from robots.errors import InputError
from robots.textfile import excerpt, numeric_row_ok, read_text, text_lines

__all__ = ["parse_trajectory_csv", "MAX_TRAJECTORY_BYTES", "MAX_SAMPLES"]

#: Largest trajectory file read (bytes) and number of samples: the bounds the planner writes
#: within (planner.conventions, the one definition).
MAX_TRAJECTORY_BYTES = TRAJECTORY_MAX_BYTES
MAX_SAMPLES = TRAJECTORY_MAX_SAMPLES


def parse_trajectory_csv(
    path: str | Path, dof: int, *, gun: bool = False
) -> tuple[np.ndarray, ...]:
    """Read ``trajectory.csv`` for a robot of ``dof`` joints: (t, q, qd, qdd), and with ``gun``
    also its gun column (M,) (None for a file without it).

    Format: ``#`` comment lines and blank lines anywhere; the header
    ``t,q1..qN,qd1..qdN,qdd1..qddN,stroke,gun`` (N = ``dof``; files without ``stroke,gun`` are
    read too); then one row of numbers per sample (s; rad or m; rad/s or m/s; rad/s^2 or
    m/s^2; stroke index; gun 0/1, both not checked here).  ``nan`` and ``inf`` are numbers here: the checker
    reports them as violations (the file is readable, the trajectory unsafe).

    Raises
    ------
    InputError
        Missing, oversized or non-UTF-8 file; a missing or wrong header; a row with the wrong
        number of fields or a non-numeric field (naming the line and column); fewer than 2 or
        more than :data:`MAX_SAMPLES` samples.
    """
    src = str(path)
    if not isinstance(dof, (int, np.integer)) or dof < 1:
        raise InputError(f"expected a joint count >= 1, found {dof!r}", where="dof")
    text = _read_text(path, src)
    rows, data_lines, want = _data_rows(text, dof, src)
    try:
        data = np.array(rows, dtype=float)
    except ValueError:
        data = _locate_bad_number(rows, data_lines, want, src)
    out = (
        data[:, 0],
        data[:, 1 : 1 + dof],
        data[:, 1 + dof : 1 + 2 * dof],
        data[:, 1 + 2 * dof : 1 + 3 * dof],
    )
    if not gun:
        return out
    return (*out, data[:, 2 + 3 * dof] if data.shape[1] == 3 * dof + 3 else None)


def _read_text(path: str | Path, src: str) -> str:
    """The file's text (UTF-8, an optional BOM removed), read by the one bounded reader of user
    files; InputError if missing, too large, unreadable or binary."""
    text = read_text(path, "trajectory CSV", MAX_TRAJECTORY_BYTES)
    if "\x00" in text:
        line = text.count("\n", 0, text.index("\x00")) + 1
        raise InputError("expected text, found a NUL byte", source=src, where=line)
    return text


def _data_rows(text: str, dof: int, src: str) -> tuple[list[list[str]], list[int], list[str]]:
    """The fields of each data row, its line number and the header (with or without the event
    columns), after checking the header."""
    want = trajectory_columns(dof)
    header_line = 0
    data_lines: list[int] = []
    rows: list[list[str]] = []
    for lineno, line in enumerate(text_lines(text), start=1):
        s = line.strip(" \t")
        if not s or s.startswith("#"):
            continue
        fields = [f.strip(" \t") for f in s.split(",")]
        if not header_line:
            header_line = lineno
            if fields != want and fields[0] != "t":  # not ours: quote nothing of it
                raise InputError(
                    f"expected the header {','.join(want[:4])},...,qdd{dof}, found a line that "
                    "is not a trajectory header (not a trajectory CSV?)",
                    source=src,
                    where=lineno,
                )
            if fields == trajectory_columns(dof, events=False):
                want = fields  # a file written before the stroke and gun columns
            elif fields != want:
                raise InputError(
                    f"expected the header {','.join(want[:4])},...,qdd{dof} ({len(want) - 2} "
                    f"columns), or with ,stroke,gun ({len(want)} columns), for a robot with "
                    f"{dof} joints, found "
                    f"{excerpt(s)} ({len(fields)} columns)",
                    source=src,
                    where=lineno,
                )
            continue
        if len(fields) != len(want):
            raise InputError(
                f"expected {len(want)} comma-separated values, found {len(fields)}",
                source=src,
                where=lineno,
            )
        if not numeric_row_ok(s):
            name, f = next((n, f) for n, f in zip(want, fields) if not numeric_row_ok(f))
            raise InputError(
                f"expected a number in column '{name}', found {excerpt(f)}",
                source=src,
                where=lineno,
            )
        if len(rows) >= MAX_SAMPLES:
            raise InputError(
                f"expected at most {MAX_SAMPLES} samples, found more", source=src, where=lineno
            )
        rows.append(fields)
        data_lines.append(lineno)
    if not header_line:
        raise InputError(
            f"expected the header {','.join(want[:4])},...,qdd{dof}, found no "
            "header line (empty file or comments only)",
            source=src,
        )
    if len(rows) < 2:
        raise InputError(
            f"expected at least 2 samples, found {len(rows)}", source=src, where=header_line
        )
    return rows, data_lines, want


def _locate_bad_number(
    rows: list[list[str]], lines: list[int], names: list[str], src: str
) -> np.ndarray:
    """Raise the InputError naming the first field that is not a number (the slow path)."""
    for fields, lineno in zip(rows, lines):
        for name, f in zip(names, fields):
            try:
                float(f)
            except ValueError:
                raise InputError(
                    f"expected a number in column '{name}', found {excerpt(f)}",
                    source=src,
                    where=lineno,
                ) from None
    raise InputError("expected numbers, found an unreadable value", source=src)  # unreachable

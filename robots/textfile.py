"""Reading the product's text input files (TOML, CSV) with one set of checks and messages.

Every reader of a user file goes through :func:`read_text` (and :func:`read_toml` for TOML), so a
missing file, a directory, a device or FIFO, an oversized file, undecodable bytes or an unreadable
path gives the same clear error everywhere, naming the file (and the line of the first bad byte).
Only regular files are read, and never more than the reader's bound: ``/dev/zero`` or a FIFO is
refused without reading (or waiting on) it.

The CSV readers share :func:`text_lines` (lines end at ``\\n`` only, so a form feed or U+2028 in a
file does not shift the line numbers of the messages), :func:`plain_number` (ASCII decimal numbers
only) and :func:`excerpt` (what of a file's text a message may quote: a short, sanitised piece).
"""

from __future__ import annotations

import os
import re
import stat
from pathlib import Path
from typing import Any

import tomllib

from robots.errors import InputError

__all__ = ["excerpt", "numeric_row_ok", "plain_number", "read_text", "read_toml", "text_lines"]

#: assumption: a message quotes at most this many characters of a user's file, so that a file
#: that is not ours (``path = "/etc/shadow"``) never has a whole line printed.
EXCERPT_CHARS = 16

# A decimal number in ASCII only: no ``5_0``, no Arabic-Indic digits, no non-breaking space
# (Python's float() accepts all three); the words nan/inf are recognised so that the readers can
# say "finite" rather than "not a number".
# One way only to match each digit (``[0-9]+\.?[0-9]*`` would backtrack quadratically on a
# 200 000-digit field that does not match: a hang found by make fuzz).
_NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?", re.ASCII)
_NONFINITE = re.compile(r"[+-]?(?:nan|inf|infinity)", re.ASCII | re.IGNORECASE)


def plain_number(text: str) -> float:
    """The float of an ASCII decimal number (or nan/inf); ValueError for anything else.

    Stricter than :func:`float`: digit-group underscores, non-ASCII digits and surrounding
    whitespace other than spaces and tabs are refused.
    """
    s = text.strip(" \t")
    if _NUMBER.fullmatch(s) or _NONFINITE.fullmatch(s):
        return float(s)
    raise ValueError(f"not a number: {excerpt(text)}")


_ROW_BAD = re.compile(r"[^0-9A-Za-z+\-.,\t ]")


def numeric_row_ok(line: str) -> bool:
    """Whether a CSV row of numbers holds only the characters an ASCII number can have.

    The fast row-wise form of :func:`plain_number` for large files: :func:`float` would accept
    ``5_0``, non-ASCII digits and exotic whitespace, none of which passes here.
    """
    return _ROW_BAD.search(line) is None


def excerpt(text: str, n: int = EXCERPT_CHARS) -> str:
    """A message's quotation of user text: at most ``n`` characters, non-printables escaped."""
    cut = text[:n]
    shown = "".join(
        c
        if c.isprintable() and c.isascii()
        else f"\\x{ord(c):02x}"
        if ord(c) < 256
        else f"\\u{ord(c):04x}"
        for c in cut
    )
    return "'" + shown.replace("'", "\\'") + "'" + ("..." if len(text) > n else "")


def text_lines(text: str) -> list[str]:
    """The lines of a text file: split at ``\\n`` (a ``\\r`` before it dropped) and nowhere else.

    :meth:`str.splitlines` also splits at form feeds, U+2028 and others, which would make the
    line numbers of messages disagree with an editor's.
    """
    lines = text.split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    return [ln[:-1] if ln.endswith("\r") else ln for ln in lines]


def _open_regular(path: str | Path, what: str, error: type[InputError]) -> int:
    """A read-only descriptor of a regular file (a FIFO is opened without blocking, then refused)."""
    src = str(path)
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    try:
        mode = os.fstat(fd).st_mode
        if stat.S_ISDIR(mode):
            raise error(f"expected a {what} file, found a directory", source=src)
        if not stat.S_ISREG(mode):
            raise error(
                f"expected a regular {what} file, found a device, FIFO or socket", source=src
            )
        if hasattr(os, "set_blocking"):
            os.set_blocking(fd, True)
    except BaseException:
        os.close(fd)
        raise
    return fd


def read_bytes(
    path: str | Path, what: str, max_bytes: int, error: type[InputError] = InputError
) -> bytes:
    """The bytes of a regular user file of at most ``max_bytes`` bytes (InputError otherwise)."""
    src = str(path)
    try:
        if not Path(path).exists() and not Path(path).is_symlink():
            raise error(f"{what} file not found", source=src)
        fd = _open_regular(path, what, error)
        with os.fdopen(fd, "rb") as fh:
            size = os.fstat(fh.fileno()).st_size
            if size > max_bytes:
                raise error(
                    f"expected a file of at most {max_bytes} bytes, found {size} bytes", source=src
                )
            raw = fh.read(max_bytes + 1)  # never more than the bound, whatever stat said
    except InputError:
        raise
    except (OSError, ValueError, TypeError) as exc:  # unreadable, or a NUL in the name
        reason = getattr(exc, "strerror", None) or excerpt(str(exc), 60)
        raise error(f"cannot read the {what} file: {reason}", source=src) from None
    if len(raw) > max_bytes:
        raise error(f"expected a file of at most {max_bytes} bytes, found more", source=src)
    return raw


def read_text(
    path: str | Path, what: str, max_bytes: int, error: type[InputError] = InputError
) -> str:
    """The UTF-8 text of a regular user file (a byte-order mark is dropped).

    Parameters
    ----------
    path
        The file.
    what
        What the file is, for messages (e.g. ``"job TOML"``, ``"trajectory CSV"``).
    max_bytes
        Largest size accepted.
    error
        The :class:`InputError` subclass to raise.
    """
    raw = read_bytes(path, what, max_bytes, error)
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise error(
            f"expected a UTF-8 text file, found undecodable bytes ({exc.reason})",
            source=str(path),
            where=raw[: exc.start].count(b"\n") + 1,
        ) from None


def read_toml(
    path: str | Path, what: str, max_bytes: int, error: type[InputError] = InputError
) -> dict[str, Any]:
    """Parse a user TOML file (:func:`read_text`, then tomllib with its failure modes named)."""
    text = read_text(path, what, max_bytes, error)
    src = str(path)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"invalid TOML: {exc}", source=src) from None
    except ValueError as exc:  # e.g. an integer of more than 4300 digits
        raise error(f"invalid TOML: {str(exc)[:120]}", source=src) from None
    except RecursionError:  # tomllib recurses on nested arrays and inline tables
        raise error("invalid TOML: arrays or tables nested too deeply", source=src) from None

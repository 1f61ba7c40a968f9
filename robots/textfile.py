"""Reading the product's text input files (TOML, CSV) with one set of checks and messages.

Every reader of a user file goes through :func:`read_text` (and :func:`read_toml` for TOML), so a
missing file, a directory, an oversized file, undecodable bytes or an unreadable path gives the
same clear error everywhere, naming the file (and the line of the first bad byte).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import tomllib

from robots.errors import InputError


def read_text(
    path: str | Path, what: str, max_bytes: int, error: type[InputError] = InputError
) -> str:
    """The UTF-8 text of a user file (a byte-order mark is dropped).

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
    src = str(path)
    try:
        p = Path(path)
        if not p.is_file():
            raise error(
                f"{what} file not found"
                if not p.exists()
                else f"expected a {what} file, found a directory or device",
                source=src,
            )
        size = p.stat().st_size
        if size > max_bytes:
            raise error(
                f"expected a file of at most {max_bytes} bytes, found {size} bytes", source=src
            )
        raw = p.read_bytes()
    except InputError:
        raise
    except (OSError, ValueError, TypeError) as exc:  # unreadable, or a NUL in the name
        raise error(
            f"cannot read the {what} file: {getattr(exc, 'strerror', None) or exc}", source=src
        ) from None
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise error(
            f"expected a UTF-8 text file, found undecodable bytes ({exc.reason})",
            source=src,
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

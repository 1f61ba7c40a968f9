"""What native libraries print on the process's own stderr (file descriptor 2), captured.

urdfdom (inside pinocchio's URDF parser) writes its complaints, with C++ source locations, straight
to descriptor 2, bypassing Python; a message of ours then follows it.  :func:`captured_stderr`
catches that output so that the caller can summarise it in its one-line error instead.
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
from collections.abc import Iterator

__all__ = ["Captured", "captured_stderr", "first_line"]


class Captured:
    """The text written to descriptor 2 inside :func:`captured_stderr` (after the block)."""

    text: str = ""


@contextlib.contextmanager
def captured_stderr() -> Iterator[Captured]:
    """Redirect descriptor 2 into a temporary file for the block; the text in ``.text``."""
    out = Captured()
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):  # no descriptor 2 (an embedded interpreter): nothing to catch
        yield out
        return
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield out
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            out.text = tmp.read(100_000).decode("utf-8", "replace")


def first_line(text: str, n: int = 160) -> str:
    """The first non-empty line of a native library's message, without its ``Error:`` prefix and
    source location, cut to ``n`` characters."""
    for line in text.splitlines():
        line = " ".join(line.replace("Error:", "").split())
        if line and not line.startswith("at line "):
            return line if len(line) <= n else line[:n] + "..."
    return ""

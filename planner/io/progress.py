"""A status line on stderr for long work that reports no steps (a simulation, a coat prediction).

:func:`working` shows ``<what>: <elapsed>`` while its block runs, refreshed twice a second by a
background thread, so nobody wonders whether the program hangs (the command line turns it on
when stderr is a terminal, ``cli.show_progress``).  Work that counts its steps (strokes, jobs,
bench cases) uses a tqdm bar instead.
"""

from __future__ import annotations

import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager

# assumption: two refreshes a second read as live without costing the work anything measurable.
_REFRESH_S = 0.5


@contextmanager
def working(what: str, enabled: bool) -> Iterator[None]:
    """While the block runs, ``what: <elapsed time>`` on stderr (cleared at the end); nothing
    when not ``enabled``."""
    if not enabled:
        yield
        return
    from tqdm import tqdm

    bar = tqdm(total=None, desc=what, bar_format="{desc}: {elapsed}", leave=False, file=sys.stderr)
    stop = threading.Event()

    def tick() -> None:
        while not stop.wait(_REFRESH_S):
            bar.refresh()

    thread = threading.Thread(target=tick, name="sprayplan-progress", daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join()
        bar.close()

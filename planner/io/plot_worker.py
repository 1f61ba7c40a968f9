"""Draw two groups of plots at once: one in a forked worker process, one in this process.

Plots are CPU-bound matplotlib (about a third of a plan's time), one figure independent of the
others, each written to its own file in the staging directory; with a second core free, drawing
half of them in a child process halves their wall time.  :func:`run_split` forks (on Linux,
from the main thread, with at least two usable cores; else it runs both groups here, one after
the other), waits for the child and re-raises the child's exception here, so a failure
reads the same either way.  The child never returns into the caller: it leaves by ``os._exit``,
so no ``finally`` or ``with`` of the parent (the staging directory's clean-up) runs in it.
"""

from __future__ import annotations

import os
import pickle
import sys
import threading
from collections.abc import Callable, Sequence

Task = Callable[[], object]


def can_fork() -> bool:
    """A worker is used: on Linux (macOS's system libraries are not safe to use after a fork, and
    Windows does not fork), from the main thread (not a batch worker's thread), with at least two
    usable cores."""
    if not sys.platform.startswith("linux"):
        return False
    if threading.current_thread() is not threading.main_thread():
        return False
    return len(os.sched_getaffinity(0)) >= 2


def run_split(here: Sequence[Task], there: Sequence[Task]) -> None:
    """Run ``there`` in a forked child while ``here`` runs in this process; both sequentially
    here when :func:`can_fork` says no or a group is empty.  The first exception of either group
    is raised (this process's first)."""
    if not here or not there or not can_fork():
        for task in (*there, *here):
            task()
        return
    sys.stdout.flush()  # the child must not write this process's buffered output again
    sys.stderr.flush()
    read_fd, write_fd = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: run its group, report an exception through the pipe, leave
        os.close(read_fd)
        code = 0
        try:
            for task in there:
                task()
        except BaseException as exc:  # noqa: BLE001 - every failure goes back to the parent
            code = 1
            _send(write_fd, exc)
        finally:
            os._exit(code)
    os.close(write_fd)
    try:
        for task in here:
            task()
    finally:
        message = _receive(read_fd)
        _, status = os.waitpid(pid, 0)
    if message is not None:
        raise message
    if status != 0:  # killed without a word (a signal)
        raise RuntimeError(f"a plot worker ended with status {status}")


def _send(fd: int, exc: BaseException) -> None:
    """The exception, pickled (its message as a RuntimeError when it does not pickle)."""
    try:
        data = pickle.dumps(exc)
    except Exception:  # noqa: BLE001 - an unpicklable exception still reports its message
        data = pickle.dumps(RuntimeError(f"{type(exc).__name__}: {exc}"))
    with os.fdopen(fd, "wb") as fh:
        fh.write(data)


def _receive(fd: int) -> BaseException | None:
    """The child's exception, or None when it sent nothing."""
    with os.fdopen(fd, "rb") as fh:
        data = fh.read()
    if not data:
        return None
    try:
        return pickle.loads(data)
    except Exception:  # noqa: BLE001 - a broken message is still a failure of the child
        return RuntimeError("a plot worker failed (its error could not be read)")

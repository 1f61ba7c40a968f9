"""Draw the plots in other processes: warm workers forked before planning, or one forked after.

Plots are CPU-bound matplotlib (about a third of a plan's time), one figure independent of the
others, each written atomically to its own file in the staging directory.

* :func:`plot_workers` / :class:`PlotWorkers` (``cli.py plan``): two workers forked before the
  plan is made import matplotlib and draw a first figure while this process plans (off the
  critical path with a second core free); after it, each draws one group of :class:`PlotJob`
  (plain data: the plan's arrays, never the plan itself) while this process goes on (``--verify``
  runs meanwhile); leaving the block waits for them, so the commit comes after every plot.
* :func:`run_split` (``write_plan`` without workers: the library, batch threads): the plots
  against time in a child forked after planning while this process draws the others.

Either way a worker runs only on Linux, from the main thread, with at least two usable cores
(:func:`can_fork`; else everything is drawn here, one after the other), a worker's exception is
raised here with its type and message, so a failure reads the same either way, and a child never
returns into the caller: it leaves by ``os._exit``, so no ``finally`` or ``with`` of the parent
(the staging directory's clean-up) runs in it.
"""

from __future__ import annotations

import contextlib
import gc
import os
import pickle
import signal
import sys
import threading
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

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


def _receive(fd: int, nothing: Any = None) -> BaseException | None:
    """The child's message (an exception, or None for success), or ``nothing`` when it sent
    nothing at all."""
    with os.fdopen(fd, "rb") as fh:
        data = fh.read()
    if not data:
        return nothing
    try:
        return pickle.loads(data)
    except Exception:  # noqa: BLE001 - a broken message is still a failure of the child
        return RuntimeError("a plot worker failed (its error could not be read)")


# ----------------------------------------------------------------------------- warm workers
@dataclass(frozen=True)
class PlotJob:
    """One plot: a function of :mod:`planner.io.plots` by name with its arguments, plain data
    (arrays, numbers, strings) that pickles, so that a worker forked before the plan existed can
    draw it; calling the job draws it here."""

    function: str
    args: tuple[Any, ...]
    kwargs: dict[str, Any]

    def __call__(self) -> object:
        from planner.io import plots

        return getattr(plots, self.function)(*self.args, **self.kwargs)


class PlotWorkers:
    """Plot processes forked before planning, warm when the plan is done, one group each.

    :meth:`start` forks the first worker, which imports matplotlib and draws a first figure of
    each family (:func:`planner.io.plots.warm.warm_up`) while this process plans, then forks the
    next from itself (warm at once, no second import).  :meth:`submit` sends each group of
    :class:`PlotJob` to a worker and returns; :meth:`finish` waits for them and raises the first
    failure of a plot (its type and message), and draws here a group whose worker ended without
    a word (killed), so no plot is lost; :meth:`abort` kills them.  A worker ends with its
    parent (``signals.die_with_parent``) and when its job pipe closes without jobs.
    """

    def __init__(self, count: int) -> None:
        self.count = count
        self._pipes = [(*os.pipe(), *os.pipe()) for _ in range(count)]  # jobs r, w, results r, w
        #: This process's ends not yet handed to a sender thread or read (closed by abort).
        self._open = {fd for _, jobs_w, results_r, _ in self._pipes for fd in (jobs_w, results_r)}
        self._pid: int | None = None
        self._groups: list[list[Task]] = []
        self._senders: list[threading.Thread] = []
        self._done = False  # finished or aborted: nothing left to wait for

    @classmethod
    def start(cls, count: int = 2) -> PlotWorkers | None:
        """Fork the workers (None where :func:`can_fork` says no)."""
        if not can_fork():
            return None
        workers = cls(min(count, len(os.sched_getaffinity(0))))
        sys.stdout.flush()  # a worker must not write this process's buffered output again
        sys.stderr.flush()
        parent = os.getpid()
        try:
            pid = os.fork()
        except OSError:  # no process to spare (a process limit): draw here, after the plan
            for fd in (fd for pipe in workers._pipes for fd in pipe):
                os.close(fd)
            return None
        if pid == 0:  # the first worker; it never returns into the caller
            try:
                workers._run_chain(0, parent)
            finally:
                os._exit(0)
        workers._pid = pid
        for jobs_r, _, _, results_w in workers._pipes:
            os.close(jobs_r)
            os.close(results_w)
        return workers

    def _run_chain(self, k: int, parent: int) -> None:
        """In worker ``k``: warm up (the first), fork worker ``k + 1``, draw the jobs of pipe k."""
        from planner.io.signals import die_with_parent

        die_with_parent(parent)
        if k == 0:  # the parent's ends of every pipe (the later workers never hold them)
            for fd in self._open:
                os.close(fd)
            with contextlib.suppress(Exception):  # a plot that fails says why when it is drawn
                from planner.io.plots.warm import warm_up

                warm_up()
            # the heap so far (the planner's modules, matplotlib, the warm-up) is never
            # collected again here: the cyclic collector's passes over it cost the plots time
            gc.freeze()
        me = os.getpid()
        child = os.fork() if k + 1 < self.count else -1
        if child == 0:
            jobs_r, _, _, results_w = self._pipes[k]
            os.close(jobs_r)
            os.close(results_w)
            try:
                self._run_chain(k + 1, me)
            finally:
                os._exit(0)
        for jobs_r, _, _, results_w in self._pipes[k + 1 :]:
            os.close(jobs_r)
            os.close(results_w)
        self._serve(k)
        if child > 0:
            os.waitpid(child, 0)

    def _serve(self, k: int) -> None:
        """Read worker ``k``'s jobs to the end of its pipe, draw them, send back the outcome."""
        jobs_r, _, _, results_w = self._pipes[k]
        with os.fdopen(jobs_r, "rb") as fh:
            data = fh.read()
        if not data:  # no plots for this worker: leave without a word
            os.close(results_w)
            return
        # a worker draws a few figures and ends: their cycles die with it, and no collection
        # pass stalls a plot (joints.png 0.25-0.27 s without them, 0.27-0.35 s with, measured)
        gc.disable()
        try:
            for task in pickle.loads(data):
                task()
        except BaseException as exc:  # noqa: BLE001 - every failure goes back to the parent
            _send(results_w, exc)
            return
        with os.fdopen(results_w, "wb") as fh:
            fh.write(pickle.dumps(None))

    def submit(self, groups: Sequence[Sequence[Task]]) -> None:
        """Send group k to worker k (at most :attr:`count` groups; the others get none) and
        return while they draw; once."""
        if self._senders or len(groups) > self.count:
            raise ValueError(f"expected one submission of <= {self.count} groups")
        self._groups = [list(g) for g in groups]
        data = [pickle.dumps(g) if g else b"" for g in self._groups]  # here: a failure is raised
        for k, (_, jobs_w, _, _) in enumerate(self._pipes):
            self._open.discard(jobs_w)  # the sender closes it
            payload = data[k] if k < len(data) else b""
            sender = threading.Thread(target=_send_jobs, args=(jobs_w, payload), daemon=True)
            sender.start()  # a pipe holds 64 kB: the writes wait for the worker to read
            self._senders.append(sender)

    def finish(self) -> None:
        """Wait for the workers; draw here a group whose worker ended without a word; raise the
        first failure of a plot; once (a second call returns)."""
        if self._done:
            return
        self._done = True
        if not self._senders:
            self.submit([])
        for sender in self._senders:
            sender.join()
        outcomes = []
        for _, _, results_r, _ in self._pipes:
            self._open.discard(results_r)
            outcomes.append(_outcome(results_r))
        self._reap()
        for k, outcome in enumerate(outcomes):
            group = self._groups[k] if k < len(self._groups) else []
            if outcome is _SILENT:  # the worker was killed: its plots are drawn here instead
                for task in group:
                    task()
            elif outcome is not None:
                raise outcome

    def abort(self) -> None:
        """Kill the workers (the later ones end with the first) and reap the first."""
        self._done = True
        if self._pid is not None:
            with contextlib.suppress(OSError):
                os.kill(self._pid, signal.SIGKILL)
        for sender in self._senders:  # their writes fail once the workers are gone
            sender.join()
        for fd in self._open:
            os.close(fd)
        self._open.clear()
        self._reap()

    def _reap(self) -> None:
        if self._pid is not None:
            with contextlib.suppress(ChildProcessError):
                os.waitpid(self._pid, 0)
            self._pid = None


#: A worker's outcome when it ended without a word (killed, or it had no jobs).
_SILENT = RuntimeError("a plot worker ended without a word")


def _outcome(fd: int) -> BaseException | None:
    """What worker sent: None (its plots are drawn), the exception of the plot that failed, or
    :data:`_SILENT`."""
    return _receive(fd, nothing=_SILENT)


def _send_jobs(fd: int, data: bytes) -> None:
    """Write the pickled jobs into the worker's job pipe and close it (nothing: no jobs); a
    worker that is gone (killed) is found by :meth:`PlotWorkers.finish`."""
    with contextlib.suppress(BrokenPipeError), os.fdopen(fd, "wb") as fh:
        fh.write(data)


@contextlib.contextmanager
def plot_workers(enabled: bool = True, count: int = 2) -> Iterator[PlotWorkers | None]:
    """:class:`PlotWorkers` for the block (None when not ``enabled`` or where a worker cannot be
    forked); leaving the block waits for the plots and raises a plot's failure; leaving it by an
    exception (an error, Ctrl-C) kills them instead."""
    workers = PlotWorkers.start(count) if enabled else None
    try:
        yield workers
        if workers is not None:
            workers.finish()
    except BaseException:
        if workers is not None:
            workers.abort()
        raise

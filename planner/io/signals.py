"""Signals and child processes: an interrupted run ends cleanly, says so, and leaves nothing.

* :func:`install` makes SIGTERM behave like SIGINT (both raise :class:`Interrupted`, a
  ``KeyboardInterrupt``), and records the signal, so that a library that swallows the exception
  (trimesh's import catches ``BaseException``) cannot turn an interrupted run into a finished
  one: trimesh is imported with the signals held (delivered right after the import), and
  :func:`raise_if_signalled` re-raises any other swallowed one; :class:`planner.io.outdir.OutputDir`
  calls it before it commits anything.
* :func:`signals_held` defers both signals over a critical section (the commit's renames).
* :func:`exit_code` is the shell convention: 128 + signal number (130 SIGINT, 143 SIGTERM).
* :func:`worker_pool` is a process pool whose workers end with their parent: each worker asks
  the kernel for SIGKILL when its parent dies (Linux ``prctl(PR_SET_PDEATHSIG)``) and also watches
  its parent id; an interrupted parent cancels the queued work and kills the workers instead of
  waiting for them.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
from collections.abc import Iterator
from typing import Any

__all__ = [
    "Interrupted",
    "exit_code",
    "guarded",
    "install",
    "raise_if_signalled",
    "signals_held",
    "worker_pool",
]

_HANDLED = tuple(
    s for s in (getattr(signal, "SIGINT", None), getattr(signal, "SIGTERM", None)) if s
)
#: The first signal received since :func:`install` (None: none).
_received: int | None = None
#: assumption: a worker notices an orphaning within 1 s (the kernel's PDEATHSIG is immediate).
PARENT_POLL_S = 1.0


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM arrived; ``signum`` says which."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def _handler(signum: int, frame: Any) -> None:  # noqa: ARG001
    global _received
    if _received is not None:  # a repeat while the first one's cleanup runs: let it finish
        return
    _received = signum
    raise Interrupted(signum)


#: Packages whose import catches ``BaseException`` (trimesh tries optional dependencies that
#: way): imported with the signals held, so that an interrupt is delivered after the import.
SWALLOWING_IMPORTS = ("trimesh",)


class _HeldImport:
    """A meta-path finder: the modules of :data:`SWALLOWING_IMPORTS` load with signals held."""

    def find_spec(self, name: str, path: Any = None, target: Any = None) -> Any:
        if name not in SWALLOWING_IMPORTS:
            return None
        import importlib.machinery

        spec = importlib.machinery.PathFinder.find_spec(name, path)
        if spec is None or spec.loader is None or not hasattr(spec.loader, "exec_module"):
            return spec
        run = spec.loader.exec_module

        def exec_module(module: Any) -> None:
            with signals_held():
                run(module)

        spec.loader.exec_module = exec_module  # type: ignore[method-assign]
        return spec


def install() -> None:
    """SIGINT and SIGTERM raise :class:`Interrupted` in the main thread (and are recorded);
    the imports of :data:`SWALLOWING_IMPORTS` hold them until they finish."""
    global _received
    _received = None
    if threading.current_thread() is not threading.main_thread():
        return
    for s in _HANDLED:
        signal.signal(s, _handler)
    if not any(isinstance(f, _HeldImport) for f in sys.meta_path):
        sys.meta_path.insert(0, _HeldImport())


def received() -> int | None:
    """The signal received since :func:`install`, if any."""
    return _received


def raise_if_signalled() -> None:
    """Raise :class:`Interrupted` again when a signal arrived and its exception was swallowed."""
    if _received is not None:
        raise Interrupted(_received)


def exit_code(exc: BaseException) -> int:
    """128 + the signal number (130 for Ctrl-C / SIGINT, 143 for SIGTERM)."""
    return 128 + int(getattr(exc, "signum", signal.SIGINT))


def interrupted_message(exc: BaseException) -> str:
    """The one line printed for an interrupted run (the commit is all or nothing)."""
    name = signal.Signals(int(getattr(exc, "signum", signal.SIGINT))).name
    return f"interrupted ({name}); the output directory holds all of a run's files or none"


def guarded(main: Any, argv: list[str]) -> int:
    """``main(argv)``, an interrupt (SIGINT, SIGTERM) mapped to its one line and exit code."""
    try:
        return main(argv)
    except KeyboardInterrupt as exc:
        print(f"sprayplan: {interrupted_message(exc)}", file=sys.stderr)
        return exit_code(exc)
    except Exception:
        if _received is None:
            raise
        # the interrupt arrived inside a C extension's initialisation, which turned it into its
        # own error (pybind11: "ImportError: initialization failed"): it is still an interrupt
        interrupt = Interrupted(_received)
        print(f"sprayplan: {interrupted_message(interrupt)}", file=sys.stderr)
        return exit_code(interrupt)


@contextlib.contextmanager
def signals_held() -> Iterator[None]:
    """Defer SIGINT and SIGTERM inside the block (delivered when it ends); a signal that came
    before the block is raised first."""
    raise_if_signalled()
    can_mask = hasattr(signal, "pthread_sigmask") and (
        threading.current_thread() is threading.main_thread()
    )
    if not can_mask:
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, _HANDLED)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


# ----------------------------------------------------------------------------- workers
_PR_SET_PDEATHSIG = 1  # linux/prctl.h


def die_with_parent(parent: int) -> None:
    """In a worker: end when the parent (pid ``parent``, passed by it: reading our parent id here
    would race with a parent that died while we started) ends; leave Ctrl-C to the parent."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides; it kills us if needed
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(1)

    def watch() -> None:
        import time

        while True:
            time.sleep(PARENT_POLL_S)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, name="sprayplan-parent-watch", daemon=True).start()


def _initializer(parent: int, inner: Any, args: tuple) -> None:
    die_with_parent(parent)
    if inner is not None:
        inner(*args)


@contextlib.contextmanager
def worker_pool(workers: int, initializer: Any = None, initargs: tuple = ()) -> Iterator[Any]:
    """A spawned :class:`ProcessPoolExecutor` whose workers end with this process; leaving the
    block by an exception (Ctrl-C, SIGTERM, an error) cancels the queued work and kills the
    workers rather than waiting for them."""
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor  # here: only a batch needs it

    # spawn, not fork: a fork of a process with threads (a dask client, BLAS pools) can deadlock
    pool = ProcessPoolExecutor(
        max_workers=workers,
        mp_context=mp.get_context("spawn"),
        initializer=_initializer,
        initargs=(os.getpid(), initializer, initargs),
    )
    try:
        yield pool
    except BaseException:
        procs = list((getattr(pool, "_processes", None) or {}).values())
        for p in procs:
            with contextlib.suppress(Exception):
                p.kill()
        pool.shutdown(wait=False, cancel_futures=True)
        for p in procs:
            with contextlib.suppress(Exception):
                p.join(5.0)
        raise
    else:
        pool.shutdown(wait=True)

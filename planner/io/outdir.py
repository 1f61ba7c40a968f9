"""The output directory of one run: all of its files or none, one run at a time, inputs safe.

A run stages its files in a directory beside OUTDIR (``.OUT.<pid>.xxxxxxxx``, created only when
the first file is staged, so bad input creates no directory at all) and :meth:`OutputDir.commit`
moves them in with signals held off:

* a new OUTDIR is the staging directory renamed (one atomic step);
* an existing OUTDIR (``force``): the planner's own entries (:data:`PLANNER_NAMES`) are moved
  aside, the staged ones moved in, and on any failure everything is moved back; a user's other
  files are never touched, and a stale output of an earlier run (a ``verify/`` beside a report
  that now says infeasible) does not survive.

OUTDIR is refused (InputError, before any work) when it is a file, a dangling link, not empty
without ``force``, contains an input of the run, or has a directory, a symbolic link or another
non-regular file where the planner writes one of its names.  A lock file ``.OUT.lock`` beside
OUTDIR, held from the first staged file to the end of the commit, makes a second concurrent
run into the same OUTDIR a refusal rather than a mix.  Staging directories of a run that was
killed (owner pid gone) are removed by the next run into that OUTDIR.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
import tempfile
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from planner.io.signals import signals_held
from robots.errors import InputError, SprayplanError

#: Every file or directory name a sprayplan command writes into an OUTDIR (planner.io.outputs
#: WRITERS, the verification and tracking files, the coat, workspace and batch outputs).  A
#: forced run replaces these and nothing else.
PLANNER_FILES = frozenset(
    {
        "report.json",
        "trajectory.csv",
        "trajectory.yaml",
        "indicators.png",
        "redundancy.png",
        "path3d.png",
        "clearance.png",
        "joints.png",
        "speed.png",
        "tracking.csv",
        "tracking.json",
        "tracking_error.png",
        "joint_errors.png",
        "thickness.ply",
        "thickness.csv",
        "coat.json",
        "coat_map.png",
        "coat.html",
        "workspace.png",
        "workspace.json",
    }
)
PLANNER_DIRS = frozenset({"verify", "coat"})  # coat: `coat PLANDIR` writes PLANDIR/coat/
PLANNER_NAMES = PLANNER_FILES | PLANNER_DIRS


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's live process
        return True
    return True


def _inside(path: Path, root: Path) -> bool:
    return path == root or root in path.parents


class OutputDir:
    """Write a set of files into OUTDIR atomically: all of them, or none (module docstring).

    Parameters
    ----------
    outdir
        The output directory.
    force
        Replace the planner's own files in a non-empty OUTDIR.
    inputs
        Files the run reads; an OUTDIR that contains one is refused (more: :meth:`add_inputs`).
    """

    def __init__(self, outdir: str | Path, force: bool = False, inputs: Iterable = ()):
        self.outdir = Path(outdir)
        self.force = force
        self.names: list[str] = []
        self._tmp: Path | None = None
        self._lock_fd: int | None = None
        self._lock_path: Path | None = None
        self._check_target(committing=False)
        self.add_inputs(inputs)

    # ----------------------------------------------------------------------------- checks
    def _refuse(self, message: str) -> InputError:
        return InputError(message, source=str(self.outdir))

    def add_inputs(self, paths: Iterable) -> None:
        """Refuse OUTDIR when it contains one of ``paths`` (files the run reads)."""
        try:
            root = self.outdir.resolve()
        except (OSError, RuntimeError):
            return
        for p in paths:
            if p is None:
                continue
            try:
                rp = Path(p).resolve()
            except (OSError, RuntimeError, ValueError, TypeError):
                continue
            if _inside(rp, root):
                raise self._refuse(
                    f"the output directory contains an input of this run ({Path(p).name}); "
                    "choose another output directory"
                )

    def _check_target(self, committing: bool) -> None:
        """OUTDIR usable: a directory (or creatable), empty unless ``force``, nothing in the way."""
        d = self.outdir
        if d.is_symlink() and not d.exists():
            raise self._refuse("expected an output directory, found a dangling symbolic link")
        if not d.exists():
            self._check_creatable()
            return
        if not d.is_dir():
            raise self._refuse("exists and is not a directory")
        try:
            entries = {e.name: e for e in os.scandir(d)}
        except OSError as exc:
            raise self._refuse(f"cannot list the output directory ({exc.strerror})") from None
        if entries and not self.force:
            what = "appeared and is not empty" if committing else "exists and is not empty"
            raise self._refuse(
                f"output directory {what} (use --force to replace sprayplan's own files)"
            )
        for name in PLANNER_NAMES & set(entries):
            e = entries[name]
            if e.is_symlink():
                raise self._refuse(
                    f"{name} is a symbolic link; --force replaces only sprayplan's own files "
                    "(remove it or choose another output directory)"
                )
            want_dir = name in PLANNER_DIRS
            if e.is_dir() != want_dir or not (e.is_dir() or e.is_file()):
                found = "a directory" if e.is_dir() else "a file" if e.is_file() else "a device"
                raise self._refuse(
                    f"{found} named {name} is in the way; --force replaces only sprayplan's own "
                    "files (remove it or choose another output directory)"
                )

    def _check_creatable(self) -> None:
        """The nearest existing parent is a writable directory (nothing is created here)."""
        parent = self.outdir.absolute().parent
        while not parent.exists() and parent != parent.parent:
            if parent.is_symlink():
                raise self._refuse("expected a writable output directory, found a dangling link")
            parent = parent.parent
        if not parent.is_dir():
            raise self._refuse(
                "expected a writable output directory, found a parent that is a file"
            )
        if not os.access(parent, os.W_OK | os.X_OK):
            raise self._refuse(
                "expected a writable output directory, found it cannot be created "
                "(permission denied)"
            )

    # ----------------------------------------------------------------------------- staging
    @property
    def tmp(self) -> Path:
        """The staging directory (created, with OUTDIR's parents and the lock, on first use)."""
        if self._tmp is None:
            with signals_held():  # no staging directory or lock without its owner knowing
                self._tmp = self._stage()
        return self._tmp

    def _stage(self) -> Path:
        parent = self.outdir.parent
        try:
            parent.mkdir(parents=True, exist_ok=True)
            self._lock()
            self._remove_stale(parent)
            return Path(tempfile.mkdtemp(prefix=f".{self.outdir.name}.{os.getpid()}.", dir=parent))
        except OSError as exc:
            self._unlock()
            found = (
                "a parent that is a file"
                if isinstance(exc, (FileExistsError, NotADirectoryError))
                else f"it cannot be created ({exc.strerror or exc})"
            )
            raise self._refuse(f"expected a writable output directory, found {found}") from None

    def _lock(self) -> None:
        """Hold ``.OUT.lock`` beside OUTDIR (refusing when another live run holds it)."""
        import fcntl

        path = self.outdir.parent / f".{self.outdir.name}.lock"
        for _ in range(3):  # the holder may remove the file between our open and flock
            fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                raise self._refuse(
                    "another sprayplan run is writing into this output directory; wait for it "
                    "or choose another one"
                ) from None
            try:
                same = os.fstat(fd).st_ino == os.stat(path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                os.ftruncate(fd, 0)
                os.write(fd, f"{os.getpid()}\n".encode())
                self._lock_fd, self._lock_path = fd, path
                return
            os.close(fd)
        raise self._refuse("cannot lock the output directory (it keeps changing)")

    def _unlock(self) -> None:
        if self._lock_fd is None:
            return
        with contextlib.suppress(OSError):
            os.unlink(self._lock_path)  # type: ignore[arg-type]
        os.close(self._lock_fd)
        self._lock_fd = self._lock_path = None

    def _remove_stale(self, parent: Path) -> None:
        """Staging directories of killed runs into this OUTDIR (``.OUT.<dead pid>.*``)."""
        pattern = re.compile(re.escape(f".{self.outdir.name}.") + r"(\d+)\.")
        for e in os.scandir(parent):
            m = pattern.match(e.name)
            if m and e.is_dir(follow_symlinks=False) and not _pid_alive(int(m.group(1))):
                shutil.rmtree(e.path, ignore_errors=True)

    def path(self, name: str) -> Path:
        """Path of a file in the staging directory (for writers that need a path)."""
        self.names.append(name)
        return self.tmp / name

    def write_text(self, name: str, text: str) -> None:
        self.path(name).write_text(text, encoding="utf-8")

    def write_json(self, name: str, data: dict) -> None:
        self.write_text(name, json.dumps(jsonable(data), indent=2, allow_nan=False) + "\n")

    # ----------------------------------------------------------------------------- commit
    def commit(self) -> None:
        """Move every staged file into OUTDIR: all of them, or (on failure) none."""
        staged_dir = self.tmp
        with signals_held():
            try:
                self._check_target(committing=True)
                if not self.outdir.exists():
                    os.rename(staged_dir, self.outdir)  # one atomic step
                    os.chmod(self.outdir, 0o755)  # mkdtemp gives 0700
                    self._tmp = None
                else:
                    self._swap_in(staged_dir)
            finally:
                self.discard()

    def _swap_in(self, staged_dir: Path) -> None:
        """Replace the planner's entries of an existing OUTDIR by the staged ones, or roll back."""
        staged = sorted(os.listdir(staged_dir))
        old = sorted((PLANNER_NAMES | set(staged)) & set(os.listdir(self.outdir)))
        trash = Path(
            tempfile.mkdtemp(
                prefix=f".{self.outdir.name}.{os.getpid()}.old.", dir=self.outdir.parent
            )
        )
        moved_old: list[str] = []
        moved_new: list[str] = []
        try:
            for name in old:
                os.rename(self.outdir / name, trash / name)
                moved_old.append(name)
            for name in staged:
                os.rename(staged_dir / name, self.outdir / name)
                moved_new.append(name)
        except OSError as exc:
            for name in reversed(moved_new):
                with contextlib.suppress(OSError):
                    os.rename(self.outdir / name, staged_dir / name)
            for name in reversed(moved_old):
                with contextlib.suppress(OSError):
                    os.rename(trash / name, self.outdir / name)
            raise SprayplanError(
                f"{self.outdir}: cannot replace the output files ({exc.strerror or exc}); "
                "the output directory is as it was"
            ) from None
        finally:
            shutil.rmtree(trash, ignore_errors=True)

    def discard(self) -> None:
        """Remove the staging directory and what it holds; release the lock."""
        if self._tmp is not None:
            shutil.rmtree(self._tmp, ignore_errors=True)
            self._tmp = None
        self._unlock()

    def __enter__(self) -> OutputDir:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.discard()


def jsonable(x):
    """numpy scalars/arrays to plain Python; non-finite floats to None (JSON has no NaN)."""
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, (np.floating, float)):
        v = float(x)
        return v if np.isfinite(v) else None
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x

"""Fuzz target over every reader of the product (hypothesis as the input generator).

Run for a bounded time::

    python tests/fuzz_readers.py --seconds 60 --seed 0

Inputs are valid seed files (waypoint CSV, trajectory CSV, job TOML, robot TOML, URDF, STL/OBJ
mesh) changed by random byte-level mutations (replace a span by an awkward token, insert random
bytes, delete, duplicate or repeat lines, truncate) and by typed mutations (a TOML value of the
wrong type or out of range, a CSV cell replaced).  Each input goes to its reader; the contract:

* the reader returns, and what it returns is finite (a robot whose FK is NaN is a crash), or
* it raises :class:`robots.errors.InputError` with a non-empty message (or another
  :class:`robots.errors.SprayplanError`, e.g. InfeasibleError for a pattern out of reach, which
  the CLI maps to exit 1 with a message);

anything else (another exception, a hang of more than :data:`INPUT_TIMEOUT_S`) is a crash.
The script prints how many inputs it tried and how many crashed; crashing inputs are written
to ``--crash-dir`` (with the traceback) to become regression tests.  Exit status 1 on a crash.

The seeds live in ``tests/fuzz_seeds.py``, the strategies in ``tests/fuzz_inputs.py`` (shared with
``tests/test_properties.py``); this module is the target and its driver.
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import sys
import tempfile
import time
import traceback
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:  # run as a script: make the repository importable
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
from hypothesis import HealthCheck, Phase, given, settings  # noqa: E402
from hypothesis import seed as hseed  # noqa: E402

from tests.fuzz_inputs import (  # noqa: E402
    CELL_VALUES,
    TOKENS,
    TOML_VALUES,
    any_input,
    byte_mutation,
    csv_mutation,
    dump_toml,
    toml_mutation,
)
from tests.fuzz_seeds import (  # noqa: E402
    EXT,
    JOBS,
    KINDS,
    MESH_EXT,
    OBJ,
    ROBOTS,
    SEEDS,
    STL_ASCII,
    STL_BINARY,
    TRAJECTORY,
    URDF,
    URDF_TOML,
    WAYPOINTS,
    WAYPOINTS_PLAIN,
    write_support,
)

#: A single input taking longer than this is reported as a hang. assumption: readers take ms.
INPUT_TIMEOUT_S = 20
#: Examples per hypothesis run inside the time budget (the seed changes between runs).
CHUNK = 200


# ----------------------------------------------------------------------------------- target
class Hang(Exception):
    """An input took longer than INPUT_TIMEOUT_S."""


class _Outcomes:
    """What the attempts on one input ended in: ``ok``, ``input_error`` or ``other_error``."""

    def __init__(self) -> None:
        self.seen: list[str] = []

    def attempt(self, fn: Callable[[], None]) -> None:
        """Call ``fn``; a SprayplanError with a message is an outcome, anything else propagates."""
        from robots.errors import InputError, SprayplanError

        try:
            fn()
            self.seen.append("ok")
        except InputError as exc:
            if not str(exc).strip():
                raise AssertionError("InputError without a message") from exc
            self.seen.append("input_error")
        except SprayplanError as exc:  # e.g. a pattern out of reach: InfeasibleError, exit 1
            if not str(exc).strip():
                raise AssertionError(f"{type(exc).__name__} without a message") from exc
            self.seen.append("other_error")

    def verdict(self) -> str:
        """The most telling outcome: an InputError, else another SprayplanError, else ``ok``."""
        for o in ("input_error", "other_error"):
            if o in self.seen:
                return o
        return "ok"


def _read_waypoints(data: bytes, workdir: Path, ext: str, outcomes: _Outcomes) -> None:
    from planner.path.waypoints import read_waypoints_csv

    f = workdir / "in.csv"
    f.write_bytes(data)

    def wp() -> None:
        sp = read_waypoints_csv(f)
        for s in sp.strokes:
            if not (np.isfinite(s.points).all() and np.isfinite(s.axes).all()):
                raise AssertionError("waypoint reader returned non-finite values")

    outcomes.attempt(wp)


def _read_trajectory(data: bytes, workdir: Path, ext: str, outcomes: _Outcomes) -> None:
    from planner.check import check_trajectory, parse_trajectory_csv
    from planner.io.trajio import check_uniform_time, read_trajectory

    f = workdir / "traj.csv"
    f.write_bytes(data)
    robot = _robot("suspended7")

    def own() -> None:
        t, q, qd, qdd = parse_trajectory_csv(f, robot.dof)
        rep = check_trajectory(t, q, qd, qdd, robot)
        if not isinstance(rep.safe, bool):
            raise AssertionError("check returned no verdict")

    def product() -> None:
        t, q, qd, qdd = read_trajectory(f, robot.dof)
        check_uniform_time(t, str(f))

    outcomes.attempt(own)
    outcomes.attempt(product)


def _read_job(data: bytes, workdir: Path, ext: str, outcomes: _Outcomes) -> None:
    from planner.io.job import read_job

    f = workdir / "in.toml"
    f.write_bytes(data)

    def job() -> None:
        j = read_job(f)
        for s in j.path.strokes:
            if not np.isfinite(s.points).all():
                raise AssertionError("job reader returned non-finite points")

    outcomes.attempt(job)


def _read_robot(data: bytes, workdir: Path, ext: str, outcomes: _Outcomes, kind: str) -> None:
    import robots

    if kind == "urdf" and ext == "urdf":
        (workdir / "in.urdf").write_bytes(data)
        f = workdir / "urdf_robot.toml"
        f.write_bytes(URDF_TOML)
    else:
        (workdir / "in.urdf").write_bytes(URDF)
        f = workdir / "robot.toml"
        f.write_bytes(data)

    def rob() -> None:
        r = robots.load(f)
        q = 0.5 * (r.lower + r.upper)
        T = r.fk(q)
        if not np.isfinite(T).all():
            raise AssertionError("robot loaded but its FK at mid-range is not finite")

    outcomes.attempt(rob)


def _read_mesh(data: bytes, workdir: Path, ext: str, outcomes: _Outcomes) -> None:
    from planner.io.job import load_mesh
    from robots.tables import TomlTable

    name = f"in.{ext}"
    (workdir / name).write_bytes(data)

    def mesh() -> None:
        m = load_mesh(workdir, TomlTable({"mesh": name, "unit": "mm"}, str(workdir / "job.toml")))
        if not np.isfinite(m.vertices).all():
            raise AssertionError("mesh loaded with non-finite vertices")

    outcomes.attempt(mesh)


#: The reader of each input kind: ``(data, workdir, ext, outcomes)``; robot and URDF share one.
READERS: dict[str, Callable[[bytes, Path, str, _Outcomes], None]] = {
    "waypoints": _read_waypoints,
    "trajectory": _read_trajectory,
    "job": _read_job,
    "robot": lambda data, workdir, ext, o: _read_robot(data, workdir, ext, o, "robot"),
    "urdf": lambda data, workdir, ext, o: _read_robot(data, workdir, ext, o, "urdf"),
    "mesh": _read_mesh,
}


def run_reader(kind: str, data: bytes, workdir: Path, ext: str | None = None) -> str:
    """Feed ``data`` to the reader of ``kind`` in ``workdir``.

    Returns ``"ok"`` (read, result finite) or ``"input_error"``; raises anything else.  A TOML
    written by :func:`toml_mutation` for ``urdf`` is a robot TOML: it is loaded as kind robot
    with the valid URDF beside it.
    """
    ext = ext or EXT[kind]
    reader = READERS.get(kind)
    if reader is None:
        raise ValueError(kind)
    outcomes = _Outcomes()
    reader(data, workdir, ext, outcomes)
    return outcomes.verdict()


_ROBOT_CACHE: dict[str, Any] = {}


def _robot(name: str) -> Any:
    import robots

    if name not in _ROBOT_CACHE:
        _ROBOT_CACHE[name] = robots.load(name)
    return _ROBOT_CACHE[name]


# ----------------------------------------------------------------------------------- driver
def _crash(kind: str, data: bytes, ext: str, exc: BaseException) -> dict:
    """A crash record: the input, the error line and the traceback (of the exception in flight)."""
    return {
        "kind": kind,
        "ext": ext,
        "data": data,
        "error": f"{type(exc).__name__}: {exc}",
        "traceback": traceback.format_exc(),
    }


def _fuzz_body(
    deadline: float,
    workdir: Path,
    counts: Counter,
    crashes: list[dict],
    use_alarm: bool,
    quiet: bool,
) -> Callable[[], None]:
    """The hypothesis test of one chunk: each drawn input goes to its reader until ``deadline``."""
    import warnings

    @settings(
        max_examples=CHUNK,
        deadline=None,
        database=None,
        phases=[Phase.generate],
        suppress_health_check=list(HealthCheck),
    )
    @given(case=any_input())
    def body(case: tuple[str, bytes, str]) -> None:
        if time.monotonic() > deadline:
            return
        kind, data, ext = case
        counts["tried"] += 1
        counts[kind] += 1
        if use_alarm:
            signal.alarm(INPUT_TIMEOUT_S)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                outcome = run_reader(kind, data, workdir, ext)
            counts[outcome] += 1
        except KeyboardInterrupt:
            raise
        except BaseException as exc:  # noqa: BLE001 - every other exception is a finding
            counts["crash"] += 1
            crash = _crash(kind, data, ext, exc)
            crashes.append(crash)
            if not quiet:
                print(f"CRASH ({kind}): {crash['error'][:200]}", file=sys.stderr)
        finally:
            if use_alarm:
                signal.alarm(0)

    return body


def _run_chunks(body: Callable[[], None], deadline: float, seed: int, quiet: bool) -> None:
    """Run ``body`` chunk after chunk, each with its own hypothesis seed, until ``deadline``."""
    chunk = 0
    devnull = open(os.devnull, "w")
    try:
        while time.monotonic() < deadline:
            saved = sys.stderr
            sys.stderr = devnull if quiet else saved
            try:
                # pinocchio's URDF parser writes its complaints to the C-level stderr; that is
                # noise here, the InputError carries the message
                with _silence_fd(2):
                    hseed(seed * 1_000_003 + chunk)(body)()
            finally:
                sys.stderr = saved
            chunk += 1
    finally:
        devnull.close()


def _write_crashes(crashes: list[dict], crash_dir: Path, seed: int) -> None:
    """Each crashing input and its traceback into ``crash_dir`` (to become regression tests)."""
    crash_dir.mkdir(parents=True, exist_ok=True)
    for i, c in enumerate(crashes):
        base = crash_dir / f"{c['kind']}-{seed}-{i}"
        base.with_suffix("." + c["ext"]).write_bytes(c["data"])
        base.with_suffix(".txt").write_text(c["traceback"])


def fuzz(
    seconds: float, seed: int, crash_dir: Path | None = None, quiet: bool = False
) -> tuple[int, list[dict], Counter]:
    """Run the readers on generated inputs for ``seconds``; return (tried, crashes, counts)."""
    deadline = time.monotonic() + seconds
    counts: Counter = Counter()
    crashes: list[dict] = []
    workdir = Path(tempfile.mkdtemp(prefix="sprayplan-fuzz-"))
    write_support(workdir)
    use_alarm = hasattr(signal, "SIGALRM")

    def on_alarm(signum: int, frame: Any) -> None:  # noqa: ARG001
        raise Hang(f"input took more than {INPUT_TIMEOUT_S} s")

    if use_alarm:
        old = signal.signal(signal.SIGALRM, on_alarm)

    body = _fuzz_body(deadline, workdir, counts, crashes, use_alarm, quiet)
    try:
        _run_chunks(body, deadline, seed, quiet)
    finally:
        if use_alarm:
            signal.signal(signal.SIGALRM, old)
        shutil.rmtree(workdir, ignore_errors=True)
    if crashes and crash_dir is not None:
        _write_crashes(crashes, crash_dir, seed)
    return counts["tried"], crashes, counts


class _silence_fd:
    """Redirect a file descriptor to /dev/null inside a ``with`` block (C-level output)."""

    def __init__(self, fd: int):
        self.fd = fd

    def __enter__(self) -> None:
        sys.stderr.flush()
        self.saved = os.dup(self.fd)
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, self.fd)
        os.close(null)

    def __exit__(self, *exc: Any) -> None:
        sys.stderr.flush()
        os.dup2(self.saved, self.fd)
        os.close(self.saved)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0, help="time budget, s")
    ap.add_argument("--seed", type=int, default=0, help="seed of the input generator")
    ap.add_argument(
        "--crash-dir",
        default="fuzz-crashes",
        help="where crashing inputs are written (only if there are any)",
    )
    args = ap.parse_args(argv)
    if not args.seconds > 0:
        ap.error("--seconds must be > 0")
    t0 = time.monotonic()
    tried, crashes, counts = fuzz(args.seconds, args.seed, Path(args.crash_dir), quiet=True)
    per_kind = ", ".join(f"{k} {counts[k]}" for k in KINDS)
    print(
        f"fuzz_readers: seed {args.seed}, {time.monotonic() - t0:.1f} s: tried {tried} inputs "
        f"({per_kind}); read {counts['ok']}, InputError {counts['input_error']}, other "
        f"SprayplanError {counts['other_error']}; "
        f"crashed {len(crashes)}"
    )
    for c in crashes[:10]:
        print(f"  crash ({c['kind']}): {c['error'][:300]}")
    if crashes:
        print(f"crashing inputs written to {args.crash_dir}/")
    return 1 if crashes else 0


__all__ = [
    "CELL_VALUES",
    "EXT",
    "INPUT_TIMEOUT_S",
    "JOBS",
    "KINDS",
    "MESH_EXT",
    "OBJ",
    "READERS",
    "ROBOTS",
    "SEEDS",
    "STL_ASCII",
    "STL_BINARY",
    "TOKENS",
    "TOML_VALUES",
    "TRAJECTORY",
    "URDF",
    "URDF_TOML",
    "WAYPOINTS",
    "WAYPOINTS_PLAIN",
    "Hang",
    "any_input",
    "byte_mutation",
    "csv_mutation",
    "dump_toml",
    "fuzz",
    "main",
    "run_reader",
    "toml_mutation",
    "write_support",
]


if __name__ == "__main__":
    sys.exit(main())

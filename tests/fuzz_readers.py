"""Fuzz target over every reader of the product (hypothesis as the input generator).

Run through the driver (``make fuzz``; in-process, seeded, resumable: :mod:`tests.fuzz_driver`)::

    python tests/fuzz_driver.py --inputs 1000000 --seed 0 --state fuzz-state.json

Inputs are valid seed files (waypoint CSV, trajectory CSV, job TOML, robot TOML, URDF, STL/OBJ
mesh) changed by random byte-level mutations (replace a span by an awkward token, insert random
bytes, delete, duplicate or repeat lines, truncate) and by typed mutations (a TOML value of the
wrong type or out of range, a CSV cell replaced).  Each input goes to its reader; the contract:

* the reader returns, and what it returns is finite (a robot whose FK is NaN is a crash), or
* it raises :class:`robots.errors.InputError` with a non-empty message (or another
  :class:`robots.errors.SprayplanError`, e.g. InfeasibleError for a pattern out of reach, which
  the CLI maps to exit 1 with a message);

anything else (another exception, a hang of more than :data:`INPUT_TIMEOUT_S`) is a crash.

The seeds live in ``tests/fuzz_seeds.py``, the hypothesis strategies in ``tests/fuzz_inputs.py``
(used by ``tests/test_properties.py``), the fast random mutators and the driver of ``make fuzz``
in ``tests/fuzz_driver.py``, the command-line cases in ``tests/fuzz_cli.py``; this module is the
reader target.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:  # run as a script: make the repository importable
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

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

#: A single input taking longer than this is reported as a hang. assumption: readers take ms
#: (the slowest valid seed about 20 ms on one core, a command with a plot about 1 s); 30 s is a
#: hang, not a slow input on a loaded machine.
INPUT_TIMEOUT_S = 30


# ----------------------------------------------------------------------------------- target
class Hang(BaseException):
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
    "run_reader",
    "toml_mutation",
    "write_support",
]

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

The strategies are shared with ``tests/test_properties.py``.
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import signal
import sys
import tempfile
import time
import traceback
from collections import Counter
from pathlib import Path
from typing import Any

import tomllib

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:  # run as a script: make the repository importable
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
from hypothesis import HealthCheck, Phase, given, settings  # noqa: E402
from hypothesis import seed as hseed  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

#: A single input taking longer than this is reported as a hang. assumption: readers take ms.
INPUT_TIMEOUT_S = 20
#: Examples per hypothesis run inside the time budget (the seed changes between runs).
CHUNK = 200

KINDS = ("waypoints", "trajectory", "job", "robot", "urdf", "mesh")
EXT = {
    "waypoints": "csv",
    "trajectory": "csv",
    "job": "toml",
    "robot": "toml",
    "urdf": "urdf",
    "mesh": "stl",
}

# ----------------------------------------------------------------------------------- seeds
WAYPOINTS = b"""# sprayplan waypoints: fuzz seed (mm)
stroke,x,y,z,nx,ny,nz,speed,gx,gy,gz
0,-800,-100,-1300,-0.70710678,0,-0.70710678,200,0,1,0
0,-800,0,-1300,-0.70710678,0,-0.70710678,200,0,1,0
0,-800,100,-1300,-0.70710678,0,-0.70710678,200,0,1,0
1,-750,100,-1200,-1,0,0,,,,
1,-750,-100,-1200,-1,0,0,,,,
"""
WAYPOINTS_PLAIN = b"""x,y,z,nx,ny,nz
-750,-50,-1300,-1,0,-1
-750,0,-1300,-1,0,-1
-750,50,-1300,-1,0,-1
"""


def _trajectory_seed(dof: int = 7, n: int = 12) -> bytes:
    """A valid trajectory.csv (s, rad) of a slow sine on every joint of suspended7."""
    t = np.arange(n) * 0.004
    w = 2.0
    centre = np.array([3.14, 0.3, 0.1, 1.2, 0.1, 0.5, 0.2])[:dof]
    q = centre + 0.01 * np.sin(w * t)[:, None]
    qd = np.broadcast_to(0.01 * w * np.cos(w * t)[:, None], q.shape)
    qdd = np.broadcast_to(-0.01 * w * w * np.sin(w * t)[:, None], q.shape)
    head = (
        ["t"]
        + [f"q{i + 1}" for i in range(dof)]
        + [f"qd{i + 1}" for i in range(dof)]
        + [f"qdd{i + 1}" for i in range(dof)]
    )
    rows = [",".join(f"{v:.17g}" for v in row) for row in np.column_stack([t, q, qd, qdd])]
    return (
        "# sprayplan trajectory; robot=suspended7\n"
        + ",".join(head)
        + "\n"
        + "\n".join(rows)
        + "\n"
    ).encode()


TRAJECTORY = _trajectory_seed()
JOBS = [
    b"""robot = "suspended7"
path = "ok.csv"
speed = 200.0
redundancy = "fixed"
rate = 250.0
[path_options]
spacing = 2.0
corner_rule = "blend"
blend_radius = 10.0
corner_angle = 20.0
[weights]
indicator = 1.0
rate = 0.01
accel = 0.0001
[limits]
velocity_scale = 0.9
acceleration_scale = 0.8
""",
    b"""robot = "suspended7"
speed = 150
[pattern]
kind = "circle"
start = [-750.0, -100.0, -1300.0]
radius = 100.0
center_dir = [0.0, 1.0, 0.0]
normal = [0.70710678, 0.0, 0.70710678]
axis = [-0.70710678, 0.0, -0.70710678]
""",
    b"""robot = "suspended7"
speed = 150
[pattern]
kind = "rectangle"
start = [-900.0, 0.0, -1500.0]
width = 200.0
height = 200.0
""",
    b"""robot = "suspended7"
speed = 300
[pattern]
kind = "raster_plane"
origin = [-1000.0, -200.0, -1500.0]
u = [0.0, 1.0, 0.0]
v = [0.0, 0.0, 1.0]
length_u = 400.0
length_v = 300.0
spacing = 50.0
standoff = 200.0
""",
    b"""robot = "ok_robot.toml"
speed = 100
[pattern]
kind = "raster_mesh"
mesh = "ok.stl"
unit = "mm"
direction = [0.0, 0.0, -1.0]
spacing = 40.0
standoff = 150.0
position = [-900.0, 0.0, -1700.0]
rpy = [0.0, 0.0, 0.0]
""",
]
ROBOTS = [
    (ROOT / "robots" / f"{n}.toml").read_bytes()
    for n in ("suspended7", "puma-rail", "rv2fb-rail", "spray6")
]
ROBOTS.append(b"""kind = "srs"
l_bs = 0.4
l_se = 0.7
l_ew = 0.5
l_wt = 0.3
lower = [-3, -2, -3, -2, -3, -2, -3]
upper = [3, 2, 3, 2, 3, 2, 3]
velocity = 1.5
[tool]
xyz = [0.0, 0.0, 0.1]
[[capsule]]
frame = 3
p0 = [0.0, 0.0, 0.0]
p1 = [0.0, 0.0, 0.7]
radius = 0.07
[rail]
lower = -1.0
upper = 1.0
velocity = 0.5
acceleration = 1.0
jerk = 10.0
""")
URDF = b"""<?xml version="1.0"?>
<robot name="two">
  <link name="base"/>
  <link name="l1"><inertial><mass value="2.0"/><origin xyz="0 0 0.1"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="tool"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="1"/></joint>
</robot>
"""
URDF_TOML = b'kind = "urdf"\nurdf = "in.urdf"\ntcp_frame = "tool"\n'
STL_ASCII = b"""solid tet
facet normal 0 0 -1
 outer loop
  vertex 0 0 0
  vertex 100 0 0
  vertex 0 100 0
 endloop
endfacet
facet normal 0 -1 0
 outer loop
  vertex 0 0 0
  vertex 0 0 100
  vertex 100 0 0
 endloop
endfacet
facet normal -1 0 0
 outer loop
  vertex 0 0 0
  vertex 0 100 0
  vertex 0 0 100
 endloop
endfacet
facet normal 1 1 1
 outer loop
  vertex 100 0 0
  vertex 0 0 100
  vertex 0 100 0
 endloop
endfacet
endsolid tet
"""


def _binary_stl() -> bytes:
    """The tetrahedron above as a binary STL (80-byte header, count, 50 bytes per facet)."""
    import struct

    tris = [
        ((0, 0, -1), (0, 0, 0), (100, 0, 0), (0, 100, 0)),
        ((0, -1, 0), (0, 0, 0), (0, 0, 100), (100, 0, 0)),
        ((-1, 0, 0), (0, 0, 0), (0, 100, 0), (0, 0, 100)),
        ((1, 1, 1), (100, 0, 0), (0, 0, 100), (0, 100, 0)),
    ]
    out = b"binary tet".ljust(80, b" ") + struct.pack("<I", len(tris))
    for tri in tris:
        out += struct.pack("<12fH", *[c for v in tri for c in v], 0)
    return out


STL_BINARY = _binary_stl()
OBJ = b"v 0 0 0\nv 100 0 0\nv 0 100 0\nv 0 0 100\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
SEEDS: dict[str, list[bytes]] = {
    "waypoints": [WAYPOINTS, WAYPOINTS_PLAIN],
    "trajectory": [TRAJECTORY],
    "job": JOBS,
    "robot": ROBOTS,
    "urdf": [URDF],
    "mesh": [STL_ASCII, STL_BINARY, OBJ],
}
MESH_EXT = {STL_ASCII: "stl", STL_BINARY: "stl", OBJ: "obj"}


def write_support(workdir: Path) -> None:
    """Valid helper files the seeds refer to (ok.csv, ok.stl, ok_robot.toml)."""
    (workdir / "ok.csv").write_bytes(WAYPOINTS_PLAIN)
    (workdir / "ok.stl").write_bytes(STL_ASCII)
    (workdir / "ok_robot.toml").write_bytes(ROBOTS[0])


# ----------------------------------------------------------------------------------- strategies
#: Awkward tokens: non-numbers, non-finite and huge numbers, separators, quotes, brackets, NUL,
#: invalid UTF-8, very long fields.
TOKENS = [
    b"nan",
    b"inf",
    b"-inf",
    b"1e999",
    b"-1e999",
    b"1e308",
    b"-0",
    b"0",
    b"",
    b",",
    b",,",
    b'"',
    b"'",
    b"[",
    b"]",
    b"{",
    b"}",
    b"=",
    b"\n",
    b"\r\n",
    b"\x00",
    b"\xff\xfe",
    b"\xc3",
    b"9" * 400,
    b"-1",
    b"1.5",
    b"true",
    b"[1, 2]",
    b"{a = 1}",
    b'"x"',
    b"#",
    "\u00e9".encode(),
    b"\t",
    b" ",
    b"0x10",
    b"1_000",
    b"+",
    b".",
    b"e",
    b"1e-320",
    b"NaN",
    b"[[x]]",
    b"[x]",
    b"solid",
    b"facet",
    b"vertex 1 2",
    b"<",
    b">",
    b"</robot>",
    b"<joint",
    b'"""',
    b"9223372036854775808",
    b"-9223372036854775809",
    b"1" * 200_000,
]


@st.composite
def byte_mutation(draw: Any, kind: str) -> tuple[str, bytes, str]:
    """A seed of ``kind`` changed by 1-4 random byte-level edits."""
    seed = draw(st.sampled_from(SEEDS[kind]))
    ext = MESH_EXT.get(seed, EXT[kind])
    data = bytearray(seed)
    for _ in range(draw(st.integers(1, 4))):
        op = draw(
            st.sampled_from(
                [
                    "token",
                    "token",
                    "token",
                    "insert",
                    "delete",
                    "dup_line",
                    "del_line",
                    "repeat_line",
                    "truncate",
                    "swap_lines",
                ]
            )
        )
        n = len(data)
        pos = draw(st.integers(0, max(n - 1, 0)))
        if op == "token":
            span = draw(st.integers(0, 12))
            data[pos : pos + span] = draw(st.sampled_from(TOKENS))
        elif op == "insert":
            data[pos:pos] = draw(st.binary(min_size=1, max_size=16))
        elif op == "delete":
            del data[pos : pos + draw(st.integers(1, 64))]
        elif op == "truncate":
            del data[pos:]
        else:
            lines = bytes(data).split(b"\n")
            if not lines:
                continue
            i = draw(st.integers(0, len(lines) - 1))
            if op == "dup_line":
                lines.insert(i, lines[i])
            elif op == "del_line":
                del lines[i]
            elif op == "repeat_line":
                lines[i : i + 1] = [lines[i]] * draw(st.sampled_from([2, 10, 1000]))
            else:
                j = draw(st.integers(0, len(lines) - 1))
                lines[i], lines[j] = lines[j], lines[i]
            data = bytearray(b"\n".join(lines))
    return kind, bytes(data), ext


def _toml_value(v: Any) -> str:
    """TOML text of a value (floats keep nan/inf; dicts inline)."""
    import json

    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return (
            "{" + ", ".join(f"{json.dumps(str(k))} = {_toml_value(x)}" for k, x in v.items()) + "}"
        )
    raise TypeError(type(v))


def dump_toml(data: dict, prefix: str = "") -> str:
    """A minimal TOML writer (tables, arrays of tables, inline values) for the fuzz inputs."""
    import json

    lines, tables = [], []
    for k, v in data.items():
        key = json.dumps(str(k))
        if isinstance(v, dict) and v:
            tables.append((f"{prefix}{key}", v, False))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            tables.append((f"{prefix}{key}", v, True))
        else:
            lines.append(f"{key} = {_toml_value(v)}")
    out = "\n".join(lines) + ("\n" if lines else "")
    for name, v, many in tables:
        for item in v if many else [v]:
            out += f"\n[[{name}]]\n" if many else f"\n[{name}]\n"
            out += (
                dump_toml(item, prefix=name + ".")
                if any(isinstance(x, dict) for x in item.values())
                else dump_toml(item)
            )
    return out


def _finite_or_not(allow_weird: bool = True) -> st.SearchStrategy:
    return st.floats(allow_nan=allow_weird, allow_infinity=allow_weird, width=64)


TOML_VALUES = st.one_of(
    st.integers(-(2**63), 2**63 - 1),
    st.sampled_from([0, -1, 1, 2, 7, 1000000]),
    _finite_or_not(),
    st.sampled_from([0.0, -0.0, 1e-300, 1e300, -5.0, 0.5]),
    st.text(max_size=12),
    st.sampled_from(["", "suspended7", "qp", "circle", "shell", "\x00"]),
    st.booleans(),
    st.lists(_finite_or_not(), max_size=8),
    st.lists(st.integers(-10, 10), max_size=8),
    st.lists(st.text(max_size=3), max_size=3),
    st.dictionaries(st.text(max_size=5), st.integers(-3, 3), max_size=2),
)


def _paths(d: Any, prefix: tuple = ()) -> list[tuple]:
    out = []
    if isinstance(d, dict):
        for k, v in d.items():
            out.append(prefix + (k,))
            out.extend(_paths(v, prefix + (k,)))
    elif isinstance(d, list):
        for i, v in enumerate(d):
            if isinstance(v, dict):
                out.extend(_paths(v, prefix + (i,)))
    return out


@st.composite
def toml_mutation(draw: Any, kind: str) -> tuple[str, bytes, str]:
    """A TOML seed of ``kind`` with 1-3 keys set to random values, deleted or added."""
    seeds = SEEDS[kind] if kind != "urdf" else [URDF_TOML]
    data = tomllib.loads(draw(st.sampled_from(seeds)).decode())
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(data)
        op = draw(st.sampled_from(["set", "set", "set", "delete", "add"]))
        if not paths:
            op = "add"
        if op == "add":
            data[draw(st.text(min_size=1, max_size=8))] = draw(TOML_VALUES)
            continue
        path = draw(st.sampled_from(paths))
        parent = data
        for p in path[:-1]:
            parent = parent[p]
        if op == "delete":
            del parent[path[-1]]
        else:
            parent[path[-1]] = draw(TOML_VALUES)
    ext = "toml"
    return ("job" if kind == "job" else "robot"), dump_toml(data).encode(), ext


CELL_VALUES = st.one_of(
    st.sampled_from(
        [
            "abc",
            "nan",
            "inf",
            "-inf",
            "1e999",
            "",
            "0",
            "-0",
            "1e308",
            "1e-320",
            "1e300",
            "-1e300",
            "0x1p3",
            " ",
            '"1"',
            "1,2",
            "--1",
            "1e6",
            "1e7",
        ]
    ),
    st.floats(allow_nan=True, allow_infinity=True, width=64).map(repr),
    st.integers(-(10**30), 10**30).map(str),
    st.text(max_size=6),
)


@st.composite
def csv_mutation(draw: Any, kind: str) -> tuple[str, bytes, str]:
    """A CSV seed of ``kind`` with 1-3 cells replaced by awkward values."""
    text = draw(st.sampled_from(SEEDS[kind])).decode()
    lines = text.splitlines()
    for _ in range(draw(st.integers(1, 3))):
        i = draw(st.integers(0, len(lines) - 1))
        cells = lines[i].split(",")
        j = draw(st.integers(0, len(cells) - 1))
        cells[j] = draw(CELL_VALUES)
        lines[i] = ",".join(cells)
    return kind, ("\n".join(lines) + "\n").encode(), "csv"


def any_input() -> st.SearchStrategy:
    """Every kind, every mutation family."""
    parts = [byte_mutation(k) for k in KINDS]
    parts += [toml_mutation(k) for k in ("job", "robot", "urdf")]
    parts += [csv_mutation(k) for k in ("waypoints", "trajectory")]
    return st.one_of(*parts)


# ----------------------------------------------------------------------------------- target
class Hang(Exception):
    """An input took longer than INPUT_TIMEOUT_S."""


def run_reader(kind: str, data: bytes, workdir: Path, ext: str | None = None) -> str:
    """Feed ``data`` to the reader of ``kind`` in ``workdir``.

    Returns ``"ok"`` (read, result finite) or ``"input_error"``; raises anything else.  A TOML
    written by :func:`toml_mutation` for ``urdf`` is a robot TOML: it is loaded as kind robot
    with the valid URDF beside it.
    """
    import robots
    from planner.check import check_trajectory, parse_trajectory_csv
    from planner.io.job import _T, load_mesh, read_job
    from planner.io.trajio import check_uniform_time, read_trajectory
    from planner.path.waypoints import read_waypoints_csv
    from robots.errors import InputError, SprayplanError

    ext = ext or EXT[kind]
    outcomes = []

    def attempt(fn) -> None:
        try:
            fn()
            outcomes.append("ok")
        except InputError as exc:
            if not str(exc).strip():
                raise AssertionError("InputError without a message") from exc
            outcomes.append("input_error")
        except SprayplanError as exc:  # e.g. a pattern out of reach: InfeasibleError, exit 1
            if not str(exc).strip():
                raise AssertionError(f"{type(exc).__name__} without a message") from exc
            outcomes.append("other_error")

    if kind == "waypoints":
        f = workdir / "in.csv"
        f.write_bytes(data)

        def wp() -> None:
            sp = read_waypoints_csv(f)
            for s in sp.strokes:
                if not (np.isfinite(s.points).all() and np.isfinite(s.axes).all()):
                    raise AssertionError("waypoint reader returned non-finite values")

        attempt(wp)
    elif kind == "trajectory":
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

        attempt(own)
        attempt(product)
    elif kind == "job":
        f = workdir / "in.toml"
        f.write_bytes(data)

        def job() -> None:
            j = read_job(f)
            for s in j.path.strokes:
                if not np.isfinite(s.points).all():
                    raise AssertionError("job reader returned non-finite points")

        attempt(job)
    elif kind in ("robot", "urdf"):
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

        attempt(rob)
    elif kind == "mesh":
        name = f"in.{ext}"
        (workdir / name).write_bytes(data)

        def mesh() -> None:
            m = load_mesh(workdir, _T({"mesh": name, "unit": "mm"}, str(workdir / "job.toml")))
            if not np.isfinite(m.vertices).all():
                raise AssertionError("mesh loaded with non-finite vertices")

        attempt(mesh)
    else:
        raise ValueError(kind)
    for o in ("input_error", "other_error"):
        if o in outcomes:
            return o
    return "ok"


_ROBOT_CACHE: dict[str, Any] = {}


def _robot(name: str):
    import robots

    if name not in _ROBOT_CACHE:
        _ROBOT_CACHE[name] = robots.load(name)
    return _ROBOT_CACHE[name]


# ----------------------------------------------------------------------------------- driver
def fuzz(
    seconds: float, seed: int, crash_dir: Path | None = None, quiet: bool = False
) -> tuple[int, list[dict], Counter]:
    """Run the readers on generated inputs for ``seconds``; return (tried, crashes, counts)."""
    import warnings

    deadline = time.monotonic() + seconds
    counts: Counter = Counter()
    crashes: list[dict] = []
    workdir = Path(tempfile.mkdtemp(prefix="sprayplan-fuzz-"))
    write_support(workdir)
    use_alarm = hasattr(signal, "SIGALRM")

    def on_alarm(signum, frame):  # noqa: ARG001
        raise Hang(f"input took more than {INPUT_TIMEOUT_S} s")

    if use_alarm:
        old = signal.signal(signal.SIGALRM, on_alarm)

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
            crash = {
                "kind": kind,
                "ext": ext,
                "data": data,
                "error": f"{type(exc).__name__}: {exc}",
                "traceback": traceback.format_exc(),
            }
            crashes.append(crash)
            if not quiet:
                print(f"CRASH ({kind}): {crash['error'][:200]}", file=sys.stderr)
        finally:
            if use_alarm:
                signal.alarm(0)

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
        if use_alarm:
            signal.signal(signal.SIGALRM, old)
        shutil.rmtree(workdir, ignore_errors=True)
    if crashes and crash_dir is not None:
        crash_dir.mkdir(parents=True, exist_ok=True)
        for i, c in enumerate(crashes):
            base = crash_dir / f"{c['kind']}-{seed}-{i}"
            base.with_suffix("." + c["ext"]).write_bytes(c["data"])
            base.with_suffix(".txt").write_text(c["traceback"])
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


if __name__ == "__main__":
    sys.exit(main())

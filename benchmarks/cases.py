"""Benchmark cases: reproducible spray paths from fixed seeds, one robot and one TCP speed each.

Every case is rebuilt from its name (:func:`build_case`), so worker processes receive names, not
paths, and two runs on two machines benchmark the same samples.  Groups:

``s000-rectangle``, ``s000-circle``
    Seed 000 Table 7 shapes on ``suspended7`` (:func:`planner.patterns.rectangle`, ``circle``).
``s002-puma-rail``
    Seed 002 Sec. 5-style path on ``puma-rail``: with the rail at 0 it passes near the base axis
    (Fig. 4a), then runs to the workspace edge and out of reach (Fig. 7a); the path
    ``tests/test_planner.py`` plans too, at 0.25 m/s.
``s002-rv2fb-rail``
    The same kind of path scaled into the RV-2FB-D's small reach (seed 002 Table 2), which a
    stationary conveyor cannot follow (joint limit near the base axis, then the workspace edge);
    at seed 002 Sec. 6.3's 25 mm/s.
``random-<robot>``
    Smooth random strokes inside each robot's workspace (seeded generator; a stroke is kept only
    if closed-form IK reaches every sample within the joint limits for some redundancy value).
``shell``
    The bundled shell raster (:func:`planner.patterns.shell_raster`) on ``suspended7``.
``s001-line``, ``s001-circle``
    Seed 001's back-and-forth line and circle (:mod:`planner.sim.seed001` geometry) on ``spray6``, as
    spray strokes at the seed's mean TCP speed over its 2 s.
``urdf-spray6``
    spray6 described by a URDF (``examples/spray6_urdf.toml``), which the loader finds to be
    a UR-type arm and solves in closed form; random-spray6's strokes (issue 16's URDF case).
``corners-rectangle``, ``corners-serpentine``
    Corner-rich single strokes on ``suspended7`` at 300 mm/s (issue 17): the seed 000 Table 7
    rectangle with its four sharp corners, and a 600 x 400 mm serpentine raster at 50 mm pitch as
    one stroke (34 sharp corners).  With ``shell`` they are :data:`CORNER_CASES`, the cases the
    planner's per-sample time target applies to.

Besides the cases, the planner scaling paths (:func:`scaling_path`: copies of a 1 m circle or a
1 m square) and the long single strokes (:func:`helix_path`).

Units: SI (m, m/s, rad).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

import robots
from planner.path import SprayPath, make_stroke, patterns, resample
from planner.path.poses import tcp_poses
from planner.sim.seed001 import (
    SEED001_CIRCLE_CENTER,
    SEED001_CIRCLE_RADIUS,
    SEED001_DURATION_S,
    SEED001_LINE,
    SEED001_TOOL_ROTATION,
)
from robots.errors import InputError
from robots.model import Robot

__all__ = [
    "Case",
    "SEED",
    "case_names",
    "build_case",
    "seed002_puma_path",
    "seed002_rv2fb_path",
    "random_strokes",
    "seed001_paths",
    "scaling_path",
    "serpentine_path",
    "helix_path",
    "reachable",
    "CORNER_CASES",
    "SCALING_SHAPES",
]

#: Base seed of every random draw of the suite (mixed with a per-robot stream number).
#: assumption: any fixed value; fixed so that runs on different days compare the same paths.
SEED = 20_260_006

#: TCP speed on suspended7. assumption: 200 mm/s, a typical air-spray traverse speed (seed 000
#: gives no speed; the same value as tests/test_planner.py and planner/examples/shell.toml).
SPEED_S7 = 0.2
#: TCP speed of the seed 002 simulation path: 0.25 m/s (tests/test_planner.py; seed 002 Sec. 5
#: uses 0.5 m/s with its own rail speed, which the bundled rail's relay speed 0.25 m/s cannot
#: keep up with - assumption).
SPEED_PUMA = 0.25
SPEED_RV2FB = 0.025  # seed 002 Sec. 6.3: TCP speed 25 mm/s
#: TCP speed on spray6 for random strokes. assumption: 250 mm/s.
SPEED_SPRAY6 = 0.25
#: TCP speed of the corner-rich cases: 300 mm/s (issue 17: "a 500 x 500 mm rectangle with sharp
#: corners, one stroke ... at 300 mm/s").
SPEED_CORNERS = 0.3
#: The serpentine raster: width along the passes, height across them, pass pitch (m); issue 17
#: ("a serpentine raster 600 x 400 mm, 50 mm pitch, as one stroke").
SERPENTINE = (0.6, 0.4, 0.05)
#: The cases the planner's per-sample time target applies to (corner-rich, issue 17).
CORNER_CASES = ("corners-rectangle", "corners-serpentine", "shell")
#: The URDF description of spray6 (examples/), which the loader solves in closed form.
URDF_SPRAY6 = Path(__file__).resolve().parents[1] / "examples" / "spray6_urdf.toml"
#: Shapes of the scaling paths (copies of a 1 m stroke each).
SCALING_SHAPES = ("circle", "square")

#: Stroke lengths of the random strokes per robot (m).  assumption: about a third of each arm's
#: reach (suspended7 1.28 m, puma-rail 1.0 m, rv2fb-rail 0.5 m, spray6 0.52 m).
RANDOM_LENGTH = {
    "suspended7": (0.3, 0.5),
    "puma-rail": (0.3, 0.5),
    "rv2fb-rail": (0.12, 0.2),
    "spray6": (0.15, 0.25),
    "irb2400": (0.3, 0.5),  # assumption: reach 1.55 m
    "kr6r700": (0.15, 0.25),  # assumption: reach 0.7 m
}
RANDOM_SPEED = {
    "suspended7": SPEED_S7,
    "puma-rail": SPEED_PUMA,
    "rv2fb-rail": SPEED_RV2FB,
    "spray6": SPEED_SPRAY6,
    "irb2400": SPEED_S7,  # assumption: the same 200 mm/s air-spray traverse as suspended7
    "kr6r700": SPEED_S7,  # assumption: as above
}
#: Stream of each robot's random case: the first four keep the numbers they had before the OPW arms
#: were bundled (their place in the sorted names), so earlier suite results stay comparable.
_LEGACY_STREAMS = {"puma-rail": 1, "rv2fb-rail": 2, "spray6": 3, "suspended7": 4}


def _random_stream(name: str) -> int:
    """The seeded stream of robot ``name``'s random case (legacy number, else after them)."""
    if name in _LEGACY_STREAMS:
        return _LEGACY_STREAMS[name]
    others = [n for n in robots.bundled_names() if n not in _LEGACY_STREAMS]
    return len(_LEGACY_STREAMS) + 1 + others.index(name)


#: Random strokes per robot (full suite, --quick).  assumption: enough to show a spread.
RANDOM_COUNT = (6, 2)
#: Largest tilt of the spray axis along a random stroke. assumption: 15 deg.
RANDOM_TILT_DEG = 15.0
#: Share of each joint's range the random start configurations are drawn from (centred).
#: assumption: 60 % keeps the start away from the limits so that the stroke can be followed.
RANDOM_RANGE_SHARE = 0.6
#: Redundancy values tried by the reachability check (per robot with redundancy).
REACH_GRID = 16


@dataclass(frozen=True)
class Case:
    """One benchmark case.

    Attributes
    ----------
    name : str
    robot : str
        Bundled robot name.
    path : SprayPath
    speed : float
        Commanded TCP speed, m/s.
    group : str
        ``seed000``, ``seed002``, ``random``, ``shell`` or ``seed001``.
    description : str
    """

    name: str
    robot: str
    path: SprayPath
    speed: float
    group: str
    description: str


def case_names(quick: bool = False) -> list[str]:
    """Names of the suite's cases (the same names in quick and full mode; quick cases are shorter)."""
    del quick  # every case runs in both modes; --quick shortens the random and shell cases
    return (
        ["s000-rectangle", "s000-circle", "s002-puma-rail", "s002-rv2fb-rail"]
        + [f"random-{name}" for name in robots.bundled_names()]
        + ["shell", "s001-line", "s001-circle", "corners-rectangle", "corners-serpentine"]
        + ["urdf-spray6"]
    )


# ----------------------------------------------------------------------------- seed 002 paths
def _spline_stroke(P: np.ndarray, n: int, source: str) -> SprayPath:
    """A C2 spline through waypoints ``P`` (m), sampled at ``n`` points, tool pointing down."""
    u = np.linspace(0.0, 1.0, len(P))
    pts = CubicSpline(u, P)(np.linspace(0.0, 1.0, n))
    return SprayPath((make_stroke(pts, np.tile([0.0, 0.0, -1.0], (n, 1)), source=source),), source)


def seed002_puma_path() -> SprayPath:
    """Seed 002 Sec. 5-style path for puma-rail (waypoints in m; tests/test_planner.py plans it too).

    With the rail at 0 it passes near the base axis (seed 002 Fig. 4a: the wrist point over the
    base axis, J2), then runs to the workspace edge and out of reach (Fig. 7a, J4).
    """
    # assumption: the seed 002 scenario that tests/test_planner.py plans (tool down, z 0.3 m)
    P = np.array(
        [
            [0.7, 0.45, 0.3],
            [0.35, 0.2, 0.3],
            [0.0, 0.03, 0.3],
            [-0.4, 0.3, 0.3],
            [-0.9, 0.5, 0.3],
            [-1.3, 0.35, 0.3],
        ]
    )
    return _spline_stroke(P, 400, "s002-puma-rail")


def seed002_rv2fb_path() -> SprayPath:
    """The puma-rail path scaled into the RV-2FB-D's reach, needing the conveyor (m).

    The RV-2FB-D reaches about L2 + L3 ~ 0.23 + 0.275 m from its shoulder at L1 = 0.295 m (seed 002
    Table 2), a little more than a third of the simulation arm's 1.0 m; the conveyor moves the base
    within [-0.3, 0.4] m (seed 002 Sec. 6.3).  With the conveyor at 0 the arm folds into the q3
    limit near the base axis, and the far end (x = -0.52 m) lies beyond the reach.
    """
    # assumption: 0.4 x the puma-rail waypoints in x and y, TCP 0.2 m above the base (tool down,
    # wrist 0.27 m up, just below the shoulder)
    P = np.array([[0.7, 0.45], [0.35, 0.2], [0.0, 0.03], [-0.4, 0.3], [-0.9, 0.5], [-1.3, 0.35]])
    P = np.column_stack([0.4 * P, np.full(len(P), 0.2)])
    return _spline_stroke(P, 300, "s002-rv2fb-rail")


# ----------------------------------------------------------------------------- seed 001 paths
def seed001_paths() -> dict[str, tuple[SprayPath, float]]:
    """Seed 001's line and circle as spray strokes for spray6: ``{name: (path, speed m/s)}``.

    Geometry from :mod:`planner.sim.seed001` (``SEED001_LINE``, ``SEED001_CIRCLE_*``), gun pointing
    down.  The back-and-forth line is two strokes (out, back: a reversal is a stop anyway).  Speed:
    the seed trajectories' mean TCP speed over their 2 s (seed 001 Sec. 5.2), here held constant.
    """
    a, b = np.array(SEED001_LINE[0]), np.array(SEED001_LINE[1])
    down = SEED001_TOOL_ROTATION[:, 2]
    line = SprayPath(
        (
            make_stroke(np.stack([a, b]), down, source="s001-line out"),
            make_stroke(np.stack([b, a]), down, source="s001-line back"),
        ),
        "s001-line",
    )
    v_line = 2.0 * float(np.linalg.norm(b - a)) / SEED001_DURATION_S
    c = np.array(SEED001_CIRCLE_CENTER)
    r = SEED001_CIRCLE_RADIUS
    n = 400  # assumption: 1.6 mm chords; the resampling spline makes the circle exact to ~1e-12 m
    phi = np.linspace(0.0, 2.0 * math.pi, n + 1)
    pts = c + r * np.stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)], axis=1)
    pts[-1] = pts[0]
    circle = SprayPath((make_stroke(pts, down, source="s001-circle"),), "s001-circle")
    v_circle = 2.0 * math.pi * r / SEED001_DURATION_S
    return {"s001-line": (line, v_line), "s001-circle": (circle, v_circle)}


# ----------------------------------------------------------------------------- random strokes
def reachable(robot: Robot, path: SprayPath, speed: float, spacing: float = 0.005) -> bool:
    """Whether closed-form IK reaches every sample of every stroke within the joint limits.

    Each sample (resampled at ``spacing``, m) must have a solution on some branch for at least one
    of :data:`REACH_GRID` redundancy values (any value for robots without redundancy).
    """
    for stroke in path.strokes:
        st = resample(stroke, spacing, default_speed=speed)
        T = tcp_poses(st.points, st.axes, st.x_axis)
        if robot.redundancy is None:
            values: list = [None]
        else:
            lo, hi = robot.redundancy_range
            values = list(np.linspace(lo, hi, REACH_GRID))
        ok = np.zeros(T.shape[0], dtype=bool)
        for r in values:
            q = robot.ik_all(T, r)
            ok |= (~np.isnan(q).any(axis=-1)).any(axis=-1)
            if ok.all():
                break
        if not ok.all():
            return False
    return True


def _rotate(v: np.ndarray, axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rodrigues rotation of the vector ``v`` (3,) about the unit ``axis`` by ``angle`` (N,)."""
    c, s = np.cos(angle)[:, None], np.sin(angle)[:, None]
    return v * c + np.cross(axis, v) * s + axis * (axis @ v) * (1.0 - c)


def _random_stroke(robot: Robot, rng: np.random.Generator, length: float, source: str):
    """One smooth random stroke starting at the TCP of a random configuration (m)."""
    lo, hi = robot.lower, robot.upper
    share = RANDOM_RANGE_SHARE
    q = lo + (0.5 * (1.0 - share) + share * rng.random(robot.dof)) * (hi - lo)
    T0 = robot.fk(q)
    p0, a0 = T0[:3, 3], T0[:3, 2]
    # three legs of a gently turning walk across the part (perpendicular to the spray axis)
    d = rng.normal(size=3)
    pts = [p0]
    for _ in range(3):
        d = d - (d @ a0) * a0
        d /= np.linalg.norm(d)
        pts.append(pts[-1] + d * length / 3.0)
        d = d + 0.6 * rng.normal(size=3)  # assumption: turns of up to ~40 deg between legs
    u = np.linspace(0.0, 1.0, 4)
    n = max(40, int(math.ceil(length / 0.005)))  # assumption: 5 mm input chords
    uu = np.linspace(0.0, 1.0, n)
    P = CubicSpline(u, np.array(pts), bc_type="natural")(uu)
    tilt_axis = rng.normal(size=3)
    tilt_axis -= (tilt_axis @ a0) * a0
    tilt_axis /= np.linalg.norm(tilt_axis)
    tilt = math.radians(RANDOM_TILT_DEG) * (2.0 * rng.random() - 1.0)
    axes = _rotate(a0, tilt_axis, tilt * uu)
    return make_stroke(P, axes, source=source)


def random_strokes(robot: Robot, count: int, stream: int, max_tries: int = 400) -> SprayPath:
    """``count`` reachable random smooth strokes for ``robot`` from the seeded stream ``stream``.

    Raises
    ------
    InputError
        Fewer than ``count`` reachable strokes found in ``max_tries`` draws.
    """
    rng = np.random.default_rng([SEED, stream])
    lo, hi = RANDOM_LENGTH.get(robot.name, (0.2, 0.4))
    speed = RANDOM_SPEED.get(robot.name, 0.2)
    strokes = []
    for _ in range(max_tries):
        length = float(lo + (hi - lo) * rng.random())
        st = _random_stroke(robot, rng, length, f"random-{robot.name} #{len(strokes) + 1}")
        if reachable(robot, SprayPath((st,), "candidate"), speed):
            strokes.append(st)
            if len(strokes) == count:
                return SprayPath(tuple(strokes), f"random-{robot.name}")
    raise InputError(
        f"found only {len(strokes)} reachable random strokes in {max_tries} draws, "
        f"expected {count}",
        where=f"random-{robot.name}",
    )


# ----------------------------------------------------------------------------- scaling
_S2 = math.sqrt(0.5)
#: Seed 000 Table 7's rectangle panel (planner.path.patterns.rectangle defaults): in-plane
#: directions u, v and the spray axis; the rectangle's centre (m).
_PANEL_U, _PANEL_V = np.array([0.0, -1.0, 0.0]), np.array([-_S2, 0.0, _S2])
_PANEL_AXIS = np.array([-_S2, 0.0, -_S2])
_PANEL_CENTRE = np.array([-0.900, 0.250, -1.700]) + 0.25 * (_PANEL_U + _PANEL_V)
#: Seed 000 Table 7's circle: centre (start [-750, -400, -1400] mm + radius 400 mm along +y), m,
#: and the plane normal (patterns.circle defaults).
_CIRCLE_CENTRE = np.array([-0.750, 0.0, -1.400])
_CIRCLE_NORMAL = np.array([_S2, 0.0, _S2])


def scaling_path(copies: int, shape: str = "circle") -> SprayPath:
    """``copies`` copies of a 1 m stroke (1000 samples at the planner's 1 mm spacing).

    ``circle``: in seed 000 Table 7's circle plane around its centre, radius 1 m / (2 pi).
    ``square``: a 250 mm square with four sharp corners on the Table 7 rectangle's panel, around
    the rectangle's centre.
    """
    if copies < 1:
        raise InputError(f"expected copies >= 1, found {copies}", where="copies")
    if shape == "circle":
        r = 1.0 / (2.0 * math.pi)
        start = _CIRCLE_CENTRE - np.array([0.0, r, 0.0])
        one = patterns.circle(start=start, radius=r).strokes[0]
    elif shape == "square":
        side = 0.25
        start = _PANEL_CENTRE - 0.5 * side * (_PANEL_U + _PANEL_V)
        one = patterns.rectangle(start=start, width=side, height=side).strokes[0]
    else:
        raise InputError(
            f"unknown scaling shape {shape!r}; expected one of {', '.join(SCALING_SHAPES)}",
            where="shape",
        )
    return SprayPath(tuple([one] * copies), f"{shape}-x{copies}")


def serpentine_path(
    width: float = SERPENTINE[0], height: float = SERPENTINE[1], pitch: float = SERPENTINE[2]
) -> SprayPath:
    """A serpentine raster as one stroke (m): passes of ``width`` along the panel's u, ``pitch``
    apart across ``height``, joined by straight steps (two sharp corners per turn).

    assumption: on seed 000 Table 7's rectangle panel, centred on the rectangle, spray axis into
    the panel.
    """
    origin = _PANEL_CENTRE - 0.5 * width * _PANEL_U - 0.5 * height * _PANEL_V
    pts = []
    for k in range(int(round(height / pitch)) + 1):
        a = origin + k * pitch * _PANEL_V
        b = a + width * _PANEL_U
        pts += [a, b] if k % 2 == 0 else [b, a]
    stroke = make_stroke(np.array(pts), _PANEL_AXIS, source="serpentine")
    path = SprayPath((stroke,), "serpentine")
    patterns.check_reach(path)
    return path


def helix_path(length: float, radius: float = 0.08, rise: float = 0.005) -> SprayPath:
    """One helical stroke of ``length`` (m): ``radius`` 80 mm, ``rise`` 5 mm per turn along the
    normal of seed 000 Table 7's circle plane, around its centre (starting 50 mm below it), spray
    axis into the plane.  assumption: issue 17's long-stroke case (80 mm radius), 2 mm chords."""
    e1 = np.array([0.0, -1.0, 0.0])
    e2 = np.cross(_CIRCLE_NORMAL, e1)
    phi = np.linspace(
        0.0,
        2.0 * math.pi * length / math.hypot(2.0 * math.pi * radius, rise),
        int(math.ceil(length / 0.002)) + 1,
    )
    along = rise * phi / (2.0 * math.pi) - 0.05
    pts = (
        _CIRCLE_CENTRE
        + radius * (np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2)
        + along[:, None] * _CIRCLE_NORMAL
    )
    stroke = make_stroke(pts, -_CIRCLE_NORMAL, source=f"helix {length:g} m")
    return SprayPath((stroke,), f"helix-{length:g}m")


# ----------------------------------------------------------------------------- dispatch
def build_case(name: str, quick: bool = False) -> Case:
    """Build a case from its name (see :func:`case_names`).

    Raises
    ------
    InputError
        Unknown name.
    """
    if name == "s000-rectangle":
        return Case(
            name,
            "suspended7",
            patterns.rectangle(),
            SPEED_S7,
            "seed000",
            "seed 000 Table 7 rectangle, 500 mm, on the 45-deg panel",
        )
    if name == "s000-circle":
        return Case(
            name,
            "suspended7",
            patterns.circle(),
            SPEED_S7,
            "seed000",
            "seed 000 Table 7 circle, radius 400 mm, on the 45-deg panel",
        )
    if name == "s002-puma-rail":
        return Case(
            name,
            "puma-rail",
            seed002_puma_path(),
            SPEED_PUMA,
            "seed002",
            "seed 002 Sec. 5-style: base axis, workspace edge, out of reach at q7 = 0",
        )
    if name == "s002-rv2fb-rail":
        return Case(
            name,
            "rv2fb-rail",
            seed002_rv2fb_path(),
            SPEED_RV2FB,
            "seed002",
            "seed 002 Sec. 6-style: q3 limit near the base axis, edge at conveyor 0",
        )
    if name.startswith("random-"):
        rname = name[len("random-") :]
        if rname in robots.bundled_names():
            robot = robots.load(rname)
            stream = _random_stream(rname)
            count = RANDOM_COUNT[1] if quick else RANDOM_COUNT[0]
            return Case(
                name,
                rname,
                random_strokes(robot, count, stream),
                RANDOM_SPEED[rname],
                "random",
                f"{count} seeded random smooth strokes (seed {SEED}, stream {stream})",
            )
    if name == "shell":
        path = patterns.shell_raster()
        if quick:  # assumption: the first 4 passes show the same behaviour at a third of the cost
            path = SprayPath(path.strokes[:4], "shell_raster (first 4 passes)")
        return Case(
            name, "suspended7", path, SPEED_S7, "shell", f"shell raster, {len(path.strokes)} passes"
        )
    s001 = ("s001-line", "s001-circle")
    if name in s001:
        path, speed = seed001_paths()[name]
        return Case(
            name,
            "spray6",
            path,
            speed,
            "seed001",
            f"seed 001 {name[5:]} geometry at its mean speed {speed * 1000:.0f} mm/s",
        )
    case = _added_case(name, quick)
    if case is not None:
        return case
    raise InputError(
        f"unknown case {name!r}; expected one of {', '.join(case_names())}", where="--cases"
    )


def _added_case(name: str, quick: bool) -> Case | None:
    """The corner-rich cases (issue 17) and the URDF case (issue 16), or None."""
    if name == "corners-rectangle":
        return Case(
            name,
            "suspended7",
            patterns.rectangle(),
            SPEED_CORNERS,
            "corners",
            "seed 000 Table 7 rectangle, 500 mm, sharp corners, one stroke at 300 mm/s",
        )
    if name == "corners-serpentine":
        w, h, pitch = SERPENTINE
        return Case(
            name,
            "suspended7",
            serpentine_path(),
            SPEED_CORNERS,
            "corners",
            f"serpentine raster {w * 1000:.0f} x {h * 1000:.0f} mm, {pitch * 1000:.0f} mm pitch, "
            "one stroke at 300 mm/s",
        )
    if name == "urdf-spray6":
        # spray6 described by a URDF (examples/spray6_urdf.toml): the loader finds its UR-type
        # closed form; the same random strokes as random-spray6, so the two rows compare
        robot = robots.load(str(URDF_SPRAY6))
        count = RANDOM_COUNT[1] if quick else RANDOM_COUNT[0]
        return Case(
            name,
            str(URDF_SPRAY6),
            random_strokes(robot, count, _random_stream("spray6")),
            RANDOM_SPEED["spray6"],
            "urdf",
            f"spray6 from its URDF ({robot.solver.split(';')[0]}), random-spray6's strokes",
        )
    return None

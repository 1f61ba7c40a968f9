"""Job files (TOML): what to spray, with which robot, how fast.

Units at this edge: mm, mm/s, degrees, Hz (converted to SI on reading).

```toml
robot = "suspended7"         # a bundled name or a robot TOML path (relative to the job file)
path = "strokes.csv"         # a waypoint CSV (relative to the job file) ... or a [pattern] table
speed = 200.0                # mm/s
min_speed_ratio = 0.95       # lowest spray speed / speed on the spraying parts (assumption)
redundancy = "speed"         # speed | qp | relay | fixed
spin = "free"                # free | fixed | degrees: the gun's turn about its spray axis
                             # (free: a round gun, the planner picks it; fixed: TCP x across
                             # the stroke; a number: TCP x at that angle from the stroke)
rate = 250.0                 # Hz
solver = "proxqp"            # proxqp | osqp | daqp

[pattern]                    # instead of `path`
kind = "rectangle"           # rectangle | circle | raster_plane | raster_mesh | shell
# rectangle: start = [x, y, z] mm, width, height (mm), u, v, axis (directions)
# circle: start (mm), radius (mm), center_dir, normal, axis
# raster_plane: origin (mm), u, v, length_u, length_v, spacing, standoff (mm)
# raster_mesh: mesh = "part.stl", unit = "mm"|"m", direction, spacing, standoff (mm),
#              position (mm), rpy (deg)
# shell: spacing, standoff (mm)
# raster_plane, raster_mesh, shell: spacing = "auto" picks the pitch of the most uniform film
# for the job's gun ([gun] or [coat] gun, planner/io/gun_file.py) at the standoff

[coat]                       # coat prediction (planner/io/coat_files.py): gun, mesh, target_um,
                             # occlusion, [[coat.probe]] name + position_mm

[path_options]
spacing = 1.0                # mm
corner_rule = "blend"        # blend | stop | split
blend_radius = 10.0          # mm, a blend's smallest radius of curvature before sizing
corner_tolerance = 20.0      # mm, a sized blend's largest deviation (assumption: a zone)
overrun = 50.0               # mm, split: gun-off run beyond a corner (assumption)
corner_angle = 20.0          # deg
tolerance = 0.01             # mm, TCP off the user's path (assumption: the planner's target)

[weights]                    # redundancy QP weights (per metre of path)
indicator = 1.0
rate = 0.01
accel = 0.0001

[limits]                     # scale the robot file's limits (0 < scale <= 1)
velocity_scale = 1.0
acceleration_scale = 1.0

[scene]                      # collision obstacles (planner.io.scene) and the clearance asked for
clearance_margin = 20.0      # mm the links and gun body keep from every obstacle (the QP's row
                             # target; `plan --clearance-margin MM` overrides). assumption: 20 mm
clearance_rule = "refuse"    # below the margin: "refuse" (infeasible, exit 1) or "warn" (a
                             # warning, exit 0). assumption: "refuse"
[[scene.box]]                # size, position (mm), rpy (deg), name
[[scene.mesh]]               # file, unit, position (mm), rpy (deg), name
```
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

import robots
from planner.conventions import DEFAULT_RATE_HZ, MAX_ABS_MM, MAX_JOB_BYTES
from planner.io.mesh import load_mesh
from planner.io.workpiece import pattern_workpiece
from planner.path import SprayPath, patterns, read_waypoints_csv
from planner.path.waypoints import MAX_SPEED_MM_S as MAX_WAYPOINT_SPEED_MM_S
from planner.pipeline import MIN_CORNER_TOLERANCE, PlanOptions
from planner.redundancy import METHODS, RedundancyOptions
from planner.redundancy.spin import SPIN_MODES
from robots.errors import InfeasibleError, InputError
from robots.model import Robot
from robots.tables import JOB_WORDING, TomlTable
from robots.textfile import read_toml
from solvers.qp import BACKENDS

_TOP = {
    "robot",
    "path",
    "speed",
    "min_speed_ratio",
    "redundancy",
    "rate",
    "solver",
    "pattern",
    "path_options",
    "weights",
    "limits",
    "name",
    "description",
    "scene",
    "spin",  # planner.redundancy.spin: free | fixed | degrees
    "gun",  # planner.io.gun_file: the spray gun (coat prediction, spacing = "auto")
    "coat",  # planner.io.coat_files: workpiece, target band, probes
}
#: Output rate bound, Hz. assumption: no servo interface takes references faster than 10 kHz.
MAX_RATE_HZ = 10_000.0
#: Spray speed bound, mm/s: the waypoint CSV's (planner.path.waypoints, no gun faster than 1 km/s).
MAX_SPEED_MM_S = MAX_WAYPOINT_SPEED_MM_S
#: Resampling step bounds, mm. assumption: below 0.01 mm the sample count explodes, above 1 m
#: the path is not resolved.
SPACING_RANGE_MM = (0.01, 1000.0)
#: Smallest corner tolerance, mm: the planner's (planner.pipeline.MIN_CORNER_TOLERANCE).
MIN_CORNER_TOLERANCE_MM = MIN_CORNER_TOLERANCE * 1000.0
#: Largest number of raster passes. assumption: 10 000 passes (a 10 m part at 1 mm).
MAX_PASSES = 10_000
#: Range of pattern lengths (width, radius, spacing, standoff, ...), mm. assumption: no pattern
#: is larger than 100 m (a 100 m circle is already 3e5 generated points).
LENGTH_RANGE_MM = (0.0, 1e5)


@dataclass(frozen=True)
class Job:
    """A parsed job: the path, the robot (limits scaled) and the plan options."""

    path: SprayPath
    robot: Robot
    options: PlanOptions
    source: str


def job_table(data: dict[str, Any], source: str) -> TomlTable:
    """A job file as a :class:`TomlTable` (job wording, InputError, coordinates <= MAX_ABS_MM)."""
    return TomlTable(data, source, error=InputError, wording=JOB_WORDING, max_abs=MAX_ABS_MM)


def read_job(job_path: str | Path, overrides: dict[str, Any] | None = None) -> Job:
    """Parse a job TOML; ``overrides`` (CLI flags: robot, speed [mm/s], redundancy, rate, solver,
    clearance_margin [mm], tolerance [mm], min_speed_ratio, corner_tolerance [mm]) take
    precedence over the file."""
    src = str(job_path)
    job_path = Path(job_path)
    data = read_toml(job_path, "job TOML", MAX_JOB_BYTES)
    top = job_table(data, src)
    top.reject_unknown(_TOP)
    ov = {k: v for k, v in (overrides or {}).items() if v is not None}
    base = job_path.parent

    robot = _robot(top, ov, base)
    popts = _plan_options(top, ov)
    robot = _scaled_limits(top, robot)
    spray = _spray_path(top, base)
    # the surface the pattern sprays, for path3d.png (after the pattern reader checked its keys)
    popts = replace(popts, workpiece=pattern_workpiece(top.sub("pattern"), base))
    if "scene" in data:
        from planner.io.scene import scene_from_job  # here: the collision room loads trimesh, fcl

        # booth boxes and workpiece meshes (planner.io.scene reads [[scene.box]], [[scene.mesh]])
        popts = replace(popts, obstacles=tuple(scene_from_job(job_path, robot)))
    popts = _clearance(data, src, ov, popts)
    return Job(path=spray, robot=robot, options=popts, source=src)


def _clearance(data: dict, src: str, ov: dict[str, Any], popts: PlanOptions) -> PlanOptions:
    """``popts`` with the ``[scene]`` clearance margin (mm; ``--clearance-margin`` first) and
    rule; the margin must lie below the QP's clearance influence distance."""
    from planner.io.scene import scene_clearance  # here: the collision room loads trimesh, fcl

    margin, rule = scene_clearance(src, data)
    given = "clearance_margin" in ov
    if given:
        margin = float(ov["clearance_margin"]) / 1000.0
    infl = popts.redundancy.clearance_influence
    if not (np.isfinite(margin) and 0.0 <= margin < infl):
        msg = (
            f"expected a clearance margin in [0, {infl * 1000:g}) mm (the QP's clearance rows "
            f"reach {infl * 1000:g} mm), found {margin * 1000:g} mm"
        )
        if given:
            raise InputError(msg, where="--clearance-margin")
        raise InputError(msg, source=src, where="key 'scene.clearance_margin'")
    ropts = replace(popts.redundancy, clearance_margin=margin)
    return replace(popts, redundancy=ropts, clearance_rule=rule)


def _robot(top: TomlTable, ov: dict[str, Any], base: Path) -> Robot:
    """The job's robot: ``--robot`` or key ``robot``, a file beside the job or a bundled name."""
    robot_ref = ov.get("robot") or top.file("robot")
    if robot_ref is None:
        raise top.err("robot", "missing (a bundled robot name or a robot TOML path)")
    candidate = base / robot_ref
    try:
        local = bool(candidate.suffix) and candidate.exists()
    except (OSError, ValueError):  # a name the file system refuses
        local = False
    try:
        return robots.load(candidate if local else robot_ref)
    except InputError as exc:
        if exc.source is not None:  # the robot file's own message names that file
            raise
        raise InputError(
            exc.detail,
            source=top.source if "robot" not in ov else None,
            where="key 'robot'" if "robot" not in ov else "--robot",
        ) from None


def _plan_options(top: TomlTable, ov: dict[str, Any]) -> PlanOptions:
    """Speed, rate, redundancy method and solver, ``[weights]`` and ``[path_options]``."""
    speed_mm = ov.get("speed", top.number("speed", positive=True))
    rate = ov.get("rate", top.number("rate", DEFAULT_RATE_HZ, positive=True))
    for key, msg in bounds_errors(speed_mm, rate).items():
        raise InputError(msg, where=f"--{key}") if key in ov else top.err(key, msg)
    method = ov.get("redundancy") or top.string(
        "redundancy", RedundancyOptions.method, tuple(METHODS)
    )
    solver = ov.get("solver") or top.string("solver", RedundancyOptions.solver, tuple(BACKENDS))

    spin = _spin(top, ov.get("spin"))
    ropts = _redundancy_weights(top, RedundancyOptions(method=method, solver=solver, spin=spin))
    popts = PlanOptions(
        speed=None if speed_mm is None else speed_mm / 1000.0, redundancy=ropts, rate_hz=rate
    )
    popts = _path_options(top, popts)
    return speed_options(top, ov, popts)


def speed_options(top: TomlTable | None, ov: dict[str, Any], popts: PlanOptions) -> PlanOptions:
    """``popts`` with the path ``tolerance`` (the CLI's ``--path-tolerance-mm``, > 0 mm, over the
    job's), ``min_speed_ratio`` in (0, 1], ``corner_tolerance`` > 0 mm and the ``corner_rule``
    (the CLI's ``--min-speed-ratio``, ``--corner-tolerance-mm`` and ``--corner-rule`` first, then
    the job's ``top``, if any)."""
    if ov.get("tolerance") is not None:
        popts = replace(
            popts, tolerance=tolerance_mm(ov["tolerance"], "--path-tolerance-mm") / 1000.0
        )
    ratio = ov.get("min_speed_ratio")
    if ratio is None and top is None:
        ratio = popts.min_speed_ratio
    elif ratio is None:
        ratio = top.number("min_speed_ratio", popts.min_speed_ratio, positive=True)
        if ratio > 1.0:
            raise top.err("min_speed_ratio", f"expected a ratio in (0, 1], found {ratio}")
    elif not (np.isfinite(ratio) and 0.0 < ratio <= 1.0):
        raise InputError(f"expected a ratio in (0, 1], found {ratio}", where="--min-speed-ratio")
    tol = ov.get("corner_tolerance")
    if tol is not None and not (np.isfinite(tol) and tol >= MIN_CORNER_TOLERANCE_MM):
        raise InputError(
            f"expected a tolerance >= {MIN_CORNER_TOLERANCE_MM:g} mm (a blend needs some room), "
            f"found {tol}",
            where="--corner-tolerance-mm",
        )
    tol = popts.corner_tolerance if tol is None else tol / 1000.0
    rule = ov.get("corner_rule") or popts.corner_rule
    if rule not in ("blend", "stop", "split"):
        raise InputError(f"expected blend, stop or split, found {rule!r}", where="--corner-rule")
    return replace(popts, min_speed_ratio=float(ratio), corner_tolerance=tol, corner_rule=rule)


def _spin(top: TomlTable, given: str | None) -> str | float:
    """The spin option: ``--spin`` (a word or degrees) over the job's ``spin`` key; degrees are
    returned in rad, ``"free"`` and ``"fixed"`` as they are."""
    if given is not None:
        return parse_spin(given, "--spin")
    if not top.has("spin"):
        return RedundancyOptions.spin
    raw = top.table["spin"]
    if isinstance(raw, str):
        return top.string("spin", None, SPIN_MODES)
    return math.radians(top.number("spin", bounds=(-360.0, 360.0)))


def parse_spin(text: str, where: str) -> str | float:
    """``free``, ``fixed`` or a finite angle in degrees (returned in rad), else InputError."""
    word = str(text).strip()
    if word in SPIN_MODES:
        return word
    try:
        deg = float(word)
    except ValueError:
        deg = math.nan
    if not math.isfinite(deg) or abs(deg) > 360.0:
        raise InputError(
            f"expected free, fixed, reference or an angle in [-360, 360] degrees, found {word!r}",
            where=where,
        )
    return math.radians(deg)


def tolerance_mm(value: float, where: str) -> float:
    """A TCP tolerance in mm, finite and > 0, or InputError."""
    if not (np.isfinite(value) and value > 0):
        raise InputError(f"expected a tolerance > 0 mm, found {value}", where=where)
    return float(value)


def bounds_errors(speed_mm: float | None, rate_hz: float | None) -> dict[str, str]:
    """What is wrong with a speed (mm/s) and a rate (Hz), by key (``speed``, ``rate``); the same
    bounds for a job file's keys and the command line's ``--speed`` and ``--rate``."""
    errors = {}
    if speed_mm is not None and not (np.isfinite(speed_mm) and 0 < speed_mm <= MAX_SPEED_MM_S):
        errors["speed"] = f"expected a speed in (0, {MAX_SPEED_MM_S:g}] mm/s, found {speed_mm}"
    if rate_hz is not None and not (np.isfinite(rate_hz) and 0 < rate_hz <= MAX_RATE_HZ):
        errors["rate"] = f"expected a rate in (0, {MAX_RATE_HZ:g}] Hz, found {rate_hz}"
    return errors


def check_bounds(speed_mm: float | None, rate_hz: float | None) -> None:
    """InputError naming ``--speed`` or ``--rate`` when a command-line value is out of bounds."""
    for key, msg in bounds_errors(speed_mm, rate_hz).items():
        raise InputError(msg, where=f"--{key}")


def _redundancy_weights(top: TomlTable, ropts: RedundancyOptions) -> RedundancyOptions:
    """``ropts`` with the QP weights of ``[weights]``."""
    weights = top.sub("weights")
    if weights is None:
        return ropts
    weights.reject_unknown({"indicator", "rate", "accel"})
    return replace(
        ropts,
        w_indicator=weights.number("indicator", ropts.w_indicator, positive=True),
        w_rate=weights.number("rate", ropts.w_rate, nonnegative=True),
        w_accel=weights.number("accel", ropts.w_accel, nonnegative=True),
    )


def _path_options(top: TomlTable, popts: PlanOptions) -> PlanOptions:
    """``popts`` with the resampling and corner settings of ``[path_options]`` (mm, deg -> SI)."""
    po = top.sub("path_options")
    if po is None:
        return popts
    po.reject_unknown(
        {
            "spacing",
            "corner_rule",
            "blend_radius",
            "corner_angle",
            "tolerance",
            "corner_tolerance",
            "overrun",
        }
    )
    return replace(
        popts,
        spacing=po.number("spacing", 1.0, positive=True, bounds=SPACING_RANGE_MM) / 1000.0,
        corner_rule=po.string("corner_rule", "blend", ("blend", "stop", "split")),
        corner_tolerance=po.number(
            "corner_tolerance",
            popts.corner_tolerance * 1000,
            positive=True,
            bounds=(MIN_CORNER_TOLERANCE_MM, MAX_ABS_MM),
        )
        / 1000.0,
        overrun=po.number(
            "overrun", popts.overrun * 1000, nonnegative=True, bounds=(0.0, MAX_ABS_MM)
        )
        / 1000.0,
        blend_radius=po.number("blend_radius", 10.0, positive=True, bounds=(0.0, MAX_ABS_MM))
        / 1000.0,
        corner_angle_deg=po.number("corner_angle", 20.0, positive=True, bounds=(0.0, 180.0)),
        tolerance=po.number(
            "tolerance", popts.tolerance * 1000.0, positive=True, bounds=(0.0, MAX_ABS_MM)
        )
        / 1000.0,
    )


def _scaled_limits(top: TomlTable, robot: Robot) -> Robot:
    """``robot`` with its velocity and acceleration limits scaled by ``[limits]``."""
    lim = top.sub("limits")
    if lim is None:
        return robot
    lim.reject_unknown({"velocity_scale", "acceleration_scale"})
    vs = lim.number("velocity_scale", 1.0, positive=True)
    as_ = lim.number("acceleration_scale", 1.0, positive=True)
    for key, v in (("velocity_scale", vs), ("acceleration_scale", as_)):
        if v > 1.0:
            raise lim.err(key, f"expected a scale in (0, 1], found {v}")
    return replace(
        robot,
        velocity_limit=robot.velocity_limit * vs,
        acceleration_limit=robot.acceleration_limit * as_,
    )


def _spray_path(top: TomlTable, base: Path) -> SprayPath:
    """The path to spray: the waypoint CSV of key ``path`` or the ``[pattern]`` table."""
    path_ref = top.file("path")
    pattern = top.sub("pattern")
    if path_ref is not None and pattern is not None:
        raise top.err("pattern", "give either 'path' (a CSV) or a [pattern] table, not both")
    if path_ref is not None:
        return read_waypoints_csv(base / path_ref)
    if pattern is not None:
        if pattern.table.get("spacing") == "auto":  # the pitch for a uniform film
            from planner.io.gun_file import auto_spacing_mm

            spacing = auto_spacing_mm(top.table, base, top.source, pattern.table)
            auto = {**pattern.table, "spacing": spacing}
            pattern = TomlTable(auto, pattern.source, pattern.prefix, max_abs=MAX_ABS_MM)
        return _pattern(pattern, base)
    raise top.err("path", "missing (a waypoint CSV file, or a [pattern] table)")


def _check_passes(p: TomlTable, length: float, spacing: float) -> None:
    """Refuse rasters with more than MAX_PASSES passes (a tiny spacing over a large part)."""
    if length / spacing > MAX_PASSES:
        raise p.err(
            "spacing",
            f"expected at most {MAX_PASSES} raster passes, found "
            f"{length / spacing:.4g} ({length * 1e3:.6g} mm at a spacing of "
            f"{spacing * 1e3:.6g} mm)",
        )


def _mm(v: np.ndarray | None) -> np.ndarray | None:
    return None if v is None else v / 1000.0


def _length(p: TomlTable, key: str) -> float:
    """A pattern length (mm, > 0, within LENGTH_RANGE_MM) in m."""
    return p.number(key, positive=True, bounds=LENGTH_RANGE_MM) / 1000.0


def _given(p: TomlTable, directions: tuple[str, ...], lengths: tuple[str, ...]) -> dict[str, Any]:
    """The keyword arguments of a seed shape the table gives: the ``directions`` as read, the
    ``start`` point (mm) and the ``lengths`` (mm) in m; the keys it leaves out keep the defaults."""
    kw: dict[str, Any] = {}
    for key in directions:
        if p.vec(key) is not None:
            kw[key] = p.vec(key)
    if p.vec("start") is not None:
        kw["start"] = _mm(p.vec("start"))
    for key in lengths:
        if p.number(key) is not None:
            kw[key] = _length(p, key)
    return kw


def _rectangle(p: TomlTable, base: Path) -> SprayPath:
    p.reject_unknown({"kind", "start", "width", "height", "u", "v", "axis"})
    return patterns.rectangle(**_given(p, ("u", "v", "axis"), ("width", "height")))


def _circle(p: TomlTable, base: Path) -> SprayPath:
    p.reject_unknown({"kind", "start", "radius", "center_dir", "normal", "axis"})
    return patterns.circle(**_given(p, ("center_dir", "normal", "axis"), ("radius",)))


def _raster_plane(p: TomlTable, base: Path) -> SprayPath:
    p.reject_unknown({"kind", "origin", "u", "v", "length_u", "length_v", "spacing", "standoff"})
    need = {}
    for key in ("origin", "u", "v"):
        if p.vec(key) is None:
            raise p.err(key, "missing (a list of 3 numbers)")
        need[key] = p.vec(key)
    for key in ("length_u", "length_v", "spacing", "standoff"):
        if p.number(key) is None:
            raise p.err(key, "missing (mm)")
        need[key] = _length(p, key)
    need["origin"] = _mm(need["origin"])
    _check_passes(p, need["length_v"], need["spacing"])
    return patterns.raster_plane(**need)


def _raster_mesh(p: TomlTable, base: Path) -> SprayPath:
    p.reject_unknown(
        {"kind", "mesh", "unit", "direction", "spacing", "standoff", "position", "rpy"}
    )
    mesh = load_mesh(base, p)
    direction = p.vec("direction", [0.0, 0.0, -1.0])
    spacing = p.number("spacing", 50.0, positive=True, bounds=LENGTH_RANGE_MM) / 1000.0
    _check_passes(p, float(np.linalg.norm(mesh.extents)), spacing)
    return patterns.raster_mesh(
        mesh,
        direction,
        spacing,
        p.number("standoff", 200.0, positive=True, bounds=LENGTH_RANGE_MM) / 1000.0,
    )


def _shell(p: TomlTable, base: Path) -> SprayPath:
    p.reject_unknown({"kind", "spacing", "standoff"})
    kw: dict[str, Any] = {}
    if p.number("spacing") is not None:
        kw["spacing"] = _length(p, "spacing")
        _check_passes(p, 2.0, kw["spacing"])  # the bundled shell is under 2 m across
    if p.number("standoff") is not None:
        kw["standoff"] = _length(p, "standoff")
    return patterns.shell_raster(**kw)


#: Readers of the ``[pattern]`` kinds (the order is that of the messages).
PATTERN_READERS: dict[str, Callable[[TomlTable, Path], SprayPath]] = {
    "rectangle": _rectangle,
    "circle": _circle,
    "raster_plane": _raster_plane,
    "raster_mesh": _raster_mesh,
    "shell": _shell,
}


def _pattern(p: TomlTable, base: Path) -> SprayPath:
    kind = p.string("kind", None, tuple(PATTERN_READERS))
    if kind is None:
        raise p.err("kind", "missing (rectangle, circle, raster_plane, raster_mesh or shell)")
    try:
        return PATTERN_READERS[kind](p, base)
    except InfeasibleError as exc:  # a pattern placed out of the robot's reach is bad input
        raise InputError(str(exc), source=p.source, where="[pattern]") from exc
    except InputError as exc:
        if exc.source is None:
            raise InputError(
                exc.detail,
                source=p.source,
                where=f"[pattern] {exc.where}" if exc.where else "[pattern]",
            ) from exc
        raise

"""Job files (TOML): what to spray, with which robot, how fast.

Units at this edge: mm, mm/s, degrees, Hz (converted to SI on reading).

```toml
robot = "suspended7"         # a bundled name or a robot TOML path (relative to the job file)
path = "strokes.csv"         # a waypoint CSV (relative to the job file) ... or a [pattern] table
speed = 200.0                # mm/s
redundancy = "qp"            # qp | relay | fixed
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
corner_rule = "blend"        # blend | stop
blend_radius = 10.0          # mm
corner_angle = 20.0          # deg

[weights]                    # redundancy QP weights (per metre of path)
indicator = 1.0
rate = 0.01
accel = 0.0001

[limits]                     # scale the robot file's limits (0 < scale <= 1)
velocity_scale = 1.0
acceleration_scale = 1.0
```
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

import robots
from planner.conventions import DEFAULT_RATE_HZ
from planner.path import SprayPath, patterns, read_waypoints_csv
from planner.pipeline import PlanOptions
from planner.redundancy.methods import RedundancyOptions
from robots.errors import InfeasibleError, InputError
from robots.model import Robot
from robots.textfile import read_toml

_TOP = {
    "robot",
    "path",
    "speed",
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
    "gun",  # planner.io.gun_file: the spray gun (coat prediction, spacing = "auto")
    "coat",  # planner.io.coat_files: workpiece, target band, probes
}
MAX_JOB_BYTES = 1_000_000
#: Largest mesh file read (bytes). assumption: a workpiece STL of 5 million triangles is 250 MB.
MAX_MESH_BYTES = 256_000_000
#: Largest mesh (triangles). assumption: the raster casts rays against every triangle.
MAX_MESH_FACES = 5_000_000
#: Output rate bound, Hz. assumption: no servo interface takes references faster than 10 kHz.
MAX_RATE_HZ = 10_000.0
#: Resampling step bounds, mm. assumption: below 0.01 mm the sample count explodes, above 1 m
#: the path is not resolved.
SPACING_RANGE_MM = (0.01, 1000.0)
#: Largest number of raster passes. assumption: 10 000 passes (a 10 m part at 1 mm).
MAX_PASSES = 10_000
#: Largest |coordinate| in a job, mm. assumption: no cell is larger than 1 km.
MAX_ABS_MM = 1e6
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


class _T:
    """Typed access to a TOML table, errors naming the file and key."""

    def __init__(self, table: dict, source: str, prefix: str = ""):
        self.table, self.source, self.prefix = table, source, prefix

    def err(self, key: str, msg: str) -> InputError:
        return InputError(msg, source=self.source, where=f"key '{self.prefix}{key}'")

    def allow(self, keys: set[str]) -> None:
        extra = sorted(set(self.table) - keys)
        if extra:
            raise self.err(extra[0], f"unknown key; expected one of {', '.join(sorted(keys))}")

    def num(
        self,
        key: str,
        default: float | None = None,
        positive: bool = False,
        nonnegative: bool = False,
        bounds: tuple[float, float] | None = None,
    ) -> float | None:
        if key not in self.table:
            return default
        v = self.table[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not _finite(v):
            raise self.err(key, f"expected a finite number, found {_short(v)}")
        if positive and v <= 0:
            raise self.err(key, f"expected a number > 0, found {v!r}")
        if nonnegative and v < 0:
            raise self.err(key, f"expected a number >= 0, found {v!r}")
        if bounds is not None and not bounds[0] <= v <= bounds[1]:
            raise self.err(key, f"expected a number in [{bounds[0]:g}, {bounds[1]:g}], found {v!r}")
        return float(v)

    def vec(self, key: str, default=None) -> np.ndarray | None:
        if key not in self.table:
            return None if default is None else np.asarray(default, float)
        v = self.table[key]
        if (
            not isinstance(v, list)
            or len(v) != 3
            or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)
        ):
            raise self.err(key, f"expected a list of 3 numbers, found {_short(v)}")
        if not all(_finite(x) for x in v):
            raise self.err(key, f"expected 3 finite numbers, found {_short(v)}")
        a = np.asarray(v, float)
        if np.any(np.abs(a) > MAX_ABS_MM):
            raise self.err(
                key, f"expected 3 finite numbers of magnitude <= {MAX_ABS_MM:g}, found {v!r}"
            )
        return a

    def file(self, key: str) -> str | None:
        """A file name: a non-empty string without NUL bytes (relative to the job file)."""
        v = self.text(key)
        if v is not None and (not v.strip() or "\x00" in v):
            raise self.err(key, f"expected a file name, found {v!r}")
        return v

    def text(
        self, key: str, default: str | None = None, choices: tuple[str, ...] | None = None
    ) -> str | None:
        if key not in self.table:
            return default
        v = self.table[key]
        if not isinstance(v, str):
            raise self.err(key, f"expected a string, found {_short(v)}")
        if choices and v not in choices:
            raise self.err(key, f"expected one of {', '.join(choices)}, found {v!r}")
        return v

    def sub(self, key: str) -> _T | None:
        if key not in self.table:
            return None
        v = self.table[key]
        if not isinstance(v, dict):
            raise self.err(key, f"expected a table [{key}], found {type(v).__name__} {_short(v)}")
        return _T(v, self.source, f"{self.prefix}{key}.")


def read_job(job_path: str | Path, overrides: dict[str, Any] | None = None) -> Job:
    """Parse a job TOML; ``overrides`` (CLI flags: robot, speed [mm/s], redundancy, rate, solver)
    take precedence over the file."""
    src = str(job_path)
    job_path = Path(job_path)
    data = read_toml(job_path, "job TOML", MAX_JOB_BYTES)
    top = _T(data, src)
    top.allow(_TOP)
    ov = {k: v for k, v in (overrides or {}).items() if v is not None}
    base = job_path.parent

    robot_ref = ov.get("robot") or top.file("robot")
    if robot_ref is None:
        raise top.err("robot", "missing (a bundled robot name or a robot TOML path)")
    candidate = base / robot_ref
    try:
        local = bool(candidate.suffix) and candidate.exists()
    except (OSError, ValueError):  # a name the file system refuses
        local = False
    try:
        robot = robots.load(candidate if local else robot_ref)
    except InputError as exc:
        if exc.source is not None:  # the robot file's own message names that file
            raise
        raise InputError(
            exc.detail,
            source=src if "robot" not in ov else None,
            where="key 'robot'" if "robot" not in ov else "--robot",
        ) from None

    speed_mm = ov.get("speed", top.num("speed", positive=True))
    if speed_mm is not None and not (np.isfinite(speed_mm) and speed_mm > 0):
        raise InputError(f"expected a speed > 0 mm/s, found {speed_mm}", where="speed")
    rate = ov.get("rate", top.num("rate", DEFAULT_RATE_HZ, positive=True))
    if not (np.isfinite(rate) and 0 < rate <= MAX_RATE_HZ):
        msg = f"expected a rate in (0, {MAX_RATE_HZ:g}] Hz, found {rate}"
        raise InputError(msg, where="--rate") if "rate" in ov else top.err("rate", msg)
    method = ov.get("redundancy") or top.text("redundancy", "qp", ("qp", "relay", "fixed"))
    solver = ov.get("solver") or top.text("solver", "proxqp", ("proxqp", "osqp", "daqp"))

    weights = top.sub("weights")
    ropts = RedundancyOptions(method=method, solver=solver)
    if weights is not None:
        weights.allow({"indicator", "rate", "accel"})
        ropts = replace(
            ropts,
            w_indicator=weights.num("indicator", ropts.w_indicator, True),
            w_rate=weights.num("rate", ropts.w_rate, nonnegative=True),
            w_accel=weights.num("accel", ropts.w_accel, nonnegative=True),
        )
    popts = PlanOptions(
        speed=None if speed_mm is None else speed_mm / 1000.0, redundancy=ropts, rate_hz=rate
    )
    po = top.sub("path_options")
    if po is not None:
        po.allow({"spacing", "corner_rule", "blend_radius", "corner_angle"})
        popts = replace(
            popts,
            spacing=po.num("spacing", 1.0, True, bounds=SPACING_RANGE_MM) / 1000.0,
            corner_rule=po.text("corner_rule", "blend", ("blend", "stop")),
            blend_radius=po.num("blend_radius", 10.0, True, bounds=(0.0, MAX_ABS_MM)) / 1000.0,
            corner_angle_deg=po.num("corner_angle", 20.0, True, bounds=(0.0, 180.0)),
        )
    lim = top.sub("limits")
    if lim is not None:
        lim.allow({"velocity_scale", "acceleration_scale"})
        vs = lim.num("velocity_scale", 1.0, True)
        as_ = lim.num("acceleration_scale", 1.0, True)
        for key, v in (("velocity_scale", vs), ("acceleration_scale", as_)):
            if v > 1.0:
                raise lim.err(key, f"expected a scale in (0, 1], found {v}")
        robot = replace(
            robot,
            velocity_limit=robot.velocity_limit * vs,
            acceleration_limit=robot.acceleration_limit * as_,
        )

    path_ref = top.file("path")
    pattern = top.sub("pattern")
    if path_ref is not None and pattern is not None:
        raise top.err("pattern", "give either 'path' (a CSV) or a [pattern] table, not both")
    if path_ref is not None:
        spray = read_waypoints_csv(base / path_ref)
    elif pattern is not None:
        if pattern.table.get("spacing") == "auto":  # the pitch for a uniform film
            from planner.io.gun_file import auto_spacing_mm

            auto = {**pattern.table, "spacing": auto_spacing_mm(data, base, src, pattern.table)}
            pattern = _T(auto, pattern.source, pattern.prefix)
        spray = _pattern(pattern, base)
    else:
        raise top.err("path", "missing (a waypoint CSV file, or a [pattern] table)")
    if "scene" in data:
        # booth boxes and workpiece meshes (planner.collision.scene reads [[scene.box]], [[scene.mesh]])
        from planner.collision.scene import scene_from_job

        popts = replace(popts, obstacles=tuple(scene_from_job(job_path, robot)))
    return Job(path=spray, robot=robot, options=popts, source=src)


def _finite(v: int | float) -> bool:
    """True for a number that converts to a finite float (TOML integers are unbounded)."""
    try:
        return math.isfinite(float(v))
    except OverflowError:
        return False


def _short(v: Any, n: int = 60) -> str:
    """repr of a TOML value, cut to ``n`` characters for messages."""
    r = repr(v)
    return r if len(r) <= n else r[:n] + "..."


def _check_passes(p: _T, length: float, spacing: float) -> None:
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


def _pattern(p: _T, base: Path) -> SprayPath:
    kind = p.text("kind", None, ("rectangle", "circle", "raster_plane", "raster_mesh", "shell"))
    if kind is None:
        raise p.err("kind", "missing (rectangle, circle, raster_plane, raster_mesh or shell)")
    kw: dict[str, Any] = {}
    try:
        if kind == "rectangle":
            p.allow({"kind", "start", "width", "height", "u", "v", "axis"})
            for key in ("u", "v", "axis"):
                if p.vec(key) is not None:
                    kw[key] = p.vec(key)
            if p.vec("start") is not None:
                kw["start"] = _mm(p.vec("start"))
            for key in ("width", "height"):
                if p.num(key) is not None:
                    kw[key] = p.num(key, positive=True, bounds=LENGTH_RANGE_MM) / 1000.0
            return patterns.rectangle(**kw)
        if kind == "circle":
            p.allow({"kind", "start", "radius", "center_dir", "normal", "axis"})
            for key in ("center_dir", "normal", "axis"):
                if p.vec(key) is not None:
                    kw[key] = p.vec(key)
            if p.vec("start") is not None:
                kw["start"] = _mm(p.vec("start"))
            if p.num("radius") is not None:
                kw["radius"] = p.num("radius", positive=True, bounds=LENGTH_RANGE_MM) / 1000.0
            return patterns.circle(**kw)
        if kind == "raster_plane":
            p.allow({"kind", "origin", "u", "v", "length_u", "length_v", "spacing", "standoff"})
            need = {}
            for key in ("origin", "u", "v"):
                if p.vec(key) is None:
                    raise p.err(key, "missing (a list of 3 numbers)")
                need[key] = p.vec(key)
            for key in ("length_u", "length_v", "spacing", "standoff"):
                if p.num(key) is None:
                    raise p.err(key, "missing (mm)")
                need[key] = p.num(key, positive=True, bounds=LENGTH_RANGE_MM) / 1000.0
            need["origin"] = _mm(need["origin"])
            _check_passes(p, need["length_v"], need["spacing"])
            return patterns.raster_plane(**need)
        if kind == "raster_mesh":
            p.allow({"kind", "mesh", "unit", "direction", "spacing", "standoff", "position", "rpy"})
            mesh = load_mesh(base, p)
            direction = p.vec("direction", [0.0, 0.0, -1.0])
            spacing = p.num("spacing", 50.0, True, bounds=LENGTH_RANGE_MM) / 1000.0
            _check_passes(p, float(np.linalg.norm(mesh.extents)), spacing)
            return patterns.raster_mesh(
                mesh,
                direction,
                spacing,
                p.num("standoff", 200.0, True, bounds=LENGTH_RANGE_MM) / 1000.0,
            )
        p.allow({"kind", "spacing", "standoff"})
        if p.num("spacing") is not None:
            kw["spacing"] = p.num("spacing", positive=True, bounds=LENGTH_RANGE_MM) / 1000.0
            _check_passes(p, 2.0, kw["spacing"])  # the bundled shell is under 2 m across
        if p.num("standoff") is not None:
            kw["standoff"] = p.num("standoff", positive=True, bounds=LENGTH_RANGE_MM) / 1000.0
        return patterns.shell_raster(**kw)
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


def load_mesh(base: Path, p: _T):
    """A workpiece mesh (STL/OBJ) from a [pattern] or [[scene.mesh]] table, in metres, placed."""
    import trimesh

    from robots.transforms import pose_from_xyz_rpy

    name = p.file("mesh")
    if name is None:
        raise p.err("mesh", "missing (an STL or OBJ file)")
    f = base / name
    try:
        if not f.is_file():
            raise InputError(
                "mesh file not found"
                if not f.exists()
                else "expected a mesh file, found a directory or device",
                source=str(f),
            )
        size = f.stat().st_size
    except InputError:
        raise
    except (OSError, ValueError) as exc:
        raise InputError(f"cannot read the mesh file: {exc}", source=str(f)) from None
    if size == 0:
        raise InputError("expected an STL or OBJ mesh, found an empty file", source=str(f))
    if size > MAX_MESH_BYTES:
        raise InputError(
            f"expected a mesh file of at most {MAX_MESH_BYTES} bytes, found {size} bytes",
            source=str(f),
        )
    try:
        mesh = trimesh.load(str(f), force="mesh")
    except Exception as exc:  # trimesh raises many types for malformed files
        raise InputError(f"unreadable mesh: {str(exc)[:200]}", source=str(f)) from None
    if not hasattr(mesh, "faces") or len(mesh.faces) == 0:
        raise InputError("expected a mesh with triangles, found none", source=str(f))
    verts = np.asarray(mesh.vertices)
    if verts.ndim != 2 or verts.shape[1] != 3:
        raise InputError(
            f"expected 3-D vertices, found vertex array of shape {verts.shape}", source=str(f)
        )
    if len(mesh.faces) > MAX_MESH_FACES:
        raise InputError(
            f"expected at most {MAX_MESH_FACES} triangles, found {len(mesh.faces)}", source=str(f)
        )
    if not np.all(np.isfinite(mesh.vertices)):
        raise InputError("expected finite vertex coordinates, found NaN or Inf", source=str(f))
    if float(np.ptp(mesh.vertices, axis=0).max()) <= 0.0:
        raise InputError(
            "expected a mesh of non-zero size, found all vertices equal", source=str(f)
        )
    unit = p.text("unit", "mm", ("mm", "m"))
    if unit == "mm":
        mesh.apply_scale(0.001)
    pos = p.vec("position", [0.0, 0.0, 0.0]) / 1000.0
    rpy = np.radians(p.vec("rpy", [0.0, 0.0, 0.0]))
    mesh.apply_transform(pose_from_xyz_rpy(pos, rpy))
    return mesh

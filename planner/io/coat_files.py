"""Coat prediction at the file edge: what to coat (a job's ``[coat]``), from which motion (a
plan's ``trajectory.csv`` or a simulated ``tracking.csv``), and the files it writes.

Units at this edge: mm, µm, mm/s, deg; SI inside.

Job keys (all optional but a workpiece):

```toml
[coat]
gun = "gun.toml"             # a gun file (planner/io/gun_file.py), or a [gun] table in the job
mesh = "part.stl"            # the workpiece; default: the [pattern]'s (shell, raster_mesh mesh,
unit = "mm"                  #   raster_plane rectangle); position (mm), rpy (deg) place it
target_um = [35.0, 40.0]     # the film band the customer buys
occlusion = false            # ray test against the part (self-occlusion)
[[coat.probe]]               # named probe points (nearest vertex)
name = "P1"
position_mm = [-850.0, 0.0, -1500.0]
```

Outputs (:func:`write_coat`): ``thickness.ply`` (ASCII PLY, x y z in mm, scalar
``thickness_um``), ``thickness.csv`` (``x_mm,y_mm,z_mm,nx,ny,nz,area_mm2,thickness_um``),
``coat.json`` (statistics, probes, mass balance), ``coat_map.png`` and ``coat.html``.
"""

from __future__ import annotations

import io
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from planner.coat import (
    CoatResult,
    DepositOptions,
    GunParameters,
    SprayTrajectory,
    Surface,
    coat_statistics,
    predict,
    probe_thickness,
)
from planner.io.gun_file import job_gun, read_gun
from planner.io.job import MAX_JOB_BYTES, load_mesh
from planner.io.trajio import OutputDir
from robots.errors import InputError
from robots.tables import TomlTable
from robots.textfile import read_toml

__all__ = [
    "CoatSetup",
    "coat_setup",
    "parse_target",
    "coat_report",
    "write_coat",
    "read_stripe",
    "COAT_KEYS",
]

COAT_KEYS = {"gun", "mesh", "unit", "position", "rpy", "target_um", "occlusion", "probe"}
#: Bundled shell resolution for the coat. assumption: 1.6x the planning mesh (about 6-8 mm between
#: vertices, finer near the top), fine against the 12.5 mm footprint sigma.
SHELL_COAT_RESOLUTION = (200, 60)
#: Panel resolution for a raster_plane job, m. assumption: 5 mm.
PANEL_RESOLUTION = 0.005


@dataclass(frozen=True)
class CoatSetup:
    """What to coat and how: gun, surface (m), target band (m), probes (name, point m)."""

    gun: GunParameters
    surface: Surface
    target: tuple[float, float] | None
    probes: tuple[tuple[str, tuple[float, float, float]], ...]
    occlusion: bool
    workpiece: str
    gun_source: str


def parse_target(text: str | None, where: str = "--target") -> tuple[float, float] | None:
    """``"MIN,MAX"`` in µm -> (min, max) m; InputError unless 0 <= MIN < MAX."""
    if text is None:
        return None
    try:
        lo, hi = (float(x) for x in str(text).split(","))
    except ValueError:
        raise InputError(f"expected MIN,MAX in um, found {text!r}", where=where) from None
    return _band(lo, hi, None, where)


def _band(lo: float, hi: float, source: str | None, where: str) -> tuple[float, float]:
    """A film band in µm -> m; InputError unless finite, 0 <= lo < hi."""
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo < hi):
        raise InputError(f"expected 0 <= MIN < MAX um, found {lo:g}, {hi:g}", source, where)
    return lo * 1e-6, hi * 1e-6


def _coat_table(data: dict[str, Any], src: str) -> TomlTable:
    coat = TomlTable(data, src).sub("coat") or TomlTable({}, src, "coat.")
    coat.reject_unknown(COAT_KEYS)
    return coat


def _target(coat: TomlTable) -> tuple[float, float] | None:
    v = coat.table.get("target_um")
    if v is None:
        return None
    ok = isinstance(v, list) and len(v) == 2
    ok = ok and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)
    if not ok:
        raise coat.err("target_um", f"expected [MIN, MAX] in um, found {v!r}")
    return _band(float(v[0]), float(v[1]), coat.source, "key 'coat.target_um'")


def _probes(coat: TomlTable) -> tuple[tuple[str, tuple[float, float, float]], ...]:
    items = coat.table.get("probe", [])
    if not isinstance(items, list) or not all(isinstance(p, dict) for p in items):
        raise coat.err("probe", "expected [[coat.probe]] tables (name, position_mm)")
    out = []
    for i, item in enumerate(items):
        p = TomlTable(item, coat.source, f"coat.probe[{i}].")
        p.reject_unknown({"name", "position_mm"})
        pos = p.vec("position_mm")
        if pos is None:
            raise p.err("position_mm", "missing (a list of 3 numbers, mm)")
        out.append((p.text("name", f"P{i + 1}"), tuple(float(x) / 1e3 for x in pos)))
    return tuple(out)


def _job_surface(
    data: dict[str, Any], coat: TomlTable, base: Path, src: str
) -> tuple[Surface, str]:
    """The workpiece a job names: [coat] mesh, else its [pattern]'s."""
    if "mesh" in coat.table:
        mesh = load_mesh(base, coat)
        return Surface.from_mesh(mesh, str(base / coat.table["mesh"])), str(coat.table["mesh"])
    pattern = TomlTable(data, src).sub("pattern")
    kind = pattern.table.get("kind") if pattern is not None else None
    if kind == "shell":
        from planner.path.patterns import shell_mesh

        na, nu = SHELL_COAT_RESOLUTION
        return Surface.from_mesh(shell_mesh(n_around=na, n_up=nu), "shell"), "bundled shell"
    if kind == "raster_mesh":
        mesh = load_mesh(base, pattern)
        return Surface.from_mesh(mesh, str(base / pattern.table["mesh"])), pattern.table["mesh"]
    if kind == "raster_plane":
        return _plane_surface(pattern), "raster_plane rectangle"
    raise InputError(
        "the job names no workpiece: give [coat] mesh, a shell/raster pattern, or --workpiece",
        src,
        "[coat]",
    )


def _plane_surface(p: TomlTable) -> Surface:
    """The rectangle of a raster_plane pattern (mm keys), grown by 100 mm on every side."""
    for key in ("origin", "u", "v", "length_u", "length_v"):
        if key not in p.table:
            raise p.err(key, "missing (the raster_plane rectangle is the workpiece)")
    o, u, v = (np.asarray(p.vec(k), float) for k in ("origin", "u", "v"))
    lu, lv = (float(p.number(k, positive=True)) / 1e3 for k in ("length_u", "length_v"))
    u, v = u / np.linalg.norm(u), v / np.linalg.norm(v)
    centre = o / 1e3 + 0.5 * lu * u + 0.5 * lv * v
    grow = 0.2  # assumption: 100 mm beyond the rectangle catches the overspray of a 100 mm fan
    return Surface.panel(centre, np.cross(u, v), u, (lu + grow, lv + grow), PANEL_RESOLUTION)


def coat_setup(
    job: str | Path | None = None,
    workpiece: str | Path | None = None,
    unit: str = "mm",
    gun: str | Path | None = None,
    target_um: str | None = None,
    occlusion: bool | None = None,
) -> CoatSetup:
    """Gather the gun, surface, target and probes from a job and/or the command-line options
    (the options take precedence)."""
    data: dict[str, Any] = {}
    src, base = "(no job)", Path.cwd()
    if job is not None:
        src, base = str(job), Path(job).parent
        data = read_toml(job, "job TOML", MAX_JOB_BYTES)
    coat = _coat_table(data, src)
    target = parse_target(target_um) if target_um is not None else _target(coat)
    if gun is not None:
        g, gsrc = read_gun(gun), str(gun)
    else:
        g, gsrc = job_gun(data, base, src)
    if workpiece is not None:
        if unit not in ("mm", "m"):
            raise InputError(f"expected mm or m, found {unit!r}", where="--unit")
        mesh = load_mesh(
            Path.cwd(), TomlTable({"mesh": str(workpiece), "unit": unit}, "--workpiece")
        )
        surface, wp = Surface.from_mesh(mesh, str(workpiece)), str(workpiece)
    elif job is not None:
        surface, wp = _job_surface(data, coat, base, src)
    else:
        raise InputError("give --workpiece MESH or --job JOB.toml naming one", where="coat")
    occ = coat.table.get("occlusion", False) if occlusion is None else occlusion
    if not isinstance(occ, bool):
        raise coat.err("occlusion", f"expected true or false, found {occ!r}")
    return CoatSetup(g, surface, target, _probes(coat), occ, wp, gsrc)


# ----------------------------------------------------------------------------- stripe files
#: Largest stripe file. assumption: a stripe is at most a few thousand gauge readings.
MAX_STRIPE_BYTES = 10_000_000


def _meta(lines: list[str]) -> dict[str, str]:
    """``# key = value`` comment lines."""
    out = {}
    for line in lines:
        s = line.strip()
        if s.startswith("#") and "=" in s:
            k, v = s[1:].split("=", 1)
            out[k.strip()] = v.strip()
    return out


def _meta_num(meta: dict[str, str], key: str, given: float | None, src: str) -> float:
    """A stripe's speed or standoff: the option, else the ``# key = value`` line."""
    if given is not None:
        return float(given)
    if key not in meta:
        raise InputError(f"missing (a '# {key} = value' line or the option)", src, key)
    try:
        return float(meta[key])
    except ValueError:
        raise InputError(f"expected a number, found {meta[key]!r}", src, key) from None


def read_stripe(
    path: str | Path, speed_mm_s: float | None = None, standoff_mm: float | None = None
):
    """Read a measured stripe CSV.

    Format: ``#`` comment lines, among them ``# speed_mm_s = 200`` and ``# standoff_mm = 200``
    (the stroke's speed and the gun-to-plate distance, spray normal to a flat plate; the options
    override them), then the header ``offset_mm,thickness_um`` and one row per gauge reading:
    the position across the stroke (mm, any origin) and the dry film (µm, > 0).
    """
    from planner.coat import Stripe
    from robots.textfile import read_text

    src = str(path)
    lines = read_text(path, "stripe CSV", MAX_STRIPE_BYTES).splitlines()
    meta = _meta(lines)
    body = [
        (i + 1, ln) for i, ln in enumerate(lines) if ln.strip() and not ln.lstrip().startswith("#")
    ]
    if not body or [h.strip() for h in body[0][1].split(",")] != ["offset_mm", "thickness_um"]:
        raise InputError(
            "expected the header offset_mm,thickness_um", src, body[0][0] if body else None
        )
    rows = []
    for n, line in body[1:]:
        parts = line.split(",")
        try:
            if len(parts) != 2:
                raise ValueError
            rows.append([float(x) for x in parts])
        except ValueError:
            raise InputError(f"expected two numbers, found {line[:60]!r}", src, n) from None
    data = np.asarray(rows, float).reshape(-1, 2)
    speed = _meta_num(meta, "speed_mm_s", speed_mm_s, src) / 1e3
    standoff = _meta_num(meta, "standoff_mm", standoff_mm, src) / 1e3
    return Stripe(data[:, 0] / 1e3, data[:, 1] / 1e6, speed, standoff, src)


def stripe_text(
    offset: np.ndarray, thickness: np.ndarray, speed: float, standoff: float, note: str
) -> str:
    """A stripe CSV (SI arguments; mm and µm in the file)."""
    buf = io.StringIO()
    buf.write(f"# {note}\n# speed_mm_s = {speed * 1e3:g}\n# standoff_mm = {standoff * 1e3:g}\n")
    buf.write("offset_mm,thickness_um\n")
    for y, t in zip(offset, thickness):
        buf.write(f"{y * 1e3:.3f},{t * 1e6:.4f}\n")
    return buf.getvalue()


# ----------------------------------------------------------------------------- outputs
def coat_report(
    result: CoatResult, setup: CoatSetup, traj: SprayTrajectory, source: str
) -> dict[str, Any]:
    """The coat.json record: statistics, probes, mass balance, what went in."""
    stats = coat_statistics(result.surface, result.thickness, setup.target)
    names = [p[0] for p in setup.probes]
    pts = np.array([p[1] for p in setup.probes], float).reshape(-1, 3)
    probes = probe_thickness(result.surface, result.thickness, pts, names) if names else []
    g = setup.gun
    return {
        "source": source,
        "workpiece": setup.workpiece,
        "vertices": int(result.surface.vertices.shape[0]),
        "gun": {
            "from": setup.gun_source,
            "model": g.model.name,
            "flow_ml_min": g.flow_rate * 60e6,
            "solids_fraction": g.solids_fraction,
            "transfer_efficiency": g.transfer_efficiency,
            "standoff_mm": g.standoff * 1e3,
            **g.model.to_edge(g.standoff),
        },
        "occlusion": setup.occlusion,
        "spray_time_s": result.spray_time,
        "sprayed_solids_ml": result.sprayed_volume * 1e6,
        "deposited_solids_ml": result.deposited_volume * 1e6,
        "landed_share": result.deposited_volume / result.sprayed_volume,
        "sub_steps": result.sub_steps,
        "statistics": stats,
        "probes": probes,
        "assumptions": [
            "coated region: vertices with at least 20 % of the 95th-percentile film",
            "probes: the film at the nearest mesh vertex",
            "paint counts on surfaces at 0.5-1.5 x the gun's reference standoff",
        ],
    }


def _ply(surface: Surface, film_um: np.ndarray) -> str:
    """ASCII PLY: vertices in mm with the scalar thickness_um, and the triangles."""
    buf = io.StringIO()
    nv, nf = surface.vertices.shape[0], surface.faces.shape[0]
    buf.write(
        "ply\nformat ascii 1.0\ncomment sprayplan coat: x y z in mm, thickness_um in um\n"
        f"element vertex {nv}\nproperty float x\nproperty float y\nproperty float z\n"
        f"property float thickness_um\nelement face {nf}\nproperty list uchar int vertex_indices\n"
        "end_header\n"
    )
    np.savetxt(buf, np.column_stack([surface.vertices * 1e3, film_um]), fmt="%.4f")
    np.savetxt(buf, np.column_stack([np.full(nf, 3), surface.faces]), fmt="%d")
    return buf.getvalue()


def _csv(surface: Surface, film_um: np.ndarray) -> str:
    buf = io.StringIO()
    buf.write("# sprayplan coat: per-vertex dry film thickness\n")
    buf.write("x_mm,y_mm,z_mm,nx,ny,nz,area_mm2,thickness_um\n")
    data = np.column_stack([surface.vertices * 1e3, surface.normals, surface.areas * 1e6, film_um])
    np.savetxt(buf, data, delimiter=",", fmt="%.6g")
    return buf.getvalue()


def write_coat(
    out: OutputDir,
    result: CoatResult,
    report: dict[str, Any],
    traj: SprayTrajectory,
    plots: bool = True,
) -> None:
    """Stage thickness.ply, thickness.csv, coat.json, coat_map.png and coat.html in ``out``."""
    film_um = result.thickness * 1e6
    out.write_text("thickness.ply", _ply(result.surface, film_um))
    out.write_text("thickness.csv", _csv(result.surface, film_um))
    out.write_text("coat.json", json.dumps(report, indent=1, allow_nan=False) + "\n")
    lines = spray_polylines(traj)
    view = mean_axis(traj)
    if plots:
        from planner.io.coat_plots import plot_coat_map

        target = report["statistics"].get("target_um")
        plot_coat_map(
            out.path("coat_map.png"),
            result.surface,
            result.thickness,
            view,
            lines,
            report["probes"],
            None if target is None else (target[0] * 1e-6, target[1] * 1e-6),
            title=f"dry film thickness on the workpiece, motion: {report['source']}, seen along "
            "the mean spray axis",
        )
    from planner.io.coat_html import write_coat_html

    write_coat_html(
        out.path("coat.html"),
        result.surface,
        result.thickness,
        lines,
        report["statistics"],
        view,
        title=f"sprayplan coat: {report['workpiece']} ({report['source']})",
    )


def spray_polylines(traj: SprayTrajectory) -> list[np.ndarray]:
    """TCP positions (m) of every gun-on span."""
    out = []
    for t0, t1 in traj.spans:
        on = (traj.t >= t0) & (traj.t <= t1)
        if on.sum() >= 2:
            out.append(traj.position[on])
    return out


def mean_axis(traj: SprayTrajectory) -> np.ndarray:
    """The mean spray axis while the gun is on (the map's view direction)."""
    on = np.zeros(traj.t.size, bool)
    for t0, t1 in traj.spans:
        on |= (traj.t >= t0) & (traj.t <= t1)
    a = traj.axis[on].sum(axis=0) if on.any() else traj.axis.sum(axis=0)
    n = float(np.linalg.norm(a))
    return a / n if n > 0 else np.array([0.0, 0.0, -1.0])


def predict_setup(traj: SprayTrajectory, setup: CoatSetup) -> CoatResult:
    """:func:`planner.coat.predict` with the setup's gun, surface and occlusion."""
    return predict(traj, setup.surface, setup.gun, DepositOptions(occlusion=setup.occlusion))

"""Tracking sweep (issue 18): every controller on planned paths across seed 000's workspace.

Rectangles, circles and random smooth strokes on planes of random orientation (facing the arm)
inside seed 000's Table 2 workspace box, 100-300 mm/s, planned by the project
(:func:`planner.pipeline.plan` with ``robots/suspended7.toml``) and simulated under seed 000
Table 7 conditions: per-axis plant with the Table 6 averages, 250 Hz, c = 20, disturbance
``4 sin(4 pi t)`` -- for ``mdc``, ``mdc-ff`` and ``pid``; ``dff`` runs on the rigid plant at its
4 kHz (full sweep only).  Reported: the worst largest-absolute TCP error per world axis and
controller, over the whole trajectory and over the spraying strokes (the path), next to seed 000
Table 8; for ``mdc-ff`` also without the disturbance and at 1 kHz (what is disturbance, what is
sampling).

    python -m benchmarks.tracking_sweep [--quick] [-o DIR]
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path
from typing import Any, Final

import numpy as np

import robots
from benchmarks.provenance import checkout_commit, machine_info
from planner.path import patterns
from planner.path.patterns.reach import SHOULDER, WORKSPACE_BOX, check_reach
from planner.path.stroke import SprayPath, make_stroke
from planner.pipeline import PlanOptions, plan
from planner.sim import VerifyOptions, simulate_references
from robots.errors import InfeasibleError, InputError

#: Base seed of the sweep's random draws (fixed: the sweep is reproducible).
SWEEP_SEED: Final[int] = 18
#: Cases per shape: full sweep and ``--quick`` (which draws random strokes only, plus the known
#: case).  assumption: 6 (19 plans, ~3 min), 1 in quick (~10 s).
CASES_PER_SHAPE: Final[dict[bool, int]] = {False: 6, True: 1}
SPEED_RANGE: Final[tuple[float, float]] = (0.100, 0.300)  # m/s, issue 18: 100-300 mm/s
#: Controllers on the axis plant (Table 7 conditions) and on the rigid plant (full sweep only).
AXIS_CONTROLLERS: Final[tuple[str, ...]] = ("mdc", "mdc-ff", "pid")
RIGID_CONTROLLERS: Final[tuple[str, ...]] = ("dff",)
#: Target per controller: mm, and the part of the run it is judged on.
TARGETS_MM: Final[dict[str, tuple[float, str]]] = {
    # seed 000 Table 8: simulated largest error per axis <= 0.20 mm, on the path (the strokes;
    # the verification's verdict judges the same part, planner.sim.verdict)
    "mdc": (0.20, "strokes_mm"),
    "mdc-ff": (0.05, "whole_mm"),  # issue 18 target (beyond the seed), moves included
}
#: Smallest cosine between a plane's normal and the direction to the shoulder.
#: assumption: 0.3 (planes tilted up to ~72 deg away from facing the arm; beyond, the gun's
#: axis points past the wrist and the plans are mostly out of reach).
FACING_MIN: Final[float] = 0.3
_MAX_DRAWS: Final[int] = 400


def _plane(
    rng: np.random.Generator, centre: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A random plane through ``centre`` facing the shoulder: in-plane ``u``, ``v`` and normal."""
    to_arm = (SHOULDER - centre) / np.linalg.norm(SHOULDER - centre)
    while True:
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        if n @ to_arm >= FACING_MIN:
            break
    u = np.cross(n, rng.normal(size=3))
    u /= np.linalg.norm(u)
    return u, np.cross(n, u), n


def _in_box(points: np.ndarray) -> bool:
    """Whether every point (m) lies inside seed 000's Table 2 workspace box."""
    return bool(np.all((points >= WORKSPACE_BOX[:, 0]) & (points <= WORKSPACE_BOX[:, 1])))


def _shape(kind: str, rng: np.random.Generator) -> tuple[SprayPath, np.ndarray]:
    """One random ``kind`` path in a random plane and its corner/sample points (m)."""
    centre = WORKSPACE_BOX[:, 0] + rng.random(3) * np.ptp(WORKSPACE_BOX, axis=1)
    u, v, n = _plane(rng, centre)
    if kind == "circle":
        r = 0.1 + 0.3 * rng.random()  # assumption: radius 100-400 mm (Table 7: 400 mm)
        path = patterns.circle(centre - r * u, r, u, n, -n, check=False)
        phi = np.linspace(0.0, 2.0 * math.pi, 65)
        pts = centre + r * (np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v)
        return path, pts
    if kind == "rectangle":
        w, h = 0.2 + 0.4 * rng.random(2)  # assumption: sides 200-600 mm (Table 7: 500 mm)
        p0 = centre - 0.5 * w * u - 0.5 * h * v
        path = patterns.rectangle(p0, w, h, u, v, -n, check=False)
        return path, np.array([p0, p0 + w * u, p0 + w * u + h * v, p0 + h * v])
    length = 0.3 + 0.5 * rng.random()  # assumption: random strokes 300-800 mm, three legs
    d, pts = rng.normal(size=2), [np.zeros(2)]
    for _ in range(3):
        d = d / np.linalg.norm(d)
        pts.append(pts[-1] + d * length / 3.0)
        d = d + 0.8 * rng.normal(size=2)  # assumption: turns of up to ~50 deg between legs
    uv = np.array(pts) - np.mean(pts, axis=0)
    from scipy.interpolate import CubicSpline

    s = CubicSpline(np.linspace(0.0, 1.0, 4), uv, bc_type="natural")(np.linspace(0.0, 1.0, 120))
    p = centre + s[:, :1] * u + s[:, 1:] * v
    stroke = make_stroke(p, np.tile(-n, (p.shape[0], 1)), source="random stroke")
    return SprayPath((stroke,), name="random"), p


def sweep_cases(quick: bool) -> list[dict[str, Any]]:
    """The sweep's paths: ``CASES_PER_SHAPE`` reachable ones per shape, seeded (SI units)."""
    rng = np.random.default_rng(SWEEP_SEED)
    cases = []
    for kind in ("random",) if quick else ("rectangle", "circle", "random"):
        found = 0
        for _ in range(_MAX_DRAWS):
            path, pts = _shape(kind, rng)
            speed = SPEED_RANGE[0] + np.ptp(SPEED_RANGE) * rng.random()
            if not _in_box(pts):
                continue
            try:
                check_reach(path)
            except InfeasibleError:
                continue
            cases.append({"kind": kind, "path": path, "speed": float(speed)})
            found += 1
            if found == CASES_PER_SHAPE[quick]:
                break
    # the known worst case: a vertical 400 mm circle at 300 mm/s (normal +x)
    c = np.array([-1.3, 0.025, -0.85])
    ex, ey = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
    cases.append(
        {
            "kind": "circle (vertical, 400 mm, known case)",
            "path": patterns.circle(c - 0.4 * ey, 0.4, ey, ex, -ex, check=False),
            "speed": SPEED_RANGE[1],
        }
    )
    return cases


def _run_case(robot, case: dict[str, Any], controllers: tuple[str, ...]) -> dict[str, Any]:
    """Plan one case and simulate every controller on it (errors in mm)."""
    t0 = time.perf_counter()
    p = plan(case["path"], robot, PlanOptions(speed=case["speed"]))
    row: dict[str, Any] = {
        "kind": case["kind"],
        "speed_mm_s": 1e3 * case["speed"],
        "feasible": bool(p.feasible),
        "plan_s": time.perf_counter() - t0,
        "runs": {},
    }
    if not p.feasible:
        return row
    spans = [(s.t_start, s.t_end) for s in p.strokes]
    row["duration_s"] = float(p.t[-1] - p.t[0])
    variants = [(c, VerifyOptions(controller=c)) for c in controllers]
    if "mdc-ff" in controllers:
        variants += [
            ("mdc-ff no disturbance", VerifyOptions(controller="mdc-ff", disturbance=False)),
            ("mdc-ff 1 kHz", VerifyOptions(controller="mdc-ff", rate_hz=1000.0)),
            ("mdc no disturbance", VerifyOptions(controller="mdc", disturbance=False)),
            ("mdc 1 kHz", VerifyOptions(controller="mdc", rate_hz=1000.0)),
        ]
    for name, opts in variants:
        try:
            m = simulate_references(robot, p.t, p.q, p.qd, p.qdd, opts, spans=spans).metrics
        except (InfeasibleError, InputError) as exc:
            row["runs"][name] = {"error": str(exc)}
            continue
        row["runs"][name] = {
            "whole_mm": m["max_abs_error_mm"],
            "strokes_mm": m["max_abs_error_strokes_mm"],
            "passed": m["verdict"]["passed"],
            "spectral_radius": m["dual_loop_spectral_radius"],
            "saturation_fraction": m["torque_saturation_fraction"],
            "realtime_factor": m["realtime_factor"],
        }
    return row


def worst_cases(rows: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Per controller (variant): the worst error per axis over the sweep, whole and strokes."""
    out: dict[str, dict[str, Any]] = {}
    for row in rows:
        for name, run in row["runs"].items():
            w = out.setdefault(name, {"whole_mm": {}, "strokes_mm": {}, "errors": 0, "runs": 0})
            w["runs"] += 1
            if "error" in run:
                w["errors"] += 1
                continue
            for part in ("whole_mm", "strokes_mm"):
                for ax, val in run[part].items():
                    if val > w[part].get(ax, -1.0):
                        w[part][ax] = val
    for name, w in out.items():
        target, part = TARGETS_MM.get(name, (None, None))
        w["target_mm"], w["target_on"] = target, part
        if target is not None:
            worst = max(w[part].values(), default=math.nan)
            w["met"] = bool(worst <= target and w["errors"] == 0)
        else:
            w["met"] = None
    return out


def run(quick: bool = False) -> dict[str, Any]:
    """The sweep (``quick``: one random stroke plus the known case, axis plant only)."""
    robot = robots.load("suspended7")
    controllers = AXIS_CONTROLLERS + (() if quick else RIGID_CONTROLLERS)
    t0 = time.perf_counter()
    rows = [_run_case(robot, case, controllers) for case in sweep_cases(quick)]
    return {
        "benchmark": "tracking-sweep",
        "commit": checkout_commit(),
        "machine": machine_info(),
        "quick": bool(quick),
        "seed": SWEEP_SEED,
        "rows": rows,
        "worst": worst_cases(rows),
        "seed000_table8_mm": {"x": 0.20, "y": 0.20, "z": 0.20},  # seed 000 Table 8 (circle)
        "wall_time_s": time.perf_counter() - t0,
    }


def markdown(result: dict[str, Any]) -> str:
    """The worst case per controller and axis, mm, as a Markdown table."""
    lines = [
        "| controller | worst x / y / z, whole trajectory [mm] | worst x / y / z, strokes [mm] "
        "| target [mm] | met | runs (failed) |",
        "|---|---|---|---:|---|---|",
    ]
    for name, w in result["worst"].items():
        whole = " / ".join(f"{w['whole_mm'].get(a, math.nan):.4f}" for a in "xyz")
        strokes = " / ".join(f"{w['strokes_mm'].get(a, math.nan):.4f}" for a in "xyz")
        on = "strokes" if w["target_on"] == "strokes_mm" else "whole"
        tgt = "" if w["target_mm"] is None else f"<= {w['target_mm']:g} ({on})"
        met = "" if w["met"] is None else ("yes" if w["met"] else "NO")
        lines.append(
            f"| {name} | {whole} | {strokes} | {tgt} | {met} | {w['runs']} ({w['errors']}) |"
        )
    rows = result["rows"]
    lost = [f"{r['kind']} at {r['speed_mm_s']:.0f} mm/s" for r in rows if not r["feasible"]]
    lines.append(
        f"{len(rows)} planned paths, {len(lost)} infeasible (not simulated"
        + (f": {', '.join(lost)})" if lost else ")")
    )
    lines.append("seed 000 Table 8 (MDC, their simulation): <= 0.20 mm per axis")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="two cases, axis plant only")
    ap.add_argument("-o", "--outdir", default=str(Path(__file__).parent / "results"))
    args = ap.parse_args(argv)
    res = run(args.quick)
    out = Path(args.outdir)
    out.mkdir(parents=True, exist_ok=True)
    f = out / f"tracking-sweep-{res['commit']}{'-quick' if args.quick else ''}.json"
    f.write_text(json.dumps(res, indent=2))
    print(markdown(res))
    print(f"wrote {f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

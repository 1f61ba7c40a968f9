"""Simulated seconds per wall-clock second of each plant and controller (issue: verify).

A 60 s, 7-axis joint reference on suspended7 (smooth sines inside the limits, 250 Hz) is tracked
by every controller on the per-axis plant (seed 000 eq. 41, Table 6) and on the rigid-body plant
(pinocchio).  Targets: >= 50 (per-axis plant) and >= 5 (rigid plant) on one core, for the
closed-loop simulation of each controller; the end-to-end factor (with dff's identification
pre-run and fit) is reported next to it.

    python -m benchmarks.bench_sim [--seconds 60] [-o DIR]
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import subprocess  # noqa: E402
import time  # noqa: E402
from datetime import date  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import robots  # noqa: E402
from planner.sim import VerifyOptions, simulate_references  # noqa: E402

TARGETS = {"axis": 50.0, "rigid": 5.0}  # simulated s per wall-clock s (issue targets)


def reference(robot, seconds: float, rate: float = 250.0):
    """Smooth sines around mid-range, 10 % of each joint's range, 0.1-0.3 Hz (assumption)."""
    t = np.arange(0.0, seconds + 1e-9, 1.0 / rate)
    mid = 0.5 * (robot.lower + robot.upper)
    amp = 0.1 * (robot.upper - robot.lower) / 2
    w = 2 * np.pi * np.linspace(0.1, 0.3, robot.dof)
    q = mid + amp * np.sin(w * t[:, None])
    qd = amp * w * np.cos(w * t[:, None])
    qdd = -amp * w**2 * np.sin(w * t[:, None])
    return t, q, qd, qdd


def run(seconds: float = 60.0) -> dict:
    robot = robots.load("suspended7")
    t, q, qd, qdd = reference(robot, seconds)
    rows = []
    for plant, controller in (("axis", "mdc"), ("axis", "pid"), ("rigid", "pid"), ("rigid", "dff")):
        t0 = time.perf_counter()
        ver = simulate_references(
            robot, t, q, qd, qdd, VerifyOptions(controller=controller, plant=plant)
        )
        wall = time.perf_counter() - t0
        m = ver.metrics
        loop = ver.tracking.realtime_factor  # the closed-loop time loop alone
        rows.append(
            {
                "plant": plant,
                "controller": controller,
                "rate_hz": m.get("rate_hz"),
                "simulated_s": seconds,
                "wall_s": wall,
                "realtime_factor": loop,
                "realtime_factor_end_to_end": seconds / wall,
                "target": TARGETS[plant],
                "met": loop >= TARGETS[plant],
                "met_end_to_end": seconds / wall >= TARGETS[plant],
                "mean_tcp_error_mm": m.get("mean_tcp_error_mm"),
                "warnings": m.get("warnings", []),
            }
        )
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=True
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        commit = "nogit"
    return {
        "benchmark": "simulation",
        "date": date.today().isoformat(),
        "commit": commit,
        "machine": {"platform": platform.platform(), "cpus": os.cpu_count()},
        "robot": robot.name,
        "rows": rows,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0, help="simulated duration, s")
    ap.add_argument("-o", "--outdir", default=str(Path(__file__).parent / "results"))
    args = ap.parse_args(argv)
    res = run(args.seconds)
    out = Path(args.outdir)
    out.mkdir(parents=True, exist_ok=True)
    f = out / f"sim-{res['date']}-{res['commit']}.json"
    f.write_text(json.dumps(res, indent=2))
    print(
        "| plant | controller | rate [Hz] | closed loop: sim s / wall s | end to end | target | met (loop / end to end) |"
    )
    print("|---|---|---:|---:|---:|---:|---|")
    for r in res["rows"]:
        print(
            f"| {r['plant']} | {r['controller']} | {r['rate_hz']:g} | {r['realtime_factor']:.1f} | "
            f"{r['realtime_factor_end_to_end']:.1f} | >= {r['target']:g} | {'yes' if r['met'] else 'NO'} / "
            f"{'yes' if r['met_end_to_end'] else 'NO'} |"
        )
    print(
        "end to end = the whole simulate_references call: resampling, model set-up, for dff the PID pre-run and "
        "the feedforward fit (LAD and PSO), the closed loop and the metrics"
    )
    print(f"wrote {f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

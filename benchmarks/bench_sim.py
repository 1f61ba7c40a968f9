"""Simulated seconds per wall-clock second of each plant and controller (issue: verify).

A 60 s, 7-axis joint reference on suspended7 (smooth sines inside the limits, 250 Hz) is tracked
by every controller on the per-axis plant (seed 000 eq. 41, Table 6) and on the rigid-body plant
(pinocchio, 4 kHz).  Targets on one core: closed loop >= 50 on the per-axis plant and >= 20 on the
rigid plant (issue 17); end to end (the whole ``simulate_references`` call, with dff's
identification pre-run and fit) >= 10 for dff on the rigid plant (issue 17).  The rigid rows use
suspended7's dual-loop design (velocity loop scaled by ``M(q)``, planner.sim.dual_loop_design).

    python -m benchmarks.bench_sim [--seconds 60] [--engine auto|python] [-o DIR]

``--engine python`` runs the Python reference loop everywhere (the figures before the compiled
loop of planner.sim.controllers.closed_loop_compiled); ``auto`` (default) the compiled loop where
it applies (the rigid rows).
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

#: Simulated s per wall-clock s, per (plant, controller): closed loop, end to end (issue targets;
#: None: not a target, reported).
TARGETS: dict[tuple[str, str], tuple[float, float | None]] = {
    ("axis", "mdc"): (50.0, None),
    ("axis", "mdc-ff"): (50.0, None),
    ("axis", "pid"): (50.0, None),
    ("rigid", "pid"): (20.0, None),  # issue 17: rigid plant >= 20x real time closed loop
    ("rigid", "dff"): (20.0, 10.0),  # issue 17: simulate --controller dff >= 10x end to end
}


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


def run(seconds: float = 60.0, engine: str = "auto") -> dict:
    robot = robots.load("suspended7")
    t, q, qd, qdd = reference(robot, seconds)
    rows = []
    for plant, controller in TARGETS:
        t0, c0 = time.perf_counter(), time.process_time()
        ver = simulate_references(
            robot,
            t,
            q,
            qd,
            qdd,
            VerifyOptions(controller=controller, plant=plant, engine=engine),  # type: ignore[arg-type]
        )
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        m = ver.metrics
        loop = ver.tracking.realtime_factor  # the closed-loop time loop alone
        target, target_e2e = TARGETS[(plant, controller)]
        rows.append(
            {
                "plant": plant,
                "controller": controller,
                "rate_hz": m.get("rate_hz"),
                "simulated_s": seconds,
                "wall_s": wall,
                "realtime_factor": loop,
                "realtime_factor_cpu": ver.tracking.realtime_factor_cpu,
                "realtime_factor_end_to_end": seconds / wall,
                "target": target,
                "target_end_to_end": target_e2e,
                "met": loop >= target,
                "met_end_to_end": None if target_e2e is None else seconds / wall >= target_e2e,
                "cpu_s": cpu,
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
        "machine": {
            "platform": platform.platform(),
            "cpus": os.cpu_count(),
            "load_average_1min": os.getloadavg()[0],
        },
        "robot": robot.name,
        "engine": engine,
        "rows": rows,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0, help="simulated duration, s")
    ap.add_argument(
        "--engine", choices=("auto", "python"), default="auto", help="closed-loop engine"
    )
    ap.add_argument("-o", "--outdir", default=str(Path(__file__).parent / "results"))
    args = ap.parse_args(argv)
    res = run(args.seconds, args.engine)
    out = Path(args.outdir)
    out.mkdir(parents=True, exist_ok=True)
    f = out / f"sim-{res['date']}-{res['commit']}-{args.engine}.json"
    f.write_text(json.dumps(res, indent=2))
    print(
        "| plant | controller | rate [Hz] | closed loop: sim s / wall s | closed loop per CPU s | "
        "end to end | end to end per CPU s | target (loop / end to end) | met |"
    )
    print("|---|---|---:|---:|---:|---:|---:|---|---|")
    for r in res["rows"]:
        e2e = "-" if r["target_end_to_end"] is None else f">= {r['target_end_to_end']:g}"
        met = "yes" if r["met"] else "NO"
        if r["met_end_to_end"] is not None:
            met += " / " + ("yes" if r["met_end_to_end"] else "NO")
        print(
            f"| {r['plant']} | {r['controller']} | {r['rate_hz']:g} | {r['realtime_factor']:.1f} | "
            f"{r['realtime_factor_cpu']:.1f} | {r['realtime_factor_end_to_end']:.1f} | {r['simulated_s'] / r['cpu_s']:.1f} | "
            f">= {r['target']:g} / {e2e} | {met} |"
        )
    print(
        "end to end = the whole simulate_references call: resampling, model set-up, for dff the PID pre-run and "
        "the feedforward fit (LAD and PSO), the closed loop and the metrics"
    )
    print(
        f"engine {args.engine}; met is judged on wall time; with auto the rigid rows run the "
        "compiled loop (planner.sim.controllers.closed_loop_compiled, numba, cached after its "
        "first compile)"
    )
    print(f"load average at the end: {os.getloadavg()[0]:.2f} (1 min)")
    print(f"wrote {f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

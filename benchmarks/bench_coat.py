"""Coat prediction speed and memory (issue 13): a 100,000-vertex mesh and a 10,000-sample
trajectory in under 10 s with under 2 GB, on one core; and how it scales.

The case: a flat 1 x 1 m panel meshed to ~100k vertices and a zig-zag raster over it at 200 mm
standoff, 200 mm/s, 250 Hz, pitch 50 mm (assumption: the bundled shell job's settings), cut to
10,000 samples, the default Gaussian gun (planner.coat.gun).  The scaling runs halve and double
the vertices and the samples.  Peak memory is the process's peak resident set
(``resource.getrusage``), which includes the interpreter and numpy (about 100 MB).

    python -m benchmarks.bench_coat [--quick] [-o DIR]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import resource  # noqa: E402
import subprocess  # noqa: E402
import time  # noqa: E402
from datetime import date  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from planner.coat import GunParameters, SprayTrajectory, Surface, predict  # noqa: E402

TARGET_S, TARGET_MB = 10.0, 2048.0  # issue 13
#: assumption: the bundled shell job's standoff, speed, rate and pitch.
STANDOFF, SPEED, RATE, PITCH = 0.2, 0.2, 250.0, 0.05


def raster(samples: int, side: float = 1.0) -> SprayTrajectory:
    """A zig-zag raster over a ``side`` x ``side`` m panel at z = 0, ``samples`` long, gun on
    on the passes and off on the steps between them."""
    step = SPEED / RATE
    n_pass = int(side / PITCH)
    pts, spans, t = [], [], 0.0
    for k in range(n_pass):
        y = -0.5 * side + (k + 0.5) * PITCH
        xs = np.arange(-0.5 * side, 0.5 * side + 1e-12, step)
        xs = xs if k % 2 == 0 else xs[::-1]
        spans.append((t, t + (xs.size - 1) / RATE))
        pts.append(np.column_stack([xs, np.full(xs.size, y), np.full(xs.size, STANDOFF)]))
        t += xs.size / RATE
    p = np.concatenate(pts)
    reps = int(np.ceil(samples / p.shape[0]))
    p = np.concatenate([p] * reps)[:samples]
    period = sum(len(x) for x in pts) / RATE
    spans = [(a + r * period, b + r * period) for r in range(reps) for a, b in spans]
    ts = np.arange(p.shape[0]) / RATE
    z = np.tile([0.0, 0.0, -1.0], (p.shape[0], 1))
    x = np.tile([1.0, 0.0, 0.0], (p.shape[0], 1))
    return SprayTrajectory(ts, p, z, x, tuple(spans))


def panel(vertices: int, side: float = 1.0) -> Surface:
    """A flat ``side`` m square with about ``vertices`` vertices."""
    res = side / (np.sqrt(vertices) - 1.0)
    return Surface.panel([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0], (side, side), res)


def run(vertices: int, samples: int) -> dict:
    """Time one prediction."""
    surf, traj = panel(vertices), raster(samples)
    t0 = time.perf_counter()
    res = predict(traj, surf, GunParameters())
    wall = time.perf_counter() - t0
    return {
        "vertices": int(surf.vertices.shape[0]),
        "samples": int(traj.t.size),
        "sub_steps": res.sub_steps,
        "wall_s": wall,
        "landed_share": res.deposited_volume / res.sprayed_volume,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the main case only")
    ap.add_argument("-o", "--outdir", default=None, help="write a results JSON here")
    args = ap.parse_args(argv)
    main_case = run(100_000, 10_000)
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    main_case["peak_rss_mb"] = peak_mb
    cases = [main_case]
    if not args.quick:
        for nv, ns in ((50_000, 10_000), (200_000, 10_000), (100_000, 5_000), (100_000, 20_000)):
            cases.append(run(nv, ns))
    for c in cases:
        print(
            f"{c['vertices']:>8d} vertices x {c['samples']:>6d} samples: {c['wall_s']:6.2f} s "
            f"({c['sub_steps']} time steps)"
        )
    ok = main_case["wall_s"] < TARGET_S and peak_mb < TARGET_MB
    print(
        f"100k x 10k: {main_case['wall_s']:.2f} s (target < {TARGET_S:g} s), peak RSS "
        f"{peak_mb:.0f} MB (target < {TARGET_MB:g} MB): {'PASS' if ok else 'FAIL'}"
    )
    if args.outdir:
        out = Path(args.outdir)
        out.mkdir(parents=True, exist_ok=True)
        rev = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=False
        ).stdout.strip()
        rec = {
            "benchmark": "coat",
            "date": date.today().isoformat(),
            "commit": rev,
            "machine": platform.platform(),
            "python": platform.python_version(),
            "targets": {"wall_s": TARGET_S, "peak_rss_mb": TARGET_MB},
            "cases": cases,
            "pass": ok,
        }
        path = out / f"coat-{rec['date']}-{rev}.json"
        path.write_text(json.dumps(rec, indent=1) + "\n", encoding="utf-8")
        print(f"wrote {path}")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())

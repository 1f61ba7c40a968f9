"""Start-up and plots: ``cli.py plan`` of the 2,000-sample rectangle, with plots and without
(issue 17: <= 2 s wall with plots), ``cli.py --help`` and ``import planner.pipeline``.

The rectangle is seed 000 Table 7's 500 mm one (``patterns.rectangle()``, 1,984 path samples)
as a waypoint CSV, planned for suspended7 at 300 mm/s.  Each command runs ``--repeats`` times
in a fresh interpreter, the commands interleaved; the table gives the best and the median wall
time and CPU time (user + system of the process and its children: the plot workers), with the
load average before and after.  ``--root`` times another checkout (e.g. the commit before), with
this interpreter.

    python -m benchmarks.bench_startup [--repeats 5] [--root DIR]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGET_S = 2.0  # issue 17: plan of the 2,000-sample rectangle with plots, wall
ROOT = Path(__file__).resolve().parent.parent


def _commands(tmp: Path) -> dict[str, list[str]]:
    """The timed commands by name (argv, run in ``root``)."""
    from planner.path import patterns
    from planner.path.waypoints import write_waypoints_csv

    csv = tmp / "rect.csv"
    write_waypoints_csv(csv, patterns.rectangle())
    plan = [sys.executable, "cli.py", "plan", str(csv), "--robot", "suspended7", "--speed", "300"]
    return {
        "plan, plots": [*plan, "-o", str(tmp / "plots"), "--force"],
        "plan --no-plots": [*plan, "-o", str(tmp / "no-plots"), "--force", "--no-plots"],
        "cli.py --help": [sys.executable, "cli.py", "--help"],
        "import planner.pipeline": [sys.executable, "-c", "import planner.pipeline"],
    }


def _timed(argv: list[str], cwd: Path) -> tuple[float, float]:
    """Wall and CPU time (s) of one run of ``argv`` (CPU: the run and its children)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(argv, cwd=cwd, check=True, capture_output=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def run(repeats: int, root: Path) -> dict[str, list[tuple[float, float]]]:
    """``repeats`` (wall, CPU) pairs per command, interleaved."""
    with tempfile.TemporaryDirectory(prefix="bench-startup-") as tmp:
        commands = _commands(Path(tmp))
        times: dict[str, list[tuple[float, float]]] = {name: [] for name in commands}
        for _ in range(repeats):
            for name, argv in commands.items():
                times[name].append(_timed(argv, root))
    return times


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5, help="runs per command (default 5)")
    ap.add_argument("--root", type=Path, default=ROOT, help="checkout to time (default: this)")
    args = ap.parse_args(argv)
    load0 = os.getloadavg()[0]
    times = run(args.repeats, args.root.resolve())
    load1 = os.getloadavg()[0]
    print(f"| command | wall best / median, s | CPU best / median, s |  ({args.root})")
    print("|---|---|---|")
    for name, runs in times.items():
        wall, cpu = [w for w, _ in runs], [c for _, c in runs]
        print(
            f"| {name} | {min(wall):.2f} / {statistics.median(wall):.2f} "
            f"| {min(cpu):.2f} / {statistics.median(cpu):.2f} |"
        )
    best = min(w for w, _ in times["plan, plots"])
    verdict = "met" if best <= TARGET_S else "missed"
    print(f"target plan with plots <= {TARGET_S:g} s wall: {verdict} (best {best:.2f} s)")
    print(f"load {load0:.2f} -> {load1:.2f}, {os.cpu_count()} CPUs, {args.repeats} runs each")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Example 06 - verify a plan by simulating the robot's controller tracking it.

    python examples/06_verify_by_simulation.py [OUTDIR]     (default examples/out/06/)

Plans ``panel.csv`` with ``--verify mdc`` (seed 000's manifold deformation control on the
identified per-axis plant, with the Table 7 disturbance), then simulates a plain PID on the same
trajectory with ``simulate`` and compares the TCP errors (tracking.json, docs/outputs.md).
"""

import json

from _common import HERE, out_dir, sprayplan

out = out_dir("06")
plan_dir = out / "plan"
panel = HERE / "panel.csv"
sprayplan(
    "plan", panel, "--robot suspended7 --speed 200 -o", plan_dir, "--verify mdc --no-plots --force"
)
trajectory = plan_dir / "trajectory.csv"
# PID cannot reject the disturbance (seed 000's own finding): its verification fails the
# 0.20 mm tolerance of Table 8, so simulate exits 1 - with its files written
sprayplan(
    "simulate",
    trajectory,
    "--robot suspended7 --controller pid -o",
    out / "pid",
    "--force",
    expect=1,
)
for name, path in (("mdc", plan_dir / "verify"), ("pid", out / "pid")):
    tr = json.loads((path / "tracking.json").read_text())
    ax = ", ".join(f"{k} {v:.3f}" for k, v in tr["max_abs_error_mm"].items())
    print(
        f"{name}: largest TCP error per axis {ax} mm; mean {tr['mean_tcp_error_mm']:.3f} mm "
        f"({tr['plant']} plant, {tr['rate_hz']:g} Hz)"
    )
print("seed 000 Table 8 reports <= 0.20 mm per axis for MDC")

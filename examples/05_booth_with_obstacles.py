"""Example 05 - plan inside a booth: obstacles as [[scene.box]] tables in the job.

    python examples/05_booth_with_obstacles.py [OUTDIR]     (default examples/out/05/)

``examples/booth.toml`` plans ``panel.csv`` with the panel, a ceiling plenum, a back wall and the
floor as boxes.  With obstacles the plan is certified collision free at every output sample and
between samples; the report gives the smallest clearance, a certified lower bound on it and the
closest pair (robot capsule, obstacle).  Then the independent checker re-checks the trajectory
against the same scene.
"""

import json

from _common import HERE, out_dir, sprayplan

out = out_dir("05")
sprayplan("plan", HERE / "booth.toml", "-o", out / "plan", "--no-plots --force")
report = json.loads((out / "plan" / "report.json").read_text())
print(
    f"\nfeasible {report['feasible']}: smallest clearance {report['min_clearance_mm']:.1f} mm "
    f"(certified at least {report['clearance_lower_bound_mm']:.1f} mm between samples), "
    f"closest pair {report['closest_pair']}"
)
trajectory = out / "plan" / "trajectory.csv"
sprayplan(
    "check",
    trajectory,
    "--robot suspended7 --path",
    HERE / "panel.csv",
    "--scene",
    HERE / "booth.toml",
)

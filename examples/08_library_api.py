"""Example 08 - cell software calling the library directly (no files in, arrays out).

    python examples/08_library_api.py [OUTDIR]     (default examples/out/08/)

What a cell controller's software does: build the strokes from its own data (here: two passes in
metres), plan, refuse an infeasible plan with the reason, check the result independently, and
hand the joint references over (here: written as trajectory.csv with report.json into OUTDIR
through the same atomic writer the CLI uses).  SI units in the library: m, m/s, rad, s.
"""

import numpy as np
from _common import out_dir

import robots
from planner.check import check_trajectory
from planner.io.outputs import write_plan
from planner.io.trajio import OutputDir
from planner.path import SprayPath, make_stroke
from planner.pipeline import PlanOptions, plan
from planner.redundancy import RedundancyOptions
from robots.errors import InfeasibleError, InputError

out = out_dir("08")
robot = robots.load("suspended7")  # or robots.load("path/to/robot.toml")

# Two 200 mm passes, 50 mm apart, spraying along -x (gun -> part), positions in metres.
axis = np.array([-1.0, 0.0, 0.0])
passes = [
    np.array([[-1.10, -0.10, -1.00], [-1.10, 0.10, -1.00]]),
    np.array([[-1.10, 0.10, -1.05], [-1.10, -0.10, -1.05]]),
]
path = SprayPath(
    tuple(make_stroke(p, axis, source=f"pass {k + 1}") for k, p in enumerate(passes)),
    name="two passes",
)
options = PlanOptions(speed=0.2, redundancy=RedundancyOptions(method="qp"))  # 200 mm/s

try:
    result = plan(path, robot, options)
except InputError as exc:  # a pose out of reach, a bad argument: exit code 2 at the CLI
    raise SystemExit(f"bad input: {exc}") from None
except InfeasibleError as exc:
    raise SystemExit(f"infeasible: {exc}") from None
if not result.feasible:  # e.g. a joint limit on the way: report["failure"] says where and why
    raise SystemExit(f"infeasible: {result.report['failure']}")

print(f"planned {len(result.t)} samples at {options.rate_hz:g} Hz, {result.t[-1]:.2f} s")
print(f"TCP deviation {result.report['max_tcp_deviation_mm']:.1e} mm")
for st in result.strokes:
    r = np.degrees(st.redundancy.r)
    print(
        f"  stroke {st.index + 1}: branch {st.redundancy.branch}, arm angle {r.min():.1f}..{r.max():.1f} deg"
    )

# An independent check (limits, jerk, path) before the references go to the drives.
check = check_trajectory(result.t, result.q, result.qd, result.qdd, robot, path=path)
print(f"independent check: {'SAFE' if check.safe else 'UNSAFE'}")

# The closed-form IK of the first sample's pose, at its arm angle: every branch within limits.
q0 = result.q[0]
print(f"IK of the start pose: {len(robot.ik(robot.fk(q0), robot.redundancy_of(q0)))} branches")

with OutputDir(out / "plan", force=True) as staged:  # all files or none
    write_plan(staged, result, plots=False)
    staged.commit()
print(f"wrote {out / 'plan'}/: trajectory.csv, report.json")

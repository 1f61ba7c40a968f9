"""Example 04 - a robot described by a URDF (any serial arm of revolute/prismatic joints).

    python examples/04_urdf_robot.py [OUTDIR]     (default examples/out/04/)

``examples/spray6_urdf.toml`` names ``spray6.urdf`` (seed 001's 6-axis arm written as a URDF) and
its TCP frame.  Its joint axes are those of a UR-type arm, so the loader finds that closed form in
it and proves it against pinocchio's forward kinematics at load (a URDF that is no SRS, UR or OPW
arm would be followed with damped least squares instead, more slowly; ``fk`` prints which).  The
example compares the URDF's forward kinematics with the bundled closed-form spray6 and plans
``examples/line6.csv``.
"""

import json

from _common import HERE, out_dir, sprayplan

out = out_dir("04")
urdf_robot = HERE / "spray6_urdf.toml"
q = "20 -60 70 -30 45 10"  # deg
print("the same joint values through the URDF and through the closed form:")
sprayplan("fk --robot", urdf_robot, q)
sprayplan("fk --robot spray6", q)
sprayplan(
    "plan", HERE / "line6.csv", "--robot", urdf_robot, "--speed 100 -o", out / "plan", "--force"
)
report = json.loads((out / "plan" / "report.json").read_text())
print(
    f"\nURDF robot {report['robot']}: feasible {report['feasible']}, "
    f"method {report['redundancy']['method']}, TCP deviation {report['max_tcp_deviation_mm']:.1e} mm"
)
print(f"IK: {report['ik_solver']}")

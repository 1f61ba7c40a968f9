"""Example 03 - describe your own 7-axis SRS arm in a robot TOML and plan with it.

    python examples/03_your_own_srs_robot.py [OUTDIR]     (default examples/out/03/)

``examples/my_srs7.toml`` is a floor-mounted 7-axis arm (link lengths, limits, mount, tool).
The example checks the description with forward and inverse kinematics, asks where the arm can
hold the gun pointing down (``workspace``), then plans ``examples/plate_job.toml`` (a raster over
a plate placed inside that region).
"""

import json

from _common import HERE, out_dir, sprayplan

out = out_dir("03")
robot = HERE / "my_srs7.toml"
# 1. forward kinematics of a bent pose (deg): where is the TCP, where does the gun point?
sprayplan("fk --robot", robot, "0 45 0 -90 0 -45 0")
# 2. inverse kinematics: every branch that puts the gun 500 mm in front, 350 mm up, pointing down
#    (rpy 180 0 0 turns the TCP z axis to -z), at an arm angle of 90 deg (the elbow
#    swung sideways; at 0 deg this pose leaves a joint limit: try it)
sprayplan("ik --robot", robot, "--xyz 500 0 350 --rpy 180 0 0 --redundancy 90")
# 3. where can it spray straight down?  (box in mm, workspace.png)
sprayplan("workspace --robot", robot, "--axis 0 0 -1 --step 100 -o", out / "workspace", "--force")
# 4. plan the plate job (the job names the robot file)
sprayplan("plan", HERE / "plate_job.toml", "-o", out / "plan", "--no-plots --force")
report = json.loads((out / "plan" / "report.json").read_text())
print(f"\nrobot {report['robot']}: feasible {report['feasible']}, {len(report['strokes'])} passes")

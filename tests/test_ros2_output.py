"""``plan --format ros2`` (trajectory.yaml) and the stroke / gun columns of trajectory.csv.

Oracles: the YAML loaded by PyYAML (the parser ROS 2's Python tools use) compared field by field
with trajectory.csv read by the checker's own parser, each message field named as in
trajectory_msgs/msg/JointTrajectory; the events compared with report.json's stroke times; the
joint values of a robot with a controller convention (kr6r700: signs -1 on A1, A4, A6) mapped
back by the convention and checked with the robot's forward kinematics.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

import cli
import robots
from planner.checks.parse import parse_trajectory_csv
from planner.io.ros2 import duration, yaml_float
from planner.io.trajio import read_trajectory

# Two strokes 300 mm long in front of kr6r700's base, spraying down (mm; gun -> part).
TWO_STROKES = """x,y,z,nx,ny,nz,stroke
450,-150,200,0,0,-1,1
450,150,200,0,0,-1,1
400,150,200,0,0,-1,2
400,-150,200,0,0,-1,2
"""


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    d = tmp_path_factory.mktemp("ros2")
    (d / "path.csv").write_text(TWO_STROKES)
    out = d / "out"
    code = cli.main(
        ["plan", str(d / "path.csv"), "--robot", "kr6r700", "--format", "ros2", "--no-plots"]
        + ["--redundancy", "fixed", "--speed", "200", "-o", str(out)]
    )
    assert code == 0
    return out


def test_yaml_is_a_joint_trajectory_message(planned):
    robot = robots.load("kr6r700")
    msg = yaml.safe_load((planned / "trajectory.yaml").read_text())
    assert set(msg) == {"header", "joint_names", "points"}
    assert msg["header"] == {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""}
    assert msg["joint_names"] == list(robot.joint_names)
    t, q, qd, qdd = parse_trajectory_csv(planned / "trajectory.csv", robot.dof)
    assert len(msg["points"]) == t.size
    for k in (0, 1, t.size // 2, t.size - 1):
        p = msg["points"][k]
        assert set(p) == {"positions", "velocities", "accelerations", "effort", "time_from_start"}
        for field, ref in (("positions", q), ("velocities", qd), ("accelerations", qdd)):
            assert all(type(v) is float for v in p[field])  # rclpy refuses ints in float64[]
            np.testing.assert_array_equal(p[field], ref[k])
        d = p["time_from_start"]
        assert set(d) == {"sec", "nanosec"} and 0 <= d["nanosec"] < 10**9
        assert d["sec"] + d["nanosec"] * 1e-9 == pytest.approx(t[k] - t[0], abs=1e-9)


def test_csv_events_follow_the_strokes(planned):
    robot = robots.load("kr6r700")
    lines = [ln for ln in (planned / "trajectory.csv").read_text().splitlines() if ln[:1] != "#"]
    header = lines[0].split(",")
    assert header[-2:] == ["stroke", "gun"] and len(header) == 1 + 3 * robot.dof + 2
    data = np.loadtxt(lines[1:], delimiter=",")
    t, stroke, gun = data[:, 0], data[:, -2], data[:, -1]
    assert set(np.unique(gun)) == {0.0, 1.0} and np.array_equal(gun, (stroke > 0) * 1.0)
    report = json.loads((planned / "report.json").read_text())
    assert len(report["strokes"]) == 2
    for i, st in enumerate(report["strokes"]):
        on = (t >= st["t_start_s"] + 1e-9) & (t <= st["t_end_s"] - 1e-9)
        assert on.any() and np.all(stroke[on] == i + 1)
    between = (t > report["strokes"][0]["t_end_s"] + 1e-6) & (
        t < report["strokes"][1]["t_start_s"] - 1e-6
    )
    assert between.any() and np.all(stroke[between] == 0) and np.all(gun[between] == 0)
    # both readers accept the new columns and give the same joints
    a = read_trajectory(planned / "trajectory.csv", robot.dof)
    b = parse_trajectory_csv(planned / "trajectory.csv", robot.dof)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)


def test_csv_holds_the_controllers_joint_values(planned):
    """Spraying, the TCP is on the path: fk of the file's values mapped back by the convention."""
    robot = robots.load("kr6r700")
    _, q_c, _, _ = parse_trajectory_csv(planned / "trajectory.csv", robot.dof)
    conv = robot.joint_convention
    assert not conv.is_identity
    tcp = robot.fk(conv.to_family(q_c))[:, :3, 3] * 1000.0
    assert np.abs(tcp[:, 2] - 200.0).min() < 1e-3  # the strokes are at z = 200 mm
    # read as family values (no conversion) the same file would be elsewhere
    wrong = robot.fk(np.clip(q_c, robot.lower, robot.upper))[:, :3, 3] * 1000.0
    assert np.abs(wrong - tcp).max() > 10.0
    assert cli.main(["check", str(planned / "trajectory.csv"), "--robot", "kr6r700"]) == 0


@pytest.mark.parametrize(
    "x, text", [(0.0, "0.0"), (1e-05, "1.0e-05"), (-2.5e20, "-2.5e+20"), (0.1, "0.1")]
)
def test_yaml_float_is_a_yaml_float(x, text):
    assert yaml_float(x) == text
    assert yaml.safe_load(yaml_float(x)) == x and type(yaml.safe_load(yaml_float(x))) is float


@pytest.mark.parametrize(
    "t, want",
    [(0.0, (0, 0)), (1.5, (1, 500_000_000)), (2.9999999999, (3, 0)), (0.004, (0, 4_000_000))],
)
def test_duration_sec_nanosec(t, want):
    assert duration(t) == want

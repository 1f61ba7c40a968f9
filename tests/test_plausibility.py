"""Plausibility warnings on user files (planner/io/plausibility.py): each fires on the slip it
names, stays silent on the bundled robots and shipped examples, and never changes the exit code.
"""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np
import pytest

import robots
from planner.io import plausibility as P
from robots.loader import DEFAULT_JERK, DEFAULT_VELOCITY

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SRS = (EXAMPLES / "my_srs7.toml").read_text()


def _robot(tmp_path: Path, text: str) -> robots.Robot:
    f = tmp_path / "r.toml"
    f.write_text(text)
    return robots.load(f)


@pytest.mark.parametrize("name", robots.bundled_names())
def test_bundled_robots_raise_no_warning(name: str) -> None:
    robot = robots.load(name)
    assert robot.defaulted_keys == ()
    assert P.robot_warnings(robot) == []


def test_shipped_example_robot_raises_no_warning() -> None:
    assert P.robot_warnings(robots.load(EXAMPLES / "my_srs7.toml")) == []


def test_missing_limit_keys_are_named_with_their_default(tmp_path: Path) -> None:
    lines = [ln for ln in SRS.splitlines() if not ln.startswith(("velocity", "jerk"))]
    robot = _robot(tmp_path, "\n".join(lines))
    assert robot.defaulted_keys == ("velocity", "jerk")
    # the loader really used the defaults the warnings name
    np.testing.assert_array_equal(robot.velocity_limit, DEFAULT_VELOCITY)
    np.testing.assert_array_equal(robot.jerk_limit, DEFAULT_JERK)
    w = P.robot_warnings(robot)
    assert len(w) == 2
    assert "no 'velocity' key" in w[0] and f"{DEFAULT_VELOCITY:g} rad/s" in w[0]
    assert "no 'jerk' key" in w[1] and f"{DEFAULT_JERK:g} rad/s^3" in w[1]
    assert all(str(tmp_path / "r.toml") in x for x in w)  # the file is named


def test_tool_in_millimetres_warns(tmp_path: Path) -> None:
    text = SRS.replace("xyz = [0.0, 0.0, 0.150]", "xyz = [0.0, 0.0, 150.0]")
    assert text != SRS
    w = P.robot_warnings(_robot(tmp_path, text))
    assert any("[tool] xyz" in x and "150 m" in x for x in w)
    assert any("reaches" in x and "cm or mm" in x for x in w)  # a 150 m gun: a 151 m reach


def test_links_in_centimetres_warn(tmp_path: Path) -> None:
    # 34, 40, 40, 12.6: centimetres, all below the 20 m refusal bound of the loader
    text = (
        SRS.replace("l_bs = 0.340", "l_bs = 3.40")
        .replace("l_se = 0.400", "l_se = 4.00")
        .replace("l_ew = 0.400", "l_ew = 4.00")
    )
    w = P.robot_warnings(_robot(tmp_path, text))
    assert len(w) == 1 and "reaches" in w[0]
    # the reach the warning cites is the estimate: well above 5 m, below the summed lengths
    reach = float(w[0].split("reaches ")[1].split(" m")[0])
    assert 5.0 < reach <= 3.40 + 4.00 + 4.00 + 0.126 + 0.150 + 1e-9


def test_path_far_beyond_reach_warns_and_near_path_does_not() -> None:
    robot = robots.load("suspended7")
    reach = P.reach_estimate(robot)
    mount = robot.mount[:3, 3]
    near = [mount + np.array([[0.5, 0.0, -0.5], [0.6, 0.1, -0.5]])]
    assert P.path_warnings(near, robot) == []
    # the same path in 0.1 mm read as mm: ten times farther
    far = [mount + 10.0 * (near[0] - mount) * (P.PATH_REACH_FACTOR * reach / 0.5)]
    (w,) = P.path_warnings(far, robot)
    assert "from the robot's mount" in w and f"{reach * 1e3:.0f} mm" in w


def test_rail_robot_distance_is_from_the_rail() -> None:
    robot = robots.load("puma-rail")
    reach = P.reach_estimate(robot)
    a = robot.base_pose(robot.rail.lower)[:3, 3]
    b = robot.base_pose(robot.rail.upper)[:3, 3]
    # a point beside the far end of the rail, within the reach from the carriage there
    p = b + 0.5 * reach * np.array([0.0, 0.0, 1.0])
    np.testing.assert_allclose(P._distance_from_mount(robot, p[None]), 0.5 * reach, rtol=1e-12)
    # the midpoint of the rail is on it
    np.testing.assert_allclose(P._distance_from_mount(robot, ((a + b) / 2)[None]), 0.0, atol=1e-12)


def test_emit_prints_one_line_each() -> None:
    buf = io.StringIO()
    assert P.emit(["a b", "c"], buf) == ["a b", "c"]
    assert buf.getvalue() == "warning: a b\nwarning: c\n"


def test_cli_warns_on_stderr_in_the_report_and_keeps_the_exit_code(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    import cli

    lines = [ln for ln in SRS.splitlines() if not ln.startswith("acceleration")]
    (tmp_path / "r.toml").write_text("\n".join(lines))
    job = (EXAMPLES / "plate_job.toml").read_text()
    robot_line = next(ln for ln in job.splitlines() if ln.startswith("robot"))
    (tmp_path / "job.toml").write_text(job.replace(robot_line, 'robot = "r.toml"'))
    ref = cli.main(
        ["plan", str(EXAMPLES / "plate_job.toml"), "-o", str(tmp_path / "a"), "--no-plots"]
    )
    capsys.readouterr()
    code = cli.main(["plan", str(tmp_path / "job.toml"), "-o", str(tmp_path / "b"), "--no-plots"])
    err = capsys.readouterr().err
    assert code == ref == 0
    assert [ln for ln in err.splitlines() if ln.startswith("warning:")] == [
        ln for ln in err.splitlines() if "acceleration" in ln
    ]
    assert len([ln for ln in err.splitlines() if ln.startswith("warning:")]) == 1
    rep = json.loads((tmp_path / "b" / "report.json").read_text())
    assert len(rep["warnings"]) == 1 and "no 'acceleration' key" in rep["warnings"][0]
    assert json.loads((tmp_path / "a" / "report.json").read_text())["warnings"] == []


def test_a_speed_column_varying_along_a_stroke_warns_with_the_speed_sprayed(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    """A probe's CSV asked 50, 300, 50 mm/s along one stroke: the plan sprayed 50 mm/s all the
    way and reported the stroke as met (speed 50, ratio 1) without a word.  The warning names
    the file, the range and the speed sprayed; the TCP speed from the output (FK of
    trajectory.csv) is that speed, so the warning tells what happened."""
    import cli

    src = tmp_path / "varspeed.csv"
    src.write_text(
        "x,y,z,nx,ny,nz,speed\n300,-150,150,0,0,-1,50\n300,0,150,0,0,-1,300\n"
        "300,150,150,0,0,-1,50\n"
    )
    out = tmp_path / "out"
    assert cli.main(["plan", str(src), "--robot", "spray6", "-o", str(out), "--no-plots"]) == 0
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("warning:")]
    assert len(err) == 1 and f"{src}:2:" in err[0] and "(50 to 300 mm/s)" in err[0]
    rep = json.loads((out / "report.json").read_text())
    assert rep["warnings"] == [err[0].removeprefix("warning: ")]
    # what was sprayed: FK of the output on the gun-on rows
    robot = robots.load("spray6")
    rows = [ln for ln in (out / "trajectory.csv").read_text().splitlines() if ln[0] != "#"][1:]
    a = np.array([[float(c) for c in ln.split(",")] for ln in rows])
    on = a[:, -1] == 1
    p = robot.fk(a[on, 1:7])[:, :3, 3]
    v = np.linalg.norm(np.diff(p, axis=0), axis=1) / np.diff(a[on, 0]) * 1e3  # mm/s
    assert np.max(v) < 50.0 * 1.001 and rep["strokes"][0]["speed_mm_s"] == 50.0
    # one speed per stroke (or none) raises no such warning
    same = tmp_path / "same.csv"
    same.write_text(src.read_text().replace(",300\n", ",50\n"))
    assert (
        cli.main(["plan", str(same), "--robot", "spray6", "-o", str(tmp_path / "b"), "--no-plots"])
        == 0
    )
    assert "warning:" not in capsys.readouterr().err

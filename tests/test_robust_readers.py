"""Issue 15, readers: regular files only and bounded, strict ASCII numbers, true line numbers,
no file contents in messages, one-line messages, a robot loader with sane bounds.

Every case is a small file generated here (the bad-input corpus of this issue); the oracle is
the error class, the line number it names and what its message must not contain.
"""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import pytest

import cli
import robots
from planner.check import parse_trajectory_csv
from planner.io.job import read_job
from planner.io.trajio import read_trajectory
from planner.path.waypoints import read_waypoints_csv
from robots.errors import InputError, RobotDescriptionError

HEAD = "x,y,z,nx,ny,nz\n"
ROW = "-800,50,-1300,-1,0,-1\n"
SECRET = "root:x:0:0:root:/root:/bin/bash"
BUNDLED = Path(robots.__file__).resolve().parent


@pytest.fixture()
def alarm():
    """Fail (not hang) when a reader blocks: SIGALRM after 10 s."""

    def on_alarm(signum, frame):
        raise TimeoutError("the reader blocked")

    old = signal.signal(signal.SIGALRM, on_alarm)
    signal.alarm(10)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, old)


# ------------------------------------------------------------------------------ files
def test_fifo_is_refused_without_blocking(tmp_path, alarm):
    fifo = tmp_path / "strokes.csv"
    os.mkfifo(fifo)
    with pytest.raises(InputError, match="FIFO"):
        read_waypoints_csv(fifo)
    job = tmp_path / "job.toml"
    job.write_text('robot = "suspended7"\nspeed = 200\npath = "strokes.csv"\n')
    with pytest.raises(InputError, match="FIFO"):
        read_job(job)


@pytest.mark.parametrize("reader", [read_waypoints_csv, lambda p: read_trajectory(p, 7)])
def test_device_is_refused_without_reading(reader, alarm):
    t0 = time.process_time()
    with pytest.raises(InputError, match="device"):
        reader("/dev/zero")
    assert time.process_time() - t0 < 5.0  # nothing of the endless device was read


def test_cli_plan_dev_zero_exit_2(tmp_path, capsys, alarm):
    code = cli.main(["plan", "/dev/zero", "--robot", "suspended7", "-o", str(tmp_path / "o")])
    assert code == 2 and "device" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------------------ numbers
@pytest.mark.parametrize(
    "cell", ["5_0", "-80\u0660", "-800\u00a0", "\u00a0-800", "-800\x0c", "0x10", "1e5_0"]
)
def test_waypoint_numbers_are_ascii_decimals(tmp_path, cell):
    f = tmp_path / "w.csv"
    f.write_text(HEAD + f"{cell},0,-1300,-1,0,-1\n" + ROW, encoding="utf-8")
    with pytest.raises(InputError, match=r"w\.csv:2: expected a number in column 'x'"):
        read_waypoints_csv(f)


def test_unterminated_quote_is_refused(tmp_path):
    f = tmp_path / "w.csv"
    f.write_text(HEAD + '"-800,0,-1300,-1,0,-1\n' + ROW)
    with pytest.raises(InputError, match=r"w\.csv:2: .*malformed line"):
        read_waypoints_csv(f)


def test_a_quoted_number_still_reads(tmp_path):
    f = tmp_path / "w.csv"
    f.write_text(HEAD + '"-800",0,-1300,-1,0,-1\n' + ROW)
    assert read_waypoints_csv(f).strokes[0].points[0, 0] == pytest.approx(-0.8)


@pytest.mark.parametrize("cell", ["5_0", "1\u00a0", "\u0663"])
def test_trajectory_numbers_are_ascii_decimals(tmp_path, cell):
    cols = ["t"] + [f"{p}{i}" for p in ("q", "qd", "qdd") for i in range(1, 8)]
    rows = [",".join(["0"] * 22), ",".join([cell] + ["0"] * 21)]
    f = tmp_path / "traj.csv"
    f.write_text(",".join(cols) + "\n" + "\n".join(rows) + "\n", encoding="utf-8")
    for reader in (read_trajectory, parse_trajectory_csv):
        with pytest.raises(InputError, match=r"traj\.csv:3: expected a number in column 't'"):
            reader(f, 7)


def test_a_huge_digit_run_is_refused_quickly(tmp_path, alarm):
    f = tmp_path / "w.csv"  # a hang found by make fuzz (quadratic backtracking)
    f.write_text(HEAD + "-800,0,-1300,-1,0," + "1" * 100_000 + "x\n" + ROW)
    with pytest.raises(InputError, match=r"w\.csv:2: expected a number in column 'nz'"):
        read_waypoints_csv(f)


@pytest.mark.parametrize("sep", ["\x0c", "\u2028", "\x0b", "\x85"])
def test_exotic_line_separators_do_not_shift_line_numbers(tmp_path, sep):
    f = tmp_path / "w.csv"
    f.write_text(f"# a comment{sep}with a separator\n" + HEAD + ROW + "nan,0,0,0,0,1\n")
    with pytest.raises(InputError, match=r"w\.csv:4: expected a finite number"):
        read_waypoints_csv(f)


# ------------------------------------------------------------------------------ messages
def test_a_system_file_named_as_path_is_not_quoted(tmp_path, capsys):
    (tmp_path / "etc").mkdir()
    (tmp_path / "etc" / "shadow").write_text(SECRET + "\n" + "daemon:*:1:1::/:/bin/false\n")
    job = tmp_path / "jobs" / "job.toml"
    job.parent.mkdir()
    job.write_text('robot = "suspended7"\nspeed = 200\npath = "../etc/shadow"\n')
    code = cli.main(["plan", str(job), "-o", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2 and "not a waypoint CSV" in err
    assert "root" not in err.replace(str(tmp_path), "")
    for cmd in (["check"], ["simulate", "-o", str(tmp_path / "sim")]):
        code = cli.main([cmd[0], str(tmp_path / "etc" / "shadow"), "--robot", "spray6", *cmd[1:]])
        err = capsys.readouterr().err
        assert code == 2 and "root" not in err.replace(str(tmp_path), ""), err


def test_an_unknown_column_is_quoted_short_and_sanitised(tmp_path):
    f = tmp_path / "w.csv"
    f.write_text("x,y,z,nx,ny,nz,colour\x1b[31m-of-a-very-long-name\n" + ROW + ROW)
    with pytest.raises(InputError) as exc:
        read_waypoints_csv(f)
    msg = str(exc.value)
    assert "unknown column 'colour\\x1b[31m-of-a'..." in msg and "\x1b" not in msg


def test_argparse_error_is_one_line_with_a_hint(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["plan", "--speed", "fast"])
    err = capsys.readouterr().err
    assert exc.value.code == 2
    assert err.count("\n") == 1 and err.startswith("sprayplan: error: plan: argument --speed")
    assert "see `sprayplan plan --help`" in err and "usage:" not in err


@pytest.mark.parametrize("value", ["5_0", "\u0663", "1\u00a0"])
def test_cli_numbers_are_ascii_decimals(value, capsys):
    with pytest.raises(SystemExit):
        cli.main(["fk", "--robot", "spray6", "0", "0", value, "0", "0", "0"])
    assert "expected a number" in capsys.readouterr().err


def test_urdf_parser_dump_is_summarised(tmp_path, capfd):
    (tmp_path / "arm.urdf").write_text("<robot name='x'><link name='a'></robot")
    (tmp_path / "r.toml").write_text('kind = "urdf"\nurdf = "arm.urdf"\ntcp_frame = "a"\n')
    with pytest.raises(RobotDescriptionError, match="unreadable URDF: .*XML") as exc:
        robots.load(tmp_path / "r.toml")
    out, err = capfd.readouterr()
    assert "\n" not in str(exc.value) and ".cpp" not in out + err + str(exc.value)


def test_ruckig_dump_is_summarised():
    from planner.timing.moves import _summary

    dump = "\n[ruckig] target velocity 5 of DoF 0 exceeds its limit.\n  input: 1 2 3\n" * 6
    assert _summary(RuntimeError(dump)) == "target velocity 5 of DoF 0 exceeds its limit."


# ------------------------------------------------------------------------------ robot loader
def _srs(extra: str = "", rail: str = "") -> str:
    base = (
        'kind = "srs"\nl_bs = 0.4\nl_se = 0.7\nl_ew = 0.5\nl_wt = 0.3\n'
        "lower = [-3, -2, -3, -2, -3, -2, -3]\nupper = [3, 2, 3, 2, 3, 2, 3]\n" + extra
    )
    return base + rail


RAIL = "[rail]\nlower = -1.0\nupper = 1.0\nvelocity = 0.5\nacceleration = 1.0\njerk = 10.0\n"
INERTIA = "[[inertia]]\njoint = 2\nmass = 3.0\ninertia = [0.1, 0.1, 0.1]\n"


@pytest.mark.parametrize(
    ("text", "match"),
    [
        (_srs("velocity = 1e300\n"), "key 'velocity': expected a limit in"),
        (_srs("velocity = 1e-300\n"), "key 'velocity': expected a limit in"),
        (_srs("torque = 1e300\n"), "key 'torque': expected a limit in"),
        (_srs("jerk = [50, 50, 50, 50, 50, 50, 1e-300]\n"), "for joint 7"),
        (_srs(INERTIA + INERTIA), "found joint 2 twice"),
        (_srs('joint_names = ["a", "b", "c", "d", "e", "f", "a"]\n'), "found 'a' twice"),
        (_srs('joint_names = ["a", "b"]\n'), "expected 7 non-empty names"),
        (_srs().replace("upper = [3,", "upper = [-3,"), "expected lower < upper for joint 1"),
        (_srs(rail=RAIL.replace("lower = -1.0", "lower = 1.0")), "expected lower < upper"),
        (_srs(rail=RAIL + "axis = [2.0, 0.0, 0.0]\n"), "found length 2"),
        (_srs(rail=RAIL + "axis = [0.0, 0.0, 0.0]\n"), "found length 0"),
        (_srs(rail=RAIL.replace("velocity = 0.5", "velocity = 1e-300")), "rail.velocity"),
    ],
)
def test_robot_loader_refuses(tmp_path, text, match):
    f = tmp_path / "r.toml"
    f.write_text(text)
    with pytest.raises(RobotDescriptionError, match=match):
        robots.load(f)


def test_rail_axis_close_to_unit_is_normalised_and_names_are_used(tmp_path):
    f = tmp_path / "r.toml"
    names = '["s1", "s2", "e1", "e2", "w1", "w2", "w3", "rail"]'
    f.write_text(_srs(f"joint_names = {names}\n", RAIL + "axis = [1.0000001, 0.0, 0.0]\n"))
    r = robots.load(f)
    assert r.rail.axis == pytest.approx([1.0, 0.0, 0.0], abs=1e-15)
    assert r.joint_names[-1] == "rail" and len(r.joint_names) == 8


@pytest.mark.parametrize("name", sorted(p.stem for p in BUNDLED.glob("*.toml")))
def test_bundled_robots_are_within_the_sane_bounds(name):
    robots.load(name)


def test_urdf_names_that_are_not_utf8_are_refused(tmp_path):
    # found by make fuzz: a joint name with bytes that are not UTF-8 parsed, then failed when
    # the name reached Python (UnicodeDecodeError, a crash); now one line naming the file
    import robots
    from robots.errors import RobotDescriptionError

    urdf = (
        b'<?xml version="1.0"?>\n<robot name="two">\n  <link name="base"/>\n'
        b'  <link name="l1"><inertial><mass value="2.0"/><origin xyz="0 0 0.1"/>\n'
        b'    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>\n'
        b'  <link name="tool"/>\n'
        b'  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>\n'
        b'    <origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="0 0 1"/>\n'
        b'    <limit lower="-3" upper="3" effort="10" velocity="1"/></joint>\n'
        b'  <joint name="j\xedEc2" type="revolute"><parent link="l1"/><child link="tool"/>\n'
        b'    <origin xyz="0.4 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>\n'
        b'    <limit lower="-2" upper="2" effort="10" velocity="1"/></joint>\n</robot>\n'
    )
    (tmp_path / "arm.urdf").write_bytes(urdf)
    toml = tmp_path / "r.toml"
    toml.write_text('kind = "urdf"\nurdf = "arm.urdf"\ntcp_frame = "tool"\n')
    with pytest.raises(RobotDescriptionError, match="not UTF-8"):
        robots.load(str(toml))

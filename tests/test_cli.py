"""CLI: exit codes, files written (or not), one-line errors without a traceback."""

from __future__ import annotations

import contextlib
import io
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import cli
from planner.path import patterns
from planner.path.waypoints import write_waypoints_csv

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def circle_csv(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("csv") / "circle.csv"
    write_waypoints_csv(path, patterns.circle())
    return path


def test_plan_csv_writes_outputs(circle_csv, tmp_path, capsys):
    out = tmp_path / "out"
    code = cli.main(
        ["plan", str(circle_csv), "--robot", "suspended7", "--speed", "200", "-o", str(out)]
    )
    assert code == 0
    names = {p.name for p in out.iterdir()}
    assert {
        "trajectory.csv",
        "report.json",
        "joints.png",
        "indicators.png",
        "speed.png",
        "path3d.png",
    } <= names
    header = [
        line
        for line in (out / "trajectory.csv").read_text().splitlines()
        if not line.startswith("#")
    ][0]
    assert header == ",".join(
        ["t"]
        + [f"q{i}" for i in range(1, 8)]
        + [f"qd{i}" for i in range(1, 8)]
        + [f"qdd{i}" for i in range(1, 8)]
        + ["stroke", "gun"]
    )
    rep = json.loads((out / "report.json").read_text())
    assert rep["feasible"] is True and rep["max_tcp_deviation_mm"] <= 0.01
    assert "FEASIBLE" in capsys.readouterr().out
    assert not any(p.name.startswith(".") for p in tmp_path.iterdir())  # no staging left


def test_non_empty_outdir_refused_without_force(circle_csv, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("user file")
    code = cli.main(
        ["plan", str(circle_csv), "--robot", "suspended7", "--speed", "200", "-o", str(out)]
    )
    assert code == 2
    assert [p.name for p in out.iterdir()] == ["keep.txt"]


@pytest.mark.parametrize(
    "content,match",
    [
        ("x,y,z,nx,ny,nz\n-750,-400,-1400,0,0,-1\nnan,0,-1400,0,0,-1\n", ":3"),
        ("x,y,z,nx,ny,nz,color\n-750,-400,-1400,0,0,-1\n", "color"),
        ("x,y,z,nx,ny,nz\n-750,-400,-1400,0,0,0\n-700,-400,-1400,0,0,0\n", "axis"),
        ("x,y,z,nx,ny,nz\n-750,-400,-1400,0,0,-1\n", "at least 2 points"),
        ("x,y,z,nx,ny,nz\n-5000,0,-1400,0,0,-1\n-5100,0,-1400,0,0,-1\n", "outside the reach"),
    ],
)
def test_bad_input_exit_2_nothing_written(tmp_path, capsys, content, match):
    src = tmp_path / "bad.csv"
    src.write_text(content)
    out = tmp_path / "out"
    code = cli.main(["plan", str(src), "--robot", "suspended7", "--speed", "200", "-o", str(out)])
    err = capsys.readouterr().err
    assert code == 2
    assert match in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not out.exists() or not any(out.iterdir())


@pytest.mark.parametrize(
    "args,match",
    [
        (["--robot", "nosuchrobot", "--speed", "200"], "unknown robot"),
        (["--robot", "suspended7", "--speed", "-5"], "--speed"),
        (["--robot", "suspended7", "--speed", "200", "--rate", "0"], "--rate"),
    ],
)
def test_bad_options_exit_2(circle_csv, tmp_path, capsys, args, match):
    code = cli.main(["plan", str(circle_csv), *args, "-o", str(tmp_path / "o")])
    assert code == 2 and match in capsys.readouterr().err


def _line_beyond_a_fixed_rail(tmp_path) -> Path:
    """A line puma-rail with the rail held at 0 cannot follow (it leaves its reach)."""
    src = tmp_path / "line.csv"
    xs = np.linspace(0.6, -1.3, 40)
    rows = "\n".join(f"{x * 1000:.1f},450,300,0,0,-1" for x in xs)
    src.write_text("x,y,z,nx,ny,nz\n" + rows + "\n")
    return src


def test_failure_plot_draws_an_infeasible_plan_on_request(tmp_path):
    # the same infeasible line: with --failure-plot, path3d.png beside report.json, nothing else
    src = _line_beyond_a_fixed_rail(tmp_path)
    out = tmp_path / "out"
    argv = ["plan", str(src), "--robot", "puma-rail", "--speed", "250", "--redundancy", "fixed"]
    assert cli.main([*argv, "-o", str(out), "--failure-plot"]) == 1
    assert sorted(p.name for p in out.iterdir()) == ["path3d.png", "report.json"]
    assert (out / "path3d.png").stat().st_size > 10_000  # a drawn figure, not an empty file


def test_infeasible_plan_exit_1_report_only(tmp_path):
    # puma-rail with the rail held at 0 cannot follow a path that leaves its reach
    src = _line_beyond_a_fixed_rail(tmp_path)
    out = tmp_path / "out"
    code = cli.main(
        [
            "plan",
            str(src),
            "--robot",
            "puma-rail",
            "--speed",
            "250",
            "--redundancy",
            "fixed",
            "-o",
            str(out),
        ]
    )
    assert code == 1
    # README: an infeasible plan writes only report.json (no trajectory, no plots)
    assert [p.name for p in out.iterdir()] == ["report.json"]
    rep = json.loads((out / "report.json").read_text())
    assert rep["feasible"] is False and "sample" in rep["failure"][0]["reason"]


def test_job_file_with_pattern_and_flag_override(tmp_path):
    job = tmp_path / "job.toml"
    job.write_text('robot = "suspended7"\nspeed = 150.0\n[pattern]\nkind = "circle"\n')
    out = tmp_path / "out"
    assert cli.main(["plan", str(job), "--speed", "200", "-o", str(out)]) == 0
    rep = json.loads((out / "report.json").read_text())
    assert rep["strokes"][0]["speed_mm_s"] == pytest.approx(200.0)


def test_bad_job_key_names_file_and_key(tmp_path, capsys):
    job = tmp_path / "job.toml"
    job.write_text('robot = "suspended7"\nspede = 150.0\n[pattern]\nkind = "circle"\n')
    assert cli.main(["plan", str(job), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "job.toml" in err and "spede" in err


def test_console_entry_runs_as_a_script():
    res = subprocess.run(
        [sys.executable, "cli.py", "robots"], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    assert res.returncode == 0 and "suspended7" in res.stdout
    res = subprocess.run(
        [sys.executable, "cli.py", "plan"], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    assert res.returncode == 2 and "Traceback" not in res.stderr


def test_ik_and_fk_commands(capsys):
    # seed 000 Table 7: q = 0 puts the TCP at [0, 0, -2228] mm (joint 1 at 180 deg is the same
    # stretched pose)
    assert cli.main(["fk", "--robot", "suspended7", "180", "0", "0", "0", "0", "0", "0"]) == 0
    assert "-2228." in capsys.readouterr().out
    assert (
        cli.main(
            ["ik", "--robot", "spray6", "--xyz", "300", "100", "200", "--rpy", "180", "0", "0"]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert out.count("branch") >= 1


def test_simulate_command_and_its_bad_inputs(circle_csv, tmp_path, capsys):
    out = tmp_path / "plan"
    assert (
        cli.main(
            [
                "plan",
                str(circle_csv),
                "--robot",
                "suspended7",
                "--speed",
                "200",
                "--no-plots",
                "-o",
                str(out),
            ]
        )
        == 0
    )
    sim = tmp_path / "sim"
    assert (
        cli.main(
            [
                "simulate",
                str(out / "trajectory.csv"),
                "--robot",
                "suspended7",
                "--controller",
                "mdc",
                "-o",
                str(sim),
            ]
        )
        == 0
    )
    metrics = json.loads((sim / "tracking.json").read_text())
    assert set(metrics["max_abs_error_mm"]) == {"x", "y", "z"}
    assert max(metrics["max_abs_error_mm"].values()) <= 0.20  # seed 000 Table 8
    assert (sim / "tracking.csv").exists() and (sim / "tracking_error.png").exists()
    lines = (out / "trajectory.csv").read_text().splitlines()
    # a robot whose joint count does not match the header
    bad = tmp_path / "bad1"
    assert (
        cli.main(["simulate", str(out / "trajectory.csv"), "--robot", "spray6", "-o", str(bad)])
        == 2
    )
    assert "header" in capsys.readouterr().err and not bad.exists()
    # non-uniform time
    rows = [ln for ln in lines if not ln.startswith("#")]
    vals = rows[5].split(",")
    vals[0] = repr(float(vals[0]) + 0.001)
    rows[5] = ",".join(vals)
    f = tmp_path / "nonuniform.csv"
    f.write_text("\n".join(rows) + "\n")
    assert (
        cli.main(["simulate", str(f), "--robot", "suspended7", "-o", str(tmp_path / "bad2")]) == 2
    )
    assert "not uniform" in capsys.readouterr().err
    # NaN
    vals = rows[7].split(",")
    vals[2] = "nan"
    rows[7] = ",".join(vals)
    f.write_text("\n".join(rows) + "\n")
    assert (
        cli.main(["simulate", str(f), "--robot", "suspended7", "-o", str(tmp_path / "bad3")]) == 2
    )
    assert "NaN" in capsys.readouterr().err


# ---- issue 14: the ik / fk edge in degrees and millimetres ---------------------------------


def test_ik_without_redundancy_asks_in_degrees(capsys):
    """suspended7 needs an arm angle: the error names --redundancy in deg (not rad), exit 2."""
    code = cli.main(
        ["ik", "--robot", "suspended7", "--xyz", "0", "0", "-2000", "--rpy", "0", "0", "0"]
    )
    err = capsys.readouterr().err
    assert code == 2 and "--redundancy" in err and "deg" in err and "rad" not in err


def test_ik_and_fk_usage_errors_name_the_command_line(capsys):
    """A probe's slips: ``ik --redundancy`` on a robot without one said "pass None" (the
    library's words) and ``fk`` with too few values named 'q'; the messages name the option,
    the robot and the units the command line takes."""
    pose = ["--xyz", "300", "100", "200", "--rpy", "180", "0", "0"]
    assert cli.main(["ik", "--robot", "spray6", *pose, "--redundancy", "5"]) == 2
    err = capsys.readouterr().err.strip()
    assert "None" not in err and "omit --redundancy" in err and len(err.splitlines()) == 1
    assert cli.main(["fk", "--robot", "puma-rail", "0", "0", "0"]) == 2
    err = capsys.readouterr().err.strip()
    assert "fk: expected 7 joint values of robot 'puma-rail'" in err and "rail last in mm" in err


def test_ik_prints_degrees_and_millimetres_that_round_trip(capsys):
    """Every printed value carries its unit; the printed joint values (deg, rail mm), fed back
    through the API, reproduce the pose, and the printed arm angle / rail is the one asked for."""
    import re

    from scipy.spatial.transform import Rotation

    import robots

    for name in ("suspended7", "rv2fb-rail"):
        r = robots.load(name)
        q = 0.5 * (r.lower + r.upper) + 0.2 * (r.upper - r.lower) * np.sin(np.arange(r.dof) + 2.0)
        T = r.fk(q)
        rpy = Rotation.from_matrix(T[:3, :3]).as_euler("xyz", degrees=True)
        red = r.redundancy_of(q)
        shown = float(np.degrees(red)) if r.redundancy == "arm_angle" else float(red) * 1000
        args = ["ik", "--robot", name, "--xyz", *[f"{v:.9f}" for v in T[:3, 3] * 1000]]
        args += ["--rpy", *[f"{v:.9f}" for v in rpy], "--redundancy", f"{shown:.9f}"]
        assert cli.main(args) == 0
        lines = [ln for ln in capsys.readouterr().out.splitlines() if "branch" in ln]
        assert lines
        for ln in lines:
            head, vals = ln.split(":", 1)
            unit = "deg" if r.redundancy == "arm_angle" else "mm"
            assert f"{r.redundancy} = {shown:.1f} {unit}" in head
            pairs = re.findall(r"(-?\d+\.\d+) (deg|mm)", vals)
            assert len(pairs) == r.dof and len(vals.split()) == 2 * r.dof
            qp = np.array(
                [np.radians(float(v)) if u == "deg" else float(v) / 1000 for v, u in pairs]
            )
            assert [u == "deg" for _, u in pairs] == list(r.revolute)
            assert r.within_limits(qp, tol=1e-3)
            assert np.abs(r.fk(qp) - T).max() < 1e-3  # 3 printed decimals (deg), 0.1 mm


# ----------------------------------------------------------------------------- issue 14: inputs
@pytest.mark.parametrize(
    "args,match",
    [
        (["--speed", "1e300"], "--speed: expected a speed in (0, 1e+06] mm/s"),
        (["--speed", "200", "--rate", "1e6"], "--rate: expected a rate in (0, 10000] Hz"),
    ],
)
def test_speed_and_rate_have_the_job_bounds_on_the_command_line(
    circle_csv, tmp_path, capsys, args, match
):
    out = tmp_path / "o"
    code = cli.main(["plan", str(circle_csv), "--robot", "suspended7", *args, "-o", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and match in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def _unusable_outdir(tmp_path: Path, kind: str) -> str:
    if kind == "under a file":
        (tmp_path / "afile").write_text("x")
        return str(tmp_path / "afile" / "sub")
    if kind == "dangling symlink":
        (tmp_path / "link").symlink_to(tmp_path / "missing")
        return str(tmp_path / "link")
    return "/proc/sprayplan-x"  # a virtual file system: nothing can be created there


@pytest.mark.parametrize("kind", ["under a file", "dangling symlink", "in /proc"])
@pytest.mark.parametrize("debug", [False, True])
def test_unusable_outdir_is_bad_input_exit_2(circle_csv, tmp_path, capsys, kind, debug):
    outdir = _unusable_outdir(tmp_path, kind)
    argv = ["plan", str(circle_csv), "--robot", "suspended7", "--speed", "200", "-o", outdir]
    code = cli.main((["--debug"] if debug else []) + argv)
    err = capsys.readouterr().err
    assert code == 2, err  # --debug shows the traceback and keeps the exit code
    assert err.strip().splitlines()[-1].startswith(f"sprayplan: error: {outdir}: expected ")
    assert ("Traceback" in err) == debug
    assert sorted(p.name for p in tmp_path.iterdir()) in (["afile"], ["link"], [])


def test_unreachable_scheduler_leaves_nothing_behind(tmp_path, capsys):
    jobs = tmp_path / "jobs"
    jobs.mkdir()
    (jobs / "a.toml").write_text(
        'robot = "suspended7"\nspeed = 200.0\n[pattern]\nkind = "circle"\n'
    )
    out = tmp_path / "results"
    argv = ["plan", "--batch", str(jobs), "--scheduler", "tcp://127.0.0.1:9", "-o", str(out)]
    assert cli.main(argv) == 2
    assert "--scheduler" in capsys.readouterr().err
    assert not out.exists()


def test_a_stage_that_cannot_time_the_path_writes_report_json(tmp_path, capsys):
    # a CSV speed of 1e-300 mm/s: the timing stage finds a zero path speed (InfeasibleError)
    src = tmp_path / "crawl.csv"
    src.write_text(
        "x,y,z,nx,ny,nz,speed\n-750,-400,-1400,0,0,-1,1e-300\n-750,-100,-1400,0,0,-1,1e-300\n"
    )
    out = tmp_path / "out"
    code = cli.main(["plan", str(src), "--robot", "suspended7", "-o", str(out), "--no-plots"])
    assert code == 1
    assert [p.name for p in out.iterdir()] == ["report.json"]
    rep = json.loads((out / "report.json").read_text())
    assert rep["feasible"] is False
    assert any(f.get("stage") == "timing" and "speed" in f["reason"] for f in rep["failure"])
    assert "timing: stroke timing" in capsys.readouterr().out


def test_plan_larger_than_its_readers_accept_is_infeasible(tmp_path, capsys):
    from planner.checks.parse import MAX_SAMPLES, MAX_TRAJECTORY_BYTES
    from planner.conventions import TRAJECTORY_VALUE_CHARS
    from planner.io.trajio import MAX_TRAJECTORY_BYTES as SIM_BYTES

    # a 60 mm line at 0.1 mm/s sampled at 1 kHz: about 6e5 samples, above the bound of a 7-joint
    # robot's trajectory.csv (256 MB at up to 22 x 25 bytes a sample = 465,454 samples)
    src = tmp_path / "slow.csv"
    src.write_text("x,y,z,nx,ny,nz\n-750,-400,-1400,0,0,-1\n-750,-340,-1400,0,0,-1\n")
    out = tmp_path / "out"
    argv = ["plan", str(src), "--robot", "suspended7", "--speed", "0.1", "--rate", "1000"]
    assert cli.main([*argv, "-o", str(out), "--no-plots"]) == 1
    assert [p.name for p in out.iterdir()] == ["report.json"]  # no trajectory.csv written
    rep = json.loads((out / "report.json").read_text())
    bound = min(MAX_SAMPLES, min(MAX_TRAJECTORY_BYTES, SIM_BYTES) // (22 * TRAJECTORY_VALUE_CHARS))
    (fail,) = [f for f in rep["failure"] if f.get("stage") == "output"]
    assert fail["max_samples"] == bound < fail["samples"] == rep["samples"]
    assert rep["duration_s"] == pytest.approx(fail["samples"] / 1000.0, rel=1e-2)
    assert rep["duration_s"] > 60.0 / 0.1  # at least the line's length over the speed
    assert f"{fail['samples']} samples" in fail["reason"] and str(bound) in fail["reason"]


def test_warnings_reach_the_console_as_one_line(monkeypatch, capsys):
    import warnings

    def run(args):
        warnings.warn("first line\nsecond line", RuntimeWarning, stacklevel=1)
        return 0

    monkeypatch.setitem(cli.SUBCOMMANDS, "robots", cli.SUBCOMMANDS["robots"]._replace(run=run))
    assert cli.main(["robots"]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["sprayplan: warning: first line second line (RuntimeWarning)"]


def test_report_of_strokes_without_indicators_does_not_warn():
    import warnings
    from types import SimpleNamespace

    from planner.plan_report import _max_indicator

    stroke = SimpleNamespace(redundancy=SimpleNamespace(indicators=np.full((5, 4), np.nan)))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpy's All-NaN RuntimeWarning would raise here
        assert np.isnan(_max_indicator([stroke, stroke]))


def test_batch_output_root_under_a_file_is_bad_input(tmp_path, capsys):
    jobs = tmp_path / "jobs"
    jobs.mkdir()
    (jobs / "a.toml").write_text(
        'robot = "suspended7"\nspeed = 200.0\n[pattern]\nkind = "circle"\n'
    )
    (tmp_path / "afile").write_text("x")
    argv = ["plan", "--batch", str(jobs), "--workers", "1", "-o", str(tmp_path / "afile" / "r")]
    assert cli.main(argv) == 2
    assert "expected a writable output directory" in capsys.readouterr().err


# ----------------------------------------------------------------------------- verification
@pytest.fixture(scope="module")
def short_s7_trajectory(tmp_path_factory) -> Path:
    """A 0.5 s suspended7 circle (r = 50 mm, 250 Hz) as a trajectory.csv: a short dff run."""
    from planner.io.trajio import trajectory_text
    from tests.test_verify import _suspended7_circle

    robot, t, q, qd, qdd = _suspended7_circle(duration=0.5, radius=0.05)
    path = tmp_path_factory.mktemp("traj") / "trajectory.csv"
    path.write_text(trajectory_text(t, q, qd, qdd, robot.name))
    return path


@pytest.fixture(scope="module")
def shell_verified(tmp_path_factory):
    """The bundled example planned with ``--verify mdc`` and a tolerance below what MDC gives.

    Returns the exit code, what was printed (stdout, stderr) and the output directory.
    """
    out = tmp_path_factory.mktemp("shell") / "out"
    argv = ["plan", str(cli.EXAMPLES / "shell.toml"), "--no-plots", "-o", str(out)]
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = cli.main([*argv, "--verify", "mdc", "--tolerance-mm", "0.05"])
    return code, stdout.getvalue(), stderr.getvalue(), out


def _simulate(trajectory: Path, out: Path, *extra: str) -> int:
    return cli.main(["simulate", str(trajectory), "--robot", "suspended7", "-o", str(out), *extra])


def test_plan_verify_prints_the_verdict_and_a_failed_one_exits_1(shell_verified):
    code, printed, err, out = shell_verified
    # the plan is feasible and its files stay; the verification is a result of its own
    rep = json.loads((out / "report.json").read_text())
    assert rep["feasible"] is True and (out / "trajectory.csv").exists()
    metrics = json.loads((out / "verify" / "tracking.json").read_text())
    worst = max(metrics["max_abs_error_mm"].values())
    verdict = metrics["verdict"]
    assert verdict["tolerance_mm"] == 0.05 and worst > 0.05
    assert verdict["passed"] is False and verdict["failed"] == ["error above tolerance"]
    assert code == 1 and "Traceback" not in err
    for text in (
        "largest error per axis",
        "mean TCP error",
        f"y {metrics['max_abs_error_mm']['y']:.3f} mm",
    ):
        assert text in printed
    assert "verification FAILED: error above tolerance" in printed


def test_simulate_bundled_example_passes(shell_verified, capsys):
    out = shell_verified[-1]
    traj = out / "trajectory.csv"
    sim = out.parent / "sim"
    # MDC on the identified axis plant (seed 000 Table 7 conditions) meets Table 8's 0.20 mm
    assert _simulate(traj, sim, "--controller", "mdc") == 0
    assert "verification PASSED" in capsys.readouterr().out
    metrics = json.loads((sim / "tracking.json").read_text())
    worst = max(metrics["max_abs_error_mm"].values())
    assert metrics["verdict"]["passed"] is True and worst <= metrics["verdict"]["tolerance_mm"]
    assert metrics["verdict"]["tolerance_mm"] == 0.20  # seed 000 Table 8


def test_simulate_dff_on_suspended7_is_stable_and_unsaturated(
    short_s7_trajectory, tmp_path, capsys
):
    # Table 1's decoupled dual loop is unstable on suspended7 (joint coupling); the arm design
    # (velocity loop scaled by M(q), planner.sim.dual_loop_design) is stable and unsaturated
    sim = tmp_path / "sim"
    code = _simulate(short_s7_trajectory, sim, "--controller", "dff")
    printed = capsys.readouterr().out
    metrics = json.loads((sim / "tracking.json").read_text())
    assert metrics["plant"] == "rigid" and metrics["dual_loop_spectral_radius"] < 1.0
    assert metrics["torque_saturation_fraction"] == 0.0
    assert "unstable loop" not in metrics["verdict"]["failed"]
    assert "torque saturation" not in metrics["verdict"]["failed"]
    assert code == (0 if metrics["verdict"]["passed"] else 1)
    assert ("verification PASSED" in printed) == metrics["verdict"]["passed"]
    assert (sim / "tracking.csv").exists()


def test_simulate_rate_and_a_tolerance_below_the_error(short_s7_trajectory, tmp_path, capsys):
    sim = tmp_path / "sim"
    _simulate(short_s7_trajectory, sim, "--controller", "mdc", "--rate", "1000")
    metrics = json.loads((sim / "tracking.json").read_text())
    assert metrics["rate_hz"] == 1000.0
    t = np.loadtxt(sim / "tracking.csv", delimiter=",", skiprows=2)[:, 0]
    np.testing.assert_allclose(np.diff(t), 1e-3, rtol=1e-9)
    capsys.readouterr()
    # the same run against a tolerance below its own error fails, and still writes its files
    worst = max(metrics["max_abs_error_mm"].values())
    strict = tmp_path / "strict"
    extra = ("--rate", "1000", "--tolerance-mm", repr(0.5 * worst))
    assert _simulate(short_s7_trajectory, strict, *extra) == 1
    printed = capsys.readouterr().out
    assert "verification FAILED" in printed and "error above tolerance" in printed
    again = json.loads((strict / "tracking.json").read_text())
    assert again["max_abs_error_mm"] == metrics["max_abs_error_mm"]
    assert again["verdict"]["failed"] == ["error above tolerance"]
    assert again["verdict"]["tolerance_mm"] == 0.5 * worst
    assert (strict / "tracking.csv").exists()


@pytest.mark.parametrize(
    "extra,flag",
    [
        (["--rate", "0"], "--rate"),
        (["--rate", "-250"], "--rate"),
        (["--rate", "20000"], "--rate"),  # above the 10 kHz cap of the job's rate
        (["--rate", "nan"], "--rate"),
        (["--tolerance-mm", "0"], "--tolerance-mm"),
        (["--max-saturation", "150"], "--max-saturation"),
    ],
)
def test_simulate_bad_criteria_and_rate_exit_2(short_s7_trajectory, tmp_path, capsys, extra, flag):
    sim = tmp_path / "sim"
    assert _simulate(short_s7_trajectory, sim, *extra) == 2
    err = capsys.readouterr().err
    assert flag in err and "Traceback" not in err and not sim.exists()


def test_no_plots_reaches_the_simulation_files(short_s7_trajectory, tmp_path):
    """``--no-plots`` means no PNG anywhere: ``simulate`` accepts it (docs/commands.md says
    plan, simulate and coat take it; simulate refused it, exit 2) and ``plan --verify``
    wrote tracking_error.png and joint_errors.png into verify/ despite it."""
    sim = tmp_path / "sim"
    loose = ("--tolerance-mm", "10")  # the verdict is not the point here
    assert _simulate(short_s7_trajectory, sim, *loose, "--no-plots") == 0
    assert {p.name for p in sim.iterdir()} == {"tracking.csv", "tracking.json"}
    with_plots = tmp_path / "sim_plots"
    assert _simulate(short_s7_trajectory, with_plots, *loose) == 0
    assert {"tracking_error.png", "joint_errors.png"} <= {p.name for p in with_plots.iterdir()}
    # the same numbers either way
    a = json.loads((sim / "tracking.json").read_text())
    b = json.loads((with_plots / "tracking.json").read_text())
    assert a["max_abs_error_mm"] == b["max_abs_error_mm"]

    src = tmp_path / "line.csv"
    src.write_text("x,y,z,nx,ny,nz\n300,-50,150,0,0,-1\n300,50,150,0,0,-1\n")
    out = tmp_path / "plan"
    argv = ["plan", str(src), "--robot", "spray6", "--speed", "100", "--verify", "mdc"]
    assert cli.main([*argv, "--no-plots", "-o", str(out)]) == 0
    assert {p.name for p in (out / "verify").iterdir()} == {"tracking.csv", "tracking.json"}
    assert not list(out.rglob("*.png"))


def test_summary_names_the_smooth_runs_own_deviation(tmp_path, capsys):
    """A probe's 72-gon (80 mm radius, 5 deg turns: no corner, one smooth spline run) is
    feasible with the TCP 0.076 mm from the polyline against a 0.01 mm tolerance: the spline's
    own sag from the chords is allowed there (planner.path.deviation).  The summary said only
    'corner blends their own', which reads as a violation on a path without corners."""
    import math

    rows = [
        f"{300 + 80 * math.cos(2 * math.pi * i / 72)},{80 * math.sin(2 * math.pi * i / 72)},150,0,0,-1"
        for i in range(73)
    ]
    src = tmp_path / "circle.csv"
    src.write_text("x,y,z,nx,ny,nz\n" + "\n".join(rows) + "\n")
    out = tmp_path / "out"
    argv = ["plan", str(src), "--robot", "spray6", "--speed", "200", "--no-plots"]
    assert cli.main([*argv, "-o", str(out)]) == 0
    rep = json.loads((out / "report.json").read_text())
    assert rep["max_tcp_deviation_mm"] > rep["tcp_tolerance_mm"]  # the sag: why the note
    assert rep["strokes"][0]["corners"] == []
    line = next(ln for ln in capsys.readouterr().out.splitlines() if "max TCP deviation" in ln)
    assert "smooth runs" in line and "on straight parts" in line


def test_summary_says_when_a_stroke_has_more_slow_sections(tmp_path, capsys):
    """A probe's serpentine (5 passes of 200 mm, 30 mm pitch, one stroke) at 200 mm/s with
    --min-speed-ratio 0.3: report.json lists a slow section at each of its 4 turns, the summary
    printed one of them as if it were the only thin spot."""
    rows = []
    for k in range(5):
        y0, y1 = (-100, 100) if k % 2 == 0 else (100, -100)
        rows += [f"{240 + 30 * k},{y0},150,0,0,-1", f"{240 + 30 * k},{y1},150,0,0,-1"]
    src = tmp_path / "serp.csv"
    src.write_text("x,y,z,nx,ny,nz\n" + "\n".join(rows) + "\n")
    out = tmp_path / "out"
    argv = ["plan", str(src), "--robot", "spray6", "--speed", "200", "--no-plots"]
    assert cli.main([*argv, "--min-speed-ratio", "0.3", "-o", str(out)]) == 0
    slow = json.loads((out / "report.json").read_text())["strokes"][0]["slow_sections"]
    assert len(slow) > 1
    lines = [ln for ln in capsys.readouterr().out.splitlines() if "spray speed below" in ln]
    assert len(lines) == 1 and f"the worst of {len(slow)} slow sections" in lines[0]
    worst = min(slow, key=lambda x: x["speed_ratio"])
    assert f"from {worst['s_start_mm']:.0f} to {worst['s_end_mm']:.0f} mm" in lines[0]


def test_summary_counts_every_corner(tmp_path, capsys):
    """A probe's closed square under corner_rule "stop": 3 stop corners in report.json, the
    summary said 'corners 2' (the one whose rest falls between two samples has no deviation
    figure and was left out of the count)."""
    src = tmp_path / "square.csv"
    src.write_text(
        "x,y,z,nx,ny,nz\n300,-100,150,0,0,-1\n300,100,150,0,0,-1\n200,100,150,0,0,-1\n"
        "200,-100,150,0,0,-1\n300,-100,150,0,0,-1\n"
    )
    out = tmp_path / "out"
    argv = ["plan", str(src), "--robot", "spray6", "--speed", "100", "--no-plots"]
    assert cli.main([*argv, "--corner-rule", "stop", "-o", str(out)]) == 0
    corners = json.loads((out / "report.json").read_text())["strokes"][0]["corners"]
    assert len(corners) == 3
    line = next(ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("corners "))
    assert line.startswith("corners 3:")


def test_a_pattern_out_of_reach_names_the_job_file(tmp_path, capsys):
    """A probe's job: seed 000's rectangle pattern for spray6 (out of its reach).  The error
    began 'rectangle: waypoint 0 ...' without the job file; a CSV stroke's names its line."""
    job = tmp_path / "rect.toml"
    job.write_text('robot = "spray6"\nspeed = 100\n[pattern]\nkind = "rectangle"\n')
    out = tmp_path / "out"
    assert cli.main(["plan", str(job), "-o", str(out), "--no-plots"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"sprayplan: error: {job}: [pattern] rectangle: waypoint 0 at")
    assert "outside the reach" in err and len(err.splitlines()) == 1 and not out.exists()
    (tmp_path / "far.csv").write_text("x,y,z,nx,ny,nz\n5000,0,0,0,0,-1\n5100,0,0,0,0,-1\n")
    job.write_text('robot = "spray6"\nspeed = 100\npath = "far.csv"\n')
    assert cli.main(["plan", str(job), "-o", str(out), "--no-plots"]) == 2
    err = capsys.readouterr().err.strip()
    assert f"{tmp_path / 'far.csv'}:2: waypoint 0 at" in err

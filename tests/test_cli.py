"""CLI: exit codes, files written (or not), one-line errors without a traceback."""

from __future__ import annotations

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


def test_infeasible_plan_exit_1_report_only(tmp_path):
    # puma-rail with the rail held at 0 cannot follow a path that leaves its reach
    src = tmp_path / "line.csv"
    xs = np.linspace(0.6, -1.3, 40)
    rows = "\n".join(f"{x * 1000:.1f},450,300,0,0,-1" for x in xs)
    src.write_text("x,y,z,nx,ny,nz\n" + rows + "\n")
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
    assert (out / "report.json").exists() and not (out / "trajectory.csv").exists()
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

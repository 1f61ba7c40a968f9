"""The numbered examples of ``examples/`` run as they are and write what they say.

Each example runs in a subprocess (``python examples/NN_name.py OUTDIR``, from a temporary
directory, so nothing is written into the repository), must exit 0 and leave its outputs in
OUTDIR; a key figure of each output is checked for sanity.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


def _run(name: str, out: Path, cwd: Path) -> str:
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / name), str(out)],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, f"{name} exited {proc.returncode}\n{proc.stdout}\n{proc.stderr}"
    return proc.stdout


def _report(path: Path) -> dict:
    return json.loads((path / "report.json").read_text())


def _feasible_plan(path: Path, strokes: int) -> dict:
    """A feasible plan with its trajectory and ``strokes`` strokes on the path: within 0.01 mm of
    the resampled path, and (feasible) within the tolerance of the input path."""
    assert (path / "trajectory.csv").is_file()
    rep = _report(path)
    assert rep["feasible"] is True
    assert len(rep["strokes"]) == strokes
    assert 0.0 <= rep["max_tcp_deviation_from_resampled_mm"] <= 0.01
    assert rep["max_tcp_deviation_mm"] >= rep["max_tcp_deviation_from_resampled_mm"] - 1e-9
    return rep


def _check_01(out: Path, stdout: str) -> None:
    rep = _feasible_plan(out / "plan", 3)
    assert (out / "plan" / "joints.png").is_file()  # plots are written by default
    # the CSV's speed column: pass 3 at 150 mm/s, the others at --speed 200
    assert [round(s["speed_mm_s"]) for s in rep["strokes"]] == [200, 200, 150]
    assert all(s["branch"] == rep["strokes"][0]["branch"] for s in rep["strokes"])
    assert "IK branch" in stdout


def _check_02(out: Path, stdout: str) -> None:
    rep = _feasible_plan(out / "plan", 3)
    assert all(500 < s["length_mm"] < 800 for s in rep["strokes"])  # passes over a 500 mm hood
    assert (out / "plan" / "path3d.png").is_file()


def _check_03(out: Path, stdout: str) -> None:
    rep = _feasible_plan(out / "plan", 3)
    assert rep["robot"] == "my_srs7"
    ws = json.loads((out / "workspace" / "workspace.json").read_text())
    (x0, x1), (y0, y1), (z0, z1) = ws["box_mm"]
    # the plate job's gun positions (x 450..700, y -100..100, z 350 mm) lie within the box
    assert x0 <= 450 and x1 >= 700 and y0 <= -100 and y1 >= 100 and z0 <= 350 <= z1
    assert (out / "workspace" / "workspace.png").is_file()
    assert "branch 0" in stdout  # the ik command printed its solutions


def _check_04(out: Path, stdout: str) -> None:
    rep = _feasible_plan(out / "plan", 1)
    assert rep["robot"] == "spray6_urdf"
    fk = [line for line in stdout.splitlines() if line.startswith("TCP position")]
    assert len(fk) == 2 and fk[0] == fk[1]  # URDF and closed form agree


def _check_05(out: Path, stdout: str) -> None:
    rep = _feasible_plan(out / "plan", 3)
    assert 0.0 < rep["clearance_lower_bound_mm"] <= rep["min_clearance_mm"]
    assert len(rep["closest_pair"]) == 2
    assert "SAFE" in stdout and "scene        ok" in stdout


def _check_06(out: Path, stdout: str) -> None:
    _feasible_plan(out / "plan", 3)
    mdc = json.loads((out / "plan" / "verify" / "tracking.json").read_text())
    pid = json.loads((out / "pid" / "tracking.json").read_text())
    assert mdc["controller"] == "mdc" and pid["controller"] == "pid"
    assert max(mdc["max_abs_error_mm"].values()) <= 0.5  # seed 000 Table 8: <= 0.20 mm
    assert mdc["mean_tcp_error_mm"] < pid["mean_tcp_error_mm"]


def _check_07(out: Path, stdout: str) -> None:
    summary = json.loads((out / "results" / "batch.json").read_text())
    assert summary["runner"].startswith("dask")
    assert [j["job"] for j in summary["jobs"]] == ["stroke_150", "stroke_250"]
    for job in summary["jobs"]:
        assert job["feasible"] is True and job["error"] is None
        _feasible_plan(out / "results" / job["job"], 1)


def _check_08(out: Path, stdout: str) -> None:
    rep = _feasible_plan(out / "plan", 2)
    assert rep["redundancy"]["method"] == "qp"
    assert "independent check: SAFE" in stdout


CASES = {
    "01_plan_csv.py": _check_01,
    "02_pattern_over_mesh.py": _check_02,
    "03_your_own_srs_robot.py": _check_03,
    "04_urdf_robot.py": _check_04,
    "05_booth_with_obstacles.py": _check_05,
    "06_verify_by_simulation.py": _check_06,
    "07_batch_on_local_dask.py": _check_07,
    "08_library_api.py": _check_08,
}


def test_every_example_is_tested():
    assert sorted(p.name for p in EXAMPLES.glob("[0-9][0-9]_*.py")) == sorted(CASES)


@pytest.mark.parametrize("name", sorted(CASES))
def test_example_runs(name, tmp_path):
    if name.startswith("07"):
        pytest.importorskip("dask.distributed")
    out = tmp_path / "out"
    stdout = _run(name, out, cwd=tmp_path)
    assert "$ python cli.py" in stdout or name.startswith("08")
    CASES[name](out, stdout)


def test_example_rerun_replaces_its_outputs(tmp_path):
    """A second run into the same directory succeeds (the examples' commands use --force)."""
    out = tmp_path / "out"
    _run("04_urdf_robot.py", out, cwd=tmp_path)
    _run("04_urdf_robot.py", out, cwd=tmp_path)
    assert _report(out / "plan")["feasible"] is True

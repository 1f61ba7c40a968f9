"""Batch planning (``cli.py plan --batch``): parallel and Dask results identical to serial planning.

Oracle: each job planned directly in this process (``read_job`` + ``plan``) and written with the
same ``trajectory_text``; the batch outputs of the serial, process-pool and Dask (LocalCluster,
two worker processes) runs must be byte-identical to it.
"""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

import cli
from planner.batch import find_jobs, plan_batch, plan_jobs
from planner.io.job import read_job
from planner.io.outputs import stroke_events
from planner.io.trajio import read_trajectory, trajectory_text
from planner.pipeline import plan
from robots.errors import InputError

# circles on seed 000's Table 7 panel (start and plane of patterns.circle), smaller radii so that
# a job plans in a fraction of a second; 2 mm resampling. The last job holds the arm angle fixed
# on the Table 7 circle, which runs joint 1 into its limit (tests/test_planner.py): infeasible.
JOBS = {
    "a_r150": ("qp", 150.0),
    "b_r220": ("qp", 220.0),
    "c_fixed_r400": ("fixed", 400.0),
}


def _job_text(method: str, radius_mm: float) -> str:
    return (
        f'robot = "suspended7"\nspeed = 200.0\nredundancy = "{method}"\n\n'
        f'[pattern]\nkind = "circle"\nradius = {radius_mm}\n\n'
        "[path_options]\nspacing = 2.0\n"
    )


@pytest.fixture(scope="module")
def jobs_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("jobs")
    for stem, (method, radius) in JOBS.items():
        (d / f"{stem}.toml").write_text(_job_text(method, radius))
    (d / "notes.txt").write_text("not a job")  # ignored: only *.toml
    return d


@pytest.fixture(scope="module")
def serial_reference(jobs_dir):
    """Direct planning in this process: {stem: (feasible, trajectory text or None)}."""
    ref = {}
    for path in find_jobs(jobs_dir):
        job = read_job(path)
        p = plan(job.path, job.robot, job.options)
        ref[path.stem] = (
            p.feasible,
            trajectory_text(p.t, p.q, p.qd, p.qdd, job.robot.name, events=stroke_events(p))
            if p.feasible
            else None,
        )
    return ref


def _args(jobs_dir, out, *extra: str) -> argparse.Namespace:
    """The parsed ``plan --batch JOBS_DIR -o OUT --no-plots --no-progress EXTRA...`` line."""
    argv = ["plan", "--batch", str(jobs_dir), "-o", str(out), "--no-plots", "--no-progress"]
    return cli._parser([*argv, *extra]).parse_args([*argv, *extra])


def _check_outputs(out, reference):
    for stem, (feasible, text) in reference.items():
        d = out / stem
        rep = json.loads((d / "report.json").read_text())
        assert rep["feasible"] is feasible
        if feasible:
            assert (d / "trajectory.csv").read_text() == text  # byte-identical to serial
        else:
            assert not (d / "trajectory.csv").exists()
            assert rep["failure"] and "q1" in rep["failure"][0]["reason"]
    summary = json.loads((out / "batch.json").read_text())
    assert [j["job"] for j in summary["jobs"]] == sorted(reference)
    assert [j["feasible"] for j in summary["jobs"]] == [reference[s][0] for s in sorted(reference)]


def test_reference_has_feasible_and_infeasible_jobs(serial_reference):
    assert [serial_reference[s][0] for s in sorted(serial_reference)] == [True, True, False]
    # different radii give different trajectories (the comparison below can fail)
    a = serial_reference["a_r150"][1]
    b = serial_reference["b_r220"][1]
    assert a != b


def test_serial_and_process_pool_match_serial_planning(jobs_dir, serial_reference, tmp_path):
    for workers in (1, 2):
        out = tmp_path / f"out{workers}"
        code = plan_batch(_args(jobs_dir, out, "--workers", str(workers)))
        assert code == 1  # one job is infeasible
        _check_outputs(out, serial_reference)
    # the arrays read back agree as well (not only the text)
    t1, q1, _, _ = read_trajectory(tmp_path / "out1" / "b_r220" / "trajectory.csv", 7)
    t2, q2, _, _ = read_trajectory(tmp_path / "out2" / "b_r220" / "trajectory.csv", 7)
    assert np.array_equal(t1, t2) and np.array_equal(q1, q2)


def test_dask_local_cluster_matches_serial_planning(jobs_dir, serial_reference, tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(
        n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None
    ) as cluster:
        out = tmp_path / "dask"
        code = plan_batch(_args(jobs_dir, out, "--scheduler", cluster.scheduler_address))
    assert code == 1
    _check_outputs(out, serial_reference)
    assert json.loads((out / "batch.json").read_text())["runner"].startswith("dask")


def test_non_empty_output_refused_before_planning(jobs_dir, tmp_path):
    out = tmp_path / "out"
    (out / "b_r220").mkdir(parents=True)
    (out / "b_r220" / "keep.txt").write_text("user file")
    with pytest.raises(InputError, match="not empty"):
        plan_batch(_args(jobs_dir, out, "--workers", "1"))
    assert sorted(p.name for p in out.iterdir()) == ["b_r220"]  # nothing planned or written


def test_bad_job_stops_the_batch_with_exit_2(tmp_path, capsys):
    d = tmp_path / "jobs"
    d.mkdir()
    (d / "good.toml").write_text(_job_text("qp", 150.0))
    (d / "bad.toml").write_text(_job_text("qp", 150.0).replace("speed = 200.0", "speed = -5.0"))
    out = tmp_path / "out"
    code = cli.main(["plan", "--batch", str(d), "-o", str(out), "--workers", "1", "--no-plots"])
    assert code == 2
    assert "bad.toml" in capsys.readouterr().err
    assert not out.exists() or not any(out.iterdir())
    empty = tmp_path / "empty"
    empty.mkdir()
    assert cli.main(["plan", "--batch", str(empty), "-o", str(out)]) == 2
    with pytest.raises(InputError, match="workers"):
        plan_jobs(find_jobs(d), out, workers=0)

"""Example 07 - plan many jobs at once on a Dask cluster (here a local one).

    python examples/07_batch_on_local_dask.py [OUTDIR]     (default examples/out/07/)

Writes two job files into OUTDIR/jobs/ (one short stroke at two speeds), starts a
``dask.distributed.LocalCluster`` of two worker processes and runs
``plan --batch OUTDIR/jobs -o OUTDIR/results --scheduler <its address>``.  On a real cluster,
start ``dask scheduler`` and ``dask worker <address>`` on the machines (each with sprayplan
installed) and pass that address; without ``--scheduler`` the batch uses local processes.
Each job's outputs go to OUTDIR/results/<job name>/, the summary to OUTDIR/results/batch.json.
"""

import json
import logging

from _common import out_dir, sprayplan

if __name__ == "__main__":  # the worker processes import this file: start the cluster only once
    from dask.distributed import LocalCluster

    out = out_dir("07")
    jobs = out / "jobs"
    jobs.mkdir(exist_ok=True)
    for old in (*jobs.glob("*.toml"), *jobs.glob("*.csv")):  # this example's jobs of a last run
        old.unlink()
    (jobs / "stroke.csv").write_text(
        "x,y,z,nx,ny,nz\n-1100,-100,-1000,-1,0,0\n-1100,100,-1000,-1,0,0\n"  # mm, gun -> part
    )
    for speed in (150, 250):
        (jobs / f"stroke_{speed}.toml").write_text(
            f'robot = "suspended7"\npath = "stroke.csv"\nspeed = {speed}.0   # mm/s\n'
        )
    print(f"wrote {len(list(jobs.glob('*.toml')))} jobs into {jobs}")
    with LocalCluster(
        n_workers=2,
        processes=True,
        threads_per_worker=1,
        dashboard_address=None,
        silence_logs=logging.ERROR,
    ) as cluster:
        print(f"local Dask cluster at {cluster.scheduler_address}")
        address = cluster.scheduler_address
        sprayplan(
            "plan --batch",
            jobs,
            "-o",
            out / "results",
            "--scheduler",
            address,
            "--no-plots --force",
        )
    summary = json.loads((out / "results" / "batch.json").read_text())
    print(f"runner: {summary['runner']}, wall time {summary['wall_time_s']:.1f} s")
    for job in summary["jobs"]:
        print(
            f"  {job['job']}: feasible {job['feasible']}, planning {job['planning_time_s']:.2f} s"
        )

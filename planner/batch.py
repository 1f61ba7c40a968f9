"""Batch planning: every job TOML of a directory, in parallel processes or on a Dask cluster.

``python cli.py plan --batch JOBS_DIR -o OUT [--workers N] [--scheduler ADDRESS] [--force]``

Each ``JOBS_DIR/<stem>.toml`` is planned exactly as ``cli.py plan <stem>.toml -o OUT/<stem>`` would
(:func:`planner.io.job.read_job`, :func:`planner.pipeline.plan`, :func:`planner.io.outputs.write_plan`),
so the results are identical to serial planning: the planner is deterministic and a worker runs the
same code on the same input.

Where the work runs:

* default: ``concurrent.futures.ProcessPoolExecutor`` with ``--workers`` processes
  (default ``os.cpu_count()``; 1 plans in this process);
* ``--scheduler ADDRESS``: a ``dask.distributed`` cluster (``Client(ADDRESS)``).  The workers need
  sprayplan importable and must see the job files (and the CSV, mesh and robot files they name)
  under the same absolute paths, e.g. on a shared file system.

Workers do not write into OUT: each returns its files' bytes, and this process writes them into
``OUT/<stem>/`` through :class:`planner.io.trajio.OutputDir` (all files of a job or none), so a cluster
needs no shared output directory.  ``OUT/batch.json`` lists every job's outcome.

Exit codes (as ``cli.py plan``): 0 every job feasible, 1 any job infeasible (or failed), 2 bad
input (checked for every job before any planning starts; a path found out of reach while planning
also counts as bad input).
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from robots.errors import InputError, SprayplanError

__all__ = ["plan_batch", "plan_jobs", "plan_job_files", "find_jobs"]

EXIT_OK, EXIT_INFEASIBLE, EXIT_INPUT = 0, 1, 2
SUMMARY_NAME = "batch.json"


def find_jobs(jobs_dir: str | Path) -> list[Path]:
    """The ``*.toml`` files of a directory, sorted by name (absolute paths).

    Raises
    ------
    InputError
        Not a directory, or no job file in it.
    """
    d = Path(jobs_dir)
    if not d.is_dir():
        raise InputError("expected a directory of job TOML files", source=str(d), where="--batch")
    jobs = sorted(p.resolve() for p in d.glob("*.toml") if p.is_file())
    if not jobs:
        raise InputError(
            "expected at least one *.toml job file, found none", source=str(d), where="--batch"
        )
    return jobs


def plan_job_files(
    job_path: str, overrides: dict[str, Any] | None = None, plots: bool = True
) -> dict[str, Any]:
    """Plan one job and return its output files as bytes (runs in a worker).

    Parameters
    ----------
    job_path : str
        Absolute path of the job TOML.
    overrides : dict | None
        CLI overrides for :func:`planner.io.job.read_job` (robot, speed mm/s, redundancy, rate, solver,
        tolerance mm).
    plots : bool
        Write the PNG plots.

    Returns
    -------
    dict
        ``job`` (stem), ``feasible``, ``files`` ({name: bytes}), ``summary`` (text),
        ``planning_time_s``, ``failure`` (list), ``error`` (None or ``{"kind": "input"|"error",
        "message": text}``; then no files).
    """
    from planner.io.job import read_job
    from planner.io.outputs import summary, write_plan
    from planner.io.trajio import OutputDir
    from planner.pipeline import plan

    stem = Path(job_path).stem
    result: dict[str, Any] = {
        "job": stem,
        "source": str(job_path),
        "feasible": False,
        "files": {},
        "summary": "",
        "planning_time_s": None,
        "failure": [],
        "error": None,
    }
    try:
        job = read_job(job_path, overrides)
        p = plan(job.path, job.robot, job.options)
    except InputError as exc:
        result["error"] = {"kind": "input", "message": str(exc)}
        return result
    except SprayplanError as exc:
        result["error"] = {"kind": "error", "message": str(exc)}
        return result
    stage = Path(tempfile.mkdtemp(prefix=f"sprayplan-batch-{stem}-"))
    try:
        out = OutputDir(stage / "out")
        with out:
            write_plan(out, p, plots=plots)
            out.commit()
        result["files"] = {
            f.name: f.read_bytes() for f in sorted((stage / "out").iterdir()) if f.is_file()
        }
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    result.update(
        {
            "feasible": bool(p.feasible),
            "summary": summary(p),
            "planning_time_s": p.report.get("planning_time_s"),
            "failure": p.report.get("failure") or [],
        }
    )
    return result


def _serial(jobs: list[Path], overrides: dict, plots: bool) -> Iterator[dict]:
    for job in jobs:
        yield plan_job_files(str(job), overrides, plots)


def _processes(jobs: list[Path], overrides: dict, plots: bool, workers: int) -> Iterator[dict]:
    from concurrent.futures import as_completed

    from planner.io.signals import worker_pool

    # spawned workers that end with this process (Ctrl-C, SIGTERM, even SIGKILL of the parent)
    with worker_pool(workers) as pool:
        futures = [pool.submit(plan_job_files, str(job), overrides, plots) for job in jobs]
        for fut in as_completed(futures):
            yield fut.result()


def _connect(address: str) -> Any:
    """A ``dask.distributed`` client of the scheduler at ``address`` (InputError if none answers)."""
    try:
        from dask.distributed import Client
    except ImportError as exc:  # pragma: no cover - dask[distributed] is a dependency
        raise SprayplanError(
            "dask.distributed is not installed: pip install 'dask[distributed]'"
        ) from exc
    try:
        return Client(address, timeout="10s")  # assumption: 10 s to reach a scheduler
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError(
            f"no dask scheduler answers at {address!r}: {exc}", where="--scheduler"
        ) from exc


def _dask(jobs: list[Path], overrides: dict, plots: bool, client: Any) -> Iterator[dict]:
    from dask.distributed import as_completed

    with client:
        # pure=False: two jobs with equal arguments are still two tasks (no result sharing)
        futures = client.map(
            plan_job_files, [str(j) for j in jobs], overrides=overrides, plots=plots, pure=False
        )
        for fut in as_completed(futures):
            yield fut.result()


def plan_jobs(
    jobs: list[Path],
    out_root: str | Path,
    *,
    overrides: dict[str, Any] | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    force: bool = False,
    plots: bool = True,
    progress: bool = False,
) -> list[dict[str, Any]]:
    """Plan job files and write ``out_root/<stem>/`` for each; the outcomes in job order.

    Every job is parsed here first (bad input raises before any planning), and every output
    directory is checked (a non-empty one is refused unless ``force``).

    Parameters
    ----------
    jobs : list[Path]
        Job TOML files (distinct stems).
    out_root : str | Path
        Output root; created if missing.
    overrides : dict | None
        CLI overrides (robot, speed in mm/s, redundancy, rate in Hz, solver); None values ignored.
    workers : int | None
        Worker processes (None: ``os.cpu_count()``; 1: in this process).  Ignored with a scheduler.
    scheduler : str | None
        dask.distributed scheduler address.
    force : bool
        Replace the files of non-empty output directories.
    plots : bool
        Write the PNG plots.
    progress : bool
        Progress bar over jobs.

    Returns
    -------
    list[dict]
        Per job: ``job``, ``source``, ``outdir``, ``feasible``, ``planning_time_s``, ``failure``,
        ``error``, ``summary``.

    Raises
    ------
    InputError
        A job that does not parse, clashing stems, a non-empty output directory, bad workers.
    """
    from planner.io.trajio import atomic_write_text

    jobs = [Path(j).resolve() for j in jobs]
    ov = {k: v for k, v in (overrides or {}).items() if v is not None}
    stems = [j.stem for j in jobs]
    root = Path(out_root)
    _validate_batch(jobs, stems, ov, workers, root, force)
    # the scheduler answers before anything is created: an unreachable one leaves nothing behind
    client = _connect(scheduler) if scheduler else None
    try:
        root.mkdir(parents=True, exist_ok=True)
    except OSError as exc:  # a parent that is a file, a read-only file system
        if client is not None:
            client.close()
        raise InputError(
            f"expected a writable output directory, found: {exc.strerror or exc}", str(root)
        ) from None

    n_workers = (os.cpu_count() or 1) if workers is None else workers
    if client is not None:
        stream = _dask(jobs, ov, plots, client)
    elif n_workers == 1 or len(jobs) == 1:
        stream = _serial(jobs, ov, plots)
    else:
        stream = _processes(jobs, ov, plots, min(n_workers, len(jobs)))
    t0 = time.perf_counter()
    outcomes = _collect(stream, root, len(jobs), force, progress)
    ordered = [outcomes[s] for s in stems]
    doc = {
        "jobs": [{k: v for k, v in o.items() if k != "summary"} for o in ordered],
        "wall_time_s": time.perf_counter() - t0,
        "runner": f"dask {scheduler}" if scheduler else f"{min(n_workers, len(jobs))} process(es)",
    }
    atomic_write_text(root / SUMMARY_NAME, json.dumps(doc, indent=2, default=str) + "\n")
    return ordered


def _validate_batch(
    jobs: list[Path],
    stems: list[str],
    overrides: dict[str, Any],
    workers: int | None,
    root: Path,
    force: bool,
) -> None:
    """Everything that can be refused before planning: names, workers, jobs, output places."""
    from planner.io.job import read_job

    if len(set(stems)) != len(stems):
        dup = next(s for s in stems if stems.count(s) > 1)
        raise InputError(
            f"two jobs share the name {dup!r} (outputs go to OUT/<name>/)", where="--batch"
        )
    if workers is not None and (
        isinstance(workers, bool) or not isinstance(workers, int) or workers < 1
    ):
        raise InputError(
            f"expected a positive number of workers, found {workers!r}", where="--workers"
        )
    for j in jobs:  # every job parses before anything runs (a bad one stops the batch: exit 2)
        read_job(j, overrides)
    if root.exists() and not root.is_dir():
        raise InputError("exists and is not a directory", source=str(root))
    for s in stems:
        d = root / s
        if d.exists() and (not d.is_dir() or (any(d.iterdir()) and not force)):
            raise InputError(
                "output directory exists and is not empty (use --force to replace its files)",
                source=str(d),
            )
    summary_path = root / SUMMARY_NAME
    if summary_path.exists() and not force:
        raise InputError("exists (use --force to replace it)", source=str(summary_path))


def _collect(
    stream: Iterator[dict[str, Any]], root: Path, n_jobs: int, force: bool, progress: bool
) -> dict[str, dict[str, Any]]:
    """Write each finished job's files into ``root/<job>/`` (staged); the outcomes by job name."""
    from planner.io.trajio import OutputDir

    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=n_jobs, desc="jobs", unit="job")
    outcomes: dict[str, dict[str, Any]] = {}
    for res in stream:
        outdir = root / res["job"]
        if res["error"] is None:
            out = OutputDir(outdir, force=force)
            with out:
                for name, data in res["files"].items():
                    out.path(name).write_bytes(data)
                out.commit()
        outcomes[res["job"]] = {k: v for k, v in res.items() if k != "files"}
        outcomes[res["job"]]["outdir"] = str(outdir) if res["error"] is None else None
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    return outcomes


def plan_batch(args: Any) -> int:
    """``cli.py plan --batch JOBS_DIR -o OUT``: plan every job; the exit code.

    Parameters
    ----------
    args
        ``batch`` (directory), ``outdir``, ``workers``, ``scheduler``, ``force``, and the
        overrides ``robot``, ``speed`` (mm/s), ``redundancy``, ``rate`` (Hz), ``solver`` (None:
        the job's own), optional ``no_plots`` and ``progress``.

    Returns
    -------
    int
        0 every job feasible, 1 any infeasible or failed, 2 a job with bad input found while
        planning.

    Raises
    ------
    InputError
        Bad arguments or a job that does not parse (exit code 2 at the CLI).
    """
    if not getattr(args, "outdir", None):
        raise InputError("give an output directory with -o OUT", where="plan --batch")
    from planner.io.job import check_bounds

    check_bounds(getattr(args, "speed", None), getattr(args, "rate", None))
    jobs = find_jobs(args.batch)
    overrides = {
        k: getattr(args, k, None)
        for k in ("robot", "speed", "redundancy", "rate", "solver", "clearance_margin")
    }
    overrides["tolerance"] = getattr(args, "path_tolerance_mm", None)  # mm, --path-tolerance-mm
    outcomes = plan_jobs(
        jobs,
        args.outdir,
        overrides=overrides,
        workers=getattr(args, "workers", None),
        scheduler=getattr(args, "scheduler", None),
        force=bool(getattr(args, "force", False)),
        plots=not getattr(args, "no_plots", False),
        progress=bool(getattr(args, "progress", False)),
    )
    code = EXIT_OK
    for o in outcomes:
        if o["error"] is not None:
            print(
                f"{o['job']}: {'bad input' if o['error']['kind'] == 'input' else 'error'}: "
                f"{o['error']['message']}"
            )
            code = max(code, EXIT_INPUT if o["error"]["kind"] == "input" else EXIT_INFEASIBLE)
            continue
        state = "FEASIBLE" if o["feasible"] else "INFEASIBLE"
        print(f"{o['job']}: {state}, planning {o['planning_time_s']:.2f} s -> {o['outdir']}/")
        if not o["feasible"]:
            code = max(code, EXIT_INFEASIBLE)
    n_ok = sum(1 for o in outcomes if o["error"] is None and o["feasible"])
    print(f"{n_ok} of {len(outcomes)} jobs feasible; summary in {Path(args.outdir) / SUMMARY_NAME}")
    return code

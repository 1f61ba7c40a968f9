"""The suite's units of work and how they run: in this process or in spawned worker processes.

In: ``--cases`` names (case names of :mod:`benchmarks.cases`, or ``scaling``, ``controllers``),
the worker count.  Out: per task its result and wall time, and the wall time of the whole run.
"""

from __future__ import annotations

import os
import time
import warnings
from concurrent.futures import as_completed
from typing import Any

from benchmarks.cases import case_names
from benchmarks.controllers import run_controllers
from benchmarks.measure import evaluate_case
from benchmarks.scaling import run_scaling
from robots.errors import InputError

#: Special task names accepted by ``--cases`` besides the case names.
EXTRA_TASKS = ("scaling", "controllers")


def _run_task(task: str, quick: bool) -> tuple[str, Any, float]:
    """One unit of work for a worker process: a case, the scaling runs or a controller group."""
    warnings.simplefilter("ignore")  # backend chatter (OSQP status, TOPP-RA) would flood the bar
    t0 = time.perf_counter()
    if task == "scaling":
        out: Any = run_scaling(quick)
    elif task.startswith("controllers-"):
        out = run_controllers(task.split("-", 1)[1], quick)
    else:
        out = evaluate_case(task, quick)
    return task, out, time.perf_counter() - t0


def task_list(cases: list[str] | None) -> list[str]:
    """Task list for ``--cases`` (None: everything); the longest first for load balance."""
    known = case_names()
    if cases is None:
        chosen = known + list(EXTRA_TASKS)
    else:
        if not cases:
            raise InputError(
                f"expected case names, found none; cases: {', '.join(known)}; "
                f"also {', '.join(EXTRA_TASKS)}",
                where="--cases",
            )
        bad = [c for c in cases if c not in known and c not in EXTRA_TASKS]
        if bad:
            raise InputError(
                f"unknown case {bad[0]!r}; expected one of {', '.join(known)}, "
                f"{', '.join(EXTRA_TASKS)}",
                where="--cases",
            )
        chosen = list(dict.fromkeys(cases))
    tasks = []
    for c in chosen:
        groups = ["controllers-s000", "controllers-s001", "controllers-sweep"]
        tasks += groups if c == "controllers" else [c]
    order = {
        "scaling": 0,
        "controllers-s001": 1,
        "controllers-sweep": 1,
        "shell": 2,
        "controllers-s000": 3,
    }
    return sorted(tasks, key=lambda t: (order.get(t, 10 if not t.startswith("random") else 5), t))


def worker_count(workers: int | None, quick: bool, n_tasks: int) -> int:
    """Worker processes to use: the default (2 quick, else every CPU), at most one per task.

    Raises
    ------
    InputError
        ``workers`` is not a positive integer.
    """
    if workers is None:
        workers = min(2, os.cpu_count() or 1) if quick else (os.cpu_count() or 1)
    if not isinstance(workers, int) or workers < 1:
        raise InputError(
            f"expected a positive number of workers, found {workers!r}", where="--workers"
        )
    return min(workers, n_tasks)


def execute(
    tasks: list[str], quick: bool, workers: int, progress: bool
) -> tuple[dict[str, tuple[Any, float]], float]:
    """Run ``tasks`` (here if ``workers`` is 1, else in spawned processes) under a progress bar.

    Returns
    -------
    results, wall
        Per task name its result and wall time (s), and the wall time of the whole run (s).
    """
    from tqdm import tqdm

    t_start = time.perf_counter()
    results: dict[str, tuple[Any, float]] = {}
    bar = tqdm(total=len(tasks), desc="bench", unit="case", disable=not progress)
    if workers == 1:
        for task in tasks:
            bar.set_postfix_str(task)
            name, out, dt = _run_task(task, quick)
            results[name] = (out, dt)
            bar.update(1)
    else:
        _run_in_pool(tasks, quick, workers, results, bar)
    bar.close()
    return results, time.perf_counter() - t_start


def _run_in_pool(
    tasks: list[str], quick: bool, workers: int, results: dict[str, tuple[Any, float]], bar: Any
) -> None:
    """Run ``tasks`` in ``workers`` spawned processes; each result into ``results`` as it comes."""
    from planner.io.signals import worker_pool

    # one BLAS / OpenMP thread per worker, so that every timing is a one-core timing; the
    # variables reach the spawned workers before they import numpy
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = "1"
    with worker_pool(workers) as pool:  # workers end with this process (signals, SIGKILL)
        futures = [pool.submit(_run_task, task, quick) for task in tasks]
        for fut in as_completed(futures):
            name, out, dt = fut.result()
            results[name] = (out, dt)
            bar.set_postfix_str(name)
            bar.update(1)


__all__ = ["EXTRA_TASKS", "execute", "task_list", "worker_count"]

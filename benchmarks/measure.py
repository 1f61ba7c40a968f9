"""Per-case measurements: every method plans each stroke alone; the numerical IK follows the poses.

In: a case name (:mod:`benchmarks.cases`).  Out: ``{"case", "rows", "ik_speed"}`` with one row per
method (:func:`benchmarks.aggregate.aggregate`) and the closed-form vs numerical IK timing.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from functools import partial

import numpy as np

import robots
from benchmarks.aggregate import aggregate
from benchmarks.cases import Case, build_case
from benchmarks.metrics import count_jumps, first_bad, stroke_record
from planner.path import SprayPath, Stroke
from planner.pipeline import (
    PlanOptions,
    StrokePlan,
    _time_and_join,
    build_report,
    plan,
    unique_samples,
)
from planner.redundancy import RedundancyOptions, RedundancyResult
from robots import numik
from robots.errors import SprayplanError
from robots.indicators import indicators
from robots.model import Robot
from solvers.qp import available_backends

#: Iterations of the numerical IK per sample when following the path.  assumption: a sample 1 mm
#: from the previous solution converges in 2-5 iterations; 50 bounds the time spent on samples
#: that cannot be reached (the default 200 would make out-of-reach tails dominate the timing).
NUMIK_MAX_ITER = 50
#: Repeats of the batched closed-form timing; the best is kept (least disturbed by other load).
#: A call on one stroke takes well under a millisecond, so 20 repeats cost little and keep a cold
#: first call or a timer tick from deciding the figure.
CF_REPEATS = 20
#: Plans of each stroke per closed-form method; the least disturbed planning time is kept (the
#: plans are the same).  assumption: 2, as the scaling runs (benchmarks.scaling.SCALING_REPEATS):
#: on a shared 2-core machine one run's wall time moved 2-3x with the other load (a corner-rich
#: case measured 0.18 and 0.56 ms per sample at loads 2.9 and 4-5, same commit).
PLAN_REPEATS = 2
#: Length of the stroke piece each method warms up on (m).  assumption: 0.3 m, past the first
#: corner of the corner-rich cases (:func:`warm_up_piece` takes at least one vertex), a fraction
#: of a timed stroke's time.
WARM_UP_LENGTH = 0.3


def methods(quick: bool = False, group: str | None = None) -> list[str]:
    """Method names of the suite: fixed, relay, one ``qp-<backend>`` per installed backend, speed
    (the QP refined for the time law, the default method), numik.

    ``quick``: the QP with the default backend only (the backends agree, ``tests/test_planner.py``
    and ``tests/test_qp_backends.py``; the full suite compares them), and on the corner-rich
    cases (``group`` "corners", there for the planner's time per sample) only fixed, that QP and
    the default method (the per-sample target is the default's, as a user plans), the default
    method on the shell raster too (corner-rich), so that ``--quick`` stays within its minute.
    """
    backends = available_backends()
    if quick:
        backends = [b for b in backends if b == RedundancyOptions().solver] or backends[:1]
        default = RedundancyOptions().method
        extra = [default] if default not in ("qp", "fixed", "relay") else []
        if group == "corners":
            return ["fixed"] + [f"qp-{b}" for b in backends] + extra
        if group == "shell":  # corner-rich too (benchmarks.cases.CORNER_CASES)
            return ["fixed", "relay"] + [f"qp-{b}" for b in backends] + extra + ["numik"]
        return ["fixed", "relay"] + [f"qp-{b}" for b in backends] + ["numik"]
    return ["fixed", "relay"] + [f"qp-{b}" for b in backends] + ["speed", "numik"]


def _redundancy_options(method: str) -> RedundancyOptions:
    if method.startswith("qp-"):
        return RedundancyOptions(method="qp", solver=method[3:])
    return RedundancyOptions(method=method)


def _closed_form_strokes(robot: Robot, case: Case, method: str) -> tuple[list[dict], list]:
    """Plan every stroke alone with a closed-form method; records and the StrokePlans."""
    opts = PlanOptions(speed=case.speed, redundancy=_redundancy_options(method))
    records, plans = [], []
    for i, stroke in enumerate(case.path.strokes):
        path = SprayPath((stroke,), f"{case.name} #{i + 1}")
        # the same plan each time (deterministic); its least disturbed planning time is kept
        runs = [plan(path, robot, opts) for _ in range(PLAN_REPEATS)]
        p = min(runs, key=lambda x: x.report["planning_time_s"])
        sp_ = p.strokes[0]
        keep, _ = unique_samples(sp_.sampled)
        s, speed = sp_.sampled.s[keep], sp_.sampled.speed[keep]
        q = sp_.redundancy.q
        solved = ~np.isnan(q).any(axis=1)
        solved[solved] = robot.within_limits(q[solved], tol=1e-9)
        failure = sp_.redundancy.failure["reason"] if sp_.redundancy.failure else None
        records.append(
            stroke_record(
                robot,
                s,
                speed,
                sp_.poses,
                q,
                solved,
                p.report["planning_time_s"],
                p.report,
                failure,
            )
        )
        plans.append(sp_)
    return records, plans


def _numik_start(robot: Robot, sp_: StrokePlan) -> np.ndarray:
    """The ``fixed`` method's first solution, else its best closed-form one, else mid-range."""
    q0 = sp_.redundancy.q[0]
    if not np.isnan(q0).any():
        return q0
    r = None if sp_.redundancy.r is None else float(sp_.redundancy.r[0])
    sols = robot.ik_all(sp_.poses[0], r)
    ok = ~np.isnan(sols).any(axis=-1)
    if ok.any():
        J = indicators(robot, sols[ok]).largest
        return sols[ok][int(np.argmin(J))]
    q = 0.5 * (robot.lower + robot.upper)
    if robot.rail is not None:
        q[-1] = robot.rail.home
    return q


def follow_numik(
    robot: Robot, T: np.ndarray, q_start: np.ndarray, max_iter: int = NUMIK_MAX_ITER
) -> tuple[np.ndarray, np.ndarray, float]:
    """Numerical IK along poses T (N, 4, 4), each sample started from the previous solution.

    The rail (if any) stays at ``q_start[-1]``.  A sample that does not converge is NaN and the
    next one starts again from the last converged solution.

    Returns
    -------
    q, ok, seconds
        (N, dof) joint values (NaN where not converged), (N,) converged flags, wall time.
    """
    n = T.shape[0]
    q = np.full((n, robot.dof), np.nan)
    ok = np.zeros(n, dtype=bool)
    prev = np.asarray(q_start, float)
    numik.ik_from(robot, T[0], prev, max_iter=1)  # warm-up: builds the pinocchio model and data
    t0 = time.perf_counter()
    for k in range(n):  # sequential by nature: each solve starts from the previous one
        qk, good = numik.ik_from(robot, T[k], prev, max_iter=max_iter)
        if good:
            q[k], ok[k], prev = qk, True, qk
    return q, ok, time.perf_counter() - t0


def _best_time(call: Callable[[], object]) -> float:
    """Best wall time of ``CF_REPEATS`` calls, s."""
    best = math.inf
    for _ in range(CF_REPEATS):
        t0 = time.perf_counter()
        call()
        best = min(best, time.perf_counter() - t0)
    return best


def _closed_form_times(
    robot: Robot, sp_: StrokePlan, T: np.ndarray, q0: np.ndarray
) -> tuple[float, float]:
    """Best times (s) of the batched closed form on the poses T: held branch, every branch."""
    # closed form on the same poses, batched, limits applied: like for like with the follower,
    # the one branch it holds (Robot.ik_branch), and next to it every branch (Robot.ik_all)
    r = (
        None
        if robot.redundancy is None
        else (sp_.redundancy.r if sp_.redundancy.r is not None else np.zeros(T.shape[0]))
    )
    held = int(robot.branch_of(q0))
    t_held = _best_time(partial(robot.ik_branch, T, r, held))
    t_all = _best_time(partial(robot.ik_all, T, r))
    return t_held, t_all


def _time_followed_path(
    robot: Robot, sp_: StrokePlan, q: np.ndarray, dt: float, opts: PlanOptions
) -> tuple[dict | None, str | None, float]:
    """A complete, continuous numerical joint path timed like the planner's own.

    Returns
    -------
    report, failure, plan_time
        The plan report (None when the timing stage fails), the failure text, and the IK time
        ``dt`` plus the timing stage, s.
    """
    T = sp_.poses
    red = RedundancyResult(
        q=q,
        r=robot.redundancy_of(q),
        branch=int(robot.branch_of(q[0])),
        feasible=True,
        failure=None,
        indicators=indicators(robot, q).stacked,
        stats={"time_s": dt, "method": "numik"},
    )
    st = StrokePlan(index=0, sampled=sp_.sampled, poses=T, redundancy=red)
    report, failure, plan_time = None, None, dt
    t0 = time.perf_counter()
    try:
        timed, traj = _time_and_join(robot, [st], opts)
    except SprayplanError as exc:
        failure = f"timing: {exc}"
    else:
        plan_time = dt + time.perf_counter() - t0
        report = build_report(robot, opts, timed, traj, plan_time, T.shape[0])
    return report, failure, plan_time


def _follow_failure(q: np.ndarray, s: np.ndarray, ok: np.ndarray) -> str:
    """Where and why the numerical follower failed: the first unconverged or jumping sample."""
    k = first_bad(q, s, ok)
    why = "did not converge" if k < len(ok) and not ok[k] else "jumps"
    return f"sample {k} (s = {s[min(k, len(s) - 1)] * 1000:.1f} mm): numerical IK {why}"


def _speed_info(n_total: int, t_num: float, t_cf: float, t_all: float) -> dict:
    """Samples per second of the numerical and the closed-form IK on the same poses."""
    return {
        "samples": n_total,
        "numerical_s": t_num,
        "closed_form_s": t_cf,
        "numerical_samples_per_s": n_total / t_num if t_num > 0 else None,
        "closed_form_samples_per_s": n_total / t_cf if t_cf > 0 else None,
        "ratio": (t_num / t_cf) if t_cf > 0 else None,
        "closed_form_all_branches_s": t_all,
        "closed_form_all_branches_samples_per_s": n_total / t_all if t_all > 0 else None,
        "ratio_all_branches": (t_num / t_all) if t_all > 0 else None,
        "numerical_max_iter": NUMIK_MAX_ITER,
    }


def _numik_strokes(robot: Robot, case: Case, fixed_plans: list) -> tuple[list[dict], dict]:
    """Numerical IK on the poses of the ``fixed`` plans; records and the IK speed comparison."""
    records = []
    n_total, t_num, t_cf, t_all = 0, 0.0, 0.0, 0.0
    opts = PlanOptions(speed=case.speed, redundancy=RedundancyOptions(method="fixed"))
    for sp_ in fixed_plans:
        keep, _ = unique_samples(sp_.sampled)
        s, speed, T = sp_.sampled.s[keep], sp_.sampled.speed[keep], sp_.poses
        q0 = _numik_start(robot, sp_)
        q, ok, dt = follow_numik(robot, T, q0)
        n_total += T.shape[0]
        t_num += dt
        t_held, t_every = _closed_form_times(robot, sp_, T, q0)
        t_cf += t_held
        t_all += t_every
        solved = ok.copy()
        report, failure, plan_time = None, None, dt
        if ok.all() and count_jumps(q, s) == 0:
            # a complete, continuous joint path: time it exactly like the planner's own
            report, failure, plan_time = _time_followed_path(robot, sp_, q, dt, opts)
        else:
            failure = _follow_failure(q, s, ok)
        rec = stroke_record(robot, s, speed, T, q, solved, plan_time, report, failure)
        rec["ik_time_s"] = dt
        records.append(rec)
    return records, _speed_info(n_total, t_num, t_cf, t_all)


def warm_up_piece(stroke: Stroke) -> Stroke:
    """The start of ``stroke`` up to :data:`WARM_UP_LENGTH` along its polyline, with at least one
    vertex between its ends (a corner where the stroke has one); the whole stroke if shorter."""
    pts = stroke.points
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    k = min(max(int(np.searchsorted(cum, WARM_UP_LENGTH)) + 1, 3), pts.shape[0])

    def cut(a: np.ndarray | None) -> np.ndarray | None:
        return None if a is None else a[:k]

    return Stroke(pts[:k], stroke.axes[:k], cut(stroke.speed), cut(stroke.x_axis), stroke.source)


def warm_up(case: Case, robot: Robot, names: list[str]) -> None:
    """Everything a timed run would do once per process, done before the timed runs: the imports
    (pinocchio, the QP backends, CasADi), TOPP-RA's set-up, numba and the compiled kernels (IK,
    the dynamic programme's sweep), so that a method's time per sample is its steady state and
    not whichever of its runs happens to pay a one-time load (a worker process runs several
    cases; the rent-or-buy switches of ``robots.model`` and ``planner.redundancy.
    dynamic_programme`` would otherwise flip inside a timed run).  The ``fixed`` method on the
    first stroke, then every method of ``names`` but ``numik`` on its start
    (:func:`warm_up_piece`); a warm-up that fails is ignored (the timed run reports it)."""
    import numba  # noqa: F401  (the compiled kernels load with it: robots.model, dp_kernel)

    first = case.path.strokes[0]
    runs = [("fixed", first)] + [(m, warm_up_piece(first)) for m in names if m != "numik"]
    for method, stroke in runs:
        opts = PlanOptions(speed=case.speed, redundancy=_redundancy_options(method))
        try:
            plan(SprayPath((stroke,), "warm-up"), robot, opts)
        except SprayplanError:
            pass


def evaluate_case(name: str, quick: bool = False) -> dict:
    """Every method on one case: ``{"case": {...}, "rows": [...], "ik_speed": {...}}``."""
    case = build_case(name, quick)
    robot = robots.load(case.robot)
    rows, fixed_plans, ik_speed = [], None, None
    names = methods(quick, case.group)
    warm_up(case, robot, names)
    for method in names:
        if method == "numik":
            if fixed_plans is None:
                continue
            records, ik_speed = _numik_strokes(robot, case, fixed_plans)
        else:
            records, plans = _closed_form_strokes(robot, case, method)
            if method == "fixed":
                fixed_plans = plans
        rows.append(aggregate(case, method, records, robot))
    n = rows[0]["samples"] if rows else 0
    info = {
        "name": case.name,
        "robot": case.robot,
        "group": case.group,
        "description": case.description,
        "strokes": len(case.path.strokes),
        "samples": n,
        "speed_mm_s": case.speed * 1000,
    }
    return {"case": info, "rows": rows, "ik_speed": ik_speed}


__all__ = [
    "CF_REPEATS",
    "NUMIK_MAX_ITER",
    "PLAN_REPEATS",
    "WARM_UP_LENGTH",
    "evaluate_case",
    "follow_numik",
    "methods",
    "warm_up",
    "warm_up_piece",
]

"""The ``qp`` method: dynamic-programme start, then sequential QPs with a trust region.

In: TCP poses, arc length and commanded speed of one stroke (N samples), optionally a collision
scene.  Out: ``RedundancyResult``.  The QP (:func:`build_qp`) is assembled from the terms of
``planner.redundancy.terms`` (costs, limit rows, elastic slack, bounds), and the objective's value
(:func:`objective`) is the sum of the same cost terms' values.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp

from planner.redundancy.common import branch_solutions, finish, make_continuous
from planner.redundancy.dynamic_programme import dynamic_programme
from planner.redundancy.fixed import resolve_fixed
from planner.redundancy.options import FD_STEP, RedundancyOptions, RedundancyResult
from planner.redundancy.relay import resolve_relay
from planner.redundancy.terms import (
    CLEARANCE,
    COSTS,
    ELASTIC,
    RAIL_RANGE,
    ROWS,
    TRUST_REGION,
    Linearisation,
    PathState,
    Quadratic,
    RowBlock,
    residuals,
)
from robots.model import Robot
from solvers.qp import QPProblem, solve


def build_qp(
    robot: Robot,
    q: np.ndarray,
    Q: np.ndarray,
    e: np.ndarray,
    de: np.ndarray,
    r: np.ndarray,
    s: np.ndarray,
    speed: np.ndarray,
    opts: RedundancyOptions,
    trust: float,
    clearance=None,
) -> QPProblem:
    """The stroke QP in the step delta (N,) plus one elastic slack per sample (N,).

    The arguments are the fields of :class:`planner.redundancy.terms.base.Linearisation`, in its
    order; their shapes and units are documented there once.
    """
    lin = Linearisation(robot, q, Q, e, de, r, s, speed, opts, trust, clearance)
    # objective: sum_k w_k sum_i (e + de delta)^2 + rate + accel terms (in r = r0 + delta)
    cost = ELASTIC.extend(lin, _summed_costs(lin))
    G, h = _stacked_rows([block for term in ROWS for block in term.rows(lin)], lin.n)
    lb, ub = _bounds(lin)
    return QPProblem(P=cost.P, q=cost.g, G=G, h=h, lb=lb, ub=ub)


def _summed_costs(lin: Linearisation) -> Quadratic:
    """The cost terms' blocks summed in the order of ``COSTS``."""
    P, g = None, None
    for term in COSTS:
        part = term.quadratic(lin)
        if part is None:
            continue
        P = part.P if P is None else P + part.P
        if part.g is not None:
            g = part.g if g is None else g + part.g
    return Quadratic(P, g)


def _stacked_rows(blocks: list[RowBlock], n: int) -> tuple[Any, np.ndarray | None]:
    """G (rows, 2 N) on (delta, slack) and h (rows,), every row elastic; (None, None) if none."""
    if not blocks:
        return None, None
    Gd = sp.vstack([b.coef for b in blocks]).tocsr()
    smp = np.concatenate([b.sample for b in blocks])
    rows = [sp.hstack([Gd, ELASTIC.columns(smp, n)])]
    rhs = [np.concatenate([b.bound for b in blocks])]
    return sp.vstack(rows).tocsc(), np.concatenate(rhs)


def _bounds(lin: Linearisation) -> tuple[np.ndarray, np.ndarray]:
    """Bounds on (delta, slack): the trust region and the rail's travel, slack >= 0."""
    lb_d, ub_d = TRUST_REGION.bounds(lin)
    RAIL_RANGE.clip(lin, lb_d, ub_d)
    lb_s, ub_s = ELASTIC.bounds(lin.n)
    return np.concatenate([lb_d, lb_s]), np.concatenate([ub_d, ub_s])


def objective(
    robot: Robot, q: np.ndarray, r: np.ndarray, s: np.ndarray, opts: RedundancyOptions
) -> float:
    """The stroke objective at joint values q (N, dof), redundancy r (N,) on arc length s (N,):
    the values of the cost terms summed in the order of ``COSTS`` (inf with a NaN row)."""
    if np.isnan(q).any():
        return np.inf
    path = PathState(robot, q, r, s, opts)
    f = None
    for term in COSTS:
        v = term.value(path)
        if v is None:
            continue
        f = v if f is None else f + v
    return float(f)


@dataclass(frozen=True)
class _Knots:
    """The QP's knots of one stroke on the held branch: poses, arc length, speed."""

    robot: Robot
    T: np.ndarray
    s: np.ndarray
    speed: np.ndarray
    branch: int
    opts: RedundancyOptions
    scene: Any = None

    def joints(self, r: np.ndarray) -> np.ndarray:
        """Continuous joint values (K, dof) of the held branch at redundancy r (K,)."""
        return make_continuous(self.robot, branch_solutions(self.robot, self.T, r, self.branch))

    def evaluate(self, r: np.ndarray) -> tuple[np.ndarray, float]:
        """Joint values at r and the objective, with the clearance shortfall given a scene."""
        qq = self.joints(r)
        f_ = objective(self.robot, qq, r, self.s, self.opts)
        if self.scene is not None and np.isfinite(f_):
            # the clearance shortfall below the margin costs like an elastic row
            d, _, _ = self.scene.distances(qq)
            f_ += CLEARANCE.shortfall_cost(d, self.opts)
        return qq, f_

    def linearise(self, r: np.ndarray, q: np.ndarray, trust: float) -> QPProblem | None:
        """The QP at r (joint values q) by central differences; None if r +- h leaves the branch."""
        robot, opts = self.robot, self.opts
        qp_ = self.joints(r + FD_STEP)
        qm = self.joints(r - FD_STEP)
        if np.isnan(qp_).any() or np.isnan(qm).any():
            return None
        # the same 2 pi representation as q
        qp_ += np.round((q - qp_) / (2 * np.pi)) * 2 * np.pi * robot.revolute
        qm += np.round((q - qm) / (2 * np.pi)) * 2 * np.pi * robot.revolute
        Q = (qp_ - qm) / (2 * FD_STEP)
        # one batch for the three (the residuals are row by row: the same values, fewer passes)
        e, e_p, e_m = np.split(residuals(robot, np.concatenate([q, qp_, qm]), opts), 3)
        de = (e_p - e_m) / (2 * FD_STEP)
        rows = None
        if self.scene is not None:
            rows = self.scene.distance_rows(
                q, opts.clearance_influence, opts.clearance_margin, dq_dr=Q
            )
        return build_qp(robot, q, Q, e, de, r, self.s, self.speed, opts, trust, clearance=rows)


def _knot_indices(s: np.ndarray, opts: RedundancyOptions) -> np.ndarray:
    """Sample indices of the knots, ``opts.knot_spacing`` apart (every sample of a short stroke)."""
    n = s.size
    n_knots = int(np.clip(np.ceil((s[-1] - s[0]) / opts.knot_spacing) + 1, min(n, 8), n))
    return np.unique(np.linspace(0, n - 1, n_knots).round().astype(int))


#: Relative decrease of the stroke objective below which the sequential QPs stop (the next
#: re-linearisation gains less still: on the shell raster's passes the decrease after such a
#: step was below 1e-6 of the objective). assumption: 1e-5.
OBJECTIVE_TOL = 1e-5


def _line_search(
    knots: _Knots, r: np.ndarray, delta: np.ndarray, f: float
) -> tuple[np.ndarray, np.ndarray, float] | None:
    """The QP step, halved up to 5 times until the objective does not increase; None if never."""
    for _ls in range(6):
        q_new, f_new = knots.evaluate(r + delta)
        if f_new <= f:
            return delta, q_new, f_new
        delta = 0.5 * delta
    return None


def _sequential_qp(knots: _Knots, r: np.ndarray) -> tuple[np.ndarray, float, float, int]:
    """Re-linearise and solve up to ``opts.iterations`` times, halving the trust region after a
    failed QP or line search (to half the refused step at most), and stopping once a step
    lowers the objective by at most :data:`OBJECTIVE_TOL` of it.  Returns r at the knots, the
    objective, the QP time and iterations."""
    opts = knots.opts
    qp_time, iters = 0.0, 0
    q, f = knots.evaluate(r)
    trust = opts.trust
    if not np.isfinite(f):
        return r, f, qp_time, iters
    for _ in range(opts.iterations):
        iters += 1
        problem = knots.linearise(r, q, trust)
        if problem is None:
            break
        sol = solve(problem, opts.solver)
        qp_time += sol.solve_time
        proposed = sol.x[: knots.s.size] if sol.found else None
        step = None if proposed is None else _line_search(knots, r, proposed, f)
        if step is None:
            # the trust region halved, and at least to half the refused step (a region larger
            # than the step gives the same QP, and the same refused step, again)
            if proposed is not None:
                trust = min(trust, float(np.max(np.abs(proposed))))
            trust *= 0.5
            if trust < 1e-6:
                break
            continue
        delta, q_new, f_new = step
        size = float(np.max(np.abs(delta)))
        settled = f - f_new <= OBJECTIVE_TOL * max(abs(f), 1.0)
        r, q, f = r + delta, q_new, f_new
        if size < 1e-7 or settled:
            break
    return r, f, qp_time, iters


def _at_samples(robot: Robot, s: np.ndarray, kn: np.ndarray, r: np.ndarray) -> np.ndarray:
    """r at every sample: the C2 cubic spline through the knots (the knots themselves if every
    sample is a knot), inside the rail's travel."""
    if kn.size < s.size:
        from scipy.interpolate import CubicSpline

        r_all = CubicSpline(s[kn], r)(s)
        if robot.redundancy == "rail":
            r_all = np.clip(r_all, *robot.redundancy_range)
        return r_all
    return r


def resolve_qp(
    robot: Robot,
    T: np.ndarray,
    s: np.ndarray,
    speed: np.ndarray,
    opts: RedundancyOptions,
    scene=None,
) -> RedundancyResult:
    """``qp``: dynamic-programme start, then sequential QPs with a trust region.

    The QP's unknowns are the redundancy values at knots spaced ``opts.knot_spacing`` along the
    stroke (every sample of a short stroke); r between knots is their C2 cubic spline.  The final
    joint values are evaluated, and checked, at every sample.
    """
    t0 = time.perf_counter()
    if robot.redundancy is None:
        return resolve_fixed(robot, T, s, opts)
    start = dynamic_programme(robot, T, s, speed, opts)
    if start is None:
        res = resolve_relay(robot, T, s, speed, opts)
        res.stats["note"] = "no feasible start on the redundancy grid; relay result reported"
        return res
    branch, r_all = start
    t_dp = time.perf_counter() - t0
    kn = _knot_indices(s, opts)
    knots = _Knots(robot, T[kn], s[kn], speed[kn], branch, opts, scene)
    r, f, qp_time, iters = _sequential_qp(knots, r_all[kn].copy())
    r_all = _at_samples(robot, s, kn, r)
    stats = {
        "time_s": time.perf_counter() - t0,
        "dp_time_s": t_dp,
        "qp_time_s": qp_time,
        "iterations": iters,
        "knots": int(kn.size),
        "objective": f,
        "solver": opts.solver,
    }
    return finish(robot, T, s, r_all, branch, stats)

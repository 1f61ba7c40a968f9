"""The QP method's coarse global start: a shortest path over stages x a grid of redundancy values.

In: TCP poses, arc length and commanded speed of one stroke.  Out: the branch and r at every
sample (smoothed over ~2 stages), or None when no branch is feasible on the grid.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from planner.redundancy.common import redundancy_grid
from planner.redundancy.options import JUMP_RATE, RedundancyOptions
from planner.redundancy.terms import residuals
from robots.model import Robot
from robots.transforms import wrap_angle


def dynamic_programme(
    robot: Robot,
    T: np.ndarray,
    s: np.ndarray,
    speed: np.ndarray,
    opts: RedundancyOptions,
    compiled: bool | None = None,
) -> tuple[int, np.ndarray] | None:
    """Coarse global start: a shortest path over stages x redundancy grid, per branch.

    Stage cost: sum of squared indicator residuals times the stage length; transitions: the rate
    term, forbidden when the redundancy would exceed its speed or a joint would jump.
    Returns (branch, r at every sample) or None when no branch is feasible on the grid.
    ``compiled``: the forward sweep by :mod:`planner.redundancy.dp_kernel` (numba), else by the
    numpy reference here; the two agree bit for bit (``tests/test_dp_kernel.py``).  ``None``
    (default): compiled once it pays (:func:`_compiled_pays`).
    """
    n = T.shape[0]
    idx = _stage_indices(s, n, opts)
    m = idx.size
    rs = redundancy_grid(robot, opts.grid)
    q, stage = _stage_costs(robot, T, s, idx, rs, opts)
    ds = np.diff(s[idx])
    dr = rs[None, :] - rs[:, None]  # (R_from, R_to)
    if robot.redundancy == "arm_angle":
        dr = wrap_angle(dr)
    # (m, dof, B, R) so that one joint's (B, R_from, R_to) differences are contiguous
    qz = np.ascontiguousarray(np.nan_to_num(q, nan=0.0).transpose(0, 3, 2, 1))
    stage_t = np.ascontiguousarray(stage.transpose(0, 2, 1))
    if compiled is None:
        compiled = _compiled_pays(stage_t.size * rs.size)
    if compiled:
        best = _compiled_path(robot, opts, rs, dr, qz, ds, speed[idx], stage_t)
    else:
        global _numpy_spent_s
        work = _Work(q.shape[2], rs.size)

        def transition(k: int, alive: np.ndarray) -> np.ndarray:
            # the two stages' joint values of the live branches only (all: no copy)
            pair, at = (qz, k) if alive.size == qz.shape[2] else (qz[k - 1 : k + 1][:, :, alive], 1)
            return _transition_cost(robot, opts, rs, dr, pair, ds[k - 1], speed[idx[k]], at, work)

        start = time.process_time()
        best = _shortest_path(stage_t, transition)
        _numpy_spent_s += time.process_time() - start
    if best is None:
        return None
    b, path = best
    return b, _smooth_start(robot, s, idx, rs[path], n, m)


def _stage_indices(s: np.ndarray, n: int, opts: RedundancyOptions) -> np.ndarray:
    """The samples used as stages: at least dp_spacing apart (and at most opts.stages of them)."""
    m = int(min(n, opts.stages, max(3, np.ceil((s[-1] - s[0]) / opts.dp_spacing) + 1)))
    return np.unique(np.linspace(0, n - 1, m).round().astype(int))


def _stage_costs(
    robot: Robot,
    T: np.ndarray,
    s: np.ndarray,
    idx: np.ndarray,
    rs: np.ndarray,
    opts: RedundancyOptions,
) -> tuple[np.ndarray, np.ndarray]:
    """Every branch's joint values (m, R, B, dof) at the stage x grid nodes, and the node costs
    (m, R, B): the squared indicator residuals times the stage length (inf where infeasible)."""
    m, R = idx.size, rs.size
    Tg = np.broadcast_to(T[idx][:, None], (m, R, 4, 4))
    q = robot.ik_all(Tg, np.broadcast_to(rs, (m, R)))  # (m, R, B, dof)
    B = q.shape[2]
    # the residuals of the nodes with a solution only (row by row: the same values; a node
    # without one costs inf, as its NaN residuals did)
    flat = q.reshape(-1, robot.dof)
    solved = ~np.isnan(flat).any(axis=1)
    cost = np.full(flat.shape[0], np.nan)
    cost[solved] = (residuals(robot, flat[solved], opts) ** 2).sum(axis=1)
    cost = cost.reshape(m, R, B)
    cost = np.where(np.isnan(cost), np.inf, cost)
    ds = np.diff(s[idx])
    seg = np.concatenate(
        [
            [ds[0] if m > 1 else 1.0],
            0.5 * (ds[1:] + ds[:-1]) if m > 2 else [],
            [ds[-1]] if m > 1 else [],
        ]
    )[:m]
    return q, opts.w_indicator * cost * seg[:, None, None]


class _Work:
    """Scratch arrays (B, R_from, R_to) reused by every stage's transition costs."""

    def __init__(self, branches: int, grid: int) -> None:
        shape = (branches, grid, grid)
        self.diff, self.excess = np.empty(shape), np.empty(shape)
        self.pen, self.big = np.empty(shape), np.empty(shape)


def _stage_scalars(
    robot: Robot, opts: RedundancyOptions, rs: np.ndarray, ds_k: float, speed_k: float
) -> tuple[float, float, float, float]:
    """A stage's largest redundancy step, largest joint change, rate (1/s per m of path: the
    commanded speed over the stage length) and elastic penalty factor."""
    v_max = np.inf
    if robot.redundancy == "rail":
        # at least one grid step per stage: the QP enforces the true speed afterwards
        v_max = max(robot.rail.velocity * ds_k / max(speed_k, 1e-9), 1.01 * (rs[1] - rs[0]))
    # joint continuity on the held branch: no 2 pi wrap (both ends lie within the limits,
    # so the joint moves the direct way) and no jump between consecutive stage nodes;
    # joint speeds above their limits at the commanded speed cost like the QP's elastic rows
    # (the start should not lead the QP into a slow, singular region)
    jump_lim = max(JUMP_RATE * ds_k, 0.5)
    rate = speed_k / ds_k
    return v_max, jump_lim, rate, opts.w_elastic * ds_k * rate * rate


#: The numpy sweep's work (s of CPU) after which the compiled sweep is used although numba is not
#: imported yet.  assumption: about what numba's import and the cached kernel's load cost
#: (0.4-1 s CPU, measured), the rent-or-buy rule of ``robots.model.COMPILE_AFTER_S``: a short plan
#: (a few strokes, tens of ms of sweep) never imports numba, a long one switches.
COMPILE_AFTER_S = 0.5
#: Estimated numpy sweep cost per (stage, branch, r_from, r_to) element, s.  Measured: 31 stages
#: x 8 branches x 48^2 grid values in 0.016 s CPU, 28 ns (examples/panel.csv, suspended7).
#: assumption: rounded up, so that one large stroke switches at once.
_NUMPY_S_PER_ELEMENT = 3e-8
_numpy_spent_s = 0.0


def _compiled_pays(elements: int) -> bool:
    """Whether the compiled sweep pays for ``elements`` (stage x branch x R^2) of work: numba
    is imported already (by the IK kernels, the simulation), or this sweep plus the numpy
    sweeps done so far in the process reach :data:`COMPILE_AFTER_S`."""
    if "numba" in sys.modules:
        return True
    return _numpy_spent_s + elements * _NUMPY_S_PER_ELEMENT >= COMPILE_AFTER_S


def _compiled_path(
    robot: Robot,
    opts: RedundancyOptions,
    rs: np.ndarray,
    dr: np.ndarray,
    qz: np.ndarray,
    ds: np.ndarray,
    speed: np.ndarray,
    stage: np.ndarray,
) -> tuple[int, np.ndarray] | None:
    """:func:`_shortest_path` with :func:`_transition_cost` by the compiled sweep
    (``speed``: the commanded speed at the stages, m/s)."""
    from planner.redundancy.dp_kernel import forward_sweep

    m = stage.shape[0]
    v_max, jump_lim, scale = np.full(m, np.inf), np.zeros(m), np.zeros(m)
    vthr = np.zeros((m, qz.shape[1]))
    for k in range(1, m):
        v_max[k], jump_lim[k], rate, scale[k] = _stage_scalars(robot, opts, rs, ds[k - 1], speed[k])
        vthr[k] = robot.velocity_limit / rate
    acc, back = forward_sweep(
        qz, stage, np.ascontiguousarray(dr), vthr, v_max, opts.w_rate, ds, scale, jump_lim
    )
    return _backtrack(acc, back)


def _transition_cost(
    robot: Robot,
    opts: RedundancyOptions,
    rs: np.ndarray,
    dr: np.ndarray,
    qz: np.ndarray,
    ds_k: float,
    speed_k: float,
    k: int,
    work: _Work,
) -> np.ndarray:
    """(B, R_from, R_to) costs from stage k - 1 to stage k (a stage length ds_k, speed_k).

    ``qz`` is (m, dof, B, R): one joint at a time over every branch and grid pair, in scratch
    arrays that stay in cache (a (R, R, B, dof) difference tensor per stage does not).  The
    result is one of those scratch arrays (``work.pen``): valid until the next call.
    """
    v_max, jump_lim, rate, scale = _stage_scalars(robot, opts, rs, ds_k, speed_k)
    trans_r = np.where(np.abs(dr) <= v_max, opts.w_rate * dr**2 / ds_k, np.inf)
    nb = qz.shape[2]  # the branches still alive (the first nb blocks of the scratch arrays)
    d, e, pen, big = work.diff[:nb], work.excess[:nb], work.pen[:nb], work.big[:nb]
    big.fill(0.0)
    pen.fill(0.0)
    for j in range(qz.shape[1]):
        np.subtract(qz[k, j][:, None, :], qz[k - 1, j][:, :, None], out=d)
        np.abs(d, out=d)
        np.maximum(big, d, out=big)  # the largest joint change decides a jump
        # (|dq| rate - v)+ = rate (|dq| - v / rate)+: the rate is applied once, below
        np.subtract(d, robot.velocity_limit[j] / rate, out=e)
        np.maximum(e, 0.0, out=e)
        e *= e
        pen += e
    pen *= scale
    pen += trans_r[None]
    np.copyto(pen, np.inf, where=big > jump_lim)  # a jump: forbidden
    return pen


def _shortest_path(stage: np.ndarray, transition) -> tuple[int, np.ndarray] | None:
    """All branches at once over the (m, B, R) node costs: the best branch and its grid index per
    stage, or None when every path costs inf.  ``transition(k, alive)`` gives (b, R_from, R_to)
    for the branches ``alive`` (b,): a branch whose every node costs inf at a stage stays inf
    (the costs are >= 0), so its transitions are not computed (on the 250 mm square half the
    branches die within its first stages; the result is the same)."""
    m, B, R = stage.shape
    acc = stage[0].copy()  # (B, R)
    back = np.zeros((m, B, R), dtype=int)
    for k in range(1, m):
        alive = np.flatnonzero(np.isfinite(acc).any(axis=1))
        if not alive.size:
            break  # every path costs inf already
        tot = transition(k, alive)  # (b, R_from, R_to), the scratch array: added to in place
        tot += acc[alive, :, None]
        back[k, alive] = np.argmin(tot, axis=1)
        acc = np.full((B, R), np.inf)
        acc[alive] = np.take_along_axis(tot, back[k, alive][:, None, :], axis=1)[:, 0]
        acc[alive] += stage[k, alive]
    return _backtrack(acc, back)


def _backtrack(acc: np.ndarray, back: np.ndarray) -> tuple[int, np.ndarray] | None:
    """The best branch and its grid index per stage from the last stage's accumulated costs
    (B, R) and the back pointers (m, B, R); None when every path costs inf."""
    m, B, R = back.shape
    # first minimum in (R, B) order, as over the grid-major table
    j, b = np.unravel_index(int(np.argmin(acc.T)), (R, B))
    if not np.isfinite(acc[b, j]):
        return None
    path = np.empty(m, dtype=int)
    path[-1] = j
    for k in range(m - 1, 0, -1):
        path[k - 1] = back[k, b, path[k]]
    return int(b), path


def _smooth_start(
    robot: Robot, s: np.ndarray, idx: np.ndarray, r_stage: np.ndarray, n: int, m: int
) -> np.ndarray:
    """r at every sample from the stages' grid values, smoothed over ~2 stages."""
    if robot.redundancy == "arm_angle":
        r_stage = np.unwrap(r_stage)
    r = np.interp(s, s[idx], r_stage)
    # smooth the grid's staircase over ~2 stages so the QP starts near its rate limits
    from planner.timing.filters1d import gaussian_filter1d  # scipy.ndimage's, without its import

    sigma = 2.0 * n / max(m - 1, 1)
    lo, hi = robot.redundancy_range
    r_s = gaussian_filter1d(r, sigma)
    if robot.redundancy == "rail":
        r_s = np.clip(r_s, lo, hi)
    return r_s

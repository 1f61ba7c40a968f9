"""Redundancy resolution along a stroke: the QP method and the seed baselines.

The redundancy parameter r is the arm angle psi (rad) of an SRS arm or the rail position q7 (m)
of a rail robot.  Along a stroke of N TCP poses every method returns one IK branch, held through
the stroke, and r_k per sample:

``fixed``
    r held at one value (the robot's home value, e.g. the rail at 0 as in seed 002's comparison,
    or the arm angle with the lowest indicators at the first sample), closed-form IK.
``relay``
    seed 002 Fig. 5: at each sample compare the largest indicator J at r and J+ at r + dr; while
    J > J_th move r at the constant relay speed in the direction that lowers J.
``qp``
    a QP over the samples of the stroke (``solvers.qp``): per-sample rows of the linearised
    indicators (joint limits J1 per joint, J2, J3, J4) in the objective and of the joint position
    limits, joint velocity limits at the commanded speed and the redundancy's own range, speed and
    acceleration as constraints, coupled by the redundancy's rate and acceleration terms.  It is
    re-linearised a few times (sequential QP with a trust region); the start comes from a dynamic
    programme over a coarse grid of r, which also picks the branch.

A stroke that cannot be followed on one branch without a joint jump is reported infeasible at the
first such sample, with the reason.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from robots.indicators import indicators, joint_limit_terms
from robots.model import Robot
from solvers.qp import QPProblem, solve

#: A joint moving faster than this along the path (rad or m per metre of path) between two
#: samples is a jump (a branch flip or a singular passage).  assumption: 50 rad/m is 5 rad/s at a
#: slow 0.1 m/s spray speed, beyond the joint speed of any spray robot.
JUMP_RATE = 50.0
#: Smallest change counted as a jump (rad), so that dense sampling never flags noise.
JUMP_MIN = 0.02
#: Finite-difference step for dq/dr (rad or m); see robots.indicators.REDUNDANCY_FD_STEP.
FD_STEP = 1e-6


@dataclass(frozen=True)
class RedundancyOptions:
    """Options of the redundancy resolution (weights are per metre of path).

    Attributes
    ----------
    method : str
        ``"qp"``, ``"relay"`` or ``"fixed"``.
    solver : str
        QP backend (``solvers.qp.BACKENDS``).
    w_indicator : float
        Weight of sum_i J_i^4 per metre (J_i squared residuals, so large values dominate).
    w_rate : float
        Weight of (dr/ds)^2 per metre.
    w_accel : float
        Weight of (d2r/ds2)^2 per metre.
    iterations : int
        Sequential-QP re-linearisations.
    trust : float
        Trust region on the change of r per iteration (rad or m).
    limit_margin : float
        Distance kept from joint position limits (rad or m).
    grid : int
        Redundancy values of the dynamic programme's grid.
    stages : int
        Largest number of samples used by the dynamic programme.
    knot_spacing : float
        Distance between the QP's redundancy knots along the stroke (m).
    dp_spacing : float
        Smallest distance between the dynamic programme's stages (m).
    clearance_margin, clearance_influence : float
        With a collision scene: every link / gun-body pair closer than the influence distance
        gets a linearised row ``d + dd/dr delta >= margin`` (m).
    fixed_value : float | None
        r of the ``fixed`` method (None: the robot's home value, or the best arm angle).
    relay_probe : float | None
        dq7 of the relay (None: 1 mm for a rail, 0.01 rad for the arm angle). assumption.
    relay_speed : float | None
        Constant speed of the relay (None: the rail's ``relay_speed``, 0.5 rad/s for psi).
    relay_accel : float
        How fast the relay's drive reaches its speed command for the arm angle (rad/s^2).
    w_elastic : float
        Cost of violating a (linearised) limit row: the rows are elastic so that every QP is
        feasible, and a remaining violation names the samples where the limit cannot be met.
    soft_threshold, w_excess : float
        Above ``soft_threshold`` an indicator also costs ``w_excess (J - soft)^2`` per metre,
        so the QP pushes hardest on the largest indicators. assumption: 0.7 (just below the
        seed's thresholds J_th = 0.7..0.8) and 1e4.
    """

    method: str = "qp"
    solver: str = "proxqp"
    w_indicator: float = 1.0  # assumption
    w_rate: float = 1e-2  # assumption
    w_accel: float = 1e-3  # assumption
    iterations: int = 6  # assumption: the SQP settles in a few re-linearisations
    trust: float = 0.5  # rad or m, assumption
    limit_margin: float = 1e-3  # assumption: 1 mrad (1 mm) from a hard limit
    grid: int = 48  # assumption: 7.5 deg steps of the arm angle
    stages: int = 160  # assumption
    knot_spacing: float = 0.02  # m, assumption: the redundancy varies slowly along a stroke
    dp_spacing: float = 0.01  # m, assumption: the coarse start needs no finer stages
    clearance_margin: float = 0.02  # m, assumption: links and gun body keep 20 mm from obstacles
    clearance_influence: float = 0.10  # m, assumption: rows for pairs closer than 100 mm
    fixed_value: float | None = None
    relay_probe: float | None = None
    relay_speed: float | None = None
    relay_accel: float = 2.0  # rad/s^2 for the arm angle; assumption (a rail uses its own limit)
    soft_threshold: float = 0.7  # assumption, see the docstring
    w_elastic: float = 1e3  # assumption, see build_qp
    w_excess: float = 1e4  # assumption, see the docstring


@dataclass
class RedundancyResult:
    """Per-sample outcome of the redundancy resolution of one stroke.

    Attributes
    ----------
    q : np.ndarray
        (N, dof) joint values, continuous along the stroke (NaN rows where infeasible).
    r : np.ndarray | None
        (N,) redundancy values (rad or m); None for a robot without redundancy.
    branch : int
    feasible : bool
    failure : dict | None
        ``{"sample": k, "s": s_k, "reason": text}`` for the first sample that fails.
    indicators : np.ndarray
        (N, 4) J1..J4.
    stats : dict
        ``iterations``, ``qp_time_s``, ``time_s`` and similar.
    """

    q: np.ndarray
    r: np.ndarray | None
    branch: int
    feasible: bool
    failure: dict | None
    indicators: np.ndarray
    stats: dict = field(default_factory=dict)


# ----------------------------------------------------------------------------- helpers
def branch_solutions(
    robot: Robot, T: np.ndarray, r: np.ndarray | None, branch: int, *, limits: bool = True
) -> np.ndarray:
    """Joint values (N, dof) of one branch along poses T (N, 4, 4) at redundancy r (N,)."""
    return robot.ik_branch(T, r, int(branch), limits=limits)


def make_continuous(robot: Robot, q: np.ndarray) -> np.ndarray:
    """Unwrap revolute joints along the samples, then shift by 2 pi to start within limits."""
    q = np.array(q, dtype=float, copy=True)
    good = ~np.isnan(q).any(axis=1)
    if not good.any():
        return q
    rev = robot.revolute
    qg = q[good]
    qg[:, rev] = np.unwrap(qg[:, rev], axis=0)
    centre = 0.5 * (robot.lower + robot.upper)
    shift = np.round((centre - qg[0]) / (2 * np.pi)) * 2 * np.pi
    shift[~rev] = 0.0
    # keep the first sample's representation inside its limits when possible
    first = qg[0] + shift
    for j in np.nonzero(rev)[0]:
        for cand in (first[j], first[j] - 2 * np.pi, first[j] + 2 * np.pi):
            if robot.lower[j] <= cand <= robot.upper[j]:
                shift[j] += cand - first[j]
                break
    qg += shift
    q[good] = qg
    return q


def first_failure(
    robot: Robot, T: np.ndarray, r: np.ndarray | None, branch: int, q: np.ndarray, s: np.ndarray
) -> dict | None:
    """The first sample where the held branch fails, with the reason; None if it never fails."""
    bad = np.isnan(q).any(axis=1)
    outside = ~bad & ~robot.within_limits(q, tol=1e-9)
    dq = np.abs(np.diff(q, axis=0))
    ds = np.maximum(np.diff(s), 1e-12)
    jump = np.zeros(q.shape[0], dtype=bool)
    with np.errstate(invalid="ignore"):
        jump[1:] = ((dq > JUMP_MIN) & (dq / ds[:, None] > JUMP_RATE)).any(axis=1)
    fail = bad | outside | jump
    if not fail.any():
        return None
    k = int(np.argmax(fail))
    rk = None if r is None else float(r[k])
    where = f"sample {k} (s = {s[k] * 1000:.1f} mm)"
    red = "" if rk is None else f" at {robot.redundancy} = {rk:.4g}"
    if bad[k]:
        raw = robot.ik_all(T[k], rk, limits=False)
        if np.isnan(raw).any(axis=-1).all():
            reason = f"out of reach{red}: no IK solution for the pose"
        elif np.isnan(raw[branch]).any():
            reason = f"configuration {branch} does not exist{red} (a branch flip would be needed)"
        else:
            qraw = raw[branch]
            j = int(np.argmax(np.maximum(robot.lower - qraw, qraw - robot.upper)))
            reason = (
                f"joint {robot.joint_names[j]} = {_fmt(robot, j, qraw[j])} outside its "
                f"limits [{_fmt(robot, j, robot.lower[j])}, {_fmt(robot, j, robot.upper[j])}]"
                f"{red}"
            )
    elif outside[k]:
        j = int(np.argmax(np.maximum(robot.lower - q[k], q[k] - robot.upper)))
        reason = (
            f"joint {robot.joint_names[j]} = {_fmt(robot, j, q[k, j])} outside its limits "
            f"[{_fmt(robot, j, robot.lower[j])}, {_fmt(robot, j, robot.upper[j])}]{red}"
        )
    else:
        j = int(np.argmax(dq[k - 1]))
        ind = indicators(robot, q[k - 1])
        reason = (
            f"joint {robot.joint_names[j]} jumps by {_fmt(robot, j, dq[k - 1, j])} between "
            f"two samples{red} (singular position or branch flip: J2 = {float(ind.J2):.2f}, "
            f"J3 = {float(ind.J3):.2f}, J4 = {float(ind.J4):.2f})"
        )
    return {"sample": k, "s": float(s[k]), "reason": f"{where}: {reason}"}


def _fmt(robot: Robot, j: int, value: float) -> str:
    if robot.revolute[j]:
        return f"{np.degrees(value):.1f} deg"
    return f"{value * 1000:.1f} mm"


def _indicator_terms(robot: Robot, q: np.ndarray) -> np.ndarray:
    """Indicator terms per sample: (N, dof + 3) = [J1 term per joint, J2, J3, J4]."""
    ind = indicators(robot, q)
    return np.concatenate(
        [joint_limit_terms(robot, q), ind.J2[:, None], ind.J3[:, None], ind.J4[:, None]], axis=1
    )


def _residuals(robot: Robot, q: np.ndarray, opts: RedundancyOptions) -> np.ndarray:
    """Residuals whose squares sum to the indicator cost: J^2 per term (so sum J^4) and
    sqrt(w_excess) (J - soft)_+ per term."""
    J = _indicator_terms(robot, q)
    return np.concatenate(
        [J**2, np.sqrt(opts.w_excess) * np.maximum(J - opts.soft_threshold, 0.0)], axis=1
    )


def _finish(
    robot: Robot, T: np.ndarray, s: np.ndarray, r: np.ndarray | None, branch: int, stats: dict
) -> RedundancyResult:
    q = make_continuous(robot, branch_solutions(robot, T, r, branch))
    failure = first_failure(robot, T, r, branch, q, s)
    ind = indicators(robot, q).stacked
    return RedundancyResult(
        q=q,
        r=None if r is None else np.asarray(r, float),
        branch=branch,
        feasible=failure is None,
        failure=failure,
        indicators=ind,
        stats=stats,
    )


def _redundancy_grid(robot: Robot, n: int) -> np.ndarray:
    lo, hi = robot.redundancy_range
    if robot.redundancy == "arm_angle":
        return np.linspace(lo, hi, n, endpoint=False)
    return np.linspace(lo, hi, n)


def best_start(robot: Robot, T0: np.ndarray, grid: int = 72) -> tuple[int, float | None]:
    """Branch and redundancy value with the lowest largest indicator at one pose."""
    if robot.redundancy is None:
        q = robot.ik_all(T0, None)
        J = indicators(robot, q).largest
        J = np.where(np.isnan(J), np.inf, J)
        return int(np.argmin(J)), None
    rs = _redundancy_grid(robot, grid)
    q = robot.ik_all(np.broadcast_to(T0, (grid, 4, 4)), rs)  # (grid, B, dof)
    J = indicators(robot, q).largest
    J = np.where(np.isnan(J), np.inf, J)
    k, b = np.unravel_index(np.argmin(J), J.shape)
    return int(b), float(rs[k])


# ----------------------------------------------------------------------------- baselines
def resolve_fixed(
    robot: Robot, T: np.ndarray, s: np.ndarray, opts: RedundancyOptions
) -> RedundancyResult:
    """``fixed``: one redundancy value for the stroke, closed-form IK on every branch.

    The value is the robot's home (the rail at its home, as in seed 002's comparison) or the arm
    angle with the lowest indicators at the first sample.  The branch is the one that follows
    the whole stroke with the lowest largest indicator; when none does, the one that gets
    furthest (its failure is reported).
    """
    t0 = time.perf_counter()
    if hasattr(robot.arm, "pinocchio_model"):
        return _follow_numerically(robot, T, s, t0)
    value = None
    if robot.redundancy is not None:
        value = opts.fixed_value
        if value is None:
            value = robot.rail.home if robot.redundancy == "rail" else best_start(robot, T[0])[1]
    r = None if value is None else np.full(T.shape[0], float(value))
    q_all = robot.ik_all(T, r)  # (N, B, dof)
    best_key, best_branch = None, 0
    for b in range(q_all.shape[1]):
        q = make_continuous(robot, q_all[:, b])
        failure = first_failure(robot, T, r, b, q, s)
        J = indicators(robot, q).largest
        reach = T.shape[0] if failure is None else failure["sample"]
        key = (-reach, float(np.nanmax(J)) if not np.isnan(J).all() else np.inf)
        if best_key is None or key < best_key:
            best_key, best_branch = key, b
    return _finish(robot, T, s, r, best_branch, {"time_s": time.perf_counter() - t0})


def _follow_numerically(robot: Robot, T: np.ndarray, s: np.ndarray, t0: float) -> RedundancyResult:
    """A URDF arm (no closed form): the lowest-indicator solution at the first sample, then damped
    least squares from the previous sample's solution along the stroke (continuous by
    construction; a sample that does not converge ends the stroke as infeasible)."""
    from robots.numik import ik_from

    first = robot.ik_all(T[0], None)
    J = indicators(robot, first).largest
    q = np.full((T.shape[0], robot.dof), np.nan)
    if not np.isfinite(np.where(np.isnan(J), np.inf, J)).any():
        failure = {
            "sample": 0,
            "s": float(s[0]),
            "reason": "sample 0 (s = 0.0 mm): no numerical IK solution within the limits",
        }
        return RedundancyResult(
            q=q,
            r=None,
            branch=0,
            feasible=False,
            failure=failure,
            indicators=np.full((T.shape[0], 4), np.nan),
            stats={"time_s": time.perf_counter() - t0},
        )
    q[0] = first[int(np.nanargmin(np.where(np.isnan(J), np.inf, J)))]
    for k in range(1, T.shape[0]):
        qk, ok = ik_from(robot, T[k], q[k - 1])
        if not ok:
            break
        q[k] = qk
    failure = first_failure(robot, T, None, 0, q, s)
    if failure is not None and np.isnan(q[failure["sample"]]).any():
        failure["reason"] = (
            f"sample {failure['sample']} (s = {s[failure['sample']] * 1000:.1f} mm): "
            "numerical IK did not converge from the previous sample"
        )
    return RedundancyResult(
        q=q,
        r=None,
        branch=0,
        feasible=failure is None,
        failure=failure,
        indicators=indicators(robot, q).stacked,
        stats={"time_s": time.perf_counter() - t0, "method": "numerical"},
    )


def resolve_relay(
    robot: Robot, T: np.ndarray, s: np.ndarray, speed: np.ndarray, opts: RedundancyOptions
) -> RedundancyResult:
    """``relay``: seed 002 Fig. 5 with the thresholds J_th of the robot (Sec. 6.3)."""
    t0 = time.perf_counter()
    if robot.redundancy is None:
        return resolve_fixed(robot, T, s, opts)
    branch, r0 = best_start(robot, T[0])
    is_rail = robot.redundancy == "rail"
    probe = opts.relay_probe if opts.relay_probe is not None else (1e-3 if is_rail else 0.01)
    rate = opts.relay_speed
    if rate is None:
        rate = (
            robot.rail.relay_speed
            if is_rail and robot.rail.relay_speed > 0
            else (0.25 * robot.rail.velocity if is_rail else 0.5)
        )  # assumption for psi: 0.5 rad/s
    lo, hi = robot.redundancy_range
    th = robot.indicator_thresholds
    n = T.shape[0]
    r = np.empty(n)
    r[0] = r0
    dt = np.diff(s) / speed[1:]
    # The relay switches the drive's speed command between -v, 0 and +v; the drive follows it
    # within its acceleration limit (seed 002 measures the actual q7 and solves the IK for it).
    # (and within its jerk limit, so that the references stay twice differentiable)
    # assumption: the drive uses 80 % of the rail's acceleration and 50 % of its jerk limit, the
    # rest is head-room for the stroke's time law (a slower passage raises the rail's jerk in time)
    a_max = 0.8 * robot.rail.acceleration if is_rail else opts.relay_accel
    j_max = 0.5 * robot.rail.jerk if is_rail else 10.0 * opts.relay_accel  # assumption for psi
    rate_now, acc_now = 0.0, 0.0
    for k in range(n - 1):
        # blocks C of Fig. 5: the indicators at r and at r + dr, for the held configuration K
        pair = robot.ik_branch(
            np.broadcast_to(T[k], (2, 4, 4)), np.array([r[k], r[k] + probe]), branch
        )
        ind = indicators(robot, pair).stacked
        J = np.nanmax(ind[0]) if not np.isnan(ind[0]).all() else np.inf
        Jp = np.nanmax(ind[1]) if not np.isnan(ind[1]).all() else np.inf
        active = np.isnan(ind[0]).any() or np.any(ind[0] > th)
        # relay 1 picks the direction, relay 2 switches the drive on while J > J_th
        command = ((-1.0 if Jp > J else 1.0) * rate) if active else 0.0
        # second-order rate limiter: the acceleration heads for the value that closes the speed
        # gap within a_max / j_max seconds, itself changing at most by j_max dt
        tau = a_max / j_max
        acc_goal = np.clip((command - rate_now) / max(tau, dt[k]), -a_max, a_max)
        acc_now += np.clip(acc_goal - acc_now, -j_max * dt[k], j_max * dt[k])
        rate_now += acc_now * dt[k]
        r[k + 1] = r[k] + rate_now * dt[k]
        if is_rail and not lo <= r[k + 1] <= hi:
            r[k + 1] = np.clip(r[k + 1], lo, hi)
            rate_now, acc_now = 0.0, 0.0
    return _finish(
        robot,
        T,
        s,
        r,
        branch,
        {"time_s": time.perf_counter() - t0, "relay_speed": rate, "relay_probe": probe},
    )


# ----------------------------------------------------------------------------- QP method
def _dynamic_programme(
    robot: Robot, T: np.ndarray, s: np.ndarray, speed: np.ndarray, opts: RedundancyOptions
) -> tuple[int, np.ndarray] | None:
    """Coarse global start: a shortest path over stages x redundancy grid, per branch.

    Stage cost: sum of squared indicator residuals times the stage length; transitions: the rate
    term, forbidden when the redundancy would exceed its speed or a joint would jump.
    Returns (branch, r at every sample) or None when no branch is feasible on the grid.
    """
    n = T.shape[0]
    # stages at least dp_spacing apart (and at most opts.stages of them)
    m = int(min(n, opts.stages, max(3, np.ceil((s[-1] - s[0]) / opts.dp_spacing) + 1)))
    idx = np.unique(np.linspace(0, n - 1, m).round().astype(int))
    m = idx.size
    rs = _redundancy_grid(robot, opts.grid)
    R = rs.size
    Tg = np.broadcast_to(T[idx][:, None], (m, R, 4, 4))
    q = robot.ik_all(Tg, np.broadcast_to(rs, (m, R)))  # (m, R, B, dof)
    B = q.shape[2]
    cost = (_residuals(robot, q.reshape(-1, robot.dof), opts) ** 2).sum(axis=1).reshape(m, R, B)
    cost = np.where(np.isnan(cost), np.inf, cost)
    ds = np.diff(s[idx])
    seg = np.concatenate(
        [
            [ds[0] if m > 1 else 1.0],
            0.5 * (ds[1:] + ds[:-1]) if m > 2 else [],
            [ds[-1]] if m > 1 else [],
        ]
    )[:m]
    stage = opts.w_indicator * cost * seg[:, None, None]
    dr = rs[None, :] - rs[:, None]  # (R_from, R_to)
    if robot.redundancy == "arm_angle":
        dr = np.mod(dr + np.pi, 2 * np.pi) - np.pi
    # all branches at once: acc (R, B); per stage the (R_from, R_to, B) transition costs
    acc = stage[0].copy()
    back = np.zeros((m, R, B), dtype=int)
    vlim = robot.velocity_limit
    qz = np.nan_to_num(q, nan=0.0)  # infeasible nodes already cost inf
    for k in range(1, m):
        v_max = np.inf
        if robot.redundancy == "rail":
            # at least one grid step per stage: the QP enforces the true speed afterwards
            v_max = max(
                robot.rail.velocity * ds[k - 1] / max(speed[idx[k]], 1e-9), 1.01 * (rs[1] - rs[0])
            )
        trans_r = np.where(np.abs(dr) <= v_max, opts.w_rate * dr**2 / ds[k - 1], np.inf)
        # joint continuity on the held branch: no 2 pi wrap (both ends lie within the limits,
        # so the joint moves the direct way) and no jump between consecutive stage nodes
        dq = np.abs(qz[k][None, :, :, :] - qz[k - 1][:, None, :, :])  # (R, R, B, dof)
        jump_lim = max(JUMP_RATE * ds[k - 1], 0.5)
        ok = ~(dq > jump_lim).any(axis=-1)
        # joint speeds above their limits at the commanded speed cost like the QP's elastic rows
        # (the start should not lead the QP into a slow, singular region)
        excess = np.maximum(dq * (speed[idx[k]] / ds[k - 1]) - vlim, 0.0)
        pen = opts.w_elastic * ds[k - 1] * np.einsum("ijbd,ijbd->ijb", excess, excess)
        trans = np.where(ok, trans_r[:, :, None] + pen, np.inf)
        tot = acc[:, None, :] + trans  # (R_from, R_to, B)
        back[k] = np.argmin(tot, axis=0)
        acc = np.take_along_axis(tot, back[k][None], axis=0)[0] + stage[k]
    j, b = np.unravel_index(int(np.argmin(acc)), acc.shape)
    best_total, best = acc[j, b], None
    if np.isfinite(best_total):
        path = np.empty(m, dtype=int)
        path[-1] = j
        for k in range(m - 1, 0, -1):
            path[k - 1] = back[k, path[k], b]
        best = (int(b), rs[path])
    if best is None or not np.isfinite(best_total):
        return None
    b, r_stage = best
    if robot.redundancy == "arm_angle":
        r_stage = np.unwrap(r_stage)
    r = np.interp(s, s[idx], r_stage)
    # smooth the grid's staircase over ~2 stages so the QP starts near its rate limits
    from scipy.ndimage import gaussian_filter1d

    sigma = 2.0 * n / max(m - 1, 1)
    lo, hi = robot.redundancy_range
    r_s = gaussian_filter1d(r, sigma, mode="nearest")
    if robot.redundancy == "rail":
        r_s = np.clip(r_s, lo, hi)
    return b, r_s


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

    Parameters
    ----------
    q, Q : np.ndarray
        (N, dof) joint values at r and their derivative dq/dr.
    e, de : np.ndarray
        (N, m) indicator residuals and their derivatives d e / d r.
    r : np.ndarray
        (N,) current redundancy values.
    s, speed : np.ndarray
        (N,) arc length (m) and commanded speed (m/s).
    clearance : planner.collision.DistanceRows | None
        Linearised link / gun-body distances with their slope dd/dr (``dr``), per sample.
    """
    n, dof = q.shape
    ds = np.diff(s)
    w = np.empty(n)  # trapezoid weights of the path integral
    w[0], w[-1] = ds[0] / 2, ds[-1] / 2
    w[1:-1] = 0.5 * (ds[1:] + ds[:-1])
    # objective: sum_k w_k sum_i (e + de delta)^2 + rate + accel terms (in r = r0 + delta)
    h_ind = 2.0 * opts.w_indicator * w * np.sum(de**2, axis=1)
    g_ind = 2.0 * opts.w_indicator * w * np.sum(e * de, axis=1)
    D1 = sp.diags([-1.0 / ds, 1.0 / ds], [0, 1], shape=(n - 1, n))
    W1 = sp.diags(ds)
    P = sp.diags(h_ind) + 2.0 * opts.w_rate * (D1.T @ W1 @ D1)
    g = g_ind + 2.0 * opts.w_rate * (D1.T @ (W1 @ (D1 @ r)))
    if n > 2:
        h2 = 0.5 * (ds[1:] + ds[:-1])
        D2 = sp.diags(
            [
                1.0 / (ds[:-1] * h2),
                -1.0 / (ds[:-1] * h2) - 1.0 / (ds[1:] * h2),
                1.0 / (ds[1:] * h2),
            ],
            [0, 1, 2],
            shape=(n - 2, n),
        )
        W2 = sp.diags(h2)
        P = P + 2.0 * opts.w_accel * (D2.T @ W2 @ D2)
        g = g + 2.0 * opts.w_accel * (D2.T @ (W2 @ (D2 @ r)))
    # a small proximal term keeps P positive definite where no indicator depends on r
    P = P + sp.identity(n) * 1e-9
    # elastic rows cost rho * (slack + slack^2). assumption: rho = 1e3 makes a violation of 1e-3
    # (rad/s, m/s^2, ...) cost as much as the whole indicator objective of a typical stroke
    rho = opts.w_elastic * opts.w_indicator
    P_full = sp.block_diag([P, sp.identity(n) * 2.0 * rho], format="csc")
    g_full = np.concatenate([g, np.full(n, rho)])

    rows, rhs, samples = [], [], []  # each row: its coefficients on delta, bound, sample index

    def add(coef: sp.spmatrix, bound: np.ndarray, sample: np.ndarray) -> None:
        rows.append(coef)
        rhs.append(bound)
        samples.append(sample)

    # joint position limits, only for joints within reach of a limit this iteration
    margin = opts.limit_margin
    band = np.abs(Q) * trust + margin
    near_lo = (q - robot.lower) < band + 1e-9
    near_hi = (robot.upper - q) < band + 1e-9
    for near, sign, bound in (
        (near_hi, 1.0, robot.upper - margin),
        (near_lo, -1.0, -(robot.lower + margin)),
    ):
        k, j = np.nonzero(near)
        if k.size:
            add(
                sp.csr_matrix((sign * Q[k, j], (np.arange(k.size), k)), shape=(k.size, n)),
                bound[j] - sign * q[k, j],
                k,
            )
    # joint velocity at the commanded speed: |dq_j/ds| v <= vmax_j
    vlim = robot.velocity_limit
    dq = np.diff(q, axis=0)
    ratio = speed[1:, None] / ds[:, None]  # converts a joint step to a joint speed
    vel = dq * ratio
    reach = (np.abs(Q[1:]) + np.abs(Q[:-1])) * trust * ratio
    near_v = (np.abs(vel) + reach) > 0.5 * vlim
    k, j = np.nonzero(near_v)
    if k.size:
        for sign in (1.0, -1.0):
            data = np.concatenate([sign * Q[k + 1, j] * ratio[k, 0], -sign * Q[k, j] * ratio[k, 0]])
            cols = np.concatenate([k + 1, k])
            rr = np.tile(np.arange(k.size), 2)
            add(
                sp.csr_matrix((data, (rr, cols)), shape=(k.size, n)),
                vlim[j] - sign * vel[k, j],
                k + 1,
            )
    # the redundancy's own speed and acceleration at the commanded speed (a rail)
    if robot.redundancy == "rail":
        rail = robot.rail
        Dv = D1.multiply(speed[1:, None]).tocsr()
        cur = (D1 @ r) * speed[1:]
        idx1 = np.arange(1, n)
        add(Dv, rail.velocity - cur, idx1)
        add(-Dv, rail.velocity + cur, idx1)
        if n > 2:
            Da = D2.multiply((speed[1:-1] ** 2)[:, None]).tocsr()
            cura = (D2 @ r) * speed[1:-1] ** 2
            idx2 = np.arange(1, n - 1)
            add(Da, rail.acceleration - cura, idx2)
            add(-Da, rail.acceleration + cura, idx2)
    if clearance is not None and clearance.sample.size:
        # d + (dd/dr) delta >= margin  <=>  -(dd/dr) delta <= d - margin
        k = clearance.sample
        add(
            sp.csr_matrix((-clearance.dr, (np.arange(k.size), k)), shape=(k.size, n)),
            clearance.d - opts.clearance_margin,
            k,
        )
    if rows:
        Gd = sp.vstack(rows).tocsr()
        smp = np.concatenate(samples)
        # every row is elastic: one slack per sample, so the QP is feasible from any start and
        # a positive slack at the solution says which samples still violate a limit
        Gs = sp.csr_matrix((-np.ones(smp.size), (np.arange(smp.size), smp)), shape=(smp.size, n))
        rows = [sp.hstack([Gd, Gs])]
        rhs = [np.concatenate(rhs)]
    G = sp.vstack(rows).tocsc() if rows else None
    h = np.concatenate(rhs) if rhs else None
    lb = np.concatenate([np.full(n, -trust), np.zeros(n)])
    ub = np.concatenate([np.full(n, trust), np.full(n, np.inf)])
    if robot.redundancy == "rail":
        lo, hi = robot.redundancy_range
        lb[:n] = np.maximum(lb[:n], lo - r)
        ub[:n] = np.minimum(ub[:n], hi - r)
        lb[:n] = np.minimum(lb[:n], 0.0)
        ub[:n] = np.maximum(ub[:n], 0.0)
    return QPProblem(P=P_full, q=g_full, G=G, h=h, lb=lb, ub=ub)


def _objective(
    robot: Robot, q: np.ndarray, r: np.ndarray, s: np.ndarray, opts: RedundancyOptions
) -> float:
    if np.isnan(q).any():
        return np.inf
    ds = np.diff(s)
    w = np.empty(s.size)
    w[0], w[-1] = ds[0] / 2, ds[-1] / 2
    w[1:-1] = 0.5 * (ds[1:] + ds[:-1])
    f = opts.w_indicator * np.sum(w * (_residuals(robot, q, opts) ** 2).sum(axis=1))
    d1 = np.diff(r) / ds
    f += opts.w_rate * np.sum(ds * d1**2)
    if s.size > 2:
        h2 = 0.5 * (ds[1:] + ds[:-1])
        d2 = np.diff(d1) / h2
        f += opts.w_accel * np.sum(h2 * d2**2)
    return float(f)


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
    start = _dynamic_programme(robot, T, s, speed, opts)
    if start is None:
        res = resolve_relay(robot, T, s, speed, opts)
        res.stats["note"] = "no feasible start on the redundancy grid; relay result reported"
        return res
    branch, r_all = start
    t_dp = time.perf_counter() - t0
    n = s.size
    n_knots = int(np.clip(np.ceil((s[-1] - s[0]) / opts.knot_spacing) + 1, min(n, 8), n))
    kn = np.unique(np.linspace(0, n - 1, n_knots).round().astype(int))
    Tk, sk, vk = T[kn], s[kn], speed[kn]
    r = r_all[kn].copy()
    qp_time, iters = 0.0, 0

    def evaluate(rr):
        qq = make_continuous(robot, branch_solutions(robot, Tk, rr, branch))
        f_ = _objective(robot, qq, rr, sk, opts)
        if scene is not None and np.isfinite(f_):
            # the clearance shortfall below the margin costs like an elastic row
            d, _, _ = scene.distances(qq)
            f_ += (
                opts.w_elastic
                * opts.w_indicator
                * float(np.sum(np.maximum(opts.clearance_margin - d, 0.0) ** 2))
            )
        return qq, f_

    q, f = evaluate(r)
    trust = opts.trust
    if np.isfinite(f):
        for _ in range(opts.iterations):
            iters += 1
            qp_ = make_continuous(robot, branch_solutions(robot, Tk, r + FD_STEP, branch))
            qm = make_continuous(robot, branch_solutions(robot, Tk, r - FD_STEP, branch))
            if np.isnan(qp_).any() or np.isnan(qm).any():
                break
            # the same 2 pi representation as q
            qp_ += np.round((q - qp_) / (2 * np.pi)) * 2 * np.pi * robot.revolute
            qm += np.round((q - qm) / (2 * np.pi)) * 2 * np.pi * robot.revolute
            Q = (qp_ - qm) / (2 * FD_STEP)
            e = _residuals(robot, q, opts)
            de = (_residuals(robot, qp_, opts) - _residuals(robot, qm, opts)) / (2 * FD_STEP)
            rows = None
            if scene is not None:
                rows = scene.distance_rows(
                    q, opts.clearance_influence, opts.clearance_margin, dq_dr=Q
                )
            problem = build_qp(robot, q, Q, e, de, r, sk, vk, opts, trust, clearance=rows)
            sol = solve(problem, opts.solver)
            qp_time += sol.solve_time
            if not sol.found:
                trust *= 0.5
                if trust < 1e-6:
                    break
                continue
            delta = sol.x[: sk.size]
            accepted = False
            for _ls in range(6):
                q_new, f_new = evaluate(r + delta)
                if f_new <= f:
                    accepted = True
                    break
                delta = 0.5 * delta
            if not accepted:
                trust *= 0.5
                if trust < 1e-6:
                    break
                continue
            step = float(np.max(np.abs(delta)))
            r, q, f = r + delta, q_new, f_new
            if step < 1e-7:
                break
    if kn.size < n:
        from scipy.interpolate import CubicSpline

        r_all = CubicSpline(sk, r)(s)
        if robot.redundancy == "rail":
            r_all = np.clip(r_all, *robot.redundancy_range)
    else:
        r_all = r
    stats = {
        "time_s": time.perf_counter() - t0,
        "dp_time_s": t_dp,
        "qp_time_s": qp_time,
        "iterations": iters,
        "knots": int(kn.size),
        "objective": f,
        "solver": opts.solver,
    }
    return _finish(robot, T, s, r_all, branch, stats)


def resolve(
    robot: Robot,
    T: np.ndarray,
    s: np.ndarray,
    speed: np.ndarray,
    opts: RedundancyOptions,
    scene=None,
) -> RedundancyResult:
    """Dispatch on ``opts.method`` (``qp``, ``relay``, ``fixed``).

    ``scene`` (a ``planner.collision.Scene``) adds clearance rows to the QP method; the
    baselines ignore it (the pipeline validates every method's result against the scene).
    """
    if opts.method == "qp":
        return resolve_qp(robot, T, s, speed, opts, scene)
    if opts.method == "relay":
        return resolve_relay(robot, T, s, speed, opts)
    if opts.method == "fixed":
        return resolve_fixed(robot, T, s, opts)
    from robots.errors import InputError

    raise InputError(
        f"unknown redundancy method {opts.method!r}; expected qp, relay or fixed",
        where="redundancy",
    )

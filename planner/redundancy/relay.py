"""The ``relay`` baseline: seed 002 Fig. 5 with the thresholds J_th of the robot (Sec. 6.3).

In: TCP poses, arc length and commanded speed of one stroke.  Out: ``RedundancyResult``.  At each
sample the largest indicator J at r is compared with J+ at r + dr; while any indicator exceeds
its threshold the redundancy's drive moves at the relay speed in the direction that lowers J.
"""

from __future__ import annotations

import time

import numpy as np

from planner.redundancy.common import best_start, finish
from planner.redundancy.fixed import resolve_fixed
from planner.redundancy.options import RedundancyOptions, RedundancyResult
from robots.indicators import indicators
from robots.model import Robot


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
    rate = _relay_speed(robot, opts)
    lo, hi = robot.redundancy_range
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
    drive = _Drive(a_max, j_max, dt, lo, hi, is_rail)
    k, assumed = 0, 0.0
    while k < n - 1:
        # speculate: the next samples' r as if the command stayed as it was, their commands in
        # one batch; every command up to the first that differs is the sequential one (its r
        # follows from the commands before it only), so the result is the sequential loop's
        size = min(_WINDOW, n - 1 - k)
        r_ahead = drive.ahead(r[k], k, assumed, size)
        commands = _relay_commands(robot, T[k : k + size], r_ahead, probe, branch, rate)
        differs = np.nonzero(commands != assumed)[0]
        last = int(differs[0]) if differs.size else size - 1
        for i in range(last + 1):
            r[k + i + 1] = drive.step(r[k + i], k + i, float(commands[i]))
        k += last + 1
        assumed = float(commands[last])
    return finish(
        robot,
        T,
        s,
        r,
        branch,
        {"time_s": time.perf_counter() - t0, "relay_speed": rate, "relay_probe": probe},
    )


def _relay_speed(robot: Robot, opts: RedundancyOptions) -> float:
    """The relay's constant speed: the option, else the rail's ``relay_speed`` (a quarter of its
    velocity limit when it has none), 0.5 rad/s for the arm angle."""
    is_rail = robot.redundancy == "rail"
    rate = opts.relay_speed
    if rate is None:
        rate = (
            robot.rail.relay_speed
            if is_rail and robot.rail.relay_speed > 0
            else (0.25 * robot.rail.velocity if is_rail else 0.5)
        )  # assumption for psi: 0.5 rad/s
    return rate


#: Samples whose commands are evaluated in one batch.  assumption: the commands switch rarely
#: (a few times per stroke), so most of a window is kept; 32 keeps a wasted window cheap.
_WINDOW = 32


class _Drive:
    """The redundancy's drive: a second-order rate limiter of the relay's speed command (its
    acceleration heads for the value that closes the speed gap within a_max / j_max seconds,
    itself changing at most by j_max dt), stopped at the rail's ends."""

    def __init__(
        self, a_max: float, j_max: float, dt: np.ndarray, lo: float, hi: float, is_rail: bool
    ) -> None:
        self.a_max, self.j_max, self.dt = a_max, j_max, dt
        self.lo, self.hi, self.is_rail = lo, hi, is_rail
        self.rate_now, self.acc_now = 0.0, 0.0

    def _advance(self, rk: float, k: int, command: float, state: tuple) -> tuple:
        """(r at k + 1, rate, acceleration) from r at k under ``command`` from ``state``."""
        rate_now, acc_now = state
        a_max, j_max, dt = self.a_max, self.j_max, self.dt
        tau = a_max / j_max
        acc_goal = np.clip((command - rate_now) / max(tau, dt[k]), -a_max, a_max)
        acc_now += np.clip(acc_goal - acc_now, -j_max * dt[k], j_max * dt[k])
        rate_now += acc_now * dt[k]
        r_next = rk + rate_now * dt[k]
        if self.is_rail and not self.lo <= r_next <= self.hi:
            r_next = np.clip(r_next, self.lo, self.hi)
            rate_now, acc_now = 0.0, 0.0
        return r_next, rate_now, acc_now

    def step(self, rk: float, k: int, command: float) -> float:
        """r at sample k + 1 from r at k under ``command`` (the drive's state advances)."""
        r_next, self.rate_now, self.acc_now = self._advance(
            rk, k, command, (self.rate_now, self.acc_now)
        )
        return r_next

    def ahead(self, rk: float, k: int, command: float, size: int) -> np.ndarray:
        """r at samples k .. k + size - 1 if ``command`` held (the drive's state unchanged)."""
        out = np.empty(size)
        out[0] = rk
        state = (self.rate_now, self.acc_now)
        for i in range(size - 1):
            out[i + 1], *rest = self._advance(out[i], k + i, command, state)
            state = tuple(rest)
        return out


def _relay_commands(
    robot: Robot, T: np.ndarray, r: np.ndarray, probe: float, branch: int, rate: float
) -> np.ndarray:
    """:func:`_relay_command` at several samples at once: poses T (K, 4, 4), r (K,)."""
    K = T.shape[0]
    poses = np.repeat(T, 2, axis=0)  # (r, r + dr) per sample, as the pair of _relay_command
    rr = np.empty(2 * K)
    rr[0::2], rr[1::2] = r, r + probe
    ind = indicators(robot, robot.ik_branch(poses, rr, branch)).stacked.reshape(K, 2, -1)
    here, there = ind[:, 0], ind[:, 1]
    nan_here, nan_there = np.isnan(here), np.isnan(there)
    with np.errstate(invalid="ignore"):
        J = np.where(nan_here.all(axis=1), np.inf, np.fmax.reduce(here, axis=1))
        Jp = np.where(nan_there.all(axis=1), np.inf, np.fmax.reduce(there, axis=1))
    active = nan_here.any(axis=1) | np.any(here > robot.indicator_thresholds, axis=1)
    return np.where(active, np.where(Jp > J, -1.0, 1.0) * rate, 0.0)


def _relay_command(
    robot: Robot, Tk: np.ndarray, rk: float, probe: float, branch: int, rate: float
) -> float:
    """The drive's speed command at one sample: -rate, 0 or +rate (relays 1 and 2 of Fig. 5)."""
    # blocks C of Fig. 5: the indicators at r and at r + dr, for the held configuration K
    pair = robot.ik_branch(np.broadcast_to(Tk, (2, 4, 4)), np.array([rk, rk + probe]), branch)
    ind = indicators(robot, pair).stacked
    J = np.nanmax(ind[0]) if not np.isnan(ind[0]).all() else np.inf
    Jp = np.nanmax(ind[1]) if not np.isnan(ind[1]).all() else np.inf
    active = np.isnan(ind[0]).any() or np.any(ind[0] > robot.indicator_thresholds)
    # relay 1 picks the direction, relay 2 switches the drive on while J > J_th
    return ((-1.0 if Jp > J else 1.0) * rate) if active else 0.0

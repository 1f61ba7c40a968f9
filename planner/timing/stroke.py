"""Time parameterisation: TOPP-RA along strokes, Ruckig between strokes.

A stroke is a joint path ``q(s)`` sampled along the TCP arc length ``s`` (m).  Spray film
thickness depends on the TCP speed, so a stroke is timed at the commanded constant speed
``v`` wherever the joint limits allow it and as fast as they allow elsewhere
(:func:`time_stroke`).  Moves between strokes are time-optimal jerk-limited Ruckig
trajectories that start and end on the strokes' joint states (:func:`connect`).  Both kinds
of segment are laid end to end and sampled at the controller rate by :func:`concatenate`.

Design of :func:`time_stroke`
-----------------------------
* Path.  With the planner's exact ``q_s = dq/ds`` and ``q_ss = d2q/ds2`` the joint path between
  samples is the C2 quintic Hermite interpolant of ``(q, q_s, q_ss)``; without them a
  not-a-knot cubic spline of ``q`` (what ``toppra.SplineInterpolator`` uses).
* Constraints.  All constraints are evaluated here, vectorised, on the TOPP-RA grid and handed
  to toppra as one canonical linear constraint per kind (:class:`_GridConstraint`):

  - speed cap ``ds/dt <= v`` and joint velocity ``|q_s_j| sd <= vmax_j`` together as the bound
    ``0 <= x <= min(v^2, min_j (vmax_j / |q_s_j|)^2)`` on ``x = sd^2`` (the speed cap is a
    pure bound on ``x``, so no virtual coordinate is needed);
  - joint acceleration ``|q_s u + q_ss x| <= amax`` with ``u = sdd``;
  - optional joint torque ``|a u + b x + c| <= tau_max`` with ``c = ID(q, 0, 0)``,
    ``a = ID(q, 0, q_s) - c``, ``b = ID(q, q_s, q_ss) - c`` (exact for rigid-body dynamics,
    whose torque is linear in qdd and quadratic in qd; a viscous friction term linear in qd is
    folded into ``b`` as if it were quadratic, so leave friction out of ``ID`` or accept that).

  Acceleration and torque use toppra's first-order interpolation discretisation: each grid
  interval's constant ``u`` must satisfy them at both ends of the interval.
* Solver.  toppra's ``TOPPRA`` (Seidel 2-D LP wrapper) computes the controllable sets (backward
  pass).  The forward pass is done here with the same wrapper: toppra's own forward pass
  lowers every ``x`` by 0.01 % to absorb rounding, which would make a constant-speed stroke
  0.005 % slow everywhere; here ``x`` is only lowered (by 1e-9 relative, growing) when a stage
  LP fails numerically.
* Output.  ``u`` is constant on each grid interval (so ``x`` is linear in ``s`` there), which is
  exactly the discretised model: ``s(t)`` is piecewise quadratic, ``sd(t)`` piecewise linear and
  ``sdd(t)`` piecewise constant.  Nothing is re-fitted, so what toppra checked is what is
  executed at the grid points.
* Grid.  Default: the samples (thinned to at most ``_GRID_MAX_INITIAL`` intervals, subdivided
  to at least ``_GRID_MIN`` intervals); after each solve the constraints are checked at 1/4,
  1/2 and 3/4 of every interval, intervals that overshoot a limit by more than ``_GRID_TOL``
  are halved and the problem is solved again (at most ``_GRID_MAX_ROUNDS`` times).  The cost is
  about 12 us per grid point per solve.  An explicit ``gridpoints`` is used as given.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from planner.timing.checks import FloatArray, _float_array, _frozen, _positive_limits, _scalar
from planner.timing.constraints import InverseDynamics, _binding, _Limits, _utilisation
from planner.timing.grid_solve import _Solution, _solve_refined
from planner.timing.joint_path import _JointPath
from planner.timing.stroke_timing import SLOW_RATIO, SlowSection, StrokeTiming
from robots.errors import InfeasibleError, InputError


def _checked_samples(
    s: ArrayLike, q: ArrayLike, q_s: ArrayLike | None, q_ss: ArrayLike | None
) -> tuple[FloatArray, FloatArray, FloatArray | None, FloatArray | None]:
    """The stroke's samples as arrays: s (N,), q (N, dof), q_s and q_ss (N, dof) or None."""
    s_arr = _float_array(s, "s", (None,))
    n = len(s_arr)
    if n < 2:
        raise InputError(f"expected at least 2 samples, found {n}", where="s")
    if np.any(np.diff(s_arr) <= 0.0):
        i = int(np.argmax(np.diff(s_arr) <= 0.0))
        raise InputError(
            f"expected strictly increasing arc length, found s[{i}] = "
            f"{s_arr[i]} >= s[{i + 1}] = {s_arr[i + 1]}",
            where="s",
        )
    q_arr = _float_array(q, "q", (n, None))
    dof = q_arr.shape[1]
    if dof < 1:
        raise InputError(f"expected shape ({n}, dof) with dof >= 1, found {q_arr.shape}", where="q")
    if (q_s is None) != (q_ss is None):
        raise InputError(
            "expected q_s and q_ss both given or both omitted, found only "
            f"{'q_s' if q_ss is None else 'q_ss'}",
            where="q_s/q_ss",
        )
    qs_arr = None if q_s is None else _float_array(q_s, "q_s", (n, dof))
    qss_arr = None if q_ss is None else _float_array(q_ss, "q_ss", (n, dof))
    return s_arr, q_arr, qs_arr, qss_arr


def _checked_end_speeds(
    start_speed: float | None, end_speed: float | None, v: float
) -> tuple[float | None, float | None]:
    """Start and end path speeds (m/s) in [0, v], None where open."""
    bounds: list[float | None] = []
    for name, val in (("start_speed", start_speed), ("end_speed", end_speed)):
        if val is None:
            bounds.append(None)
            continue
        x = _scalar(val, name, strict=False)
        if x > v:
            raise InputError(f"expected a speed in [0, speed = {v}] m/s, found {x}", where=name)
        bounds.append(x)
    return bounds[0], bounds[1]


def _checked_torque(
    torque: tuple[InverseDynamics, ArrayLike] | None, dof: int
) -> tuple[FloatArray | None, InverseDynamics | None]:
    """The torque limit (dof,) N·m and the inverse dynamics, or (None, None)."""
    if torque is None:
        return None, None
    if not (isinstance(torque, tuple) and len(torque) == 2 and callable(torque[0])):
        raise InputError(
            "expected (inverse_dynamics callable, torque_limit array), found "
            f"{type(torque).__name__}",
            where="torque",
        )
    return _positive_limits(torque[1], "torque[1]", dof), torque[0]


def _timing_from_solution(sol: _Solution, lim: _Limits) -> StrokeTiming:
    """The time law of a solution: the grid times from the mean speed of every interval."""
    grid = sol.grid
    sd = np.sqrt(sol.x)
    tot = sd[:-1] + sd[1:]
    if np.any(tot <= 0.0):
        i = int(np.argmax(tot <= 0.0))
        raise InfeasibleError(
            f"stroke timing: the path speed is zero on [{grid[i]:.6g}, "
            f"{grid[i + 1]:.6g}] m (the stroke would stop there)"
        )
    dt = 2.0 * np.diff(grid) / tot  # constant u on an interval: its mean speed is the average
    t_grid = np.concatenate(([0.0], np.cumsum(dt)))
    v = lim.speed
    return StrokeTiming(
        duration=float(t_grid[-1]),
        speed=v,
        start_speed=float(sd[0]),
        end_speed=float(sd[-1]),
        min_speed_ratio=float(sd.min() / v),
        slow_sections=_slow_sections(sol, lim),
        grid_s=_frozen(sol.grid),
        grid_sd=_frozen(sd),
        grid_t=_frozen(t_grid),
        grid_sdd=_frozen(sol.u),
    )


def _slow_sections(sol: _Solution, lim: _Limits) -> tuple[SlowSection, ...]:
    """Runs of grid points with sd < SLOW_RATIO v, each named by the limit active at its minimum."""
    sd = np.sqrt(sol.x)
    slow = sd < SLOW_RATIO * lim.speed
    if not np.any(slow):
        return ()
    u_prev = np.concatenate((sol.u[:1], sol.u))
    u_next = np.concatenate((sol.u, sol.u[-1:]))
    util = _utilisation(sol.co, sol.x, u_prev, u_next, lim)
    edges = np.diff(np.concatenate(([0], slow.astype(np.int8), [0])))
    starts, ends = np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0] - 1
    x_thr = (SLOW_RATIO * lim.speed) ** 2
    out = []
    for a, b in zip(starts, ends):
        # crossing of 0.99 v inside the neighbouring interval (x is linear in s there)
        s_a = sol.grid[a] if a == 0 else _crossing(sol, a - 1, x_thr)
        s_b = sol.grid[b] if b == len(sd) - 1 else _crossing(sol, b, x_thr)
        i_min = a + int(np.argmin(sd[a : b + 1]))
        j, kind, _ = _binding(util, i_min)
        out.append(SlowSection(float(s_a), float(s_b), float(sd[i_min] / lim.speed), j, kind))
    return tuple(out)


def _crossing(sol: _Solution, k: int, x_thr: float) -> float:
    """Arc length in grid interval k where x crosses x_thr."""
    x0, x1 = sol.x[k], sol.x[k + 1]
    frac = 0.5 if x1 == x0 else float(np.clip((x_thr - x0) / (x1 - x0), 0.0, 1.0))
    return float(sol.grid[k] + frac * (sol.grid[k + 1] - sol.grid[k]))


def time_stroke(
    s: ArrayLike,
    q: ArrayLike,
    speed: float,
    velocity_limit: ArrayLike,
    acceleration_limit: ArrayLike,
    *,
    q_s: ArrayLike | None = None,
    q_ss: ArrayLike | None = None,
    start_speed: float | None = None,
    end_speed: float | None = None,
    torque: tuple[InverseDynamics, ArrayLike] | None = None,
    gridpoints: int | ArrayLike | None = None,
) -> StrokeTiming:
    """Time a stroke at constant TCP speed where the joint limits allow it (TOPP-RA).

    Parameters
    ----------
    s
        (N,) strictly increasing arc length of the samples (m), N >= 2.
    q
        (N, dof) joint positions at the samples (rad or m).
    speed
        Commanded TCP speed v (m/s), > 0: the cap on ds/dt.
    velocity_limit, acceleration_limit
        (dof,) symmetric joint limits (rad/s, rad/s^2), > 0.
    q_s, q_ss
        (N, dof) exact dq/ds (rad/m) and d2q/ds2 (rad/m^2) at the samples (both or neither).
        Given, the path between samples is their quintic Hermite interpolant; otherwise a
        cubic spline of ``q``.
    start_speed, end_speed
        Path speed at the first / last sample (m/s) in [0, speed].  Default: ``speed`` (flying
        start / end), or the largest feasible speed there if ``speed`` is not feasible.
    torque
        Optional ``(inverse_dynamics, torque_limit)``: ``inverse_dynamics(q, qd, qdd) -> tau``
        (N·m), called batched with (M, dof) arrays if it returns (M, dof), else once per grid
        point; ``torque_limit`` (dof,) symmetric, > 0.
    gridpoints
        TOPP-RA grid: an int (that many points, uniform in s) or an increasing array from
        ``s[0]`` to ``s[-1]``, used as given.  Default: the samples, checked inside every interval
        and refined where a limit is overshot by more than 0.01 % (see the module notes).

    Returns
    -------
    StrokeTiming

    Raises
    ------
    InputError
        Non-finite, mis-shaped or out-of-range arguments.
    InfeasibleError
        No admissible time law (e.g. a requested boundary speed above what the limits allow,
        or torque limits below the static load); the message gives s and the joint.
    """
    s_arr, q_arr, qs_arr, qss_arr = _checked_samples(s, q, q_s, q_ss)
    dof = q_arr.shape[1]
    v = _scalar(speed, "speed")
    vlim = _positive_limits(velocity_limit, "velocity_limit", dof)
    alim = _positive_limits(acceleration_limit, "acceleration_limit", dof)
    bounds = _checked_end_speeds(start_speed, end_speed, v)
    tlim, inv_dyn = _checked_torque(torque, dof)
    lim = _Limits(v, vlim, alim, tlim, inv_dyn)

    path = _JointPath(s_arr, q_arr, qs_arr, qss_arr)
    exact = None if qs_arr is None or qss_arr is None else (qs_arr, qss_arr)
    sol = _solve_refined(path, s_arr, exact, lim, bounds, gridpoints)
    return _timing_from_solution(sol, lim)

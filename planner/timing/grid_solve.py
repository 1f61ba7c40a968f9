"""TOPP-RA on a grid: toppra's controllable sets (backward pass), the forward pass here (each on
toppra's Seidel wrapper, or its compiled copy :mod:`planner.timing.seidel_kernel`).

In: the joint path, its constraint coefficients on a grid and the limits.  Out: the squared path
speed ``x = sd^2`` at the grid points and the constant path acceleration ``u`` on each interval,
on a grid refined until the limits hold inside every interval (see :mod:`planner.timing.stroke`).
"""

from __future__ import annotations

import sys
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from planner.timing.checks import FloatArray, _float_array
from planner.timing.constraints import (
    _binding,
    _Coefficients,
    _coefficients,
    _GridConstraint,
    _Limits,
    _utilisation,
    _x_bound,
)
from planner.timing.joint_path import _JointPath
from robots.errors import InfeasibleError, InputError

# assumption: toppra's default minimum number of grid intervals (gridpt_min_nb_points = 100).
_GRID_MIN = 100
# assumption: at most 1000 initial grid intervals; a 1 m stroke then has a 1 mm grid, and the
# interior check below refines where that is not fine enough.
_GRID_MAX_INITIAL = 1000
# assumption: a limit may be exceeded by at most 0.01 % between grid points (interior check).
_GRID_TOL = 1e-4
# assumption: the interior check looks at these fractions of every grid interval (the overshoot
# of a product of smooth functions need not peak at the midpoint).
_CHECK_FRACTIONS = (0.25, 0.5, 0.75)
# assumption: at most 8 rounds of the interior check (splitting flagged intervals each round).
_GRID_MAX_ROUNDS = 8
# assumption: a flagged interval is split into ceil(sqrt(excess / _GRID_TOL)) parts (the
# overshoot of a smooth limit between grid points falls with the square of the interval),
# at least 2 and at most 8: on the sharp rectangle halving took 5 rounds of the whole solve
# (1001 -> 1017 points), one split of up to 8 parts two.
_GRID_MAX_SPLIT = 8
# assumption: relative slack when comparing squared speeds with the controllable sets.
_X_RTOL = 1e-9
# assumption: absolute slack on squared speeds, (m/s)^2: a rest start (x = 0) is accepted when
# the controllable set starts above it by round-off only (1e-14 = (1e-7 m/s)^2).
_X_ATOL = 1e-14
# assumption: stage LPs that fail numerically are retried with x lowered by 1e-9 .. 1e-3.
_FORWARD_SHRINK = (1e-9, 1e-7, 1e-5, 1e-3)
#: The stage LPs compiled (:mod:`planner.timing.seidel_kernel`, bit for bit toppra's): None once
#: numba is imported anyway (the compiled IK and the dynamic programme load it when they pay;
#: a short plan never imports it for this), True always, False never (toppra's wrapper).
COMPILED: bool | None = None


def _initial_grid(s: FloatArray, gridpoints: int | ArrayLike | None) -> tuple[FloatArray, bool]:
    """Grid for TOPP-RA and whether it may be refined (only the default grid is)."""
    if gridpoints is None:
        n = len(s) - 1
        idx = np.unique(np.round(np.linspace(0, n, min(n, _GRID_MAX_INITIAL) + 1)).astype(int))
        grid = s[idx]
        if len(grid) - 1 < _GRID_MIN:
            # subdivide every interval evenly so that there are at least _GRID_MIN intervals
            m = -(-_GRID_MIN // (len(grid) - 1))
            frac = np.arange(m) / m
            grid = np.concatenate(
                ((grid[:-1, None] + np.diff(grid)[:, None] * frac).ravel(), grid[-1:])
            )
        return grid, True
    if np.ndim(gridpoints) == 0:
        try:
            m = int(gridpoints)  # type: ignore[arg-type]
        except (TypeError, ValueError):
            raise InputError(
                f"expected an int >= 2 or an array, found {gridpoints!r}", where="gridpoints"
            ) from None
        if m != gridpoints or m < 2:
            raise InputError(
                f"expected an int >= 2 or an array, found {gridpoints!r}", where="gridpoints"
            )
        return np.linspace(s[0], s[-1], m), False
    grid = _float_array(gridpoints, "gridpoints", (None,))
    if len(grid) < 2 or np.any(np.diff(grid) <= 0.0):
        raise InputError("expected at least 2 strictly increasing values", where="gridpoints")
    tol = 1e-12 * max(1.0, abs(s[0]), abs(s[-1]))  # assumption: rounding of the end points
    if abs(grid[0] - s[0]) > tol or abs(grid[-1] - s[-1]) > tol:
        raise InputError(
            f"expected the first and last values to be s[0] = {s[0]} and "
            f"s[-1] = {s[-1]}, found {grid[0]} and {grid[-1]}",
            where="gridpoints",
        )
    grid = grid.copy()
    grid[0], grid[-1] = s[0], s[-1]
    return grid, False


class _Solution(NamedTuple):
    grid: FloatArray
    x: FloatArray
    u: FloatArray
    co: _Coefficients


def _grid_constraints(grid: FloatArray, co: _Coefficients, lim: _Limits) -> list[_GridConstraint]:
    """The speed / velocity bound, the acceleration and (optionally) the torque constraint."""
    xmax = _x_bound(co, lim)
    xbound = np.column_stack((np.zeros_like(xmax), xmax))
    zeros = np.zeros_like(co.q_s)
    constraints: list[_GridConstraint] = [
        _GridConstraint(grid, xbound=xbound),
        _GridConstraint(grid, co.q_s, co.q_ss, zeros, lim.acceleration),
    ]
    if co.tau_a is not None and lim.torque is not None:
        constraints.append(_GridConstraint(grid, co.tau_a, co.tau_b, co.tau_c, lim.torque))
    return constraints


def _most_used(
    grid: FloatArray, co: _Coefficients, lim: _Limits, i: int, x: float, u: float
) -> tuple[int, str, float]:
    """(joint, kind, utilisation) of the most used limit at grid point ``i`` in state (x, u)."""
    rows = slice(i, i + 1)
    sub = _Coefficients(
        grid[rows],
        co.q_s[rows],
        co.q_ss[rows],
        None if co.tau_a is None else co.tau_a[rows],
        None if co.tau_b is None else co.tau_b[rows],
        None if co.tau_c is None else co.tau_c[rows],
    )
    return _binding(_utilisation(sub, np.array([x]), np.array([u]), np.array([u]), lim), 0)


def _failure(
    grid: FloatArray, co: _Coefficients, lim: _Limits, i: int, x: float, u: float, what: str
) -> InfeasibleError:
    """The error for a failed stage ``i``: where, and the most used limit there."""
    j, kind, r = _most_used(grid, co, lim, i, x, u)
    return InfeasibleError(
        f"stroke timing: {what} at s = {grid[i]:.6g} m; most used limit "
        f"there: joint {j} {kind} ({100 * r:.1f} % of its limit)"
    )


def _end_set(
    sw: Any, grid: FloatArray, co: _Coefficients, lim: _Limits, end_speed: float | None
) -> tuple[float, float]:
    """Bounds (m^2/s^2) on x at the last grid point: free (open end) or the given end speed."""
    n = len(grid) - 1
    # the largest x that stage n admits on its own (the backward pass starts from a given set)
    top = sw.solve_stagewise_optim(n, None, np.array([0.0, -1.0]), np.nan, np.nan, np.nan, np.nan)
    if np.isnan(top[1]):
        raise _failure(grid, co, lim, n, 0.0, 0.0, "no feasible path speed")
    x_end_max = float(top[1])
    if end_speed is None:
        return 0.0, min(lim.speed**2, x_end_max)
    x_e = end_speed**2
    if x_e > x_end_max * (1 + _X_RTOL):
        raise _failure(
            grid,
            co,
            lim,
            n,
            x_e,
            float(top[0]),
            f"end_speed = {end_speed:.6g} m/s is above the largest feasible "
            f"{np.sqrt(x_end_max):.6g} m/s",
        )
    return min(x_e, x_end_max), min(x_e, x_end_max)


def _compiled_stages(constraints: list, path: _JointPath, grid: FloatArray) -> Any:
    """The compiled stage LPs of ``constraints`` on ``grid`` (:mod:`planner.timing.seidel_kernel`,
    bit for bit toppra's), or None where :data:`COMPILED` (None: numba already imported) says no
    or the constraints are not the kind it reproduces.  Built from the constraints' parameters as
    toppra's wrapper computes them, without building toppra's problem (its wrapper would fill the
    same arrays once more)."""
    use = ("numba" in sys.modules) if COMPILED is None else COMPILED
    if not use:
        return None
    from planner.timing.seidel_kernel import CompiledStages, compiled_passes_apply

    if not compiled_passes_apply(constraints) or not np.all(np.diff(grid) > 0):
        return None  # toppra's wrapper then asserts an increasing grid itself
    grid = np.asarray(grid, float)
    return CompiledStages([c.compute_constraint_params(path, grid) for c in constraints], grid)


def _backward_pass(sw: Any, n: int, sd_min: float, sd_max: float) -> FloatArray:
    """toppra's ``compute_controllable_sets`` (toppra 0.6, ``ReachabilityAlgorithm``) without its
    per-stage Python overhead: the same two stage LPs per grid point, with the same arguments, in
    the same order, so the same sets (``tests/test_timing_speed.py`` checks equality); stops at
    the first stage whose set is empty (NaN), as toppra does.  (n + 1, 2) bounds on x (m^2/s^2).
    ``sw`` may be the compiled stages (:func:`_compiled_stages`): the same pass in one call."""
    if hasattr(sw, "backward"):
        return sw.backward(n, sd_min, sd_max)
    k_sets = np.zeros((n + 1, 2))
    k_sets[n] = [sd_min**2, sd_max**2]
    g_upper = np.zeros(sw.get_no_vars())
    g_upper[0] = 1e-9  # toppra's tie-break towards a small u
    g_upper[1] = -1.0
    g_lower = -g_upper
    solve = sw.solve_stagewise_optim
    nan = np.nan
    sw.setup_solver()
    for i in range(n - 1, -1, -1):
        lo, hi = k_sets[i + 1]
        x_hi = solve(i, None, g_upper, nan, nan, lo, hi)[1]
        x_lo = solve(i, None, g_lower, nan, nan, lo, hi)[1]
        k_sets[i, 0] = x_lo if not x_lo < 0 else 0.0
        k_sets[i, 1] = x_hi
        if np.isnan(x_lo) or np.isnan(x_hi):
            return k_sets
    sw.close_solver()
    return k_sets


def _controllable_sets(
    sw: Any,
    end: tuple[float, float],
    grid: FloatArray,
    co: _Coefficients,
    lim: _Limits,
) -> FloatArray:
    """toppra's backward pass on the stage LPs ``sw``: the controllable set [lo, hi] of x at
    every grid point (M+1, 2)."""
    end_lo, end_hi = end
    k_sets = _backward_pass(sw, len(grid) - 1, np.sqrt(end_lo), np.sqrt(end_hi))
    if np.isnan(k_sets).any():
        # the backward pass stops at the first stage (from the end) with an empty set
        i = int(np.max(np.nonzero(np.isnan(k_sets).any(axis=1))[0]))
        at_rest = _most_used(grid, co, lim, i, 0.0, 0.0)[2] > 1.0
        raise _failure(
            grid,
            co,
            lim,
            i,
            0.0,
            0.0,
            "no admissible path speed: a limit is exceeded even at rest"
            if at_rest
            else "no controllable path speed (the end condition cannot be met from here)",
        )
    return k_sets


def _start_x(
    k_sets: FloatArray,
    start_speed: float | None,
    grid: FloatArray,
    co: _Coefficients,
    lim: _Limits,
) -> float:
    """x at the first grid point: the largest controllable one (open start) or the given one."""
    if start_speed is None:
        return min(lim.speed**2, float(k_sets[0, 1]))
    x0 = start_speed**2
    lo, hi = k_sets[0]
    wrong = None
    if x0 > hi * (1 + _X_RTOL):
        wrong = (
            f"start_speed = {start_speed:.6g} m/s is above the largest "
            f"feasible {np.sqrt(hi):.6g} m/s (given the end speed)"
        )
    elif x0 < lo * (1 - _X_RTOL) - _X_ATOL:
        wrong = (
            f"start_speed = {start_speed:.6g} m/s is below "
            f"{np.sqrt(lo):.6g} m/s, the slowest start from which end_speed "
            f"can be reached"
        )
    if wrong is not None:
        raise _failure(grid, co, lim, 0, x0, 0.0, wrong)
    return min(max(x0, lo), hi)


def _forward_pass(
    sw: Any,
    k_sets: FloatArray,
    x0: float,
    grid: FloatArray,
    co: _Coefficients,
    lim: _Limits,
) -> FloatArray:
    """At every stage the largest u whose next state stays controllable: x at the grid (M+1,)."""
    n = len(grid) - 1
    if hasattr(sw, "forward"):  # the compiled stages: the same pass in one call
        xs, bad = sw.forward(k_sets, x0, _FORWARD_SHRINK)
        if bad >= 0:
            raise _failure(
                grid,
                co,
                lim,
                bad,
                float(xs[bad]),
                0.0,
                "forward pass failed (numerically ill-conditioned path or limits)",
            )
        return xs
    deltas = np.diff(grid)
    xs = np.empty(n + 1)
    xs[0] = x0
    g = np.zeros(2)
    g[1] = -1.0
    for i in range(n):
        g[0] = -2.0 * deltas[i]
        lo, hi = k_sets[i + 1]
        res = sw.solve_stagewise_optim(i, None, g, xs[i], xs[i], lo, hi)
        if np.isnan(res[0]):
            x_i = xs[i]
            for shrink in _FORWARD_SHRINK:
                xs[i] = x_i * (1.0 - shrink)
                res = sw.solve_stagewise_optim(i, None, g, xs[i], xs[i], lo, hi)
                if not np.isnan(res[0]):
                    break
            else:
                raise _failure(
                    grid,
                    co,
                    lim,
                    i,
                    x_i,
                    0.0,
                    "forward pass failed (numerically ill-conditioned path or limits)",
                )
        xs[i + 1] = min(hi, max(lo, xs[i] + 2.0 * deltas[i] * res[0]))
    return xs


def _toppra(path: _JointPath, grid: FloatArray, constraints: list) -> Any:
    """toppra's TOPPRA problem on ``grid`` (Seidel 2-D LP wrapper) with this module's
    ``constraints`` (:func:`_grid_constraints`, which imported toppra)."""
    import toppra.algorithm as talgo

    return talgo.TOPPRA(constraints, path, gridpoints=grid, solver_wrapper="seidel")


def _solve_on_grid(
    path: _JointPath,
    grid: FloatArray,
    co: _Coefficients,
    lim: _Limits,
    start_speed: float | None,
    end_speed: float | None,
) -> _Solution:
    """TOPP-RA on one grid: toppra's controllable sets, forward pass here."""
    constraints = _grid_constraints(grid, co, lim)
    sw = (
        _compiled_stages(constraints, path, grid) or _toppra(path, grid, constraints).solver_wrapper
    )
    k_sets = _controllable_sets(sw, _end_set(sw, grid, co, lim, end_speed), grid, co, lim)
    x0 = _start_x(k_sets, start_speed, grid, co, lim)
    xs = _forward_pass(sw, k_sets, x0, grid, co, lim)
    xs = np.maximum(xs, 0.0)
    u = np.diff(xs) / (2.0 * np.diff(grid))  # consistent with xs exactly (after clipping / retries)
    return _Solution(grid, xs, u, co)


def _interior_excess(path: _JointPath, sol: _Solution, lim: _Limits) -> FloatArray:
    """Largest limit utilisation minus 1 inside each grid interval (at _CHECK_FRACTIONS): (M,)."""
    m = len(sol.u)
    frac = np.asarray(_CHECK_FRACTIONS)
    h = np.diff(sol.grid)
    s_in = (sol.grid[:-1, None] + h[:, None] * frac).ravel()  # interval-major order
    x_in = (sol.x[:-1, None] + np.diff(sol.x)[:, None] * frac).ravel()  # x linear in s
    u_in = np.repeat(sol.u, len(frac))
    util = _utilisation(_coefficients(path, s_in, lim), x_in, u_in, u_in, lim)
    worst = np.max(np.stack([a.max(axis=1) for a in util.values()]), axis=0)
    return worst.reshape(m, len(frac)).max(axis=1) - 1.0


def _solve_refined(
    path: _JointPath,
    s: FloatArray,
    exact_derivatives: tuple[FloatArray, FloatArray] | None,
    lim: _Limits,
    bounds: tuple[float | None, float | None],
    gridpoints: int | ArrayLike | None,
) -> _Solution:
    """Solve on the initial grid, then split the intervals that overshoot a limit inside.

    ``exact_derivatives`` are the planner's (q_s, q_ss) at the samples ``s`` (m), used where the
    initial grid lies on the samples; ``bounds`` the start and end speeds (m/s, None = open).
    """
    n = len(s)
    grid, refine = _initial_grid(s, gridpoints)
    exact = None
    if exact_derivatives is not None and len(grid) <= n:
        qs_arr, qss_arr = exact_derivatives
        idx = np.searchsorted(s, grid)
        if np.all(idx < n) and np.array_equal(s[np.minimum(idx, n - 1)], grid):
            exact = (qs_arr[idx], qss_arr[idx])  # grid on the samples: use the planner's values
    co = _coefficients(path, grid, lim, exact)
    sol = _solve_on_grid(path, grid, co, lim, bounds[0], bounds[1])
    for _ in range(_GRID_MAX_ROUNDS if refine else 0):
        # a-posteriori grid check: split the intervals that overshoot a limit inside
        excess = _interior_excess(path, sol, lim)
        bad = np.flatnonzero(excess > _GRID_TOL)
        if not bad.size:
            break
        grid = np.sort(np.concatenate((grid, _split_points(grid, bad, excess[bad]))))
        sol = _solve_on_grid(path, grid, _coefficients(path, grid, lim), lim, bounds[0], bounds[1])
    return sol


def _split_points(grid: FloatArray, bad: np.ndarray, excess: FloatArray) -> FloatArray:
    """The new grid points that split each interval ``bad`` (indices) into
    ceil(sqrt(excess / _GRID_TOL)) equal parts, between 2 and _GRID_MAX_SPLIT."""
    parts = np.clip(np.ceil(np.sqrt(excess / _GRID_TOL)), 2, _GRID_MAX_SPLIT).astype(int)
    a, h = grid[bad], np.diff(grid)[bad]
    return np.concatenate([a_ + h_ * np.arange(1, p) / p for a_, h_, p in zip(a, h, parts)])

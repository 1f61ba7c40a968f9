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

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import NamedTuple, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import CubicSpline

from robots.errors import InfeasibleError, InputError

FloatArray = NDArray[np.float64]
InverseDynamics = Callable[[FloatArray, FloatArray, FloatArray], ArrayLike]

#: Controller sampling rate (Hz): seed 000, Table 7 ("Control Sampling Rate (Hz) 250").
from planner.conventions import DEFAULT_RATE_HZ

# spec (task brief): a stroke section is reported as slow where sd < 0.99 v.
SLOW_RATIO = 0.99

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
# assumption: at most 8 rounds of the interior check (halving flagged intervals each round).
_GRID_MAX_ROUNDS = 8
# assumption: relative slack when comparing squared speeds with the controllable sets.
_X_RTOL = 1e-9
# assumption: stage LPs that fail numerically are retried with x lowered by 1e-9 .. 1e-3.
_FORWARD_SHRINK = (1e-9, 1e-7, 1e-5, 1e-3)
# assumption: times this close (s) to a segment end are treated as the end (rounding).
_T_TOL = 1e-9
# assumption: relative slack on boundary states at a limit (rounding of the stroke's states).
_STATE_RTOL = 1e-9


# --------------------------------------------------------------------------------------------
# input checks
# --------------------------------------------------------------------------------------------


def _float_array(value: ArrayLike, name: str, shape: tuple[int | None, ...]) -> FloatArray:
    """Return ``value`` as a finite float array of ``shape`` (None = any length) or raise."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(
            f"expected a numeric array of shape {_shape_text(shape)}, "
            f"found {type(value).__name__} ({exc})",
            where=name,
        ) from None
    if arr.ndim != len(shape) or any(n is not None and n != m for n, m in zip(shape, arr.shape)):
        raise InputError(f"expected shape {_shape_text(shape)}, found {arr.shape}", where=name)
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise InputError(
            f"expected finite values, found {arr[tuple(bad)]} at index "
            f"{tuple(int(b) for b in bad)}",
            where=name,
        )
    return arr


def _frozen(arr: ArrayLike) -> FloatArray:
    """A read-only float copy (records are frozen dataclasses: their arrays must not change)."""
    out = np.array(arr, dtype=float)
    out.flags.writeable = False
    return out


def _shape_text(shape: tuple[int | None, ...]) -> str:
    """Shape as text, 'n' for any length: (n, 6)."""
    inner = ", ".join("n" if n is None else str(n) for n in shape)
    return f"({inner},)" if len(shape) == 1 else f"({inner})"


def _positive_limits(value: ArrayLike, name: str, dof: int) -> FloatArray:
    arr = _float_array(value, name, (dof,))
    if np.any(arr <= 0.0):
        j = int(np.argmax(arr <= 0.0))
        raise InputError(f"expected limits > 0, found {arr[j]} for joint {j}", where=name)
    return arr


def _scalar(value: float, name: str, *, low: float = 0.0, strict: bool = True) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InputError(f"expected a number, found {value!r}", where=name) from None
    if not np.isfinite(x) or (x <= low if strict else x < low):
        rel = ">" if strict else ">="
        raise InputError(f"expected a finite number {rel} {low}, found {x}", where=name)
    return x


def _times(t: ArrayLike, duration: float, name: str = "t") -> FloatArray:
    """Validate evaluation times against [0, duration] and clip rounding overshoot."""
    try:
        arr = np.asarray(t, dtype=float)
    except (TypeError, ValueError):
        raise InputError(
            f"expected an array of times (s), found {type(t).__name__}", where=name
        ) from None
    if not np.all(np.isfinite(arr)):
        raise InputError("expected finite times (s), found a non-finite value", where=name)
    if arr.size and (arr.min() < -_T_TOL or arr.max() > duration + _T_TOL):
        raise InputError(
            f"expected times in [0, {duration:.9g}] s, found range "
            f"[{arr.min():.9g}, {arr.max():.9g}]",
            where=name,
        )
    return np.clip(arr, 0.0, duration)


# --------------------------------------------------------------------------------------------
# joint path interpolant
# --------------------------------------------------------------------------------------------


class _JointPath:
    """Joint path q(s) through the samples: quintic Hermite (given q_s, q_ss) or cubic spline.

    Implements the part of ``toppra.interpolator.AbstractGeometricPath`` that toppra uses
    (``dof``, ``path_interval``, ``get_duration``, ``__call__(s, order)``).
    """

    def __init__(
        self, s: FloatArray, q: FloatArray, q_s: FloatArray | None, q_ss: FloatArray | None
    ) -> None:
        self.s = s
        self._dof = q.shape[1]
        if q_s is None or q_ss is None:
            self._spline: CubicSpline | None = CubicSpline(s, q, axis=0, bc_type="not-a-knot")
            return
        self._spline = None
        h = np.diff(s)[:, None]
        p0, p1 = q[:-1], q[1:]
        v0, v1 = h * q_s[:-1], h * q_s[1:]  # derivatives w.r.t. tau = (s - s_k) / h
        a0, a1 = h * h * q_ss[:-1], h * h * q_ss[1:]
        e1 = p1 - p0 - v0 - 0.5 * a0
        e2 = v1 - v0 - a0
        e3 = a1 - a0
        # quintic coefficients c0..c5 in tau that match value, slope and curvature at both ends
        self._c = np.stack(
            [
                p0,
                v0,
                0.5 * a0,
                10.0 * e1 - 4.0 * e2 + 0.5 * e3,
                -15.0 * e1 + 7.0 * e2 - e3,
                6.0 * e1 - 3.0 * e2 + 0.5 * e3,
            ],
            axis=0,
        )  # (6, N-1, dof)
        self._h = h

    @property
    def dof(self) -> int:
        return self._dof

    @property
    def path_interval(self) -> FloatArray:
        return np.array([self.s[0], self.s[-1]])

    def get_duration(self) -> float:
        return float(self.s[-1] - self.s[0])

    def __call__(self, s: ArrayLike, order: int = 0) -> FloatArray:
        """Evaluate q (order 0), dq/ds (1) or d2q/ds2 (2) at arc lengths ``s``: shape (M, dof)."""
        ss = np.atleast_1d(np.asarray(s, dtype=float))
        if self._spline is not None:
            return np.asarray(self._spline(ss, order))
        k = np.clip(np.searchsorted(self.s, ss, side="right") - 1, 0, len(self.s) - 2)
        h = self._h[k]
        tau = (ss - self.s[k])[:, None] / h
        c = self._c[:, k]
        if order == 0:
            return c[0] + tau * (c[1] + tau * (c[2] + tau * (c[3] + tau * (c[4] + tau * c[5]))))
        if order == 1:
            d = c[1] + tau * (2 * c[2] + tau * (3 * c[3] + tau * (4 * c[4] + tau * 5 * c[5])))
            return d / h
        if order == 2:
            d = 2 * c[2] + tau * (6 * c[3] + tau * (12 * c[4] + tau * 20 * c[5]))
            return d / (h * h)
        raise InputError(f"expected order 0, 1 or 2, found {order}", where="order")

    def eval(self, s: ArrayLike) -> FloatArray:
        return self(s, 0)

    def evald(self, s: ArrayLike) -> FloatArray:
        return self(s, 1)

    def evaldd(self, s: ArrayLike) -> FloatArray:
        return self(s, 2)


# --------------------------------------------------------------------------------------------
# constraints on the grid
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class _Coefficients:
    """Constraint coefficients at path positions ``s`` (M,): all arrays (M, dof)."""

    s: FloatArray
    q_s: FloatArray
    q_ss: FloatArray
    tau_a: FloatArray | None  # torque = tau_a u + tau_b x + tau_c
    tau_b: FloatArray | None
    tau_c: FloatArray | None


class _Limits(NamedTuple):
    speed: float
    velocity: FloatArray
    acceleration: FloatArray
    torque: FloatArray | None
    inverse_dynamics: InverseDynamics | None


def _call_inverse_dynamics(
    fn: InverseDynamics, q: FloatArray, qd: FloatArray, qdd: FloatArray
) -> FloatArray:
    """Call ``fn`` batched on (M, dof) arrays; fall back to one call per row if it is not."""
    m, dof = q.shape
    try:
        tau = np.asarray(fn(q, qd, qdd), dtype=float)
        if tau.shape == (m, dof):
            return tau
    except (TypeError, ValueError, IndexError):
        pass  # not a batched function: call it per row below
    tau = np.array([np.asarray(fn(q[i], qd[i], qdd[i]), dtype=float) for i in range(m)])
    if tau.shape != (m, dof):
        raise InputError(
            f"expected inverse_dynamics to return ({dof},) per state, found {tau.shape[1:]}",
            where="torque[0]",
        )
    if not np.all(np.isfinite(tau)):
        raise InputError("inverse_dynamics returned a non-finite torque", where="torque[0]")
    return tau


def _coefficients(
    path: _JointPath,
    s: FloatArray,
    lim: _Limits,
    exact: tuple[FloatArray, FloatArray] | None = None,
) -> _Coefficients:
    """Evaluate the path derivatives (and torque coefficients) at ``s``."""
    if exact is not None:
        q_s, q_ss = exact
    else:
        q_s, q_ss = path(s, 1), path(s, 2)
    ta = tb = tc = None
    if lim.inverse_dynamics is not None:
        q = path(s, 0)
        zero = np.zeros_like(q)
        tc = _call_inverse_dynamics(lim.inverse_dynamics, q, zero, zero)
        ta = _call_inverse_dynamics(lim.inverse_dynamics, q, zero, q_s) - tc
        tb = _call_inverse_dynamics(lim.inverse_dynamics, q, q_s, q_ss) - tc
    return _Coefficients(s, q_s, q_ss, ta, tb, tc)


def _x_bound(co: _Coefficients, lim: _Limits) -> FloatArray:
    """Upper bound on x = sd^2 from the speed cap and the joint velocity limits: (M,)."""
    with np.errstate(divide="ignore"):
        x_joint = np.min((lim.velocity / np.abs(co.q_s)) ** 2, axis=1)
    return np.minimum(lim.speed**2, x_joint)


class _GridConstraint:
    """A toppra canonical linear constraint with coefficients precomputed on the grid.

    ``-lim <= a u + b x + c <= lim`` (first-order interpolation discretisation) and/or
    ``xbound[:, 0] <= x <= xbound[:, 1]``.  Duck-typed to ``toppra.constraint.LinearConstraint``
    (the interface the Seidel wrapper calls) so that toppra, which imports matplotlib, is only
    imported when a stroke is first timed.
    """

    def __init__(
        self,
        gridpoints: FloatArray,
        a: FloatArray | None = None,
        b: FloatArray | None = None,
        c: FloatArray | None = None,
        lim: FloatArray | None = None,
        xbound: FloatArray | None = None,
    ) -> None:
        from toppra.constraint import ConstraintType, DiscretizationType
        from toppra.constraint.linear_constraint import canlinear_colloc_to_interpolate

        self.constraint_type = ConstraintType.CanonicalLinear
        self.discretization_type = DiscretizationType.Interpolation
        self.n_extra_vars = 0
        self.identical = True
        self.dof = 0 if a is None else a.shape[1]
        if a is None:
            self._params = (None, None, None, None, None, None, xbound)
            return
        assert b is not None and c is not None and lim is not None  # internal: set together
        dof = a.shape[1]
        f = np.vstack((np.eye(dof), -np.eye(dof)))
        g = np.concatenate((lim, lim))
        self._params = canlinear_colloc_to_interpolate(
            a, b, c, f, g, None, None, gridpoints, identical=True
        )[:5] + (None, xbound)

    def get_constraint_type(self) -> object:
        return self.constraint_type

    def get_discretization_type(self) -> object:
        return self.discretization_type

    def get_no_extra_vars(self) -> int:
        return 0

    def get_dof(self) -> int:
        return self.dof

    def compute_constraint_params(
        self, path: object, gridpoints: object, *args: object, **kwargs: object
    ) -> tuple:
        return self._params


# --------------------------------------------------------------------------------------------
# stroke timing
# --------------------------------------------------------------------------------------------


class SlowSection(NamedTuple):
    """A part of a stroke where the path speed is below ``SLOW_RATIO`` of the commanded speed.

    Attributes
    ----------
    s_start, s_end
        Arc length (m) where the speed falls below and rises back above 0.99 v.
    speed_ratio
        Lowest sd / v in the section (-).
    joint
        Index of the joint whose limit is active at the slowest point.
    limit
        Which limit of that joint: ``'velocity'``, ``'acceleration'`` or ``'torque'``.
    """

    s_start: float
    s_end: float
    speed_ratio: float
    joint: int
    limit: str


@dataclass(frozen=True, eq=False)
class StrokeTiming:
    """Time law s(t) of one stroke: piecewise constant path acceleration on a grid.

    Attributes
    ----------
    duration
        Stroke duration (s).
    speed
        Commanded TCP speed v (m/s).
    start_speed, end_speed
        Path speed at the first and last sample (m/s).
    min_speed_ratio
        Lowest sd / v over the stroke (-); 1 when the stroke runs at v everywhere.
    slow_sections
        Sections with sd < 0.99 v, with the joint limit that binds (see :class:`SlowSection`).
    grid_s, grid_sd, grid_t
        TOPP-RA grid (m), path speed there (m/s) and the time it is reached (s): (M+1,).
    grid_sdd
        Path acceleration on each grid interval (m/s^2): (M,).
    """

    duration: float
    speed: float
    start_speed: float
    end_speed: float
    min_speed_ratio: float
    slow_sections: tuple[SlowSection, ...]
    grid_s: FloatArray
    grid_sd: FloatArray
    grid_t: FloatArray
    grid_sdd: FloatArray

    def _interval(self, t: ArrayLike) -> tuple[NDArray[np.intp], FloatArray]:
        tt = _times(t, self.duration)
        k = np.clip(np.searchsorted(self.grid_t, tt, side="right") - 1, 0, len(self.grid_sdd) - 1)
        return k, tt - self.grid_t[k]

    def s_of_t(self, t: ArrayLike) -> FloatArray:
        """Arc length s (m) at times ``t`` (s) in [0, duration]; same shape as ``t``."""
        k, tau = self._interval(t)
        s = self.grid_s[k] + tau * (self.grid_sd[k] + 0.5 * self.grid_sdd[k] * tau)
        # rounding must not carry s outside the path (q(s) is only defined on it)
        return np.clip(s, self.grid_s[0], self.grid_s[-1])

    def sd_of_t(self, t: ArrayLike) -> FloatArray:
        """Path speed ds/dt (m/s) at times ``t`` (s); same shape as ``t``."""
        k, tau = self._interval(t)
        return np.maximum(self.grid_sd[k] + self.grid_sdd[k] * tau, 0.0)

    def sdd_of_t(self, t: ArrayLike) -> FloatArray:
        """Path acceleration d2s/dt2 (m/s^2) at times ``t`` (s); same shape as ``t``."""
        k, _ = self._interval(t)
        return self.grid_sdd[k]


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


def _utilisation(
    co: _Coefficients, x: FloatArray, u_lo: FloatArray, u_hi: FloatArray, lim: _Limits
) -> dict[str, FloatArray]:
    """Fraction of each joint limit used at (x, u) for u in {u_lo, u_hi}: kind -> (M, dof)."""
    out = {"velocity": np.abs(co.q_s) * np.sqrt(np.maximum(x, 0.0))[:, None] / lim.velocity}
    acc = [np.abs(co.q_s * u[:, None] + co.q_ss * x[:, None]) for u in (u_lo, u_hi)]
    out["acceleration"] = np.maximum(acc[0], acc[1]) / lim.acceleration
    if co.tau_a is not None and lim.torque is not None:
        assert co.tau_b is not None and co.tau_c is not None  # internal: set together
        tau = [
            np.abs(co.tau_a * u[:, None] + co.tau_b * x[:, None] + co.tau_c) for u in (u_lo, u_hi)
        ]
        out["torque"] = np.maximum(tau[0], tau[1]) / lim.torque
    return out


def _binding(util: dict[str, FloatArray], i: int) -> tuple[int, str, float]:
    """(joint, kind, utilisation) of the most used limit at row ``i``."""
    best = (-1, "velocity", -np.inf)
    for kind, arr in util.items():
        j = int(np.argmax(arr[i]))
        if arr[i, j] > best[2]:
            best = (j, kind, float(arr[i, j]))
    return best


class _Solution(NamedTuple):
    grid: FloatArray
    x: FloatArray
    u: FloatArray
    co: _Coefficients


def _solve_on_grid(
    path: _JointPath,
    grid: FloatArray,
    co: _Coefficients,
    lim: _Limits,
    start_speed: float | None,
    end_speed: float | None,
) -> _Solution:
    """TOPP-RA on one grid: toppra's controllable sets, forward pass here."""
    import toppra.algorithm as talgo

    xmax = _x_bound(co, lim)
    xbound = np.column_stack((np.zeros_like(xmax), xmax))
    zeros = np.zeros_like(co.q_s)
    constraints: list[_GridConstraint] = [
        _GridConstraint(grid, xbound=xbound),
        _GridConstraint(grid, co.q_s, co.q_ss, zeros, lim.acceleration),
    ]
    if co.tau_a is not None and lim.torque is not None:
        constraints.append(_GridConstraint(grid, co.tau_a, co.tau_b, co.tau_c, lim.torque))
    algo = talgo.TOPPRA(constraints, path, gridpoints=grid, solver_wrapper="seidel")
    sw = algo.solver_wrapper
    n = len(grid) - 1
    deltas = np.diff(grid)

    def most_used(i: int, x: float, u: float) -> tuple[int, str, float]:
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

    def fail(i: int, x: float, u: float, what: str) -> InfeasibleError:
        j, kind, r = most_used(i, x, u)
        return InfeasibleError(
            f"stroke timing: {what} at s = {grid[i]:.6g} m; most used limit "
            f"there: joint {j} {kind} ({100 * r:.1f} % of its limit)"
        )

    # the largest x that stage n admits on its own (the backward pass starts from a given set)
    top = sw.solve_stagewise_optim(n, None, np.array([0.0, -1.0]), np.nan, np.nan, np.nan, np.nan)
    if np.isnan(top[1]):
        raise fail(n, 0.0, 0.0, "no feasible path speed")
    x_end_max = float(top[1])
    if end_speed is None:
        end_lo, end_hi = 0.0, min(lim.speed**2, x_end_max)
    else:
        x_e = end_speed**2
        if x_e > x_end_max * (1 + _X_RTOL):
            raise fail(
                n,
                x_e,
                float(top[0]),
                f"end_speed = {end_speed:.6g} m/s is above the largest feasible "
                f"{np.sqrt(x_end_max):.6g} m/s",
            )
        end_lo = end_hi = min(x_e, x_end_max)
    k_sets = algo.compute_controllable_sets(np.sqrt(end_lo), np.sqrt(end_hi))
    if np.isnan(k_sets).any():
        # the backward pass stops at the first stage (from the end) with an empty set
        i = int(np.max(np.nonzero(np.isnan(k_sets).any(axis=1))[0]))
        at_rest = most_used(i, 0.0, 0.0)[2] > 1.0
        raise fail(
            i,
            0.0,
            0.0,
            "no admissible path speed: a limit is exceeded even at rest"
            if at_rest
            else "no controllable path speed (the end condition cannot be met from here)",
        )

    if start_speed is None:
        x0 = min(lim.speed**2, float(k_sets[0, 1]))
    else:
        x0 = start_speed**2
        lo, hi = k_sets[0]
        if x0 > hi * (1 + _X_RTOL):
            raise fail(
                0,
                x0,
                0.0,
                f"start_speed = {start_speed:.6g} m/s is above the largest "
                f"feasible {np.sqrt(hi):.6g} m/s (given the end speed)",
            )
        if x0 < lo * (1 - _X_RTOL):
            raise fail(
                0,
                x0,
                0.0,
                f"start_speed = {start_speed:.6g} m/s is below "
                f"{np.sqrt(lo):.6g} m/s, the slowest start from which end_speed "
                f"can be reached",
            )
        x0 = min(max(x0, lo), hi)

    # forward pass: at every stage the largest u whose next state stays controllable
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
                raise fail(
                    i, x_i, 0.0, "forward pass failed (numerically ill-conditioned path or limits)"
                )
        xs[i + 1] = min(hi, max(lo, xs[i] + 2.0 * deltas[i] * res[0]))
    xs = np.maximum(xs, 0.0)
    u = np.diff(xs) / (2.0 * deltas)  # consistent with xs exactly (after clipping / retries)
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
    v = _scalar(speed, "speed")
    vlim = _positive_limits(velocity_limit, "velocity_limit", dof)
    alim = _positive_limits(acceleration_limit, "acceleration_limit", dof)
    bounds = []
    for name, val in (("start_speed", start_speed), ("end_speed", end_speed)):
        if val is None:
            bounds.append(None)
            continue
        x = _scalar(val, name, strict=False)
        if x > v:
            raise InputError(f"expected a speed in [0, speed = {v}] m/s, found {x}", where=name)
        bounds.append(x)
    inv_dyn: InverseDynamics | None = None
    tlim = None
    if torque is not None:
        if not (isinstance(torque, tuple) and len(torque) == 2 and callable(torque[0])):
            raise InputError(
                "expected (inverse_dynamics callable, torque_limit array), found "
                f"{type(torque).__name__}",
                where="torque",
            )
        inv_dyn = torque[0]
        tlim = _positive_limits(torque[1], "torque[1]", dof)
    lim = _Limits(v, vlim, alim, tlim, inv_dyn)

    path = _JointPath(s_arr, q_arr, qs_arr, qss_arr)
    grid, refine = _initial_grid(s_arr, gridpoints)
    exact = None
    if qs_arr is not None and qss_arr is not None and len(grid) <= n:
        idx = np.searchsorted(s_arr, grid)
        if np.all(idx < n) and np.array_equal(s_arr[np.minimum(idx, n - 1)], grid):
            exact = (qs_arr[idx], qss_arr[idx])  # grid on the samples: use the planner's values
    co = _coefficients(path, grid, lim, exact)
    sol = _solve_on_grid(path, grid, co, lim, bounds[0], bounds[1])
    for _ in range(_GRID_MAX_ROUNDS if refine else 0):
        # a-posteriori grid check: halve the intervals that overshoot a limit inside
        bad = _interior_excess(path, sol, lim) > _GRID_TOL
        if not np.any(bad):
            break
        grid = np.sort(np.concatenate((grid, 0.5 * (grid[:-1] + grid[1:])[bad])))
        sol = _solve_on_grid(path, grid, _coefficients(path, grid, lim), lim, bounds[0], bounds[1])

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


# --------------------------------------------------------------------------------------------
# Ruckig moves
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class JointState:
    """Joint position (rad), velocity (rad/s) and acceleration (rad/s^2): each (dof,)."""

    q: FloatArray
    qd: FloatArray
    qdd: FloatArray

    def __post_init__(self) -> None:
        q = _frozen(_float_array(self.q, "JointState.q", (None,)))
        object.__setattr__(self, "q", q)
        for name in ("qd", "qdd"):
            arr = _float_array(getattr(self, name), f"JointState.{name}", (len(q),))
            object.__setattr__(self, name, _frozen(arr))


@dataclass(frozen=True, eq=False)
class Move:
    """A Ruckig jerk-limited move: piecewise cubic per joint.

    Attributes
    ----------
    duration
        Move duration (s).
    start, goal
        Joint states at t = 0 and t = duration.
    knots
        (dof, K) start time (s) of each constant-jerk piece; the last piece (jerk 0) starts at
        the end of that joint's profile and carries its final state.
    p, v, a, j
        (dof, K) position, velocity, acceleration at the start of each piece and its jerk.
    """

    duration: float
    start: JointState
    goal: JointState
    knots: FloatArray
    p: FloatArray
    v: FloatArray
    a: FloatArray
    j: FloatArray

    def sample(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Joint position, velocity, acceleration at times ``t`` (s) in [0, duration].

        Returns three arrays of shape ``t.shape + (dof,)``.
        """
        tt = _times(t, self.duration)
        flat = tt.ravel()
        dof = self.knots.shape[0]
        out = np.empty((3, flat.size, dof))
        for d in range(dof):  # few joints; the samples are vectorised
            k = np.clip(
                np.searchsorted(self.knots[d], flat, side="right") - 1, 0, self.knots.shape[1] - 1
            )
            tau = flat - self.knots[d, k]
            p, v, a, j = self.p[d, k], self.v[d, k], self.a[d, k], self.j[d, k]
            out[0, :, d] = p + tau * (v + tau * (a / 2.0 + tau * j / 6.0))
            out[1, :, d] = v + tau * (a + tau * j / 2.0)
            out[2, :, d] = a + tau * j
        shape = tt.shape + (dof,)
        return out[0].reshape(shape), out[1].reshape(shape), out[2].reshape(shape)


def _check_state_in_limits(
    state: JointState,
    name: str,
    vmax: FloatArray,
    amax: FloatArray,
    jmax: FloatArray,
    at_start: bool,
) -> None:
    """Raise unless ``state`` lies within the limits and can be left / entered without overshoot."""
    for field, arr, lim in (("qd", state.qd, vmax), ("qdd", state.qdd, amax)):
        over = np.abs(arr) > lim * (1.0 + _STATE_RTOL)
        if np.any(over):
            j = int(np.argmax(over))
            raise InputError(
                f"joint {j}: |{field}| = {abs(arr[j]):.6g} exceeds its limit {lim[j]:.6g}",
                where=f"{name}.{field}[{j}]",
            )
    # jerk-limited: an acceleration a still drives v by a|a| / (2 jmax) before it is ramped out
    sign = 1.0 if at_start else -1.0
    peak = state.qd + sign * state.qdd * np.abs(state.qdd) / (2.0 * jmax)
    over = np.abs(peak) > vmax * (1.0 + _STATE_RTOL)
    if np.any(over):
        j = int(np.argmax(over))
        when = "after" if at_start else "before"
        raise InfeasibleError(
            f"connect: joint {j} {name} state (qd = {state.qd[j]:.6g}, qdd = "
            f"{state.qdd[j]:.6g}) reaches |qd| = {abs(peak[j]):.6g} > "
            f"velocity limit {vmax[j]:.6g} {when} it with jerk limit "
            f"{jmax[j]:.6g}"
        )


def connect(
    start: JointState,
    goal: JointState,
    velocity_limit: ArrayLike,
    acceleration_limit: ArrayLike,
    jerk_limit: ArrayLike,
    *,
    min_duration: float = 0.0,
) -> Move:
    """Time-optimal, jerk-limited, synchronised move from ``start`` to ``goal`` (Ruckig, offline).

    Parameters
    ----------
    start, goal
        Joint states (q in rad, qd in rad/s, qdd in rad/s^2); the move ends exactly in the
        goal's velocity and acceleration, so it joins a stroke without a step.
    velocity_limit, acceleration_limit, jerk_limit
        (dof,) symmetric limits (rad/s, rad/s^2, rad/s^3), > 0.
    min_duration
        Lower bound on the duration (s), >= 0.

    Returns
    -------
    Move

    Raises
    ------
    InputError
        Bad arguments, or a start / goal velocity or acceleration above its limit (the message
        names the joint).
    InfeasibleError
        A boundary state whose acceleration must overshoot the velocity limit, or Ruckig
        finds no trajectory.
    """
    import ruckig

    if not isinstance(start, JointState) or not isinstance(goal, JointState):
        raise InputError(
            f"expected JointState start and goal, found {type(start).__name__} "
            f"and {type(goal).__name__}",
            where="start/goal",
        )
    dof = len(start.q)
    if len(goal.q) != dof:
        raise InputError(
            f"expected goal with {dof} joints like start, found {len(goal.q)}", where="goal.q"
        )
    vmax = _positive_limits(velocity_limit, "velocity_limit", dof)
    amax = _positive_limits(acceleration_limit, "acceleration_limit", dof)
    jmax = _positive_limits(jerk_limit, "jerk_limit", dof)
    t_min = _scalar(min_duration, "min_duration", strict=False)
    _check_state_in_limits(start, "start", vmax, amax, jmax, at_start=True)
    _check_state_in_limits(goal, "goal", vmax, amax, jmax, at_start=False)

    inp = ruckig.InputParameter(dof)
    inp.current_position, inp.current_velocity, inp.current_acceleration = (
        start.q.tolist(),
        start.qd.tolist(),
        start.qdd.tolist(),
    )
    inp.target_position, inp.target_velocity, inp.target_acceleration = (
        goal.q.tolist(),
        goal.qd.tolist(),
        goal.qdd.tolist(),
    )
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = (
        vmax.tolist(),
        amax.tolist(),
        jmax.tolist(),
    )
    if t_min > 0.0:
        inp.minimum_duration = t_min
    traj = ruckig.Trajectory(dof)
    try:
        result = ruckig.Ruckig(dof).calculate(inp, traj)
    except ruckig.RuckigError as exc:
        raise InfeasibleError(f"connect: Ruckig found no trajectory: {str(exc).strip()}") from None
    if result == ruckig.Result.ErrorInvalidInput:
        raise InputError("Ruckig rejected the input (limits or states)", where="connect")
    if result not in (ruckig.Result.Working, ruckig.Result.Finished):
        raise InfeasibleError(f"connect: Ruckig found no trajectory ({result})")

    duration = float(traj.duration)
    knots, p, v, a, j = (np.zeros((dof, 10)) for _ in range(5))
    for d, prof in enumerate(traj.profiles[0]):
        # pieces of constant jerk: the brake pre-trajectory (only if a state was at a limit;
        # Ruckig's own at_time ignores the "accel" post-trajectory, and so does this), the 7
        # phases, then a zero-jerk hold on the final state (covers rounding at t = duration)
        pieces = [
            (prof.brake.p[m], prof.brake.v[m], prof.brake.a[m], prof.brake.j[m], prof.brake.t[m])
            for m in range(2)
            if prof.brake.t[m] > 0.0
        ]
        pieces += [(prof.p[m], prof.v[m], prof.a[m], prof.j[m], prof.t[m]) for m in range(7)]
        rows = []
        t0 = 0.0
        for pp, vv, aa, jj, tt in pieces:
            rows.append((t0, pp, vv, aa, jj))
            t0 += tt
        rows.append((t0, prof.pf, prof.vf, prof.af, 0.0))
        rows += [rows[-1]] * (10 - len(rows))  # equal knots: searchsorted picks the last copy
        knots[d], p[d], v[d], a[d], j[d] = np.array(rows).T
    return Move(duration, start, goal, *(_frozen(x) for x in (knots, p, v, a, j)))


# --------------------------------------------------------------------------------------------
# sampling and concatenation
# --------------------------------------------------------------------------------------------


class Segment(Protocol):
    """Anything with a duration (s) and ``sample(t) -> (q, qd, qdd)`` for local t in [0, duration]."""

    @property
    def duration(self) -> float: ...

    def sample(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]: ...


@dataclass(frozen=True, eq=False)
class StrokeSegment:
    """A timed stroke as a segment: q(s(t)), qd = q_s sd, qdd = q_ss sd^2 + q_s sdd.

    Attributes
    ----------
    timing
        The stroke's time law.
    q_of_s, q_s_of_s, q_ss_of_s
        Callables mapping arc lengths (M,) (m) to (M, dof): q (rad), dq/ds (rad/m),
        d2q/ds2 (rad/m^2).
    """

    timing: StrokeTiming
    q_of_s: Callable[[FloatArray], ArrayLike]
    q_s_of_s: Callable[[FloatArray], ArrayLike]
    q_ss_of_s: Callable[[FloatArray], ArrayLike]

    @property
    def duration(self) -> float:
        return self.timing.duration

    def sample(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Joint position, velocity, acceleration at local times ``t`` (s).

        Returns three arrays of shape ``t.shape + (dof,)``.
        """
        tt = np.asarray(t, dtype=float)
        flat = tt.ravel()
        s = self.timing.s_of_t(flat)
        sd = self.timing.sd_of_t(flat)[:, None]
        sdd = self.timing.sdd_of_t(flat)[:, None]
        q = np.asarray(self.q_of_s(s), dtype=float)
        q_s = np.asarray(self.q_s_of_s(s), dtype=float)
        q_ss = np.asarray(self.q_ss_of_s(s), dtype=float)
        shape = tt.shape + q.shape[-1:]
        return (
            q.reshape(shape),
            (q_s * sd).reshape(shape),
            (q_ss * sd * sd + q_s * sdd).reshape(shape),
        )


def stroke_segment(
    timing: StrokeTiming,
    q_of_s: Callable[[FloatArray], ArrayLike],
    q_s_of_s: Callable[[FloatArray], ArrayLike],
    q_ss_of_s: Callable[[FloatArray], ArrayLike],
) -> StrokeSegment:
    """Wrap a :class:`StrokeTiming` and the planner's q(s), q_s(s), q_ss(s) as a segment."""
    if not isinstance(timing, StrokeTiming):
        raise InputError(f"expected a StrokeTiming, found {type(timing).__name__}", where="timing")
    for name, fn in (("q_of_s", q_of_s), ("q_s_of_s", q_s_of_s), ("q_ss_of_s", q_ss_of_s)):
        if not callable(fn):
            raise InputError(f"expected a callable, found {type(fn).__name__}", where=name)
    return StrokeSegment(timing, q_of_s, q_s_of_s, q_ss_of_s)


def sample_times(duration: float, rate_hz: float = DEFAULT_RATE_HZ) -> FloatArray:
    """Uniform times k / rate_hz in [0, duration], ending exactly at ``duration`` (s).

    The last interval is shorter than 1 / rate_hz unless ``duration`` is a multiple of it (a
    remainder below 1e-9 s is absorbed into the last regular sample instead).
    """
    dur = _scalar(duration, "duration", strict=False)
    rate = _scalar(rate_hz, "rate_hz")
    n = int(np.floor(dur * rate + _T_TOL * rate))
    t = np.arange(n + 1) / rate
    if dur - t[-1] > _T_TOL:
        t = np.append(t, dur)
    else:
        t[-1] = dur
    return t


class SampledTrajectory(NamedTuple):
    """Segments sampled on one global grid: t (K,) s; q, qd, qdd (K, dof); spans (S, 2) s."""

    t: FloatArray
    q: FloatArray
    qd: FloatArray
    qdd: FloatArray
    spans: FloatArray


def concatenate(segments: Sequence[Segment], rate_hz: float = DEFAULT_RATE_HZ) -> SampledTrajectory:
    """Lay segments end to end and sample them on t_k = k / rate_hz (last sample at the end).

    Parameters
    ----------
    segments
        Non-empty sequence of objects with ``duration`` (s) and ``sample(t) -> (q, qd, qdd)``
        for local times ``t`` (M,), returning (M, dof) arrays.
    rate_hz
        Controller rate (Hz); default 250 Hz (seed 000, Table 7).

    Returns
    -------
    SampledTrajectory
        ``(t, q, qd, qdd, spans)``; ``spans[i] = [t_start, t_end]`` of segment i (s).  A sample
        at a junction time is taken from the later segment.
    """
    if len(segments) == 0:
        raise InputError("expected at least one segment, found none", where="segments")
    durations = np.array(
        [
            _scalar(getattr(seg, "duration", np.nan), f"segments[{i}].duration", strict=False)
            for i, seg in enumerate(segments)
        ]
    )
    ends = np.cumsum(durations)
    starts = ends - durations
    t = sample_times(float(ends[-1]), rate_hz)
    # segment of every sample: the later one at a junction, the last one at the very end
    idx = np.minimum(np.searchsorted(ends, t, side="right"), len(segments) - 1)
    outs: list[tuple[FloatArray, FloatArray, FloatArray] | None] = [None] * len(segments)
    dof = None
    for i, seg in enumerate(segments):
        sel = np.nonzero(idx == i)[0]
        if sel.size == 0:
            continue
        local = np.clip(t[sel] - starts[i], 0.0, durations[i])
        q, qd, qdd = (np.asarray(x, dtype=float) for x in seg.sample(local))
        if dof is None:
            dof = q.shape[-1]
        for name, arr in (("q", q), ("qd", qd), ("qdd", qdd)):
            if arr.shape != (sel.size, dof):
                raise InputError(
                    f"expected sample() to return ({sel.size}, {dof}) arrays, "
                    f"found {name} of shape {arr.shape}",
                    where=f"segments[{i}]",
                )
        outs[i] = (q, qd, qdd)
    assert dof is not None  # the last segment always holds the final sample
    q_all, qd_all, qdd_all = (np.empty((t.size, dof)) for _ in range(3))
    for i, o in enumerate(outs):
        if o is None:
            continue
        sel = idx == i
        q_all[sel], qd_all[sel], qdd_all[sel] = o
    return SampledTrajectory(t, q_all, qd_all, qdd_all, np.column_stack((starts, ends)))

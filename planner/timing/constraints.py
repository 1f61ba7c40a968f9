"""TOPP-RA constraints evaluated on the grid: coefficients, limits, utilisation.

In: the joint path, grid positions and the limits (speed cap, joint velocity, acceleration,
optional torque).  Out: toppra canonical linear constraints and the share of each limit used.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from planner.timing.checks import FloatArray
from planner.timing.joint_path import _JointPath
from robots.errors import InputError

InverseDynamics = Callable[[FloatArray, FloatArray, FloatArray], ArrayLike]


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
    with np.errstate(divide="ignore", over="ignore"):  # a still joint: no bound (inf)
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
        from planner.timing.toppra_import import import_toppra

        import_toppra()  # without matplotlib, which toppra imports for its plots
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

"""Quadratic programs as data, solved through qpsolvers: the one place that names backends.

A :class:`QPProblem` is built separately from solving it (so tests can inspect the matrices), and
every backend answers with the same :class:`Solution` (found / x / solve time), as in qpsolvers.

    minimise    1/2 x^T P x + q^T x
    subject to  G x <= h,   A x == b,   lb <= x <= ub
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp

from robots.errors import InputError, SolverError


@dataclass(frozen=True)
class QPProblem:
    """A convex QP in the form above; matrices may be scipy sparse or dense arrays."""

    P: sp.spmatrix | np.ndarray
    q: np.ndarray
    G: sp.spmatrix | np.ndarray | None = None
    h: np.ndarray | None = None
    A: sp.spmatrix | np.ndarray | None = None
    b: np.ndarray | None = None
    lb: np.ndarray | None = None
    ub: np.ndarray | None = None

    @property
    def n(self) -> int:
        return int(self.q.shape[0])

    def objective(self, x: np.ndarray) -> float:
        """1/2 x^T P x + q^T x."""
        return float(0.5 * x @ (self.P @ x) + self.q @ x)

    def max_violation(self, x: np.ndarray) -> float:
        """Largest constraint violation of ``x`` (0 when feasible)."""
        v = 0.0
        if self.G is not None:
            v = max(v, float(np.max(self.G @ x - self.h, initial=0.0)))
        if self.A is not None:
            v = max(v, float(np.max(np.abs(self.A @ x - self.b), initial=0.0)))
        if self.lb is not None:
            v = max(v, float(np.max(self.lb - x, initial=0.0)))
        if self.ub is not None:
            v = max(v, float(np.max(x - self.ub, initial=0.0)))
        return v


@dataclass(frozen=True)
class Solution:
    """Result of one QP solve.

    Attributes
    ----------
    found : bool
        A solution satisfying the constraints (to the backend's tolerance) was returned.
    x : np.ndarray | None
        The primal solution.
    solve_time : float
        Wall-clock seconds spent in the backend.
    backend : str
    """

    found: bool
    x: np.ndarray | None
    solve_time: float
    backend: str


# ----------------------------------------------------------------------------- backends
@dataclass(frozen=True)
class Backend:
    """One QP backend behind qpsolvers, as qpsolvers names it.

    Attributes
    ----------
    name : str
        The qpsolvers solver name (also the user-facing ``--solver`` choice).
    dense : bool
        The backend needs dense matrices (otherwise scipy CSC).
    install : str
        The command that installs it (quoted when it is missing).
    options : Callable[[float], dict[str, Any]]
        Backend keyword arguments for an absolute tolerance ``eps_abs``.
    """

    name: str
    dense: bool
    install: str
    options: Callable[[float], dict[str, Any]]


def _proxqp_options(eps_abs: float) -> dict[str, Any]:
    from proxsuite import proxqp

    # the sparse Cholesky backend always: proxsuite's "Automatic" choice switches to its
    # matrix-free backend above a problem size (here ~350 knots, a 7 m stroke), which took
    # 100x longer on the stroke QP (one 10 m helix: 20 s per QP instead of 0.2 s, same answer)
    return {
        "eps_abs": eps_abs,
        "eps_rel": 0.0,
        "max_iter": 10000,
        "sparse_backend": proxqp.SparseBackend.SparseCholesky,
    }


def _osqp_options(eps_abs: float) -> dict[str, Any]:
    return {
        "eps_abs": eps_abs,
        "eps_rel": 0.0,
        "polishing": True,
        "max_iter": 20000,
        "verbose": False,
    }


def _no_options(eps_abs: float) -> dict[str, Any]:  # noqa: ARG001 - the backend's defaults
    return {}


#: The QP backends by user-facing name, in order of preference; ``proxqp`` is the default
#: (sparse, warm-startable).  ``daqp`` needs dense matrices.
BACKENDS: dict[str, Backend] = {
    "proxqp": Backend("proxqp", False, "pip install proxsuite", _proxqp_options),
    "osqp": Backend("osqp", False, "pip install osqp", _osqp_options),
    "daqp": Backend("daqp", True, "pip install daqp", _no_options),
}


def available_backends() -> list[str]:
    """Backends of :data:`BACKENDS` that are installed."""
    import qpsolvers

    return [b for b in BACKENDS if b in qpsolvers.available_solvers]


def _qpsolvers_problem(problem: QPProblem, dense: bool) -> Any:
    """``problem`` as a ``qpsolvers.Problem``, matrices dense or scipy CSC as the backend wants."""
    import qpsolvers

    def conv(M: Any) -> Any:
        if M is None:
            return None
        if dense:
            return M.toarray() if sp.issparse(M) else np.asarray(M, float)
        return sp.csc_matrix(M)

    return qpsolvers.Problem(
        conv(problem.P),
        np.asarray(problem.q, float),
        conv(problem.G),
        problem.h,
        conv(problem.A),
        problem.b,
        problem.lb,
        problem.ub,
    )


def solve(
    problem: QPProblem,
    backend: str = "proxqp",
    *,
    initvals: np.ndarray | None = None,
    eps_abs: float = 1e-7,
) -> Solution:
    """Solve ``problem`` with one backend.

    Parameters
    ----------
    backend : str
        One of :data:`BACKENDS` (its registry entry gives the matrix format and options).
    initvals : np.ndarray | None
        Warm start (primal guess).
    eps_abs : float
        Absolute tolerance passed to the backend.

    Raises
    ------
    InputError
        Unknown backend name.
    SolverError
        The backend is not installed (with the install command).
    """
    import qpsolvers

    if backend not in BACKENDS:
        raise InputError(
            f"unknown QP backend {backend!r}; expected one of {', '.join(BACKENDS)}", where="solver"
        )
    adapter = BACKENDS[backend]
    if backend not in qpsolvers.available_solvers:
        raise SolverError(f"QP backend {backend!r} is not installed: {adapter.install}")
    prob = _qpsolvers_problem(problem, adapter.dense)
    kwargs = adapter.options(eps_abs)
    t0 = time.perf_counter()
    try:
        sol = qpsolvers.solve_problem(prob, solver=backend, initvals=initvals, **kwargs)
    except Exception as exc:  # backends raise their own types on numerical failure
        raise SolverError(f"QP backend {backend!r} failed: {exc}") from exc
    elapsed = time.perf_counter() - t0
    found = bool(sol.found) and sol.x is not None and np.all(np.isfinite(sol.x))
    return Solution(
        found=found,
        x=np.asarray(sol.x, float) if found else None,
        solve_time=elapsed,
        backend=backend,
    )


__all__ = ["BACKENDS", "Backend", "QPProblem", "Solution", "available_backends", "solve"]

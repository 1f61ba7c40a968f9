"""Quadratic programs as data, solved through qpsolvers: the one place that names backends.

A :class:`QPProblem` is built separately from solving it (so tests can inspect the matrices), and
every backend answers with the same :class:`Solution` (found / x / solve time), as in qpsolvers.

    minimise    1/2 x^T P x + q^T x
    subject to  G x <= h,   A x == b,   lb <= x <= ub
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from robots.errors import InputError, SolverError

#: Backends in order of preference; ``proxqp`` is the default (sparse, warm-startable).
BACKENDS = ("proxqp", "osqp", "daqp")
#: Backends that need dense matrices.
_DENSE = {"daqp"}
_INSTALL = {
    "proxqp": "pip install proxsuite",
    "osqp": "pip install osqp",
    "daqp": "pip install daqp",
}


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


def available_backends() -> list[str]:
    """Backends of :data:`BACKENDS` that are installed."""
    import qpsolvers

    return [b for b in BACKENDS if b in qpsolvers.available_solvers]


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
        One of :data:`BACKENDS`.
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
    if backend not in qpsolvers.available_solvers:
        raise SolverError(f"QP backend {backend!r} is not installed: {_INSTALL[backend]}")
    dense = backend in _DENSE

    def conv(M):
        if M is None:
            return None
        if dense:
            return M.toarray() if sp.issparse(M) else np.asarray(M, float)
        return sp.csc_matrix(M)

    prob = qpsolvers.Problem(
        conv(problem.P),
        np.asarray(problem.q, float),
        conv(problem.G),
        problem.h,
        conv(problem.A),
        problem.b,
        problem.lb,
        problem.ub,
    )
    kwargs: dict = {}
    if backend == "proxqp":
        kwargs = {"eps_abs": eps_abs, "eps_rel": 0.0, "max_iter": 10000}
    elif backend == "osqp":
        kwargs = {
            "eps_abs": eps_abs,
            "eps_rel": 0.0,
            "polishing": True,
            "max_iter": 20000,
            "verbose": False,
        }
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

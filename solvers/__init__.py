"""Numerical solvers that know nothing of the planner: quadratic programs and identification.

In: matrices and vectors (:class:`QPProblem`), a backend name from :data:`BACKENDS`.  Out: a
:class:`Solution` (found / x / solve time).  The plant identification lives in
:mod:`solvers.identification` (imported by name: it reaches the simulator lazily).
"""

from solvers.qp import BACKENDS, Backend, QPProblem, Solution, available_backends, solve

__all__ = ["BACKENDS", "Backend", "QPProblem", "Solution", "available_backends", "solve"]

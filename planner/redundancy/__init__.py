"""Redundancy resolution: the IK branch and the redundant coordinate along each stroke.

In: TCP frames of one stroke and a ``Robot``.  Out: ``RedundancyResult`` (joint path q(s), the
redundancy r(s), the held branch, indicators), by one of the registered methods (:data:`METHODS`):
fixed, relay (seed 002 Fig. 5), or the dynamic programme followed by sequential QPs.
"""

from planner.redundancy.common import (
    best_start,
    branch_solutions,
    first_failure,
    make_continuous,
)
from planner.redundancy.dispatch import METHODS, refine, resolve
from planner.redundancy.fixed import resolve_fixed
from planner.redundancy.options import (
    FD_STEP,
    JUMP_MIN,
    JUMP_RATE,
    RedundancyOptions,
    RedundancyResult,
)
from planner.redundancy.qp import build_qp, objective, resolve_qp
from planner.redundancy.relay import resolve_relay
from planner.redundancy.terms import residuals

__all__ = [
    "FD_STEP",
    "JUMP_MIN",
    "JUMP_RATE",
    "METHODS",
    "RedundancyOptions",
    "RedundancyResult",
    "best_start",
    "branch_solutions",
    "build_qp",
    "first_failure",
    "make_continuous",
    "objective",
    "refine",
    "resolve",
    "resolve_fixed",
    "resolve_qp",
    "resolve_relay",
    "residuals",
]

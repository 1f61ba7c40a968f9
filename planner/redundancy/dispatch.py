"""Redundancy resolution along a stroke: the registry of methods and the dispatch.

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
    indicators (``robots.indicators.INDICATORS``, joint limits J1 per joint) in the objective
    and of the joint position limits, joint velocity limits at the commanded speed and the
    redundancy's own range, speed and acceleration as constraints, coupled by the redundancy's
    rate and acceleration terms (``planner.redundancy.terms``).  It is re-linearised a few
    times (sequential QP with a trust region); the start comes from a dynamic programme over a
    coarse grid of r, which also picks the branch.

A stroke that cannot be followed on one branch without a joint jump is reported infeasible at the
first such sample, with the reason.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from planner.redundancy.fixed import resolve_fixed
from planner.redundancy.options import RedundancyOptions, RedundancyResult
from planner.redundancy.qp import resolve_qp
from planner.redundancy.relay import resolve_relay
from robots.model import Robot

#: ``(robot, T, s, speed, opts, scene) -> RedundancyResult`` of one method.
Method = Callable[..., RedundancyResult]


def _qp(robot: Robot, T: np.ndarray, s: np.ndarray, speed: np.ndarray, opts, scene=None):
    return resolve_qp(robot, T, s, speed, opts, scene)


def _relay(robot: Robot, T: np.ndarray, s: np.ndarray, speed: np.ndarray, opts, scene=None):
    return resolve_relay(robot, T, s, speed, opts)


def _fixed(robot: Robot, T: np.ndarray, s: np.ndarray, speed: np.ndarray, opts, scene=None):
    return resolve_fixed(robot, T, s, opts)


#: The methods by their user-facing name (``RedundancyOptions.method``).
METHODS: dict[str, Method] = {"qp": _qp, "relay": _relay, "fixed": _fixed}


def resolve(
    robot: Robot,
    T: np.ndarray,
    s: np.ndarray,
    speed: np.ndarray,
    opts: RedundancyOptions,
    scene=None,
) -> RedundancyResult:
    """Dispatch on ``opts.method`` (``qp``, ``relay``, ``fixed``: :data:`METHODS`).

    ``scene`` (a ``planner.collision.Scene``) adds clearance rows to the QP method; the
    baselines ignore it (the pipeline validates every method's result against the scene).
    """
    method = METHODS.get(opts.method)
    if method is not None:
        return method(robot, T, s, speed, opts, scene)
    from robots.errors import InputError

    names = list(METHODS)
    raise InputError(
        f"unknown redundancy method {opts.method!r}; expected "
        f"{', '.join(names[:-1])} or {names[-1]}",
        where="redundancy",
    )

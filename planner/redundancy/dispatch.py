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
``speed``
    the ``qp`` result refined by one whole-stroke NLP (CasADi, IPOPT) over the redundancy and
    the path speed together, with the joint velocity, acceleration and jerk at that speed as
    constraints and the shortfall below the commanded speed first in the objective
    (``planner.redundancy.speed``); the QP's result stands where the NLP does not improve it.

A stroke that cannot be followed on one branch without a joint jump is reported infeasible at the
first such sample, with the reason.

With a free spin about the spray axis (``RedundancyOptions.spin = "free"``) every method solves on
the robot whose last arm joint is pinned (``planner.redundancy.spin``) and the result carries the
spin and the turned poses.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np

from planner.redundancy.fixed import resolve_fixed
from planner.redundancy.options import RedundancyOptions, RedundancyResult
from planner.redundancy.qp import resolve_qp
from planner.redundancy.relay import resolve_relay
from planner.redundancy.speed import refine_speed, resolve_speed
from planner.redundancy.spin import pinned_robot, pinned_spin, rotate_about_z, wrist_pin
from robots.model import Robot

#: ``(robot, T, s, speed, opts, scene) -> RedundancyResult`` of one method.
Method = Callable[..., RedundancyResult]


def _qp(robot: Robot, T: np.ndarray, s: np.ndarray, speed: np.ndarray, opts, scene=None):
    return resolve_qp(robot, T, s, speed, opts, scene)


def _speed(robot: Robot, T: np.ndarray, s: np.ndarray, speed: np.ndarray, opts, scene=None):
    return resolve_speed(robot, T, s, speed, opts, scene)


def _relay(robot: Robot, T: np.ndarray, s: np.ndarray, speed: np.ndarray, opts, scene=None):
    return resolve_relay(robot, T, s, speed, opts)


def _fixed(robot: Robot, T: np.ndarray, s: np.ndarray, speed: np.ndarray, opts, scene=None):
    return resolve_fixed(robot, T, s, opts)


#: The methods by their user-facing name (``RedundancyOptions.method``).
METHODS: dict[str, Method] = {"qp": _qp, "relay": _relay, "fixed": _fixed, "speed": _speed}


def resolve(
    robot: Robot,
    T: np.ndarray,
    s: np.ndarray,
    speed: np.ndarray,
    opts: RedundancyOptions,
    scene=None,
    *,
    free_spin: bool = False,
) -> RedundancyResult:
    """Dispatch on ``opts.method`` (``qp``, ``relay``, ``fixed``: :data:`METHODS`).

    ``scene`` (a ``planner.collision.Scene``) adds clearance rows to the QP method; the
    baselines ignore it (the pipeline validates every method's result against the scene).
    ``free_spin``: the spin about the spray axis is the planner's to choose (a round gun and no
    TCP x given by the input); where the tool makes it the last joint alone, that joint is held
    and ``result.spin`` / ``result.poses`` say how the poses were turned.
    """
    method = METHODS.get(opts.method)
    if method is None:
        _unknown(opts.method)
    pin = _pin(robot, T) if free_spin else None
    if pin is None:
        out = method(robot, T, s, speed, opts, scene)
        return replace(out, stats={**out.stats, "spin": "reference" if free_spin else "given"})
    return _turned(robot, T, pin, method(pinned_robot(robot, pin), T, s, speed, opts, scene))


def refine(
    robot: Robot,
    T: np.ndarray,
    s: np.ndarray,
    speed: np.ndarray,
    opts: RedundancyOptions,
    base: RedundancyResult,
    scene=None,
    *,
    within: tuple[tuple[float, float], ...] | None = None,
) -> RedundancyResult:
    """The ``speed`` method's NLP stage on a ``qp`` result ``base`` of :func:`resolve` on the
    same poses ``T`` (as given, before a free spin turned them); ``within``: the arc-length
    ranges (m) to work on, see :func:`planner.redundancy.speed.refine_speed`."""
    pin = _pin(robot, T) if base.stats.get("spin") == "free" else None
    if pin is None:
        return refine_speed(robot, T, s, speed, opts, base, scene, within)
    out = refine_speed(pinned_robot(robot, pin), T, s, speed, opts, base, scene, within)
    return out if out is base else _turned(robot, T, pin, out)


def _turned(robot: Robot, T: np.ndarray, pin, out: RedundancyResult) -> RedundancyResult:
    """A pinned solve's result with the spin it implies and the turned poses (its fallback too:
    the spin depends on the redundancy, so each result has its own)."""
    phi = pinned_spin(robot, T, out.r, out.branch, pin)
    stats = {**out.stats, "spin": "free", "held_joint": robot.joint_names[pin.joint]}
    back = None if out.fallback is None else _turned(robot, T, pin, out.fallback)
    return replace(out, spin=phi, poses=rotate_about_z(T, phi), stats=stats, fallback=back)


def _pin(robot: Robot, T: np.ndarray):
    """The wrist pin of the spin at the stroke's first pose (tested at a few redundancy values,
    as one may have no solution there), or None when the spin is not the last joint alone."""
    if robot.redundancy is None:
        return wrist_pin(robot, T[0], None)
    lo, hi = robot.redundancy_range
    for r in np.linspace(lo, hi, 8, endpoint=robot.redundancy != "arm_angle"):
        pin = wrist_pin(robot, T[0], float(r))
        if pin is not None:
            return pin
    return None


def _unknown(name: str) -> None:
    from robots.errors import InputError

    names = list(METHODS)
    raise InputError(
        f"unknown redundancy method {name!r}; expected {', '.join(names[:-1])} or {names[-1]}",
        where="redundancy",
    )

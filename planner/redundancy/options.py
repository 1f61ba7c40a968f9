"""What the redundancy resolution is told and what it returns, and the rules it shares.

``RedundancyOptions`` (the method and its weights, per metre of path), ``RedundancyResult`` (the
joint path of one stroke on its held branch, with the redundancy and the indicators), and the
constants of the jump rule and of the finite difference dq/dr.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: A joint moving faster than this along the path (rad or m per metre of path) between two
#: samples is a jump (a branch flip or a singular passage).  assumption: 50 rad/m is 5 rad/s at a
#: slow 0.1 m/s spray speed, beyond the joint speed of any spray robot.
JUMP_RATE = 50.0
#: Smallest change counted as a jump (rad), so that dense sampling never flags noise.
JUMP_MIN = 0.02
#: Finite-difference step for dq/dr (rad or m); see robots.indicators.REDUNDANCY_FD_STEP.
FD_STEP = 1e-6


@dataclass(frozen=True)
class RedundancyOptions:
    """Options of the redundancy resolution (weights are per metre of path).

    Attributes
    ----------
    method : str
        ``"speed"`` (the default: ``qp`` then the NLP on its slow windows), ``"qp"``,
        ``"relay"`` or ``"fixed"`` (the baselines).
    solver : str
        QP backend (``solvers.qp.BACKENDS``).
    w_indicator : float
        Weight of sum_i J_i^4 per metre (J_i squared residuals, so large values dominate).
    w_rate : float
        Weight of (dr/ds)^2 per metre.
    w_accel : float
        Weight of (d2r/ds2)^2 per metre.
    iterations : int
        Sequential-QP re-linearisations.
    trust : float
        Trust region on the change of r per iteration (rad or m).
    limit_margin : float
        Distance kept from joint position limits (rad or m).
    grid : int
        Redundancy values of the dynamic programme's grid.
    stages : int
        Largest number of samples used by the dynamic programme.
    knot_spacing : float
        Distance between the QP's redundancy knots along the stroke (m).
    dp_spacing : float
        Smallest distance between the dynamic programme's stages (m).
    clearance_margin, clearance_influence : float
        With a collision scene: every link / gun-body pair closer than the influence distance
        gets a linearised row ``d + dd/dr delta >= margin`` (m).
    fixed_value : float | None
        r of the ``fixed`` method (None: the robot's home value, or the best arm angle).
    relay_probe : float | None
        dq7 of the relay (None: 1 mm for a rail, 0.01 rad for the arm angle). assumption.
    relay_speed : float | None
        Constant speed of the relay (None: the rail's ``relay_speed``, 0.5 rad/s for psi).
    relay_accel : float
        How fast the relay's drive reaches its speed command for the arm angle (rad/s^2).
    w_elastic : float
        Cost of violating a (linearised) limit row: the rows are elastic so that every QP is
        feasible, and a remaining violation names the samples where the limit cannot be met.
    soft_threshold, w_excess : float
        Above ``soft_threshold`` an indicator also costs ``w_excess (J - soft)^2`` per metre,
        so the QP pushes hardest on the largest indicators. assumption: 0.7 (just below the
        seed's thresholds J_th = 0.7..0.8) and 1e4.
    spin : str | float
        The spin about the spray axis (``planner.redundancy.spin``): ``"free"`` (a round gun: the
        planner chooses it), ``"fixed"`` (TCP x across the stroke, a flat fan held across) or an
        angle (rad) of TCP x from the stroke direction. assumption: ``"free"``.
    """

    method: str = "speed"  # assumption: the method that holds the spray speed (issue 12)
    solver: str = "proxqp"
    w_indicator: float = 1.0  # assumption
    w_rate: float = 1e-2  # assumption
    w_accel: float = 1e-3  # assumption
    iterations: int = 6  # assumption: the SQP settles in a few re-linearisations
    trust: float = 0.5  # rad or m, assumption
    limit_margin: float = 1e-3  # assumption: 1 mrad (1 mm) from a hard limit
    grid: int = 48  # assumption: 7.5 deg steps of the arm angle
    stages: int = 160  # assumption
    knot_spacing: float = 0.02  # m, assumption: the redundancy varies slowly along a stroke
    dp_spacing: float = 0.01  # m, assumption: the coarse start needs no finer stages
    clearance_margin: float = 0.02  # m, assumption: links and gun body keep 20 mm from obstacles
    clearance_influence: float = 0.10  # m, assumption: rows for pairs closer than 100 mm
    fixed_value: float | None = None
    relay_probe: float | None = None
    relay_speed: float | None = None
    relay_accel: float = 2.0  # rad/s^2 for the arm angle; assumption (a rail uses its own limit)
    soft_threshold: float = 0.7  # assumption, see the docstring
    w_elastic: float = 1e3  # assumption, see build_qp
    w_excess: float = 1e4  # assumption, see the docstring
    spin: str | float = "free"  # assumption, see the docstring


@dataclass(frozen=True)
class RedundancyResult:
    """Per-sample outcome of the redundancy resolution of one stroke.

    Attributes
    ----------
    q : np.ndarray
        (N, dof) joint values, continuous along the stroke (NaN rows where infeasible).
    r : np.ndarray | None
        (N,) redundancy values (rad or m); None for a robot without redundancy.
    branch : int
    feasible : bool
    failure : dict | None
        ``{"sample": k, "s": s_k, "reason": text}`` for the first sample that fails.
    indicators : np.ndarray
        (N, K) one column per indicator of ``robots.indicators.INDICATORS`` (J1..J4).
    stats : dict
        ``iterations``, ``qp_time_s``, ``time_s`` and similar.
    spin : np.ndarray | None
        (N,) spin about the spray axis (rad) the method added to the poses it was given (free
        spin), else None.
    poses : np.ndarray | None
        (N, 4, 4) the poses the joint path follows when the method turned them (free spin).
    fallback : RedundancyResult | None
        A result to use instead when this one cannot be timed within the limits (the ``speed``
        method's QP result), else None.
    """

    q: np.ndarray
    r: np.ndarray | None
    branch: int
    feasible: bool
    failure: dict | None
    indicators: np.ndarray
    stats: dict = field(default_factory=dict)
    spin: np.ndarray | None = None
    poses: np.ndarray | None = None
    fallback: RedundancyResult | None = None

"""Tolerances of the checker: the only slack it allows on a limit or between two columns (SI).

Finite-difference tolerances (why there is no O(dt^2) slack on the limits)
--------------------------------------------------------------------------
For samples of a trajectory whose (k-1)-th derivative is absolutely continuous, the k-th divided
difference times k! is a weighted *average* of the k-th derivative over the stencil
(Hermite-Genocchi: the weights are a B-spline, non-negative, summing to 1).  So
``|k! q[t_i..t_i+k]| <= max |q^(k)|`` exactly, on any time grid, whatever dt: if a divided
difference exceeds a limit, no C^(k-1) motion through these samples keeps that limit.  The O(dt^2)
error of a finite difference matters only when it is *compared with* a given derivative (the
consistency checks); there the bounds follow from the jerk limit (Peano kernel of the trapezoid
rule):

* ``|dq - h (qd_i + qd_i+1) / 2| <= h^3 j_max / 12`` (qd has a bounded second derivative, the jerk);
* ``|dqd - h (qdd_i + qdd_i+1) / 2| <= h^2 j_max / 4`` (qdd is Lipschitz with constant j_max).

At 250 Hz with j_max = 60 rad/s^3 these are 3.2e-7 rad and 2.4e-4 rad/s: a qd off by more than
h^2 j_max / 6 (1.6e-4 rad/s) or a qdd off by more than h j_max / 2 (0.12 rad/s^2) is found.  The
bounds assume the jerk limit, so intervals where the given qdd of any joint already exceeds it
(a jerk violation: the trajectory is unsafe there anyway) are not judged for consistency.  On
top of the bounds the only slack is floating-point noise: :data:`LIMIT_RTOL` relative on every
limit, :data:`FD_NOISE` (per sample, scaled by the largest |q|) propagated through the differences
(2^k FD_NOISE (1 + max|q|) / h^k for the k-th difference).
"""

from __future__ import annotations

__all__ = [
    "LIMIT_RTOL",
    "POSITION_ATOL",
    "FD_NOISE",
    "TIME_RTOL",
    "CONSISTENCY_MARGIN",
    "CONSISTENCY_ATOL",
    "PATH_TOL",
    "BLEND_RADIUS",
    "MAX_SEARCH_SEGMENT",
]

#: Relative slack on every limit (rounding of the planner's own arithmetic). assumption: 1e-6.
LIMIT_RTOL = 1e-6
#: Absolute slack on the position limits, rad or m. assumption: 1e-9 (rounding only).
POSITION_ATOL = 1e-9
#: Floating-point noise of one sample of q (relative to 1 + max|q|). assumption: 1e-12, ~5000 ulp.
FD_NOISE = 1e-12
#: Relative tolerance on the time step (the text keeps 17 digits). assumption: 1e-6.
TIME_RTOL = 1e-6
#: Factor on the trapezoid error bounds of the consistency checks (rounding). assumption: 1.01.
CONSISTENCY_MARGIN = 1.01
#: Absolute floor of the consistency checks, rad (m) and rad/s (m/s). assumption: 1e-8, two
#: orders below a 23-bit encoder's step (7.5e-7 rad) and above the ~1e-9 at which Ruckig meets
#: its target state.
CONSISTENCY_ATOL = 1e-8
#: TCP distance from the waypoint path, m. assumption: 1 mm, well under a spray spot's size.
PATH_TOL = 1e-3
#: Largest blend radius the path may use at a corner, m. assumption: the planner's default 10 mm.
BLEND_RADIUS = 0.010
#: Segments of the TCP polyline longer than this are not searched for waypoint visits, m
#: (a jump of 0.1 m between two samples is far beyond any velocity limit). assumption.
MAX_SEARCH_SEGMENT = 0.1

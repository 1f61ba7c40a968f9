"""Feasible arm-angle intervals of the SRS arm: where one IK branch respects joint limits.

What enters: one flange pose (DH base frame, m), joint limits (rad) and a branch index.  What
leaves: sorted, disjoint closed psi intervals (rad).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from robots.errors import InputError, PoseError
from robots.srs_core import (
    SRS_SPLITS,
    _assemble_np,
    _NumpyOps,
    _post,
    _pre,
    _rot_components,
    fits_limits,
    split_within_limits,
)
from robots.srs_geometry import SRSGeometry, _as_pose, _check_geom

__all__ = ["psi_intervals"]

# assumption: psi grid size of psi_intervals (2048 cells over 2 pi, ~3.1e-3 rad each).
_PSI_GRID = 2048


def psi_intervals(
    geom: SRSGeometry, T: Any, lower: Any, upper: Any, branch: int, tol: float = 1e-9
) -> list[tuple[float, float]]:
    """Arm-angle intervals where one IK branch exists and respects joint limits, for ONE pose.

    A dense grid of ``_PSI_GRID + 1`` arm angles over [-pi, pi] is evaluated with the seed's
    psi-independent A/B/C matrices (eqs. 29-31) computed once; each feasibility change is then
    located by bisection to ``tol``.  Features narrower than one grid cell (~3e-3 rad) can be
    missed.  Returned endpoints are on the feasible side of each boundary (within ``tol``).  A
    feasible set that wraps through psi = +-pi is returned as two pieces ending at -pi and pi
    (a zero-length piece at one end, already covered at the other, is dropped).

    Parameters
    ----------
    geom
        Link lengths.
    T
        Flange pose in the DH base frame, shape (4, 4) (m).
    lower, upper
        Joint limits, shape (7,) (rad); an angle fits when it or it -+ 2 pi lies within them, and a
        singular split (sin q2 = 0, sin q6 = 0) is chosen within them, as :meth:`Robot.ik` does.
    branch
        Branch index 0..7 (``4*b2 + 2*b4 + b6``).
    tol
        Bisection tolerance on psi (rad), > 0.

    Returns
    -------
    list of (float, float)
        Sorted, disjoint closed intervals ``(psi_lo, psi_hi)`` (rad), possibly empty.
    """
    g = _check_geom(geom)
    Ta = _as_pose(T)
    if Ta.shape != (4, 4):
        raise PoseError(f"expected one pose of shape (4, 4), found shape {Ta.shape}", where="T")
    lo, hi = _check_limits(lower, upper)
    _check_branch_and_tol(branch, tol)
    br = int(branch)
    R, p = _rot_components(Ta)
    valid, elbows = _pre(_NumpyOps, g, R, p)
    if not bool(valid):
        return []

    def feasible(ps: np.ndarray) -> np.ndarray:
        pairs = _post(_NumpyOps, elbows, np.sin(ps), np.cos(ps), R)
        q = split_within_limits(_assemble_np(pairs, ps.shape)[..., br, :], lo, hi, SRS_SPLITS)
        return np.all(fits_limits(q, lo, hi), axis=-1)  # as Robot.ik reads them (2 pi shifts)

    grid = np.linspace(-math.pi, math.pi, _PSI_GRID + 1)
    f = feasible(grid)
    if not np.any(f):
        return []
    if np.all(f):
        return [(-math.pi, math.pi)]
    change = np.flatnonzero(f[1:] != f[:-1])  # boundary inside (grid[k], grid[k+1])
    good = _bisect_boundaries(feasible, grid, f, change, tol)
    return _runs(f, change, good, tol)


def _check_limits(lower: Any, upper: Any) -> tuple[np.ndarray, np.ndarray]:
    """Joint limits as float arrays of shape (7,) (rad), lower <= upper."""
    lo = np.asarray(lower, dtype=float)
    hi = np.asarray(upper, dtype=float)
    for name, arr in (("lower", lo), ("upper", hi)):
        if arr.shape != (7,) or np.any(np.isnan(arr)):
            raise InputError(
                f"expected shape (7,) without NaN (rad), found shape {arr.shape}", where=name
            )
    if np.any(lo > hi):
        raise InputError(
            f"expected lower <= upper for every joint, found lower={lo.tolist()}, "
            f"upper={hi.tolist()}",
            where="lower",
        )
    return lo, hi


def _check_branch_and_tol(branch: Any, tol: Any) -> None:
    """A branch index 0..7 and a positive finite bisection tolerance (rad)."""
    if (
        isinstance(branch, bool)
        or not isinstance(branch, (int, np.integer))
        or not 0 <= int(branch) <= 7
    ):
        raise InputError(f"expected an integer branch in 0..7, found {branch!r}", where="branch")
    if not (isinstance(tol, (int, float)) and math.isfinite(tol) and tol > 0.0):
        raise InputError(f"expected a positive finite tolerance in rad, found {tol!r}", where="tol")


def _bisect_boundaries(
    feasible: Callable[[np.ndarray], np.ndarray],
    grid: np.ndarray,
    f: np.ndarray,
    change: np.ndarray,
    tol: float,
) -> np.ndarray:
    """The feasible side (rad) of each boundary inside (grid[k], grid[k+1]), k in ``change``."""
    good = np.where(f[change], grid[change], grid[change + 1])
    bad = np.where(f[change], grid[change + 1], grid[change])
    for _ in range(200):  # halving from ~3e-3 rad; the cap only guards against tol < ulp(psi)
        if np.max(np.abs(good - bad)) <= tol:
            break
        mid = 0.5 * (good + bad)
        fm = feasible(mid)
        good = np.where(fm, mid, good)
        bad = np.where(fm, bad, mid)
    return good


def _runs(
    f: np.ndarray, change: np.ndarray, good: np.ndarray, tol: float
) -> list[tuple[float, float]]:
    """The feasible intervals from the grid flags ``f`` and the boundaries ``good`` (rad)."""
    # Assemble runs: a run starts at -pi or at a rising boundary, ends at a falling one or pi.
    starts: list[float] = [-math.pi] if f[0] else []
    ends: list[float] = []
    for k, b in zip(change.tolist(), good.tolist()):
        if f[k]:
            ends.append(b)
        else:
            starts.append(b)
    if f[-1]:
        ends.append(math.pi)
    iv = [(float(a), float(b)) for a, b in zip(starts, ends)]
    # psi = -pi and pi are the same arm angle: drop a zero-length end piece already covered by
    # the interval at the other end.
    if len(iv) >= 2 and iv[-1][1] == math.pi and iv[0][0] == -math.pi:
        if iv[0][1] + math.pi <= tol:
            iv = iv[1:]
        elif math.pi - iv[-1][0] <= tol:
            iv = iv[:-1]
    return iv

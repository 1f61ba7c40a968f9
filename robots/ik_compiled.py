"""The compiled (numba) path of ``Robot.ik`` / ``ik_all`` / ``ik_branch`` for SRS, UR and OPW arms.

What enters: world <- TCP poses (..., 4, 4) (m) as float64 arrays, the redundancy (arm angle rad
or rail m) and a robot's constants packed once by :func:`pack` (mount, tool, rail axis, family
lengths, limits, singular splits).  What leaves: the same joint values as the numpy reference
path ``Robot._solve_reference`` (rad, rail m; NaN rows where a branch is missing or outside the
limits), one pose per loop iteration without temporaries, or ``None`` from :func:`solve` when
the call is not one the kernels take (other families, other dtypes, bad input): the caller then
runs the reference, which also raises every input error with its message.

Why: a single ``Robot.ik`` call cost ~270 us in numpy (checks, 4x4 products, limit passes over
arrays of 8 rows) against a few us of arithmetic, and the batched path made ~10 passes over
memory (issue 17; measured with ``python -m benchmarks.bench_ik``).  The kernels compile on the
first call of a process unless numba's cache (``cache=True``, ``__pycache__``) holds them.

``SPRAYPLAN_IK=numpy`` in the environment turns the compiled path off (reference only).
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np
from numba import njit

from robots.ik_kernels_6r import opw_pose, ur_pose
from robots.ik_kernels_base import limit_rows, matmul4, pose_ok
from robots.ik_kernels_srs import srs_pose

__all__ = ["ENABLED", "pack", "solve", "solve_one"]

#: Whether the compiled path is used (``SPRAYPLAN_IK=numpy`` turns it off).
ENABLED = os.environ.get("SPRAYPLAN_IK", "").strip().lower() != "numpy"

SRS, UR, OPW = 1, 2, 3
#: Rows of the packed constants (each 16 wide): header (family, dof, arm dof, redundancy kind,
#: splits, pinned flag, pin value), mount^-1, tool^-1, rail axis, family parameters, lower,
#: upper, revolute flags, singular splits (a, m, b, sign) x 4.
_HEAD, _MOUNT, _TOOL, _RAIL, _GEOM, _LO, _HI, _REV, _SPLIT = range(9)
_WIDTH = 16
_EMPTY = np.empty((0, 0))


def _family_of(robot: Any) -> tuple[int, list[float]] | None:
    """Family code and parameter list of the robot's arm, or None (no compiled kernel)."""
    from robots.families import OPWArm, SRSArm, URArm

    arm = robot.arm.unpinned()
    if type(arm) is SRSArm and robot.rail is None:
        g = arm.geom
        return SRS, [g.l_bs, g.l_se, g.l_ew, g.l_wt]
    if type(arm) is URArm:
        g = arm.geom
        return UR, [g.d1, g.a2, g.a3, g.d4, g.d5, g.d6, *g.offsets]
    if type(arm) is OPWArm:
        g = arm.geom
        return OPW, [g.a1, g.a2, g.b, g.c1, g.c2, g.c3, g.c4, g.psi3, g.k]
    return None


def pack(robot: Any) -> np.ndarray | None:
    """The robot's constants as one (9, 16) float64 array for the kernels, or None.

    None when the compiled path is off, or for a family without a kernel (PUMA, numerical URDF
    arms, an SRS arm on a rail), more than 16 joints or more than 4 singular splits.  An arm
    whose last joint is pinned (:attr:`robots.arm.ArmKinematics.pinned_last`) runs its family's
    kernel with that joint set to the pin before the splits and limits, as the reference does;
    its own ``singular_splits`` are packed (the wrapper's, not the family's).
    """
    fam = _family_of(robot) if ENABLED else None
    splits = tuple(robot.arm.singular_splits)
    if fam is None or robot.dof > _WIDTH or len(splits) > 4 or robot.arm.n_branches != 8:
        return None
    code, geom = fam
    red = 0 if robot.redundancy is None else (2 if robot.rail is not None else 1)
    P = np.zeros((9, _WIDTH))
    P[_HEAD, :5] = (code, robot.dof, robot.arm_dof, red, len(splits))
    pin = robot.arm.pinned_last
    if pin is not None:
        P[_HEAD, 5:7] = (1.0, float(pin))
    P[_MOUNT] = robot._mount_inv.reshape(-1)
    P[_TOOL] = robot._tool_inv.reshape(-1)
    if robot.rail is not None:
        P[_RAIL, :3] = robot.rail.axis
    P[_GEOM, : len(geom)] = geom
    P[_LO, : robot.dof] = robot.lower
    P[_HI, : robot.dof] = robot.upper
    P[_REV, : robot.dof] = robot.revolute
    for k, split in enumerate(splits):
        P[_SPLIT, 4 * k : 4 * k + 4] = split
    return P


@njit(cache=True)
def _unpack(P: np.ndarray):
    """Mount^-1 and tool^-1 (4, 4), family parameters, limits, revolute flags and splits."""
    dof = int(P[0, 1])
    M = np.empty((4, 4))
    Tl = np.empty((4, 4))
    for i in range(4):
        for j in range(4):
            M[i, j] = P[1, 4 * i + j]
            Tl[i, j] = P[2, 4 * i + j]
    geom = P[4].copy()
    lower = P[5, :dof].copy()
    upper = P[6, :dof].copy()
    rev = P[7, :dof] > 0.5
    ns = int(P[0, 4])
    splits = np.empty((ns, 4))
    for k in range(ns):
        for c in range(4):
            splits[k, c] = P[8, 4 * k + c]
    return M, Tl, geom, lower, upper, rev, splits


@njit(cache=True)
def _pose_rows(T, n, r, P, C, branch, limits, W, buf, wk, out) -> None:
    """Pose ``T[n]``: base target, the family's 8 branches, rail column, splits and limits into
    ``out[n]`` (rows, dof): the 8 branches, or with ``branch >= 0`` that one (1 row).

    ``C`` the unpacked constants (:func:`_unpack`); ``W`` (4, 4, 4), ``buf`` (8, 8) and ``wk``
    (64,) workspaces.
    """
    M, Tl, geom, lower, upper, rev, splits = C
    code = int(P[0, 0])
    dof = int(P[0, 1])
    n_arm = int(P[0, 2])
    red = int(P[0, 3])
    Tw, Tf, Tb, Tr = W[0], W[1], W[2], W[3]
    for i in range(4):
        for j in range(4):
            Tw[i, j] = T[n, i, j]
    matmul4(Tw, Tl, Tf)  # T_flange = T tool^-1
    if red == 2:  # base^-1 = mount^-1 rail(r)^-1, rail(r)^-1 = translation by -r axis
        for i in range(4):
            for j in range(4):
                Tr[i, j] = 1.0 if i == j else 0.0
        for i in range(3):
            Tr[i, 3] = -(r * P[3, i])
        matmul4(M, Tr, Tw)
        matmul4(Tw, Tf, Tb)
    else:
        matmul4(M, Tf, Tb)
    if code == 1:
        srs_pose(geom, Tb, r, buf, wk)
    elif code == 2:
        ur_pose(geom, Tb, buf, wk, Tw)
    else:
        opw_pose(geom, Tb, buf, wk, Tw)
    pinned = P[0, 5] > 0.5
    o = out[n]
    for k in range(o.shape[0]):
        b = k if branch < 0 else branch
        for j in range(n_arm):
            o[k, j] = buf[b, j]
        if pinned and not np.isnan(o[k, n_arm - 1]):  # the reference's pin, before the limits
            o[k, n_arm - 1] = P[0, 6]
        if red == 2:
            o[k, dof - 1] = r
    if limits:
        limit_rows(o, lower, upper, rev, splits)


@njit(cache=True)
def solve_batch(T, r, P, branch, limits, out) -> int:
    """Poses T (N, 4, 4), redundancy r (N,), into out (N, rows, dof); -1, or the first bad pose."""
    C = _unpack(P)
    W = np.empty((4, 4, 4))
    buf = np.empty((8, 8))
    wk = np.empty(64)
    for n in range(T.shape[0]):
        if not pose_ok(T, n):
            return n
        _pose_rows(T, n, r[n], P, C, branch, limits, W, buf, wk, out)
    return -1


@njit(cache=True)
def solve_one(T, r, P, branch, limits):
    """``Robot.ik`` of one pose (1, 4, 4): the solutions within limits (k, dof), branch order.

    ``branch`` (-1) and ``limits`` (True) are arguments, not constants, so that the kernels are
    compiled for the same types as :func:`solve_batch` (once, not twice).  A (0, 0) array when
    the pose fails the checks (the caller runs the reference then).
    """
    if not pose_ok(T, 0):
        return np.empty((0, 0))
    dof = int(P[0, 1])
    rows = np.empty((1, 8, dof))
    W, buf, wk = np.empty((4, 4, 4)), np.empty((8, 8)), np.empty(64)
    _pose_rows(T, 0, r, P, _unpack(P), branch, limits, W, buf, wk, rows)
    out = np.empty((8, dof))
    keep = 0
    for k in range(8):
        ok = True
        for j in range(dof):
            if np.isnan(rows[0, k, j]):
                ok = False
        if ok:
            for j in range(dof):
                out[keep, j] = rows[0, k, j]
            keep += 1
    return out[:keep].copy()


def _redundancy(P: np.ndarray, redundancy: Any, batch: tuple[int, ...]) -> np.ndarray | None:
    """The redundancy as a float64 (N,) array for the batch, or None (the reference decides)."""
    kind = P[0, 3]
    n = 1
    for s in batch:
        n *= s
    if kind == 0:
        return np.zeros(n) if redundancy is None else None
    if type(redundancy) is float or isinstance(redundancy, np.floating):
        x = float(redundancy)
        return np.full(n, x) if np.isfinite(x) else None
    if type(redundancy) is int:
        return np.full(n, float(redundancy))
    if type(redundancy) is np.ndarray and redundancy.dtype == np.float64:
        if redundancy.shape == batch:
            r = redundancy.reshape(n)
        elif redundancy.ndim == 0:
            r = np.full(n, redundancy[()])
        else:
            return None
        return np.ascontiguousarray(r) if np.isfinite(r).all() else None
    return None


def solve(P: np.ndarray, T: Any, redundancy: Any, branch: int | None, limits: bool):
    """The compiled ``Robot._solve``, or None when the reference must run instead."""
    if type(T) is not np.ndarray or T.dtype != np.float64 or T.ndim < 2 or T.shape[-2:] != (4, 4):
        return None
    batch = T.shape[:-2]
    r = _redundancy(P, redundancy, batch)
    if r is None or r.size == 0:
        return None
    flat = np.ascontiguousarray(T.reshape(-1, 4, 4))
    dof = int(P[0, 1])
    rows = 8 if branch is None else 1
    out = np.empty((flat.shape[0], rows, dof))
    if solve_batch(flat, r, P, -1 if branch is None else branch, limits, out) >= 0:
        return None
    if branch is None:
        return out.reshape(batch + (8, dof))
    return out.reshape(batch + (dof,))


def single(P: np.ndarray, T: Any, redundancy: Any) -> np.ndarray | None:
    """The compiled ``Robot.ik`` of one (4, 4) float64 pose, or None (the reference decides)."""
    if type(T) is not np.ndarray or T.shape != (4, 4) or T.dtype != np.float64:
        return None
    kind = P[0, 3]
    if kind == 0:
        if redundancy is not None:
            return None
        r = 0.0
    elif (
        type(redundancy) is float or type(redundancy) is int or isinstance(redundancy, np.floating)
    ):
        r = float(redundancy)
        if r - r != 0.0:  # NaN or Inf
            return None
    else:
        return None
    q = solve_one(T.reshape(1, 4, 4), r, P, -1, True)
    return None if q.shape[1] == 0 else q

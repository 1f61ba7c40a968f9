"""Branch indices of the closed-form families: validation and the per-bit selectors.

Every closed-form family (SRS, PUMA, UR) numbers its eight IK branches by three configuration
bits, ``branch = 4 b_a + 2 b_b + b_c``; the bits' meaning is the family's own (see its module).
A path follower holds one branch, so each family can also solve for one branch only.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from robots.errors import InputError

N_BRANCHES = 8  # three configuration bits

Selector = slice | list[int]


def check_branch(branch: object, n_branches: int = N_BRANCHES) -> int | None:
    """``None`` or a branch index ``0 .. n_branches - 1``; an :class:`InputError` otherwise."""
    if branch is None:
        return None
    if (
        isinstance(branch, bool)
        or not hasattr(branch, "__index__")
        or not 0 <= int(branch) < n_branches
    ):  # type: ignore[call-overload]
        raise InputError(
            f"expected a branch index 0..{n_branches - 1} or None, found {branch!r}", where="branch"
        )
    return int(branch)  # type: ignore[call-overload]


def bit_selectors(branch: object) -> tuple[Selector, Selector, Selector]:
    """Index selectors for the three bits ``(b_a, b_b, b_c)`` of ``branch``.

    ``None`` gives ``slice(None)`` three times (both values of every bit, the all-branch
    solve); an index gives one-element lists, which keep the bit's axis with length 1.
    """
    b = check_branch(branch)
    if b is None:
        return slice(None), slice(None), slice(None)
    return [(b >> 2) & 1], [(b >> 1) & 1], [b & 1]


def rows_on_pose(
    fk: Callable[[np.ndarray], np.ndarray],
    q: np.ndarray,
    T: np.ndarray,
    pos_tol: float,
    rot_tol: float,
) -> np.ndarray:
    """Boolean (..., B): which rows of ``q`` (..., B, n) reproduce ``T`` (..., 4, 4).

    ``fk`` maps rows to base <- flange poses (..., B, 4, 4); a row passes when the position is
    within ``pos_tol`` (m) and the rotation within ``rot_tol`` (rad) of its target.  NaN rows stay
    NaN through ``fk`` and fail.
    """
    with np.errstate(invalid="ignore"):
        diff = fk(q)[..., :3, :] - T[..., None, :3, :]
        sq = diff * diff
        pos2 = sq[..., 3].sum(axis=-1)
        fro2 = sq[..., :3].sum(axis=(-2, -1))
    # ||R1 - R2||_F = 2 sqrt(2) sin(angle / 2) for rotations: compare squares, no arcsin needed
    rot_lim = 2.0 * math.sqrt(2.0) * math.sin(0.5 * rot_tol)
    return (pos2 <= pos_tol**2) & (fro2 <= rot_lim**2)


def drop_rows_off_pose(
    fk: Callable[[np.ndarray], np.ndarray],
    q: np.ndarray,
    T: np.ndarray,
    pos_tol: float,
    rot_tol: float,
) -> None:
    """Set to NaN (in place) every row of ``q`` (..., B, n) that does not reproduce ``T``
    (:func:`rows_on_pose`)."""
    q[~rows_on_pose(fk, q, T, pos_tol, rot_tol)] = np.nan

"""Branch indices of the closed-form families: validation and the per-bit selectors.

Every closed-form family (SRS, PUMA, UR) numbers its eight IK branches by three configuration
bits, ``branch = 4 b_a + 2 b_b + b_c``; the bits' meaning is the family's own (see its module).
A path follower holds one branch, so each family can also solve for one branch only.
"""

from __future__ import annotations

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

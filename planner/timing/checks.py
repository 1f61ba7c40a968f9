"""Argument checks of the timing room and read-only copies of the arrays its records hold.

In: user values (arrays, scalars, evaluation times).  Out: finite float arrays of the expected
shape, or an :class:`~robots.errors.InputError` naming the argument.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robots.arrays import float_array
from robots.errors import InputError

FloatArray = NDArray[np.float64]

# assumption: times this close (s) to a segment end are treated as the end (rounding).
_T_TOL = 1e-9


def _float_array(value: ArrayLike, name: str, shape: tuple[int | None, ...]) -> FloatArray:
    """Return ``value`` as a finite float array of ``shape`` (None = any length) or raise."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(
            f"expected a numeric array of shape {_shape_text(shape)}, "
            f"found {type(value).__name__} ({exc})",
            where=name,
        ) from None
    if arr.ndim != len(shape) or any(n is not None and n != m for n, m in zip(shape, arr.shape)):
        raise InputError(f"expected shape {_shape_text(shape)}, found {arr.shape}", where=name)
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise InputError(
            f"expected finite values, found {arr[tuple(bad)]} at index "
            f"{tuple(int(b) for b in bad)}",
            where=name,
        )
    return arr


def _frozen(arr: ArrayLike) -> FloatArray:
    """A read-only float copy (records are frozen dataclasses: their arrays must not change)."""
    out = np.array(arr, dtype=float)
    out.flags.writeable = False
    return out


def _shape_text(shape: tuple[int | None, ...]) -> str:
    """Shape as text, 'n' for any length: (n, 6)."""
    inner = ", ".join("n" if n is None else str(n) for n in shape)
    return f"({inner},)" if len(shape) == 1 else f"({inner})"


def _positive_limits(value: ArrayLike, name: str, dof: int) -> FloatArray:
    arr = _float_array(value, name, (dof,))
    if np.any(arr <= 0.0):
        j = int(np.argmax(arr <= 0.0))
        raise InputError(f"expected limits > 0, found {arr[j]} for joint {j}", where=name)
    return arr


def _scalar(value: float, name: str, *, low: float = 0.0, strict: bool = True) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InputError(f"expected a number, found {value!r}", where=name) from None
    if not np.isfinite(x) or (x <= low if strict else x < low):
        rel = ">" if strict else ">="
        raise InputError(f"expected a finite number {rel} {low}, found {x}", where=name)
    return x


def _times(t: ArrayLike, duration: float, name: str = "t") -> FloatArray:
    """Validate evaluation times against [0, duration] and clip rounding overshoot."""
    arr = float_array(t, "expected an array of times (s), found {type}", where=name)
    if not np.all(np.isfinite(arr)):
        raise InputError("expected finite times (s), found a non-finite value", where=name)
    if arr.size and (arr.min() < -_T_TOL or arr.max() > duration + _T_TOL):
        raise InputError(
            f"expected times in [0, {duration:.9g}] s, found range "
            f"[{arr.min():.9g}, {arr.max():.9g}]",
            where=name,
        )
    return np.clip(arr, 0.0, duration)

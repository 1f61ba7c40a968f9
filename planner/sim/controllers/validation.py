"""Argument checks shared by the controllers: the control period and the command limits.

In: a period in s, a scalar or per-axis limit.  Out: checked floats, or an
:class:`~robots.errors.InputError` naming the argument.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robots.errors import InputError

FloatArray = NDArray[np.float64]


def check_period(h: float) -> float:
    """The control period ``h`` [s] as a finite positive float."""
    hh = float(h)
    if not np.isfinite(hh) or hh <= 0.0:
        raise InputError(f"expected a finite positive control period in s, found {h!r}", where="h")
    return hh


def command_limits(name: str, value: ArrayLike | None, n: int) -> FloatArray:
    """Per-axis symmetric command limit (``None``: unlimited, ``inf`` allowed), shape ``(n,)``."""
    if value is None:
        return np.full(n, np.inf)
    arr = np.asarray(value, dtype=float)
    if (
        arr.ndim > 1
        or (arr.ndim == 1 and arr.shape[0] not in (1, n))
        or np.any(np.isnan(arr))
        or np.any(arr <= 0)
    ):
        raise InputError(
            f"expected a positive scalar or ({n},) array (inf allowed), found {arr!r}", where=name
        )
    return np.array(np.broadcast_to(arr, (n,)), dtype=float)

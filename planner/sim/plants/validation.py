"""Argument checks and the encoder quantisation shared by the plants (and the controllers).

In: scalars or per-axis values as the user gives them.  Out: finite float vectors of one length
per axis, or an :class:`~robots.errors.InputError` naming the argument.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robots.errors import InputError

FloatArray = NDArray[np.float64]


def axis_vector(name: str, value: ArrayLike, n: int) -> FloatArray:
    """Broadcast a scalar or per-axis value to a finite float vector of length ``n``.

    Parameters
    ----------
    name
        Argument name used in the error message.
    value
        Scalar or array of shape ``(n,)``.
    n
        Number of axes.

    Returns
    -------
    numpy.ndarray
        Float array of shape ``(n,)`` (a fresh copy).

    Raises
    ------
    InputError
        If the value is not broadcastable to ``(n,)`` or not finite.
    """
    arr = np.asarray(value, dtype=float)
    if arr.ndim > 1 or (arr.ndim == 1 and arr.shape[0] not in (1, n)):
        raise InputError(
            f"expected a scalar or an array of shape ({n},), found shape {arr.shape}", where=name
        )
    if not np.all(np.isfinite(arr)):
        raise InputError(f"expected finite values, found {arr!r}", where=name)
    return np.array(np.broadcast_to(arr, (n,)), dtype=float)


def limit_vector(name: str, value: ArrayLike | None, n: int) -> FloatArray:
    """Per-axis positive limit; ``None`` or ``inf`` means unlimited."""
    if value is None:
        return np.full(n, np.inf)
    arr = np.asarray(value, dtype=float)
    if arr.ndim > 1 or (arr.ndim == 1 and arr.shape[0] not in (1, n)):
        raise InputError(
            f"expected a scalar or an array of shape ({n},), found shape {arr.shape}", where=name
        )
    if np.any(np.isnan(arr)) or np.any(arr <= 0.0):
        raise InputError(f"expected positive limits (inf allowed), found {arr!r}", where=name)
    return np.array(np.broadcast_to(arr, (n,)), dtype=float)


def positive_scalar(name: str, value: float) -> float:
    """``value`` as a finite positive float, else an InputError naming ``name``."""
    v = float(value)
    if not np.isfinite(v) or v <= 0.0:
        raise InputError(f"expected a finite positive number, found {value!r}", where=name)
    return v


def check_state(name: str, value: ArrayLike, n: int) -> FloatArray:
    """A copy of the state vector ``value`` (rad or rad/s), checked for shape ``(n,)`` and finiteness."""
    arr = np.asarray(value, dtype=float)
    if arr.shape != (n,):
        raise InputError(f"expected shape ({n},), found {arr.shape}", where=name)
    if not np.all(np.isfinite(arr)):
        raise InputError(f"expected finite values, found {arr!r}", where=name)
    return arr.copy()


def encoder_resolution(counts_per_rev: int | None) -> float | None:
    """Encoder resolution [rad per count] of ``counts_per_rev`` counts per joint revolution.

    ``None`` (no encoder model: the exact state is measured) stays ``None``.
    """
    if counts_per_rev is None:
        return None
    if int(counts_per_rev) != counts_per_rev or counts_per_rev <= 0:
        raise InputError(
            f"expected a positive integer, found {counts_per_rev!r}", where="counts_per_rev"
        )
    return 2.0 * np.pi / int(counts_per_rev)


def quantise(q: FloatArray, resolution: float | None) -> FloatArray:
    """``q`` rounded to the encoder ``resolution`` [rad per count]; a copy for ``None``."""
    if resolution is None:
        return q.copy()
    return np.round(q / resolution) * resolution


def sample_times(tt: FloatArray, too_few: str, non_finite: str) -> FloatArray:
    """``tt`` if it is a 1-D array of at least two finite times [s], else an InputError on ``t``.

    ``too_few`` (a ``str.format`` template with the field ``shape``) and ``non_finite`` are the
    caller's own messages.
    """
    if tt.ndim != 1 or tt.size < 2:
        raise InputError(too_few.format(shape=tt.shape), where="t")
    if not np.all(np.isfinite(tt)):
        raise InputError(non_finite, where="t")
    return tt

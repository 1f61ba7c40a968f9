"""One-dimensional filters in numpy, with the values of ``scipy.ndimage``'s ``mode="nearest"``.

The jerk-limited law (:mod:`planner.timing.jerk_law`) and the dynamic programme's start
(:mod:`planner.redundancy.dynamic_programme`) each need a running minimum and a smoothing by a
symmetric kernel.  ``scipy.ndimage`` has them, but importing it costs about 0.1 s, a twentieth
of a small plan on the command line.  These functions compute the same values, bit for bit:
- the running minimum is exact in any order;
- the symmetric correlation sums in ndimage's order (the centre times its weight, then the
  pairs from the outermost in).
``tests/test_filters1d.py`` holds them to scipy's on seeded random inputs.
"""

from __future__ import annotations

import numpy as np

__all__ = ["minimum_filter1d", "convolve_symmetric1d", "gaussian_filter1d"]


def _pad_nearest(x: np.ndarray, before: int, after: int) -> np.ndarray:
    """x (n,) with its first value repeated ``before`` times and its last ``after`` times."""
    return np.concatenate([np.full(before, x[0], x.dtype), x, np.full(after, x[-1], x.dtype)])


def minimum_filter1d(x: np.ndarray, size: int) -> np.ndarray:
    """Running minimum of x (n,) over ``size`` samples centred on each (``size // 2`` before),
    the ends extended by their nearest value: ``scipy.ndimage.minimum_filter1d(x, size,
    mode="nearest")``.  O(n) whatever the size (van Herk / Gil-Werman block minima)."""
    x = np.asarray(x)
    if size < 1:
        raise ValueError(f"expected size >= 1, found {size}")
    n = x.size
    if n == 0 or size == 1:
        return x.copy()
    before = size // 2
    xp = _pad_nearest(x, before, size - 1 - before)  # window i is xp[i : i + size]
    blocks = -(-xp.size // size)
    fill = np.inf if np.issubdtype(x.dtype, np.floating) else np.iinfo(x.dtype).max
    full = np.full(blocks * size, fill, dtype=x.dtype)
    full[: xp.size] = xp
    grid = full.reshape(blocks, size)
    prefix = np.minimum.accumulate(grid, axis=1).ravel()
    suffix = np.minimum.accumulate(grid[:, ::-1], axis=1)[:, ::-1].ravel()
    i = np.arange(n)
    return np.minimum(suffix[i], prefix[i + size - 1])


def convolve_symmetric1d(x: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """x (n,) correlated with a symmetric kernel of odd length (so convolved too), the ends
    extended by their nearest value: ``scipy.ndimage.convolve1d(x, weights, mode="nearest")``
    in its summation order.

    Raises
    ------
    ValueError
        ``weights`` of even length or not symmetric (ndimage sums those in another order).
    """
    x = np.asarray(x, dtype=float)
    w = np.asarray(weights, dtype=float)
    if w.size % 2 == 0 or not np.array_equal(w, w[::-1]):
        raise ValueError("expected a symmetric kernel of odd length")
    r, n = w.size // 2, x.size
    xp = _pad_nearest(x, r, r)
    out = xp[r : r + n] * w[r]
    for k in range(r, 0, -1):  # ndimage's order: the outermost pair first
        out += (xp[r - k : r - k + n] + xp[r + k : r + k + n]) * w[r - k]
    return out


def gaussian_filter1d(x: np.ndarray, sigma: float, truncate: float = 4.0) -> np.ndarray:
    """x (n,) smoothed by a Gaussian of ``sigma`` samples cut at ``truncate`` sigma, the ends
    extended by their nearest value: ``scipy.ndimage.gaussian_filter1d(x, sigma,
    mode="nearest")``."""
    if not sigma > 0:
        raise ValueError(f"expected sigma > 0, found {sigma}")
    radius = int(truncate * float(sigma) + 0.5)
    u = np.arange(-radius, radius + 1)
    phi = np.exp(-0.5 / (sigma * sigma) * u**2)
    return convolve_symmetric1d(x, phi / phi.sum())

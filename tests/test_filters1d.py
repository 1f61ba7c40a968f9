"""planner.timing.filters1d against scipy.ndimage (the oracle), bit for bit, mode "nearest"."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage

from planner.timing.filters1d import convolve_symmetric1d, gaussian_filter1d, minimum_filter1d


@pytest.mark.parametrize("seed", range(6))
def test_minimum_filter_is_ndimages(seed: int) -> None:
    rng = np.random.default_rng(seed)
    for _ in range(40):
        n = int(rng.integers(1, 2500))
        size = int(rng.integers(1, 3 * n + 2))  # windows longer than the data too
        x = rng.normal(size=n).cumsum()
        x[rng.random(n) < 0.1] = x[0]  # ties
        assert np.array_equal(
            minimum_filter1d(x, size), ndimage.minimum_filter1d(x, size, mode="nearest")
        )
        ranks = rng.permutation(n)  # integers, as the jerk law's ranks
        got = minimum_filter1d(ranks, size)
        assert got.dtype == ranks.dtype
        assert np.array_equal(got, ndimage.minimum_filter1d(ranks, size, mode="nearest"))


@pytest.mark.parametrize("seed", range(6))
def test_hann_smoothing_and_gaussian_are_ndimages(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    for _ in range(40):
        n = int(rng.integers(1, 3000))
        x = rng.normal(size=n).cumsum() * 10.0 ** rng.uniform(-3, 3)
        half = int(rng.integers(1, 400))
        k = np.hanning(2 * half + 3)[1:-1]
        k = k / k.sum()
        assert np.array_equal(convolve_symmetric1d(x, k), ndimage.convolve1d(x, k, mode="nearest"))
        sigma = float(rng.uniform(0.3, 60.0))
        assert np.array_equal(
            gaussian_filter1d(x, sigma), ndimage.gaussian_filter1d(x, sigma, mode="nearest")
        )


def test_bad_arguments_refused() -> None:
    x = np.arange(5.0)
    with pytest.raises(ValueError, match="symmetric kernel"):
        convolve_symmetric1d(x, np.array([0.2, 0.3, 0.5]))
    with pytest.raises(ValueError, match="symmetric kernel"):
        convolve_symmetric1d(x, np.array([0.5, 0.5]))
    with pytest.raises(ValueError, match="size >= 1"):
        minimum_filter1d(x, 0)
    with pytest.raises(ValueError, match="sigma > 0"):
        gaussian_filter1d(x, 0.0)

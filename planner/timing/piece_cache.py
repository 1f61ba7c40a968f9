"""Timed stroke pieces kept for reuse within one plan.

A plan times the same joint path more than once: the ``speed`` method times the qp plan's
strokes, then the refined ones, of which only the strokes the NLP changed differ; the corner
sizing times every stroke again in each trial, though it replans only some.  The time law of a
piece depends on its samples, its commanded speed, whether its ends fly, the joint limits and
the output rate only (``planner.timing.join``), so a piece whose inputs are the same bytes is
timed once and its law reused: the results are identical by construction.

The cache belongs to one plan (``planner.pipeline`` makes one per call) and holds at most
:data:`MAX_SAMPLES` samples, the least recently used dropped first.
"""

from __future__ import annotations

import hashlib
from collections import OrderedDict
from typing import Any

import numpy as np

#: Samples the cache holds at most (about 1 kB each with the piece's spline and time law).
#: assumption: 1e5, about 100 MB.
MAX_SAMPLES = 100_000


def piece_key(
    s: np.ndarray, q: np.ndarray, speed: float, ends: tuple[bool, bool], limits: Any, rate_hz: float
) -> bytes:
    """A digest of everything a piece's time law depends on: its arc lengths s (N,) m from the
    piece's start, joint values q (N, dof), commanded speed m/s, whether its (start, end) fly,
    the joint limits (velocity, acceleration, jerk) and the output rate Hz."""
    h = hashlib.blake2b(digest_size=20)
    for a in (s, q, limits.velocity, limits.acceleration, limits.jerk):
        h.update(np.ascontiguousarray(a, dtype=float).tobytes())
        h.update(str(np.shape(a)).encode())
    h.update(np.array([speed, rate_hz, *ends], dtype=float).tobytes())
    return h.digest()


class TimedPieces:
    """Least recently used store of timed pieces, keyed by :func:`piece_key`."""

    def __init__(self, max_samples: int = MAX_SAMPLES) -> None:
        self.max_samples = max_samples
        self._items: OrderedDict[bytes, tuple[Any, int]] = OrderedDict()
        self._samples = 0
        self.hits = 0
        self.misses = 0

    def get(self, key: bytes) -> Any | None:
        """The value stored under ``key`` (now the most recently used), or None."""
        found = self._items.get(key)
        if found is None:
            self.misses += 1
            return None
        self._items.move_to_end(key)
        self.hits += 1
        return found[0]

    def put(self, key: bytes, value: Any, samples: int) -> None:
        """Store ``value`` of a piece of ``samples`` samples, dropping the least recently used
        pieces beyond :attr:`max_samples` (a piece larger than that is not kept)."""
        if samples > self.max_samples or key in self._items:
            return
        self._items[key] = (value, samples)
        self._samples += samples
        while self._samples > self.max_samples:
            _, (_, n) = self._items.popitem(last=False)
            self._samples -= n

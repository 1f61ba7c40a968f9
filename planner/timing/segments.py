"""Segments laid end to end and sampled at the controller rate.

In: timed strokes (:class:`StrokeSegment`) and Ruckig moves, anything with a duration and
``sample(t) -> (q, qd, qdd)``.  Out: one :class:`SampledTrajectory` on the uniform grid
t_k = k / rate_hz, with the time span of every segment.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import NamedTuple, Protocol

import numpy as np
from numpy.typing import ArrayLike

#: Controller sampling rate (Hz): seed 000, Table 7 ("Control Sampling Rate (Hz) 250").
from planner.conventions import DEFAULT_RATE_HZ
from planner.timing.checks import _T_TOL, FloatArray, _scalar
from planner.timing.stroke_timing import StrokeTiming
from robots.errors import InputError

#: Joint rates (rad/s, rad/s^2; m/s, m/s^2) at or below which a held end is at rest (its exact
#: zeros, not the last Ruckig knot's round-off). assumption: 1e-9.
_REST = 1e-9


def _hold_rest(held: np.ndarray, qd: FloatArray, qdd: FloatArray) -> None:
    """Zero the rates of the held samples (past the end) when the end is at rest."""
    if held.any() and max(np.abs(qd[held]).max(), np.abs(qdd[held]).max()) <= _REST:
        qd[held] = 0.0
        qdd[held] = 0.0


class Segment(Protocol):
    """Anything with a duration (s) and ``sample(t) -> (q, qd, qdd)`` for local t in [0, duration]."""

    @property
    def duration(self) -> float: ...

    def sample(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]: ...


@dataclass(frozen=True, eq=False)
class StrokeSegment:
    """A timed stroke as a segment: q(s(t)), qd = q_s sd, qdd = q_ss sd^2 + q_s sdd.

    Attributes
    ----------
    timing
        The stroke's time law.
    q_of_s, q_s_of_s, q_ss_of_s
        Callables mapping arc lengths (M,) (m) to (M, dof): q (rad), dq/ds (rad/m),
        d2q/ds2 (rad/m^2).
    """

    timing: StrokeTiming
    q_of_s: Callable[[FloatArray], ArrayLike]
    q_s_of_s: Callable[[FloatArray], ArrayLike]
    q_ss_of_s: Callable[[FloatArray], ArrayLike]

    @property
    def duration(self) -> float:
        return self.timing.duration

    def sample(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Joint position, velocity, acceleration at local times ``t`` (s).

        Returns three arrays of shape ``t.shape + (dof,)``.
        """
        tt = np.asarray(t, dtype=float)
        flat = tt.ravel()
        s = self.timing.s_of_t(flat)
        sd = self.timing.sd_of_t(flat)[:, None]
        sdd = self.timing.sdd_of_t(flat)[:, None]
        q = np.asarray(self.q_of_s(s), dtype=float)
        q_s = np.asarray(self.q_s_of_s(s), dtype=float)
        q_ss = np.asarray(self.q_ss_of_s(s), dtype=float)
        shape = tt.shape + q.shape[-1:]
        return (
            q.reshape(shape),
            (q_s * sd).reshape(shape),
            (q_ss * sd * sd + q_s * sdd).reshape(shape),
        )


def stroke_segment(
    timing: StrokeTiming,
    q_of_s: Callable[[FloatArray], ArrayLike],
    q_s_of_s: Callable[[FloatArray], ArrayLike],
    q_ss_of_s: Callable[[FloatArray], ArrayLike],
) -> StrokeSegment:
    """Wrap a :class:`StrokeTiming` and the planner's q(s), q_s(s), q_ss(s) as a segment."""
    if not isinstance(timing, StrokeTiming):
        raise InputError(f"expected a StrokeTiming, found {type(timing).__name__}", where="timing")
    for name, fn in (("q_of_s", q_of_s), ("q_s_of_s", q_s_of_s), ("q_ss_of_s", q_ss_of_s)):
        if not callable(fn):
            raise InputError(f"expected a callable, found {type(fn).__name__}", where=name)
    return StrokeSegment(timing, q_of_s, q_s_of_s, q_ss_of_s)


def sample_times(duration: float, rate_hz: float = DEFAULT_RATE_HZ) -> FloatArray:
    """Times t_k = k / rate_hz (s), k = 0..n, the first n with n / rate_hz >= ``duration``.

    Every sample lies on the controller's grid (a controller streaming at a fixed rate cannot take
    a shorter last period): the last sample is the grid point at or after ``duration``, so up to
    one period past it (a remainder below 1e-9 s is absorbed: that grid point is the end).
    :func:`concatenate` holds the end state over that remainder (at rest after a move home).
    """
    dur = _scalar(duration, "duration", strict=False)
    rate = _scalar(rate_hz, "rate_hz")
    n = max(int(np.ceil(dur * rate - _T_TOL * rate)), 0)
    return np.arange(n + 1) / rate


class SampledTrajectory(NamedTuple):
    """Segments sampled on one global grid: t (K,) s; q, qd, qdd (K, dof); spans (S, 2) s."""

    t: FloatArray
    q: FloatArray
    qd: FloatArray
    qdd: FloatArray
    spans: FloatArray


def concatenate(segments: Sequence[Segment], rate_hz: float = DEFAULT_RATE_HZ) -> SampledTrajectory:
    """Lay segments end to end and sample them on t_k = k / rate_hz (every sample on the grid).

    Parameters
    ----------
    segments
        Non-empty sequence of objects with ``duration`` (s) and ``sample(t) -> (q, qd, qdd)``
        for local times ``t`` (M,), returning (M, dof) arrays.
    rate_hz
        Controller rate (Hz); default 250 Hz (seed 000, Table 7).

    Returns
    -------
    SampledTrajectory
        ``(t, q, qd, qdd, spans)``; ``spans[i] = [t_start, t_end]`` of segment i (s).  A sample
        at a junction time is taken from the later segment.  The last sample is the grid point
        at or after the end (:func:`sample_times`); the samples past the end (less than one
        period) hold the last segment's end state: at rest after a move home (a flying end,
        without a move home, keeps its end velocity, as its last row did before).
    """
    if len(segments) == 0:
        raise InputError("expected at least one segment, found none", where="segments")
    durations = np.array(
        [
            _scalar(getattr(seg, "duration", np.nan), f"segments[{i}].duration", strict=False)
            for i, seg in enumerate(segments)
        ]
    )
    ends = np.cumsum(durations)
    starts = ends - durations
    t = sample_times(float(ends[-1]), rate_hz)
    # segment of every sample: the later one at a junction, the last one at the very end
    idx = np.minimum(np.searchsorted(ends, t, side="right"), len(segments) - 1)
    outs: list[tuple[FloatArray, FloatArray, FloatArray] | None] = [None] * len(segments)
    dof = None
    for i, seg in enumerate(segments):
        sel = np.nonzero(idx == i)[0]
        if sel.size == 0:
            continue
        local = np.clip(t[sel] - starts[i], 0.0, durations[i])
        q, qd, qdd = (np.asarray(x, dtype=float) for x in seg.sample(local))
        if dof is None:
            dof = q.shape[-1]
        for name, arr in (("q", q), ("qd", qd), ("qdd", qdd)):
            if arr.shape != (sel.size, dof):
                raise InputError(
                    f"expected sample() to return ({sel.size}, {dof}) arrays, "
                    f"found {name} of shape {arr.shape}",
                    where=f"segments[{i}]",
                )
        outs[i] = (q, qd, qdd)
    assert dof is not None  # the last segment always holds the final sample
    q_all, qd_all, qdd_all = (np.empty((t.size, dof)) for _ in range(3))
    for i, o in enumerate(outs):
        if o is None:
            continue
        sel = idx == i
        q_all[sel], qd_all[sel], qdd_all[sel] = o
    _hold_rest(t > ends[-1] + _T_TOL, qd_all, qdd_all)
    return SampledTrajectory(t, q_all, qd_all, qdd_all, np.column_stack((starts, ends)))

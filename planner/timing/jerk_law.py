"""The jerk-limited stroke time law: TOPP-RA's path-speed profile smoothed where it changes.

In: a TOPP-RA :class:`~planner.timing.stroke_timing.StrokeTiming`, the stroke's joint spline
q(s) and its derivatives, the joint velocity, acceleration and jerk limits.  Out: a
:class:`SmoothStrokeTiming` whose s(t) is a C2 cubic spline, checked against every limit on a
dense time grid of the law itself (or the TOPP-RA law unchanged when it runs at constant speed
within the jerk limits).

The law is made in three steps (:func:`_smooth_time_law`):

1. The profile x(s) = sd^2 is TOPP-RA's, capped where the path's third derivative would break a
   jerk limit at constant speed.  At an end where the piece rests (a stop corner, or a stroke
   whose flying ends TOPP-RA could not time) the profile is held over a ramp and multiplied by
   the stop-and-go ramp's shape (sd ~ s^(2/3) from rest, the jerk bounded; timing.rest_law).
2. For each smoothing width (smallest first) the capped profile is smoothed (a running minimum,
   then a Hann window, so the result never exceeds it), s(t) is built through it and its joint
   velocity, acceleration and jerk, and the end states a Ruckig move must reach, are evaluated
   exactly on a dense grid (:func:`_law_excess`); the first law within every limit stands.
   Failing that, per width, the capped profile is lowered where a limit is exceeded, over the
   smoothing's reach, by the share that limit asks for (velocity ~ sd, acceleration ~ sd^2,
   jerk ~ sd^3), up to ``LOWERING_ROUNDS`` times; the fastest law within every limit stands.
3. When no width gives one, the law of the width that came closest is slowed down as a whole by
   a time dilation s_c(t) = s(c t): the joint velocity scales by c, the acceleration by c^2 and
   the jerk by c^3 exactly, so the c the dense check asks for meets every limit.  A smoothed law
   is never given up for TOPP-RA's, whose path acceleration steps and whose jerk is unbounded.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import CubicSpline

from planner.timing.checks import FloatArray
from planner.timing.stroke_timing import SLOW_RATIO, SlowSection, StrokeTiming

#: q(s) derivative of a joint spline: arc lengths (M,) (m) -> (M, dof).
PathDerivative = Callable[[FloatArray], FloatArray]

#: Widths (m) of the smoothing window tried on a stroke's path-speed profile. assumption.
SMOOTHING_WIDTHS = (0.01, 0.02, 0.04, 0.08, 0.16, 0.32)
#: Rounds of lowering the profile where the law breaks a limit, per width. assumption: 8 (each
#: round lowers every offending place by at least the factor it asks for).
LOWERING_ROUNDS = 8
#: Share of every limit the smoothed law leaves free: the dense check samples each knot interval
#: at both ends and its middle, where the rates are smooth polynomials of low degree.
#: assumption: 1e-3, far above what the extremes between the check points can add.
LAW_MARGIN = 1e-3
#: Factor on the lowering a limit asks for, so that a round overshoots a little. assumption: 0.95.
_LOWER_EXTRA = 0.95
#: Where each knot interval of s(t) is checked (fractions): just after its start, its middle,
#: just before its end (the path's third derivative steps at the knots, one-sided limits).
_CHECK_FRACTIONS = np.array([1e-6, 0.5, 1.0 - 1e-6])
#: Constant-speed jerk cap: share of the jerk limit left for q_sss sd^3. assumption: 90 %, the
#: rest for the speed changes.
_CAP_SHARE = 0.9
#: Time of a knot interval at a rest end, in units of its length over the speed at its other
#: end: between the trapezoid's 2 and the exact 3 of s ~ t^3 (see :func:`_law_of`). assumption.
_REST_INTERVAL = 2.5
#: Names of the limits, in the order of the rows of :class:`_Excess`.
_KINDS = ("velocity", "acceleration", "jerk")


@dataclass(frozen=True)
class SmoothStrokeTiming(StrokeTiming):
    """A stroke time law whose s(t) is a C2 cubic spline (see :func:`_smooth_time_law`)."""

    law: CubicSpline | None = None

    def s_of_t(self, t: ArrayLike) -> FloatArray:
        return np.clip(self.law(np.clip(t, 0.0, self.duration)), self.grid_s[0], self.grid_s[-1])

    def sd_of_t(self, t: ArrayLike) -> FloatArray:
        return np.maximum(self.law(np.clip(t, 0.0, self.duration), 1), 0.0)

    def sdd_of_t(self, t: ArrayLike) -> FloatArray:
        return self.law(np.clip(t, 0.0, self.duration), 2)


def _constant_speed(timing: StrokeTiming) -> bool:
    """The stroke runs at its commanded speed everywhere, flying start and end included."""
    v = timing.speed * (1.0 - 1e-9)
    return timing.min_speed_ratio > 1.0 - 1e-9 and timing.start_speed >= v and timing.end_speed >= v


@dataclass(frozen=True, eq=False)
class _Path:
    """The joint spline's derivatives q_s, q_ss, q_sss (callables, m -> (M, dof)) and the
    limits the law must keep (dof,) each, a share ``LAW_MARGIN`` inside the robot's."""

    d1: PathDerivative
    d2: PathDerivative
    d3: PathDerivative
    vlim: FloatArray
    alim: FloatArray
    jlim: FloatArray


@dataclass(frozen=True, eq=False)
class _Law:
    """s(t) through the profile ``xs`` = ``base`` times the rest ramps (m^2/s^2) at the samples:
    knot times ``grid_t`` (s), path speed ``sd`` there (m/s)."""

    base: FloatArray
    xs: FloatArray
    sd: FloatArray
    grid_t: FloatArray
    law: CubicSpline


@dataclass(frozen=True, eq=False)
class _Causes:
    """Why each sample of the lowered profile ``x`` (m^2/s^2) is below TOPP-RA's: ``kind`` (an
    index into ``_KINDS``, -1: it is not) and ``joint``."""

    x: FloatArray
    kind: np.ndarray
    joint: np.ndarray


@dataclass(frozen=True, eq=False)
class _Excess:
    """What the dense check of a law found.

    ``factor`` (M,): the largest share of the profile x at each sample that the limits allow
    there (1 where they hold), ``kind`` / ``joint`` (M,): the limit (index into ``_KINDS``) and
    joint that ask for it (-1 where they hold); ``bind_kind`` / ``bind_joint`` (M,): at every
    sample the limit and joint that would break first if the speed rose there;
    ``dilation``: the time dilation c <= 1 that meets every limit, ``binding`` the limit and
    joint that set it; ``sd_min``: the lowest path speed over the dense grid (m/s)."""

    factor: FloatArray
    kind: np.ndarray
    joint: np.ndarray
    bind_kind: np.ndarray
    bind_joint: np.ndarray
    dilation: float
    binding: tuple[int, int]
    sd_min: float

    @property
    def ok(self) -> bool:
        return self.dilation >= 1.0


def _smooth_time_law(
    timing: StrokeTiming,
    s: FloatArray,
    spline: CubicSpline,
    d1: PathDerivative,
    d2: PathDerivative,
    vlim: FloatArray,
    alim: FloatArray,
    jlim: FloatArray,
    rate_hz: float,
) -> StrokeTiming:
    """Make a TOPP-RA time law jerk-limited where its path speed is not constant (module notes).

    ``s`` (m) are the piece's samples (the joint spline's knots), ``d1``, ``d2`` its first two
    derivatives, the limits (dof,) the robot's; ``rate_hz`` is kept for the callers' signature.
    """
    if s.size < 5:
        return timing
    x_topp = np.interp(s, timing.grid_s, timing.grid_sd**2)  # exact: x is linear per interval
    d3 = spline.derivative(3)
    caps = (_CAP_SHARE * jlim / np.maximum(np.abs(d3(s)), 1e-12)) ** (2.0 / 3.0)
    cap = caps.min(axis=1)
    if _constant_speed(timing) and np.all(cap >= x_topp):
        return timing  # constant speed within the jerk limits: no switch, nothing to smooth
    keep = 1.0 - LAW_MARGIN
    path = _Path(d1, d2, d3, vlim * keep, alim * keep, jlim * keep)
    capped = cap < x_topp
    # why each sample of the capped profile is below TOPP-RA's: the jerk cap's joint, else -1
    start = _Causes(
        x=np.where(capped, cap, x_topp),
        kind=np.where(capped, _KINDS.index("jerk"), -1),
        joint=np.where(capped, caps.argmin(axis=1), -1),
    )
    ramp = _rest_ramps(timing, s, start.x, path)
    if ramp is not None:  # at a rest end the ramp shapes the profile: the base holds on to it
        start = replace(start, x=_held_over_ramps(start.x, ramp))
    ds = float(np.median(np.diff(s)))
    halves = [
        h for h in (int(round(w / ds)) for w in SMOOTHING_WIDTHS) if 1 <= h and 2 * h + 1 <= s.size
    ] or [(s.size - 1) // 2]  # a piece shorter than the smallest window: the widest it holds
    return _search(timing, s, path, start, halves, ramp)


def _search(
    timing: StrokeTiming,
    s: FloatArray,
    path: _Path,
    start: _Causes,
    halves: list[int],
    ramp: FloatArray | None,
) -> StrokeTiming:
    """Steps 2 and 3 of the module notes over the smoothing half widths ``halves`` (samples):
    the first law within the limits of the smoothing alone, else the fastest law of a lowered
    profile, else the closest law dilated."""
    first: list[tuple[_Law, _Excess] | None] = []
    for half in halves:  # smallest width first: its law follows TOPP-RA's most closely
        law = _law_of(s, _smoothed(start.x, half), ramp)
        excess = None if law is None else _law_excess(law, s, path)
        if law is not None and excess is not None and excess.ok:
            return _smooth_timing(timing, s, law, excess, start, half)
        first.append(None if law is None or excess is None else (law, excess))
    found, closest = None, None
    for half, tried in zip(halves, first):
        if tried is None:
            continue
        causes = _Causes(start.x.copy(), start.kind.copy(), start.joint.copy())
        law, excess = tried
        for _round in range(LOWERING_ROUNDS):
            if closest is None or excess.dilation > closest[1].dilation:
                closest = (law, excess, half)
            _lower(causes, law, excess, half)
            law = _law_of(s, _smoothed(causes.x, half), ramp)
            if law is None:
                break
            excess = _law_excess(law, s, path)
            if excess.ok:
                rank = (excess.sd_min, -float(law.grid_t[-1]))
                if found is None or rank > found[0]:
                    found = (rank, law, excess, causes, half)
                break
    if found is not None:
        return _smooth_timing(timing, s, *found[1:])
    if closest is None:
        return timing
    return _dilated(timing, s, path, closest, start, ramp)


def _lower(causes: _Causes, law: _Law, excess: _Excess, half: int) -> None:
    """Lower the profile ``causes.x`` in place where ``law`` breaks a limit, by the share of its
    profile the limit asks for (times ``_LOWER_EXTRA``) over the smoothing's reach (2 half
    samples either side, so that the smoothed dip is flat where the limit broke), and record
    the limit and joint."""
    from planner.timing.filters1d import minimum_filter1d

    reach = minimum_filter1d(excess.factor, 4 * half + 1)
    new = _LOWER_EXTRA * reach * law.base
    lower = (reach < 1.0) & (new < causes.x)
    # the cause of a lowered sample: that of the sample that asked for it (lowest within reach)
    order = np.argsort(excess.factor, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(order.size)
    src = minimum_filter1d(rank, 4 * half + 1)
    causes.x[lower] = new[lower]
    causes.kind[lower] = excess.kind[order[src[lower]]]
    causes.joint[lower] = excess.joint[order[src[lower]]]


def _smoothed(x: FloatArray, half: int) -> FloatArray:
    """A lower envelope of ``x``: a running minimum over 2 half + 1 samples, then a Hann window
    of the same width.  Every value is an average of values <= x there, so never above it."""
    from planner.timing.filters1d import convolve_symmetric1d, minimum_filter1d

    xm = minimum_filter1d(x, 2 * half + 1)
    k = np.hanning(2 * half + 3)[1:-1]
    return np.minimum(convolve_symmetric1d(xm, k / k.sum()), x)  # rounding only


def _law_of(s: FloatArray, base: FloatArray, ramp: FloatArray | None) -> _Law | None:
    """s(t) as a C2 cubic spline through the samples ``s`` (m) at the times the profile
    ``base`` (m^2/s^2) times the rest ``ramp`` gives, the end slopes the end speeds; None if the
    path speed reaches 0 anywhere but at a rest end.

    The knot times are the trapezoid rule in 1 / sd, but for an interval at a rest end, where
    the ramp's s grows as t^3 (sd ~ s^(2/3)): there the exact time is 3 ds / sd of its other
    end, at which the cubic through that interval with end slope 0 is at the edge of being
    monotone (any rounding makes s(t) overshoot the end and come back);
    ``_REST_INTERVAL`` ds / sd keeps it monotone, and the dense check judges the law.
    """
    xs = base if ramp is None else base * ramp
    sd = np.sqrt(np.maximum(xs, 0.0))
    rests = (ramp is not None and ramp[0] == 0.0, ramp is not None and ramp[-1] == 0.0)
    inner = sd[int(rests[0]) : sd.size - int(rests[1])]
    if inner.size == 0 or inner.min() <= 0.0:
        return None
    dt = 2.0 * np.diff(s) / (sd[1:] + sd[:-1])
    if rests[0]:
        dt[0] = _REST_INTERVAL * (s[1] - s[0]) / sd[1]
    if rests[1]:
        dt[-1] = _REST_INTERVAL * (s[-1] - s[-2]) / sd[-2]
    grid_t = np.concatenate([[0.0], np.cumsum(dt)])
    # the path acceleration is continuous, so the joint acceleration has no steps
    law = CubicSpline(grid_t, s, bc_type=((1, float(sd[0])), (1, float(sd[-1]))))
    return _Law(base, xs, sd, grid_t, law)


def _ramp_shape(r: FloatArray) -> FloatArray:
    """The squared speed of a rest ramp, from 0 at r = 0 to 1 at r >= 1 (r: path over the ramp's
    length): the stop-and-go ramp sd = V h(u), h = 3 u^2 - 2 u^3, s = d (2 u^3 - u^4) for
    u = t / T in [0, 1] (timing.rest_law), as h(u)^2 at the u where 2 u^3 - u^4 = r.  Near 0 it
    is ~ r^(4/3) (s ~ t^3: the jerk is bounded from rest); at r = 1 its slope is 0."""
    r = np.clip(r, 0.0, 1.0)
    lo, hi = np.zeros_like(r), np.ones_like(r)
    for _ in range(60):  # bisection: 2 u^3 - u^4 increases on [0, 1]
        mid = 0.5 * (lo + hi)
        up = 2.0 * mid**3 - mid**4 < r
        lo, hi = np.where(up, mid, lo), np.where(up, hi, mid)
    u = np.where(r <= 0.0, 0.0, np.where(r >= 1.0, 1.0, 0.5 * (lo + hi)))  # the ends exact
    return (3.0 * u**2 - 2.0 * u**3) ** 2


def _rest_ramps(
    timing: StrokeTiming, s: FloatArray, x: FloatArray, path: _Path
) -> FloatArray | None:
    """The factor (M,) that brings the profile to rest at a resting end (``_ramp_shape`` over a
    ramp of length V T / 2), None when both ends fly.

    V is the fastest speed of the profile ``x``; T the ramp time whose path acceleration 1.5 V / T
    and jerk 6 V / T^2 keep the joints at the end within their acceleration and jerk limits at
    q_s alone (the lowering of :func:`_search` does the rest); each ramp at most half the piece.
    """
    rests = (timing.start_speed <= 0.0, timing.end_speed <= 0.0)
    if not any(rests):
        return None
    v = float(np.sqrt(x.max()))
    length = float(s[-1] - s[0])
    out = np.ones(s.size)
    for end, rest in enumerate(rests):
        if not rest:
            continue
        q1 = np.abs(path.d1(s[[0 if end == 0 else -1]]))[0]
        a_path = float(np.min(path.alim / np.maximum(q1, 1e-12)))
        j_path = float(np.min(path.jlim / np.maximum(q1, 1e-12)))
        ramp_t = max(1.5 * v / a_path, np.sqrt(6.0 * v / j_path))
        d = min(0.5 * v * ramp_t, 0.5 * length)
        r = (s - s[0]) / d if end == 0 else (s[-1] - s) / d
        out *= _ramp_shape(r)
    return out


def _held_over_ramps(x: FloatArray, ramp: FloatArray) -> FloatArray:
    """The profile ``x`` held, over each rest ramp (where ``ramp`` < 1 at an end), at its value
    just past the ramp (TOPP-RA's own ramp there would bring the product to rest twice)."""
    out = x.copy()
    full = np.flatnonzero(ramp >= 1.0)
    if full.size == 0:  # the ramps meet: hold the value in the middle
        out[:] = x[x.size // 2]
        return out
    a, b = int(full[0]), int(full[-1])
    out[:a] = x[a]
    out[b + 1 :] = x[b]
    return out


def _law_excess(law: _Law, s: FloatArray, path: _Path) -> _Excess:
    """The joint rates of ``law`` against ``path``'s limits on a dense grid (``_CHECK_FRACTIONS``
    of every knot interval), and the end states against what a jerk-limited move can leave."""
    gt = law.grid_t
    t = (gt[:-1, None] + np.diff(gt)[:, None] * _CHECK_FRACTIONS).ravel()
    t = np.concatenate([[0.0], t, [gt[-1]]])  # the end states first and last
    st, sd, sdd, sddd = (law.law(t, nu) for nu in range(4))
    q1, q2, q3 = path.d1(st), path.d2(st), path.d3(st)
    vel = q1 * sd[:, None]
    acc = q2 * (sd**2)[:, None] + q1 * sdd[:, None]
    jerk = q3 * (sd**3)[:, None] + 3.0 * q2 * (sd * sdd)[:, None] + q1 * sddd[:, None]
    # the share of x each limit allows: velocity ~ x^(1/2), acceleration ~ x, jerk ~ x^(3/2)
    with np.errstate(divide="ignore"):
        allow = np.stack(
            [
                (path.vlim / np.abs(vel)) ** 2,
                path.alim / np.abs(acc),
                (path.jlim / np.abs(jerk)) ** (2.0 / 3.0),
            ]
        )  # (3, n, dof)
    # a Ruckig move must reach (leave) the end states: from (qd, qdd) the speed still changes by
    # qdd^2 / (2 j) before the acceleration is zero; slowing by c <= 1 scales it by <= c
    ends = np.abs(vel[[0, -1]]) + acc[[0, -1]] ** 2 / (2.0 * path.jlim)
    with np.errstate(divide="ignore"):
        allow[0, [0, -1]] = np.minimum(allow[0, [0, -1]], (path.vlim / ends) ** 2)
    dof = q1.shape[1]
    flat = allow.transpose(1, 0, 2).reshape(t.size, -1)  # (n, 3 dof): limit * dof + joint
    best = flat.argmin(axis=1)
    point = flat[np.arange(t.size), best]  # may exceed 1: how far the binding limit is
    # per knot interval: its smallest share over its check points (the end states count in the
    # first and the last); per sample: the smaller of the intervals on either side
    n_int = gt.size - 1
    pts = point[1:-1].reshape(n_int, _CHECK_FRACTIONS.size)
    arg = pts.argmin(axis=1)
    rows = np.arange(n_int)
    p_int, b_int = pts[rows, arg], best[1:-1].reshape(n_int, -1)[rows, arg]
    for end, i in ((0, 0), (-1, n_int - 1)):
        if point[end] < p_int[i]:
            p_int[i], b_int[i] = point[end], best[end]
    left = np.concatenate([[np.inf], p_int])  # interval before each sample
    right = np.concatenate([p_int, [np.inf]])  # interval after it
    use_left = left < right
    share = np.where(use_left, left, right)
    pick = np.where(use_left, np.concatenate([[0], b_int]), np.concatenate([b_int, [0]]))
    low = share < 1.0
    k = int(np.argmin(point))
    return _Excess(
        factor=np.minimum(share, 1.0),
        kind=np.where(low, pick // dof, -1),
        joint=np.where(low, pick % dof, -1),
        bind_kind=pick // dof,
        bind_joint=pick % dof,
        dilation=float(np.sqrt(min(point[k], 1.0))),
        binding=(int(best[k] // dof), int(best[k] % dof)),
        sd_min=float(sd.min()),
    )


def _dilated(
    timing: StrokeTiming,
    s: FloatArray,
    path: _Path,
    closest: tuple[_Law, _Excess, int],
    start: _Causes,
    ramp: FloatArray | None,
) -> StrokeTiming:
    """The closest law slowed as a whole by the time dilation its check asks for: s(c t) has the
    joint velocity times c, acceleration c^2, jerk c^3 (checked again; c trimmed by rounding).
    TOPP-RA's law only if that check still fails (it cannot but for rounding)."""
    law, excess, half = closest
    c = excess.dilation
    for _trim in range(4):
        slowed = _law_of(s, law.base * c**2, ramp)
        if slowed is None:
            break
        check = _law_excess(slowed, s, path)
        if check.ok:
            # the whole stroke is slower: every sample's cause is the dilation's binding limit
            kind, joint = excess.binding
            causes = replace(
                start,
                x=np.zeros(s.size),
                kind=np.full(s.size, kind),
                joint=np.full(s.size, joint),
            )
            return _smooth_timing(timing, s, slowed, check, causes, half)
        c *= min(check.dilation, 1.0 - 1e-6)
    return timing


def _smooth_timing(
    timing: StrokeTiming,
    s: FloatArray,
    law: _Law,
    excess: _Excess,
    causes: _Causes,
    half: int,
) -> SmoothStrokeTiming:
    """The :class:`SmoothStrokeTiming` of ``law``, its slow sections named by ``causes``."""
    sd = law.sd
    # the spline's speed between its knots may dip below the knots' (by ~1e-4): each section's
    # lowest speed is taken on a grid 8 times finer than the knots
    gt = law.grid_t
    t_fine = np.linspace(0.0, gt[-1], 8 * (gt.size - 1) + 1)
    s_fine, sd_fine = law.law(t_fine), law.law(t_fine, 1)
    sections = []
    for x in _slow_sections(s, sd, timing, causes, excess, half):
        inside = (s_fine >= x.s_start) & (s_fine <= x.s_end)
        low = float(sd_fine[inside].min(initial=np.inf)) / timing.speed
        sections.append(x._replace(speed_ratio=min(x.speed_ratio, low)))
    return SmoothStrokeTiming(
        duration=float(gt[-1]),
        speed=timing.speed,
        start_speed=float(sd[0]),
        end_speed=float(sd[-1]),
        min_speed_ratio=float(min(sd.min(), excess.sd_min, sd_fine.min()) / timing.speed),
        slow_sections=tuple(sections),
        grid_s=s.copy(),
        grid_sd=sd,
        grid_t=gt,
        grid_sdd=np.diff(law.xs) / (2.0 * np.diff(s)),
        law=law.law,
    )


def _slow_sections(
    s: FloatArray,
    sd: FloatArray,
    timing: StrokeTiming,
    causes: _Causes,
    excess: _Excess,
    half: int,
) -> tuple[SlowSection, ...]:
    """Sections below 99 % of the commanded speed of a smoothed law, each named by the limit
    that holds it back: at its slowest point, the lowest sample of the lowered profile within
    the smoothing's reach (2 half samples either side).  Where that sample was lowered (the
    jerk cap, a limit the law broke, the dilation) its cause names it; where it is TOPP-RA's own
    profile, the limit and joint of the law that would break first were the speed raised there
    (e.g. a flying end held to its head-room names the joint's velocity, not what TOPP-RA's
    grid found next to it)."""
    slow = sd < SLOW_RATIO * timing.speed
    out = []
    edges = np.flatnonzero(np.diff(np.concatenate([[0], slow.astype(int), [0]])))
    for a, b in zip(edges[::2], edges[1::2]):
        k = a + int(np.argmin(sd[a:b]))
        ratio = float(sd[k] / timing.speed)
        lo, hi = max(k - 2 * half, 0), min(k + 2 * half + 1, s.size)
        i = lo + int(np.argmin(causes.x[lo:hi]))
        if causes.kind[i] >= 0:
            joint, kind = int(causes.joint[i]), int(causes.kind[i])
        else:
            joint, kind = int(excess.bind_joint[i]), int(excess.bind_kind[i])
        out.append(SlowSection(float(s[a]), float(s[b - 1]), ratio, joint, _KINDS[kind]))
    return tuple(out)

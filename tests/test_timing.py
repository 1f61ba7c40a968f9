"""Tests of planner.timing: TOPP-RA stroke timing, Ruckig moves, sampling and concatenation.

Oracles: analytic synthetic joint paths q_j(s) = A_j sin(w_j s + phi_j) (plus bumps that make
one joint's limit bind), limits checked by finite differences of densely sampled q(t)
(independent of toppra and of the code's own derivatives), analytic speed bounds, Ruckig's
own ``Trajectory.at_time`` and a jerk-free trapezoid time bound.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from planner.conventions import DEFAULT_RATE_HZ
from planner.timing import (
    JointState,
    Move,
    StrokeTiming,
    concatenate,
    connect,
    sample_times,
    stroke_segment,
    time_stroke,
)
from planner.timing.joint_path import _JointPath  # the interpolant is checked directly too
from robots.errors import InfeasibleError, InputError

DOF = 6
Fn = Callable[[np.ndarray], np.ndarray]


def sine_path(rng: np.random.Generator, dof: int = DOF) -> tuple[Fn, Fn, Fn]:
    """Random q_j(s) = A_j sin(w_j s + phi_j) and its first two s-derivatives."""
    a = rng.uniform(0.1, 0.5, dof)
    w = rng.uniform(1.0, 4.0, dof)
    ph = rng.uniform(0.0, 2 * np.pi, dof)

    def q(s: np.ndarray) -> np.ndarray:
        return a * np.sin(np.outer(s, w) + ph)

    def q_s(s: np.ndarray) -> np.ndarray:
        return a * w * np.cos(np.outer(s, w) + ph)

    def q_ss(s: np.ndarray) -> np.ndarray:
        return -a * w * w * np.sin(np.outer(s, w) + ph)

    return q, q_s, q_ss


def with_bump(
    base: tuple[Fn, Fn, Fn], joint: int, kind: str, centre: float, width: float, height: float
) -> tuple[Fn, Fn, Fn]:
    """Add to one joint a tanh step (steep slope: velocity) or a Gaussian (curvature)."""
    q0, qs0, qss0 = base

    def parts(s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        z = (np.asarray(s) - centre) / width
        if kind == "step":
            th = np.tanh(z)
            sech2 = 1.0 - th * th
            return height * th, height * sech2 / width, -2.0 * height * th * sech2 / width**2
        g = np.exp(-z * z)
        return height * g, -2.0 * height * z * g / width, height * (4 * z * z - 2) * g / width**2

    def add(fn: Fn, k: int) -> Fn:
        def f(s: np.ndarray) -> np.ndarray:
            out = fn(s).copy()
            out[:, joint] += parts(s)[k]
            return out

        return f

    return add(q0, 0), add(qs0, 1), add(qss0, 2)


def bumped_case(
    seed: int, bump: tuple[str, float, float, float], length: float, n: int
) -> tuple[np.random.Generator, Fn, Fn, Fn, np.ndarray]:
    """A seeded sine path with ``bump`` = (kind, centre, width, height) on joint 2, sampled at
    ``n`` points on [0, length]; the generator is returned for further draws."""
    rng = np.random.default_rng(seed)
    q, q_s, q_ss = with_bump(sine_path(rng), 2, *bump)
    return rng, q, q_s, q_ss, np.linspace(0.0, length, n)


def limits(
    vmax: float, amax: float, *, v2: float | None = None, a2: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Velocity and acceleration limits alike on every joint, joint 2 (the bumped one) tighter
    where ``v2`` or ``a2`` is given."""
    vlim, alim = np.full(DOF, vmax), np.full(DOF, amax)
    if v2 is not None:
        vlim[2] = v2
    if a2 is not None:
        alim[2] = a2
    return vlim, alim


def dense_fd(timing: StrokeTiming, q: Fn, n: int = 100_001) -> tuple[np.ndarray, np.ndarray]:
    """Largest |velocity| and |acceleration| per joint from finite differences of q(s(t))."""
    t = np.linspace(0.0, timing.duration, n)
    dt = t[1] - t[0]
    qt = q(timing.s_of_t(t))
    vel = np.diff(qt, axis=0) / dt
    acc = np.diff(qt, 2, axis=0) / dt**2
    return np.abs(vel).max(axis=0), np.abs(acc).max(axis=0)


# --------------------------------------------------------------------------------------------
# interpolant and evaluators
# --------------------------------------------------------------------------------------------


def test_hermite_path_matches_knots_and_is_c2() -> None:
    rng = np.random.default_rng(1)
    q, q_s, q_ss = sine_path(rng)
    s = np.sort(rng.uniform(0.0, 1.0, 40))
    path = _JointPath(s, q(s), q_s(s), q_ss(s))
    for order, fn in enumerate((q, q_s, q_ss)):
        np.testing.assert_allclose(path(s, order), fn(s), atol=1e-11)
    # between the knots the quintic follows the analytic path closely (O(h^6))
    mid = 0.5 * (s[:-1] + s[1:])
    assert np.max(np.abs(path(mid, 0) - q(mid))) < 1e-6
    # its derivatives are those of its own values (finite differences)
    h = 1e-6
    np.testing.assert_allclose(
        (path(mid + h, 0) - path(mid - h, 0)) / (2 * h), path(mid, 1), atol=1e-6
    )
    np.testing.assert_allclose(
        (path(mid + h, 1) - path(mid - h, 1)) / (2 * h), path(mid, 2), atol=1e-5
    )


def test_evaluators_are_consistent() -> None:
    _, q, q_s, q_ss, s = bumped_case(2, ("step", 0.5, 0.05, 0.3), 1.0, 400)
    tm = time_stroke(s, q(s), 0.5, np.full(DOF, 1.0), np.full(DOF, 4.0), q_s=q_s(s), q_ss=q_ss(s))
    t = np.linspace(0.0, tm.duration, 20_001)
    dt = t[1] - t[0]
    ss, sd, sdd = tm.s_of_t(t), tm.sd_of_t(t), tm.sdd_of_t(t)
    assert ss[0] == s[0] and abs(ss[-1] - s[-1]) < 1e-12
    assert np.all(np.diff(ss) > 0.0)
    # sd is piecewise linear, sdd piecewise constant: compare on steps without a grid knot
    k = np.searchsorted(tm.grid_t, t, side="right")
    smooth = k[1:] == k[:-1]
    assert smooth.mean() > 0.9
    mean_sd = np.diff(ss) / dt
    np.testing.assert_allclose(mean_sd[smooth], 0.5 * (sd[1:] + sd[:-1])[smooth], atol=1e-9)
    fd = np.diff(sd) / dt
    np.testing.assert_allclose(fd[smooth], sdd[1:][smooth], atol=1e-6)
    with pytest.raises(InputError):
        tm.s_of_t(np.array([tm.duration * 1.01]))
    with pytest.raises(InputError):
        tm.sd_of_t(np.array([np.nan]))


# --------------------------------------------------------------------------------------------
# stroke timing
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(5))
def test_loose_limits_give_constant_speed(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    q, q_s, q_ss = sine_path(rng)
    length, v = rng.uniform(0.5, 2.0), rng.uniform(0.1, 0.8)
    s = np.linspace(0.0, length, int(rng.integers(50, 3000)))
    derivs = {"q_s": q_s(s), "q_ss": q_ss(s)} if seed % 2 == 0 else {}
    tm = time_stroke(s, q(s), v, np.full(DOF, 20.0), np.full(DOF, 100.0), **derivs)
    t = np.linspace(0.0, tm.duration, 5001)
    assert np.max(np.abs(tm.sd_of_t(t) / v - 1.0)) < 1e-6
    assert np.max(np.abs(tm.grid_sd / v - 1.0)) < 1e-6
    assert abs(tm.min_speed_ratio - 1.0) < 1e-6
    assert tm.slow_sections == ()
    assert abs(tm.duration - length / v) < 1e-6 * length / v
    assert abs(tm.start_speed - v) < 1e-6 * v and abs(tm.end_speed - v) < 1e-6 * v


def test_tight_velocity_limit_on_joint_2() -> None:
    _, q, q_s, q_ss, s = bumped_case(3, ("step", 1.0, 0.1, 0.8), 2.0, 2000)
    v = 0.5
    vlim, alim = limits(5.0, 30.0, v2=1.5)
    tm = time_stroke(s, q(s), v, vlim, alim, q_s=q_s(s), q_ss=q_ss(s))
    t = np.linspace(0.0, tm.duration, 100_001)
    sd = tm.sd_of_t(t)
    assert sd.max() <= v * (1 + 1e-9)
    vel, acc = dense_fd(tm, q)
    assert np.all(vel <= vlim * (1 + 1e-3)), vel / vlim
    assert np.all(acc <= alim * (1 + 1e-3)), acc / alim
    # the binding curve: joint 2 alone caps sd at vlim_2 / |q_s2|; TOPP-RA touches it
    dense_s = np.linspace(0.0, 2.0, 200_001)
    sd_cap = np.min(np.minimum(v, vlim / np.abs(q_s(dense_s))), axis=1)
    assert abs(tm.min_speed_ratio - sd_cap.min() / v) < 1e-3
    assert tm.min_speed_ratio < 0.9
    assert len(tm.slow_sections) >= 1
    worst = min(tm.slow_sections, key=lambda r: r.speed_ratio)
    assert (worst.joint, worst.limit) == (2, "velocity")
    assert worst.s_start < 1.0 < worst.s_end
    assert abs(worst.speed_ratio - tm.min_speed_ratio) < 1e-12
    # outside the slow sections the stroke runs at v
    s_t = tm.s_of_t(t)
    outside = np.ones_like(s_t, dtype=bool)
    for sec in tm.slow_sections:
        outside &= (s_t < sec.s_start - 1e-6) | (s_t > sec.s_end + 1e-6)
    assert np.all(sd[outside] >= 0.99 * v)
    # a time law at least as slow as the pointwise velocity cap (lower bound on the duration)
    t_lower = np.trapezoid(1.0 / sd_cap, dense_s)
    assert tm.duration >= t_lower * (1 - 1e-4)


def test_grid_refinement_keeps_limits_between_grid_points() -> None:
    # coarse samples: the default grid must refine itself
    _, q, q_s, q_ss, s = bumped_case(8, ("step", 1.0, 0.1, 0.8), 2.0, 40)
    vlim, alim = limits(5.0, 30.0, v2=1.5, a2=3.0)
    kw = {"q_s": q_s(s), "q_ss": q_ss(s)}
    path = _JointPath(s, q(s), q_s(s), q_ss(s))  # the path TOPP-RA times: check against it

    def excess(tm: StrokeTiming) -> float:
        vel, acc = dense_fd(tm, lambda ss: path(ss, 0), 200_001)
        return float(max(np.max(vel / vlim), np.max(acc / alim)) - 1.0)

    refined = time_stroke(s, q(s), 0.5, vlim, alim, **kw)
    fixed = time_stroke(s, q(s), 0.5, vlim, alim, gridpoints=101, **kw)
    assert len(refined.grid_s) > 101
    assert excess(fixed) > 1e-3  # a plain 2 cm grid overshoots between its points
    assert excess(refined) < 3e-4


def test_tight_acceleration_limit_on_joint_2() -> None:
    _, q, q_s, q_ss, s = bumped_case(4, ("gauss", 0.8, 0.08, 0.3), 1.6, 1600)
    v = 0.5
    vlim, alim = limits(10.0, 20.0, a2=2.0)
    tm = time_stroke(s, q(s), v, vlim, alim, q_s=q_s(s), q_ss=q_ss(s))
    vel, acc = dense_fd(tm, q)
    assert np.all(vel <= vlim * (1 + 1e-3))
    assert np.all(acc <= alim * (1 + 1e-3)), acc / alim
    assert acc[2] > 0.95 * alim[2]  # the limit is really used
    assert tm.sd_of_t(np.linspace(0, tm.duration, 10_001)).max() <= v * (1 + 1e-9)
    # where q_s2 = 0 (near the bump's top) qdd_2 = q_ss2 sd^2 <= alim_2 caps the speed
    dense = np.linspace(0.7, 0.9, 200_001)
    qs2 = q_s(dense)[:, 2]
    root = dense[np.nonzero(np.sign(qs2[1:]) != np.sign(qs2[:-1]))[0][0]]
    ratio_cap = np.sqrt(alim[2] / abs(q_ss(np.array([root]))[0, 2])) / v
    assert ratio_cap < 0.9
    assert tm.min_speed_ratio <= ratio_cap * (1 + 1e-3)
    assert tm.min_speed_ratio >= 0.8 * ratio_cap
    worst = min(tm.slow_sections, key=lambda r: r.speed_ratio)
    assert (worst.joint, worst.limit) == (2, "acceleration")
    assert worst.s_start < 0.8 < worst.s_end


def test_rest_to_rest_and_infeasible_flying_start() -> None:
    # joint 2 is steep at s = 0: a flying start at v is not possible there
    rng, q, q_s, q_ss, s = bumped_case(5, ("step", 0.0, 0.2, 0.6), 1.0, 800)
    v = 0.5
    vlim, alim = limits(5.0, 10.0, v2=1.0)
    args = (s, q(s), v, vlim, alim)
    kw = {"q_s": q_s(s), "q_ss": q_ss(s)}
    tm = time_stroke(*args, **kw)
    cap0 = np.min(vlim / np.abs(q_s(s[:1])[0]))
    assert cap0 < v
    # default: the largest feasible start speed, not zero
    assert abs(tm.start_speed - cap0) < 1e-6 * cap0
    assert tm.slow_sections[0].s_start == 0.0
    assert (tm.slow_sections[0].joint, tm.slow_sections[0].limit) == (2, "velocity")
    with pytest.raises(InfeasibleError, match=r"s = 0 m.*joint 2 velocity"):
        time_stroke(*args, start_speed=v, **kw)
    rest = time_stroke(*args, start_speed=0.0, end_speed=0.0, **kw)
    assert rest.start_speed == 0.0 and rest.end_speed == 0.0
    assert rest.duration > tm.duration
    vel, acc = dense_fd(rest, q)
    assert np.all(vel <= vlim * (1 + 1e-3)) and np.all(acc <= alim * (1 + 1e-3))
    assert rest.slow_sections[-1].s_end == s[-1]
    assert rest.slow_sections[-1].limit == "acceleration"
    # the same at the end: steep joint 2 at s = 1 -> end_speed = v is infeasible, named
    q2, q2_s, q2_ss = with_bump(sine_path(rng), 2, "step", 1.0, 0.2, 0.6)
    kw2 = {"q_s": q2_s(s), "q_ss": q2_ss(s)}
    flying = time_stroke(s, q2(s), v, vlim, alim, **kw2)
    cap1 = np.min(vlim / np.abs(q2_s(s[-1:])[0]))
    assert abs(flying.end_speed - cap1) < 1e-6 * cap1
    with pytest.raises(InfeasibleError, match=r"end_speed.*s = 1 m.*joint 2 velocity"):
        time_stroke(s, q2(s), v, vlim, alim, end_speed=v, **kw2)


def test_torque_limit() -> None:
    rng = np.random.default_rng(6)
    q, q_s, q_ss = sine_path(rng)
    s = np.linspace(0.0, 1.5, 600)
    inertia = rng.uniform(0.5, 2.0, DOF)
    grav = rng.uniform(0.0, 3.0, DOF)

    def inv_dyn(qq: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        # decoupled rigid joints with a centrifugal-like term: linear in qdd, quadratic in qd
        return inertia * qdd + 0.3 * qd * qd + grav * np.cos(qq)

    def inv_dyn_single(qq: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        if np.ndim(qq) != 1:
            raise TypeError("one state at a time")
        return inv_dyn(qq, qd, qdd)

    v = 0.6
    vlim, alim = limits(10.0, 50.0)
    tlim = grav + 1.0
    tlim[3] = grav[3] + 0.25
    kw = {"q_s": q_s(s), "q_ss": q_ss(s)}
    tm = time_stroke(s, q(s), v, vlim, alim, torque=(inv_dyn, tlim), **kw)
    t = np.linspace(0.0, tm.duration, 50_001)
    seg = stroke_segment(tm, q, q_s, q_ss)
    qq, qd, qdd = seg.sample(t)
    tau = np.abs(inv_dyn(qq, qd, qdd)).max(axis=0)
    assert np.all(tau <= tlim * (1 + 1e-3)), tau / tlim
    free = time_stroke(s, q(s), v, vlim, alim, **kw)
    assert tm.duration >= free.duration
    assert tm.min_speed_ratio < 0.9 and tm.slow_sections
    assert all(r.limit == "torque" for r in tm.slow_sections)
    # the named joint really is at its torque limit at the slowest point
    worst = min(tm.slow_sections, key=lambda r: r.speed_ratio)
    assert tau[worst.joint] > 0.99 * tlim[worst.joint]
    single = time_stroke(s, q(s), v, vlim, alim, torque=(inv_dyn_single, tlim), **kw)
    np.testing.assert_allclose(single.grid_sd, tm.grid_sd, rtol=1e-12)
    # gravity above the torque limit: statically infeasible, named
    weak = tlim.copy()
    weak[4] = 0.5 * grav[4]
    assert grav[4] * np.abs(np.cos(q(s)[:, 4])).max() > weak[4]
    with pytest.raises(InfeasibleError, match=r"even at rest at s = .*joint 4 torque"):
        time_stroke(s, q(s), v, vlim, alim, torque=(inv_dyn, weak), **kw)


def test_bad_stroke_inputs() -> None:
    rng = np.random.default_rng(7)
    q, q_s, q_ss = sine_path(rng)
    s = np.linspace(0.0, 1.0, 50)
    qq = q(s)
    vl, al = np.ones(DOF), np.ones(DOF)
    bad_s = s.copy()
    bad_s[10] = bad_s[9]
    nan_q = qq.copy()
    nan_q[3, 1] = np.nan
    cases = [
        dict(s=bad_s),
        dict(s=s[::-1]),
        dict(q=qq[:-1]),
        dict(q=qq[:, :4]),
        dict(speed=0.0),
        dict(speed=-1.0),
        dict(q=nan_q),
        dict(speed=np.nan),
        dict(velocity_limit=np.ones(5)),
        dict(acceleration_limit=-al),
        dict(q_s=q_s(s)),
        dict(q_s=q_s(s)[:-1], q_ss=q_ss(s)),
        dict(start_speed=2.0),
        dict(end_speed=-0.1),
        dict(gridpoints=1),
        dict(gridpoints=np.array([0.0, 0.5, 0.9])),
        dict(torque=(None, np.ones(DOF))),
    ]
    for case in cases:
        args = dict(s=s, q=qq, speed=0.5, velocity_limit=vl, acceleration_limit=al)
        args.update(case)
        with pytest.raises(InputError):
            time_stroke(
                args.pop("s"),
                args.pop("q"),
                args.pop("speed"),
                args.pop("velocity_limit"),
                args.pop("acceleration_limit"),
                **args,
            )


# --------------------------------------------------------------------------------------------
# Ruckig moves
# --------------------------------------------------------------------------------------------


def random_state(
    rng: np.random.Generator, vmax: np.ndarray, amax: np.ndarray, jmax: np.ndarray
) -> JointState:
    """A state within the limits whose acceleration can be ramped out without overshoot."""
    qd = rng.uniform(-0.6, 0.6, len(vmax)) * vmax
    room = np.sqrt(2.0 * jmax * (vmax - np.abs(qd)) * 0.9)
    qdd = rng.uniform(-1.0, 1.0, len(vmax)) * np.minimum(amax * 0.8, room)
    return JointState(rng.uniform(-2.0, 2.0, len(vmax)), qd, qdd)


def trapezoid_time(dq: np.ndarray, vmax: np.ndarray, amax: np.ndarray) -> np.ndarray:
    """Rest-to-rest time of a jerk-free trapezoid per joint (lower bound for jerk limits)."""
    dq = np.abs(dq)
    tri = dq < vmax**2 / amax
    return np.where(tri, 2.0 * np.sqrt(dq / amax), dq / vmax + vmax / amax)


@pytest.mark.parametrize("seed", range(8))
def test_connect_endpoints_limits_and_ruckig_oracle(seed: int) -> None:
    import ruckig

    rng = np.random.default_rng(200 + seed)
    vmax = rng.uniform(0.5, 2.0, DOF)
    amax = rng.uniform(1.0, 5.0, DOF)
    jmax = rng.uniform(5.0, 50.0, DOF)
    start, goal = random_state(rng, vmax, amax, jmax), random_state(rng, vmax, amax, jmax)
    mv = connect(start, goal, vmax, amax, jmax)
    assert isinstance(mv, Move) and mv.duration > 0.0
    for state, t in ((start, 0.0), (goal, mv.duration)):
        q, qd, qdd = mv.sample(np.array(t))
        np.testing.assert_allclose(q, state.q, atol=1e-8)
        np.testing.assert_allclose(qd, state.qd, atol=1e-8)
        np.testing.assert_allclose(qdd, state.qdd, atol=1e-8)
    t = np.linspace(0.0, mv.duration, 40_001)
    dt = t[1] - t[0]
    q, qd, qdd = mv.sample(t)
    fd_v = np.abs(np.diff(q, axis=0) / dt).max(axis=0)
    fd_a = np.abs(np.diff(q, 2, axis=0) / dt**2).max(axis=0)
    fd_j = np.abs(np.diff(qdd, axis=0) / dt).max(axis=0)
    assert np.all(fd_v <= vmax * (1 + 1e-6)), fd_v / vmax
    assert np.all(fd_a <= amax * (1 + 1e-3)), fd_a / amax
    assert np.all(fd_j <= jmax * (1 + 1e-6)), fd_j / jmax
    np.testing.assert_allclose(np.diff(q, axis=0) / dt, 0.5 * (qd[1:] + qd[:-1]), atol=1e-5)
    # vectorised evaluation == Ruckig's own at_time
    inp = ruckig.InputParameter(DOF)
    inp.current_position, inp.current_velocity, inp.current_acceleration = (
        start.q,
        start.qd,
        start.qdd,
    )
    inp.target_position, inp.target_velocity, inp.target_acceleration = (goal.q, goal.qd, goal.qdd)
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = vmax, amax, jmax
    traj = ruckig.Trajectory(DOF)
    ruckig.Ruckig(DOF).calculate(inp, traj)
    assert abs(traj.duration - mv.duration) < 1e-12
    for tk in rng.uniform(0.0, mv.duration, 50):
        ref = np.array(traj.at_time(tk))
        got = np.array([x for x in mv.sample(np.array(tk))])
        np.testing.assert_allclose(got, ref, atol=1e-10)


def test_connect_rest_to_rest_duration_bounds_and_min_duration() -> None:
    rng = np.random.default_rng(9)
    for _ in range(10):
        vmax = rng.uniform(0.5, 2.0, DOF)
        amax = rng.uniform(1.0, 5.0, DOF)
        jmax = rng.uniform(5.0, 50.0, DOF)
        zero = np.zeros(DOF)
        a, b = rng.uniform(-2, 2, DOF), rng.uniform(-2, 2, DOF)
        mv = connect(JointState(a, zero, zero), JointState(b, zero, zero), vmax, amax, jmax)
        t_trap = trapezoid_time(b - a, vmax, amax)
        # jerk-free trapezoid <= jerk-limited optimum <= trapezoid + a/j (S-curve ramps)
        assert mv.duration >= t_trap.max() * (1 - 1e-9)
        assert mv.duration <= np.max(t_trap + amax / jmax) * (1 + 1e-9)
    slow = connect(
        JointState(a, zero, zero),
        JointState(b, zero, zero),
        vmax,
        amax,
        jmax,
        min_duration=mv.duration + 1.0,
    )
    assert abs(slow.duration - (mv.duration + 1.0)) < 1e-9
    np.testing.assert_allclose(slow.sample(np.array(slow.duration))[0], b, atol=1e-8)


def test_connect_errors_name_the_joint() -> None:
    vmax, amax, jmax = np.ones(3), np.full(3, 2.0), np.full(3, 10.0)
    zero = np.zeros(3)
    start = JointState(zero, zero, zero)
    with pytest.raises(InputError, match=r"joint 1.*qd"):
        connect(start, JointState(np.ones(3), np.array([0.0, 1.5, 0.0]), zero), vmax, amax, jmax)
    with pytest.raises(InputError, match=r"joint 2.*qdd"):
        connect(JointState(zero, zero, np.array([0.0, 0.0, -3.0])), start, vmax, amax, jmax)
    # within the limits, but the acceleration must overshoot the velocity limit
    with pytest.raises(InfeasibleError, match="joint 0"):
        connect(
            JointState(zero, np.array([0.99, 0, 0]), np.array([1.9, 0, 0])), start, vmax, amax, jmax
        )
    with pytest.raises(InputError):
        connect(start, JointState(np.ones(2), np.zeros(2), np.zeros(2)), vmax, amax, jmax)
    with pytest.raises(InputError):
        connect(start, start, vmax, amax, np.array([10.0, 0.0, 10.0]))
    with pytest.raises(InputError):
        JointState(np.array([0.0, np.nan]), np.zeros(2), np.zeros(2))
    with pytest.raises(InputError):
        connect(start, start, vmax, amax, jmax, min_duration=-1.0)


# --------------------------------------------------------------------------------------------
# sampling and concatenation
# --------------------------------------------------------------------------------------------


def test_sample_times() -> None:
    t = sample_times(1.0, 250.0)
    assert len(t) == 251 and t[-1] == 1.0
    np.testing.assert_allclose(np.diff(t), 1 / 250.0, rtol=1e-12)
    # an end between grid points: the grid runs on to the next one (no short last period)
    t = sample_times(1.0013, 250.0)
    assert len(t) == 252 and t[-1] >= 1.0013 and t[-2] < 1.0013
    np.testing.assert_array_equal(t, np.arange(t.size) / 250.0)
    assert np.array_equal(sample_times(0.0), np.array([0.0]))
    with pytest.raises(InputError):
        sample_times(-1.0)
    with pytest.raises(InputError):
        sample_times(1.0, 0.0)


def test_concatenate_move_stroke_move() -> None:
    _, q, q_s, q_ss, s = bumped_case(11, ("step", 0.6, 0.1, 0.3), 1.2, 1200)
    vlim, alim = limits(2.0, 8.0)
    jlim = np.full(DOF, 60.0)
    tm = time_stroke(s, q(s), 0.4, vlim, alim, q_s=q_s(s), q_ss=q_ss(s))
    stroke = stroke_segment(tm, q, q_s, q_ss)
    first = JointState(*(x[0] for x in stroke.sample(np.array([0.0]))))
    last = JointState(*(x[0] for x in stroke.sample(np.array([tm.duration]))))
    zero = np.zeros(DOF)
    home = JointState(np.zeros(DOF), zero, zero)
    approach = connect(home, first, vlim, alim, jlim)
    retract = connect(last, home, vlim, alim, jlim)
    # junctions: no step in q, qd, qdd (left and right limits agree)
    for left, right in (
        (approach.sample(np.array(approach.duration)), first),
        (last, retract.sample(np.array(0.0))),
    ):
        lq, lqd, lqdd = (left.q, left.qd, left.qdd) if isinstance(left, JointState) else left
        rq, rqd, rqdd = (right.q, right.qd, right.qdd) if isinstance(right, JointState) else right
        np.testing.assert_allclose(lq, rq, atol=1e-8)
        np.testing.assert_allclose(lqd, rqd, atol=1e-8)
        np.testing.assert_allclose(lqdd, rqdd, atol=1e-8)

    rate = DEFAULT_RATE_HZ
    out = concatenate([approach, stroke, retract], rate)
    t, qq, qd, qdd, spans = out
    total = approach.duration + tm.duration + retract.duration
    # every sample on the grid (no short last period): the end held at rest up to the next one
    np.testing.assert_array_equal(t, np.arange(t.size) / rate)
    assert total - 1e-9 <= t[-1] < total + 1 / rate
    np.testing.assert_allclose(
        spans[:, 1] - spans[:, 0], [approach.duration, tm.duration, retract.duration], rtol=1e-12
    )
    np.testing.assert_allclose(spans[1:, 0], spans[:-1, 1], rtol=0, atol=0)
    np.testing.assert_allclose(qq[-1], home.q, atol=1e-8)
    np.testing.assert_allclose(qd[-1], zero, atol=1e-8)
    np.testing.assert_allclose(qq[0], home.q, atol=1e-12)
    # continuity across the whole sampled trajectory: no jump beyond one sample's motion
    step_q = np.abs(np.diff(qq, axis=0)).max(axis=0)
    step_qd = np.abs(np.diff(qd, axis=0)).max(axis=0)
    assert np.all(step_q <= vlim / rate * (1 + 1e-6))
    assert np.all(step_qd <= alim / rate * (1 + 1e-3))
    # the samples are the segments' own states (a sample at a junction from the later one)
    k = int(np.searchsorted(t, spans[1, 0] + 0.3))
    ref = stroke.sample(np.array([t[k] - spans[1, 0]]))
    np.testing.assert_allclose(qq[k], ref[0][0], atol=1e-12)
    # finite differences of q agree with qd everywhere (no velocity step at the junctions)
    fd = np.diff(qq, axis=0) / np.diff(t)[:, None]
    mid_qd = 0.5 * (qd[1:] + qd[:-1])
    assert np.max(np.abs(fd - mid_qd)) < alim.max() / rate


def test_concatenate_bad_input() -> None:
    with pytest.raises(InputError):
        concatenate([])

    class Broken:
        duration = 1.0

        def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            return np.zeros((len(t), 2)), np.zeros((len(t), 3)), np.zeros((len(t), 2))

    with pytest.raises(InputError):
        concatenate([Broken()])

    class NoDuration:
        duration = float("nan")

    with pytest.raises(InputError):
        concatenate([NoDuration()])  # type: ignore[list-item]


# --------------------------------------------------------------------------------------------
# every output row on the controller's grid
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("rate", [250.0, 100.0, 333.0, 1000.0 / 3.0, 7.0, 1.0])
def test_every_row_on_the_rate_grid(rate: float) -> None:
    """Moves and a stroke of arbitrary durations: t[k] = k / rate for every row (no short last
    period), the rows are the segments' own states, and past the end the final rest is held."""
    rng = np.random.default_rng(int(rate * 3))
    vlim, alim = limits(2.0, 8.0)
    jlim = np.full(DOF, 60.0)
    _, q, q_s, q_ss, s = bumped_case(11, ("step", 0.6, 0.1, 0.3), 1.2, 1200)
    tm = time_stroke(s, q(s), 0.4, vlim, alim, q_s=q_s(s), q_ss=q_ss(s))
    stroke = stroke_segment(tm, q, q_s, q_ss)
    first = JointState(*(x[0] for x in stroke.sample(np.array([0.0]))))
    last = JointState(*(x[0] for x in stroke.sample(np.array([tm.duration]))))
    zero = np.zeros(DOF)
    home = JointState(rng.uniform(-0.5, 0.5, DOF), zero, zero)
    segments = [
        connect(home, first, vlim, alim, jlim),
        stroke,
        connect(last, home, vlim, alim, jlim),
    ]
    t, qq, qd, qdd, spans = concatenate(segments, rate)
    total = float(spans[-1, 1])
    k = np.arange(t.size)
    np.testing.assert_array_equal(t, k / rate)
    assert total - 1e-9 <= t[-1] < total + 1.0 / rate
    # rows inside a segment are its own state at that time
    inside = (t > spans[1, 0]) & (t < spans[1, 1])
    ref = stroke.sample(t[inside] - spans[1, 0])
    np.testing.assert_allclose(qq[inside], ref[0], atol=1e-12)
    # the end: home at rest
    np.testing.assert_allclose(qq[-1], home.q, atol=1e-8)
    np.testing.assert_allclose(qd[-1], zero, atol=1e-8)
    np.testing.assert_allclose(qdd[-1], zero, atol=1e-6)


@pytest.mark.parametrize("rate", [250.0, 90.0, 61.0])
@pytest.mark.parametrize("shape", ["line", "square"])
def test_planned_trajectory_csv_on_the_rate_grid(rate: float, shape: str) -> None:
    """Planned paths written as trajectory.csv: every row's t is k / rate (read back from the
    text), the last row included; the plan ends at home at rest."""
    import robots
    from planner.io.trajio import trajectory_text
    from planner.path import SprayPath, make_stroke
    from planner.pipeline import PlanOptions, default_home, plan
    from planner.redundancy import RedundancyOptions

    s7 = robots.load("suspended7")
    c = np.array([-0.85, 0.0, -1.6])
    u, v = np.array([0.0, 0.1, 0.0]), np.array([-0.0707, 0.0, 0.0707])
    pts = (
        [c - u, c + u]
        if shape == "line"
        else [c - u - v, c + u - v, c + u + v, c - u + v, c - u - v]
    )
    path = SprayPath((make_stroke(pts, (-0.7071, 0.0, -0.7071), speed=0.2),), shape)
    opts = PlanOptions(rate_hz=rate, redundancy=RedundancyOptions(method="fixed"))
    result = plan(path, s7, opts)
    assert result.feasible, result.report["failure"]
    text = trajectory_text(result.t, result.q, result.qd, result.qdd, s7.name)
    rows = [r for r in text.splitlines() if r and not r.startswith("#")][1:]
    t_file = np.array([float(r.split(",", 1)[0]) for r in rows])
    np.testing.assert_array_equal(t_file, np.arange(t_file.size) / rate)
    assert result.report["duration_s"] == t_file[-1]
    np.testing.assert_allclose(result.q[-1], default_home(s7), atol=1e-8)
    np.testing.assert_allclose(result.qd[-1], 0.0, atol=1e-8)


@pytest.mark.parametrize("failing", [1, 2])
def test_a_move_ruckig_cannot_make_is_named(monkeypatch, failing: int) -> None:
    """A move that cannot be timed names its place in the plan: the approach (first move) or the
    retract (last move of a one-stroke plan), never a bare Ruckig message."""
    import robots
    from planner.path import SprayPath, make_stroke
    from planner.pipeline import PlanOptions, plan
    from planner.timing import join

    calls = {"n": 0}
    real = join.connect

    def connect(*args, **kw):
        calls["n"] += 1
        if calls["n"] == failing:
            raise InfeasibleError("connect: no jerk-limited move")
        return real(*args, **kw)

    monkeypatch.setattr(join, "connect", connect)
    line = np.array([[-0.75, -0.40, -1.40], [-0.75, -0.10, -1.40]])
    stroke = make_stroke(line, np.tile([0.0, 0.0, -1.0], (2, 1)), source="line")
    result = plan(SprayPath([stroke]), robots.load("suspended7"), PlanOptions(speed=0.2))
    assert not result.feasible
    reasons = " ".join(f["reason"] for f in result.report["failure"])
    want = "approach (home -> stroke 1)" if failing == 1 else "retract (stroke 1 -> home)"
    assert want in reasons and "no jerk-limited move" in reasons


def test_a_flagged_interval_is_split_by_the_square_root_of_its_overshoot() -> None:
    # the interior check's refinement: ceil(sqrt(excess / tol)) equal parts, 2 to 8
    from planner.timing.grid_solve import _GRID_MAX_SPLIT, _GRID_TOL, _split_points

    grid = np.array([0.0, 1.0, 3.0, 4.0, 4.5])
    bad = np.array([0, 1, 3])
    excess = _GRID_TOL * np.array([1.5, 16.0, 1e4])  # 2 parts, 4 parts, capped
    new = _split_points(grid, bad, excess)
    cap = _GRID_MAX_SPLIT
    want = np.concatenate([[0.5], [1.5, 2.0, 2.5], 4.0 + 0.5 * np.arange(1, cap) / cap])
    assert np.allclose(new, want, rtol=0, atol=1e-15)

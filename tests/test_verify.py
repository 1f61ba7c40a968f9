"""Tests of the verification run of planner.sim: simulated tracking of joint references (seeds 000 and 001).

Oracles: the seeds' published results as bounds (seed 000 Table 8, seed 001 Tables 6/8-10 as
relative improvements), the TCP error against its first-order Jacobian prediction, TCP speeds from
Jacobians against the metric's finite differences, the analytic TCP paths and velocities of seed
001's trajectories, an analytic reference through the resampler, the dual-loop command law
re-derived from the recorded signals, and the LAD fit as the exact optimum of eq. 14.
"""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest

import robots
from planner.io.tracking import write_tracking
from planner.sim import (
    DUAL_LOOP_RATE_HZ,
    SEED001_CIRCLE_CENTER,
    SEED001_CIRCLE_RADIUS,
    SEED001_DURATION_S,
    SEED001_LINE,
    Verification,
    VerifyOptions,
    seed001_trajectories,
    simulate_references,
)
from planner.sim.controllers import table1_gains
from robots.errors import InputError

RATE_000 = 250.0  # seed 000 Table 7: 250 Hz


def _min_jerk(s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Quintic time law and its derivative in s."""
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10 - 15 * s + 6 * s**2), 30 * s**2 * (1 - s) ** 2


def _suspended7_circle(duration: float = 4.0, radius: float = 0.15):
    """A TCP circle in the vertical y-z plane for suspended7 at 250 Hz, arm angle and branch held.

    The home pose keeps the shoulder and wrist away from their singularities; joint 1 sits in
    the middle of its range (the robot file's limits decide where that is).
    """
    robot = robots.load("suspended7")
    q_home = np.array([0.5 * (robot.lower[0] + robot.upper[0]), -0.7, 0.0, -1.8, 0.0, 1.0, 0.0])
    t_home = robot.fk(q_home)
    psi = float(robot.redundancy_of(q_home))
    branch = int(robot.branch_of(q_home))
    t = np.arange(int(round(duration * RATE_000)) + 1) / RATE_000
    phi = 2 * np.pi * _min_jerk(t / duration)[0]
    poses = np.broadcast_to(t_home, (t.size, 4, 4)).copy()
    poses[:, :3, 3] += radius * np.stack(
        [np.zeros_like(phi), np.cos(phi) - 1.0, np.sin(phi)], axis=1
    )
    q = robot.ik_all(poses, psi)[:, branch]
    assert not np.isnan(q).any()
    assert np.max(np.abs(np.diff(q, axis=0))) < 0.02  # one continuous branch
    qd = np.gradient(q, t, axis=0, edge_order=2)
    qdd = np.gradient(qd, t, axis=0, edge_order=2)
    return robot, t, q, qd, qdd


@pytest.fixture(scope="module")
def s7_runs():
    robot, t, q, qd, qdd = _suspended7_circle()
    spans = [(0.5, 1.5), (2.0, 3.5)]
    mdc = simulate_references(robot, t, q, qd, qdd, VerifyOptions(controller="mdc"), spans=spans)
    pid = simulate_references(robot, t, q, qd, qdd, VerifyOptions(controller="pid"), spans=spans)
    return robot, (t, q, qd, qdd), spans, mdc, pid


# ------------------------------------------------------------------------------------------------
# seed 000: MDC on the identified axis plant of suspended7
# ------------------------------------------------------------------------------------------------
def test_mdc_on_suspended7_axis_plant_is_within_table8_and_beats_pid(s7_runs) -> None:
    robot, _, _, mdc, pid = s7_runs
    m, p = mdc.metrics, pid.metrics
    assert (m["controller"], m["plant"], m["rate_hz"]) == ("mdc", "axis", RATE_000)
    assert "Table 7" in m["disturbance"] and "Table 6" in m["axis_model"]
    mx, px = m["max_abs_error_mm"], p["max_abs_error_mm"]
    print(
        f"\nsuspended7 circle r=150 mm in 4 s, 250 Hz, disturbance 4 sin(4 pi t):"
        f"\n  MDC max |e| x {mx['x']:.3f} y {mx['y']:.3f} z {mx['z']:.3f} mm (seed 000 Table 8: <= 0.20 mm), "
        f"mean {m['mean_tcp_error_mm']:.3f} mm, speed {m['mean_speed_error_mm_s']:.3f} mm/s"
        f"\n  PID max |e| x {px['x']:.3f} y {px['y']:.3f} z {px['z']:.3f} mm, mean {p['mean_tcp_error_mm']:.3f} mm, "
        f"speed {p['mean_speed_error_mm_s']:.3f} mm/s; MDC {m['realtime_factor']:.0f}x real time"
    )
    assert set(mx) == {"x", "y", "z"}
    assert max(mx.values()) <= 0.20  # seed 000 Table 8: simulated max error per axis <= 0.20 mm
    assert max(mx.values()) > 1e-4  # the disturbance does act: not a trivially zero error
    assert max(px.values()) > 2.0 * max(mx.values())
    assert p["mean_tcp_error_mm"] > 1.5 * m["mean_tcp_error_mm"]
    assert m["joint_error_units"] == ["deg"] * 7 and len(m["max_joint_error_deg"]) == 7
    # the reported per-axis maximum is the maximum of the stored error, in mm
    np.testing.assert_allclose(
        [mx[a] for a in "xyz"], 1e3 * np.abs(mdc.tcp_err).max(axis=0), rtol=1e-12
    )


def test_tcp_error_matches_the_jacobian_prediction(s7_runs) -> None:
    robot, _, _, mdc, _ = s7_runs
    idx = np.linspace(10, mdc.t.size - 1, 25).astype(int)
    dq = mdc.q_meas[idx] - mdc.q_ref[idx]
    pred = np.stack([robot.jacobian(q)[:3] @ d for q, d in zip(mdc.q_ref[idx], dq)])
    gap = np.abs(mdc.tcp_err[idx] - pred)
    print(
        f"\nTCP error vs J dq: largest gap {gap.max():.2e} m, largest error {np.abs(pred).max():.2e} m"
    )
    assert np.all(gap <= 0.01 * np.abs(pred).max() + 1e-10)


def test_speed_error_metric_against_jacobian_speeds(s7_runs) -> None:
    robot, (_, _, _, _), spans, mdc, pid = s7_runs
    for ver in (mdc, pid):
        t = ver.t
        qd_ref = np.gradient(ver.q_ref, t, axis=0, edge_order=2)
        v_ref = np.array(
            [np.linalg.norm(robot.jacobian(q)[:3] @ v) for q, v in zip(ver.q_ref, qd_ref)]
        )
        v_meas = np.array(
            [np.linalg.norm(robot.jacobian(q)[:3] @ v) for q, v in zip(ver.q_meas, ver.tracking.qd)]
        )
        mask = np.zeros(t.size, bool)
        for a, b in spans:
            mask |= (t >= a) & (t <= b)
        oracle = 1e3 * np.mean(np.abs(v_meas - v_ref)[mask])
        got = ver.metrics["mean_speed_error_mm_s"]
        print(
            f"\n{ver.metrics['controller']}: mean speed error {got:.4f} mm/s (Jacobian oracle {oracle:.4f})"
        )
        assert got == pytest.approx(oracle, rel=0.15)
    # whole trajectory differs from the strokes only: spans do select samples
    robot2, t, q, qd, qdd = _suspended7_circle(duration=1.0, radius=0.05)
    a = simulate_references(robot2, t, q, qd, qdd, VerifyOptions(), spans=[(0.0, 0.2)])
    b = simulate_references(robot2, t, q, qd, qdd, VerifyOptions())
    assert a.metrics["mean_speed_error_mm_s"] != b.metrics["mean_speed_error_mm_s"]
    assert a.metrics["mean_tcp_error_mm"] == b.metrics["mean_tcp_error_mm"]


# ------------------------------------------------------------------------------------------------
# seed 001: dual loop with identified feedforward vs PID on spray6
# ------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def spray6_trajectories():
    robot = robots.load("spray6")
    return robot, seed001_trajectories(robot)


def test_seed001_trajectories_follow_their_tcp_paths(spray6_trajectories) -> None:
    robot, trajs = spray6_trajectories
    assert set(trajs) == {"line", "circle"}
    for name, (t, q, qd, qdd) in trajs.items():
        assert t[0] == 0.0 and t[-1] == pytest.approx(SEED001_DURATION_S)
        np.testing.assert_allclose(np.diff(t), 1.0 / DUAL_LOOP_RATE_HZ, rtol=1e-9)
        assert q.shape == qd.shape == qdd.shape == (t.size, robot.dof)
        assert robot.within_limits(q).all()
        p = robot.fk(q)[:, :3, 3]
        if name == "circle":
            r = np.linalg.norm(p[:, :2] - np.array(SEED001_CIRCLE_CENTER)[:2], axis=1)
            np.testing.assert_allclose(r, SEED001_CIRCLE_RADIUS, atol=1e-9)
            np.testing.assert_allclose(p[:, 2], SEED001_CIRCLE_CENTER[2], atol=1e-9)
        else:
            a, b = np.array(SEED001_LINE[0]), np.array(SEED001_LINE[1])
            u = (p - a) @ (b - a) / ((b - a) @ (b - a))
            np.testing.assert_allclose(p, a + u[:, None] * (b - a), atol=1e-9)
            assert u.min() == pytest.approx(0.0, abs=1e-9) and u.max() == pytest.approx(
                1.0, abs=1e-6
            )
        # joint rates against the analytic TCP velocity: v = J(q) qd
        idx = np.linspace(50, t.size - 51, 15).astype(int)
        if name == "circle":
            s, ds = _min_jerk(t[idx] / SEED001_DURATION_S)
            phi, dphi = 2 * np.pi * s, 2 * np.pi * ds / SEED001_DURATION_S
            v = (
                SEED001_CIRCLE_RADIUS
                * dphi[:, None]
                * np.stack([-np.sin(phi), np.cos(phi), 0 * phi], axis=1)
            )
        else:
            half = 0.5 * SEED001_DURATION_S
            tt = t[idx]
            ds = (
                np.where(tt <= half, _min_jerk(tt / half)[1], -_min_jerk((tt - half) / half)[1])
                / half
            )
            v = ds[:, None] * (b - a)
        vj = np.stack([robot.jacobian(q[i])[:3] @ qd[i] for i in idx])
        assert np.max(np.linalg.norm(vj - v, axis=1)) < 1e-5 * np.max(np.linalg.norm(v, axis=1))
        assert np.max(np.abs(qd[[0, -1]])) < 1e-5  # rest to rest (central differences: O(h^2))
        print(
            f"\n{name}: peak TCP speed {np.max(np.linalg.norm(v, axis=1)):.2f} m/s (sampled), "
            f"joint ranges {np.array2string(np.ptp(q, axis=0), precision=2)} rad"
        )


SEED001 = {  # seed 001 Tables 6 and 8 (mean TCP position error, mm; mean velocity error, mm/s)
    "line": (15.696, 5.896, 0.027, 0.003),
    "circle": (33.442, 2.677, 0.012, 0.001),
}


def test_seed001_feedforward_lowers_tcp_and_speed_errors(spray6_trajectories) -> None:
    robot, trajs = spray6_trajectories
    for name, (t, q, qd, qdd) in trajs.items():
        pid = simulate_references(
            robot, t, q, qd, qdd, VerifyOptions(controller="pid", plant="rigid")
        ).metrics
        dff = simulate_references(
            robot, t, q, qd, qdd, VerifyOptions(controller="dff", plant="rigid")
        ).metrics
        for m in (pid, dff):
            assert m["plant"] == "rigid" and m["rate_hz"] == DUAL_LOOP_RATE_HZ
            assert m["dual_loop_spectral_radius"] < 1.0 and not m["warnings"]
        pos = 1.0 - dff["mean_tcp_error_mm"] / pid["mean_tcp_error_mm"]
        spd = 1.0 - dff["mean_speed_error_mm_s"] / pid["mean_speed_error_mm_s"]
        s_pid, s_dff, sv_pid, sv_dff = SEED001[name]
        print(
            f"\n{name}: mean TCP error PID {pid['mean_tcp_error_mm']:.3f} -> DFF {dff['mean_tcp_error_mm']:.4f} mm "
            f"({100 * pos:.1f} % lower; seed {s_pid} -> {s_dff} mm, {100 * (1 - s_dff / s_pid):.1f} %); "
            f"max {pid['max_tcp_error_mm']:.3f} -> {dff['max_tcp_error_mm']:.3f} mm; "
            f"mean |speed error| {pid['mean_speed_error_mm_s']:.3f} -> {dff['mean_speed_error_mm_s']:.3f} mm/s "
            f"({100 * spd:.1f} % lower; signed {pid['mean_signed_speed_error_mm_s']:.4f} -> "
            f"{dff['mean_signed_speed_error_mm_s']:.4f}; seed {sv_pid} -> {sv_dff} mm/s); "
            f"mean joint error deg PID {np.array2string(np.array(pid['mean_joint_error_deg'][:4]), precision=3)} "
            f"DFF {np.array2string(np.array(dff['mean_joint_error_deg'][:4]), precision=4)}"
        )
        assert pos >= 0.60  # seed 001 Sec. 5: 62.5 % (line) and 92.2 % (circle)
        assert spd >= 0.60
        ff = dff["feedforward"]
        lad, pso = np.array(ff["lad_objective"]), np.array(ff["pso_objective"])
        assert lad.shape == pso.shape == (6,)
        # LAD is the exact minimiser of eq. 14: PSO can only tie or lose
        assert np.all(lad <= pso * (1 + 1e-9) + 1e-12)
        assert all(c == ("lad" if l <= p else "pso") for c, l, p in zip(ff["chosen"], lad, pso))
        print(
            f"  eq. 14 objective LAD {np.array2string(lad, precision=4)}, PSO - LAD "
            f"{np.array2string(pso - lad, precision=1)} (N m)"
        )


def test_seed001_pid_is_the_dual_loop_without_gc_and_feedforward(spray6_trajectories) -> None:
    """Re-derive the PID strategy's command from the recorded signals (Table 1 gains, no q_ref')."""
    robot, trajs = spray6_trajectories
    t, q, qd, qdd = (a[:2001] for a in trajs["circle"])  # the first 0.5 s
    ver = simulate_references(robot, t, q, qd, qdd, VerifyOptions(controller="pid", plant="rigid"))
    tr = ver.tracking
    assert np.all(np.abs(tr.u - tr.u_applied) < 1e-12)  # no saturation: the linear law holds
    kv, kp, ti = table1_gains(robot.dof)  # seed 001 Table 1
    h = t[1] - t[0]
    e = ver.q_ref - tr.q
    # u_k = G (Kp (e_k + I_k / T) - qd_k), I_k = I_{k-1} + h e_k  =>  differences without I_0
    x = kp * (np.diff(e, axis=0) + h * e[1:] / ti) - np.diff(tr.qd, axis=0)
    du = np.diff(tr.u, axis=0)
    gain = np.sum(x * du, axis=0) / np.sum(x * x, axis=0)
    resid = np.abs(du - gain * x).max(axis=0) / np.abs(du).max(axis=0)
    assert np.all(resid < 1e-8)
    # with Gc(s) = s the reference rate would enter: that model does not fit the commands
    xg = x + np.diff(qd, axis=0)
    gain_g = np.sum(xg * du, axis=0) / np.sum(xg * xg, axis=0)
    assert np.abs(du - gain_g * xg).max(axis=0)[:4].min() > 1e3 * resid[:4].max()
    # G = J Kv = 3 Kp m with m the mean joint inertia (assumption of planner.sim.controller_setup)
    model, data = robot.model, robot.model.createData()
    m = np.mean([np.diag(pin.crba(model, data, robot.to_pinocchio(qi))) for qi in q[::20]], axis=0)
    ratio = gain / (kp * robot.from_pinocchio(m))
    print(
        f"\nPID strategy: command law residual {resid.max():.1e}; "
        f"J Kv / (Kp m) = {np.array2string(ratio, precision=3)}"
    )
    np.testing.assert_allclose(ratio, 3.0, rtol=0.05)


# ------------------------------------------------------------------------------------------------
# seed 002 robots: no axis_plant in their files -> the fallback
# ------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["puma-rail", "rv2fb-rail"])
def test_mdc_and_dual_loop_run_on_rail_robots(name: str) -> None:
    robot = robots.load(name)
    assert robot.axis_plant is None
    dur = 1.0  # assumption for the test: slow enough to stay inside the torque limits
    t = np.arange(int(dur * RATE_000) + 1) / RATE_000
    q_mid = 0.5 * (robot.lower + robot.upper) + np.array([0.3, 0.4, -0.5, 0.2, 0.6, 0.1, 0.0])
    amp = np.array([0.2, 0.15, 0.2, 0.3, 0.3, 0.4, 0.1])  # rad, rail m
    w = 2 * np.pi / dur
    q = q_mid + (0.5 - 0.5 * np.cos(w * t))[:, None] * amp
    qd = (0.5 * w * np.sin(w * t))[:, None] * amp
    qdd = (0.5 * w**2 * np.cos(w * t))[:, None] * amp
    assert robot.within_limits(q).all()
    runs = {
        "mdc/axis": simulate_references(robot, t, q, qd, qdd, VerifyOptions(controller="mdc")),
        "dff/rigid": simulate_references(robot, t, q, qd, qdd, VerifyOptions(controller="dff")),
    }
    for key, ver in runs.items():
        m = ver.metrics
        nums = [
            m["mean_tcp_error_mm"],
            m["max_tcp_error_mm"],
            m["mean_speed_error_mm_s"],
            m["realtime_factor"],
            *m["max_abs_error_mm"].values(),
            *m["max_joint_error_deg"],
            *m["mean_joint_error_deg"],
        ]
        assert np.all(np.isfinite(nums)), key
        assert m["joint_error_units"] == ["deg"] * 6 + ["mm"]  # the rail is prismatic
        assert m["max_tcp_error_mm"] < 5.0, key
        assert not m["warnings"], key
        print(
            f"\n{name} {key} at {m['rate_hz']:g} Hz: mean {m['mean_tcp_error_mm']:.4f} mm, max "
            f"{m['max_tcp_error_mm']:.4f} mm, rail {m['max_joint_error_deg'][-1]:.4f} mm"
        )
    assert "equivalent axis" in runs["mdc/axis"].metrics["axis_model"]
    assert runs["mdc/axis"].metrics["rate_hz"] == RATE_000
    assert len(runs["dff/rigid"].metrics["feedforward"]["lad_objective"]) == 7
    assert runs["dff/rigid"].metrics["torque_saturation_fraction"] == 0.0
    # twice as fast: the puma's joints hit their torque limits, and the metrics say so
    if name == "puma-rail":
        fast = simulate_references(
            robot, 0.5 * t[::2], q[::2], 2 * qd[::2], 4 * qdd[::2], VerifyOptions(controller="dff")
        )
        assert fast.metrics["torque_saturation_fraction"] > 0.0
        assert any("torque limit" in w for w in fast.metrics["warnings"])


# ------------------------------------------------------------------------------------------------
# resampling, bad input, output files
# ------------------------------------------------------------------------------------------------
def test_references_are_resampled_to_the_control_rate() -> None:
    robot = robots.load("suspended7")
    q_mid = np.array([0.5 * (robot.lower[0] + robot.upper[0]), -0.7, 0.0, -1.8, 0.0, 1.0, 0.0])
    amp, w = 0.2, 2 * np.pi * 0.5
    # a 250 Hz trajectory whose last step is shorter (trajectory.csv convention)
    t = np.append(np.arange(0, 1.0, 1 / RATE_000), 1.0 - 1e-3 + 1 / RATE_000)
    q = q_mid + amp * np.sin(w * t)[:, None]
    qd = amp * w * np.cos(w * t)[:, None] * np.ones(7)
    qdd = -amp * w**2 * np.sin(w * t)[:, None] * np.ones(7)
    ver = simulate_references(robot, t, q, qd, qdd, VerifyOptions(rate_hz=1000.0))
    np.testing.assert_allclose(np.diff(ver.t), 1e-3, rtol=1e-9)
    assert ver.t[0] == t[0] and t[-1] <= ver.t[-1] < t[-1] + 1e-3
    exact = q_mid + amp * np.sin(w * ver.t)[:, None]
    err = np.abs(ver.q_ref - exact).max()
    print(f"\nHermite resampling 250 Hz -> 1 kHz: largest error {err:.2e} rad")
    assert err < 1e-7
    assert ver.metrics["rate_hz"] == 1000.0 and ver.tracking.t.size == ver.t.size


def test_bad_input_is_refused() -> None:
    robot = robots.load("suspended7")
    t = np.arange(20) / RATE_000
    q = np.tile(np.array([3.0, -0.7, 0.0, -1.8, 0.0, 1.0, 0.0]), (20, 1))
    z = np.zeros_like(q)
    with pytest.raises(InputError, match="q:"):
        simulate_references(robot, t, q[:, :6], z, z)
    with pytest.raises(InputError, match="qd:"):
        simulate_references(robot, t, q, z[:-1], z)
    with pytest.raises(InputError, match="t:"):
        simulate_references(
            robot,
            t[[0, 1, 2, 2, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19]],
            q,
            z,
            z,
        )
    with pytest.raises(InputError, match="t:"):
        simulate_references(robot, t[::-1], q, z, z)
    with pytest.raises(InputError, match="t:"):
        simulate_references(robot, t[:, None], q, z, z)
    bad = z.copy()
    bad[7, 3] = np.nan
    with pytest.raises(InputError, match="qdd:"):
        simulate_references(robot, t, q, z, bad)
    bad_t = t.copy()
    bad_t[4] = np.inf
    with pytest.raises(InputError, match="t:"):
        simulate_references(robot, bad_t, q, z, z)
    with pytest.raises(InputError, match="spans"):
        simulate_references(robot, t, q, z, z, spans=[(1.0, 0.5)])
    with pytest.raises(InputError, match="spans"):
        simulate_references(robot, t, q, z, z, spans=[(5.0, 6.0)])
    with pytest.raises(InputError, match="controller"):
        VerifyOptions(controller="lqr")
    with pytest.raises(InputError, match="plant"):
        VerifyOptions(plant="flexible")
    with pytest.raises(InputError, match="rate_hz"):
        VerifyOptions(rate_hz=-250.0)
    with pytest.raises(InputError, match="counts_per_rev"):
        VerifyOptions(counts_per_rev=0)
    with pytest.raises(InputError, match="robot"):
        seed001_trajectories(robot)  # suspended7 is redundant


def test_write_tracking_files(tmp_path) -> None:
    robot, t, q, qd, qdd = _suspended7_circle(duration=1.0, radius=0.05)
    ver = simulate_references(robot, t, q, qd, qdd, VerifyOptions(counts_per_rev=2**20))
    assert isinstance(ver, Verification)
    simdir = tmp_path / "sim"
    written = write_tracking(simdir, ver, robot)
    names = {p.name for p in written}
    assert {"tracking.csv", "tracking.json"} <= names
    lines = (simdir / "tracking.csv").read_text().splitlines()
    assert lines[0].startswith("#") and "rad" in lines[0] and "[s]" in lines[0]
    n = robot.dof
    assert lines[1] == ",".join(
        ["t"] + [f"q{j}_ref" for j in range(1, n + 1)] + [f"q{j}" for j in range(1, n + 1)]
    )
    data = np.loadtxt(simdir / "tracking.csv", delimiter=",", skiprows=2)
    np.testing.assert_allclose(data[:, 0], ver.t, rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(data[:, 1 : n + 1], ver.q_ref, rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(data[:, n + 1 :], ver.q_meas, rtol=1e-8, atol=1e-12)
    metrics = json.loads((simdir / "tracking.json").read_text())
    assert metrics == json.loads(json.dumps(ver.metrics))
    assert metrics["max_abs_error_mm"]["z"] == ver.metrics["max_abs_error_mm"]["z"]
    assert {"tracking_error.png", "joint_errors.png"} <= names
    for name in ("tracking_error.png", "joint_errors.png"):
        assert (simdir / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not [p for p in simdir.iterdir() if p.name.startswith(".")]  # no temporary files left
    # writing again replaces the files in place
    write_tracking(simdir, ver, robot)
    assert sorted(p.name for p in simdir.iterdir()) == sorted(names)


# ------------------------------------------------------------------------------------------------
# the verdict: a verification that fails is a result with its reasons, not a pass
# ------------------------------------------------------------------------------------------------
def test_verdict_passes_within_tolerance_and_fails_below_the_measured_error(s7_runs) -> None:
    robot, (t, q, qd, qdd), spans, mdc, _ = s7_runs
    worst = max(mdc.metrics["max_abs_error_strokes_mm"].values())
    assert worst <= max(mdc.metrics["max_abs_error_mm"].values())  # the strokes are a part
    # seed 000 Table 8's 0.20 mm is the default tolerance; MDC on the axis plant meets it
    assert mdc.verdict.tolerance_mm == 0.20 and worst <= 0.20
    assert mdc.passed and mdc.verdict.failed == () and mdc.metrics["verdict"]["passed"] is True
    assert mdc.metrics["verdict"] == mdc.verdict.as_dict()
    strict = simulate_references(
        robot, t, q, qd, qdd, VerifyOptions(tolerance_mm=0.5 * worst), spans=spans
    )
    assert strict.metrics["max_abs_error_mm"] == mdc.metrics["max_abs_error_mm"]  # same run
    assert not strict.passed and strict.verdict.failed == ("error above tolerance",)
    assert f"{worst:.3f} mm" in strict.verdict.reasons[0]
    assert strict.metrics["verdict"]["failed"] == ["error above tolerance"]
    assert strict.metrics["verdict"]["tolerance_mm"] == pytest.approx(0.5 * worst)


def test_verdict_fails_an_unstable_dual_loop_and_torque_saturation() -> None:
    # seed 001's PID strategy (the dual loop's feedback) on suspended7's rigid plant: Table 1 with
    # the decoupled J is unstable there (joint coupling), so the arm design scales the velocity
    # loop by M(q) (planner.sim.dual_loop_design) and the loop is stable; the verdict then fails a
    # run whose radius or saturation is beyond its bounds, each with its reason
    from planner.sim.verdict import judge

    robot, t, q, qd, qdd = _suspended7_circle(duration=0.5, radius=0.05)
    opts = VerifyOptions(controller="pid", plant="rigid")
    ver = simulate_references(robot, t, q, qd, qdd, opts)
    m = ver.metrics
    assert m["dual_loop_spectral_radius"] < 1.0 and "unstable loop" not in ver.verdict.failed
    assert any("arm design" in a for a in m["assumptions"])
    unstable = judge({**m, "dual_loop_spectral_radius": 1.2}, opts)
    assert "unstable loop" in unstable.failed and not unstable.passed
    assert any("spectral radius 1.200" in r for r in unstable.reasons)
    saturated = judge({**m, "torque_saturation_fraction": 0.06}, opts)
    assert "torque saturation" in saturated.failed  # default 5 %
    lenient = VerifyOptions(controller="pid", plant="rigid", max_saturation_percent=100.0)
    assert (
        "torque saturation" not in judge({**m, "torque_saturation_fraction": 0.06}, lenient).failed
    )
    assert lenient.max_saturation_percent == 100.0


@pytest.mark.parametrize(
    "field,value",
    [
        ("tolerance_mm", 0.0),
        ("tolerance_mm", -0.1),
        ("tolerance_mm", float("nan")),
        ("tolerance_mm", True),
        ("tolerance_mm", "0.2"),
        ("max_saturation_percent", -1.0),
        ("max_saturation_percent", 100.5),
        ("max_saturation_percent", float("inf")),
    ],
)
def test_bad_verdict_options_are_refused(field: str, value: object) -> None:
    with pytest.raises(InputError, match=field):
        VerifyOptions(**{field: value})

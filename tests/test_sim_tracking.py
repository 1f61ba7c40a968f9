"""Tests of issue 18's controllers: MDC with model feedforward, the dual-loop design, MDC's refusal.

Oracles: the exact ZOH plant (the feedforward controller meets a disturbance-free reference
exactly at every sample); eq. 41's continuous inverse (the feedforward of a slow reference); the
spectral radius of the sampled dual loop computed two ways (the augmented matrix exponential of
:func:`planner.sim.stability.dual_loop_radius`, and the closed-loop matrix built column by column
from the controller's own command law against the exact ZOH of the linearised plant); seed 001's
spray6 keeps Table 1; the refusal message names the plant MDC was designed for.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import expm

import robots
from benchmarks.tracking_sweep import FACING_MIN, _shape
from planner.path.patterns.reach import SHOULDER, WORKSPACE_BOX
from planner.sim import (
    CONTROLLERS,
    MDC,
    AxisPlant,
    DualLoop,
    HoldStart,
    VerifyOptions,
    seed001_trajectories,
    simulate,
    simulate_references,
    table7_disturbance,
)
from planner.sim.controllers import MDCFeedforward
from planner.sim.dual_loop_design import INNER_LOOP_RATIO, design_gains
from planner.sim.plants import AXIS_TABLE6
from planner.sim.robot_model import friction, inertia_function, inertia_samples, mean_inertia
from planner.sim.stability import dual_loop_radius
from robots.errors import InputError

ROBOTS_DIR = Path(robots.__file__).resolve().parent

H = 1.0 / 250.0  # seed 000 Table 7: 250 Hz
A1, A2, B = AXIS_TABLE6.T  # seed 000 Table 6 averages


def _reference(seconds: float, seed: int, scale: float = 1.0):
    """A seeded smooth joint reference on the 250 Hz grid: sums of sines (rad, rad/s, rad/s^2)."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(round(seconds / H)) + 1) * H
    amp = scale * rng.uniform(0.05, 0.3, (3, 7))
    w = rng.uniform(1.0, 6.0, (3, 7))  # rad/s
    ph = rng.uniform(0.0, 2 * np.pi, (3, 7))
    arg = w[None] * t[:, None, None] + ph[None]
    q = np.sum(amp * np.sin(arg), axis=1)
    qd = np.sum(amp * w * np.cos(arg), axis=1)
    qdd = -np.sum(amp * w**2 * np.sin(arg), axis=1)
    return t, q, qd, qdd


def _run(controller, t, q, qd, qdd, disturbance=None, plant=None):
    ctl = HoldStart(controller, A1 * q[0] / B, q[0])
    return simulate(plant or AxisPlant(), ctl, t, q, qd, qdd, disturbance=disturbance)


# ------------------------------------------------------------------------------------------------
# MDC with model feedforward (beyond seed 000)
# ------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_feedforward_meets_a_disturbance_free_reference_exactly_at_the_samples(seed: int) -> None:
    t, q, qd, qdd = _reference(4.0, seed)
    ff = _run(MDCFeedforward(q, qd[0]), t, q, qd, qdd)
    seed_mdc = _run(MDC(), t, q, qd, qdd)
    # the exact ZOH plant, started on the reference: the position error stays at rounding level
    assert np.max(np.abs(ff.error)) < 1e-12
    assert np.max(np.abs(seed_mdc.error)) > 1e-6  # the seed's law does not (an oracle can fail)


def test_feedforward_is_eq41_inverse_for_a_slow_reference() -> None:
    # a slow reference: u_ff -> (y'' + a2 y' + a1 y) / b averaged over the sample (eq. 41)
    t, q, qd, qdd = _reference(6.0, 3, scale=0.2)
    ctl = MDCFeedforward(q, qd[0])
    ctl.reset(H, 7)
    mid = 0.5 * (t[:-1] + t[1:])
    rng = np.random.default_rng(3)  # the same draws as _reference(.., 3)
    amp = 0.2 * rng.uniform(0.05, 0.3, (3, 7))
    w = rng.uniform(1.0, 6.0, (3, 7))
    ph = rng.uniform(0.0, 2 * np.pi, (3, 7))
    arg = w[None] * mid[:, None, None] + ph[None]
    ym = np.sum(amp * np.sin(arg), axis=1)
    ydm = np.sum(amp * w * np.cos(arg), axis=1)
    yddm = -np.sum(amp * w**2 * np.sin(arg), axis=1)
    inverse = (yddm + A2 * ydm + A1 * ym) / B
    skip = 60  # the sampled zero's ringing from the first sample has died out (|p| <= 0.89)
    err = np.abs(ctl.u_ff[skip:-1] - inverse[skip:])
    scale = np.max(np.abs(inverse), axis=0)
    assert np.all(np.max(err, axis=0) < 2e-3 * scale)
    assert np.all(np.abs(ctl.zero) < 1.0)


def test_feedforward_with_the_table7_disturbance_beats_seed_mdc_and_is_refused_on_rigid() -> None:
    t, q, qd, qdd = _reference(4.0, 4)
    dist = table7_disturbance()  # seed 000 Table 7: 4 sin(4 pi t)
    ff = np.max(np.abs(_run(MDCFeedforward(q, qd[0]), t, q, qd, qdd, dist).error))
    seed_mdc = np.max(np.abs(_run(MDC(), t, q, qd, qdd, dist).error))
    print(
        f"\nmax joint error with the Table 7 disturbance: MDC {seed_mdc:.2e}, MDC-FF {ff:.2e} rad"
    )
    assert ff < 0.25 * seed_mdc
    assert "mdc-ff" in CONTROLLERS and VerifyOptions(controller="mdc-ff").control_rate_hz == 250.0


def test_feedforward_without_lead_is_as_robust_as_seed_mdc_on_table6_rows() -> None:
    # the plant at Table 6's other rows, the model at the averages (gain ratios 0.28-1.72)
    from planner.sim.plants import AXIS_TABLE6_ORIGIN, AXIS_TABLE6_OTHER

    t, q, qd, qdd = _reference(4.0, 5)
    dist = table7_disturbance()
    for rows in (AXIS_TABLE6_ORIGIN, AXIS_TABLE6_OTHER):
        pa1, pa2, pb = rows.T
        plant = AxisPlant(pa1, pa2, pb)
        runs = {}
        for name, ctl in (("mdc", MDC()), ("mdc-ff", MDCFeedforward(q, qd[0], lead=0.0))):
            held = HoldStart(ctl, pa1 * q[0] / pb, q[0])
            runs[name] = np.max(
                np.abs(simulate(plant, held, t, q, qd, qdd, disturbance=dist).error)
            )
        assert runs["mdc-ff"] < 3.0 * runs["mdc"] and runs["mdc-ff"] < 0.01  # bounded, rad


@pytest.mark.parametrize("controller", ["mdc", "mdc-ff"])
def test_mdc_on_the_rigid_plant_is_refused_naming_its_plant(controller: str) -> None:
    robot = robots.load("suspended7")
    t = np.arange(101) * H
    q = np.tile(0.5 * (robot.lower + robot.upper), (t.size, 1))
    zero = np.zeros_like(q)
    with pytest.raises(InputError, match="designed for seed 000's identified per-axis plant") as e:
        simulate_references(
            robot, t, q, zero, zero, VerifyOptions(controller=controller, plant="rigid")
        )
    assert "plant 'axis'" in str(e.value) and "'rigid'" in str(e.value)


# ------------------------------------------------------------------------------------------------
# dual loop: the design for an arm whose Table 1 loop is unstable
# ------------------------------------------------------------------------------------------------
def _linearised(robot, q):
    mats = inertia_samples(robot, q)
    inv = np.linalg.inv(mats)
    viscous, _ = friction(robot)
    return mats, inv, inv * viscous[None, None, :]


def _radius_by_columns(gains, mats, damping, h: float) -> float:
    """Largest spectral radius of the sampled loop built from ``DualLoop.command`` itself.

    Per sample: state ``[q, q', I]`` at zero reference, the plant ``q'' = M^-1 u - D q'`` held
    over ``h`` (exact ZOH by the matrix exponential), column ``j`` = the next state from basis
    state ``j`` through the controller's own law (no code shared with ``dual_loop_radius``).
    """
    from planner.sim.controllers import Reference

    n = mats.shape[-1]
    zero = np.zeros(n)
    worst = 0.0
    for mass, d in zip(mats, damping):
        cont = np.zeros((3 * n, 3 * n))
        cont[:n, n : 2 * n] = np.eye(n)
        cont[n : 2 * n, n : 2 * n] = -d
        cont[n : 2 * n, 2 * n :] = np.linalg.inv(mass)
        e = expm(cont * h)
        loop = DualLoop(
            kv=gains.kv,
            kp=gains.kp,
            ti=gains.ti,
            inertia_matrix=lambda q, m=mass: m * gains.inertia,
            inertia_every=1,
        )
        cl = np.zeros((3 * n, 3 * n))
        for j in range(3 * n):
            x = np.eye(3 * n)[j]
            loop.reset(h, n)
            loop.integral = x[2 * n :].copy()
            u = loop.command(0, x[:n], x[n : 2 * n], Reference(zero, zero, zero))
            nxt = e[: 2 * n, : 2 * n] @ x[: 2 * n] + e[: 2 * n, 2 * n :] @ u
            cl[:, j] = np.concatenate([nxt, loop.integral])
        worst = max(worst, float(np.max(np.abs(np.linalg.eigvals(cl)))))
    return worst


def _circle_reference(robot):
    q0 = np.array([0.5 * (robot.lower[0] + robot.upper[0]), -0.7, 0.0, -1.8, 0.0, 1.0, 0.0])
    s = np.linspace(0.0, 1.0, 40)[:, None]
    return q0 + 0.3 * np.sin(2 * np.pi * s) * np.array([1.0, 0.5, 1.0, -0.5, 1.0, 0.5, 1.0])


def test_dual_loop_design_radius_two_ways_and_spray6_keeps_table1() -> None:
    h = 1.0 / 4000.0
    robot = robots.load("suspended7")
    mats, inv, damp = _linearised(robot, _circle_reference(robot))
    sub = slice(None, None, 8)  # a few samples keep the column-by-column oracle fast
    gains = design_gains(inv[sub], np.zeros(7), damp[sub], mean_inertia(mats), h)
    assert gains.coupled and gains.radius < 1.0 and "arm design" in gains.source
    table1 = dual_loop_radius(
        inv[sub],
        np.zeros(7),
        damp[sub],
        INNER_LOOP_RATIO * gains.kp * mean_inertia(mats) / 100.0,
        h,
    )
    assert table1 >= 1.0  # the decoupled Table 1 loop is unstable on this arm (joint coupling)
    by_columns = _radius_by_columns(gains, mats[sub], damp[sub], h)
    print(f"\nsuspended7 dual loop: radius {gains.radius:.6f} (expm) vs {by_columns:.6f} (columns)")
    assert by_columns == pytest.approx(gains.radius, abs=1e-9)
    spray6 = robots.load("spray6")
    _, q6, _, _ = seed001_trajectories(spray6)["circle"]
    m6, inv6, damp6 = _linearised(spray6, q6)
    g6 = design_gains(inv6, np.zeros(6), damp6, mean_inertia(m6), h)
    assert g6.source == "seed 001 Table 1" and g6.sigma == 1.0 and not g6.coupled
    assert g6.radius < 1.0


def test_dff_on_suspended7_rigid_plant_is_stable_and_unsaturated() -> None:
    robot = robots.load("suspended7")
    rate = 250.0
    t = np.arange(int(0.6 * rate) + 1) / rate
    q0 = np.array([0.5 * (robot.lower[0] + robot.upper[0]), -0.7, 0.0, -1.8, 0.0, 1.0, 0.0])
    s = 0.5 - 0.5 * np.cos(np.pi * t / t[-1])
    q = q0 + 0.2 * s[:, None]
    qd = np.gradient(q, t, axis=0)
    qdd = np.gradient(qd, t, axis=0)
    m = simulate_references(robot, t, q, qd, qdd, VerifyOptions(controller="dff")).metrics
    print(
        f"\ndff on suspended7: radius {m['dual_loop_spectral_radius']:.4f}, max {m['max_tcp_error_mm']:.3f} mm"
    )
    assert m["dual_loop_spectral_radius"] < 1.0 and m["torque_saturation_fraction"] == 0.0
    assert not m["warnings"] and m["max_tcp_error_mm"] < 5.0


def test_inertia_function_matches_pinocchio_order_samples() -> None:
    for name in ("suspended7", "puma-rail"):
        robot = robots.load(name)
        q = 0.5 * (robot.lower + robot.upper) + 0.1
        m = inertia_function(robot)(q)
        np.testing.assert_allclose(m, inertia_samples(robot, q[None])[0], atol=0.0)
        np.testing.assert_allclose(m, m.T, atol=0.0)
        assert np.all(np.linalg.eigvalsh(m) > 0.0)


def test_sweep_shapes_lie_in_the_table2_box_facing_the_arm() -> None:
    rng = np.random.default_rng(5)
    for kind in ("rectangle", "circle", "random"):
        for _ in range(5):
            path, pts = _shape(kind, rng)
            ax = path.strokes[0].axes[0]
            centre = pts.mean(axis=0)
            to_arm = (SHOULDER - centre) / np.linalg.norm(SHOULDER - centre)
            assert -ax @ to_arm >= FACING_MIN - 1e-12  # the plane's normal faces the arm
            # the sampled points lie in one plane perpendicular to the spray axis
            assert np.ptp((pts - pts[0]) @ ax) < 1e-9
    assert WORKSPACE_BOX.shape == (3, 2)


def test_a_robot_without_masses_is_refused_naming_what_it_lacks(tmp_path) -> None:
    """A probe's UR10e file (no [[inertia]]) got 'found diagonal array([0., 0., ...])' from
    simulate: a Python repr and no word of the missing tables.  The message names them; a file
    whose last link alone has no mass names that joint with its (zero) inertia and unit."""
    full = (ROBOTS_DIR / "spray6.toml").read_text().replace("armature = ", "# armature = ")
    (tmp_path / "bare.toml").write_text(full.split("[[inertia]]")[0])
    bare = robots.load(tmp_path / "bare.toml")
    q = np.zeros((3, bare.dof))
    with pytest.raises(InputError) as err:
        inertia_samples(bare, q)
    text = str(err.value)
    assert "array(" not in text and "no link masses at all" in text and "[[inertia]]" in text
    (tmp_path / "five.toml").write_text(full[: full.rindex("[[inertia]]")])  # joints 1..5
    with pytest.raises(InputError) as err:
        inertia_samples(robots.load(tmp_path / "five.toml"), q)
    assert "none on q6 0 kg m^2" in str(err.value)
    inertia_samples(robots.load("spray6"), q)  # the bundled file passes


def test_mdc_ff_at_too_high_a_rate_says_which_controller_and_what_to_change() -> None:
    """At 4 kHz the sampled model's zero nears the unit circle (|p| >= ZERO_RADIUS_MAX): refused
    as infeasible, the message in the user's words (the controller's name, the rate's option)."""
    from planner.sim.controllers.mdc_feedforward import MDCFeedforward
    from robots.errors import InfeasibleError

    ctrl = MDCFeedforward(np.zeros((10, 7)), np.zeros(7))
    ctrl.reset(1.0 / 250.0, 7)  # seed 000 Table 7's rate: fine
    with pytest.raises(InfeasibleError, match=r"controller mdc-ff: .*plan --rate") as err:
        MDCFeedforward(np.zeros((10, 7)), np.zeros(7)).reset(1.0 / 4000.0, 7)
    assert "MDCFeedforward" not in str(err.value)

"""Plants, controllers and feedforward identification (planner.sim.plants, planner.sim.controllers,
planner.sim.identify, solvers.identification).

Oracles: scipy.integrate.solve_ivp on independent ODE formulations, an Euler plant on which the
MDC law must be dead-beat, energy conservation, exact synthetic data for the LAD fit.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

from planner.sim.controllers import (
    MDC,
    PID,
    DualLoop,
    Reference,
    simulate,
    table1_gains,
)
from planner.sim.identify import identify_feedforward
from planner.sim.plants import (
    AXIS_TABLE6,
    AXIS_TABLE6_OTHER,
    AxisPlant,
    RigidBodyPlant,
    SineDisturbance,
    table7_disturbance,
)
from robots.errors import InfeasibleError, InputError
from solvers.identification import (
    FitResult,
    lad_fit,
    lowpass,
    objective,
    pick_better,
    pso_fit,
)

H250 = 1.0 / 250.0  # seed 000 Table 7: 250 Hz


def _sines(t: np.ndarray, n: int, amp: float, freq: float, offset: np.ndarray | float = 0.0):
    """Sine references per axis with distinct phases: q, q', q''."""
    ph = np.arange(n) * 0.7
    w = 2.0 * np.pi * freq
    arg = w * t[:, None] + ph
    return offset + amp * np.sin(arg), amp * w * np.cos(arg), -amp * w * w * np.sin(arg)


def _axis_rhs(a1, a2, b, u_of_t, d_of_t):
    """Independent first-order ODE of eq. 41 for all axes (state [y..., y'...])."""
    n = a1.size

    def rhs(t, s):
        y, yd = s[:n], s[n:]
        return np.concatenate([yd, -a2 * yd - a1 * y + b * u_of_t(t) + d_of_t(t)])

    return rhs


def _axis_reference(a1, a2, b, u_of_t, d_of_t, y0, yd0, t_eval, atol):
    """Eq. 41 from ``(y0, yd0)`` at ``t = 0`` by ``solve_ivp`` (DOP853), sampled at ``t_eval``."""
    return solve_ivp(
        _axis_rhs(a1, a2, b, u_of_t, d_of_t),
        (0, t_eval[-1]),
        np.concatenate([y0, yd0]),
        method="DOP853",
        rtol=1e-13,
        atol=atol,
        t_eval=t_eval,
    )


# ------------------------------------------------------------------------------------------------
# AxisPlant
# ------------------------------------------------------------------------------------------------
def test_axis_plant_exact_step_matches_solve_ivp() -> None:
    a1, a2, b = AXIS_TABLE6.T
    plant = AxisPlant()
    u = a1 / b  # steady state y = 1 rad
    y0, yd0 = np.full(7, 0.1), np.full(7, -0.2)
    plant.reset(y0, yd0)
    n_steps = 250
    traj = [plant.state]
    for k in range(n_steps):
        plant.step(u, k * H250, H250)
        traj.append(plant.state)
    ys = np.array([s[0] for s in traj])
    yds = np.array([s[1] for s in traj])
    t_eval = np.arange(n_steps + 1) * H250
    sol = _axis_reference(a1, a2, b, lambda t: u, lambda t: 0.0, y0, yd0, t_eval, atol=1e-14)
    err_y = np.max(np.abs(ys - sol.y[:7].T))
    err_yd = np.max(np.abs(yds - sol.y[7:].T))
    print(f"\nAxisPlant step: max |y err| {err_y:.2e} rad, |y' err| {err_yd:.2e} rad/s")
    assert err_y < 1e-8
    assert err_yd < 1e-8 * max(1.0, np.max(np.abs(yds)))


def test_axis_plant_zoh_sine_input_and_exact_sine_disturbance() -> None:
    a1, a2, b = AXIS_TABLE6.T
    rng = np.random.default_rng(7)
    y0, yd0 = rng.uniform(-0.5, 0.5, 7), rng.uniform(-1, 1, 7)
    n_steps = 100
    t_k = np.arange(n_steps + 1) * H250
    # (1) sine *input*, sampled and held: solve_ivp segment by segment with the held value
    u_k = 1e-3 * np.sin(2 * np.pi * 3.0 * t_k)[:, None] * np.ones(7)
    plant = AxisPlant()
    plant.reset(y0, yd0)
    s = np.concatenate([y0, yd0])
    worst = 0.0
    for k in range(n_steps):
        plant.step(u_k[k], t_k[k], H250)
        uk = u_k[k]
        sol = solve_ivp(
            _axis_rhs(a1, a2, b, lambda t, uk=uk: uk, lambda t: 0.0),
            (t_k[k], t_k[k + 1]),
            s,
            method="DOP853",
            rtol=1e-13,
            atol=1e-15,
        )
        s = sol.y[:, -1]
        y, yd = plant.state
        worst = max(worst, np.max(np.abs(y - s[:7])), np.max(np.abs(yd - s[7:])) / 10.0)
    print(f"\nAxisPlant ZOH sine input: max err {worst:.2e}")
    assert worst < 1e-8
    # (2) Table 7 disturbance 4 sin(4 pi t) as a continuous acceleration: exact exosystem
    dist = table7_disturbance()
    plant.reset(y0, yd0)
    states = [plant.state]
    for k in range(n_steps):
        plant.step(np.zeros(7), t_k[k], H250, dist)
        states.append(plant.state)
    sol = _axis_reference(
        a1, a2, b, lambda t: 0.0, lambda t: 4.0 * np.sin(4 * np.pi * t), y0, yd0, t_k, atol=1e-15
    )
    err = max(
        np.max(np.abs(np.array([x[0] for x in states]) - sol.y[:7].T)),
        np.max(np.abs(np.array([x[1] for x in states]) - sol.y[7:].T)),
    )
    print(f"AxisPlant exact sine disturbance: max err {err:.2e}")
    assert err < 1e-8
    # (3) the same disturbance as a generic callable (first-order hold): small, measured error
    plant.reset(y0, yd0)
    foh = []
    for k in range(n_steps):
        plant.step(np.zeros(7), t_k[k], H250, lambda t: 4.0 * np.sin(4 * np.pi * t))
        foh.append(plant.state[0])
    err_foh = np.max(np.abs(np.array(foh) - sol.y[:7, 1:].T))
    print(f"AxisPlant FOH of 4 sin(4 pi t): max |y err| {err_foh:.2e} rad")
    assert 0.0 < err_foh < 5e-6


def test_axis_plant_disturbance_entry_and_quantisation() -> None:
    rng = np.random.default_rng(3)
    y0, yd0 = rng.uniform(-1, 1, 7), rng.uniform(-1, 1, 7)
    d = rng.uniform(-1e-3, 1e-3, 7)
    u = rng.uniform(-1e-3, 1e-3, 7)
    p_in = AxisPlant(disturbance_entry="input")
    p_ref = AxisPlant()
    p_in.reset(y0, yd0)
    p_ref.reset(y0, yd0)
    for k in range(20):
        p_in.step(u, k * H250, H250, lambda t: d)
        p_ref.step(u + d, k * H250, H250)  # "input" entry == adding d to u
    np.testing.assert_allclose(p_in.state[0], p_ref.state[0], rtol=0, atol=1e-12)
    counts = 2**16
    pq = AxisPlant(counts_per_rev=counts)
    pq.reset(y0, yd0)
    pq.step(u, 0.0, H250)
    yq, ydq = pq.measure()
    res = 2 * np.pi / counts
    assert np.allclose(yq / res, np.round(yq / res), atol=1e-9)
    assert np.max(np.abs(yq - pq.state[0])) <= 0.5 * res + 1e-15
    # rate = backward difference of quantised positions
    np.testing.assert_allclose(ydq, (yq - np.round(y0 / res) * res) / H250, atol=1e-12)


def test_axis_plant_input_errors() -> None:
    with pytest.raises(InputError, match="a1"):
        AxisPlant(a1=[1.0, 2.0], a2=[1.0, 2.0, 3.0], b=[1.0, 1.0])
    p = AxisPlant()
    with pytest.raises(InputError, match="q0"):
        p.reset(np.zeros(6), np.zeros(7))
    p.reset(np.zeros(7), np.zeros(7))
    with pytest.raises(InputError, match="u"):
        p.step(np.full(7, np.nan), 0.0, H250)
    with pytest.raises(InputError, match="disturbance"):
        p.step(np.zeros(7), 0.0, H250, lambda t: np.zeros(3))


# ------------------------------------------------------------------------------------------------
# MDC
# ------------------------------------------------------------------------------------------------
class _EulerAxisPlant:
    """Forward-Euler discretisation of eq. 41 plus a constant acceleration disturbance.

    On this plant the MDC law (which predicts with one Euler step) must be dead-beat: from the
    second sample on, every sample lies on the manifold x2 + c x1 = 0 and u_es = -d/b.
    """

    def __init__(self, a1, a2, b, d):
        self.a1, self.a2, self.b, self.d = a1, a2, b, d

    def step(self, y, yd, u, h):
        return y + h * yd, yd + h * (-self.a2 * yd - self.a1 * y + self.b * u + self.d)


def test_mdc_is_deadbeat_on_the_euler_model() -> None:
    rng = np.random.default_rng(11)
    for _ in range(20):
        n = 7
        a1, a2, b = AXIS_TABLE6.T * rng.uniform(0.5, 1.5, (3, 1))
        d = rng.uniform(-5, 5, n)
        c = rng.uniform(5, 40)
        plant = _EulerAxisPlant(a1, a2, b, d)
        mdc = MDC(a1, a2, b, c=c)
        mdc.reset(H250, n)
        # Euler-consistent reference from random accelerations
        yr, ydr = rng.uniform(-1, 1, n), rng.uniform(-1, 1, n)
        y, yd = yr + rng.uniform(-0.1, 0.1, n), ydr + rng.uniform(-0.1, 0.1, n)
        for k in range(12):
            qdd = rng.uniform(-2, 2, n)
            u = mdc.command(k, y, yd, Reference(yr, ydr, qdd))
            if k >= 2:
                x1, x2 = yr - y, ydr - yd
                assert np.max(np.abs(x2 + c * x1)) < 1e-9
                np.testing.assert_allclose(mdc.u_es, -d / b, rtol=1e-7, atol=1e-12)
            y, yd = plant.step(y, yd, u, H250)
            yr, ydr = yr + H250 * ydr, ydr + H250 * qdd


def test_mdc_law_equals_eq45_to_47_generic_form() -> None:
    """Eqs. 45-47 written for a generic chain x_n' = f + beta u (n = 2) give the same u."""
    rng = np.random.default_rng(5)
    mdc = MDC()
    mdc.reset(H250, 7)
    a1, a2, b = AXIS_TABLE6.T
    beta, c, h = -b, 20.0, H250  # seed 000 Table 7: c = 20
    u_es, x2_star = np.zeros(7), None
    for k in range(30):
        y, yd = rng.uniform(-1, 1, 7), rng.uniform(-1, 1, 7)
        ref = Reference(*rng.uniform(-1, 1, (3, 7)))
        x = [ref.q - y, ref.qd - yd]
        f = ref.qdd + a2 * (ref.qd - x[1]) + a1 * (ref.q - x[0])
        if x2_star is not None:
            u_es = u_es - (x[1] - x2_star) / (beta * h)  # eq. 46
        ssum = c * (x[0] + h * x[1])
        u_seed = -f / beta - (ssum + x[1]) / (beta * h) + u_es  # eq. 45
        x2_star = -ssum  # eq. 47
        np.testing.assert_allclose(mdc.command(k, y, yd, ref), u_seed, rtol=1e-12, atol=1e-15)


def test_mdc_tracks_table6_plant_with_disturbance_and_beats_pid() -> None:
    t = np.arange(0.0, 10.0 + 1e-12, H250)
    q, qd, qdd = _sines(t, 7, 0.5, 0.2)
    dist = table7_disturbance()
    mdc = simulate(AxisPlant(), MDC(), t, q, qd, qdd, disturbance=dist)
    a1, a2, b = AXIS_TABLE6.T
    # PID with a triple pole at -100 rad/s (a faster pole is unstable at 250 Hz here)
    pid = simulate(
        AxisPlant(), PID.pole_placement(a1, a2, b, 100.0), t, q, qd, qdd, disturbance=dist
    )
    late = t > 2.0  # exclude PID's start-up transient for the steady comparison
    mdc_max, pid_max = mdc.max_abs_error.max(), pid.max_abs_error.max()
    pid_late = np.abs(pid.error[late]).max()
    print(
        f"\nMDC max joint error {mdc_max:.2e} rad (per axis {np.array2string(mdc.max_abs_error, precision=1)}); "
        f"PID max {pid_max:.2e} rad, PID after 2 s {pid_late:.2e} rad; "
        f"MDC {mdc.realtime_factor:.0f} sim-s per wall-s"
    )
    assert mdc_max < 1e-4
    assert pid_max > 10 * mdc_max
    assert pid_late > 2 * mdc_max
    # robustness: the plant at "another position" (Table 6), the controller on the averages
    other = simulate(AxisPlant(*AXIS_TABLE6_OTHER.T), MDC(), t, q, qd, qdd, disturbance=dist)
    print(f"MDC on the 'another position' plant: max {other.max_abs_error.max():.2e} rad")
    assert other.max_abs_error.max() < 3e-3


def test_mdc_with_encoder_and_saturation_stays_bounded() -> None:
    t = np.arange(0.0, 4.0 + 1e-12, H250)
    q, qd, qdd = _sines(t, 7, 0.5, 0.2)
    counts = 2**20  # assumption for the test: a 20-bit joint encoder
    tr = simulate(
        AxisPlant(counts_per_rev=counts), MDC(), t, q, qd, qdd, disturbance=table7_disturbance()
    )
    print(f"\nMDC with a 20-bit encoder: max {tr.max_abs_error.max():.2e} rad")
    assert tr.max_abs_error.max() < 1e-3
    # a limit 1.5x the input needed in steady tracking clips the recovery from a 0.1 rad start
    # error; the prediction uses the applied input, so u_es does not wind up
    free = simulate(AxisPlant(), MDC(), t, q, qd, qdd)
    lim = 1.5 * np.abs(free.u).max(axis=0)
    tr = simulate(AxisPlant(), MDC(u_limit=lim), t, q, qd, qdd, q0=q[0] + 0.1)
    clipped = np.abs(tr.u) >= lim - 1e-15
    assert np.all(np.abs(tr.u) <= lim + 1e-15) and np.all(clipped.any(axis=0))
    late = np.abs(tr.error[t > 2.0]).max()
    assert late < 2 * free.max_abs_error.max()


# ------------------------------------------------------------------------------------------------
# RigidBodyPlant
# ------------------------------------------------------------------------------------------------
def _sample_model() -> pin.Model:
    return pin.buildSampleModelManipulator()


def _oracle_rhs(model: pin.Model, armature, viscous, coulomb, vc, tau):
    """Independent forward dynamics: M(q) without armature (crba) + diag(Ja), rnea bias."""
    m0 = model.copy()
    m0.armature = np.zeros(model.nv)
    data = m0.createData()
    n = model.nv

    def rhs(t, s):
        q, v = s[:n], s[n:]
        mass = pin.crba(m0, data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T + np.diag(armature)
        bias = pin.rnea(m0, data, q, v, np.zeros(n))
        fr = viscous * v + coulomb * np.tanh(v / vc)
        return np.concatenate([v, np.linalg.solve(mass, tau - bias - fr)])

    return rhs


def _oracle_errors(
    model: pin.Model, q0, v0, tau, substeps, integrator: str = "rk4"
) -> dict[int, float]:
    """Final joint error [rad] against ``solve_ivp`` on :func:`_oracle_rhs` after 100 steps at
    250 Hz, per sub-step count, of the plant with friction and the constant torque ``tau``."""
    arm = np.full(6, 0.1)
    visc, coul, vc = np.full(6, 0.5), np.full(6, 1.0), 0.05
    h, n_steps = H250, 100
    ref = solve_ivp(
        _oracle_rhs(model, arm, visc, coul, vc, tau),
        (0, n_steps * h),
        np.concatenate([q0, v0]),
        method="DOP853",
        rtol=1e-12,
        atol=1e-12,
    )
    errs = {}
    for sub in substeps:
        plant = RigidBodyPlant(
            model,
            armature=arm,
            viscous=visc,
            coulomb=coul,
            coulomb_velocity=vc,
            torque_limit=np.inf,
            substeps=sub,
            integrator=integrator,
        )
        plant.reset(q0, v0)
        for k in range(n_steps):
            plant.step(tau, k * h, h)
        errs[sub] = np.max(np.abs(plant.state[0] - ref.y[:6, -1]))
    return errs


def test_rigid_plant_rk4_accuracy_and_energy() -> None:
    model = _sample_model()
    rng = np.random.default_rng(2)
    q0, v0 = rng.uniform(-1, 1, 6), rng.uniform(-0.5, 0.5, 6)
    arm = np.full(6, 0.1)
    h, n_steps = H250, 100
    # friction-free, torque-free: energy must be conserved to RK4 accuracy
    drift = {}
    for sub in (2, 4):
        plant = RigidBodyPlant(model, armature=arm, torque_limit=np.inf, substeps=sub)
        plant.reset(q0, v0)
        e0 = plant.energy()
        for k in range(n_steps):
            plant.step(np.zeros(6), k * h, h)
        drift[sub] = abs(plant.energy() - e0) / max(abs(e0), 1.0)
    print(
        f"\nRK4 energy drift over {n_steps * h:.1f} s: 2 sub-steps {drift[2]:.2e}, 4 sub-steps {drift[4]:.2e}"
    )
    assert drift[4] < 1e-6
    assert drift[2] > 8 * drift[4]  # fourth order: ideally 16x
    # with friction and a constant torque vs solve_ivp on an independent formulation
    tau = rng.uniform(-5, 5, 6)
    errs = _oracle_errors(model, q0, v0, tau, (4, 8))
    print(
        f"RK4 vs solve_ivp after {n_steps * h:.1f} s: 4 sub-steps {errs[4]:.2e} rad, 8 sub-steps {errs[8]:.2e} rad"
    )
    assert errs[4] < 1e-6
    assert errs[4] > 8 * errs[8]


def test_rigid_plant_midpoint_is_second_order_and_matches_the_oracle() -> None:
    model = _sample_model()
    rng = np.random.default_rng(3)
    q0, v0 = rng.uniform(-1, 1, 6), rng.uniform(-0.5, 0.5, 6)
    tau = rng.uniform(-5, 5, 6)
    h, n_steps = H250, 100
    # 0.25 ms (the verify default at 4 kHz) and 0.125 ms sub-steps
    errs = _oracle_errors(model, q0, v0, tau, (16, 32), integrator="midpoint")
    print(
        f"\nmidpoint vs solve_ivp after {n_steps * h:.1f} s: 0.25 ms {errs[16]:.2e} rad, 0.125 ms {errs[32]:.2e} rad"
    )
    assert errs[16] < 1e-5
    assert 3.0 < errs[16] / errs[32] < 5.0  # second order: ideally 4x
    with pytest.raises(InputError, match="integrator"):
        RigidBodyPlant(model, integrator="euler")  # type: ignore[arg-type]


def test_rigid_plant_midpoint_closed_loop_matches_rk4() -> None:
    """The integrator choice of planner.sim.rates (midpoint at 4 kHz) against RK4 with 4 sub-steps."""
    model = _sample_model()
    h = 1.0 / 4000.0
    t = np.arange(0.0, 2.0 + 1e-12, h)
    q, qd, qdd = _sines(t, 6, 0.3, 0.5)
    lim, visc, coul = np.full(6, 200.0), np.full(6, 2.0), np.full(6, 4.0)
    arm = np.full(6, 0.05)
    model.armature = arm
    mass = np.diag(pin.crba(model, model.createData(), q[0]))
    kp = 40.0
    inertia = 3.0 * kp * mass / 100.0  # inner bandwidth 3 Kp with Kv = 100, as in planner.sim
    runs = {}
    for integ, sub in (("rk4", 4), ("midpoint", 1)):
        plant = RigidBodyPlant(
            model,
            armature=arm,
            viscous=visc,
            coulomb=coul,
            coulomb_velocity=0.02,
            torque_limit=lim,
            substeps=sub,
            integrator=integ,
        )
        loop = DualLoop(kp=kp, inertia=inertia, u_limit=lim)
        runs[integ] = simulate(plant, loop, t, q, qd, qdd)
    diff = np.max(np.abs(runs["rk4"].q_true - runs["midpoint"].q_true))
    track = np.max(np.abs(runs["rk4"].error))
    print(
        f"\nclosed loop, 2 s at 4 kHz: midpoint vs RK4 {diff:.2e} rad; tracking error {track:.2e} rad"
    )
    assert diff < 1e-6
    assert diff < 1e-3 * track  # the integrator is invisible next to what is being measured


def test_rigid_plant_gravity_direction_friction_and_saturation() -> None:
    rng = np.random.default_rng(4)
    for sign in (-1.0, 1.0):
        model = _sample_model()
        model.gravity.linear = np.array([0.0, 0.0, sign * 9.81])  # e.g. a suspended mount flips it
        plant = RigidBodyPlant(model, torque_limit=np.inf)
        data = plant.model.createData()
        for _ in range(5):
            q0 = rng.uniform(-1.5, 1.5, 6)
            plant.reset(q0, np.zeros(6))
            pin.centerOfMass(plant.model, data, q0)
            c0 = data.com[0].copy()
            for k in range(10):
                plant.step(np.zeros(6), k * H250, H250)
            pin.centerOfMass(plant.model, data, plant.state[0])
            # released from rest, the centre of mass moves along gravity
            assert np.dot(data.com[0] - c0, model.gravity.linear) > 0.0
    # friction only removes energy
    plant = RigidBodyPlant(_sample_model(), viscous=0.3, coulomb=0.5, torque_limit=np.inf)
    plant.reset(rng.uniform(-1, 1, 6), rng.uniform(-1, 1, 6))
    energies = [plant.energy()]
    for k in range(50):
        plant.step(np.zeros(6), k * H250, H250)
        energies.append(plant.energy())
    assert np.all(np.diff(energies) < 1e-9)
    # saturation: the sample model's effortLimit (10 N m) by default
    plant = RigidBodyPlant(_sample_model())
    np.testing.assert_allclose(
        plant.applied_input(np.array([20.0, -20, 5, 0, 11, -3])), [10, -10, 5, 0, 10, -3]
    )
    with pytest.raises(InputError, match="model"):
        RigidBodyPlant("not a model")  # type: ignore[arg-type]


# ------------------------------------------------------------------------------------------------
# DualLoop, identification
# ------------------------------------------------------------------------------------------------
def test_dual_loop_gains_and_rate_check() -> None:
    kv, kp, ti = table1_gains(6)
    np.testing.assert_allclose(kp[:4], [40, 400, 1000, 2000])  # seed 001 Table 1
    np.testing.assert_allclose(kp[:4] * ti[:4], 2.0)  # seed 001 eq. 10: Kp = 2/T
    assert np.all(kv == 100.0)
    with pytest.raises(InfeasibleError, match="joint 2"):
        DualLoop().reset(H250, 6)  # Table 1's Kp = 400 is unstable when sampled at 250 Hz
    # with T = 2/Kp the sampled outer loop is stable iff h Kp < 2 sqrt(3) - 2
    limit = 2 * np.sqrt(3) - 2
    dl = DualLoop(kp=np.array([0.99, 1.01]) * limit / H250)
    dl.check_rate = False
    dl.reset(H250, 2)
    rho = dl.outer_loop_spectral_radius(H250)
    assert rho[0] < 1.0 < rho[1]
    # Gc(s) = s and the feedforward: with zero error the command is J Kv (q_ref' - q') + eq. 13
    dl = DualLoop(kp=10.0, inertia=2.0, feedforward=([1.0, 2.0], [3.0, 4.0], [5.0, 6.0]))
    dl.reset(H250, 2)
    ref = Reference(np.array([0.1, 0.2]), np.array([0.3, 0.4]), np.array([0.5, 0.6]))
    u = dl.command(0, ref.q, np.array([0.25, 0.4]), ref)
    np.testing.assert_allclose(
        u, 2.0 * 100.0 * np.array([0.05, 0.0]) + [0.5 + 0.9 + 0.5, 1.2 + 1.6 + 1.2]
    )


def test_lad_recovers_exact_coefficients_and_beats_perturbations() -> None:
    rng = np.random.default_rng(8)
    k, nj = 400, 4
    t = np.linspace(0, 2, k)
    q1, qd1, qdd1 = _sines(t, nj, 0.8, 0.7)
    q2, qd2, qdd2 = _sines(t, nj, 0.3, 2.3)
    q, qd, qdd = q1 + q2, qd1 + qd2, qdd1 + qdd2  # two tones: q'' is not a multiple of q
    coef = rng.uniform(-2, 2, (nj, 3))
    tau = coef[:, 0] * qdd + coef[:, 1] * qd + coef[:, 2] * q
    fit = lad_fit(q, qd, qdd, tau)
    err = np.max(np.abs(fit.coef - coef))
    print(f"\nLAD on exact data: max coefficient error {err:.2e}")
    assert err < 1e-6
    # with outliers LAD is still optimal: no random perturbation does better (eq. 14)
    tau_noisy = tau + rng.laplace(0, 0.05, tau.shape)
    tau_noisy[::37] += 3.0
    fit = lad_fit(q, qd, qdd, tau_noisy)
    for _ in range(50):
        trial = fit.coef + rng.normal(0, 1e-3, fit.coef.shape)
        assert np.all(objective(trial, q, qd, qdd, tau_noisy) >= fit.objective - 1e-12)
    pso = pso_fit(q, qd, qdd, tau_noisy, np.random.default_rng(0))
    assert np.all(fit.objective <= pso.objective + 1e-12)
    best = pick_better(pso, fit)
    np.testing.assert_allclose(best.objective, np.minimum(fit.objective, pso.objective))
    # reproducible with the same generator seed
    np.testing.assert_array_equal(
        pso.coef, pso_fit(q, qd, qdd, tau_noisy, np.random.default_rng(0)).coef
    )
    with pytest.raises(InputError, match="rng"):
        pso_fit(q, qd, qdd, tau, 0)  # type: ignore[arg-type]


def test_lowpass_is_zero_phase() -> None:
    h = 1e-3
    t = np.arange(0, 2, h)
    slow = np.sin(2 * np.pi * 1.0 * t)
    noisy = slow + 0.2 * np.sin(2 * np.pi * 200.0 * t)
    filt = lowpass(noisy, h, 20.0)
    assert np.max(np.abs(filt - slow)[200:-200]) < 1e-3  # no lag at 1 Hz, 200 Hz removed
    with pytest.raises(InputError, match="cutoff"):
        lowpass(noisy, h, 600.0)


def test_dual_loop_feedforward_from_lad_reduces_error() -> None:
    model = _sample_model()
    h = 1e-3  # assumption for the test: 1 kHz (J Kv h * max eig(M^-1 J) must stay < 2)
    t = np.arange(0.0, 4.0 + 1e-12, h)
    q, qd, qdd = _sines(t, 6, 0.5, 0.5)  # about the gravity-free pose q = 0
    plant = RigidBodyPlant(model, armature=0.1, viscous=0.5, coulomb=1.0, torque_limit=300.0)
    data = plant.model.createData()
    inertia = np.diag(pin.crba(plant.model, data, np.zeros(6)))
    # Kv = 100 read as a bandwidth (J = diag M(0)); Kp = 40, T = 0.05 (Table 1 joint 1) on all joints
    fb = DualLoop(kp=40.0, inertia=inertia)
    ident = identify_feedforward(plant, fb, t, q, qd, qdd, rng=np.random.default_rng(1))
    assert np.all(ident.lad.objective <= ident.pso.objective + 1e-9)
    ff = ident.fit
    with_ff = simulate(plant, fb.with_feedforward(ff.m, ff.v, ff.g), t, q, qd, qdd)
    e0, e1 = ident.prerun.mean_abs_error.mean(), with_ff.mean_abs_error.mean()
    print(
        f"\nDualLoop mean joint error: no FF {e0:.2e} rad, LAD FF {e1:.2e} rad "
        f"({100 * (1 - e1 / e0):.1f}% lower); LAD J {np.array2string(ident.lad.objective, precision=3)}, "
        f"PSO-LAD {np.array2string(ident.pso.objective - ident.lad.objective, precision=1)}; "
        f"{with_ff.realtime_factor:.1f} sim-s per wall-s"
    )
    assert e1 < 0.9 * e0


def test_simulate_rejects_bad_trajectories() -> None:
    plant = AxisPlant()
    t = np.arange(10) * H250
    q = np.zeros((10, 7))
    with pytest.raises(InputError, match="t"):
        simulate(plant, MDC(), t[[0, 1, 2, 4, 5, 6, 7, 8, 9, 3]], q, q, q)
    with pytest.raises(InputError, match="qd_ref"):
        simulate(plant, MDC(), t, q, q[:, :6], q)
    bad = q.copy()
    bad[3, 2] = np.nan
    with pytest.raises(InputError, match="qdd_ref"):
        simulate(plant, MDC(), t, q, q, bad)
    # an unstable loop is reported, not returned as numbers
    a1, a2, b = AXIS_TABLE6.T
    qs = _sines(np.arange(0, 3, H250), 7, 0.5, 0.2)
    with pytest.raises(InfeasibleError, match="diverged"):
        simulate(
            plant, MDC(a1, a2, -b), np.arange(0, 3, H250), *qs
        )  # wrong sign of b: positive feedback
    assert isinstance(SineDisturbance(1.0)(0.25), np.ndarray)
    assert isinstance(FitResult(np.zeros((1, 3)), np.zeros(1), ("lad",)).m, np.ndarray)

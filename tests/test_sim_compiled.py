"""The compiled rigid-body path against its references: pinocchio, and the Python closed loop.

Oracles: ``pinocchio.aba`` / ``pinocchio.crba`` on seeded random states (an independent
implementation of the same dynamics); the Python time loop of ``simulate`` (``engine="python"``)
with the same plant and controller objects; energy conservation and dissipation; the robot's
own closed-form FK for the metrics' compiled TCP positions.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

import robots
from planner.sim import VerifyOptions, simulate_references
from planner.sim.controllers import PID, DualLoop, HoldStart, Tracking, simulate
from planner.sim.plant_setup import setup_rigid_plant
from planner.sim.plants import RigidBodyPlant, RobotOrderPlant, SineDisturbance
from planner.sim.plants import rigid_compiled as rc
from planner.sim.robot_model import JointInertia
from planner.sim.tcp_positions import tcp_positions
from robots.errors import InfeasibleError, InputError

H4K = 1.0 / 4000.0  # the dual loop's rate (planner.sim.rates.DUAL_LOOP_RATE_HZ)

# Agreement of the compiled and the Python loop (both double precision, different summation
# order and different ABA implementations, so agreement is to rounding, not bit-for-bit):
# measured 1e-15..1e-12 rad on the positions over 2 s at 4 kHz; the bounds leave about 100x room.
Q_ATOL = 1e-10  # rad
QD_ATOL = 1e-8  # rad/s
U_RTOL = 1e-9  # of the largest |u| of the run


def _sines(t: np.ndarray, n: int, amp: float, freq: float, offset: np.ndarray | float = 0.0):
    ph = np.arange(n) * 0.7
    w = 2.0 * np.pi * freq
    arg = w * t[:, None] + ph
    return offset + amp * np.sin(arg), amp * w * np.cos(arg), -amp * w * w * np.sin(arg)


def _models() -> dict[str, pin.Model]:
    out = {name: robots.load(name).model for name in ("suspended7", "puma-rail", "spray6")}
    out["sample"] = pin.buildSampleModelManipulator()  # RX / RY / RZ joints
    flipped = pin.buildSampleModelManipulator()
    flipped.gravity.linear = np.array([0.3, -1.0, 9.81])  # a tilted, suspended mount
    flipped.armature = np.linspace(0.05, 0.3, flipped.nv)
    out["sample-tilted"] = flipped
    return out


@pytest.mark.parametrize("name", ["suspended7", "puma-rail", "spray6", "sample", "sample-tilted"])
def test_compiled_aba_and_crba_equal_pinocchio(name: str) -> None:
    model = _models()[name]
    data = model.createData()
    arrays = rc.model_arrays(model)
    assert arrays is not None
    rng = np.random.default_rng(17)
    worst_a, worst_m = 0.0, 0.0
    for _ in range(50):
        q = rng.uniform(-np.pi, np.pi, model.nv)
        v = rng.uniform(-3.0, 3.0, model.nv)
        tau = rng.uniform(-100.0, 100.0, model.nv)
        ref = pin.aba(model, data, q, v, tau)
        worst_a = max(
            worst_a, np.max(np.abs(rc.aba(arrays, q, v, tau) - ref)) / np.max(np.abs(ref))
        )
        mass = pin.crba(model, data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        worst_m = max(worst_m, np.max(np.abs(rc.crba(arrays, q) - mass)) / np.max(np.abs(mass)))
    assert worst_a < 1e-10
    assert worst_m < 1e-10


def test_unsupported_joints_are_not_compiled() -> None:
    model = pin.Model()
    model.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    assert rc.model_arrays(model) is None
    free = pin.buildSampleModelHumanoidRandom()  # free flyer: nq != nv
    assert rc.model_arrays(free) is None


def _compare(plant_a, plant_b, ctl_a, ctl_b, t, q, qd, qdd, **kw) -> tuple[float, float, Tracking]:
    """Run the compiled and the Python loop on twin objects; assert equal Tracking arrays."""
    fast = simulate(plant_a, ctl_a, t, q, qd, qdd, engine="compiled", **kw)
    ref = simulate(plant_b, ctl_b, t, q, qd, qdd, engine="python", **kw)
    np.testing.assert_allclose(fast.q, ref.q, rtol=0, atol=Q_ATOL)
    np.testing.assert_allclose(fast.q_true, ref.q_true, rtol=0, atol=Q_ATOL)
    np.testing.assert_allclose(fast.error, ref.error, rtol=0, atol=Q_ATOL)
    np.testing.assert_allclose(fast.qd, ref.qd, rtol=0, atol=QD_ATOL)
    scale = max(1.0, float(np.max(np.abs(ref.u))))
    np.testing.assert_allclose(fast.u, ref.u, rtol=0, atol=U_RTOL * scale)
    np.testing.assert_allclose(fast.u_applied, ref.u_applied, rtol=0, atol=U_RTOL * scale)
    # the objects are left as the Python loop leaves them
    np.testing.assert_allclose(plant_a.state[0], plant_b.state[0], rtol=0, atol=Q_ATOL)
    inner_a = ctl_a.inner if isinstance(ctl_a, HoldStart) else ctl_a
    inner_b = ctl_b.inner if isinstance(ctl_b, HoldStart) else ctl_b
    np.testing.assert_allclose(inner_a.integral, inner_b.integral, rtol=1e-9, atol=1e-12)
    return float(np.max(np.abs(fast.q - ref.q))), float(np.max(np.abs(ref.error))), ref


def _sample_plant(integrator: str, substeps: int, limit: float) -> RigidBodyPlant:
    return RigidBodyPlant(
        pin.buildSampleModelManipulator(),
        armature=np.full(6, 0.05),
        viscous=np.full(6, 2.0),
        coulomb=np.full(6, 4.0),
        coulomb_velocity=0.02,
        torque_limit=np.full(6, limit),
        integrator=integrator,  # type: ignore[arg-type]
        substeps=substeps,
    )


@pytest.mark.parametrize(
    ("integrator", "substeps", "limit", "disturbance"),
    [
        ("midpoint", 1, np.inf, None),
        ("midpoint", 1, 6.0, None),  # saturates: the anti-windup branches run
        ("rk4", 2, 8.0, None),
        ("midpoint", 2, 8.0, SineDisturbance(4.0, 4.0 * np.pi)),
        ("rk4", 1, np.inf, SineDisturbance([1.0, 2, 3, 4, 5, 6], 3.0, [0.0, 1, 2, 3, 4, 5])),
    ],
)
def test_compiled_decoupled_dual_loop_equals_the_python_loop(
    integrator: str, substeps: int, limit: float, disturbance
) -> None:
    t = np.arange(0.0, 1.0 + 1e-12, H4K)
    q, qd, qdd = _sines(t, 6, 0.3, 0.5)
    mass = np.diag(
        pin.crba(
            pin.buildSampleModelManipulator(), pin.buildSampleModelManipulator().createData(), q[0]
        )
    )
    kw = dict(kp=40.0, inertia=3.0 * 40.0 * (mass + 0.05) / 100.0, u_limit=np.full(6, limit))
    ff = (np.full(6, 0.1), np.full(6, 0.2), np.full(6, 0.5))
    twins = [DualLoop(**kw, feedforward=ff) for _ in range(2)]
    plants = [_sample_plant(integrator, substeps, limit) for _ in range(2)]
    diff, err, ref = _compare(*plants, *twins, t, q, qd, qdd, disturbance=disturbance)
    print(f"\ncompiled vs python: {diff:.1e} rad (tracking error {err:.1e} rad)")
    if np.isfinite(limit):
        assert np.any(np.abs(ref.u) >= limit)  # the case does exercise the saturation


def _arm_loop(robot, q_ref, drop_rate: bool, feedforward, limit_scale: float = 1.0):
    """suspended7's / puma-rail's set-up: the coupled dual loop on M(q), held start."""
    setup = setup_rigid_plant(robot, q_ref, H4K, "dff", None)
    scale = (
        3.0 * 2000.0 / 100.0 * np.ones(robot.dof) * 0.5
    )  # J per unit inertia (assumption: test gains)
    lim = setup.u_limit * limit_scale
    loop = DualLoop(
        kv=100.0,
        kp=1000.0,
        inertia_matrix=JointInertia(robot, scale),
        feedforward=feedforward,
        u_limit=lim,
    )
    return setup.plant, HoldStart(
        loop, np.clip(setup.u_hold, -lim, lim), q_ref[0], drop_reference_rate=drop_rate
    )


@pytest.mark.parametrize(
    ("name", "drop_rate", "limit_scale"),
    [
        ("suspended7", True, 1.0),
        ("suspended7", False, 1.0),
        ("puma-rail", False, 1.0),
        ("suspended7", False, 0.06),
    ],
)
def test_compiled_coupled_dual_loop_equals_the_python_loop(
    name: str, drop_rate: bool, limit_scale: float
) -> None:
    robot = robots.load(name)
    t = np.arange(0.0, 0.5 + 1e-12, H4K)
    mid = 0.5 * (robot.lower + robot.upper)
    q, qd, qdd = _sines(t, robot.dof, 0.1, 0.7, mid)
    ff = (
        None
        if drop_rate
        else (np.full(robot.dof, 0.5), np.full(robot.dof, 1.0), np.zeros(robot.dof))
    )
    (pa, ca), (pb, cb) = (_arm_loop(robot, q, drop_rate, ff, limit_scale) for _ in range(2))
    if name == "puma-rail":
        assert isinstance(
            pa, RobotOrderPlant
        )  # the rail is last in robot order, first in pinocchio's
    diff, err, ref = _compare(pa, pb, ca, cb, t, q, qd, qdd)
    if limit_scale < 1.0:  # at 6 % of the torque limits joint 6 saturates (9 % unsaturated)
        assert np.any(np.abs(ref.u) >= (1.0 - 1e-12) * ca.inner.u_limit_)
    print(f"\n{name}: compiled vs python {diff:.1e} rad (tracking error {err:.1e} rad)")


@pytest.mark.parametrize("controller", ["pid", "dff"])
def test_simulate_references_on_the_rigid_plant_is_the_same_either_way(
    controller: str,
) -> None:
    robot = robots.load("suspended7")
    t = np.arange(0.0, 1.0 + 1e-12, 1.0 / 250.0)
    mid = 0.5 * (robot.lower + robot.upper)
    # two tones per joint: q, q' and q'' independent, so all of eq. 14's coefficients are
    # identified (with one sine, q'' = -w^2 (q - mid): the fit leaves M out, solvers.lad)
    q1, qd1, qdd1 = _sines(t, robot.dof, 0.08, 0.5)
    q2, qd2, qdd2 = _sines(t, robot.dof, 0.03, 1.7, 0.0)
    q2, qd2, qdd2 = np.roll(q2, 3, axis=1), np.roll(qd2, 3, axis=1), np.roll(qdd2, 3, axis=1)
    q, qd, qdd = mid + 0.05 + q1 + q2, qd1 + qd2, qdd1 + qdd2
    opts = VerifyOptions(controller=controller, plant="rigid")
    fast = simulate_references(robot, t, q, qd, qdd, opts)
    ref = simulate_references(robot, t, q, qd, qdd, replace(opts, engine="python"))
    np.testing.assert_allclose(fast.q_meas, ref.q_meas, rtol=0, atol=Q_ATOL)
    np.testing.assert_allclose(fast.tcp_err, ref.tcp_err, rtol=0, atol=1e-10)  # m
    for key in ("mean_tcp_error_mm", "max_tcp_error_mm"):
        assert fast.metrics[key] == pytest.approx(ref.metrics[key], rel=1e-8)
    if controller == "dff":
        np.testing.assert_allclose(
            fast.metrics["feedforward"]["coefficients_MVG"],
            ref.metrics["feedforward"]["coefficients_MVG"],
            rtol=1e-6,
            atol=1e-9,
        )
    assert fast.verdict.passed == ref.verdict.passed


def test_compiled_plant_conserves_energy_and_friction_dissipates() -> None:
    """A zero command (``Kv = 0``): free motion of the compiled plant against pinocchio's energy."""
    t = np.arange(0.0, 0.4 + 1e-12, 1.0 / 250.0)
    n = 6
    q0 = np.random.default_rng(5).uniform(-1.0, 1.0, n)
    v0 = np.random.default_rng(6).uniform(-0.5, 0.5, n)
    zero = np.zeros((t.size, n))
    drift = {}
    for sub in (2, 4):
        plant = RigidBodyPlant(
            pin.buildSampleModelManipulator(),
            armature=np.full(n, 0.1),
            torque_limit=np.inf,
            substeps=sub,
        )
        run = simulate(
            plant, DualLoop(kv=0.0, kp=1.0), t, zero, zero, zero, q0=q0, qd0=v0, engine="compiled"
        )
        assert np.all(run.u == 0.0)
        e = np.array([plant.energy(a, b) for a, b in zip(run.q, run.qd)])
        drift[sub] = float(np.max(np.abs(e - e[0])) / max(abs(e[0]), 1.0))
    assert drift[4] < 1e-6
    assert drift[2] > 8 * drift[4]  # RK4 is fourth order: ideally 16x
    plant = RigidBodyPlant(
        pin.buildSampleModelManipulator(), viscous=0.3, coulomb=0.5, torque_limit=np.inf
    )
    run = simulate(
        plant, DualLoop(kv=0.0, kp=1.0), t, zero, zero, zero, q0=q0, qd0=v0, engine="compiled"
    )
    e = np.array([plant.energy(a, b) for a, b in zip(run.q, run.qd)])
    assert np.all(np.diff(e) < 1e-9)


def test_dispatch_covers_the_dual_loop_only_and_divergence_is_infeasible() -> None:
    t = np.arange(0.0, 0.2 + 1e-12, H4K)
    q, qd, qdd = _sines(t, 6, 0.3, 0.5)
    plant = _sample_plant("midpoint", 1, np.inf)
    with pytest.raises(InputError, match="engine"):
        simulate(plant, PID(1.0, 0.0, 0.0), t, q, qd, qdd, engine="compiled")
    with pytest.raises(InputError, match="engine"):
        simulate(plant, DualLoop(kp=10.0), t, q, qd, qdd, engine="fast")  # type: ignore[arg-type]
    encoder = RigidBodyPlant(pin.buildSampleModelManipulator(), counts_per_rev=2**16)
    with pytest.raises(InputError, match="engine"):
        simulate(encoder, DualLoop(kp=10.0), t, q, qd, qdd, engine="compiled")
    with pytest.raises(InputError, match="engine"):
        simulate(
            plant, DualLoop(kp=10.0), t, q, qd, qdd, engine="compiled", disturbance=lambda s: 0.0
        )
    # an unstable inner loop (h J Kv / m >> 2) diverges the same way on both paths
    for engine in ("compiled", "python"):
        wild = DualLoop(kp=10.0, inertia=1e4, check_rate=False)
        with pytest.raises(InfeasibleError, match="diverged"):
            simulate(_sample_plant("midpoint", 1, np.inf), wild, t, q, qd, qdd, engine=engine)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    "name", ["suspended7", "spray6", "puma-rail", "rv2fb-rail", "irb2400", "kr6r700"]
)
def test_compiled_tcp_positions_equal_robot_fk(name: str) -> None:
    """The metrics' compiled TCP walk (pinocchio's chain) against the robot's own closed-form FK."""
    robot = robots.load(name)
    rng = np.random.default_rng(5)
    span = robot.upper - robot.lower
    q = robot.lower - 0.2 * span + 1.4 * span * rng.random((500, robot.dof))  # beyond limits too
    ref = robot.fk(q)[:, :3, 3]
    got = tcp_positions(robot, q)
    print(f"\n{name}: compiled TCP vs robot.fk, worst {np.abs(got - ref).max():.1e} m")
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12)  # m
    # anything the walk does not cover goes to robot.fk: one pose, non-finite joints
    np.testing.assert_array_equal(tcp_positions(robot, q[0]), robot.fk(q[0])[:3, 3])
    with pytest.raises(InputError):
        tcp_positions(robot, np.full((2, robot.dof), np.nan))

"""Tests of the OPW family (robots.opw, Brandstötter et al. 2014) and its bundled arms.

Oracles: a standard-DH product written here (independent of the paper's closed-form FK), the
pinocchio model built from the family's chain, the ROS-Industrial URDF joint chains of the two
bundled arms (kinematics copied below from the named xacro files: another frame convention and
the controller's joint values), and seeded random IK/FK round trips.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import robots
from robots import opw
from robots.errors import RobotDescriptionError
from robots.indicators import indicators
from robots.loader import from_dict
from robots.transforms import rotation_angle_between

PI = math.pi
N = 10_000


def _angle_diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs(np.mod(a - b + PI, 2 * PI) - PI)


def _dh(q: np.ndarray, g: opw.OPWGeometry) -> np.ndarray:
    """Standard-DH product of an OPW arm with b = 0 (derived by hand; frames 0 and 6 coincide
    with the paper's base and flange): theta = q + (0, -pi/2, pi/2, 0, 0, 0)."""
    th = q + np.array([0.0, -PI / 2, PI / 2, 0.0, 0.0, 0.0])
    d = [g.c1, 0.0, 0.0, g.c3, 0.0, g.c4]
    a = [g.a1, g.c2, g.a2, 0.0, 0.0, 0.0]
    alpha = [-PI / 2, 0.0, PI / 2, -PI / 2, PI / 2, 0.0]
    T = np.broadcast_to(np.eye(4), q.shape[:-1] + (4, 4)).copy()
    for i in range(6):
        ct, st = np.cos(th[..., i]), np.sin(th[..., i])
        ca, sa = math.cos(alpha[i]), math.sin(alpha[i])
        A = np.zeros(q.shape[:-1] + (4, 4))
        A[..., 0, :] = np.stack([ct, -st * ca, st * sa, a[i] * ct], -1)
        A[..., 1, :] = np.stack([st, ct * ca, -ct * sa, a[i] * st], -1)
        A[..., 2, 1], A[..., 2, 2], A[..., 2, 3], A[..., 3, 3] = sa, ca, d[i], 1.0
        T = T @ A
    return T


def _rot(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rodrigues rotation (..., 4, 4) about a unit axis."""
    k = np.asarray(axis, float)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    c, s = np.cos(angle)[..., None, None], np.sin(angle)[..., None, None]
    out = np.broadcast_to(np.eye(4), np.shape(angle) + (4, 4)).copy()
    out[..., :3, :3] = np.eye(3) + s * K + (1 - c) * (K @ K)
    return out


def _urdf_fk(
    joints: list[tuple[tuple[float, ...], tuple[float, ...]]], q: np.ndarray
) -> np.ndarray:
    """FK of a URDF chain of revolute joints (origin xyz, rpy = 0; axis) at joint values q."""
    T = np.broadcast_to(np.eye(4), q.shape[:-1] + (4, 4)).copy()
    for i, (xyz, axis) in enumerate(joints):
        P = np.eye(4)
        P[:3, 3] = xyz
        T = T @ P @ _rot(np.array(axis, float), q[..., i])
    return T


# ros-industrial/abb, abb_irb2400_support/urdf/irb2400_macro.xacro: joint origins and axes.
IRB2400_URDF = [
    ((0, 0, 0), (0, 0, 1)),
    ((0.1, 0, 0.615), (0, 1, 0)),
    ((0, 0, 0.705), (0, 1, 0)),
    ((0.258, 0, 0.135), (1, 0, 0)),
    ((0.497, 0, 0), (0, 1, 0)),
    ((0.085, 0, 0), (1, 0, 0)),
]
# ros-industrial/kuka_experimental, kuka_kr6_support/urdf/kr6r700sixx_macro.xacro (to "flange").
KR6_URDF = [
    ((0, 0, 0.4), (0, 0, -1)),
    ((0.025, 0, 0), (0, 1, 0)),
    ((0.315, 0, 0), (0, 1, 0)),
    ((0, 0, 0.035), (-1, 0, 0)),
    ((0.365, 0, 0), (0, 1, 0)),
    ((0.080, 0, 0), (-1, 0, 0)),
]


@pytest.fixture(scope="module", params=["irb2400", "kr6r700"])
def robot(request):
    return robots.load(request.param)


def _samples(robot, n=N, seed=7):
    rng = np.random.default_rng(seed)
    return rng.uniform(robot.lower, robot.upper, size=(n, robot.dof))


def test_round_trip_every_branch_present(robot):
    q = _samples(robot)
    T = robot.fk(q)
    sols = robot.ik_all(T, robot.redundancy_of(q))
    valid = ~np.isnan(sols).any(axis=-1)
    pose_idx = np.nonzero(valid)[0]
    Ts = robot.fk(sols[valid])
    pos = np.linalg.norm(Ts[:, :3, 3] - T[pose_idx, :3, 3], axis=-1)
    rot = rotation_angle_between(Ts[:, :3, :3], T[pose_idx, :3, :3])
    assert pos.max() <= 1e-9 and rot.max() <= 1e-9
    assert robot.within_limits(sols[valid]).all()
    # the configuration's own branch is always among the solutions, and it is the configuration
    row = sols[np.arange(N), robot.branch_of(q)]
    assert not np.isnan(row).any()
    assert _angle_diff(row[:, :6], q[:, :6]).max() <= 1e-9


def test_held_branch_is_bit_identical_to_its_row(robot):
    q = _samples(robot, 2000, seed=3)
    T, r = robot.fk(q), robot.redundancy_of(q)
    every = robot.ik_all(T, r)
    for b in range(8):
        np.testing.assert_array_equal(robot.ik_branch(T, r, b), every[:, b])


@pytest.mark.parametrize("b", [0.0, 0.07, -0.05])
def test_family_round_trip_with_lateral_offset(b):
    g = opw.OPWGeometry(0.1, -0.135, b, 0.615, 0.705, 0.755, 0.085)
    q = np.random.default_rng(11).uniform(-PI, PI, (N, 6))
    T = opw.fk(g, q)
    sols = opw.ik(g, T)
    row = sols[np.arange(N), opw.branch_of(g, q)]
    assert _angle_diff(row, q).max() <= 1e-8  # near-singular wrists amplify to ~1e-10 rad
    ok = ~np.isnan(sols).any(-1)
    Ts = opw.fk(g, np.where(ok[..., None], sols, 0.0))
    err = np.abs(Ts - T[:, None])[ok].max()
    assert err <= 1e-9
    # eight distinct rows wherever eight exist (no branch returned twice)
    full = ok.all(-1)
    s = sols[full]
    d = _angle_diff(s[:, :, None, :], s[:, None, :, :]).max(-1) + np.eye(8) * 10
    assert d.min() > 1e-6


def test_fk_matches_dh_product_and_pinocchio(robot):
    import pinocchio as pin

    g = robot.arm.geom
    q = _samples(robot, 2000, seed=5)
    qa = q[:, :6]
    np.testing.assert_allclose(opw.fk(g, qa), _dh(qa, g), atol=1e-12)
    model = robot.model
    data = model.createData()
    fid = model.getFrameId("sprayplan_tcp")
    T = robot.fk(q)
    for k in range(0, 2000, 97):
        pin.framesForwardKinematics(model, data, robot.to_pinocchio(q[k]))
        np.testing.assert_allclose(data.oMf[fid].homogeneous, T[k], atol=1e-12)


@pytest.mark.parametrize(
    "name, urdf", [("irb2400", IRB2400_URDF), ("kr6r700", KR6_URDF)], ids=["abb", "kuka"]
)
def test_controller_values_reproduce_the_ros_industrial_urdf(name, urdf):
    """The bundled joint signs and offsets turn controller values into the family's: the URDF's
    flange position at q_c equals the OPW flange at the converted angles, and the two flange
    orientations differ by one constant rotation."""
    robot = robots.load(name)
    conv = robot.joint_convention
    rng = np.random.default_rng(2)
    lo_c = conv.to_controller(robot.lower)
    hi_c = conv.to_controller(robot.upper)
    q_c = rng.uniform(np.minimum(lo_c, hi_c)[:6], np.maximum(lo_c, hi_c)[:6], (N, 6))
    T_urdf = _urdf_fk(urdf, q_c)
    q_f = conv.to_family(np.concatenate([q_c, np.zeros((N, robot.dof - 6))], -1))[:, :6]
    T_opw = opw.fk(robot.arm.geom, q_f)
    np.testing.assert_allclose(T_opw[:, :3, 3], T_urdf[:, :3, 3], atol=1e-12)
    fix = np.swapaxes(T_urdf[:, :3, :3], -1, -2) @ T_opw[:, :3, :3]
    np.testing.assert_allclose(fix, np.broadcast_to(fix[0], fix.shape), atol=1e-12)


def test_wrist_singular_pose_keeps_its_solutions(robot):
    q = 0.5 * (robot.lower + robot.upper)
    q[4] = 0.0  # theta5 = 0: q4 and q6 turn about one axis
    T = robot.fk(q)
    sols = robot.ik(T, robot.redundancy_of(q))
    assert len(sols) >= 1
    err = np.abs(robot.fk(sols) - T).max()
    assert err <= 1e-9


def test_indicators_are_those_of_the_singular_sets(robot):
    g = robot.arm.geom
    q = _samples(robot, 500, seed=9)
    ind = indicators(robot, q)
    for name in ("J2", "J3", "J4"):
        assert np.all((ind[name] >= 0) & (ind[name] <= 1))
    # J3 = 1 at theta5 = 0; J4 = 1 with the elbow stretched; J2 = 1 with the wrist centre on the
    # joint-1 axis (theta2 chosen so that cx1 = 0 at theta3 = -psi3: c2 sin th2 + k sin th2 = -a1)
    qs = np.zeros(6)
    qs[2] = -g.psi3
    qs[1] = math.asin(-g.a1 / (g.c2 + g.k))
    parts = robot.arm.indicator_parts(qs)
    assert parts["J3"] == pytest.approx(1.0)
    assert parts["J4"] == pytest.approx(1.0)
    assert parts["J2"] == pytest.approx(1.0, abs=1e-12)


def _opw_dict(**over):
    d = dict(
        kind="opw",
        a1=0.1,
        a2=-0.135,
        b=0.0,
        c1=0.615,
        c2=0.705,
        c3=0.755,
        c4=0.085,
        lower=[-3.0] * 6,
        upper=[3.0] * 6,
    )
    d.update(over)
    return d


@pytest.mark.parametrize("key", ["c2", "c3"])
def test_degenerate_arm_is_refused_naming_the_key(key):
    with pytest.raises(RobotDescriptionError, match=key):
        from_dict(_opw_dict(**{key: 0.0}))


def test_missing_length_is_refused():
    d = _opw_dict()
    del d["c4"]
    with pytest.raises(RobotDescriptionError, match="c4"):
        from_dict(d)


def test_opw_on_a_rail_round_trips():
    rail = dict(axis=[1.0, 0.0, 0.0], lower=-1.0, upper=1.0, velocity=1.0, acceleration=1.0)
    robot = from_dict(_opw_dict(rail=dict(rail, jerk=10.0)))
    assert robot.redundancy == "rail"
    q = _samples(robot, 1000, seed=4)
    T = robot.fk(q)
    row = robot.ik_all(T, q[:, -1])[np.arange(1000), robot.branch_of(q)]
    assert _angle_diff(row[:, :6], q[:, :6]).max() <= 1e-9
    np.testing.assert_array_equal(row[:, 6], q[:, 6])

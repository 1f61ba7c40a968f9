"""Robot model: loading, FK against pinocchio and a generic chain, IK round trips, indicators."""

from __future__ import annotations

import numpy as np
import pytest

import robots
from robots.chain import dh_standard
from robots.errors import InputError, PoseError, RobotDescriptionError
from robots.indicators import (
    INDICATOR_NAMES,
    INDICATORS,
    indicator_slope,
    indicators,
    manipulability,
)
from robots.numik import ik_from
from robots.transforms import rotation_angle_between

BUNDLED = ["suspended7", "puma-rail", "rv2fb-rail", "spray6"]
N_ROUND_TRIP = 10_000


@pytest.fixture(scope="module", params=BUNDLED)
def robot(request):
    return robots.load(request.param)


def random_q(robot, n, seed=0, margin=1e-6):
    rng = np.random.default_rng(seed)
    return rng.uniform(robot.lower + margin, robot.upper - margin, size=(n, robot.dof))


def angle_diff(a, b):
    return np.abs(np.mod(a - b + np.pi, 2 * np.pi) - np.pi)


def test_bundled_names_and_attributes(robot):
    assert robot.name in robots.bundled_names()
    for arr in (
        robot.lower,
        robot.upper,
        robot.velocity_limit,
        robot.acceleration_limit,
        robot.jerk_limit,
    ):
        assert arr.shape == (robot.dof,)
    assert np.all(robot.lower < robot.upper)
    assert np.all(robot.velocity_limit > 0) and np.all(robot.jerk_limit > 0)
    expected = {
        "suspended7": (7, "arm_angle"),
        "puma-rail": (7, "rail"),
        "rv2fb-rail": (7, "rail"),
        "spray6": (6, None),
        "irb2400": (6, None),
        "kr6r700": (7, "rail"),
    }[robot.name]
    assert (robot.dof, robot.redundancy) == expected


def test_fk_agrees_with_generic_chain_and_pinocchio(robot):
    import pinocchio as pin

    q = random_q(robot, 300, seed=1)
    T = robot.fk(q)
    assert np.abs(T - robot.chain.fk(q)).max() < 1e-12
    model = robot.model
    data = model.createData()
    fid = model.getFrameId("sprayplan_tcp")
    for qi, Ti in zip(q[:100], T[:100]):
        pin.framesForwardKinematics(model, data, robot.to_pinocchio(qi))
        assert np.abs(data.oMf[fid].homogeneous - Ti).max() < 1e-12


def test_suspended7_against_hand_written_dh_and_table7():
    robot = robots.load("suspended7")
    q = random_q(robot, 200, seed=2)
    alpha = np.array([-1, 1, -1, 1, -1, 1, 0]) * np.pi / 2  # seed 000 Table 4
    d = [0.422, 0.0, 0.760, 0.0, 0.516, 0.0, 0.360]  # seed 000 Table 4
    mount = np.diag([1.0, -1.0, -1.0, 1.0])  # rotation by pi about world x
    tool = np.eye(4)
    tool[2, 3] = 0.170
    for qi, Ti in zip(q, robot.fk(q)):
        T = mount.copy()
        for i in range(7):
            T = T @ dh_standard(qi[i], d[i], 0.0, alpha[i])
        assert np.abs(T @ tool - Ti).max() < 1e-12
    # seed 000 Table 7: q = 0 puts the TCP at [0, 0, -2228] mm
    assert np.allclose(robot.fk(np.zeros(7))[:3, 3], [0.0, 0.0, -2.228], atol=1e-12)


def test_ik_round_trip(robot):
    q = random_q(robot, N_ROUND_TRIP, seed=3)
    T = robot.fk(q)
    r = robot.redundancy_of(q)
    sols = robot.ik_all(T, r)
    assert sols.shape == (N_ROUND_TRIP, robot.n_branches, robot.dof)
    valid = ~np.isnan(sols).any(axis=-1)
    # every returned solution lies within limits and reproduces the pose
    flat = sols[valid]
    assert np.all(flat >= robot.lower) and np.all(flat <= robot.upper)
    Tf = robot.fk(flat)
    Tref = np.broadcast_to(T[:, None], sols.shape[:2] + (4, 4))[valid]
    pos_err = np.linalg.norm(Tf[:, :3, 3] - Tref[:, :3, 3], axis=-1).max()
    rot_err = rotation_angle_between(Tf[:, :3, :3], Tref[:, :3, :3]).max()
    assert pos_err < 1e-9 and rot_err < 1e-9
    # the original configuration is among the solutions, as the row of its own branch
    b = robot.branch_of(q)
    own = sols[np.arange(N_ROUND_TRIP), b]
    err = np.where(robot.revolute, angle_diff(own, q), np.abs(own - q))
    assert np.nanmax(err) < 1e-9
    assert np.isnan(own).any(axis=-1).mean() == 0.0


def test_held_branch_ik_is_its_row_of_all_branches(robot):
    """ik_branch solves one branch alone: the same values (bit for bit) as that row of ik_all."""
    q = random_q(robot, 4000, seed=11)
    # half of the poses reachable, half not reachable at this redundancy (another psi / rail)
    T = robot.fk(q)
    r = robot.redundancy_of(q)
    if r is not None:
        r = r.copy()
        r[::2] += 0.7 if robot.rail is None else 0.4
    sols = robot.ik_all(T, r)
    for b in range(robot.n_branches):
        held = robot.ik_branch(T, r, b)
        assert held.shape == (q.shape[0], robot.dof)
        np.testing.assert_array_equal(held, sols[:, b])
        one = robot.ik_branch(T[7], None if r is None else r[7], b)  # single-pose path too
        np.testing.assert_array_equal(one, sols[7, b])
    # the round trip through the own branch recovers q
    b_of = robot.branch_of(q)
    for b in np.unique(b_of):
        pick = (b_of == b) & (np.arange(q.shape[0]) % 2 == 1)
        if not pick.any():
            continue
        got = robot.ik_branch(T[pick], None if r is None else r[pick], int(b))
        err = np.where(robot.revolute, angle_diff(got, q[pick]), np.abs(got - q[pick]))
        assert np.nanmax(err) < 1e-9 and not np.isnan(got).any()
    for bad in (-1, robot.n_branches, 1.5, True, "0"):
        with pytest.raises(InputError, match="branch"):
            robot.ik_branch(T[0], None if r is None else r[0], bad)


def test_single_pose_ik_returns_compact_solutions(robot):
    q = random_q(robot, 1, seed=4)[0]
    sols = robot.ik(robot.fk(q), robot.redundancy_of(q))
    assert sols.ndim == 2 and sols.shape[1] == robot.dof and 1 <= sols.shape[0] <= robot.n_branches
    assert not np.isnan(sols).any()


def test_table2_points_reachable_by_suspended7():
    """seed 000 Table 2: the eight corners are reachable with some spray direction."""
    robot = robots.load("suspended7")
    corners = (
        np.array(
            [
                [-1435, 475, -400],
                [-1435, 475, -1300],
                [-1435, -425, -400],
                [-1435, -425, -1300],
                [-735, 475, -400],
                [-735, -425, -400],
                [-735, 475, -1300],
                [-735, -425, -1300],
            ]
        )
        / 1000.0
    )
    rng = np.random.default_rng(5)
    dirs = rng.normal(size=(400, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    psis = np.linspace(-np.pi, np.pi, 24, endpoint=False)
    for p in corners:
        T = np.zeros((len(dirs), 4, 4))
        z = dirs
        x = np.cross(z, [0.0, 0.0, 1.0])
        bad = np.linalg.norm(x, axis=1) < 1e-6
        x[bad] = np.cross(z[bad], [1.0, 0.0, 0.0])
        x /= np.linalg.norm(x, axis=1, keepdims=True)
        y = np.cross(z, x)
        T[:, :3, 0], T[:, :3, 1], T[:, :3, 2], T[:, :3, 3], T[:, 3, 3] = x, y, z, p, 1.0
        reached = False
        for psi in psis:
            if not np.isnan(robot.ik_all(T, psi)).any(axis=-1).all():
                reached = True
                break
        assert reached, f"Table 2 corner {p * 1000} mm not reachable"


def test_indicators_at_hand_picked_configurations():
    s7 = robots.load("suspended7")
    q = np.array([0.3, 0.5, 0.2, 0.0, 0.4, 0.7, 0.1])  # theta4 = 0: elbow stretched
    assert indicators(s7, q).J4 == pytest.approx(1.0)
    q_wrist = q.copy()
    q_wrist[5] = 0.0  # theta6 = 0: wrist aligned
    assert indicators(s7, q_wrist).J3 == pytest.approx(1.0)
    q_axis = np.array([0.3, 0.0, 0.2, 1.0, 0.4, 0.7, 0.1])
    q_axis[1] = 0.0
    q_axis[3] = 0.0  # arm straight along the joint-1 axis: wrist on it
    assert indicators(s7, q_axis).J2 == pytest.approx(1.0)
    q_lim = q.copy()
    q_lim[2] = s7.upper[2]
    assert indicators(s7, q_lim).J1 == pytest.approx(1.0)
    assert indicators(s7, np.zeros(7) + 0.5 * (s7.lower + s7.upper)).J1 == pytest.approx(0.0)

    pr = robots.load("puma-rail")
    q = np.array([0.4, 0.3, 0.0, 0.5, 0.6, 0.2, 0.1])  # q3 = 0: workspace edge (eq. 19)
    assert indicators(pr, q).J4 == pytest.approx(1.0)
    q[2], q[4] = 1.0, 0.0  # q5 = 0 (eq. 18)
    assert indicators(pr, q).J3 == pytest.approx(1.0)
    q[1], q[2] = np.pi / 2, 0.0  # link 2 and 3 vertical: wrist on the z' axis (eq. 17)
    assert indicators(pr, q).J2 == pytest.approx(1.0, abs=1e-12)
    q = np.zeros(7)
    q[6] = pr.rail.upper  # rail at its end: eq. 22 includes q7
    assert indicators(pr, q).J1 == pytest.approx(1.0)

    rv = robots.load("rv2fb-rail")
    theta = np.arctan2(0.05, 0.27)  # seed 002 eq. 21
    q = np.array([0.1, 0.5, -theta, 0.3, 0.6, 0.2, 0.0])  # eq. 23: q3 = -theta is the edge
    assert indicators(rv, q).J4 == pytest.approx(1.0)
    q[2] = rv.lower[2]
    assert indicators(rv, q).J4 == pytest.approx(0.0)


def test_indicators_in_unit_interval(robot):
    ind = indicators(robot, random_q(robot, 2000, seed=6)).stacked
    assert np.all(ind >= 0.0) and np.all(ind <= 1.0)


def test_indicators_follow_the_list(robot):
    """Every indicator of INDICATORS is one named column, with the robot's threshold; a NaN row
    gives NaN in every column."""
    q = random_q(robot, 50, seed=11)
    q[3] = np.nan
    ind = indicators(robot, q)
    assert ind.names == INDICATOR_NAMES and len(robot.indicator_thresholds) == len(INDICATORS)
    assert ind.stacked.shape == (50, len(INDICATORS))
    assert np.isnan(ind.stacked[3]).all() and np.isnan(ind.per_joint[3]).all()
    good = np.delete(np.arange(50), 3)
    for k, indicator in enumerate(INDICATORS):
        assert np.array_equal(ind[indicator.name], ind.stacked[:, k], equal_nan=True)
        assert np.array_equal(getattr(ind, indicator.name), ind.stacked[:, k], equal_nan=True)
        assert np.array_equal(indicator.value(robot, q[good]), ind.stacked[good, k])
        assert indicator.threshold(robot) == robot.indicator_thresholds[k]
        assert indicator.label.startswith(indicator.name + " ")
    assert np.array_equal(ind.largest, ind.stacked.max(axis=-1), equal_nan=True)
    with pytest.raises(AttributeError):
        _ = ind.J99


def test_manipulability_vanishes_at_wrist_singularity():
    s6 = robots.load("spray6")
    q = np.array([0.2, -0.8, 1.1, -0.4, 0.9, 0.3])
    assert manipulability(s6, q) > 1e-3
    q[4] = 0.0
    assert manipulability(s6, q) < 1e-9


def test_jacobian_against_finite_differences(robot):
    q = random_q(robot, 3, seed=7)
    h = 1e-7
    for qi in q:
        J = robot.jacobian(qi)
        T0 = robot.fk(qi)
        for j in range(robot.dof):
            dq = np.zeros(robot.dof)
            dq[j] = h
            Tp, Tm = robot.fk(qi + dq), robot.fk(qi - dq)
            v = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
            dR = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ T0[:3, :3].T
            w = np.array([dR[2, 1], dR[0, 2], dR[1, 0]])
            assert np.allclose(J[:3, j], v, atol=1e-6) and np.allclose(J[3:, j], w, atol=1e-6)


def test_rail_indicator_slope_matches_eq22():
    pr = robots.load("puma-rail")
    q = np.array([0.4, 0.3, 1.2, 0.5, 0.6, 0.2, 1.0])  # rail term 2|1.0|/3 dominates J1
    T = pr.fk(q)[None]
    values, slopes = indicator_slope(pr, T, np.array([q[6]]), pr.branch_of(q[None]))
    assert values[0, 0] == pytest.approx(2 * 1.0 / 3.0)
    assert slopes[0, 0] == pytest.approx(2.0 / 3.0, rel=1e-6)


def test_numerical_ik_reaches_the_pose(robot):
    q = random_q(robot, 5, seed=8, margin=0.3)
    rng = np.random.default_rng(9)
    for qi in q:
        T = robot.fk(qi)
        q0 = np.clip(qi + rng.normal(scale=0.1, size=robot.dof), robot.lower, robot.upper)
        q0[-1] = qi[-1] if robot.rail is not None else q0[-1]
        sol, ok = ik_from(robot, T, q0)
        assert ok
        assert np.abs(robot.fk(sol) - T).max() < 1e-8


# ---------------------------------------------------------------------- bad input
def test_unknown_robot_name():
    with pytest.raises(RobotDescriptionError, match="unknown robot 'nope'.*suspended7"):
        robots.load("nope")


@pytest.mark.parametrize(
    "text,match",
    [
        (
            'kind = "srs"\nl_bs = 0.4\nl_se = 0.7\nl_ew = 0.5\nlower = [-1,-1,-1,-1,-1,-1,-1]\n'
            "upper = [1,1,1,1,1,1,1]\n",
            "l_wt.*missing",
        ),
        (
            'kind = "srs"\nl_bs = 0.4\nl_se = "long"\nl_ew = 0.5\nl_wt = 0.3\n'
            "lower = [-1,-1,-1,-1,-1,-1,-1]\nupper = [1,1,1,1,1,1,1]\n",
            "l_se.*expected a number",
        ),
        (
            'kind = "srs"\nl_bs = 0.4\nl_se = -0.7\nl_ew = 0.5\nl_wt = 0.3\n'
            "lower = [-1,-1,-1,-1,-1,-1,-1]\nupper = [1,1,1,1,1,1,1]\n",
            "l_se.*positive",
        ),
        (
            'kind = "srs"\nl_bs = 0.4\nl_se = 0.7\nl_ew = 0.5\nl_wt = 0.3\n'
            "lower = [-1,-1,2,-1,-1,-1,-1]\nupper = [1,1,1,1,1,1,1]\n",
            "lower > upper for joint 3",
        ),
        (
            'kind = "srs"\nl_bs = 0.4\nl_se = 0.7\nl_ew = 0.5\nl_wt = 0.3\n'
            "lower = [-1,-1,-1]\nupper = [1,1,1,1,1,1,1]\n",
            "lower.*expected 7 values",
        ),
        ('kind = "scara"\n', "kind.*expected one of"),
        (
            'kind = "srs"\nl_bs = 0.4\nl_se = 0.7\nl_ew = 0.5\nl_wt = 0.3\nlenght = 2\n'
            "lower = [-1,-1,-1,-1,-1,-1,-1]\nupper = [1,1,1,1,1,1,1]\n",
            "lenght.*unknown key",
        ),
        ('kind = "srs"\nl_bs = [0.4\n', "invalid TOML"),
        ('kind = "urdf"\nurdf = "missing.urdf"\ntcp_frame = "tool0"\n', "URDF file not found"),
    ],
)
def test_bad_robot_files_name_file_and_key(tmp_path, text, match):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(RobotDescriptionError, match=match) as info:
        robots.load(path)
    assert "bad.toml" in str(info.value)


def test_unreadable_urdf(tmp_path):
    (tmp_path / "arm.urdf").write_text("<robot name='x'><link name='a'></robot")
    toml = tmp_path / "arm.toml"
    toml.write_text('kind = "urdf"\nurdf = "arm.urdf"\ntcp_frame = "a"\n')
    with pytest.raises(RobotDescriptionError, match="arm.urdf"):
        robots.load(toml)


def test_minimal_srs_file_uses_identity_mount(tmp_path):
    path = tmp_path / "mini.toml"
    path.write_text(
        'kind = "srs"\nl_bs = 0.3\nl_se = 0.4\nl_ew = 0.4\nl_wt = 0.1\n'
        "lower = [-3,-2,-3,-2,-3,-2,-3]\nupper = [3,2,3,2,3,2,3]\n"
    )
    robot = robots.load(path)
    assert robot.name == "mini" and robot.dof == 7
    assert np.allclose(robot.fk(np.zeros(7))[:3, 3], [0.0, 0.0, 1.2])


@pytest.mark.parametrize(
    "T,match",
    [
        (np.full((4, 4), np.nan), "finite"),
        (np.eye(3), r"shape \(\.\.\., 4, 4\)"),
        (np.diag([1.0, 1.0, 2.0, 1.0]), "orthonormal"),
        (np.diag([1.0, 1.0, -1.0, 1.0]), "determinant"),
    ],
)
def test_bad_pose_is_rejected(T, match):
    robot = robots.load("suspended7")
    with pytest.raises(PoseError, match=match):
        robot.ik(T, 0.0)


def test_redundancy_argument_is_checked():
    with pytest.raises(InputError, match="needs a redundancy"):
        robots.load("puma-rail").ik(np.eye(4), None)
    with pytest.raises(InputError, match="no redundancy"):
        robots.load("spray6").ik(np.eye(4), 0.3)
    with pytest.raises(InputError, match="finite"):
        robots.load("suspended7").ik(np.eye(4), np.nan)


URDF_ARM = """<?xml version="1.0"?>
<robot name="two_link">
  <link name="base"/>
  <link name="l1"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l2"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l3"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="tool0"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.3"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.1"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="10" velocity="2"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0 0 0.4"/><axis xyz="0 1 0"/><limit lower="-2.5" upper="2.5" effort="10" velocity="2"/></joint>
  <joint name="fix" type="fixed"><parent link="l3"/><child link="tool0"/><origin xyz="0 0 0.3"/></joint>
</robot>
"""


def test_urdf_robot_solved_numerically(tmp_path):
    (tmp_path / "arm.urdf").write_text(URDF_ARM)
    toml = tmp_path / "arm.toml"
    toml.write_text(
        'kind = "urdf"\nurdf = "arm.urdf"\ntcp_frame = "tool0"\n[mount]\nxyz = [1.0, 0.0, 0.0]\n'
    )
    robot = robots.load(toml)
    assert robot.dof == 3 and robot.redundancy is None
    q = np.array([0.4, 0.6, -0.9])
    T = robot.fk(q)
    assert T[0, 3] > 0.9  # the mount moved the arm by 1 m along x
    # a 3-DoF arm only reaches positions: check a position-consistent pose (its own fk)
    sols = robot.ik(T, None)
    assert sols.shape[0] >= 1
    assert np.abs(robot.fk(sols) - T).max() < 1e-8
    assert any(np.allclose(s, q, atol=1e-6) for s in sols)


def test_psi_intervals_through_the_robot():
    s7 = robots.load("suspended7")
    q = random_q(s7, 1, seed=11, margin=0.3)[0]
    T = s7.fk(q)
    b = int(s7.branch_of(q))
    intervals = s7.psi_intervals(T, b)
    psi = float(s7.redundancy_of(q))
    assert any(lo - 1e-9 <= psi <= hi + 1e-9 for lo, hi in intervals)
    rng = np.random.default_rng(12)
    for lo, hi in intervals:
        for p in rng.uniform(lo, hi, 5):
            assert not np.isnan(s7.ik_all(T, p)[b]).any()

"""Collision scene: exact distances against independent formulas, Jacobian rows against finite
differences, the motion bound against dense sampling, planted collisions, bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh
from scipy.spatial import ConvexHull

import robots
from planner import EXAMPLES_DIR
from planner.collision import (
    BoxObstacle,
    MeshObstacle,
    Scene,
    box_obstacle,
    clearance_slope,
    geometry,
    mesh_obstacle,
    motion_levers,
    validate,
)
from planner.collision import scene as col
from planner.io.scene import scene_from_job
from robots.errors import InputError
from robots.transforms import pose_from_xyz_rpy

EXAMPLES = EXAMPLES_DIR
TOL = 1e-6  # m, the agreement requirement


@pytest.fixture(scope="module")
def s7():
    return robots.load("suspended7")


def random_q(robot, n: int, rng: np.random.Generator) -> np.ndarray:
    return rng.uniform(robot.lower, robot.upper, (n, robot.dof))


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    Q, R = np.linalg.qr(rng.normal(size=(3, 3)))
    Q = Q * np.sign(np.diag(R))
    return Q if np.linalg.det(Q) > 0 else -Q


# --------------------------------------------------------------------------------------------------
# independent oracles
# --------------------------------------------------------------------------------------------------


def point_box_sd(p: np.ndarray, half: np.ndarray) -> np.ndarray:
    q = np.abs(p) - half
    return np.linalg.norm(np.maximum(q, 0.0), axis=-1) + np.minimum(q.max(axis=-1), 0.0)


def segment_box_distance(a: np.ndarray, b: np.ndarray, half: np.ndarray) -> float:
    """min_t sd_point(a + t (b - a)): convex in t, golden-section search to 1e-15 in t."""
    f = lambda t: float(point_box_sd(a + t * (b - a), half))  # noqa: E731
    g = (np.sqrt(5.0) - 1.0) / 2.0
    lo, hi = 0.0, 1.0
    x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
    f1, f2 = f(x1), f(x2)
    for _ in range(90):
        if f1 < f2:
            hi, x2, f2 = x2, x1, f1
            x1 = hi - g * (hi - lo)
            f1 = f(x1)
        else:
            lo, x1, f1 = x1, x2, f2
            x2 = lo + g * (hi - lo)
            f2 = f(x2)
    return min(f(0.0), f(1.0), f1, f2)


def segment_box_depth(a: np.ndarray, b: np.ndarray, half: np.ndarray) -> float:
    """Signed distance of the origin to the Minkowski difference box (+) (-segment) (qhull)."""
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * half
    hull = ConvexHull(np.concatenate([corners - a, corners - b]))
    return float(np.max(hull.equations[:, 3]))


def capsule_box_oracle(a, b, r, pose, size) -> float:
    """World capsule [a, b] radius r against a box: exact distance or penetration depth."""
    la, lb = ((np.asarray(x) - pose[:3, 3]) @ pose[:3, :3] for x in (a, b))
    half = 0.5 * np.asarray(size)
    d = segment_box_distance(la, lb, half)
    if d > 1e-9:
        return d - r
    return segment_box_depth(la, lb, half) - r


def planar_grid_mesh(size: float, n: int, pose: np.ndarray) -> trimesh.Trimesh:
    """An open (non-watertight) triangulated square in the plane z = 0 of ``pose``."""
    g = np.linspace(-size / 2, size / 2, n + 1)
    X, Y = np.meshgrid(g, g)
    V = np.stack([X.ravel(), Y.ravel(), np.zeros(X.size)], axis=1)
    F = []
    for i in range(n):
        for j in range(n):
            k = i * (n + 1) + j
            F += [[k, k + 1, k + n + 2], [k, k + n + 2, k + n + 1]]
    m = trimesh.Trimesh(V, np.array(F), process=False)
    m.apply_transform(pose)
    return m


# --------------------------------------------------------------------------------------------------
# distances against independent computations (1e-6 m)
# --------------------------------------------------------------------------------------------------


def test_capsule_box_matches_oracle(s7):
    rng = np.random.default_rng(11)
    worst_out, worst_in, n_in = 0.0, 0.0, 0
    for _trial in range(6):
        q = random_q(s7, 25, rng)
        sc0 = Scene(s7)
        A, B, _ = sc0.segments(q)
        # a box near a random capsule point so that both separated and penetrating cases occur
        centre = A[rng.integers(25), rng.integers(5)] + rng.normal(0, 0.15, 3)
        pose = pose_from_xyz_rpy(centre, rng.uniform(-np.pi, np.pi, 3))
        size = rng.uniform(0.05, 0.5, 3)
        sc = Scene(s7, [BoxObstacle(size, pose, "box")], check_base_inside=False)
        d, exact = sc.pair_distances(q)
        assert exact.all()
        for i in range(q.shape[0]):
            for c in range(len(sc.capsules)):
                ref = capsule_box_oracle(A[i, c], B[i, c], sc.radii[c], pose, size)
                err = abs(d[i, c] - ref)
                if ref + sc.radii[c] > 1e-9:
                    worst_out = max(worst_out, err)
                else:
                    worst_in = max(worst_in, err)
                    n_in += 1
    assert n_in > 0  # the oracle's penetration branch was exercised
    assert worst_out < TOL and worst_in < TOL, (worst_out, worst_in)


def test_capsule_thin_box_plane(s7):
    """A 20 m x 20 m x 10 mm plate: signed distance = max(min n.p - top, bottom - max n.p) - r."""
    rng = np.random.default_rng(12)
    q = random_q(s7, 120, rng)
    A, B, _ = Scene(s7).segments(q)
    R = random_rotation(rng)
    centre = np.array([-0.6, 0.1, -1.2])
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = R, centre
    thick = 0.01
    sc = Scene(
        s7, [BoxObstacle(np.array([20.0, 20.0, thick]), pose, "plate")], check_base_inside=False
    )
    d, _ = sc.pair_distances(q)
    n = R[:, 2]
    ha, hb = (A - centre) @ n, (B - centre) @ n
    ref = np.maximum(np.minimum(ha, hb) - thick / 2, -thick / 2 - np.maximum(ha, hb)) - sc.radii
    assert np.any(ref < 0) and np.any(ref > 0)
    assert np.max(np.abs(d - ref)) < TOL


def test_capsule_mesh_plane_soup(s7):
    """An open triangulated plane (a soup: not watertight): |h| - r on the same side, d < 0 across."""
    rng = np.random.default_rng(13)
    q = random_q(s7, 150, rng)
    A, B, _ = Scene(s7).segments(q)
    pose = pose_from_xyz_rpy([-0.5, 0.0, -1.0], [0.4, -0.3, 0.2])
    mesh = planar_grid_mesh(8.0, 24, pose)
    assert not mesh.is_watertight
    sc = Scene(s7, [mesh_obstacle(mesh, "plane")], check_base_inside=False)
    d, exact = sc.pair_distances(q)
    assert exact.all()
    n, c = pose[:3, 2], pose[:3, 3]
    ha, hb = (A - c) @ n, (B - c) @ n
    same = ha * hb > 0
    ref = np.minimum(np.abs(ha), np.abs(hb)) - sc.radii
    assert same.sum() > 100 and (~same).sum() > 20
    assert np.max(np.abs(d[same] - ref[same])) < TOL
    assert np.all(d[~same] < 0.0)


def test_mesh_matches_brute_force_and_closed_box(s7):
    """The hierarchy never prunes the nearest triangle (brute force over all triangles), and a
    watertight box mesh agrees in sign with the exact box (inside capsules included)."""
    rng = np.random.default_rng(14)
    q = random_q(s7, 60, rng)
    A, B, _ = Scene(s7).segments(q)
    size = np.array([0.9, 0.7, 0.6])
    pose = pose_from_xyz_rpy(A[rng.integers(60), 2], [0.3, 0.2, -0.5])
    box_mesh = trimesh.creation.box(extents=size, transform=pose)
    box_mesh = box_mesh.subdivide().subdivide()  # 192 triangles, several leaves
    sc = Scene(
        s7,
        [mesh_obstacle(box_mesh, "mbox"), BoxObstacle(size, pose, "box")],
        check_base_inside=False,
    )
    d, exact = sc.pair_distances(q)
    names = sc.pair_names
    tri = box_mesh.vertices[box_mesh.faces]
    worst = 0.0
    inside_seen = 0
    for c, cap in enumerate(sc.capsules):
        dm = d[:, names.index((cap.name, "mbox"))]
        db = d[:, names.index((cap.name, "box"))]
        for i in range(q.shape[0]):
            a = np.broadcast_to(A[i, c], (len(tri), 3))
            b = np.broadcast_to(B[i, c], (len(tri), 3))
            sd, *_ = geometry._seg_tri(a, b, tri[:, 0], tri[:, 1], tri[:, 2])
            brute = sd.min() - sc.radii[c]
            if db[i] >= 0:  # outside the solid box: the exact distance, whatever the engine
                worst = max(worst, abs(dm[i] - brute), abs(dm[i] - db[i]))
            elif brute > 0:  # wholly inside: -(core distance to the surface + radius)
                inside_seen += 1
                assert np.isclose(dm[i], -(brute + 2 * sc.radii[c]))
                assert dm[i] >= db[i] - 1e-12  # never deeper than the convex exact depth
        assert np.all((dm < 0) == (db < 0))
    assert worst < TOL
    assert inside_seen > 0  # capsules wholly inside the closed mesh were found


def test_fcl_boolean_agrees(s7):
    rng = np.random.default_rng(15)
    mesh = trimesh.creation.icosphere(3, radius=0.35)
    mesh.apply_translation([-0.8, 0.0, -1.3])
    sc = Scene(s7, [mesh_obstacle(mesh, "ball"), box_obstacle([0.6, 0.3, 0.4], [-0.5, 0.4, -1.0])])
    q = random_q(s7, 80, rng)
    d, _ = sc.pair_distances(q)
    hit = sc.collides_fcl(q)
    clear = np.abs(d) > 1e-3  # fcl's GJK tolerance band
    # fcl tests the mesh surface only: a capsule wholly inside the ball is ours alone
    A, B, _ = sc.segments(q)
    ball = np.array([p[1] == "ball" for p in sc.pair_names])
    caps = np.array(
        [sc.capsules.index(next(c for c in sc.capsules if c.name == p[0])) for p in sc.pair_names]
    )
    far_in = (
        (np.linalg.norm(A[:, caps] - [-0.8, 0.0, -1.3], axis=2) + sc.radii[caps] < 0.34)
        & (np.linalg.norm(B[:, caps] - [-0.8, 0.0, -1.3], axis=2) + sc.radii[caps] < 0.34)
        & ball
    )
    assert np.any(hit) and np.any(~hit)
    assert np.array_equal(hit[clear & ~far_in], (d < 0)[clear & ~far_in])
    assert np.all(d[far_in] < 0) and not np.any(hit[far_in])


# --------------------------------------------------------------------------------------------------
# Jacobian rows and the redundancy slope
# --------------------------------------------------------------------------------------------------


def fd_gradient(sc: Scene, q: np.ndarray, pair: int, h: float = 1e-6) -> np.ndarray:
    """Central differences of one pair's signed distance w.r.t. the joints."""
    return fd_rows(sc, q[None], np.array([0]), np.array([pair]), h)[0]


def fd_rows(
    sc: Scene, q: np.ndarray, sample: np.ndarray, pair: np.ndarray, h: float = 1e-6
) -> np.ndarray:
    """Central differences (K, dof) of the rows' distances, all in one batched evaluation."""
    dof = q.shape[1]
    E = h * np.eye(dof)
    Q = np.concatenate([q[sample][:, None, :] + E[None], q[sample][:, None, :] - E[None]], axis=1)
    d, _ = sc.pair_distances(Q.reshape(-1, dof))
    d = d.reshape(sample.size, 2 * dof, -1)[np.arange(sample.size), :, pair]
    return (d[:, :dof] - d[:, dof:]) / (2 * h)


def test_distance_rows_match_finite_differences(s7):
    rng = np.random.default_rng(16)
    q0 = np.array([np.pi, 0.6, 0.2, 1.2, 0.1, 0.5, 0.0])
    sc0 = Scene(s7)
    A, B, _ = sc0.segments(q0[None])
    mesh = trimesh.creation.icosphere(2, radius=0.2)
    mesh.apply_translation(B[0, 4] + [0.0, 0.0, -0.3])
    obs = [
        mesh_obstacle(mesh, "ball"),
        box_obstacle([0.2, 0.2, 0.2], 0.5 * (A[0, 2] + B[0, 2]) + [0.0, 0.0, 0.18], name="cube"),
    ]
    sc = Scene(s7, obs, self_collision=True)
    q = q0 + rng.normal(0, 0.05, (6, 7))
    rows = sc.distance_rows(q, influence=0.6, margin=0.02)
    kinds = {sc.pair_names[p][1] for p in rows.pair}
    assert {"ball", "cube"} <= kinds and (rows.d < 0).any() and (rows.d > 0).any()
    assert any(sc.pair_names[p][1] in {c.name for c in sc.capsules} for p in rows.pair)
    worst = float(np.max(np.abs(fd_rows(sc, q, rows.sample, rows.pair) - rows.jac)))
    assert worst < 1e-6
    assert np.allclose(rows.lower, 0.02 - rows.d)
    assert np.allclose(np.linalg.norm(rows.normal, axis=1), 1.0)


@pytest.mark.parametrize("name", ["suspended7", "puma-rail"])
def test_point_jacobian_matches_pinocchio(name):
    """The geometric point Jacobian at the TCP (a point of the flange's gun capsule) equals the
    linear rows of pinocchio's TCP Jacobian (robot.jacobian)."""
    robot = robots.load(name)
    sc = Scene(robot)
    gun = next(i for i, c in enumerate(sc.capsules) if c.frame == robot.arm_dof + 1)
    rng = np.random.default_rng(22)
    q = random_q(robot, 8, rng)
    _, _, F = sc.segments(q)
    J = sc.point_jacobian(F, np.full(8, gun), robot.fk(q)[:, :3, 3])
    assert np.max(np.abs(J - robot.jacobian(q)[:, :3])) < 1e-12


def test_rail_robot_rows_and_default_gun():
    """Rail robots: the DH base moves with the rail; a robot file without a gun gets one."""
    pr = robots.load("puma-rail")
    rng = np.random.default_rng(20)
    q = rng.uniform(pr.lower, pr.upper, (5, pr.dof))
    A, B, _ = Scene(pr).segments(q)
    sc = Scene(
        pr,
        [box_obstacle([0.3, 0.3, 0.3], A[0, -1] + [0.1, 0.05, 0.1], [0.2, 0.3, 0.1], name="cube")],
        self_collision=True,
    )
    rows = sc.distance_rows(q, influence=5.0, margin=0.0)
    assert np.any(rows.jac[:, -1] != 0.0)  # the rail column
    assert np.max(np.abs(fd_rows(sc, q, rows.sample, rows.pair) - rows.jac)) < 1e-6
    rv = robots.load("rv2fb-rail")
    assert not any(c.name in ("gun", "tool") for c in rv.capsules)
    gun = next(c for c in Scene(rv).capsules if c.name == "gun")
    assert gun.frame == rv.arm_dof + 1
    assert np.allclose(gun.p1, col.DEFAULT_GUN[0] * rv.tool[:3, 3])


def test_clearance_slope(s7):
    q0 = np.array([np.pi, 0.7, 0.3, 1.3, -0.2, 0.6, 0.1])
    T = s7.fk(q0)[None]
    r0 = s7.redundancy_of(q0)[None]
    branch = int(s7.branch_of(q0))
    dq_dr = clearance_slope(s7, T, r0, branch)
    J = s7.jacobian(q0)
    assert np.max(np.abs(J @ dq_dr[0])) < 1e-6  # the TCP pose does not move with r
    # turned so that no face is parallel to a link (unique closest points, smooth distance)
    sc = Scene(
        s7, [box_obstacle([0.3, 0.3, 0.3], [-0.55, 0.45, -0.75], [0.3, 0.2, 0.5], name="cube")]
    )
    rows = sc.distance_rows(q0, influence=2.0, margin=0.0, dq_dr=dq_dr)
    assert np.count_nonzero(np.abs(rows.dr) > 1e-3) >= 2
    h = 1e-4
    for k in range(rows.d.size):
        dd = []
        for s in (1.0, -1.0):
            qs = s7.ik_all(T, r0 + s * h)[0, branch]
            dd.append(sc.pair_distances(qs[None])[0][0, rows.pair[k]])
        fd = (dd[0] - dd[1]) / (2 * h)
        assert abs(fd - rows.dr[k]) < 1e-6 * (1 + abs(fd)), (
            sc.pair_names[rows.pair[k]],
            fd,
            rows.dr[k],
        )


# --------------------------------------------------------------------------------------------------
# pairs, planted collision, first collision
# --------------------------------------------------------------------------------------------------


def test_adjacent_pairs_excluded(s7):
    sc = Scene(s7, self_collision=True, exclude=[("gun", "column")])
    names = set(sc.pair_names)
    for adjacent in [
        ("column", "upper_arm"),
        ("upper_arm", "forearm"),
        ("forearm", "wrist"),
        ("wrist", "gun"),
    ]:
        assert adjacent not in names
    assert ("upper_arm", "wrist") in names and ("column", "forearm") in names
    assert ("column", "gun") not in names
    assert [c.name for c in sc.capsules].count("gun") == 1  # the robot file's gun is used
    assert set(Scene(s7).pair_names) == set()  # no obstacles, no self-collision: nothing


def test_planted_box_through_forearm(s7):
    q0 = np.array([np.pi, 0.8, 0.0, 1.4, 0.0, 0.4, 0.0])
    A, B, _ = Scene(s7).segments(q0[None])
    mid = 0.5 * (A[0, 2] + B[0, 2])  # forearm
    planted = box_obstacle([0.04, 0.04, 0.8], mid, [0.3, 0.0, 0.0], name="planted")
    sc = Scene(s7, [planted, box_obstacle([3.0, 3.0, 0.1], [0.0, 0.0, -2.6], name="floor")])
    # a slow motion that puts the forearm on the bar only in the middle
    t = np.linspace(0.0, 2.0, 201)
    q = q0 + np.outer(np.sin(np.pi * t / 2.0) - 0.5, [0.5, 0, 0, 0, 0, 0, 0])
    d, pair, w = sc.distances(q)
    hit = sc.first_collision(q, t)
    assert hit is not None and hit.pair == ("forearm", "planted") and hit.depth > 0.0
    assert np.isclose(hit.time, t[np.argmax(d < 0)])
    v = validate(s7, t, q, sc)
    assert not v.collision_free and v.collision.pair == ("forearm", "planted")
    assert v.min_clearance < 0 and v.report()["collision"]["depth_mm"] > 0
    # witness points of the deepest sample: separated by the depth
    k = int(np.argmin(d))
    assert np.isclose(np.linalg.norm(w[k, 1] - w[k, 0]), -d[k])
    # moved away, nothing is found
    sc_far = Scene(s7, [box_obstacle([0.04, 0.04, 0.8], mid + [0.0, 0.0, 2.0], name="planted")])
    assert sc_far.first_collision(q, t) is None


# --------------------------------------------------------------------------------------------------
# motion bound between samples
# --------------------------------------------------------------------------------------------------


def test_motion_levers_bound_point_distances(s7):
    """lambda[c, j] >= |p - o_j| for every capsule end point p at random configurations, with
    equality on the stretched arm (q = 0: every link on one line), so the levers are tight."""
    sc = Scene(s7)
    lev = motion_levers(sc)
    rng = np.random.default_rng(21)
    q = np.concatenate([np.zeros((1, 7)), random_q(s7, 300, rng)])
    A, B, F = sc.segments(q)
    O = F[:, :7, :3, 3]  # joint origins (no rail: chain order = robot order)
    for c in range(len(sc.capsules)):
        for j in range(7):
            if lev[c, j] == 0.0:
                continue
            reach = np.maximum(
                np.linalg.norm(A[:, c] - O[:, j], axis=1), np.linalg.norm(B[:, c] - O[:, j], axis=1)
            )
            assert np.all(reach <= lev[c, j] + 1e-12)
            assert np.isclose(reach[0], lev[c, j], atol=1e-12)  # q = 0 attains it
    # joints after a capsule's frame do not move it
    assert np.all(lev[0, 1:] == 0.0) and np.all(lev[4] > 0.0)


def test_motion_bound_is_conservative(s7):
    """Fast sweeps with |qdd| <= the limits, checked at 25 Hz: validate's interval bound
    (d_i + d_i+1 - V h) / 2 never exceeds the true minimum found by dense (5 kHz) sampling."""
    rng = np.random.default_rng(19)
    sc = Scene(
        s7,
        [
            box_obstacle([0.05, 2.0, 2.0], [-0.9, 0.0, -1.2], name="plate"),
            box_obstacle([2.0, 2.0, 0.05], [-0.6, 0.0, -1.9], name="table"),
        ],
    )
    checked, certified = 0, 0
    for trial in range(6):
        q0 = np.array([np.pi, 0.5, 0.0, 1.0, 0.0, 0.5, 0.0]) + rng.normal(0, 0.2, 7)
        v0 = rng.uniform(-1, 1, 7) * s7.velocity_limit
        a = rng.uniform(-1, 1, 7) * s7.acceleration_limit
        if trial == 0:  # a slow sweep far from both boxes, to see a certificate
            q0, v0, a = np.array([np.pi / 2, 0.6, 0.0, 1.2, 0.0, 0.5, 0.0]), 0.05 * v0, 0.0 * a
        q_of = lambda t: q0 + np.outer(t, v0) + 0.5 * np.outer(t * t, a)  # noqa: B023, E731
        tc = np.arange(0.0, 0.8 + 1e-9, 0.04)
        td = np.linspace(0.0, tc[-1], 20001)
        dd, _, _ = sc.distances(q_of(td))
        v = validate(s7, tc, q_of(tc), sc, qd=v0 + np.outer(tc, a))
        seg = np.minimum(np.searchsorted(tc, td, side="right") - 1, tc.size - 2)
        true_min = np.full(tc.size - 1, np.inf)
        np.minimum.at(true_min, seg, dd)
        assert np.all(v.interval_bound <= true_min + 1e-12)
        checked += tc.size - 1
        if dd.min() < 0:
            assert not v.collision_free  # no contact hides between the checked samples
        if v.collision_free:
            certified += 1
            assert dd.min() >= v.lower_bound - 1e-12
    assert checked > 100 and certified >= 1


def test_contact_between_samples_is_found(s7):
    """A thin plate crossed between two 10 Hz samples: both samples clear, validate finds it."""
    q0 = np.array([np.pi, 0.7, 0.0, 1.2, 0.0, 0.6, 0.0])
    t = np.array([0.0, 0.1])
    q = np.stack([q0 - [0.06, 0, 0, 0, 0, 0, 0], q0 + [0.06, 0, 0, 0, 0, 0, 0]])
    A, B, _ = Scene(s7).segments(q0[None])
    p = B[0, 4]  # gun tip at mid-sweep
    sweep = np.cross([0.0, 0.0, 1.0], p)  # joint 1 turns about world z (the arm hangs down)
    sweep /= np.linalg.norm(sweep)
    yaw = np.arctan2(sweep[1], sweep[0])
    plate = box_obstacle([0.005, 0.3, 0.3], p, [0.0, 0.0, yaw], name="plate")
    sc = Scene(s7, [plate])
    d, _, _ = sc.distances(q)
    assert np.all(d > 0)  # the samples do not see it
    dense, _, _ = sc.distances(np.linspace(q[0], q[1], 401))
    assert dense.min() < 0
    v = validate(s7, t, q, sc)
    assert not v.collision_free and v.collision is not None and 0.0 < v.collision.time < 0.1


# --------------------------------------------------------------------------------------------------
# job files and bad input
# --------------------------------------------------------------------------------------------------


def write_job(tmp_path: Path, scene: str, name: str = "job.toml") -> Path:
    p = tmp_path / name
    p.write_text('robot = "suspended7"\nspeed = 200.0\n[pattern]\nkind = "shell"\n' + scene)
    return p


def test_example_scene_file(s7):
    obs = scene_from_job(EXAMPLES / "shell_scene.toml")
    names = [o.name for o in obs]
    assert {"shell", "conveyor", "ceiling_plenum", "floor"} <= set(names)
    shell = next(o for o in obs if isinstance(o, MeshObstacle))
    from planner.path.patterns import shell_mesh

    ref = shell_mesh()
    assert shell.mesh.is_watertight
    assert np.allclose(
        np.sort(shell.mesh.vertices, axis=0), np.sort(ref.vertices, axis=0), atol=1e-6
    )
    box = next(o for o in obs if o.name == "conveyor")
    assert np.allclose(box.size, [0.5, 2.7, 0.3])


def test_scene_units_and_rotation(tmp_path, s7):
    mesh = trimesh.creation.box(extents=[100.0, 200.0, 50.0])
    mesh.export(tmp_path / "part.stl")
    job = write_job(
        tmp_path,
        '[[scene.mesh]]\nfile = "part.stl"\nunit = "mm"\n'
        "position = [-800.0, 0.0, -1500.0]\nrpy = [0.0, 0.0, 90.0]\n"
        "[[scene.box]]\nsize = [100.0, 200.0, 300.0]\nposition = [-500.0, 0, -900]\n"
        'rpy = [0.0, 0.0, 45.0]\nname = "cab"\n',
    )
    obs = scene_from_job(job)
    m = next(o for o in obs if isinstance(o, MeshObstacle))
    lo, hi = m.mesh.bounds
    assert np.allclose(lo, [-0.9, -0.05, -1.525]) and np.allclose(hi, [-0.7, 0.05, -1.475])
    b = next(o for o in obs if o.name == "cab")
    assert np.allclose(b.size, [0.1, 0.2, 0.3]) and np.allclose(b.pose[:3, 3], [-0.5, 0.0, -0.9])
    assert np.isclose(b.pose[0, 0], np.cos(np.pi / 4))


@pytest.mark.parametrize(
    "scene, expect",
    [
        ('[[scene.mesh]]\nfile = "missing.stl"\n', "missing.stl"),
        ('[[scene.mesh]]\nfile = "garbage.stl"\n', "garbage.stl"),
        ('[[scene.mesh]]\nfile = "empty.obj"\n', "no triangles"),
        (
            "[[scene.box]]\nsize = [100.0, 100.0, 100.0]\nposition = [0.0, 0.0, 0.0]\n",
            "contains the base",
        ),
        (
            "[[scene.box]]\nsize = [100.0, -1.0, 100.0]\nposition = [-800.0, 0.0, 0.0]\n",
            "scene.box[1].size",
        ),
        (
            "[[scene.box]]\nsize = [100.0, 100.0]\nposition = [-800.0, 0.0, 0.0]\n",
            "scene.box[1].size",
        ),
        ("[[scene.box]]\nsize = [100.0, 100.0, 100.0]\n", "scene.box[1].position"),
        (
            '[[scene.box]]\nsize = [1.0, 1.0, 1.0]\nposition = [-800.0, 0.0, 0.0]\ncolour = "red"\n',
            "scene.box[1].colour",
        ),
        ('[[scene.mesh]]\nfile = "part.stl"\nunit = "inch"\n', "scene.mesh[1].unit"),
        ("[[scene.wall]]\nsize = [1.0, 1.0, 1.0]\n", "scene.wall"),
    ],
)
def test_bad_scene_input(tmp_path, scene, expect):
    (tmp_path / "garbage.stl").write_bytes(b"solid x\n this is not an stl \x00\xff\x10" * 7)
    (tmp_path / "empty.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    trimesh.creation.box(extents=[10.0, 10.0, 10.0]).export(tmp_path / "part.stl")
    job = write_job(tmp_path, scene)
    with pytest.raises(InputError) as err:
        scene_from_job(job)
    msg = str(err.value)
    assert expect in msg
    assert "job.toml" in msg or Path(expect).suffix in (".stl", ".obj")


@pytest.mark.parametrize(
    "cap, unit", [("MAX_MESH_FACES", "triangles"), ("MAX_MESH_BYTES", "bytes")]
)
def test_oversized_scene_mesh(tmp_path, monkeypatch, cap, unit):
    """A [[scene.mesh]] file over the mesh reader's caps is refused as a pattern mesh is, named."""
    import planner.io.mesh as mesh_io

    trimesh.creation.box(extents=[10.0, 10.0, 10.0]).export(tmp_path / "big.obj")  # 12 triangles
    monkeypatch.setattr(mesh_io, cap, 5)
    job = write_job(tmp_path, '[[scene.mesh]]\nfile = "big.obj"\nposition = [-800.0, 0.0, 0.0]\n')
    with pytest.raises(InputError) as err:
        scene_from_job(job)
    msg = str(err.value)
    assert f"at most 5 {unit}" in msg and "big.obj" in msg and "scene.mesh[1].file" in msg


def test_bad_arguments(s7):
    sc = Scene(s7, [box_obstacle([0.2, 0.2, 0.2], [-0.8, 0.0, -1.0])])
    with pytest.raises(InputError, match="q_samples"):
        sc.distances(np.zeros((3, 6)))
    with pytest.raises(InputError, match="q_samples"):
        sc.distances(np.full((2, 7), np.nan))
    with pytest.raises(InputError, match="influence"):
        sc.distance_rows(np.zeros(7), influence=-1.0, margin=0.0)
    with pytest.raises(InputError, match="margin"):
        sc.distance_rows(np.zeros(7), influence=0.1, margin=0.2)
    with pytest.raises(InputError, match="increasing"):
        validate(s7, np.array([0.0, 0.0]), np.zeros((2, 7)), sc)
    with pytest.raises(InputError, match="no triangles"):
        mesh_obstacle(trimesh.Trimesh(np.zeros((3, 3)), np.zeros((0, 3), int)), "empty")
    with pytest.raises(InputError, match="contains the base"):
        Scene(s7, [box_obstacle([0.5, 0.5, 0.5], [0.0, 0.0, 0.1], name="blob")])


# ---------------------------------------------------------------- the pipeline with a scene
def test_bundled_scene_example_qp_clear_fixed_hits(tmp_path):
    """planner/examples/shell_scene.toml: `fixed` puts a link into the booth, `qp` keeps clear."""
    import json
    from pathlib import Path

    import cli

    job = Path(__file__).resolve().parent.parent / "planner" / "examples" / "shell_scene.toml"
    out_qp, out_fixed = tmp_path / "qp", tmp_path / "fixed"
    assert cli.main(["plan", str(job), "--no-plots", "-o", str(out_qp)]) == 0
    rep = json.loads((out_qp / "report.json").read_text())
    assert rep["feasible"] and rep["min_clearance_mm"] > 0.0 and "collision" not in rep
    # the example's [scene] asks for 20 mm with the rule "warn": the move from stroke 1 to 2
    # passes the plenum closer, which the report says
    below = rep["min_clearance_mm"] < rep["clearance_margin_mm"] == 20.0
    assert ("clearance_warning" in rep) == below and rep["clearance_rule"] == "warn"
    assert (
        cli.main(["plan", str(job), "--redundancy", "fixed", "--no-plots", "-o", str(out_fixed)])
        == 1
    )
    rep_f = json.loads((out_fixed / "report.json").read_text())
    assert rep_f["min_clearance_mm"] < 0.0 and rep_f["collision"]["pair"]
    assert not (out_fixed / "trajectory.csv").exists()


def test_planted_obstacle_makes_a_plan_infeasible(tmp_path):
    """A box on the circle's path: the gun body would have to pass through it (exit 1)."""
    import json

    import cli

    job = tmp_path / "job.toml"
    job.write_text(
        'robot = "suspended7"\nspeed = 200.0\n[pattern]\nkind = "circle"\n'
        '[[scene.box]]\nname = "post"\nsize = [60.0, 60.0, 400.0]\n'
        "position = [-750.0, -400.0, -1300.0]\n"
    )
    out = tmp_path / "out"
    assert cli.main(["plan", str(job), "--no-plots", "-o", str(out)]) == 1
    rep = json.loads((out / "report.json").read_text())
    assert rep["feasible"] is False and rep["min_clearance_mm"] < 0.0
    assert not (out / "trajectory.csv").exists()


# ------------------------------------------------------------------ issue 14: clearance, naming
def test_collision_names_the_deepest_pair_gun_only_obstacle(s7):
    """A pillar the gun body sweeps through (the wrist grazes it first): the collision is named
    by the pair of its deepest penetration, and that pair is the report's closest pair."""
    q0 = np.array([np.pi, 0.8, 0.0, 1.4, 0.0, 0.4, 0.0])
    bare = Scene(s7)
    A, B, _ = bare.segments(q0[None])
    g = [c.name for c in bare.capsules].index("gun")
    pillar = box_obstacle([0.03, 0.03, 0.05], 0.5 * (A[0, g] + B[0, g]), name="pillar")
    sc = Scene(s7, [pillar])
    t = np.linspace(0.0, 2.0, 201)
    q = q0 + np.outer(np.sin(np.pi * t / 2.0) - 0.5, [0.5, 0, 0, 0, 0, 0, 0])
    d, _, _ = sc.distances(q)
    dd, _ = sc.pair_distances(q)
    k = int(np.argmin(d))
    deepest = sc.pair_names[int(np.argmin(dd[k]))]  # the oracle: every pair at the deepest time
    assert deepest == ("gun", "pillar")
    v = validate(s7, t, q, sc)
    assert v.collision.pair == deepest == v.closest_pair
    assert v.collision.depth == pytest.approx(-d[k]) and v.collision.deepest_time == t[k]
    hit = sc.first_collision(q, t)
    assert hit.pair == deepest and hit.depth == pytest.approx(-d[k])
    assert hit.time < hit.deepest_time  # first contact (the wrist) before the deepest (the gun)


def test_failures_name_their_stroke_or_move(s7):
    """segment_at maps a time to the stroke or move holding it; a collision and a limit failure
    carry that name."""
    from planner.collision.report import clearance_report
    from planner.timing import segment_at, segment_name
    from planner.timing.output_limits import limits_failure, output_limits

    spans = [(1.0, 2.0), (3.0, 4.0)]
    assert segment_at(spans, 0.5) == {"move": "approach (home -> stroke 1)"}
    assert segment_at(spans, 1.5) == {"stroke": 1} and segment_at(spans, 4.0) == {"stroke": 2}
    assert segment_at(spans, 2.5) == {"move": "between strokes 1 and 2"}
    assert segment_at(spans, 5.0) == {"move": "retract (stroke 2 -> home)"}
    assert segment_name(segment_at(spans, 2.5)) == "the move between strokes 1 and 2"
    # a collision between the strokes (the forearm crosses a bar at t ~ 1 s)
    q0 = np.array([np.pi, 0.8, 0.0, 1.4, 0.0, 0.4, 0.0])
    A, B, _ = Scene(s7).segments(q0[None])
    sc = Scene(s7, [box_obstacle([0.04, 0.04, 0.8], 0.5 * (A[0, 2] + B[0, 2]), [0.3, 0, 0])])
    t = np.linspace(0.0, 2.0, 201)
    q = q0 + np.outer(np.sin(np.pi * t / 2.0) - 0.5, [0.5, 0, 0, 0, 0, 0, 0])
    val = validate(s7, t, q, sc)
    moves = [(0.0, 0.2), (1.8, 2.0)]

    def locate(x):
        w = segment_at(moves, x)
        return w, segment_name(w)

    figures, failure = clearance_report(val, locate, "refuse")
    assert failure["move"] == "between strokes 1 and 2" and "stroke" not in failure
    assert "between strokes 1 and 2" in failure["reason"] and failure["pair"][0] == "forearm"
    # a jerk step inside the second stroke
    tt = np.arange(0.0, 5.0, 0.004)
    qq = np.tile(0.5 * (s7.lower + s7.upper), (tt.size, 1))
    qdd = np.zeros_like(qq)
    qdd[tt >= 3.5, 0] = 0.5 * s7.acceleration_limit[0]
    rep: dict = {}
    ok, worst = output_limits(rep, s7, (tt, qq, np.zeros_like(qq), qdd), spans, True)
    assert not ok["jerk"] and "stroke 2" in rep["jerk_warning"]
    entry = limits_failure(rep, ok, worst, spans, True)
    assert entry["stroke"] == 2 and abs(entry["time_s"] - 3.5) < 0.01


def test_huge_mesh_coordinates_are_refused(tmp_path, capsys):
    """A triangle at +-1e11 mm spanning the arm's way: bad input naming the file and the key."""
    import cli

    (tmp_path / "tri.obj").write_text(
        "v -1e11 -1e11 -1300\nv 1e11 -1e11 -1300\nv 0 1e11 -1300\nf 1 2 3\n"
    )
    job = write_job(tmp_path, '[[scene.mesh]]\nfile = "tri.obj"\n')
    with pytest.raises(InputError) as err:
        scene_from_job(job)
    msg = str(err.value)
    assert "tri.obj" in msg and "scene.mesh[1].file" in msg and "1e+06 mm" in msg
    assert cli.main(["plan", str(job), "--no-plots", "-o", str(tmp_path / "o")]) == 2
    assert "tri.obj" in capsys.readouterr().err
    m = trimesh.Trimesh(
        np.array([[-1e8, -1e8, -1.3], [1e8, -1e8, -1.3], [0, 1e8, -1.3]]), [[0, 1, 2]]
    )
    with pytest.raises(InputError, match="1e"):
        mesh_obstacle(m, "huge")


def test_large_legal_mesh_gives_exact_finite_clearance(s7):
    """Triangles of +-900 m (inside the 1 km bound): a floor under the arm gives the clearance
    of the lowest capsule point, a far one its distance (finite)."""
    rng = np.random.default_rng(14)
    q = random_q(s7, 20, rng)
    A, B, _ = Scene(s7).segments(q)
    radii = Scene(s7).radii
    L = 900.0
    z = -3.0
    floor = trimesh.Trimesh(np.array([[-L, -L, z], [L, -L, z], [0.0, L, z]]), [[0, 1, 2]])
    sc = Scene(s7, [mesh_obstacle(floor, "floor")], check_base_inside=False)
    d, _, _ = sc.distances(q)
    low = np.minimum(A[..., 2], B[..., 2]) - z - radii  # (N, C): plane distance of each capsule
    assert np.allclose(d, low.min(axis=1), atol=TOL)
    far = trimesh.Trimesh(np.array([[-L, -L, 900.0], [L, -L, 900.0], [0.0, L, 900.0]]), [[0, 1, 2]])
    sc_far = Scene(s7, [mesh_obstacle(far, "far")], check_base_inside=False)
    d_far, _, _ = sc_far.distances(q)
    high = 900.0 - np.maximum(A[..., 2], B[..., 2]) - radii
    assert np.all(np.isfinite(d_far)) and np.allclose(d_far, high.min(axis=1), atol=TOL)

"""Tests of robots.ur: closed-form FK/IK of seed 001's UR-type spraying robot.

Oracles: a literal Craig (modified DH) chain typed in from seed 001 Table 4, a literal standard-DH
chain (the regrouping argument of the module docstring), and seeded random round trips.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from robots.errors import InputError, PoseError
from robots.ur import SPRAY6, URGeometry, branch_of, chain, fk, frames, ik

PI = math.pi

# Seed 001, Table 4, rows (alpha_{i-1} rad, a_{i-1} mm, d_i mm, theta offset rad), typed in literally.
TABLE4 = [
    (0.0, 0.0, 122.3, 0.0),
    (PI / 2, 0.0, 0.0, -PI / 2),
    (0.0, -270.0, 0.0, 0.0),
    (0.0, -253.0, 123.3, -PI / 2),
    (PI / 2, 0.0, 107.1, 0.0),
    (-PI / 2, 0.0, 99.1, 0.0),
]

# Distance (|sin theta5|, |sin theta3|, |r| in m) from the wrist / elbow / shoulder singular sets
# inside which the q-recovery check is skipped (pose reproduction is still checked there).
SING_EPS = 1e-6


def craig(alpha: np.ndarray, a: np.ndarray, theta: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Craig's modified-DH matrix Rx(alpha) Tx(a) Rz(theta) Tz(d), written out (batched)."""
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(alpha) + 0 * theta, np.sin(alpha) + 0 * theta
    z, o = np.zeros_like(theta), np.ones_like(theta)
    return np.stack(
        [
            np.stack([ct, -st, z, a + z], -1),
            np.stack([st * ca, ct * ca, -sa, -sa * d], -1),
            np.stack([st * sa, ct * sa, ca, ca * d], -1),
            np.stack([z, z, z, o], -1),
        ],
        -2,
    )


def literal_frames(q: np.ndarray) -> list[np.ndarray]:
    """Prefix products of the Table 4 chain (m), frames 0..6."""
    out = [np.broadcast_to(np.eye(4), q.shape[:-1] + (4, 4))]
    for i, (al, a_mm, d_mm, off) in enumerate(TABLE4):
        step = craig(
            np.float64(al), np.float64(a_mm / 1000), q[..., i] + off, np.float64(d_mm / 1000)
        )
        out.append(out[-1] @ step)
    return out


def literal_fk(q: np.ndarray) -> np.ndarray:
    return literal_frames(q)[-1]


def std_dh(theta: np.ndarray, d: float, a: float, alpha: float) -> np.ndarray:
    """Standard DH Rz(theta) Tz(d) Tx(a) Rx(alpha), written out (batched)."""
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = math.cos(alpha), math.sin(alpha)
    z, o = np.zeros_like(theta), np.ones_like(theta)
    return np.stack(
        [
            np.stack([ct, -st * ca, st * sa, a * ct], -1),
            np.stack([st, ct * ca, -ct * sa, a * st], -1),
            np.stack([z, z + sa, z + ca, z + d], -1),
            np.stack([z, z, z, o], -1),
        ],
        -2,
    )


def std_fk(g: URGeometry, q: np.ndarray) -> np.ndarray:
    """Literal standard-DH product of the UR family (the regrouped chain of the module docstring)."""
    rows = [
        (g.d1, 0.0, PI / 2),
        (0.0, g.a2, 0.0),
        (0.0, g.a3, 0.0),
        (g.d4, 0.0, PI / 2),
        (g.d5, 0.0, -PI / 2),
        (g.d6, 0.0, 0.0),
    ]  # (d, a, alpha)
    th = q + np.asarray(g.offsets)
    T = np.broadcast_to(np.eye(4), q.shape[:-1] + (4, 4))
    for i, (d, a, al) in enumerate(rows):
        T = T @ std_dh(th[..., i], d, a, al)
    return T


def rot_angle(Ra: np.ndarray, Rb: np.ndarray) -> np.ndarray:
    """Rotation angle (rad) between Ra and Rb via the skew part and trace (atan2: full precision)."""
    M = np.swapaxes(Ra, -1, -2) @ Rb
    v = np.stack(
        [M[..., 2, 1] - M[..., 1, 2], M[..., 0, 2] - M[..., 2, 0], M[..., 1, 0] - M[..., 0, 1]], -1
    )
    return np.arctan2(
        0.5 * np.linalg.norm(v, axis=-1), 0.5 * (np.trace(M, axis1=-2, axis2=-1) - 1.0)
    )


def ang_diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs(np.angle(np.exp(1j * (a - b))))


def singular_distance(geom: URGeometry, q: np.ndarray) -> np.ndarray:
    """min(|sin th5|, |sin th3|, |r|) with r = a2 c2 + a3 c23 + d5 s234 (independent of the module)."""
    th = q + np.asarray(geom.offsets)
    r = (
        geom.a2 * np.cos(th[..., 1])
        + geom.a3 * np.cos(th[..., 1] + th[..., 2])
        + geom.d5 * np.sin(th[..., 1] + th[..., 2] + th[..., 3])
    )
    return np.minimum.reduce([np.abs(np.sin(th[..., 4])), np.abs(np.sin(th[..., 2])), np.abs(r)])


def check_rows_reproduce(T: np.ndarray, Q: np.ndarray, fk_oracle) -> tuple[float, float]:
    """Every non-NaN row of Q reproduces T (oracle FK); NaN rows are all-NaN. Returns max errors."""
    nan = np.isnan(Q)
    assert np.all(nan.all(-1) == nan.any(-1)), "a row is partly NaN"
    good = ~nan.any(-1)
    assert np.all(np.isfinite(Q[good]))
    Tq = fk_oracle(np.where(good[..., None], Q, 0.0))
    Tt = np.broadcast_to(T[..., None, :, :], Tq.shape)
    pe = np.linalg.norm(Tq[..., :3, 3] - Tt[..., :3, 3], axis=-1)[good]
    re = rot_angle(Tq[..., :3, :3], Tt[..., :3, :3])[good]
    mp = float(pe.max(initial=0.0))
    mr = float(re.max(initial=0.0))
    assert mp <= 1e-9, mp
    assert mr <= 1e-9, mr
    assert np.all(Q[good] > -PI) and np.all(Q[good] <= PI)
    return mp, mr


# ------------------------------------------------------------------------------------------- FK


def test_geometry_constant_matches_table4() -> None:
    assert SPRAY6.d1 == pytest.approx(0.1223) and SPRAY6.a2 == pytest.approx(-0.270)
    assert SPRAY6.a3 == pytest.approx(-0.253) and SPRAY6.d4 == pytest.approx(0.1233)
    assert SPRAY6.d5 == pytest.approx(0.1071) and SPRAY6.d6 == pytest.approx(0.0991)
    assert SPRAY6.offsets == (0.0, -PI / 2, 0.0, -PI / 2, 0.0, 0.0)


def test_fk_and_frames_match_literal_modified_dh() -> None:
    rng = np.random.default_rng(1)
    q = rng.uniform(-PI, PI, (1000, 6))
    lit = literal_frames(q)
    err = np.abs(fk(SPRAY6, q) - lit[-1]).max()
    assert err < 1e-14, err
    F = frames(SPRAY6, q)
    assert F.shape == (1000, 7, 4, 4)
    for i in range(7):
        assert np.abs(F[:, i] - lit[i]).max() < 1e-14, i


def test_fk_matches_standard_dh_regrouping() -> None:
    # The regrouped product: standard DH with alpha (pi/2, 0, 0, pi/2, -pi/2, 0) (module docstring).
    g = SPRAY6
    rng = np.random.default_rng(2)
    q = rng.uniform(-PI, PI, (1000, 6))
    T = std_fk(g, q)
    assert np.abs(literal_fk(q) - T).max() < 1e-14  # the regrouping argument itself
    assert np.abs(fk(g, q) - T).max() < 1e-14


def test_fk_known_home_pose() -> None:
    # q = 0 -> DH angles (0, -pi/2, 0, -pi/2, 0, 0); by hand from the standard-DH product:
    # p = (0, -(d4 + d6), d1 - a2 - a3 + d5), z6 = (0, -1, 0) (the UR "home" with the arm upright).
    T = fk(SPRAY6, np.zeros(6))
    assert T.shape == (4, 4)
    p_hand = [0.0, -(0.1233 + 0.0991), 0.1223 + 0.270 + 0.253 + 0.1071]
    np.testing.assert_allclose(T[:3, 3], p_hand, atol=1e-15)
    np.testing.assert_allclose(T[:3, 2], [0.0, -1.0, 0.0], atol=1e-15)
    assert np.abs(T - literal_fk(np.zeros(6))).max() < 1e-15


def test_chain_product_equals_fk() -> None:
    M = chain(SPRAY6)
    assert len(M) == 7 and all(m.shape == (4, 4) for m in M)
    rng = np.random.default_rng(3)
    q = rng.uniform(-PI, PI, (200, 6))
    T = np.broadcast_to(np.eye(4), (200, 4, 4))
    for i in range(6):
        c, s = np.cos(q[:, i]), np.sin(q[:, i])
        Rz = np.zeros((200, 4, 4))
        Rz[:, 0, 0], Rz[:, 0, 1], Rz[:, 1, 0], Rz[:, 1, 1] = c, -s, s, c
        Rz[:, 2, 2] = Rz[:, 3, 3] = 1.0
        T = T @ M[i] @ Rz
    T = T @ M[6]
    assert np.abs(T - fk(SPRAY6, q)).max() < 1e-14
    # joint frame z axes equal the joint axes: chain placements are rigid transforms
    for m in M:
        assert np.abs(m[:3, :3].T @ m[:3, :3] - np.eye(3)).max() < 1e-15
    # fresh arrays: mutating one must not change the next call
    M[0][0, 3] = 99.0
    assert chain(SPRAY6)[0][0, 3] == 0.0


def test_batch_shapes() -> None:
    rng = np.random.default_rng(4)
    q = rng.uniform(-PI, PI, (2, 3, 6))
    assert fk(SPRAY6, q).shape == (2, 3, 4, 4)
    assert frames(SPRAY6, q).shape == (2, 3, 7, 4, 4)
    assert ik(SPRAY6, fk(SPRAY6, q)).shape == (2, 3, 8, 6)
    assert branch_of(SPRAY6, q).shape == (2, 3)
    assert ik(SPRAY6, fk(SPRAY6, q[0, 0])).shape == (8, 6)
    assert branch_of(SPRAY6, q[0, 0]).shape == ()
    # batched result equals per-sample result
    Qb = ik(SPRAY6, fk(SPRAY6, q))
    Q1 = ik(SPRAY6, fk(SPRAY6, q[1, 2]))
    np.testing.assert_array_equal(Qb[1, 2], Q1)


# ------------------------------------------------------------------------------------------- IK


def round_trip(geom: URGeometry, q: np.ndarray, fk_oracle) -> dict[str, float]:
    T = fk(geom, q)
    Q = ik(geom, T)
    mp, mr = check_rows_reproduce(T, Q, fk_oracle)
    b = branch_of(geom, q)
    row = Q[np.arange(len(q)), b]
    keep = singular_distance(geom, q) >= SING_EPS
    assert not np.isnan(row[keep]).any(), "the original configuration's branch is missing"
    qerr = ang_diff(row[keep], q[keep]).max(initial=0.0)
    assert qerr <= 1e-9, qerr
    # every non-NaN row sits in the branch it is filed under (away from the singular sets)
    good = ~np.isnan(Q[..., 0])
    idx = np.broadcast_to(np.arange(8), Q.shape[:-1])
    Qg, ig = Q[good], idx[good]
    far = singular_distance(geom, Qg) >= SING_EPS
    assert np.all(branch_of(geom, Qg[far]) == ig[far])
    return {
        "excluded": int((~keep).sum()),
        "max_pos": mp,
        "max_rot": mr,
        "max_q": float(qerr),
        "rows_per_pose": float(good.sum(-1).mean()),
    }


def test_ik_round_trip_10000_spray6() -> None:
    rng = np.random.default_rng(5)
    q = rng.uniform(-PI, PI, (10_000, 6))
    stats = round_trip(SPRAY6, q, literal_fk)
    print("SPRAY6 round trip:", stats)
    assert stats["excluded"] <= 5  # uniform random q: ~0 expected near the singular sets


def test_ik_round_trip_signed_geometries() -> None:
    # general signed a2, a3 (and d's), each with its own standard-DH oracle
    rng = np.random.default_rng(6)
    for _ in range(6):
        signs = rng.choice([-1.0, 1.0], 6)
        vals = rng.uniform(0.05, 0.6, 6) * signs
        g = URGeometry(*vals)

        def oracle(qq: np.ndarray, g: URGeometry = g) -> np.ndarray:
            return std_fk(g, qq)

        q = rng.uniform(-PI, PI, (1500, 6))
        stats = round_trip(g, q, oracle)
        assert stats["excluded"] <= 2


def test_ik_custom_offsets() -> None:
    g = dataclasses.replace(SPRAY6, offsets=(0.3, -1.0, 0.2, 0.5, -0.7, 1.1))
    rng = np.random.default_rng(7)
    q = rng.uniform(-PI, PI, (1000, 6))
    T = fk(g, q)
    # fk with offsets equals SPRAY6-geometry fk with the shifted angles
    shift = np.asarray(g.offsets) - np.asarray(SPRAY6.offsets)
    assert np.abs(T - literal_fk(q + shift)).max() < 1e-14
    Q = ik(g, T)
    row = Q[np.arange(1000), branch_of(g, q)]
    keep = singular_distance(g, q) >= SING_EPS
    assert ang_diff(row[keep], q[keep]).max() <= 1e-9


def test_ik_singular_configurations_are_finite_or_nan_and_exact() -> None:
    rng = np.random.default_rng(8)
    n = 300
    base = rng.uniform(-PI, PI, (n, 6))
    cases = []
    for t5 in (0.0, PI, 1e-14, -1e-13, 1e-10, 1e-7):  # wrist singular set and its neighbourhood
        q = base.copy()
        q[:, 4] = t5
        cases.append(q)
    q = base.copy()
    q[:, 2] = 0.0  # elbow stretched (boundary of the planar annulus)
    cases.append(q)
    q = base.copy()
    q[:, 2] = PI  # elbow folded
    cases.append(q)
    # shoulder singular set r = 0: choose th4 so that a2 c2 + a3 c23 + d5 s234 = 0 where possible
    q = base.copy()
    g = SPRAY6
    th2, th3 = q[:, 1] + g.offsets[1], q[:, 2]
    ratio = -(g.a2 * np.cos(th2) + g.a3 * np.cos(th2 + th3)) / g.d5
    ok = np.abs(ratio) <= 1.0
    q[ok, 3] = np.arcsin(ratio[ok]) - th2[ok] - th3[ok] - g.offsets[3]
    q = q[ok]
    assert len(q) > 20
    cases.append(q)
    for q in cases:
        T = fk(SPRAY6, q)
        Q = ik(SPRAY6, T)
        check_rows_reproduce(T, Q, literal_fk)
        # the pose is reachable: at least one row must survive
        assert np.all(~np.isnan(Q[..., 0]).all(-1)), "reachable singular pose lost every branch"


def test_ik_wrist_singular_fallback() -> None:
    # theta5 = 0: only theta234 + theta6 is fixed; the fallback picks the right-angle elbow
    # (c3 = 0) when it is within reach of the wrist point, otherwise the nearest reachable member.
    rng = np.random.default_rng(10)
    q = rng.uniform(-PI, PI, (500, 6))
    q[:, 4] = 0.0
    T = fk(SPRAY6, q)
    Q = ik(SPRAY6, T)
    b = branch_of(SPRAY6, q)
    row = Q[np.arange(500), b]
    assert not np.isnan(row).any()
    # the shoulder angle is unaffected, and the aligned sum theta234 + theta6 is recovered
    assert ang_diff(row[:, 0], q[:, 0]).max() < 1e-9
    s_row = row[:, 1] + row[:, 2] + row[:, 3] + row[:, 5]
    assert ang_diff(s_row, q[:, 1:4].sum(-1) + q[:, 5]).max() < 1e-9
    # independent reach check: wrist point in the arm plane, annulus of radii |L - |d5||, L + |d5|
    g = SPRAY6
    th = q + np.asarray(g.offsets)
    x = g.a2 * np.cos(th[:, 1]) + g.a3 * np.cos(th[:, 1] + th[:, 2])
    y = g.a2 * np.sin(th[:, 1]) + g.a3 * np.sin(th[:, 1] + th[:, 2])
    t234 = th[:, 1:4].sum(-1)
    L = np.hypot(x + g.d5 * np.sin(t234), y - g.d5 * np.cos(t234))
    reach = (np.abs(L - abs(g.d5)) <= math.hypot(g.a2, g.a3)) & (
        L + abs(g.d5) >= math.hypot(g.a2, g.a3)
    )
    assert reach.sum() > 100
    c3 = np.cos(row[reach, 2])
    assert np.abs(c3).max() < 1e-9


def test_ik_axis_aligned_grid_keeps_a_solution() -> None:
    # q on the grid {-pi/2, 0, pi/2, pi}^6 stacks wrist, elbow and shoulder singularities
    # (q = 0 itself has theta5 = 0); every such pose is reachable and must keep a verified row.
    import itertools

    q = np.array(list(itertools.product([-PI / 2, 0.0, PI / 2, PI], repeat=6)))
    T = fk(SPRAY6, q)
    Q = ik(SPRAY6, T)
    check_rows_reproduce(T, Q, literal_fk)
    assert not np.isnan(Q[..., 0]).all(-1).any()


def test_ik_unreachable_is_all_nan() -> None:
    T = np.eye(4)
    T[:3, 3] = (2.0, 0.0, 0.0)  # far beyond |a2| + |a3| + ... = 0.87 m reach
    assert np.isnan(ik(SPRAY6, T)).all()
    T[:3, 3] = (0.0, 0.0, 0.05)  # wrist point inside the d4 cylinder about the base axis
    Q = ik(SPRAY6, T)
    check_rows_reproduce(T, Q, literal_fk)


def test_ik_guard_rejects_rows_that_miss_the_pose(monkeypatch: pytest.MonkeyPatch) -> None:
    # The fk guard must NaN any candidate that misses the pose.  Provoke wrong candidates: widen the
    # radicand clipping so that a pose 10 um beyond the stretched elbow gets clipped (S := 0) rows.
    import robots.ur as ur

    g = SPRAY6
    rng = np.random.default_rng(12)
    q = rng.uniform(-PI, PI, (200, 6))
    q[:, 2] = 0.0  # stretched elbow: D = (a2 + a3)^2
    T = fk(g, q).copy()
    th = q + np.asarray(g.offsets)
    x = g.a2 * np.cos(th[:, 1]) + g.a3 * np.cos(th[:, 1] + th[:, 2])
    y = g.a2 * np.sin(th[:, 1]) + g.a3 * np.sin(th[:, 1] + th[:, 2])
    radial = np.stack([np.cos(th[:, 0]) * x, np.sin(th[:, 0]) * x, y], -1)
    T[:, :3, 3] += 1e-5 * radial / np.linalg.norm(radial, axis=-1, keepdims=True)
    monkeypatch.setattr(ur, "_RADICAND_TOL", 1e-2)
    monkeypatch.setattr(ur, "IK_POS_TOL", 1.0)
    monkeypatch.setattr(ur, "IK_ROT_TOL", 1.0)
    loose = ik(g, T)
    b = branch_of(g, q)
    pair = (b // 2) * 2 + np.arange(2)[:, None]  # rows (b1, b5, b3 = 0 / 1) of the original q
    cand = loose[np.arange(200), pair]  # (2, 200, 6)
    assert not np.isnan(cand).any()  # the scenario does produce candidates on this branch ...
    miss = np.linalg.norm(literal_fk(cand)[..., :3, 3] - T[:, :3, 3], axis=-1)
    assert miss.min() > 1e-6  # ... and they miss the pose
    monkeypatch.setattr(ur, "IK_POS_TOL", 1e-9)
    monkeypatch.setattr(ur, "IK_ROT_TOL", 1e-9)
    Q = ik(g, T)
    check_rows_reproduce(T, Q, literal_fk)
    assert np.isnan(Q[np.arange(200), pair]).all()


def test_ik_random_poses_rows_reproduce_or_nan() -> None:
    # poses not generated by fk (random rotation, random position): no row may be silently wrong
    rng = np.random.default_rng(9)
    n = 3000
    A = rng.normal(size=(n, 3, 3))
    Qr, Rr = np.linalg.qr(A)
    Qr = Qr * np.sign(np.diagonal(Rr, axis1=-2, axis2=-1))[:, None, :]
    Qr[np.linalg.det(Qr) < 0, :, 0] *= -1.0
    T = np.zeros((n, 4, 4))
    T[:, :3, :3] = Qr
    T[:, :3, 3] = rng.uniform(-0.9, 0.9, (n, 3))
    T[:, 3, 3] = 1.0
    Q = ik(SPRAY6, T)
    check_rows_reproduce(T, Q, literal_fk)
    assert (~np.isnan(Q[..., 0])).any()  # some are reachable


# ------------------------------------------------------------------------------------------- errors


@pytest.mark.parametrize(
    "kwargs",
    [
        {"d5": 0.0},
        {"d6": 0.0},
        {"a2": 0.0},
        {"d1": float("nan")},
        {"a3": float("inf")},
        {"d4": "0.1"},
        {"offsets": (0.0,) * 5},
        {"offsets": (0.0, 0.0, 0.0, 0.0, 0.0, float("nan"))},
        {"offsets": 3.0},
    ],
)
def test_bad_geometry(kwargs: dict) -> None:
    base = dict(d1=0.1, a2=-0.3, a3=-0.2, d4=0.1, d5=0.1, d6=0.1)
    base.update(kwargs)
    with pytest.raises(InputError):
        URGeometry(**base)


def test_bad_q_and_geom() -> None:
    for bad in (np.zeros(5), np.zeros((3, 7)), np.array([0, 0, 0, np.nan, 0, 0]), 1.0, [["a"] * 6]):
        for f in (fk, frames, branch_of):
            with pytest.raises(InputError, match="q"):
                f(SPRAY6, bad)
    with pytest.raises(InputError, match="geom"):
        fk("ur5", np.zeros(6))
    with pytest.raises(InputError, match="geom"):
        chain(None)


def test_bad_pose() -> None:
    good = fk(SPRAY6, np.full(6, 0.3))
    bads = [np.eye(3), np.zeros((2, 4, 3)), good * np.nan]
    scaled = good.copy()
    scaled[:3, :3] *= 1.001
    mirrored = good.copy()
    mirrored[:3, 0] *= -1.0
    last = good.copy()
    last[3, 0] = 0.1
    bads += [scaled, mirrored, last]
    for b in bads:
        with pytest.raises(PoseError):
            ik(SPRAY6, b)
    assert issubclass(PoseError, InputError)


def test_wrap_range_and_value() -> None:
    from robots.transforms import wrap_angle as _wrap

    rng = np.random.default_rng(11)
    edge = np.array(
        [
            PI,
            -PI,
            3 * PI,
            -3 * PI,
            np.nextafter(PI, 4),
            np.nextafter(-PI, -4),
            np.nextafter(-PI, 0),
            0.0,
        ]
    )
    a = np.concatenate(
        [edge, rng.uniform(-10, 10, 100_000), edge + 2 * PI * rng.integers(-3, 4, edge.size)]
    )
    w = _wrap(a.copy())
    assert np.all(w > -PI) and np.all(w <= PI)
    assert ang_diff(w, a).max() < 1e-14
    assert _wrap(np.array([-PI]))[0] == PI

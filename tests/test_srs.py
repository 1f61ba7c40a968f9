"""Tests of robots.srs: DH forward kinematics and arm-angle IK of the seed-000 SRS arm."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from robots.errors import InputError
from robots.srs import (
    SEED_000_GEOMETRY,
    SRSGeometry,
    arm_angle,
    branch_of,
    elbow_wrist_points,
    fk,
    frames,
    ik,
    psi_intervals,
)

G = SEED_000_GEOMETRY
# seed 000, Table 4: alpha_i and d_i (a_i = 0, theta_i = q_i).
ALPHA = (-np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, 0.0)
D = (G.l_bs, 0.0, G.l_se, 0.0, G.l_ew, 0.0, G.l_wt)


def dh_matrix(theta: np.ndarray, alpha: float, d: float, a: float = 0.0) -> np.ndarray:
    """Seed 000 eq. 3, batched over theta."""
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = math.cos(alpha), math.sin(alpha)
    M = np.zeros(theta.shape + (4, 4))
    M[..., 0, :] = np.stack([ct, -st * ca, st * sa, a * ct], -1)
    M[..., 1, :] = np.stack([st, ct * ca, -ct * sa, a * st], -1)
    M[..., 2, 1] = sa
    M[..., 2, 2] = ca
    M[..., 2, 3] = d
    M[..., 3, 3] = 1.0
    return M


def dh_chain(q: np.ndarray) -> list[np.ndarray]:
    """T_0^i, i = 0..7, by multiplying the eq. 3 matrices one by one."""
    T = np.broadcast_to(np.eye(4), q.shape[:-1] + (4, 4)).copy()
    out = [T]
    for i in range(7):
        T = T @ dh_matrix(q[..., i], ALPHA[i], D[i])
        out.append(T)
    return out


def rot_err(Ra: np.ndarray, Rb: np.ndarray) -> np.ndarray:
    """Rotation angle of Ra^T Rb (rad): ||Ra - Rb||_F = 2 sqrt(2) sin(angle / 2)."""
    f = np.linalg.norm(Ra - Rb, axis=(-2, -1))
    return 2.0 * np.arcsin(np.minimum(f / (2.0 * math.sqrt(2.0)), 1.0))


def ang_diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a - b| modulo 2 pi, in [0, pi]."""
    return np.abs(np.angle(np.exp(1j * (np.asarray(a) - np.asarray(b)))))


def pose_errors(q: np.ndarray, T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position (m) and rotation (rad) error of fk(q) against T (broadcast)."""
    Tq = fk(G, q)
    return (
        np.linalg.norm(Tq[..., :3, 3] - T[..., :3, 3], axis=-1),
        rot_err(Tq[..., :3, :3], T[..., :3, :3]),
    )


# --------------------------------------------------------------------------------------------
# Forward kinematics
# --------------------------------------------------------------------------------------------


def test_fk_and_frames_match_hand_written_dh_chain():
    rng = np.random.default_rng(1)
    q = rng.uniform(-np.pi, np.pi, (1000, 7))
    chain = dh_chain(q)
    F = frames(G, q)
    assert F.shape == (1000, 8, 4, 4)
    for i in range(8):
        assert np.max(np.abs(F[:, i] - chain[i])) < 1e-14
    assert np.max(np.abs(fk(G, q) - chain[7])) < 1e-14
    assert np.array_equal(F[:, 0], np.broadcast_to(np.eye(4), (1000, 4, 4)))


def test_fk_matches_seed_closed_form_eqs_6_to_17():
    rng = np.random.default_rng(2)
    q = rng.uniform(-np.pi, np.pi, (1000, 7))
    T = fk(G, q)
    c1, c2, c3, c4, c5, c6, c7 = np.cos(q).T
    s1, s2, s3, s4, s5, s6, s7 = np.sin(q).T
    lbs, lse, lew, lwt = G.l_bs, G.l_se, G.l_ew, G.l_wt
    # Recurring sub-expressions of the seed's eqs. 6-17, copied term by term.
    a1 = s1 * s3 - c1 * c2 * c3
    a2 = c1 * s3 + c2 * c3 * s1
    b1 = c3 * s1 + c1 * c2 * s3
    b2 = c1 * c3 - c2 * s1 * s3
    seed = {
        (0, 0): c7
        * (s6 * (s4 * a1 - c1 * c4 * s2) - c6 * (c5 * (c4 * a1 + c1 * s2 * s4) + s5 * b1))
        + s7 * (s5 * (c4 * a1 + c1 * s2 * s4) - c5 * b1),  # eq. 6
        (1, 0): -c7
        * (s6 * (s4 * a2 + c4 * s1 * s2) - c6 * (c5 * (c4 * a2 - s1 * s2 * s4) + s5 * b2))
        - s7 * (s5 * (c4 * a2 - s1 * s2 * s4) - c5 * b2),  # eq. 7
        (2, 0): s7 * (s5 * (c2 * s4 + c3 * c4 * s2) + c5 * s2 * s3)
        - c7
        * (c6 * (c5 * (c2 * s4 + c3 * c4 * s2) - s2 * s3 * s5) + s6 * (c2 * c4 - c3 * s2 * s4)),
        (0, 1): c7 * (s5 * (c4 * a1 + c1 * s2 * s4) - c5 * b1)
        - s7 * (s6 * (s4 * a1 - c1 * c4 * s2) - c6 * (c5 * (c4 * a1 + c1 * s2 * s4) + s5 * b1)),
        (1, 1): s7
        * (s6 * (s4 * a2 + c4 * s1 * s2) - c6 * (c5 * (c4 * a2 - s1 * s2 * s4) + s5 * b2))
        - c7 * (s5 * (c4 * a2 - s1 * s2 * s4) - c5 * b2),  # eq. 10
        (2, 1): c7 * (s5 * (c2 * s4 + c3 * c4 * s2) + c5 * s2 * s3)
        + s7
        * (c6 * (c5 * (c2 * s4 + c3 * c4 * s2) - s2 * s3 * s5) + s6 * (c2 * c4 - c3 * s2 * s4)),
        (0, 2): -c6 * (s4 * a1 - c1 * c4 * s2) - s6 * (c5 * (c4 * a1 + c1 * s2 * s4) + s5 * b1),
        (1, 2): c6 * (s4 * a2 + c4 * s1 * s2) + s6 * (c5 * (c4 * a2 - s1 * s2 * s4) + s5 * b2),
        (2, 2): c6 * (c2 * c4 - c3 * s2 * s4) - s6 * (c5 * (c2 * s4 + c3 * c4 * s2) - s2 * s3 * s5),
        (0, 3): lse * c1 * s2
        - lwt * (c6 * (s4 * a1 - c1 * c4 * s2) + s6 * (c5 * (c4 * a1 + c1 * s2 * s4) + s5 * b1))
        - lew * (s4 * a1 - c1 * c4 * s2),  # eq. 15
        (1, 3): lew * (s4 * a2 + c4 * s1 * s2)
        + lwt * (c6 * (s4 * a2 + c4 * s1 * s2) + s6 * (c5 * (c4 * a2 - s1 * s2 * s4) + s5 * b2))
        + lse * s1 * s2,  # eq. 16
        (2, 3): lbs
        + c2 * lse
        - lwt
        * (s6 * (c5 * (c2 * s4 + c3 * c4 * s2) - s2 * s3 * s5) - c6 * (c2 * c4 - c3 * s2 * s4))
        + lew * (c2 * c4 - c3 * s2 * s4),  # eq. 17
    }
    for (i, j), value in seed.items():
        assert np.max(np.abs(T[:, i, j] - value)) < 1e-14, (i, j)


def test_elbow_wrist_points_are_dh_origins():
    rng = np.random.default_rng(3)
    q = rng.uniform(-np.pi, np.pi, (500, 7))
    F = frames(G, q)
    s, e, w = elbow_wrist_points(G, q)
    assert np.max(np.abs(s - F[:, 1, :3, 3])) < 1e-15
    assert np.max(np.abs(e - F[:, 3, :3, 3])) < 1e-14
    assert np.max(np.abs(w - F[:, 5, :3, 3])) < 1e-14
    # Link lengths between the centres are the DH offsets.
    assert np.allclose(np.linalg.norm(e - s, axis=-1), G.l_se, atol=1e-14)
    assert np.allclose(np.linalg.norm(w - e, axis=-1), G.l_ew, atol=1e-14)


def test_q_zero_hangs_along_base_z():
    T = fk(G, np.zeros(7))
    assert np.allclose(T[:3, 3], [0, 0, G.l_bs + G.l_se + G.l_ew + G.l_wt], atol=1e-15)
    assert np.allclose(T[:3, :3], np.eye(3), atol=1e-15)


# --------------------------------------------------------------------------------------------
# Inverse kinematics
# --------------------------------------------------------------------------------------------


def test_ik_fk_round_trip_10000():
    rng = np.random.default_rng(4)
    n = 10000
    q = rng.uniform(-np.pi, np.pi, (n, 7))
    T = fk(G, q)
    psi = arm_angle(G, q)
    Q = ik(G, T, psi)
    assert Q.shape == (n, 8, 7)
    assert not np.any(np.isnan(Q))  # all 8 branches exist without limits
    assert np.all(Q > -np.pi) and np.all(Q <= np.pi)
    pos, rot = pose_errors(Q, T[:, None])
    assert pos.max() <= 1e-9 and rot.max() <= 1e-9, (pos.max(), rot.max())
    rows = Q[np.arange(n), branch_of(q)]
    assert ang_diff(rows, q).max() <= 1e-9
    # Each row lies in its own branch (random q: no angle exactly at 0 or pi).
    assert np.array_equal(branch_of(Q), np.broadcast_to(np.arange(8), (n, 8)))


def test_arm_angle_of_ik_rows_equals_psi():
    rng = np.random.default_rng(5)
    n = 3000
    T = fk(G, rng.uniform(-np.pi, np.pi, (n, 7)))
    psi = rng.uniform(-np.pi, np.pi, n)
    Q = ik(G, T, psi)
    got = arm_angle(G, Q)  # (n, 8)
    assert ang_diff(got, psi[:, None]).max() <= 1e-9


def test_arm_angle_matches_geometric_plane_angle():
    """Independent oracle: signed angle between reference and actual S-E-W planes about u."""
    rng = np.random.default_rng(6)
    n = 2000
    q = rng.uniform(-np.pi, np.pi, (n, 7))
    s, e, w = elbow_wrist_points(G, q)
    L = w - s
    u = L / np.linalg.norm(L, axis=-1, keepdims=True)
    # Reference configuration: q3 = 0, same q4, q1' = atan2(L_y, L_x); q2' puts the wrist on L.
    q1r = np.arctan2(L[:, 1], L[:, 0])
    rho = np.hypot(L[:, 0], L[:, 1])
    q4 = q[:, 3]
    q2r = np.arctan2(rho, L[:, 2]) - np.arctan2(G.l_ew * np.sin(q4), G.l_se + G.l_ew * np.cos(q4))
    qr = np.zeros((n, 7))
    qr[:, 0], qr[:, 1], qr[:, 3] = q1r, q2r, q4
    sr, er, wr = elbow_wrist_points(G, qr)
    assert np.max(np.abs(wr - w)) < 1e-12  # the reference reaches the same wrist

    def perp(v):
        return v - np.sum(v * u, -1, keepdims=True) * u

    a, b = perp(er - s), perp(e - s)
    psi_geo = np.arctan2(np.sum(u * np.cross(a, b), -1), np.sum(a * b, -1))
    ok = np.abs(np.sin(q4)) > 1e-3  # the plane is defined
    assert ang_diff(arm_angle(G, q)[ok], psi_geo[ok]).max() < 1e-9
    # Rodrigues (scipy) maps the reference elbow onto the actual one (eq. 21).
    rot = Rotation.from_rotvec(u * arm_angle(G, q)[:, None])
    assert np.max(np.abs(rot.apply(er - s) - (e - s))) < 1e-9


def test_reference_solution_has_q3_zero_and_q1_towards_wrist():
    rng = np.random.default_rng(7)
    n = 500
    q = rng.uniform(-np.pi, np.pi, (n, 7))
    T = fk(G, q)
    Q = ik(G, T, np.zeros(n))
    s, _, w = elbow_wrist_points(G, q)
    q1r = np.arctan2(w[:, 1] - s[:, 1], w[:, 0] - s[:, 0])
    for b4 in range(2):
        pair = Q[:, [2 * b4, 4 + 2 * b4]]  # b2 = 0 / 1, b6 = 0
        hit = (ang_diff(pair[..., 2], 0.0) < 1e-9) & (ang_diff(pair[..., 0], q1r[:, None]) < 1e-9)
        assert np.all(hit.sum(axis=1) == 1)


def test_singular_and_boundary_configurations_reproduce_pose():
    rng = np.random.default_rng(8)
    base = rng.uniform(-np.pi, np.pi, (40, 7))
    cases = []
    for zero_cols in ([1], [3], [5], [1, 5], [1, 3, 5], [3, 5]):
        qq = base.copy()
        qq[:, zero_cols] = 0.0
        cases.append(qq)
    folded = base.copy()
    folded[:, 3] = np.pi  # elbow folded (|L| = l_se - l_ew)
    cases.append(folded)
    # Wrist on the joint-1 axis: q3 = 0 and q2 chosen so the wrist direction is vertical.
    onaxis = base.copy()
    onaxis[:, 2] = 0.0
    q4 = onaxis[:, 3]
    onaxis[:, 1] = -np.arctan2(G.l_ew * np.sin(q4), G.l_se + G.l_ew * np.cos(q4))
    cases.append(onaxis)
    q = np.concatenate(cases)
    T = fk(G, q)
    Q = ik(G, T, arm_angle(G, q))
    assert not np.any(np.isnan(Q))
    pos, rot = pose_errors(Q, T[:, None])
    assert pos.max() <= 1e-9 and rot.max() <= 1e-9, (pos.max(), rot.max())
    _, _, w = elbow_wrist_points(G, onaxis)
    assert np.max(np.hypot(w[:, 0], w[:, 1])) < 1e-12  # the on-axis case really is on the axis


def test_unreachable_poses_are_nan():
    T = np.tile(np.eye(4), (3, 1, 1))
    T[0, :3, 3] = [2.0, 0.0, 0.0]  # beyond l_se + l_ew from the shoulder
    T[1, :3, 3] = [0.0, 0.0, G.l_bs + G.l_wt + 0.1]  # wrist 0.1 m from shoulder (< 0.244)
    T[2, :3, 3] = [0.3, 0.4, 0.2]  # ordinary reachable pose
    Q = ik(G, T, 0.1)
    assert np.all(np.isnan(Q[:2]))
    assert not np.any(np.isnan(Q[2]))
    assert np.all(np.isnan(ik(G, T[0], 0.1)))


def test_scalar_fast_path_is_identical_to_batched():
    rng = np.random.default_rng(9)
    q = rng.uniform(-np.pi, np.pi, (200, 7))
    q[::10, 5] = 0.0  # include wrist-singular poses
    T = fk(G, q)
    psi = rng.uniform(-np.pi, np.pi, 200)
    batch = ik(G, T, psi)
    for k in range(200):
        single = ik(G, T[k], float(psi[k]))
        assert single.shape == (8, 7)
        assert np.array_equal(single, batch[k], equal_nan=True)


def test_broadcasting_of_pose_and_psi():
    rng = np.random.default_rng(10)
    T = fk(G, rng.uniform(-np.pi, np.pi, (5, 7)))
    psi = rng.uniform(-np.pi, np.pi, (3, 1))
    Q = ik(G, T, psi)
    assert Q.shape == (3, 5, 8, 7)
    for i in range(3):
        for j in range(5):
            assert np.array_equal(Q[i, j], ik(G, T[j], float(psi[i, 0])), equal_nan=True)
    assert ik(G, T[0], np.zeros(4)).shape == (4, 8, 7)


def test_branch_of_signs_and_wrapping():
    q = np.zeros((4, 7))
    q[1, 1] = -0.2  # b2
    q[2, 3] = 4.0  # 4 rad wraps to -2.28: b4
    q[3, [1, 5]] = [-1.0, -np.pi]  # -pi wraps to +pi: b6 = 0
    assert branch_of(q).tolist() == [0, 4, 2, 4]


# --------------------------------------------------------------------------------------------
# psi intervals
# --------------------------------------------------------------------------------------------


def _feasible(T, psi, lo, hi, br):
    q = ik(G, T, np.asarray(psi, dtype=float))[..., br, :]
    return np.all((q >= lo) & (q <= hi), axis=-1)


def test_psi_intervals_inside_outside_and_contains_source():
    rng = np.random.default_rng(11)
    checked_boundaries = 0
    for _ in range(12):
        hi = rng.uniform(1.6, 3.0, 7)
        lo = -rng.uniform(1.6, 3.0, 7)
        q0 = rng.uniform(0.8 * lo, 0.8 * hi)
        T = fk(G, q0)
        br = int(branch_of(q0))
        iv = psi_intervals(G, T, lo, hi, br)
        assert iv, "the source configuration is feasible, so some interval exists"
        psi0 = float(arm_angle(G, q0))
        assert any(a - 1e-9 <= psi0 <= b + 1e-9 for a, b in iv)
        for a, b in iv:
            assert -np.pi <= a <= b <= np.pi
            inside = rng.uniform(a, b, 50)
            assert np.all(_feasible(T, np.concatenate([inside, [a, b]]), lo, hi, br))
            for edge, out in ((a, a - 1e-6), (b, b + 1e-6)):
                if abs(edge) < np.pi:  # +-pi are domain ends, not boundaries
                    assert not _feasible(T, out, lo, hi, br)
                    checked_boundaries += 1
        # Independent dense check away from the boundaries.
        ps = rng.uniform(-np.pi, np.pi, 4000)
        near = np.zeros(ps.shape, bool)
        member = np.zeros(ps.shape, bool)
        for a, b in iv:
            member |= (ps >= a) & (ps <= b)
            near |= (np.abs(ps - a) < 1e-6) | (np.abs(ps - b) < 1e-6)
        assert np.array_equal(member[~near], _feasible(T, ps, lo, hi, br)[~near])
    assert checked_boundaries > 0


def test_psi_intervals_full_and_empty():
    rng = np.random.default_rng(12)
    q0 = rng.uniform(-np.pi, np.pi, 7)
    T = fk(G, q0)
    full = psi_intervals(G, T, -np.pi * np.ones(7), np.pi * np.ones(7), 3)
    assert full == [(-np.pi, np.pi)]
    tight = psi_intervals(G, T, -1e-3 * np.ones(7), 1e-3 * np.ones(7), 0)
    assert tight == []
    far = np.eye(4)
    far[:3, 3] = [3.0, 0.0, 0.0]
    assert psi_intervals(G, far, -np.pi * np.ones(7), np.pi * np.ones(7), 0) == []


def test_psi_intervals_boundaries_at_vertical_plane_and_wrap():
    """q3 crosses +-pi exactly where the elbow plane is vertical (psi = 0 and psi = pi)."""
    q0 = np.array([0.1, 0.5, 2.9, 1.0, 0.3, 0.4, 0.2])
    T = fk(G, q0)
    lo = -np.pi * np.ones(7)
    hi = np.pi * np.ones(7)
    lo[2] = -0.5
    br = int(branch_of(q0))
    iv = psi_intervals(G, T, lo, hi, br)
    assert len(iv) == 1  # the zero-length piece at -pi (== pi) is dropped
    a, b = iv[0]
    assert abs(a) < 1e-9 and b == np.pi
    assert a <= float(arm_angle(G, q0)) <= b
    q_at = ik(G, T, np.array([a, 0.5 * (a + b), b]))[:, br]
    assert np.all(q_at[:, 2] >= -0.5)
    assert not _feasible(T, a - 1e-6, lo, hi, br)
    assert not _feasible(T, -np.pi + 1e-6, lo, hi, br)


# --------------------------------------------------------------------------------------------
# Bad input
# --------------------------------------------------------------------------------------------


def test_bad_inputs_raise_input_error():
    T = fk(G, np.zeros(7))
    bad = T.copy()
    bad[0, 3] = np.nan
    with pytest.raises(InputError, match="finite"):
        ik(G, bad, 0.0)
    with pytest.raises(InputError, match="finite"):
        ik(G, np.stack([T, bad]), 0.0)
    with pytest.raises(InputError, match="shape"):
        ik(G, np.eye(3), 0.0)
    with pytest.raises(InputError, match="shape"):
        ik(G, np.zeros((2, 4, 3)), 0.0)
    with pytest.raises(InputError, match="rotation"):
        ik(G, 2.0 * np.eye(4) - np.diag([0, 0, 0, 1.0]), 0.0)
    with pytest.raises(InputError, match="psi"):
        ik(G, T, np.inf)
    with pytest.raises(InputError, match="broadcast"):
        ik(G, np.stack([T, T]), np.zeros(3))
    with pytest.raises(InputError, match="shape"):
        fk(G, np.zeros(6))
    with pytest.raises(InputError, match="finite"):
        arm_angle(G, np.full(7, np.nan))
    with pytest.raises(InputError, match="shape"):
        branch_of(np.zeros((3, 5)))
    with pytest.raises(InputError, match="branch"):
        psi_intervals(G, T, -np.ones(7), np.ones(7), 8)
    with pytest.raises(InputError, match="shape"):
        psi_intervals(G, T, -np.ones(6), np.ones(7), 0)
    with pytest.raises(InputError, match="one pose"):
        psi_intervals(G, np.stack([T, T]), -np.ones(7), np.ones(7), 0)
    with pytest.raises(InputError, match="geom"):
        fk(object(), np.zeros(7))


@pytest.mark.parametrize("field", ["l_bs", "l_se", "l_ew", "l_wt"])
@pytest.mark.parametrize("value", [0.0, -0.1, float("nan"), "x"])
def test_geometry_validation_names_field(field, value):
    kwargs = dict(l_bs=0.4, l_se=0.7, l_ew=0.5, l_wt=0.3)
    kwargs[field] = value
    with pytest.raises(InputError, match=field):
        SRSGeometry(**kwargs)


def test_other_geometry_round_trip():
    """Equal upper/lower arm (wrist can reach the shoulder) still round-trips."""
    g = SRSGeometry(l_bs=0.3, l_se=0.5, l_ew=0.5, l_wt=0.1)
    rng = np.random.default_rng(13)
    q = rng.uniform(-np.pi, np.pi, (2000, 7))
    T = fk(g, q)
    Q = ik(g, T, arm_angle(g, q))
    rows = Q[np.arange(2000), branch_of(q)]
    assert ang_diff(rows, q).max() <= 1e-9
    Tq = fk(g, Q)
    assert np.max(np.abs(Tq - T[:, None])) <= 1e-9


# ---- singular splits (issue 14): sin q2 = 0 or q6 = 0 fixes only q1 + q3 or q5 + q7 ----------


def _singular_samples(robot, joint: int, n: int, seed: int) -> np.ndarray:
    """n within-limits configurations with joint ``joint`` exactly 0 (seeded, reproducible)."""
    rng = np.random.default_rng(seed)
    q = robot.lower + (robot.upper - robot.lower) * rng.random((n, robot.dof))
    q[:, joint] = 0.0
    assert robot.within_limits(q).all()
    return q


def _assert_no_pose_lost(robot, q: np.ndarray) -> None:
    """Every pose of q gets a within-limits IK solution that reproduces it (fk round trip)."""
    T = robot.fk(q)
    red = robot.redundancy_of(q)
    sols = robot.ik_all(T, red)  # (n, B, dof), NaN rows outside the limits
    found = ~np.isnan(sols).any(axis=-1)
    lost = np.flatnonzero(~found.any(axis=-1))
    assert lost.size == 0, f"{lost.size} of {len(q)} poses lost, e.g. q = {q[lost[0]].tolist()}"
    good = sols[found]
    assert robot.within_limits(good).all()
    err = np.abs(robot.fk(good) - np.repeat(T, found.sum(axis=-1), axis=0)).max()
    assert err < 1e-9


@pytest.mark.parametrize("joint", [1, 5])  # q2 = 0 (shoulder split), q6 = 0 (wrist split)
def test_singular_split_keeps_every_pose_within_limits(joint):
    """suspended7 (q1 in [10, 350] deg): the split is chosen within the limits, no pose lost.

    On the old code 47 (q2 = 0) and 27 (q6 = 0) of 2,000 such poses had no IK solution.
    """
    import robots

    s7 = robots.load("suspended7")
    reported = np.array([4.771482, 0.0, 1.53853, 0.507827, 2.478636, 0.794321, 0.002115])
    q = np.vstack([reported, _singular_samples(s7, joint, 3000, 14 + joint)])
    _assert_no_pose_lost(s7, q)


def test_singular_split_puma_wrist_q4_q6():
    """PUMA at q5 = 0 (the IK falls back to q4 = 0): with q4 limits that exclude 0, the split
    q4 + q6 is moved within them (1,107 of 2,000 poses were lost before)."""
    import dataclasses

    import robots

    r = robots.load("rv2fb-rail")
    lo, hi = r.lower.copy(), r.upper.copy()
    lo[3], hi[3] = 0.5, 2.5  # q4 in [28.6, 143.2] deg
    r = dataclasses.replace(r, lower=lo, upper=hi)
    _assert_no_pose_lost(r, _singular_samples(r, 4, 2000, 3))


@pytest.mark.parametrize("name", ["suspended7", "rv2fb-rail", "puma-rail", "spray6"])
def test_singular_split_leaves_regular_poses_alone(name):
    """Away from the singular sets the branches (count and values) are those of the plain limit
    shift of the closed form, bit for bit."""
    import robots

    r = robots.load(name)
    rng = np.random.default_rng(5)
    q = r.lower + (r.upper - r.lower) * rng.random((2000, r.dof))
    T = r.fk(q)
    red = r.redundancy_of(q)
    plain = r.apply_limits(r.ik_all(T, red, limits=False))
    np.testing.assert_array_equal(r.ik_all(T, red), plain)
    assert (~np.isnan(plain).any(axis=-1)).sum() > 2000  # several branches per pose


def test_psi_intervals_agree_with_ik_at_singular_splits():
    """Robot.psi_intervals reads the limits as Robot.ik does (2 pi shifts, the split chosen
    within the limits): the arm angle of a within-limits singular configuration lies in the
    intervals of the branch its IK solution is on."""
    import robots

    s7 = robots.load("suspended7")
    reported = np.array([4.771482, 0.0, 1.53853, 0.507827, 2.478636, 0.794321, 0.002115])
    q = np.vstack([reported, _singular_samples(s7, 1, 20, 1), _singular_samples(s7, 5, 20, 2)])
    for qk in q:
        T, psi = s7.fk(qk), float(s7.redundancy_of(qk))
        sols = s7.ik(T, psi)
        assert len(sols)
        ivs = s7.psi_intervals(T, int(s7.branch_of(sols[0])))
        assert any(a - 1e-9 <= psi <= b + 1e-9 for a, b in ivs), (qk.tolist(), ivs)

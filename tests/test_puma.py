"""Tests of robots.puma: closed-form PUMA kinematics of seed 002 (eqs. 2-15, 20-21).

Oracles: a generic product of the chain() placements and axis rotations (independent of the
vector formulas of fk), the seed's equations implemented literally (arccos form, sign rules), and
seeded random IK/FK round trips.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from robots.errors import InputError, PoseError
from robots.puma import (
    N_BRANCHES,
    RV_2FB_D,
    SIMULATION_ARM,
    PumaGeometry,
    branch_of,
    chain,
    fk,
    frames,
    ik,
    wrist_point,
)

GEOMS = [pytest.param(SIMULATION_ARM, id="sim"), pytest.param(RV_2FB_D, id="rv2fbd")]
PI = math.pi


def wrap(x: np.ndarray) -> np.ndarray:
    """Angle difference to [-pi, pi) (for comparisons modulo 2 pi)."""
    return (np.asarray(x) + PI) % (2 * PI) - PI


def sign(x: np.ndarray) -> np.ndarray:
    """The seed's sign (eq. 14): 1 for x >= 0, otherwise -1."""
    return np.where(np.asarray(x) >= 0, 1.0, -1.0)


def rand_q(seed: int, n: int) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-PI, PI, size=(n, 6))


def rand_ik(geom: PumaGeometry, seed: int, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``n`` random configurations (:func:`rand_q`), their poses and every IK branch of those."""
    q = rand_q(seed, n)
    T = fk(geom, q)
    return q, T, ik(geom, T)


def rand_rot(rng: np.random.Generator, n: int) -> np.ndarray:
    """Uniform random rotations (QR of Gaussian matrices, signs fixed to det +1)."""
    m = rng.standard_normal((n, 3, 3))
    qm, rm = np.linalg.qr(m)
    qm = qm * np.sign(np.diagonal(rm, axis1=-2, axis2=-1))[..., None, :]
    det = np.linalg.det(qm)
    qm[det < 0, :, 0] *= -1.0
    return qm


def axis_rot(axis: str, ang: np.ndarray) -> np.ndarray:
    """Homogeneous rotations about a local axis by Rodrigues' formula, shape (..., 4, 4)."""
    k = {"x": np.array([1.0, 0, 0]), "y": np.array([0, 1.0, 0]), "z": np.array([0, 0, 1.0])}[axis]
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    s = np.sin(ang)[..., None, None]
    c = np.cos(ang)[..., None, None]
    out = np.zeros(np.shape(ang) + (4, 4))
    out[..., :3, :3] = np.eye(3) + s * K + (1 - c) * (K @ K)
    out[..., 3, 3] = 1.0
    return out


def chain_product(geom: PumaGeometry, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Frames F_1..F_6 and the end pose from chain(): F_i = F_{i-1} M_i Rot(axis_i, q_i)."""
    links = chain(geom)
    F = np.broadcast_to(np.eye(4), q.shape[:-1] + (4, 4))
    out = [F]
    for i, (M, axis) in enumerate(links[:6]):
        F = F @ M @ axis_rot(axis, q[..., i])
        out.append(F)
    M_end, tag = links[6]
    assert tag == "fixed"
    return np.stack(out, axis=-3), F @ M_end


def pose_errors(T1: np.ndarray, T2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position error [m] and rotation angle error [rad] (from the skew part, exact for small)."""
    dp = np.linalg.norm(T1[..., :3, 3] - T2[..., :3, 3], axis=-1)
    Rrel = np.swapaxes(T1[..., :3, :3], -1, -2) @ T2[..., :3, :3]
    skew = 0.5 * (Rrel - np.swapaxes(Rrel, -1, -2))
    vee = np.stack((skew[..., 2, 1], skew[..., 0, 2], skew[..., 1, 0]), axis=-1)
    dr = np.arcsin(np.clip(np.linalg.norm(vee, axis=-1), 0, 1))
    # A rotation error near pi would have a small skew part: rule it out via the trace.
    dr = np.where(np.trace(Rrel, axis1=-2, axis2=-1) < 1.0, PI, dr)
    return dp, dr


def seed_angles(geom: PumaGeometry, q: np.ndarray) -> dict[str, np.ndarray]:
    s = np.sin(q)
    c = np.cos(q)
    q23 = q[..., 1] + q[..., 2]
    return {
        "s1": s[..., 0], "c1": c[..., 0], "s4": s[..., 3], "c4": c[..., 3], "s5": s[..., 4],
        "c5": c[..., 4], "s6": s[..., 5], "c6": c[..., 5], "s23": np.sin(q23), "c23": np.cos(q23),
        "q23": q23,
    }  # fmt: skip


# ----------------------------------------------------------------------------------------------
# geometry


def test_geometry_properties_and_constants() -> None:
    assert RV_2FB_D.L3 == pytest.approx(math.sqrt(0.05**2 + 0.27**2), abs=1e-15)
    assert RV_2FB_D.theta == pytest.approx(math.atan(0.05 / 0.27), abs=1e-15)
    assert SIMULATION_ARM.L3 == 0.5 and SIMULATION_ARM.theta == 0.0
    assert (SIMULATION_ARM.L1, SIMULATION_ARM.L2, SIMULATION_ARM.L4) == (0.5, 0.5, 0.15)
    assert (RV_2FB_D.L1, RV_2FB_D.L2, RV_2FB_D.L3t, RV_2FB_D.L4, RV_2FB_D.d23) == (
        0.295, 0.23, 0.27, 0.07, 0.05,
    )  # fmt: skip


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(L1=0.0, L2=1, L3t=1, L4=1), "L1"),
        (dict(L1=1, L2=-0.1, L3t=1, L4=1), "L2"),
        (dict(L1=1, L2=1, L3t=math.nan, L4=1), "L3t"),
        (dict(L1=1, L2=1, L3t=1, L4=math.inf), "L4"),
        (dict(L1=1, L2=1, L3t=1, L4=1, d23=-1e-3), "d23"),
        (dict(L1="a", L2=1, L3t=1, L4=1), "L1"),
        (dict(L1=1, L2=True, L3t=1, L4=1), "L2"),
    ],
)
def test_geometry_validation(kwargs: dict, field: str) -> None:
    with pytest.raises(InputError, match=field):
        PumaGeometry(**kwargs)


def test_geometry_zero_offset_allowed() -> None:
    g = PumaGeometry(L1=1, L2=2, L3t=3, L4=4, d23=0)
    assert isinstance(g.L1, float) and g.theta == 0.0


# ----------------------------------------------------------------------------------------------
# forward kinematics


@pytest.mark.parametrize("geom", GEOMS)
def test_fk_at_zero(geom: PumaGeometry) -> None:
    T = fk(geom, np.zeros(6))
    np.testing.assert_allclose(T[:3, 2], [0, 1, 0], atol=1e-15)  # a' = +y'
    np.testing.assert_allclose(T[:3, 0], [0, 0, 1], atol=1e-15)  # b' = +z'
    r = [0.0, geom.L2 + geom.L3t + geom.L4, geom.L1 + geom.d23]
    np.testing.assert_allclose(T[:3, 3], r, atol=1e-15)
    np.testing.assert_array_equal(T[3], [0, 0, 0, 1])


@pytest.mark.parametrize("geom", GEOMS)
def test_fk_equals_chain_product(geom: PumaGeometry) -> None:
    q = rand_q(1, 1000)
    F_ref, T_ref = chain_product(geom, q)
    T = fk(geom, q)
    F = frames(geom, q)
    assert T.shape == (1000, 4, 4) and F.shape == (1000, 7, 4, 4)
    assert np.max(np.abs(T - T_ref)) < 1e-13
    assert np.max(np.abs(F - F_ref)) < 1e-13
    # The end frame is a proper rotation.
    R = T[:, :3, :3]
    assert np.max(np.abs(np.swapaxes(R, 1, 2) @ R - np.eye(3))) < 1e-13
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-13)


@pytest.mark.parametrize("geom", GEOMS)
def test_chain_axes_are_documented_vectors(geom: PumaGeometry) -> None:
    """Each joint turns about a local axis of its frame: z', e2, e2, u3, e5, a' in the base."""
    q = rand_q(2, 200)
    F = frames(geom, q)
    links = chain(geom)
    T = fk(geom, q)
    a = T[:, :3, 2]
    s, c = np.sin(q), np.cos(q)
    e2 = np.stack((c[:, 0], s[:, 0], 0 * s[:, 0]), axis=-1)
    q23 = q[:, 1] + q[:, 2]
    u3 = np.stack((-s[:, 0] * np.cos(q23), c[:, 0] * np.cos(q23), np.sin(q23)), axis=-1)
    n = np.stack((s[:, 0] * np.sin(q23), -c[:, 0] * np.sin(q23), np.cos(q23)), axis=-1)
    e5 = c[:, 3, None] * n + s[:, 3, None] * e2
    expected = [np.array([0, 0, 1.0]), e2, e2, u3, e5, a]
    col = {"x": 0, "y": 1, "z": 2}
    for i, (_, axis) in enumerate(links[:6]):
        got = F[:, i + 1, :3, col[axis]]
        np.testing.assert_allclose(got, np.broadcast_to(expected[i], got.shape), atol=1e-13)
    # Wrist point: origin of frames 4..6.
    W = wrist_point(geom, T)
    for i in (4, 5, 6):
        np.testing.assert_allclose(F[:, i, :3, 3], W, atol=1e-14)


@pytest.mark.parametrize("geom", GEOMS)
def test_seed_identities_eqs_10_12_13(geom: PumaGeometry) -> None:
    q = rand_q(3, 5000)
    T = fk(geom, q)
    a, b = T[:, :3, 2], T[:, :3, 0]
    ax, ay, az = a.T
    bx, by, bz = b.T
    v = seed_angles(geom, q)
    s1, c1, s4, c4, s5, c5, c6 = (v[k] for k in ("s1", "c1", "s4", "c4", "s5", "c5", "c6"))
    s23, c23 = v["s23"], v["c23"]
    # eq. 13 (argument of the arccos): cos q5.
    np.testing.assert_allclose(-ax * s1 * c23 + ay * c1 * c23 + az * s23, c5, atol=1e-14)
    # eq. 10: s5 cos q4 = -a'x c1 - a'y s1, and the division form away from s5 = 0.
    np.testing.assert_allclose(-ax * c1 - ay * s1, s5 * c4, atol=1e-14)
    ok = np.abs(s5) > 1e-3
    np.testing.assert_allclose(((-ax * c1 - ay * s1) / s5)[ok], c4[ok], atol=1e-10)
    # eq. 12 (argument of the arccos): cos q6 = b'.e5 with e5 written out as in the seed.
    e5 = np.stack((s1 * s23 * c4 + c1 * s4, -c1 * s23 * c4 + s1 * s4, c23 * c4), axis=-1)
    np.testing.assert_allclose(bx * e5[:, 0] + by * e5[:, 1] + bz * e5[:, 2], c6, atol=1e-14)


@pytest.mark.parametrize("geom", GEOMS)
def test_seed_sign_rules_eqs_14_15(geom: PumaGeometry) -> None:
    q = rand_q(4, 20000)
    T = fk(geom, q)
    a, b = T[:, :3, 2], T[:, :3, 0]
    v = seed_angles(geom, q)
    s1, c1, s4, c4, s5, c5, s6 = (v[k] for k in ("s1", "c1", "s4", "c4", "s5", "c5", "s6"))
    s23, c23 = v["s23"], v["c23"]
    k3 = sign(q[:, 4])
    k4 = a[:, 2] - s23 * c5
    generic = (np.abs(s4) > 1e-9) & (np.abs(s5) > 1e-9) & (np.abs(c23) > 1e-9)
    # eq. 14 with q2 + q3 taken modulo 2 pi, as the figures of the seed (|q2 + q3| <= pi) assume.
    k5 = PI / 2 - np.abs(wrap(v["q23"]))
    assert np.all((sign(k3 * k4 * k5) == sign(s4))[generic])
    # Literal q2 + q3: the rule holds for |q2 + q3| < 3 pi / 2 and fails beyond (c23 > 0 there).
    k5_raw = PI / 2 - np.abs(v["q23"])
    inner = generic & (np.abs(v["q23"]) < 1.5 * PI - 1e-9)
    outer = generic & (np.abs(v["q23"]) > 1.5 * PI + 1e-9)
    assert np.all((sign(k3 * k4 * k5_raw) == sign(s4))[inner])
    assert outer.sum() > 100 and np.all((sign(k3 * k4 * k5_raw) != sign(s4))[outer])
    # eq. 15: k6 = gamma . a' with gamma = e5 x b' as written out in the seed.
    bx, by, bz = b.T
    gx = bz * (s1 * s4 - c1 * s23 * c4) - by * (c23 * c4)
    gy = -bz * (c1 * s4 + s1 * s23 * c4) + bx * (c23 * c4)
    gz = by * (c1 * s4 + s1 * s23 * c4) - bx * (s1 * s4 - c1 * s23 * c4)
    k6 = gx * a[:, 0] + gy * a[:, 1] + gz * a[:, 2]
    np.testing.assert_allclose(k6, s6, atol=1e-14)
    ok = np.abs(s6) > 1e-9
    assert np.all((sign(k6) == sign(s6))[ok])


# ----------------------------------------------------------------------------------------------
# inverse kinematics against the seed's equations written out literally


def literal_position_ik(geom: PumaGeometry, T: np.ndarray, k1: int, k2: int) -> np.ndarray:
    """Eqs. 2-9 (typo fixes of SEED-NOTES) and eqs. 20-21, scalar formulas; k1 in {0, 1}."""
    L1, L2, L3, L4 = geom.L1, geom.L2, geom.L3, geom.L4
    Rx = T[:, 0, 3] - T[:, 0, 2] * L4
    Ry = T[:, 1, 3] - T[:, 1, 2] * L4
    Rz = T[:, 2, 3] - T[:, 2, 2] * L4
    at = np.arctan2(Rx, Ry)
    # eq. 2 with the seed's choice k1 = +1 (atan2 >= 0) or -1: q1 stays in [-pi, pi] unwrapped.
    k1_seed = 0 if k1 == 0 else np.where(at >= 0, 1.0, -1.0)
    q1 = -at + PI * k1_seed
    d = np.sqrt(Rx**2 + Ry**2 + (Rz - L1) ** 2)
    c3 = (d**2 - L2**2 - L3**2) / (2 * L2 * L3)  # eq. 4
    s3 = k2 * np.sqrt(1 - c3**2)  # eq. 5
    q30 = np.arctan2(s3, c3)  # eq. 3
    alpha1 = np.arctan2(Rz - L1, np.sqrt(Rx**2 + Ry**2))  # eq. 7
    alpha = alpha1 if k1 == 0 else PI - alpha1  # eq. 8
    beta = np.arctan2(L3 * s3, L2 + L3 * c3)  # eq. 9
    q2 = alpha - beta  # eq. 6
    q3 = q30 - geom.theta  # eq. 21
    return np.stack((q1, q2, q3), axis=-1)


@pytest.mark.parametrize("geom", GEOMS)
def test_position_ik_matches_literal_seed_equations(geom: PumaGeometry) -> None:
    q, T, S = rand_ik(geom, 5, 3000)
    # Away from the reach boundary, where the literal sqrt(1 - c3^2) loses digits.
    L2, L3 = geom.L2, geom.L3
    s30 = np.abs(np.sin(q[:, 2] + geom.theta))
    ok = s30 > 1e-3
    worst = 0.0
    for k1 in (0, 1):
        # eq. 2 returns q1 in [-pi, pi] without wrapping.
        for k2 in (1, -1):
            ref = literal_position_ik(geom, T, k1, k2)
            assert np.all(np.abs(ref[:, 0]) <= PI + 1e-15)
            for k3neg in (0, 1):
                row = S[:, 4 * k1 + 2 * (k2 < 0) + k3neg, :3]
                err = np.abs(wrap(row - ref))[ok]
                worst = max(worst, float(err.max()))
    assert worst < 1e-9, worst
    assert L2 > 0 and L3 > 0


def literal_orientation_ik(T: np.ndarray, q123: np.ndarray, k3: int) -> np.ndarray:
    """Eqs. 13-15 literally: arccos with the sign rules (k5 with q2 + q3 modulo 2 pi)."""
    ax, ay, az = T[:, 0, 2], T[:, 1, 2], T[:, 2, 2]
    bx, by, bz = T[:, 0, 0], T[:, 1, 0], T[:, 2, 0]
    s1, c1 = np.sin(q123[:, 0]), np.cos(q123[:, 0])
    q23 = q123[:, 1] + q123[:, 2]
    s23, c23 = np.sin(q23), np.cos(q23)
    q5 = k3 * np.arccos(np.clip(-ax * s1 * c23 + ay * c1 * c23 + az * s23, -1, 1))  # eq. 13
    s5, c5 = np.sin(q5), np.cos(q5)
    k4 = az - s23 * c5
    k5 = PI / 2 - np.abs(wrap(q23))
    q4 = sign(k3 * k4 * k5) * np.arccos(np.clip((-ax * c1 - ay * s1) / s5, -1, 1))  # eq. 14
    s4, c4 = np.sin(q4), np.cos(q4)
    gx = bz * (s1 * s4 - c1 * s23 * c4) - by * (c23 * c4)
    gy = -bz * (c1 * s4 + s1 * s23 * c4) + bx * (c23 * c4)
    gz = by * (c1 * s4 + s1 * s23 * c4) - bx * (s1 * s4 - c1 * s23 * c4)
    k6 = gx * ax + gy * ay + gz * az
    arg6 = bx * (s1 * s23 * c4 + c1 * s4) + by * (-c1 * s23 * c4 + s1 * s4) + bz * (c23 * c4)
    q6 = sign(k6) * np.arccos(np.clip(arg6, -1, 1))  # eq. 15
    return np.stack((q4, q5, q6), axis=-1)


@pytest.mark.parametrize("geom", GEOMS)
def test_orientation_ik_matches_literal_seed_equations(geom: PumaGeometry) -> None:
    q, T, S = rand_ik(geom, 6, 3000)
    worst = 0.0
    for branch in range(N_BRANCHES):
        k3 = -1 if branch & 1 else 1
        row = S[:, branch]
        ref = literal_orientation_ik(T, row[:, :3], k3)
        # arccos loses digits near +-1 and the sign rules flip at 0: compare away from those.
        ok = (
            (np.abs(np.sin(row[:, 3])) > 1e-3)
            & (np.abs(np.sin(row[:, 4])) > 1e-3)
            & (np.abs(np.sin(row[:, 5])) > 1e-3)
            & (np.abs(np.cos(row[:, 1] + row[:, 2])) > 1e-3)
        )
        assert ok.sum() > 2000
        err = np.abs(wrap(row[:, 3:] - ref))[ok]
        worst = max(worst, float(err.max()))
    assert worst < 1e-7, worst


# ----------------------------------------------------------------------------------------------
# round trip


@pytest.mark.parametrize("geom", GEOMS)
def test_ik_fk_round_trip(geom: PumaGeometry) -> None:
    n = 10_000
    q, T, S = rand_ik(geom, 7, n)
    assert S.shape == (n, N_BRANCHES, 6)
    assert np.all(np.isfinite(S))  # every pose made by fk is in reach
    assert np.all((S > -PI) & (S <= PI))
    dp, dr = pose_errors(fk(geom, S), T[:, None])
    b = branch_of(geom, q)
    assert b.shape == (n,) and b.dtype.kind == "i"
    assert set(np.unique(b)) == set(range(N_BRANCHES))
    dq = np.abs(wrap(S[np.arange(n), b] - q))
    print(
        f"\n{geom}: max position error {dp.max():.3g} m, max rotation error {dr.max():.3g} rad, "
        f"max |q - ik(fk(q))[branch_of(q)]| {dq.max():.3g} rad"
    )
    assert dp.max() < 1e-9
    assert dr.max() < 1e-9
    assert dq.max() < 1e-9


@pytest.mark.parametrize("geom", GEOMS)
def test_ik_rows_are_distinct_and_labelled(geom: PumaGeometry) -> None:
    """Each row lies in its own branch (branch_of(row i) == i) and the eight rows differ."""
    q, _, S = rand_ik(geom, 8, 2000)
    labels = branch_of(geom, S)
    v = seed_angles(geom, S)
    generic = (np.abs(np.sin(S[..., 2] + geom.theta)) > 1e-9) & (np.abs(v["s5"]) > 1e-9)
    idx = np.broadcast_to(np.arange(N_BRANCHES), labels.shape)
    assert np.all((labels == idx)[generic])
    gaps = np.abs(wrap(S[:, :, None, :] - S[:, None, :, :])).max(axis=-1)
    off_diag = ~np.eye(N_BRANCHES, dtype=bool)
    assert np.all(gaps[:, off_diag] > 1e-6)


# ----------------------------------------------------------------------------------------------
# singular sets, reach and batching


@pytest.mark.parametrize("geom", GEOMS)
def test_wrist_on_z_axis_is_finite(geom: PumaGeometry) -> None:
    rng = np.random.default_rng(9)
    n = 200
    R = rand_rot(rng, n)
    z = geom.L1 + rng.uniform(-0.8, 0.8, n) * (geom.L2 + geom.L3)
    z[:3] = geom.L1 + np.array([0.3, -0.3, 0.9]) * (geom.L2 + geom.L3)
    Rw = np.zeros((n, 3))
    Rw[:, 2] = z
    # Sub-picometre offsets from the axis: atan2 would return an arbitrary q1 there.
    Rw[n // 2 :, :2] = 1e-14 * rng.standard_normal((n - n // 2, 2))
    T = np.zeros((n, 4, 4))
    T[:, :3, :3] = R
    T[:, :3, 3] = Rw + geom.L4 * R[:, :, 2]
    T[:, 3, 3] = 1.0
    # a' = +x' and r'_y = -0.0 make R'_y = -0.0, where atan2(0, -0) = pi.
    T[0, :3, :3] = [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
    T[0, :3, 3] = [geom.L4, -0.0, z[0]]
    assert math.copysign(1.0, wrist_point(geom, T)[0, 1]) < 0
    S = ik(geom, T)
    reach = np.abs(z - geom.L1) >= abs(geom.L2 - geom.L3)
    assert np.all(np.isfinite(S[reach])) and np.all(np.isnan(S[~reach]))
    dp, dr = pose_errors(fk(geom, S[reach]), T[reach][:, None])
    assert dp.max() < 1e-9 and dr.max() < 1e-9
    # Fallback: wrist exactly on the axis gives q1 = 0 (k1 = 0) and pi (k1 = 1).
    exact = reach & (np.hypot(wrist_point(geom, T)[:, 0], wrist_point(geom, T)[:, 1]) <= 1e-12)
    assert exact.sum() > 0
    np.testing.assert_array_equal(S[exact][:, :4, 0], 0.0)
    np.testing.assert_allclose(S[exact][:, 4:, 0], PI, atol=0)


@pytest.mark.parametrize("geom", GEOMS)
def test_wrist_singularity_q5_zero_is_finite(geom: PumaGeometry) -> None:
    q = rand_q(10, 500)
    q[:, 4] = 0.0
    q[:250, 4] = PI  # the other alignment a' = -u3
    T = fk(geom, q)
    S = ik(geom, T)
    assert np.all(np.isfinite(S))
    dp, dr = pose_errors(fk(geom, S), T[:, None])
    assert dp.max() < 1e-9 and dr.max() < 1e-9
    # Fallback q4 = 0 wherever |s5| is tiny; q4 + q6 (or q4 - q6) carries the roll.
    s5 = np.abs(np.sin(S[..., 4]))
    assert np.all(S[..., 3][s5 <= 1e-12] == 0.0)


@pytest.mark.parametrize("geom", GEOMS)
def test_reach_boundary_and_out_of_reach(geom: PumaGeometry) -> None:
    # Stretched arm (q3 = -theta: d = L2 + L3 exactly) and, for the RV-2FB-D, folded arm.
    q = np.array([[0.3, 0.2, -geom.theta, 0.4, 0.5, 0.6], [-2.0, 1.0, -geom.theta, 0.0, 1.0, 0.0]])
    T = fk(geom, q)
    S = ik(geom, T)
    assert np.all(np.isfinite(S))
    dp, dr = pose_errors(fk(geom, S), T[:, None])
    assert dp.max() < 1e-9 and dr.max() < 1e-9
    # Push the TCP out along a' beyond the reach, and (RV-2FB-D) into the inner hole.
    rng = np.random.default_rng(11)
    n = 300
    R = rand_rot(rng, n)
    dirs = rng.standard_normal((n, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    dist = rng.uniform(0.0, 1.5, n) * (geom.L2 + geom.L3)
    Rw = np.array([0.0, 0.0, geom.L1]) + dist[:, None] * dirs
    T = np.zeros((n, 4, 4))
    T[:, :3, :3] = R
    T[:, :3, 3] = Rw + geom.L4 * R[:, :, 2]
    T[:, 3, 3] = 1.0
    S = ik(geom, T)
    inside = (dist <= geom.L2 + geom.L3) & (dist >= abs(geom.L2 - geom.L3))
    assert 0 < inside.sum() < n
    assert np.all(np.isnan(S[~inside])) and np.all(np.isfinite(S[inside]))
    dp, dr = pose_errors(fk(geom, S[inside]), T[inside][:, None])
    assert dp.max() < 1e-9 and dr.max() < 1e-9
    if geom.d23 > 0:
        assert np.any(dist < abs(geom.L2 - geom.L3))  # the hole was sampled


@pytest.mark.parametrize("geom", GEOMS)
def test_batch_shapes(geom: PumaGeometry) -> None:
    q = rand_q(12, 6).reshape(2, 3, 6)
    T = fk(geom, q)
    assert T.shape == (2, 3, 4, 4) and frames(geom, q).shape == (2, 3, 7, 4, 4)
    S = ik(geom, T)
    assert S.shape == (2, 3, 8, 6)
    np.testing.assert_array_equal(ik(geom, T[1, 2]), S[1, 2])
    np.testing.assert_array_equal(fk(geom, q[0, 1]), T[0, 1])
    assert wrist_point(geom, T).shape == (2, 3, 3)
    assert branch_of(geom, q).shape == (2, 3)
    b = branch_of(geom, q[0, 0])
    assert b.shape == () and 0 <= int(b) < 8
    np.testing.assert_allclose(wrap(ik(geom, T[0, 0])[b] - q[0, 0]), 0, atol=1e-9)
    assert ik(geom, np.zeros((0, 4, 4))).shape == (0, 8, 6)


# ----------------------------------------------------------------------------------------------
# bad input


@pytest.mark.parametrize("func", [ik, wrist_point])
def test_bad_pose_input(func) -> None:
    g = SIMULATION_ARM
    T = fk(g, np.zeros(6))
    for bad_value in (np.nan, np.inf, -np.inf):
        Tb = np.stack([T, T])
        Tb[1, 0, 3] = bad_value
        with pytest.raises(InputError, match="finite"):
            func(g, Tb)
    for shape in [(3, 4), (4,), (2, 4, 3), ()]:
        with pytest.raises(InputError, match="shape"):
            func(g, np.zeros(shape))
    skewed = T.copy()
    skewed[0, 0] += 1e-3
    with pytest.raises(PoseError, match="orthonormal"):
        func(g, skewed)
    mirrored = T.copy()
    mirrored[:3, 0] *= -1
    with pytest.raises(PoseError, match="det"):
        func(g, mirrored)
    bottom = T.copy()
    bottom[3, 0] = 0.5
    with pytest.raises(PoseError, match="bottom row"):
        func(g, bottom)
    with pytest.raises(InputError, match="T"):
        func(g, [["a"] * 4] * 4)
    with pytest.raises(InputError, match="geom"):
        func("sim", T)


@pytest.mark.parametrize("func", [fk, frames, branch_of])
def test_bad_joint_input(func) -> None:
    g = RV_2FB_D
    with pytest.raises(InputError, match="shape"):
        func(g, np.zeros(5))
    with pytest.raises(InputError, match="shape"):
        func(g, np.zeros((3, 7)))
    with pytest.raises(InputError, match="shape"):
        func(g, 0.0)
    q = np.zeros((2, 6))
    q[1, 3] = np.nan
    with pytest.raises(InputError, match="finite"):
        func(g, q)
    with pytest.raises(InputError, match="geom"):
        func(None, np.zeros(6))


def test_chain_validates_geometry() -> None:
    with pytest.raises(InputError, match="geom"):
        chain({"L1": 1.0})
    links = chain(RV_2FB_D)
    assert [axis for _, axis in links] == ["z", "x", "x", "y", "z", "y", "fixed"]
    for M, _ in links:
        assert M.shape == (4, 4)
        np.testing.assert_allclose(M[:3, :3].T @ M[:3, :3], np.eye(3), atol=0)

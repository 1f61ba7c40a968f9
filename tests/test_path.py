"""Tests of planner.path (strokes, waypoint CSV, arc-length resampling) and planner.path.patterns."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import trimesh

from planner.path import (
    SampledStroke,
    SprayPath,
    Stroke,
    make_stroke,
    read_waypoints_csv,
    resample,
    resample_path,
    write_waypoints_csv,
)
from planner.path.blends import clothoid_shape
from planner.path.patterns import (
    REACH_MAX,
    REACH_MIN,
    check_reach,
    circle,
    raster_mesh,
    raster_plane,
    rectangle,
    shell_mesh,
    shell_raster,
    wrist_distance,
)
from robots.errors import InfeasibleError, InputError

S2 = 1.0 / math.sqrt(2.0)


# --------------------------------------------------------------------------------------------------
# helpers (independent formulations used as oracles)
# --------------------------------------------------------------------------------------------------


def angle_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle between rows of unit vectors (atan2 form: exact near 0, unlike arccos)."""
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), np.einsum("ij,ij->i", a, b))


def seg_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance of points p (M,3) from the segment a-b."""
    d = b - a
    t = np.clip((p - a) @ d / (d @ d), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[:, None] * d), axis=1)


def polyline_distance(p: np.ndarray, verts: np.ndarray) -> np.ndarray:
    return np.min([seg_distance(p, verts[i], verts[i + 1]) for i in range(len(verts) - 1)], axis=0)


def moller_trumbore_first(o: np.ndarray, d: np.ndarray, tris: np.ndarray) -> float:
    """Distance along d to the first triangle hit from o (brute force over all triangles)."""
    e1, e2 = tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]
    h = np.cross(d, e2)
    a = np.einsum("ij,ij->i", e1, h)
    ok = np.abs(a) > 1e-15
    f = np.where(ok, 1.0 / np.where(ok, a, 1.0), 0.0)
    s = o - tris[:, 0]
    u = f * np.einsum("ij,ij->i", s, h)
    q = np.cross(s, e1)
    v = f * (q @ d)
    t = f * np.einsum("ij,ij->i", e2, q)
    hit = ok & (u >= -1e-12) & (v >= -1e-12) & (u + v <= 1 + 1e-12) & (t > 0)
    return float(t[hit].min()) if hit.any() else math.inf


def segments_ok(r: SampledStroke) -> None:
    """Structural invariants of a sampled stroke."""
    M = len(r.s)
    assert r.segments[0][0] == 0 and r.segments[-1][1] == M
    for (_a, b), (c, _) in zip(r.segments[:-1], r.segments[1:]):
        assert b == c
    assert np.all(np.diff(r.s) >= 0.0)
    np.testing.assert_allclose(np.linalg.norm(r.axes, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(r.tangent, axis=1), 1.0, atol=1e-12)


def fd_tangent_error(r: SampledStroke) -> float:
    """Largest |central difference of points / ds - tangent| over the interior of each segment,
    skipping samples whose neighbours straddle a curvature jump (blend ends), where the central
    difference itself is only O(kappa ds) accurate."""
    worst = 0.0
    for a, b in r.segments:
        p, s, t = r.points[a:b], r.s[a:b], r.tangent[a:b]
        k = np.linalg.norm(r.curvature_vec[a:b], axis=1)
        fd = (p[2:] - p[:-2]) / (s[2:] - s[:-2])[:, None]
        kn = np.maximum(np.maximum(k[2:], k[:-2]), k[1:-1])
        smooth = (
            (np.abs(k[2:] - k[:-2]) <= 1e-3 * np.maximum(k[1:-1], 1.0))
            & (np.abs(k[1:-1] - k[:-2]) <= 1e-3 * np.maximum(k[1:-1], 1.0))
            & (
                # a blend arc shorter than the spacing hides between two zero-curvature samples
                np.linalg.norm(t[2:] - t[:-2], axis=1) <= 1.01 * kn * (s[2:] - s[:-2]) + 1e-12
            )
        )
        err = np.linalg.norm(fd - t[1:-1], axis=1)[smooth]
        if err.size:
            worst = max(worst, float(err.max()))
    return worst


def write(tmp: Path, text: str, name: str = "w.csv") -> Path:
    f = tmp / name
    f.write_text(text)
    return f


# --------------------------------------------------------------------------------------------------
# CSV
# --------------------------------------------------------------------------------------------------


def test_csv_reader_features(tmp_path: Path) -> None:
    text = (
        "# a comment\n\n"
        "speed , NZ, x,y,z,nx,ny,stroke\n"
        "100, -2, 0, 0, -1000, 0, 0, 7\n"
        "# mid comment\n"
        "200, -2, 100, 0, -1000, 0, 0, 7\n"
        "\n"
        "50, 0, 0, 100, -1000, 0, 3, 8\n"
        "50, 0, 100, 100, -1000, 0, 3, 8\n"
        "50, 0, 200, 100, -1000, 0, 3, 8\n"
    )
    p = read_waypoints_csv(write(tmp_path, text))
    assert len(p.strokes) == 2
    a, b = p.strokes
    np.testing.assert_allclose(a.points, [[0, 0, -1], [0.1, 0, -1]])
    np.testing.assert_allclose(a.axes, [[0, 0, -1], [0, 0, -1]])
    np.testing.assert_allclose(a.speed, [0.1, 0.2])
    np.testing.assert_allclose(b.axes, np.tile([0, 1, 0], (3, 1)))
    assert a.source.endswith("w.csv:4") and b.source.endswith("w.csv:8")


def test_csv_round_trip_patterns(tmp_path: Path) -> None:
    mesh = trimesh.creation.box(extents=(0.4, 0.3, 0.1))
    mesh.apply_translation((-0.6, 0.0, -1.5))
    paths = [
        rectangle(),
        circle(speed=0.4),
        shell_raster(speed=0.3),
        raster_plane((0, 0, -1), (1, 0, 0), (0, 1, 0), 0.3, 0.2, 0.05, 0.2, overrun=0.02),
        raster_mesh(mesh, (0, 0, -1), 0.05, 0.2),
    ]
    rng = np.random.default_rng(1)
    pts = rng.normal(size=(5, 3))
    ax = rng.normal(size=(5, 3))
    fixed = make_stroke(pts, ax, x_axis=rng.normal(size=(5, 3)), speed=rng.uniform(0.1, 1, 5))
    paths.append(SprayPath((fixed, make_stroke(pts[::-1], ax[::-1])), name="mixed"))
    worst = 0.0
    for k, sp in enumerate(paths):
        f = tmp_path / f"p{k}.csv"
        write_waypoints_csv(f, sp)
        back = read_waypoints_csv(f)
        assert len(back.strokes) == len(sp.strokes)
        for s0, s1 in zip(sp.strokes, back.strokes):
            worst = max(worst, float(np.max(np.abs(s0.points - s1.points))))
            np.testing.assert_allclose(s1.points, s0.points, rtol=0, atol=1e-15)
            np.testing.assert_allclose(s1.axes, s0.axes, rtol=0, atol=1e-15)
            assert (s0.speed is None) == (s1.speed is None)
            if s0.speed is not None:
                np.testing.assert_allclose(s1.speed, s0.speed, rtol=1e-15)
            assert (s0.x_axis is None) == (s1.x_axis is None)
            if s0.x_axis is not None:
                np.testing.assert_allclose(s1.x_axis, s0.x_axis, rtol=0, atol=1e-15)
    assert worst <= 1e-15


HEAD = "x,y,z,nx,ny,nz\n"
BAD_CASES = [
    # (file text, expected line, fragment of the message)
    ("x,y,z,nx,ny\n0,0,0,0,0\n", 1, "column 'nz'"),
    (HEAD.strip() + ",colour\n0,0,0,0,0,1,red\n", 1, "unknown column 'colour'"),
    ("x,y,z,nx,ny,nz,x\n", 1, "'x' twice"),
    (HEAD + "0,0,0,0,0,1\n1,abc,0,0,0,1\n", 3, "column 'y'"),
    (HEAD + "0,0,0,0,0,1\n1,0,nan,0,0,1\n", 3, "column 'z'"),
    (HEAD + "0,0,0,0,0,1\n# c\n1,0,0,inf,0,1\n", 4, "column 'nx'"),
    (HEAD + "0,0,0,0,0,1\n1,0,0,0,0,0\n", 3, "non-zero spray axis"),
    ("x,y,z,nx,ny,nz,speed\n0,0,0,0,0,1,100\n1,0,0,0,0,1,0\n", 3, "speed > 0"),
    ("x,y,z,nx,ny,nz,speed\n0,0,0,0,0,1,-5\n1,0,0,0,0,1,100\n", 2, "speed > 0"),
    (
        "stroke,x,y,z,nx,ny,nz\n0,0,0,0,0,0,1\n0,1,0,0,0,0,1\n1,5,5,5,0,0,1\n",
        4,
        "at least 2 points",
    ),
    (
        "stroke,x,y,z,nx,ny,nz\n0,0,0,0,0,0,1\n0,1,0,0,0,0,1\n\n2,5,5,5,0,0,1\n2,5,5,5,0,0,1\n",
        5,
        "non-zero length",
    ),
    (HEAD + "0,0,0,0,0,1\n1,0,0,0,0,1,9\n", 3, "fields"),
    ("stroke,x,y,z,nx,ny,nz\n0.5,0,0,0,0,0,1\n", 2, "integer"),
    ("# only a comment\n", 1, "header"),
    (HEAD, 1, "no data"),
    ("x,y,z,nx,ny,nz,speed\n0,0,0,0,0,1,100\n1,0,0,0,0,1,\n", 3, "all given or all empty"),
]


@pytest.mark.parametrize("text,line,fragment", BAD_CASES)
def test_csv_bad_input(tmp_path: Path, text: str, line: int, fragment: str) -> None:
    f = write(tmp_path, text, "bad.csv")
    with pytest.raises(InputError) as ei:
        read_waypoints_csv(f)
    e = ei.value
    assert e.source == str(f) and e.where == line
    assert f"{f}:{line}" in str(e)
    assert fragment in str(e)


def test_csv_too_many_points_and_missing_file(tmp_path: Path) -> None:
    f = write(tmp_path, HEAD + "".join(f"{i},0,0,0,0,1\n" for i in range(5)), "big.csv")
    assert len(read_waypoints_csv(f, max_points=5).strokes[0].points) == 5
    with pytest.raises(InputError) as ei:
        read_waypoints_csv(f, max_points=4)
    assert ei.value.where == 6 and f"{f}:6" in str(ei.value) and "at most 4" in str(ei.value)
    missing = tmp_path / "nope.csv"
    with pytest.raises(InputError) as ei:
        read_waypoints_csv(missing)
    assert str(missing) in str(ei.value)
    with pytest.raises(InputError):
        read_waypoints_csv(tmp_path)  # a directory is unreadable as a file


def test_stroke_validation() -> None:
    good = np.array([[0, 0, 0], [1, 0, 0.0]])
    with pytest.raises(InputError, match="shape"):
        make_stroke(np.zeros((3, 2)), (0, 0, 1))
    with pytest.raises(InputError, match="finite"):
        make_stroke([[0, 0, 0], [np.nan, 0, 0]], (0, 0, 1))
    with pytest.raises(InputError, match="non-zero spray axis"):
        make_stroke(good, [[0, 0, 1], [0, 0, 0]])
    with pytest.raises(InputError, match="speed > 0"):
        make_stroke(good, (0, 0, 1), speed=[1.0, 0.0])
    with pytest.raises(InputError, match="parallel"):
        make_stroke(good, (0, 0, 1), x_axis=(0, 0, 2))
    with pytest.raises(InputError, match="unit spray axes"):
        Stroke(points=good, axes=np.array([[0, 0, 2.0], [0, 0, 1]]))
    with pytest.raises(InputError, match="at least 2"):
        make_stroke(good[:1], (0, 0, 1))
    with pytest.raises(InputError, match="non-zero length"):
        make_stroke(np.zeros((3, 3)), (0, 0, 1))
    s = make_stroke(good, (0, 0, 3), x_axis=(1, 0, 1))
    np.testing.assert_allclose(s.x_axis, [[1, 0, 0], [1, 0, 0]], atol=1e-15)
    with pytest.raises(ValueError):
        s.points[0, 0] = 5.0  # frozen arrays


# --------------------------------------------------------------------------------------------------
# resampling
# --------------------------------------------------------------------------------------------------


def test_circle_resample_exact() -> None:
    p = circle(speed=0.5)
    st = p.strokes[0]
    r = resample(st, 0.001)
    segments_ok(r)
    centre = np.array([-0.75, 0.0, -1.4])
    n = np.array([S2, 0.0, S2])
    rad = np.linalg.norm(r.points - centre, axis=1)
    assert np.max(np.abs(rad - 0.4)) <= 1e-9  # true circle to 1e-6 m, and far better
    assert np.max(np.abs((r.points - centre) @ n)) <= 1e-12
    assert abs(r.length - 2 * math.pi * 0.4) <= 1e-9
    # uniform spacing: angle between samples x radius (independent of the spline)
    v = r.points - centre
    ang = np.arctan2(
        np.linalg.norm(np.cross(v[:-1], v[1:]), axis=1), np.einsum("ij,ij->i", v[:-1], v[1:])
    )
    ds = np.diff(r.s)
    assert np.max(np.abs(ang * 0.4 / ds - 1.0)) <= 1e-6
    assert ds.max() <= 0.001 and np.ptp(ds) <= 1e-15
    # curvature = 1/r, pointing to the centre
    kap = np.linalg.norm(r.curvature_vec, axis=1)
    assert np.max(np.abs(kap * 0.4 - 1.0)) <= 1e-4
    cosk = np.einsum("ij,ij->i", r.curvature_vec / kap[:, None], -v / rad[:, None])
    assert cosk.min() >= 1 - 1e-8
    assert (
        fd_tangent_error(r) <= 1.05 * (2.5 * 0.001) ** 2 / 6
    )  # the central difference's own error
    # second difference = curvature vector
    dd = (r.points[2:] - 2 * r.points[1:-1] + r.points[:-2]) / ds[0] ** 2
    assert np.max(np.linalg.norm(dd - r.curvature_vec[1:-1], axis=1)) <= 1e-3
    np.testing.assert_allclose(r.speed, 0.5)
    # start and end at the seed's start point
    np.testing.assert_allclose(r.points[[0, -1]], [[-0.75, -0.4, -1.4]] * 2, atol=1e-12)


def test_rectangle_corner_rules() -> None:
    st = rectangle().strokes[0]
    corners = st.points
    # "stop": sharp corners, 4 segments, exact length, points on the edges
    r = resample(st, 0.001, default_speed=0.3, corner_rule="stop")
    segments_ok(r)
    assert len(r.segments) == 4
    assert abs(r.length - 2.0) <= 1e-12
    for k, (a, b) in enumerate(r.segments):
        np.testing.assert_allclose(r.points[a], corners[k], atol=1e-15)
        np.testing.assert_allclose(r.points[b - 1], corners[k + 1], atol=1e-15)
        np.testing.assert_allclose(np.diff(r.s[a:b]), 0.001, rtol=1e-9)
        assert np.max(seg_distance(r.points[a:b], corners[k], corners[k + 1])) <= 1e-12
    assert np.max(np.abs(r.curvature_vec)) == 0.0
    assert fd_tangent_error(r) <= 1e-9
    # "blend": one segment, G2 clothoid pairs of smallest radius R, straight elsewhere
    R = 0.01
    half = R * math.pi / 2  # L_h = R theta
    f, g = clothoid_shape(math.pi / 2)
    t = f * half
    r = resample(st, 0.001, default_speed=0.3, corner_rule="blend", blend_radius=R)
    segments_ok(r)
    assert len(r.segments) == 1
    assert abs(r.length - (2.0 - 3 * (2 * t - 2 * half))) <= 1e-9
    near = np.min(np.linalg.norm(r.points[:, None, :] - corners[None, 1:4, :], axis=2), axis=1)
    away = near > t * 1.01
    assert np.max(polyline_distance(r.points[away], corners)) <= 1e-9
    kap = np.linalg.norm(r.curvature_vec, axis=1)
    assert np.all(kap[away] == 0.0)
    assert np.max(kap) <= 1 / R * (1 + 1e-9) and np.max(kap) >= 1 / R * (1 - 0.001 / half)
    # curvature continuous: between samples it changes at most by its slope 1 / (R L_h) times ds
    assert np.max(np.abs(np.diff(kap))) <= 0.001 / (R * half) * 1.001
    # the finite-difference curvature of the samples is the curvature vector (an independent
    # oracle for the Fresnel evaluation)
    dd = (r.points[2:] - 2 * r.points[1:-1] + r.points[:-2]) / np.diff(r.s)[0] ** 2
    assert np.max(np.linalg.norm(dd - r.curvature_vec[1:-1], axis=1)) <= 1e-2 / R
    # the blend leaves the polyline by its midpoint's distance g L_h (the corner's bound); the
    # distance has a kink of slope sin(45 deg) there, so a sample within ds / 2 of it sees less
    dmax = np.max(polyline_distance(r.points, corners))
    assert g * half - S2 * 0.0005 <= dmax <= g * half * (1 + 1e-9)
    assert r.corners[0].bound == pytest.approx(g * half, rel=1e-12)
    turn = angle_between(r.tangent[:-1], r.tangent[1:])
    assert turn.max() <= 0.001 / R * 1.001  # no tangent jump: at most kappa * ds
    ds = np.diff(r.s)
    chord = np.linalg.norm(np.diff(r.points, axis=0), axis=1)
    assert np.max(np.abs(chord / ds - 1)) <= 0.001**2 / (24 * R**2) * 1.01 + 1e-12
    # the radius shrinks to fit: a 1 m blend on 0.5 m sides uses t = 0.25 m, i.e. R = 0.25 m
    r = resample(st, 0.001, default_speed=0.3, blend_radius=1.0)
    # the blend shrinks to fit: t = 0.25 m on 0.5 m sides, so L_h = t / f, R = L_h / theta
    r_fit = 0.25 / f / (math.pi / 2)
    assert r.corners[0].radius == pytest.approx(r_fit, rel=1e-12)
    assert np.max(np.linalg.norm(r.curvature_vec, axis=1)) == pytest.approx(1 / r_fit, rel=1e-3)


def random_polyline(rng: np.random.Generator, n: int) -> np.ndarray:
    steps = rng.normal(size=(n - 1, 3)) * rng.uniform(0.01, 0.2, (n - 1, 1))
    return np.vstack([np.zeros(3), np.cumsum(steps, axis=0)]) + [-0.8, 0, -1.2]


@pytest.mark.parametrize("rule", ["blend", "stop"])
def test_resample_random_invariants(rule: str) -> None:
    rng = np.random.default_rng(7)
    worst_rel: list[float] = []
    for trial in range(40):
        n = int(rng.integers(2, 12))
        pts = random_polyline(rng, n)
        ax = rng.normal(size=(n, 3))
        sp = rng.uniform(0.1, 0.8, n)
        st = make_stroke(pts, ax, speed=sp, x_axis=rng.normal(size=(n, 3)), source=f"trial {trial}")
        spacing = float(rng.uniform(0.0005, 0.005))
        radius = float(rng.uniform(0.002, 0.05))
        angle = float(rng.uniform(5, 60))
        r = resample(st, spacing, corner_rule=rule, corner_angle_deg=angle, blend_radius=radius)
        segments_ok(r)
        np.testing.assert_allclose(r.points[0], pts[0], atol=1e-12)
        np.testing.assert_allclose(r.points[-1], pts[-1], atol=1e-12)
        for a, b in r.segments:
            ds = np.diff(r.s[a:b])
            assert ds.max() <= spacing * (1 + 1e-12) and np.ptp(ds) <= 1e-12
            # arc length between samples = chord corrected by the curvature: exact on lines,
            # O(kappa' ds^3) on a C2 spline.  Only with "stop", where a segment is one run; a
            # blend arc can be shorter than the spacing and hide between two samples.
            if rule == "stop":
                k0 = np.linalg.norm(r.curvature_vec[a : b - 1], axis=1)
                k1 = np.linalg.norm(r.curvature_vec[a + 1 : b], axis=1)
                kap = 0.5 * (k0 + k1)
                chord = np.linalg.norm(np.diff(r.points[a:b], axis=0), axis=1)
                expect = np.where(
                    kap * ds > 1e-9, 2 / np.maximum(kap, 1e-300) * np.sin(kap * ds / 2), ds
                )
                # pairs on one smooth piece (not across a line-spline join or a hidden blend)
                tt = angle_between(r.tangent[a : b - 1], r.tangent[a + 1 : b])
                one = (np.abs(k0 - k1) <= 0.1 * np.maximum(k0, k1) + 1e-9) & (
                    np.abs(tt - kap * ds) <= 0.1 * kap * ds + 1e-9
                )
                rel = np.abs(chord / expect - 1.0)[one]
                assert one.mean() >= 0.9
                worst_rel.append(float(rel.max()))
            # and no sample jumps: consecutive samples at most one spacing apart
            assert np.max(np.linalg.norm(np.diff(r.points[a:b], axis=0), axis=1)) <= spacing * (
                1 + 1e-9
            )
        kmax = float(np.max(np.linalg.norm(r.curvature_vec, axis=1)))
        assert fd_tangent_error(r) <= max(1e-6, kmax * spacing)
        assert np.all(r.speed >= sp.min() - 1e-12) and np.all(r.speed <= sp.max() + 1e-12)
        np.testing.assert_allclose(np.linalg.norm(r.x_axis, axis=1), 1.0, atol=1e-12)
        assert np.max(np.abs(np.einsum("ij,ij->i", r.x_axis, r.axes))) <= 1e-12
        # input vertices: sharp (stop) corners are samples; other vertices within half a spacing
        dvert = np.min(np.linalg.norm(r.points[:, None, :] - pts[None, :, :], axis=2), axis=0)
        seg = np.diff(pts, axis=0)
        seg /= np.linalg.norm(seg, axis=1, keepdims=True)
        turn = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", seg[:-1], seg[1:]), -1, 1)))
        sharp = np.r_[False, turn > angle, False]
        if rule == "stop":
            assert len(r.segments) == 1 + int(sharp.sum())
            assert np.all(dvert[sharp] <= 1e-9)
        assert np.all(dvert[~sharp] <= 0.5 * spacing * (1 + 1e-6))
    if rule == "stop":
        assert max(worst_rel) <= 1e-6


def test_blend_is_tangent_continuous_and_hairpin_stops() -> None:
    # long straight legs, a dense arc (spline run) and sharp corners between them
    arc = np.linspace(0, math.pi / 2, 60)
    pts = np.vstack(
        [
            [[-1.2, -0.2, -1.3]],
            [[-0.9, -0.2, -1.3]],
            np.c_[-0.9 + 0.15 * np.sin(arc), -0.05 - 0.15 * np.cos(arc), np.full(60, -1.3)][1:],
            [[-0.75, 0.05, -1.3]],
            [[-0.75, 0.25, -1.1]],
            [[-1.0, 0.3, -1.1]],
        ]
    )
    st = make_stroke(
        pts, np.c_[np.linspace(-0.2, 0.2, len(pts)), np.zeros(len(pts)), -np.ones(len(pts))]
    )
    h = 0.0005
    r = resample(st, h, default_speed=0.3, blend_radius=0.02)
    segments_ok(r)
    assert len(r.segments) == 1
    k = np.linalg.norm(r.curvature_vec, axis=1)
    kmax = np.maximum(k[:-1], k[1:])
    turn = angle_between(r.tangent[:-1], r.tangent[1:])
    assert np.all(turn <= 1.01 * kmax * h + 1e-9)  # G1: the tangent turns only by the curvature
    # the 20 mm blends are the sharpest part (their curvature peaks at 1 / R, mid-blend)
    assert np.max(k) <= 50.0 * (1 + 1e-9)
    assert all(c.radius == pytest.approx(0.02) for c in r.corners if c.kind == "blend")
    # the legs stay exactly straight and the dense quarter circle stays a circle
    leg = r.s < 0.3 - 1e-9
    assert (
        np.max(np.abs(r.points[leg, 1] + 0.2)) <= 1e-12
        and np.max(np.abs(r.points[leg, 2] + 1.3)) <= 1e-12
    )
    on_arc = (r.points[:, 0] > -0.9 + 1e-9) & (r.points[:, 1] < -0.05 - 1e-9)
    rad = np.linalg.norm(r.points[on_arc, :2] - [-0.9, -0.05], axis=1)
    assert np.max(np.abs(rad - 0.15)) <= 1e-6
    # the spray axis moves continuously: per sample at most ~ the input's own rate (per metre)
    da = np.linalg.norm(np.diff(r.axes, axis=0), axis=1)
    seg_len = np.linalg.norm(np.diff(st.points, axis=0), axis=1)
    rate = np.linalg.norm(np.diff(st.axes, axis=0), axis=1) / seg_len
    assert da.max() <= 2.0 * rate.max() * h
    # a reversal cannot be blended: it becomes a stop even with rule "blend"
    hp = make_stroke([[-1.0, 0, -1.2], [-0.7, 0, -1.2], [-1.0, 0.001, -1.2]], (0, 0, -1))
    r = resample(hp, 0.001, default_speed=0.3, corner_rule="blend")
    assert len(r.segments) == 2
    np.testing.assert_allclose(r.points[r.segments[0][1] - 1], [-0.7, 0, -1.2], atol=1e-15)


def test_helix_arc_length_exact() -> None:
    # independent oracle for the spline's arc-length inversion: the helix's own arc length
    rad, pitch = 0.3, 0.05
    t = np.linspace(0, 3, 400)
    pts = np.c_[rad * np.cos(t), rad * np.sin(t), pitch * t] + [-0.8, 0, -1.2]
    r = resample(make_stroke(pts, (0, 0, -1)), 0.0005, default_speed=0.2)
    c = r.points - [-0.8, 0, -1.2]
    phi = np.unwrap(np.arctan2(c[:, 1], c[:, 0]))
    true_ds = np.diff(phi) * math.hypot(rad, pitch)
    assert np.max(np.abs(true_ds / np.diff(r.s) - 1)) <= 1e-6
    assert abs(r.length - 3 * math.hypot(rad, pitch)) <= 1e-9
    kap = rad / (rad**2 + pitch**2)
    assert np.max(np.abs(np.linalg.norm(r.curvature_vec[5:-5], axis=1) / kap - 1)) <= 1e-4


def test_smooth_run_passes_through_input_and_straight_stays_straight() -> None:
    rng = np.random.default_rng(3)
    # a smooth helix sampled at 40 points: spline run, no corners
    t = np.linspace(0, 3, 40)
    pts = np.c_[0.3 * np.cos(t), 0.3 * np.sin(t), 0.05 * t] + [-0.8, 0, -1.2]
    r = resample(make_stroke(pts, (0, 0, -1)), 0.0005, default_speed=0.2)
    assert len(r.segments) == 1
    d = np.min(np.linalg.norm(r.points[:, None, :] - pts[None, :, :], axis=2), axis=0)
    assert d.max() <= 0.0005  # every input point is within one spacing of a sample
    # the samples are on the true helix far better than the input's chord error
    rad = np.linalg.norm(r.points[:, :2] - [-0.8, 0], axis=1)
    assert np.max(np.abs(rad - 0.3)) <= 2e-6
    # collinear input points (irregular) stay exactly on the line
    u = np.sort(rng.uniform(0, 1, 9))
    line = np.array([-0.9, 0.1, -1.3]) + u[:, None] * np.array([0.3, -0.2, 0.1])
    r = resample(make_stroke(line, rng.normal(size=(9, 3))), 0.001, default_speed=0.2)
    assert np.max(seg_distance(r.points, line[0], line[-1])) <= 1e-12
    np.testing.assert_allclose(np.diff(r.s), np.diff(r.s)[0], rtol=1e-12)


def test_resample_long_stroke_and_args() -> None:
    pts = np.array([[0.0, 0, 0], [10.0, 0, 0]])
    r = resample(make_stroke(pts, (0, 0, -1)), 0.001, default_speed=0.5)
    assert len(r.s) == 10001 and r.length == pytest.approx(10.0, rel=1e-15)
    wavy = np.c_[np.linspace(0, 10, 2001), 0.05 * np.sin(np.linspace(0, 60, 2001)), np.zeros(2001)]
    r = resample(make_stroke(wavy, (0, 0, -1)), 0.001, default_speed=0.5)
    assert len(r.s) >= 10001
    st = make_stroke(pts, (0, 0, -1))
    for kw in (
        {"spacing": 0.0},
        {"spacing": float("nan")},
        {"corner_rule": "round"},
        {"blend_radius": -1.0},
        {"corner_angle_deg": 180.0},
        {"default_speed": 0.0},
    ):
        args = {"default_speed": 0.5, **kw}
        with pytest.raises(InputError):
            resample(st, **args)
    with pytest.raises(InputError, match="default_speed"):
        resample(st)
    rs = resample_path(SprayPath((st, st), name="two"), 0.01, default_speed=0.1)
    assert len(rs) == 2 and len(rs[0].s) == 1001


# --------------------------------------------------------------------------------------------------
# rasters and the shell
# --------------------------------------------------------------------------------------------------


def test_raster_plane_standoff() -> None:
    rng = np.random.default_rng(5)
    for _ in range(10):
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        u, v = q[:, 0], q[:, 1]
        n = np.cross(u, v)
        o = rng.uniform(-1, 1, 3)
        lv = float(rng.uniform(0.1, 0.5))
        pitch = float(rng.uniform(0.02, 0.1))
        off = float(rng.uniform(0.1, 0.3))
        p = raster_plane(o, u, v, 0.4, lv, pitch, off, overrun=0.03, speed=0.4)
        assert len(p.strokes) == math.floor(lv / pitch + 1e-9) + 1
        for k, st in enumerate(p.strokes):
            assert np.max(np.abs((st.points - o) @ n - off)) <= 1e-12
            np.testing.assert_allclose(st.axes, np.tile(-n, (len(st.points), 1)), atol=1e-15)
            du = (st.points[-1] - st.points[0]) @ u
            assert du == pytest.approx(0.46 if k % 2 == 0 else -0.46, abs=1e-12)
        vs = [float((st.points[0] - o) @ v) for st in p.strokes]
        np.testing.assert_allclose(np.diff(vs), pitch, rtol=1e-9)
        assert vs[0] >= -1e-12 and vs[-1] <= lv + 1e-12


def test_raster_mesh_box_and_split() -> None:
    box = trimesh.creation.box(extents=(0.4, 0.32, 0.1))  # passes at y = 0, +-0.05 .. +-0.15
    box.apply_translation((-0.7, 0.0, -1.5))
    p = raster_mesh(box, (0, 0, -1), 0.05, 0.2, step=0.01)
    top = -1.45
    for st in p.strokes:
        assert np.max(np.abs(st.points[:, 2] - (top + 0.2))) <= 1e-12
        np.testing.assert_allclose(st.axes, np.tile([0, 0, -1.0], (len(st.points), 1)), atol=1e-12)
    assert len(p.strokes) == 7
    d0 = p.strokes[0].points[-1, 0] - p.strokes[0].points[0, 0]
    d1 = p.strokes[1].points[-1, 0] - p.strokes[1].points[0, 0]
    assert d0 > 0 > d1  # zig-zag
    # two parts side by side: each pass splits into two strokes; the gap is not sprayed
    other = box.copy()
    other.apply_translation((0.6, 0.0, 0.0))
    both = trimesh.util.concatenate([box, other])
    p2 = raster_mesh(both, (0, 0, -1), 0.05, 0.2, step=0.01)
    assert len(p2.strokes) == 14
    for st in p2.strokes:
        x = st.points[:, 0]
        assert (x.max() <= -0.5 + 1e-9) or (x.min() >= -0.3 - 1e-9)
    # a part narrower than the ray step gives one-point passes, which are dropped
    thin = trimesh.creation.box(extents=(0.004, 0.3, 0.05))
    thin.apply_translation((0.0033, 0.0, -1.5))
    with pytest.raises(InfeasibleError, match="no raster pass"):
        raster_mesh(thin, (0, 0, -1), 0.05, 0.2, step=0.01)
    # every hit more oblique than the allowed incidence: nothing to spray
    with pytest.raises(InfeasibleError, match="no raster pass"):
        raster_mesh(box, (0.3, 0.0, -1.0), 0.05, 0.2, max_incidence_deg=1.0)
    with pytest.raises(InputError, match="max_incidence_deg"):
        raster_mesh(box, (0, 0, -1), 0.05, 0.2, max_incidence_deg=90.0)
    with pytest.raises(InputError, match="direction"):
        raster_mesh(box, (0, 0, 0), 0.05, 0.2)


def test_shell_mesh_and_raster_hits() -> None:
    m = shell_mesh()
    assert m.is_watertight and m.is_winding_consistent and m.volume > 0
    # size in the shell's own frame (undo the 30 deg tilt) inside seed 000 Table 1 limits
    t = math.radians(30.0)
    R = np.array([[math.cos(t), 0, math.sin(t)], [0, 1, 0], [-math.sin(t), 0, math.cos(t)]])
    ext = np.ptp(m.vertices @ R, axis=0)
    assert np.all(ext <= [0.8, 0.6, 0.8]) and np.all(ext >= [0.44, 0.30, 0.12])
    p = shell_raster()
    assert len(p.strokes) >= 5
    d = R @ np.array([0, 0, -1.0])
    tris = m.vertices[m.faces]
    rng = np.random.default_rng(11)
    for st in p.strokes:
        hits = st.points + 0.2 * st.axes  # gun is 0.2 m from the surface along the normal
        for i in rng.choice(len(hits), size=min(4, len(hits)), replace=False):
            # oracle: brute-force Moller-Trumbore along the raster direction from well outside
            o = hits[i] - 1.0 * d
            assert abs(moller_trumbore_first(o, d, tris) - 1.0) <= 1e-9
        # incidence within the shell raster's 45 deg
        assert np.min(st.axes @ d) >= math.cos(math.radians(45.0)) - 1e-12


def test_pattern_arguments_validated() -> None:
    with pytest.raises(InputError, match="perpendicular"):
        rectangle(u=(1, 0, 0), v=(1, 1, 0))
    with pytest.raises(InputError, match="center_dir"):
        circle(center_dir=(S2, 0, S2))
    with pytest.raises(InputError, match="radius"):
        circle(radius=-0.1)
    with pytest.raises(InputError, match="spacing"):
        raster_plane((0, 0, 0), (1, 0, 0), (0, 1, 0), 0.3, 0.2, 0.0, 0.2)
    with pytest.raises(InputError, match="mesh"):
        raster_mesh("not a mesh", (0, 0, -1), 0.05, 0.2)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="size"):
        shell_mesh(size=(0.5, -0.3, 0.1))


def test_bundled_patterns_within_comfortable_reach() -> None:
    worst_lo, worst_hi = math.inf, -math.inf
    for path in (rectangle(), circle(), shell_raster()):
        for rule in ("blend", "stop"):
            for r in resample_path(path, 0.001, default_speed=0.3, corner_rule=rule):
                dist = wrist_distance(r.points, r.axes)
                worst_lo, worst_hi = min(worst_lo, dist.min()), max(worst_hi, dist.max())
    assert REACH_MIN <= worst_lo and worst_hi <= REACH_MAX
    # the check itself can fail: a horizontal rectangle 300 mm lower, sprayed straight down
    with pytest.raises(InfeasibleError, match="comfortable reach"):
        rectangle(start=(-0.9, 0.25, -2.0), u=(1, 0, 0), v=(0, -1, 0), axis=(0, 0, -1))
    ok = SprayPath((make_stroke([[-0.5, 0, -1.2], [-0.4, 0, -1.2]], (0, 0, -1)),), name="ok")
    assert check_reach(ok) > 0.0


def test_polyline_distance_every_piece_path_is_the_tree_path() -> None:
    """The two ways of :func:`planner.path.deviation.polyline_distance` (every piece for a few
    pieces, the KD-tree's candidates otherwise) give the same distances, arc lengths and
    segments bit for bit, ties included (rounded vertices, points on vertices), and both the
    brute-force distance to every segment (an independent oracle, to 1e-12 m)."""
    from planner.path import deviation as dv

    rng = np.random.default_rng(17)
    for trial in range(40):
        n = int(rng.integers(2, 40))
        V = np.cumsum(rng.normal(size=(n, 3)) * rng.uniform(0.01, 1.0), axis=0)
        if trial % 3 == 0:
            V = np.round(V, 1)
        k = int(rng.integers(1, 5000))
        p = V[rng.integers(0, n, k)] + rng.normal(size=(k, 3)) * rng.uniform(0.0, 0.5)
        if trial % 4 == 0:
            p[: k // 2] = V[rng.integers(0, n, k // 2)]
        a, b, _, _ = dv._pieces(V)
        ab = b - a
        ll = np.einsum("ij,ij->i", ab, ab)
        tree = dv._candidate_pieces(p, a, b, ab, ll)
        every = dv._every_piece(p, a, ab, ll)
        for x, y in zip(tree, every):
            np.testing.assert_array_equal(x, y)
        d, _, _ = dv.polyline_distance(p, V)
        np.testing.assert_allclose(d, polyline_distance(p, V), rtol=0, atol=1e-12)

"""Corners: G2 clothoid blends (geometry oracles), corners sized to the robot, stop and split rules."""

from __future__ import annotations

import math

import numpy as np
import pytest

import robots
from planner.path import make_stroke, resample
from planner.path.blends import ClothoidPair, blend_deviation, clothoid_shape
from planner.path.deviation import polyline_distance
from planner.path.split import split_stroke
from planner.path.stroke import SprayPath
from planner.pipeline import PlanOptions, plan

Z = -1.7  # m: spraying down at z = -1.7 m (issue 12's cases)
SPEED = 0.3  # m/s
L_SHAPE = np.array([[-0.9, 0.25, Z], [-0.9, -0.25, Z], [-0.5, -0.25, Z]])
DOWN = (0.0, 0.0, -1.0)


def _pair(turn: float, half: float) -> ClothoidPair:
    """A clothoid pair from the origin along x, turning by ``turn`` (rad) towards +y."""
    d2 = np.array([math.cos(turn), math.sin(turn), 0.0])
    a = np.array([0.0, 0.0, -1.0])
    return ClothoidPair(
        p0=np.zeros(3),
        d1=np.array([1.0, 0, 0]),
        d2=d2,
        turn=turn,
        half=half,
        a0=a,
        a1=a,
        v0=SPEED,
        v1=SPEED,
        x0=None,
        x1=None,
    )


@pytest.mark.parametrize("turn_deg", [25.0, 90.0, 150.0])
def test_clothoid_pair_is_curvature_continuous(turn_deg: float) -> None:
    turn, half = math.radians(turn_deg), 0.03
    c = _pair(turn, half)
    s = np.linspace(0.0, c.length, 6001)
    h = s[1] - s[0]
    smp = c.eval(s)
    # positions are arc-length parameterised: unit chord per unit of s (to O(kappa^2 h^2))
    chord = np.linalg.norm(np.diff(smp.p, axis=0), axis=1)
    assert np.max(np.abs(chord / h - 1.0)) <= 1e-6
    # finite differences of the positions give the tangent and the curvature vector
    t_fd = (smp.p[2:] - smp.p[:-2]) / (2 * h)
    k_fd = (smp.p[2:] - 2 * smp.p[1:-1] + smp.p[:-2]) / h**2
    assert np.max(np.linalg.norm(t_fd - smp.t[1:-1], axis=1)) <= 1e-5
    kmax = turn / half
    assert np.max(np.linalg.norm(k_fd - smp.k[1:-1], axis=1)) <= 1e-3 * kmax
    # curvature continuous: 0 at both ends (the lines), linear up to turn / L_h mid-way, no jumps
    kap = np.linalg.norm(k_fd, axis=1)
    assert kap[0] <= 2 * kmax * h / half and kap[-1] <= 2 * kmax * h / half
    assert np.max(np.abs(np.diff(kap))) <= 1.01 * kmax / half * h + 1e-6
    assert np.max(kap) == pytest.approx(kmax, rel=1e-3)
    # the ends are tangent to the two lines, the end point on the second line at t from the vertex
    f, g = clothoid_shape(turn)
    vertex = np.array([f * half, 0.0, 0.0])
    np.testing.assert_allclose(smp.t[-1], c.d2, atol=1e-12)
    np.testing.assert_allclose(smp.p[-1], vertex + f * half * c.d2, atol=1e-12)
    # the largest distance from the polyline is the midpoint's g L_h (brute force, dense samples)
    poly = np.array([[0.0, 0, 0], vertex, vertex + 0.2 * c.d2])
    d, _, _ = polyline_distance(smp.p, poly)
    assert d.max() == pytest.approx(g * half, rel=1e-6)
    assert blend_deviation(half / turn, turn) == pytest.approx(g * half, rel=1e-12)


def test_per_corner_radii_and_reported_bound_agree_with_the_samples() -> None:
    st = make_stroke(L_SHAPE, DOWN, speed=SPEED)
    r = resample(st, 0.0005, blend_radius=0.01, blend_radii={0: 0.03})
    (c,) = r.corners
    assert c.radius == pytest.approx(0.03)
    d, _, _ = polyline_distance(r.points, L_SHAPE)
    # a sample within ds / 2 of the midpoint, where the distance has a kink of slope sin(45 deg)
    assert c.bound - math.sin(math.pi / 4) * 0.00025 <= d.max() <= c.bound * (1 + 1e-9)
    assert c.bound == pytest.approx(blend_deviation(0.03, math.pi / 2))


def test_split_cuts_at_sharp_corners_with_straight_gun_off_overruns() -> None:
    st = make_stroke(L_SHAPE, DOWN, speed=SPEED, source="L")
    parts = split_stroke(st, 20.0, 0.05)
    assert len(parts) == 2
    (a, (a_on, a_off)), (b, (b_on, b_off)) = parts
    assert (a_on, a_off) == pytest.approx((0.0, 0.5)) and (b_on, b_off) == pytest.approx(
        (0.05, 0.45)
    )
    # the first part runs on 50 mm beyond the corner along its own direction ...
    np.testing.assert_allclose(a.points[-1], [-0.9, -0.30, Z], atol=1e-12)
    # ... and the second starts 50 mm before the corner, coming in along its direction
    np.testing.assert_allclose(b.points[0], [-0.85, -0.25, Z] + np.array([-0.1, 0, 0]), atol=1e-12)
    # the overruns are straight continuations: no corner inside a part
    for part, _ in parts:
        assert resample(part, 0.001, corner_rule="stop").corners == ()
    # a stroke without sharp corners stays whole
    straight = make_stroke(L_SHAPE[:2], DOWN, speed=SPEED)
    assert split_stroke(straight, 20.0, 0.05)[0][0] is straight


@pytest.fixture(scope="module")
def s7() -> robots.Robot:
    return robots.load("suspended7")


def _tcp_on_stroke(p, robot, k: int = 0) -> tuple[np.ndarray, np.ndarray]:
    sp_ = p.strokes[k]
    on = (p.t >= sp_.t_start - 1e-12) & (p.t <= sp_.t_end + 1e-12)
    return robot.fk(p.q[on])[:, :3, 3], on


def test_sized_corner_holds_the_speed_within_its_tolerance(s7) -> None:
    path = SprayPath((make_stroke(L_SHAPE, DOWN, speed=SPEED, source="L"),))
    opts = PlanOptions(redundancy=_method("fixed"), corner_tolerance=0.02)
    p = plan(path, s7, opts)
    rep = p.report
    assert rep["feasible"], rep["failure"]
    (corner,) = rep["strokes"][0]["corners"]
    assert corner["sizing"] == "enlarged" and corner["blend_radius_mm"] > 10.0
    # the TCP's deviation near the corner, recomputed from the written joints, is the reported
    # one and lies within the corner tolerance plus the path tolerance
    tcp, _ = _tcp_on_stroke(p, s7)
    d, s, _ = polyline_distance(tcp, L_SHAPE)
    c = p.strokes[0].sampled.corners[0]
    near = np.abs(s - c.s) <= c.tangent + 1e-9
    assert corner["deviation_mm"] == pytest.approx(d[near].max() * 1000, abs=1e-9)
    assert corner["deviation_mm"] <= 20.0 + rep["tcp_tolerance_mm"]
    assert rep["max_tcp_deviation_mm"] == pytest.approx(d.max() * 1000, abs=1e-9)
    assert corner["deviation_mm"] <= corner["blend_bound_mm"] + rep["tcp_tolerance_mm"]
    assert rep["min_speed_ratio"] >= 0.95


def test_corner_at_its_tolerance_is_refused_with_what_it_needs(s7) -> None:
    path = SprayPath((make_stroke(L_SHAPE, DOWN, speed=SPEED, source="L"),))
    opts = PlanOptions(redundancy=_method("fixed"), corner_tolerance=0.002)
    rep = plan(path, s7, opts).report
    assert not rep["feasible"]
    speed = [f for f in rep["failure"] if f.get("stage") == "speed"]
    assert speed and all(f["speed_ratio"] < 0.95 for f in speed)
    assert rep["strokes"][0]["corners"][0]["sizing"] == "tolerance"
    # the blend stays within its tolerance and the message says what the corner needs
    assert rep["strokes"][0]["corners"][0]["blend_bound_mm"] <= 2.0 + 1e-9
    assert "needs a TCP" in speed[0]["reason"] and "the joints allow" in speed[0]["reason"]


def test_stop_corner_stops_and_goes_within_the_limits(s7) -> None:
    path = SprayPath((make_stroke(L_SHAPE, DOWN, speed=SPEED, source="L"),))
    p = plan(path, s7, PlanOptions(redundancy=_method("fixed"), corner_rule="stop"))
    rep = p.report
    assert rep["feasible"], rep["failure"]
    assert all(rep["limits_ok"].values())
    st = rep["strokes"][0]
    # two stop ramps at the corner (s = 500 mm), listed as stops, not slow sections
    assert len(st["stops"]) == 2 and not st["slow_sections"]
    assert st["stops"][0]["s_end_mm"] == pytest.approx(500.0)
    assert st["stops"][1]["s_start_mm"] == pytest.approx(500.0)
    assert rep["min_speed_ratio"] == pytest.approx(1.0)
    # the gun is at rest at the corner: the TCP speed from the written joints falls to ~0 there
    tcp, on = _tcp_on_stroke(p, s7)
    speed = np.linalg.norm(np.diff(tcp, axis=0), axis=1) * rep["rate_hz"]
    k = int(np.argmin(np.linalg.norm(tcp - L_SHAPE[1], axis=1)))
    assert speed[max(k - 1, 0) : k + 1].min() <= 0.01 * SPEED
    assert np.linalg.norm(tcp[k] - L_SHAPE[1]) <= 1e-4
    # the corner's deviation figure: there even where no sample falls on the rest (it used to
    # be None then), the largest of the TCP's distances from the polyline next to the corner
    (corner,) = st["corners"]
    assert corner["kind"] == "stop" and corner["deviation_mm"] is not None
    near = np.argsort(np.linalg.norm(tcp - L_SHAPE[1], axis=1))[:2]
    d, _, _ = polyline_distance(tcp[near], L_SHAPE)
    assert corner["deviation_mm"] <= st["max_tcp_deviation_mm"] + 1e-12
    assert corner["deviation_mm"] == pytest.approx(1000 * d.max(), abs=1e-6)


def test_stop_corners_of_the_table7_rectangle_all_have_a_deviation_figure(s7) -> None:
    """The 500 mm rectangle with stop corners at 300 mm/s: its three rests fall between samples
    (every corner's deviation was None); each now has one, within the path tolerance."""
    from planner.path import patterns

    p = plan(patterns.rectangle(), s7, PlanOptions(speed=0.3, corner_rule="stop"))
    corners = p.report["strokes"][0]["corners"]
    assert len(corners) == 3 and all(c["kind"] == "stop" for c in corners)
    assert all(c["deviation_mm"] is not None for c in corners)
    assert max(c["deviation_mm"] for c in corners) <= p.report["tcp_tolerance_mm"]


def test_split_turns_around_outside_and_sprays_at_speed(s7) -> None:
    path = SprayPath((make_stroke(L_SHAPE, DOWN, speed=SPEED, source="L"),))
    p = plan(path, s7, PlanOptions(redundancy=_method("fixed"), corner_rule="split"))
    rep = p.report
    assert rep["feasible"], rep["failure"]
    assert len(rep["strokes"]) == 2
    assert rep["strokes"][0]["spray_s_mm"] == pytest.approx([0.0, 500.0])
    assert rep["strokes"][1]["spray_s_mm"] == pytest.approx([50.0, 450.0])
    assert rep["min_speed_ratio"] >= 0.95


def _method(name: str):
    from planner.redundancy import RedundancyOptions

    return RedundancyOptions(method=name)


def test_stop_and_go_law_is_consistent_by_finite_differences() -> None:
    from planner.timing.rest_law import _law

    law = _law(0.4, 0.3, 0.3, (0.2, 0.3))  # rest at both ends, ramps of 0.2 s and 0.3 s
    t = np.linspace(0.0, law.duration, 200001)
    h = t[1] - t[0]
    s, sd, sdd, _ = law._parts(t)
    assert s[0] == 0.0 and s[-1] == pytest.approx(0.4, abs=1e-15)
    assert sd[0] == 0.0 and sd[-1] == pytest.approx(0.0, abs=1e-15)
    # sd = ds/dt and sdd = d(sd)/dt (central differences), continuous at the ramp ends
    assert np.max(np.abs(np.gradient(s, h)[1:-1] - sd[1:-1])) <= 1e-6
    assert np.max(np.abs(np.gradient(sd, h)[1:-1] - sdd[1:-1])) <= 1e-3
    assert np.max(np.abs(np.diff(sd))) <= 0.3 * 1.5 / 0.2 * h * 1.01  # |sdd| <= 1.5 V / T
    # the ramps are the stops: V T / 2 of path each; the cruise runs at the commanded speed
    np.testing.assert_allclose(law.stops, [[0.0, 0.03], [0.4 - 0.045, 0.4]], atol=1e-15)
    cruise = (s > 0.03 + 1e-9) & (s < 0.4 - 0.045 - 1e-9)
    np.testing.assert_allclose(sd[cruise], 0.3, rtol=1e-12)

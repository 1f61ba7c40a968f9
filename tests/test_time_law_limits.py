"""Every stroke's time law within the limits it claims, measured on the written output.

Oracles: the checker's own finite differences of trajectory.csv (``planner.check.check_file``:
1st-3rd divided differences of q, differences of qd and qdd, against the robot's limits); the
TCP speed from forward kinematics of the written joints against the slow sections a refused plan
names, and divided differences of the joint a refusal names against the limit it names.  Paths: seeded random sharp polylines on suspended7 (2-8 segments, turns of 25-170 deg,
segments of 30-400 mm, spraying down, within its reach) at 200-1000 mm/s under each corner rule,
and the one-stroke raster that broke the jerk limit 41 times over (issue 12), also with stop
corners at 600 mm/s (whose flying end the retract move could not leave from).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import robots
from planner.check import check_file
from planner.io.trajio import trajectory_text
from planner.path import SprayPath, make_stroke
from planner.pipeline import Plan, PlanOptions, plan
from robots.errors import InputError

S7 = robots.load("suspended7")
DOWN = (0.0, 0.0, -1.0)
#: Where the random polylines lie: z (m) and the radius from the robot's axis (m). assumption:
#: inside suspended7's reach spraying down (cli.py workspace --robot suspended7).
Z_RANGE = (-1.7, -1.3)
R_RANGE = (0.45, 0.95)
#: Seeds of the random polylines (one plan each, ~1-3 s). assumption: 10 in the suite; the
#: same generator ran over seeds 0-119 by hand (see the issue-12 notes).
SEEDS = range(10)


def _polyline(rng: np.random.Generator) -> np.ndarray:
    """A sharp polyline (m): 2-8 segments of 30-400 mm, turns of 25-170 deg either way, every
    point of it in the annulus R_RANGE at one height in Z_RANGE."""
    n_seg = int(rng.integers(2, 9))
    z = rng.uniform(*Z_RANGE)
    for _ in range(200):
        r0, a0 = rng.uniform(*R_RANGE), rng.uniform(-math.pi, math.pi)
        pts = [np.array([r0 * math.cos(a0), r0 * math.sin(a0), z])]
        heading = rng.uniform(-math.pi, math.pi)
        for k in range(n_seg):
            if k:
                heading += rng.uniform(math.radians(25), math.radians(170)) * rng.choice([-1, 1])
            step = rng.uniform(0.03, 0.4) * np.array([math.cos(heading), math.sin(heading), 0.0])
            seg = pts[-1] + np.linspace(0.0, 1.0, 21)[:, None] * step
            radius = np.hypot(seg[:, 0], seg[:, 1])
            if radius.min() < R_RANGE[0] or radius.max() > R_RANGE[1]:
                break
            pts.append(pts[-1] + step)
        else:
            return np.array(pts)
    raise AssertionError("no polyline inside the annulus")  # pragma: no cover


def _case(seed: int) -> tuple[np.ndarray, float, str]:
    """The polyline, speed (m/s) and corner rule of a seed (the generator of the hand sweep)."""
    rng = np.random.default_rng(seed)
    pts = _polyline(rng)
    return pts, float(rng.uniform(0.2, 1.0)), str(rng.choice(["blend", "stop", "split"]))


def _written_and_checked(p: Plan, tmp_path: Path):
    """trajectory.csv as the CLI writes it, checked by the independent checker."""
    f = tmp_path / "trajectory.csv"
    f.write_text(trajectory_text(p.t, p.q, p.qd, p.qdd, S7.name))
    return check_file(f, S7)


def _tcp_speed_along(p: Plan, stroke: dict) -> tuple[np.ndarray, np.ndarray]:
    """Speed ratio (FK of the written joints, between samples) and the arc length there (mm,
    TCP chord length from the stroke's start) over one stroke's time span."""
    t = p.t
    on = np.flatnonzero((t >= stroke["t_start_s"] - 1e-9) & (t <= stroke["t_end_s"] + 1e-9))
    tcp = S7.fk(p.q[on])[:, :3, 3]
    chord = np.linalg.norm(np.diff(tcp, axis=0), axis=1)
    s_mm = 1000.0 * np.concatenate([[0.0], np.cumsum(chord)])
    ratio = chord * p.report["rate_hz"] / (stroke["speed_mm_s"] / 1000.0)
    return ratio, 0.5 * (s_mm[1:] + s_mm[:-1])


def _assert_named_sections_are_measured(p: Plan) -> None:
    """A refusal's slow sections are where the written output is slow, as slow as it says:
    each section's lowest measured speed equals its ratio (1 % of the commanded speed: the
    speed between 250 Hz samples), and outside every section and stop the stroke runs at
    >= 98.5 % (the 99 % threshold less that)."""
    speed_failures = [f for f in p.report["failure"] if f.get("stage") == "speed"]
    for f in speed_failures:
        assert f["speed_ratio"] < p.report["min_speed_ratio_required"]
        st = p.report["strokes"][f["stroke"] - 1]
        assert f["speed_ratio"] >= st["min_speed_ratio"] - 1e-9
    for st in p.report["strokes"]:
        ratio, s_mid = _tcp_speed_along(p, st)
        slow = np.zeros(s_mid.size, bool)
        for x in st["slow_sections"] + st.get("stops", []):
            inside = (s_mid >= x["s_start_mm"]) & (s_mid <= x["s_end_mm"])
            slow |= (s_mid >= x["s_start_mm"] - 2.0) & (s_mid <= x["s_end_mm"] + 2.0)
            if "speed_ratio" in x and inside.any():
                assert ratio[inside].min() == pytest.approx(x["speed_ratio"], abs=0.01)
        if (~slow).any():
            assert ratio[~slow].min() >= 0.985


#: Divided-difference order of each limit a slow section may name.
_ORDER = {"velocity": 1, "acceleration": 2, "jerk": 3}


def _assert_named_limit_is_near(p: Plan, share: float = 0.75) -> None:
    """The joint and limit a speed failure names are what the written output nearly uses up:
    that joint's 1st / 2nd / 3rd divided difference (times k!) reaches ``share`` of its limit
    within the section (20 mm either side: the smoothing's reach; a stop-and-go cruise with the
    stop ramps either side of it, the law the limit shapes).  assumption: 75 %; a smoothed law
    keeps 10 % of the jerk limit for speed changes and lowers a little more than asked."""
    rate = p.report["rate_hz"]
    limits = {
        "velocity": S7.velocity_limit,
        "acceleration": S7.acceleration_limit,
        "jerk": S7.jerk_limit,
    }
    for f in (f for f in p.report["failure"] if f.get("stage") == "speed"):
        st = p.report["strokes"][f["stroke"] - 1]
        _, s_mid = _tcp_speed_along(p, st)
        on = np.flatnonzero((p.t >= st["t_start_s"] - 1e-9) & (p.t <= st["t_end_s"] + 1e-9))
        # the stroke's own section (a split stroke's failure is cut to its spraying part)
        (x,) = [
            x
            for x in st["slow_sections"]
            if x["s_start_mm"] <= f["s_start_mm"] + 1e-6 and x["s_end_mm"] >= f["s_end_mm"] - 1e-6
        ]
        a, b = x["s_start_mm"], x["s_end_mm"]
        for stop in st.get("stops", []):  # a stop-and-go cruise: its law's ramps are its reach
            if abs(stop["s_end_mm"] - a) <= 1e-6:
                a = stop["s_start_mm"]
            if abs(stop["s_start_mm"] - b) <= 1e-6:
                b = stop["s_end_mm"]
        near = on[:-1][(s_mid >= a - 20.0) & (s_mid <= b + 20.0)]
        k, j = _ORDER[f["limit"]], list(S7.joint_names).index(f["joint"])
        fd = np.diff(p.q[:, j], k) * rate**k  # the k-th difference ends at sample i + k
        rows = np.clip(near - k + 1, 0, fd.size - 1)
        assert np.abs(fd[rows]).max() >= share * limits[f["limit"]][j], f["reason"]


@pytest.mark.parametrize("seed", SEEDS)
def test_random_sharp_polylines_hold_the_limits_they_claim(seed: int, tmp_path: Path) -> None:
    pts, speed, rule = _case(seed)
    path = SprayPath((make_stroke(pts, DOWN, source=f"seed {seed}"),), "polyline")
    try:
        p = plan(path, S7, PlanOptions(speed=speed, corner_rule=rule))
    except InputError:  # pragma: no cover - the generator keeps inside the reach
        pytest.skip("outside the reach")
    if p.t is None:  # nothing written: nothing to measure (a move that cannot be made)
        assert not p.feasible and p.report["failure"]
        return
    checked = _written_and_checked(p, tmp_path)
    claims = p.report["limits_ok"]
    if all(claims.values()):
        assert checked.safe, (rule, speed, checked.summary())
    if not checked.safe:
        assert not p.feasible  # an output beyond a limit never exits 0
    _assert_named_sections_are_measured(p)
    _assert_named_limit_is_near(p)


#: The one-stroke raster (four 400 mm passes at 80 mm pitch, spraying down at z = -1.7 m) whose
#: time law broke q1's jerk limit 41 times over at 300 mm/s on suspended7 (issue 12).
RASTER = np.array(
    [
        [x, y, -1.7]
        for k, x in enumerate((-0.12, -0.04, 0.04, 0.12))
        for y in ((0.2, 0.6)[:: 1 - 2 * (k % 2)])
    ]
)


@pytest.mark.parametrize(
    "speed, rule", [(0.3, "blend"), (0.6, "blend"), (1.0, "split"), (0.6, "stop")]
)
def test_raster_as_one_stroke_is_refused_within_the_limits(
    speed: float, rule: str, tmp_path: Path
) -> None:
    path = SprayPath((make_stroke(RASTER, DOWN, source="raster"),), "raster")
    p = plan(path, S7, PlanOptions(speed=speed, corner_rule=rule))
    assert all(p.report["limits_ok"].values()), p.report.get("jerk_warning")
    checked = _written_and_checked(p, tmp_path)
    assert checked.safe, checked.summary()
    assert checked.peak_ratio["jerk"] <= 1.0 + 1e-6
    assert not p.feasible  # too slow at the 90 deg corners: refused for the speed alone
    assert {f.get("stage") for f in p.report["failure"]} == {"speed"}
    _assert_named_sections_are_measured(p)
    _assert_named_limit_is_near(p)

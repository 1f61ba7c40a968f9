"""The spin about the spray axis (planner.redundancy.spin): free, fixed across the stroke, or an
angle.  Oracles: forward kinematics of the planned joints (position, spray axis and TCP x), the
pinned joint's own values, and seed 002's pass, which a fixed spin leaves crawling."""

from __future__ import annotations

import math
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import robots
from benchmarks.cases import SPEED_PUMA, seed002_puma_path
from planner.path import SprayPath, make_stroke, patterns
from planner.pipeline import PlanOptions, plan
from planner.redundancy import RedundancyOptions
from planner.redundancy.spin import rotate_about_z, spin_angle, wrist_pin
from robots.errors import InputError
from robots.transforms import homogeneous

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def s7():
    return robots.load("suspended7")


def _opts(method: str = "qp", spin="free", speed: float = 0.2) -> PlanOptions:
    return PlanOptions(speed=speed, redundancy=RedundancyOptions(method=method, spin=spin))


def _line() -> SprayPath:
    """A straight 300 mm stroke spraying down in seed 000 Table 2's workspace (m)."""
    p = np.array([[-1.0, -0.15, -1.7], [-1.0, 0.15, -1.7]])
    return SprayPath([make_stroke(p, np.tile([0.0, 0.0, -1.0], (2, 1)))])


@pytest.mark.parametrize("method", ["qp", "relay", "fixed"])
def test_free_spin_keeps_the_path_and_holds_the_last_joint(s7, method):
    result = plan(patterns.rectangle(), s7, _opts(method))
    assert result.feasible
    for sp_ in result.strokes:
        q = sp_.redundancy.q
        T = s7.fk(q)
        # the joints reach the turned poses exactly, and those keep the path's point and axis
        assert np.abs(T - sp_.poses).max() < 1e-9
        assert np.abs(T[:, :3, 3] - sp_.sampled.points).max() < 1e-9
        assert np.abs(T[:, :3, 2] - sp_.sampled.axes).max() < 1e-9
        # the last joint never moves while spraying, at the centre of its range
        centre = 0.5 * (s7.lower[6] + s7.upper[6])
        assert np.abs(q[:, 6] - centre).max() < 1e-12
        assert sp_.redundancy.stats["spin"] == "free"
        lo, hi = result.report["strokes"][sp_.index]["spin_range_deg"]
        assert lo <= hi and np.isclose(hi - lo, np.degrees(np.ptp(sp_.spin)))


def test_spin_angle_recovers_a_known_turn():
    rng = np.random.default_rng(3)
    T = np.tile(np.eye(4), (50, 1, 1))
    phi = np.cumsum(rng.uniform(-0.2, 0.2, 50))
    assert np.allclose(spin_angle(rotate_about_z(T, phi), T), phi - 2 * np.pi * 0, atol=1e-12)


@pytest.mark.parametrize("spin, angle", [("fixed", math.pi / 2), (math.radians(30.0), math.pi / 6)])
def test_fixed_spin_holds_tcp_x_at_its_angle_to_the_stroke(s7, spin, angle):
    result = plan(_line(), s7, _opts("qp", spin))
    assert result.feasible
    sp_ = result.strokes[0]
    T = s7.fk(sp_.redundancy.q)
    d = np.array([0.0, 1.0, 0.0])  # the stroke's direction
    x, y = T[:, :3, 0], T[:, :3, 1]
    # TCP x lies `angle` from the direction about z: d = cos(a) x - sin(a) y in the TCP frame
    assert np.allclose(x @ d, math.cos(angle), atol=1e-9)
    assert np.allclose(y @ d, -math.sin(angle), atol=1e-9)


def test_spin_of_an_offset_tool_is_not_the_last_joint(s7):
    # a TCP off the last joint's axis: turning about the spray axis moves other joints too
    offset = replace(s7, tool=s7.tool @ homogeneous(p=np.array([0.02, 0.0, 0.0])))
    q = 0.5 * (s7.lower + s7.upper) + 0.3
    T = offset.fk(q)
    assert wrist_pin(offset, T, float(offset.redundancy_of(q))) is None
    assert wrist_pin(s7, s7.fk(q), float(s7.redundancy_of(q))) is not None
    result = plan(patterns.rectangle(), offset, _opts("fixed"))
    assert result.strokes[0].redundancy.stats["spin"] == "reference"


def test_seed002_pass_holds_its_speed_once_the_spin_is_free():
    pr = robots.load("puma-rail")
    path = seed002_puma_path()
    for method in ("relay", "qp"):
        free = plan(path, pr, _opts(method, "free", SPEED_PUMA))
        assert free.feasible, free.report["failure"]
        assert free.report["min_speed_ratio"] > 0.95
    # with the spin fixed across the stroke the wrist's last joint throttles the same pass
    fixed = plan(path, pr, _opts("qp", "fixed", SPEED_PUMA))
    assert not fixed.feasible or fixed.report["min_speed_ratio"] < 0.95


@pytest.mark.parametrize("spin", ["banana", float("nan"), float("inf"), True])
def test_bad_spin_option_is_bad_input(s7, spin):
    with pytest.raises(InputError) as err:
        plan(_line(), s7, _opts("fixed", spin))
    assert err.value.where == "spin"


@pytest.mark.parametrize(
    "line, expect",
    [('spin = "sideways"', "spin"), ("spin = 1000.0", "spin"), ("spin = nan", "spin")],
)
def test_bad_spin_job_key_exits_2_naming_it(tmp_path, line, expect):
    job = tmp_path / "job.toml"
    job.write_text(f'robot = "suspended7"\nspeed = 200.0\n{line}\n[pattern]\nkind = "rectangle"\n')
    run = subprocess.run(
        [sys.executable, str(ROOT / "cli.py"), "plan", str(job), "-o", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert run.returncode == 2
    assert f"'{expect}'" in run.stderr and len(run.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_a_stroke_the_branch_never_reaches_keeps_finite_poses():
    # puma-rail with the rail held at 0 reaches none of this line: the stroke fails, and its
    # poses stay the given ones (the pin implies no spin where there is no joint value)
    pr = robots.load("puma-rail")
    xs = np.linspace(1.6, 1.9, 20)
    p = np.c_[xs, np.full(20, 0.45), np.full(20, 0.3)]
    path = SprayPath([make_stroke(p, np.tile([0.0, 0.0, -1.0], (20, 1)))])
    opts = PlanOptions(speed=0.25, redundancy=RedundancyOptions(method="fixed"))
    try:
        result = plan(path, pr, opts)
    except InputError:  # out of reach for every rail value: refused before the redundancy stage
        pytest.skip("the line is out of reach for every rail position")
    assert not result.feasible
    st = result.strokes[0]
    assert np.isfinite(st.poses).all() and np.isfinite(st.spin).all()

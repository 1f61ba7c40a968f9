"""Benchmark suite: the ``bench --quick --cases`` result file's schema, and the metric helpers.

Oracles: analytic joint paths for the derivative and path-length metrics, a known power law for the
exponent fit, the closed-form IK for the numerical follower, and invariants of the result rows (on a
robot without redundancy every closed-form method follows the same joint path).  No timing asserts.
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

import cli
import robots
from benchmarks import cases as bench_cases
from benchmarks import suite
from planner.path import resample
from planner.path.poses import tcp_poses

SMALL_CASE = "s001-circle"  # spray6, 630 samples: the smallest case of the suite


@pytest.fixture(scope="module")
def quick_result(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    code = cli.main(["bench", "--quick", "--cases", SMALL_CASE, "--workers", "1", "-o", str(out)])
    assert code == 0
    files = sorted(out.iterdir())
    (js,) = [f for f in files if f.suffix == ".json"]
    return out, js, json.loads(js.read_text())


def test_result_file_schema(quick_result):
    out, js, data = quick_result
    assert re.fullmatch(r"\d{4}-\d{2}-\d{2}-([0-9a-f]{7}|nogit)\.json", js.name)
    for key in ("date", "commit", "settings", "cases", "rows", "ik_speed", "targets"):
        assert key in data
    assert data["settings"]["quick"] is True
    rows = data["rows"]
    assert [r["method"] for r in rows] == suite.methods(quick=True)
    assert {"fixed", "relay", "numik"} <= {r["method"] for r in rows}
    assert any(r["method"].startswith("qp-") for r in rows)
    for r in rows:
        for key in suite.ROW_KEYS:
            assert key in r, key
        assert r["case"] == SMALL_CASE and r["robot"] == "spray6"
        assert isinstance(r["method"], str)
        assert 0.0 <= r["completion"] <= 1.0
        assert r["max_indicator"] is None or r["max_indicator"] >= 0.0
        assert r["max_tcp_deviation_mm"] is None or r["max_tcp_deviation_mm"] >= 0.0
        assert r["time_per_sample_ms"] > 0.0
        assert r["time_per_sample_ms_median"] <= r["time_per_sample_ms_worst"] + 1e-12
        assert isinstance(r["jumps"], int) and isinstance(r["feasible"], bool)
    (case,) = data["cases"]
    assert case["name"] == SMALL_CASE and case["samples"] == rows[0]["samples"] > 0
    (ik,) = data["ik_speed"]
    assert ik["samples"] == case["samples"] and ik["ratio"] > 0
    assert data["scaling"] is None and data["controllers"] is None  # not asked for
    md = (out / js.name.replace(".json", ".md")).read_text()
    assert "| case | robot | method |" in md and SMALL_CASE in md
    png = out / js.name.replace(".json", "-cases.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_rows_are_consistent(quick_result):
    """spray6 has no redundancy: relay and QP are the closed form itself; DLS converges onto it."""
    rows = {r["method"]: r for r in quick_result[2]["rows"]}
    fixed = rows["fixed"]
    assert fixed["feasible"] and fixed["completion"] == 1.0 and fixed["jumps"] == 0
    for m, r in rows.items():
        if m in ("fixed", "numik"):
            continue
        for key in (
            "max_indicator",
            "mean_indicator",
            "peak_joint_speed_ratio",
            "joint_path_length_rad",
            "min_speed_ratio",
        ):
            assert r[key] == fixed[key], (m, key)
    num = rows["numik"]
    assert num["completion"] == 1.0
    assert abs(num["max_indicator"] - fixed["max_indicator"]) < 1e-6
    assert abs(num["joint_path_length_rad"] - fixed["joint_path_length_rad"]) < 1e-6
    # a closed circle at constant speed on a held branch: joints come back, speed is feasible;
    # the deviation is from the circle's own points (their chords: the true arc sags from them)
    assert fixed["min_speed_ratio"] > 0.99 and fixed["max_tcp_deviation_mm"] <= 0.01


def test_unknown_case_is_bad_input(tmp_path, capsys):
    assert cli.main(["bench", "--quick", "--cases", "no-such-case", "-o", str(tmp_path)]) == 2
    assert "no-such-case" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())


def test_joint_path_metrics_against_analytic_path():
    robot = robots.load("puma-rail")
    w, v = 2 * np.pi / 0.5, 0.25  # one period over 0.5 m of path, 0.25 m/s
    s = np.linspace(0.0, 0.5, 20001)
    amp = np.array([0.3, -0.2, 0.1, 0.4, 0.05, 0.2, 0.1])  # rad; rail m
    q = 0.1 + amp * np.sin(w * s)[:, None]
    m = suite.joint_path_metrics(robot, s, q, np.full(s.size, v))
    speed = np.abs(amp) * w * v / robot.velocity_limit
    accel = np.abs(amp) * w**2 * v**2 / robot.acceleration_limit
    assert m["peak_joint_speed_ratio"] == pytest.approx(speed.max(), rel=1e-6)
    assert m["peak_joint_accel_ratio"] == pytest.approx(accel.max(), rel=1e-5)
    assert m["peak_speed_joint"] == robot.joint_names[int(np.argmax(speed))]
    # total variation of a sin over one period is 4 amplitudes
    assert m["joint_path_length_rad"] == pytest.approx(4 * np.abs(amp[:6]).sum(), rel=1e-6)
    assert m["rail_travel_mm"] == pytest.approx(4 * 0.1 * 1000, rel=1e-6)
    assert m["peak_rail_speed_mm_s"] == pytest.approx(0.1 * w * v * 1000, rel=1e-6)
    assert m["peak_rail_accel_mm_s2"] == pytest.approx(0.1 * w**2 * v**2 * 1000, rel=1e-5)


def test_jump_counter_and_exponent_fit():
    s = np.linspace(0.0, 0.1, 101)  # 1 mm samples
    q = np.tile(np.linspace(0.0, 0.05, 101)[:, None], (1, 3))  # 0.5 rad/m: smooth
    assert suite.count_jumps(q, s) == 0
    q[60:, 1] += 0.3  # 0.3 rad in 1 mm: a branch flip
    assert suite.count_jumps(q, s) == 1
    q[30] = np.nan  # unsolved sample: its pairs are skipped, the flip still counts
    assert suite.count_jumps(q, s) == 1
    solved = ~np.isnan(q).any(axis=1)
    assert suite.first_bad(q, s, solved) == 30
    n = np.array([1e3, 1e4, 1e5])
    k, c = suite.fit_exponent(n, 2e-4 * n**1.03)
    assert k == pytest.approx(1.03, abs=1e-9) and c == pytest.approx(2e-4, rel=1e-9)


def test_numerical_follower_lands_on_the_closed_form_branch():
    robot = robots.load("spray6")
    path, speed = bench_cases.seed001_paths()["s001-circle"]
    st = resample(path.strokes[0], 0.002, default_speed=speed)
    T = tcp_poses(st.points, st.axes, st.x_axis)[:60]
    q_cf = robot.ik_all(T, None)
    b = int(np.argmin(np.isnan(q_cf).any(axis=-1).any(axis=0)))  # a branch present everywhere
    ref = q_cf[:, b]
    q, ok, dt = suite.follow_numik(robot, T, ref[0])
    assert ok.all() and dt > 0
    np.testing.assert_allclose(q, ref, atol=1e-7)


def test_cases_are_reproducible_and_reachable():
    a = bench_cases.build_case("random-rv2fb-rail", quick=True)
    b = bench_cases.build_case("random-rv2fb-rail", quick=True)
    assert len(a.path.strokes) == bench_cases.RANDOM_COUNT[1]
    for sa, sb in zip(a.path.strokes, b.path.strokes):
        np.testing.assert_array_equal(sa.points, sb.points)
    robot = robots.load("rv2fb-rail")
    assert bench_cases.reachable(robot, a.path, a.speed)
    # the seed 002 RV-2FB-D path needs the conveyor: not reachable at q7 = 0 everywhere
    rv = bench_cases.build_case("s002-rv2fb-rail")
    st = resample(rv.path.strokes[0], 0.005, default_speed=rv.speed)
    q0 = robot.ik_all(tcp_poses(st.points, st.axes, st.x_axis), 0.0)
    assert np.isnan(q0).any(axis=-1).all(axis=-1).any()
    assert bench_cases.reachable(robot, rv.path, rv.speed)


def test_warm_up_piece_is_the_start_of_the_stroke():
    """The piece each method warms up on: a prefix of the stroke's own points, past its first
    vertex, no longer than WARM_UP_LENGTH plus one segment; a short stroke whole."""
    from benchmarks import measure
    from planner.path import Stroke

    rect = bench_cases.build_case("corners-rectangle", True).path.strokes[0]
    piece = measure.warm_up_piece(rect)
    assert np.array_equal(piece.points, rect.points[:3])  # the first corner, no more
    assert np.array_equal(piece.axes, rect.axes[:3])
    for case in ("random-suspended7", "shell"):
        st = bench_cases.build_case(case, True).path.strokes[0]
        piece = measure.warm_up_piece(st)
        k = piece.points.shape[0]
        assert 3 <= k <= st.points.shape[0]
        np.testing.assert_array_equal(piece.points, st.points[:k])
        seg = np.linalg.norm(np.diff(st.points, axis=0), axis=1)
        assert seg[: k - 2].sum() < measure.WARM_UP_LENGTH or k == 3
    line = Stroke(np.array([[0.0, 0, 0], [1.0, 0, 0]]), np.array([[0.0, 0, -1]] * 2))
    assert np.array_equal(measure.warm_up_piece(line).points, line.points)

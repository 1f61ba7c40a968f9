"""Speed is a requirement: min_speed_ratio on the spraying parts, its failures, its bad inputs."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import cli
import robots
from planner.io.outputs import summary
from planner.path import make_stroke
from planner.path.stroke import SprayPath
from planner.pipeline import PlanOptions, plan, tcp_speed
from planner.redundancy import RedundancyOptions
from robots.errors import InputError

Z = -1.7  # m, spraying down (issue 12)
SPEED = 0.3  # m/s
L_SHAPE = np.array([[-0.9, 0.25, Z], [-0.9, -0.25, Z], [-0.5, -0.25, Z]])


@pytest.fixture(scope="module")
def s7() -> robots.Robot:
    return robots.load("suspended7")


@pytest.fixture(scope="module")
def l_path() -> SprayPath:
    return SprayPath((make_stroke(L_SHAPE, (0, 0, -1), speed=SPEED, source="L"),))


#: A corner held to a 2 mm blend: too tight for 300 mm/s on suspended7, so the speed dips there.
TIGHT = PlanOptions(redundancy=RedundancyOptions(method="fixed"), corner_tolerance=0.002)


@pytest.fixture(scope="module")
def slow_plan(s7, l_path):
    return plan(l_path, s7, replace(TIGHT, min_speed_ratio=0.05))


def test_reported_ratio_is_the_written_trajectorys_speed(slow_plan, s7) -> None:
    rep = slow_plan.report
    assert rep["feasible"], rep["failure"]
    sp_ = slow_plan.strokes[0]
    on = (slow_plan.t >= sp_.t_start) & (slow_plan.t <= sp_.t_end)
    measured = tcp_speed(s7, slow_plan.q[on], slow_plan.qd[on]) / SPEED
    # an independent figure: |J(q) qd| of the written samples over the commanded speed.  The TCP
    # speed is sd |dp/ds|, and the joint spline through samples 1 mm apart traces the blend of
    # radius R with |dp/ds| = 1 to O((ds / R)^2 / 6); the 4 ms samples straddle the minimum
    assert rep["min_speed_ratio"] < 0.9  # the case does dip
    radius = sp_.sampled.corners[0].radius
    param = (0.001 / radius) ** 2 / 6
    assert measured.min() == pytest.approx(rep["min_speed_ratio"], rel=2e-3)
    assert measured.min() >= rep["min_speed_ratio"] * (1 - param)
    lowest = min(x["speed_ratio"] for x in rep["strokes"][0]["slow_sections"])
    assert lowest == pytest.approx(rep["min_speed_ratio"], rel=1e-12)


def test_speed_below_the_ratio_is_infeasible_and_every_section_named(slow_plan, s7, l_path):
    p = plan(l_path, s7, TIGHT)  # the default 0.95
    rep = p.report
    assert not rep["feasible"]
    failures = [f for f in rep["failure"] if f["stage"] == "speed"]
    # the same plan as with a low requirement (the corner cannot grow): every slow section
    # below 95 % is a failure, with its place, ratio, joint and limit
    expected = [
        x for x in slow_plan.report["strokes"][0]["slow_sections"] if x["speed_ratio"] < 0.95
    ]
    assert expected
    keys = ("s_start_mm", "s_end_mm", "speed_ratio", "joint", "limit")
    assert [{k: f[k] for k in keys} for f in failures] == [
        {k: x[k] for k in keys} for x in expected
    ]
    assert all(f["stroke"] == 1 for f in failures)
    # the console lists the same sections as report.json
    text = summary(p)
    assert "INFEASIBLE" in text
    for f in failures:
        assert f["reason"] in text


def test_cli_infeasible_speed_writes_report_only(tmp_path, capsys) -> None:
    src = tmp_path / "L.csv"
    rows = "\n".join(f"{x * 1000:.1f},{y * 1000:.1f},{z * 1000:.1f},0,0,-1" for x, y, z in L_SHAPE)
    src.write_text("x,y,z,nx,ny,nz\n" + rows + "\n")
    out = tmp_path / "out"
    args = ["plan", str(src), "--robot", "suspended7", "--speed", "300", "--redundancy", "fixed"]
    code = cli.main([*args, "--corner-tolerance-mm", "2", "-o", str(out)])
    assert code == 1
    assert [p.name for p in out.iterdir()] == ["report.json"]
    rep = json.loads((out / "report.json").read_text())
    said = capsys.readouterr().out
    for f in rep["failure"]:
        assert f["reason"] in said
    assert rep["corner_tolerance_mm"] == pytest.approx(2.0)
    assert rep["min_speed_ratio_required"] == pytest.approx(0.95)


def test_cli_corner_rule_split_holds_the_speed_where_blend_cannot(tmp_path) -> None:
    """``--corner-rule split`` on a CSV (no job file): the L's corner, too sharp to blend at
    300 mm/s within 2 mm, becomes a gun-off turn-around; the report states the rule and two
    strokes, each spraying at the commanded speed, and ``--corner-rule`` overrides a job's."""
    src = tmp_path / "L.csv"
    rows = "\n".join(f"{x * 1000:.1f},{y * 1000:.1f},{z * 1000:.1f},0,0,-1" for x, y, z in L_SHAPE)
    src.write_text("x,y,z,nx,ny,nz\n" + rows + "\n")
    args = ["plan", str(src), "--robot", "suspended7", "--speed", "300", "--no-plots"]
    blend = cli.main([*args, "--corner-tolerance-mm", "2", "-o", str(tmp_path / "b")])
    split = cli.main([*args, "--corner-rule", "split", "-o", str(tmp_path / "s")])
    assert (blend, split) == (1, 0)
    rep = json.loads((tmp_path / "s" / "report.json").read_text())
    assert len(rep["strokes"]) == 2 and rep["min_speed_ratio"] >= 0.95
    job = tmp_path / "L.toml"
    job.write_text(
        f'robot = "suspended7"\nspeed = 300.0\npath = "{src.name}"\n'
        '[path_options]\ncorner_rule = "stop"\n'
    )
    from planner.io.job import read_job

    assert read_job(job).options.corner_rule == "stop"
    assert read_job(job, {"corner_rule": "split"}).options.corner_rule == "split"


@pytest.mark.parametrize(
    "flag,value",
    [
        ("--min-speed-ratio", "0"),
        ("--min-speed-ratio", "1.5"),
        ("--min-speed-ratio", "nan"),
        ("--corner-tolerance-mm", "-1"),
        # a probe's: 0 passed the flag's check and failed in the planner, naming no flag
        ("--corner-tolerance-mm", "0"),
        ("--corner-tolerance-mm", "0.0005"),
        ("--path-tolerance-mm", "0"),  # a CSV's plan named 'tolerance', not the flag
    ],
)
def test_bad_cli_values_exit_2_naming_the_option(tmp_path, capsys, flag, value) -> None:
    src = tmp_path / "L.csv"
    src.write_text("x,y,z,nx,ny,nz\n-900,250,-1700,0,0,-1\n-900,-250,-1700,0,0,-1\n")
    out = tmp_path / "o"
    code = cli.main(
        ["plan", str(src), "--robot", "suspended7", "--speed", "300", flag, value, "-o", str(out)]
    )
    err = capsys.readouterr().err.strip()
    assert code == 2 and flag in err and len(err.splitlines()) == 1
    assert not out.exists() or not any(out.iterdir())


@pytest.mark.parametrize(
    "text,key",
    [
        ("min_speed_ratio = 1.5\n", "min_speed_ratio"),
        ("min_speed_ratio = 0\n", "min_speed_ratio"),
        ("[path_options]\ncorner_tolerance = -1.0\n", "corner_tolerance"),
        ("[path_options]\ncorner_tolerance = 0.0005\n", "corner_tolerance"),
    ],
)
def test_bad_job_keys_exit_2_naming_the_key(tmp_path: Path, capsys, text: str, key: str) -> None:
    (tmp_path / "L.csv").write_text(
        "x,y,z,nx,ny,nz\n-900,250,-1700,0,0,-1\n-900,-250,-1700,0,0,-1\n"
    )
    job = tmp_path / "job.toml"
    top, _, table = text.partition("[")
    body = (
        'robot = "suspended7"\npath = "L.csv"\nspeed = 300.0\n'
        + top
        + (("[" + table) if table else "")
    )
    job.write_text(body)
    assert cli.main(["plan", str(job), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert key in err and "job.toml" in err and len(err.splitlines()) == 1


@pytest.mark.parametrize(
    "field,value",
    [("min_speed_ratio", 0.0), ("min_speed_ratio", 1.01), ("corner_tolerance", -0.001)],
)
def test_plan_options_refused(s7, l_path, field: str, value: float) -> None:
    with pytest.raises(InputError, match=field):
        plan(l_path, s7, replace(TIGHT, **{field: value}))


def test_a_piece_too_short_between_two_stops_is_named_as_such(s7) -> None:
    """A U turn of two 90 deg corners 50 mm apart at 500 mm/s with corner_rule = "stop": the gun
    ramps into the 50 mm step and straight out of it again, never reaching the speed; the failure
    names the piece between the stops (its ends are the two corners), not a bare point."""
    panel = np.loadtxt(Path(__file__).parent / "fixtures" / "u_turn.csv", delimiter=",", skiprows=2)
    path = SprayPath((make_stroke(panel[:, :3] / 1000, panel[0, 3:], speed=0.5, source="U"),))
    opts = PlanOptions(redundancy=RedundancyOptions(method="qp"), corner_rule="stop")
    res = plan(path, s7, opts)
    assert not res.report["feasible"]
    failures = [f for f in res.report["failure"] if f.get("stage") == "speed"]
    assert failures
    stops = res.report["strokes"][0]["stops"]
    corners = (600.0, 650.0)  # mm along the U: the first pass is 600 mm, the step 50 mm
    for f in failures:
        assert f["s_end_mm"] - f["s_start_mm"] < 1e-6
        assert "between two stops" in f["reason"] and "50.0 mm" in f["reason"]
        assert corners[0] < f["s_start_mm"] < corners[1]
        # the ramps out of the first corner and into the second meet at the section
        assert any(abs(x["s_end_mm"] - f["s_start_mm"]) < 1e-6 for x in stops)
        assert any(abs(x["s_start_mm"] - f["s_end_mm"]) < 1e-6 for x in stops)


def test_stop_note_only_for_a_point_between_two_ramps() -> None:
    """:func:`planner.corners.stop_note` is silent on a section with a cruise, or with a ramp on
    one side only."""
    from types import SimpleNamespace

    from planner.corners import stop_note

    sp_ = SimpleNamespace(
        stops=[{"s_start_mm": 600.0, "s_end_mm": 625.0}, {"s_start_mm": 625.0, "s_end_mm": 650.0}]
    )
    point = {"s_start_mm": 625.0, "s_end_mm": 625.0}
    assert "from 600.0 to 650.0 mm" in stop_note(sp_, point)
    assert stop_note(sp_, {"s_start_mm": 625.0, "s_end_mm": 630.0}) is None
    one_side = SimpleNamespace(stops=[{"s_start_mm": 600.0, "s_end_mm": 625.0}])
    assert stop_note(one_side, point) is None


def test_a_speed_too_low_for_the_path_is_bad_input_naming_the_speed(tmp_path, capsys) -> None:
    """0.001 mm/s over 500 mm is 5e5 s, 1.25e8 samples at 250 Hz: refused (exit 2) before any
    output, the message naming the speed's sources and the sample limit."""
    csv = tmp_path / "slow.csv"
    csv.write_text(
        "x,y,z,nx,ny,nz,speed\n"
        "-900,250,-1700,-0.707107,0,-0.707107,0.001\n"
        "-900,-250,-1700,-0.707107,0,-0.707107,0.001\n"
    )
    out = tmp_path / "out"
    code = cli.main(["plan", str(csv), "--robot", "suspended7", "-o", str(out), "--no-plots"])
    err = capsys.readouterr().err
    assert code == 2
    assert "speed column" in err and "1e+07 samples" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert not out.exists()

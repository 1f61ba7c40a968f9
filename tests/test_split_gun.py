"""Corner rule "split": the gun trigger is off on the overruns (trajectory.csv's gun column, the
coat's spans) and the independent checker takes only gun-on samples as on the path.

A probe's path: a 150 deg turn between two 120 mm legs for spray6 at 200 mm/s, planned with
--corner-rule split.  report.json said each part sprays only within ``spray_s_mm`` ("gun off
beyond"), yet the gun column was 1 over the whole stroke, overruns included (paint 50 mm past
the corner; the coat prediction sprayed there too), and ``check --path`` of the FEASIBLE plan
said UNSAFE (68 mm off the path on the turn-around between the parts).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import cli
import robots
from planner.io.coat_run import plan_spans


@pytest.fixture(scope="module")
def split_plan(tmp_path_factory) -> tuple[Path, Path]:
    d = tmp_path_factory.mktemp("split")
    src = d / "acute.csv"
    src.write_text(
        "x,y,z,nx,ny,nz\n300,-120,150,0,0,-1\n300,0,150,0,0,-1\n"
        "240,-103.92304845413264,150,0,0,-1\n"  # a 150 deg turn at (300, 0)
    )
    out = d / "out"
    argv = ["plan", str(src), "--robot", "spray6", "--speed", "200", "--corner-rule", "split"]
    assert cli.main([*argv, "--no-plots", "-o", str(out)]) == 0
    return src, out


def _rows(out: Path) -> np.ndarray:
    lines = [ln for ln in (out / "trajectory.csv").read_text().splitlines() if ln[0] != "#"]
    return np.array([[float(c) for c in ln.split(",")] for ln in lines[1:]])


def test_the_gun_is_off_on_the_overruns(split_plan) -> None:
    _, out = split_plan
    rep = json.loads((out / "report.json").read_text())
    a = _rows(out)
    t, stroke, gun = a[:, 0], a[:, -2], a[:, -1]
    p = robots.load("spray6").fk(a[:, 1:7])[:, :3, 3] * 1000.0  # mm, FK of the output
    corner = np.array([300.0, 0.0, 150.0])
    assert len(rep["strokes"]) == 2
    for k, st in enumerate(rep["strokes"], start=1):
        rows = stroke == k
        on = rows & (gun == 1)
        assert on.sum() < rows.sum()  # the overruns are gun-off
        t_on, t_off = st["gun_on_s"]
        assert t[on][0] == t_on and t[on][-1] == t_off
        a_mm, b_mm = st["spray_s_mm"]
        # every gun-on sample on the user's own leg of this part, none past the corner
        u = np.array([0.0, -1.0, 0.0]) if k == 1 else np.array([-0.5, -0.8660254037844386, 0.0])
        d = p[on] - corner
        along = d @ u  # from the corner back along the leg (stroke 1) or on along it (stroke 2)
        assert along.min() >= -1e-6 and along.max() <= (b_mm - a_mm) + 1e-6
        assert np.linalg.norm(d - along[:, None] * u, axis=1).max() < 1e-3  # on the leg
    assert not ((stroke == 0) & (gun == 1)).any()


def test_the_coat_spans_are_the_gun_on_times(split_plan) -> None:
    _, out = split_plan
    rep = json.loads((out / "report.json").read_text())
    spans, _ = plan_spans(out)
    assert spans == [tuple(st["gun_on_s"]) for st in rep["strokes"]]


def test_check_of_a_split_plan_against_its_path_is_safe(split_plan, capsys) -> None:
    src, out = split_plan
    capsys.readouterr()
    code = cli.main(["check", str(out / "trajectory.csv"), "--robot", "spray6", "--path", str(src)])
    printed = capsys.readouterr().out
    assert code == 0 and printed.startswith("SAFE"), printed


def test_check_without_a_gun_column_keeps_every_sample_on_the_path(split_plan) -> None:
    """A file without the gun column (older files, other tools): every sample between the
    first and last waypoint visit is on the path, as before, so the turn-around is flagged."""
    from planner.check import check_trajectory
    from planner.path.waypoints import read_waypoints_csv

    src, out = split_plan
    a = _rows(out)
    robot = robots.load("spray6")
    path = read_waypoints_csv(src)
    args = (a[:, 0], a[:, 1:7], a[:, 7:13], a[:, 13:19], robot)
    assert not check_trajectory(*args, path=path).safe
    assert check_trajectory(*args, path=path, gun=a[:, -1]).safe


def test_the_plots_shade_and_command_only_where_the_gun_sprays(split_plan, tmp_path) -> None:
    """speed.png (and every plot's "spraying" shading) of a split plan: the spans are the gun's
    (report ``gun_on_s``), not the strokes' with their gun-off overruns, and the commanded spray
    speed is drawn there only (NaN on the overruns)."""
    from planner.io.outputs import WRITERS
    from planner.io.trajio import OutputDir
    from planner.path.waypoints import read_waypoints_csv
    from planner.pipeline import PlanOptions, plan

    src, _ = split_plan
    opts = PlanOptions(speed=0.2, corner_rule="split")
    p = plan(read_waypoints_csv(src), robots.load("spray6"), opts)
    assert p.feasible
    with OutputDir(tmp_path / "out", force=True, inputs=[]) as out:
        job = WRITERS["speed"].job(out, p)
    t, commanded, spans = job.args[1], job.args[3], job.kwargs["spans"]
    assert spans == [tuple(e["gun_on_s"]) for e in p.report["strokes"]]
    for sp_, (t_on, t_off) in zip(p.strokes, spans):
        assert sp_.t_start < t_on < t_off < sp_.t_end  # both overruns cut off
        overrun = ((t >= sp_.t_start) & (t < t_on)) | ((t > t_off) & (t <= sp_.t_end))
        gun = (t >= t_on) & (t <= t_off)
        assert np.isnan(commanded[overrun]).all() and (commanded[gun] == sp_.speed).all()

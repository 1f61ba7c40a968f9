"""Issue 14: the clearance margin a plan is held to (job key, --clearance-margin, the rule)."""

from __future__ import annotations

from pathlib import Path

import pytest

from robots.errors import InputError


def write_job(tmp_path: Path, scene: str, name: str = "job.toml") -> Path:
    p = tmp_path / name
    p.write_text('robot = "suspended7"\nspeed = 200.0\n[pattern]\nkind = "shell"\n' + scene)
    return p


def _floor_job(tmp_path: Path, z_top_mm: float, extra: str = "") -> Path:
    job = tmp_path / "floor.toml"
    job.write_text(
        'robot = "suspended7"\nspeed = 200.0\n[pattern]\nkind = "circle"\n' + extra + "\n"
        '[[scene.box]]\nname = "floor"\nsize = [3000.0, 3000.0, 100.0]\n'
        f"position = [-750.0, 0.0, {z_top_mm - 50.0}]\n"
    )
    return job


def test_clearance_below_the_margin_is_refused_or_warned(tmp_path):
    """A floor 30 mm under the gun body's lowest stroke point: margin 60 mm refuses the plan
    (exit 1, a failure naming stroke or move) or warns (exit 0), margin 10 mm passes clean."""
    import json

    import cli
    from planner.io.job import read_job
    from planner.pipeline import plan

    far = read_job(_floor_job(tmp_path, -3000.0))
    base = plan(far.path, far.robot, far.options)
    assert base.feasible and base.report["clearance_margin_mm"] == 20.0
    z_top = -3000.0 + base.report["min_clearance_mm"] - 30.0  # 30 mm clearance at the closest
    job = _floor_job(tmp_path, z_top)
    out = tmp_path / "refuse"
    assert (
        cli.main(["plan", str(job), "--no-plots", "-o", str(out), "--clearance-margin", "60"]) == 1
    )
    rep = json.loads((out / "report.json").read_text())
    assert rep["clearance_margin_mm"] == 60.0 and rep["clearance_rule"] == "refuse"
    assert 0.0 < rep["min_clearance_mm"] < 60.0
    (entry,) = rep["failure"]
    assert "below the clearance margin 60.0 mm" in entry["reason"]
    assert ("stroke" in entry) != ("move" in entry) and entry["pair"][1] == "floor"
    warn = _floor_job(tmp_path, z_top, '[scene]\nclearance_margin = 60.0\nclearance_rule = "warn"')
    res = plan(*(lambda j: (j.path, j.robot, j.options))(read_job(warn)))
    assert res.feasible and "below the clearance margin" in res.report["clearance_warning"]
    ok = read_job(job, {"clearance_margin": 10.0})
    res = plan(ok.path, ok.robot, ok.options)
    assert res.feasible and res.report["min_clearance_mm"] > 10.0
    assert "clearance_warning" not in res.report


@pytest.mark.parametrize(
    "scene, key",
    [
        ("[scene]\nclearance_margin = -1.0\n", "scene.clearance_margin"),
        ("[scene]\nclearance_margin = 150.0\n", "scene.clearance_margin"),
        ('[scene]\nclearance_rule = "maybe"\n', "scene.clearance_rule"),
    ],
)
def test_bad_clearance_keys(tmp_path, scene, key):
    from planner.io.job import read_job

    with pytest.raises(InputError) as err:
        read_job(write_job(tmp_path, scene))
    assert key in str(err.value) and "job.toml" in str(err.value)


def test_clearance_defaults_agree():
    from planner.collision import DEFAULT_CLEARANCE_MARGIN, DEFAULT_CLEARANCE_RULE
    from planner.pipeline import PlanOptions
    from planner.redundancy import RedundancyOptions

    assert RedundancyOptions().clearance_margin == DEFAULT_CLEARANCE_MARGIN
    assert PlanOptions().clearance_rule == DEFAULT_CLEARANCE_RULE

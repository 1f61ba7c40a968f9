"""``planner.workspace`` and ``cli.py workspace``: the reachable box with one spray axis."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import numpy as np
import pytest

import cli
import robots
from planner.path import patterns, read_waypoints_csv
from planner.workspace import candidate_box, reachable, workspace
from robots.errors import InputError

S2 = np.sqrt(0.5)


@pytest.fixture(scope="module")
def suspended7():
    return robots.load("suspended7")


@pytest.fixture(scope="module")
def ws_seed_axis(suspended7):
    """suspended7 with seed 000's Table 7 spray axis (the rectangle and circle paths)."""
    return workspace(suspended7, (-S2, 0.0, -S2), step=0.1)


def test_bundled_path_points_are_reachable_and_inside_the_box(suspended7, ws_seed_axis):
    for path in (patterns.rectangle(), patterns.circle()):
        pts = np.concatenate([s.points for s in path.strokes])
        assert reachable(suspended7, pts, (-S2, 0.0, -S2)).all()
        assert ws_seed_axis.contains(pts, tol=ws_seed_axis.step).all()
    # the grid points inside seed 000 Table 2's workspace box are mostly reachable
    box = ws_seed_axis.box
    lo, hi = patterns.WORKSPACE_BOX[:, 0], patterns.WORKSPACE_BOX[:, 1]
    assert np.all(box[:, 0] <= lo + ws_seed_axis.step) and np.all(box[:, 1] >= hi - 0.3)


def test_the_examples_panel_is_reachable(suspended7):
    panel = read_waypoints_csv("examples/panel.csv")
    pts = np.concatenate([s.points for s in panel.strokes])
    ws = workspace(suspended7, (-1.0, 0.0, 0.0), step=0.2)
    assert reachable(suspended7, pts, (-1.0, 0.0, 0.0)).all()
    assert ws.contains(pts, tol=ws.step).all()


def test_far_points_are_unreachable_and_outside(suspended7, ws_seed_axis):
    far = np.array([[5.0, 0.0, 0.0], [0.0, 0.0, -4.0], [-3.0, 3.0, -1.0]])
    assert not reachable(suspended7, far, (-S2, 0.0, -S2)).any()
    assert not ws_seed_axis.contains(far).any()
    # nothing reachable lies beyond full stretch from the shoulder (+ wrist and gun)
    reach = 0.760 + 0.516 + 0.360 + 0.170
    corners = np.array(np.meshgrid(*ws_seed_axis.box)).reshape(3, -1).T
    assert np.linalg.norm(corners - [0.0, 0.0, -0.422], axis=1).min() < reach


def test_reachable_matches_the_ik(suspended7):
    """A point called reachable has an IK solution within limits at some tried arm angle."""
    rng = np.random.default_rng(3)
    box = candidate_box(suspended7, n=2000)
    pts = box[:, 0] + (box[:, 1] - box[:, 0]) * rng.random((200, 3))
    ok = reachable(suspended7, pts, (0.0, 0.0, -1.0))
    from planner.path.poses import tcp_poses

    T = tcp_poses(pts, np.tile([0.0, 0.0, -1.0], (len(pts), 1)))
    found = np.zeros(len(pts), bool)
    for spin in (0.0, np.pi):
        Rz = np.array(
            [[np.cos(spin), -np.sin(spin), 0], [np.sin(spin), np.cos(spin), 0], [0, 0, 1]]
        )
        Ts = T.copy()
        Ts[:, :3, :3] = T[:, :3, :3] @ Rz
        for psi in np.linspace(-np.pi, np.pi, 8, endpoint=False):
            q = suspended7.ik_all(Ts, psi)
            found |= (~np.isnan(q).any(axis=-1)).any(axis=-1)
    assert np.array_equal(ok, found)
    assert 0 < ok.sum() < len(pts)


def test_rail_and_six_axis_robots():
    for name, axis in (("puma-rail", (0, 0, -1)), ("spray6", (0, 0, -1))):
        r = robots.load(name)
        ws = workspace(r, axis, step=0.2)
        assert ws.n_reachable > 0
        q = 0.5 * (r.lower + r.upper)
        q[: r.arm_dof] = np.radians([10, -80, 70, -60, -85, 0])[: r.arm_dof]
        T = r.fk(q)
        if abs(T[2, 2] + 1.0) < 1e-6:  # only meaningful when the pose sprays straight down
            assert ws.contains(T[:3, 3], tol=ws.step).all()


def test_bad_axis_and_urdf_refused(suspended7):
    with pytest.raises(InputError, match="not all zero"):
        workspace(suspended7, (0.0, 0.0, 0.0))
    with pytest.raises(InputError, match="grid step"):
        workspace(suspended7, (0.0, 0.0, -1.0), step=0.0)
    # a URDF arm that is no closed-form family (3 joints) stays numerical: refused
    from tests.test_robots import URDF_ARM

    d = tempfile.mkdtemp()
    (Path(d) / "arm.urdf").write_text(URDF_ARM)
    (Path(d) / "arm.toml").write_text('kind = "urdf"\nurdf = "arm.urdf"\ntcp_frame = "tool0"\n')
    with pytest.raises(InputError, match="closed-form"):
        workspace(robots.load(Path(d) / "arm.toml"), (0.0, 0.0, -1.0))
    # spray6 written as a URDF is found to be a UR-type arm: its workspace is computed
    assert "closed form (ur)" in robots.load("examples/spray6_urdf.toml").solver


def test_cli_workspace(tmp_path, capsys):
    out = tmp_path / "ws"
    args = ["workspace", "--robot", "spray6", "--axis", "0", "0", "-1", "--step", "150"]
    assert cli.main([*args, "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "x [" in text and " mm" in text
    doc = json.loads((out / "workspace.json").read_text())
    assert doc["robot"] == "spray6" and doc["reachable_points"] > 0
    (x0, x1), _, _ = doc["box_mm"]
    assert x0 < 0 < x1
    assert (out / "workspace.png").stat().st_size > 1000
    assert cli.main([*args, "-o", str(out)]) == 2  # non-empty OUTDIR without --force
    assert cli.main([*args, "-o", str(out), "--force"]) == 0

"""The plots show the workpiece, the strokes and the controller's joint values (issues 16, 19).

Oracles: the workpiece drawn for a ``raster_mesh`` job is the STL read by trimesh itself and
moved by the job's position; a ``raster_plane``'s rectangle lies ``standoff`` behind its strokes
(plane distance) and spans them; the simplified shell keeps its area and its box; the joint
plot's curves are the robot file's ``s (q + o)`` computed here from the file's keys; the
simulated strokes' error in tracking.json is recomputed from tracking.csv by forward kinematics
on the samples trajectory.csv marks as a stroke; the legend's figures by a plain loop.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import tomllib
import trimesh

import cli
import robots
from planner.io import outputs, plots
from planner.io.job import read_job
from planner.io.plots import path3d
from planner.io.tracking import read_reference, stroke_spans
from planner.io.trajio import read_trajectory_strokes
from planner.path.patterns import shell_mesh

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


def _bbox(tri: np.ndarray) -> np.ndarray:
    v = np.asarray(tri).reshape(-1, 3)
    return np.stack([v.min(axis=0), v.max(axis=0)])


# ------------------------------------------------------------------------------ the workpiece
def test_raster_mesh_job_carries_its_mesh_as_placed():
    job = read_job(EXAMPLES / "hood_raster.toml")
    ((name, tri),) = job.options.workpiece
    assert name == "workpiece (hood.stl)"
    ref = trimesh.load(EXAMPLES / "hood.stl", force="mesh")
    pos = np.array(
        tomllib.loads((EXAMPLES / "hood_raster.toml").read_text())["pattern"]["position"]
    )
    expected = np.asarray(ref.vertices) / 1000.0 + pos / 1000.0  # mm file, rpy 0
    assert tri.shape == (len(ref.faces), 3, 3)
    np.testing.assert_allclose(_bbox(tri), _bbox(expected), atol=1e-9)
    # the strokes lie at the standoff (200 mm) from that surface: every stroke's middle point,
    # its distance to the triangles sampled on a barycentric grid (sampling over-estimates the
    # distance by under 1 mm on the hood's 20-40 mm triangles)
    w = np.array([(a, b) for a in range(21) for b in range(21 - a)], float) / 20.0
    dense = (
        tri[:, None, 0] * (1.0 - w[:, 0] - w[:, 1])[None, :, None]
        + tri[:, None, 1] * w[None, :, 0, None]
        + tri[:, None, 2] * w[None, :, 1, None]
    ).reshape(-1, 3)
    for stroke in job.path.strokes:
        mid = stroke.points[len(stroke.points) // 2]
        assert 0.198 <= np.linalg.norm(dense - mid, axis=1).min() <= 0.2015


def test_raster_plane_rectangle_lies_standoff_behind_the_strokes():
    job = read_job(EXAMPLES / "plate_job.toml")
    ((name, tri),) = job.options.workpiece
    assert "raster_plane" in name and tri.shape == (2, 3, 3)
    pts = np.concatenate([s.points for s in job.path.strokes])
    n = np.cross(tri[0, 1] - tri[0, 0], tri[0, 2] - tri[0, 0])
    n /= np.linalg.norm(n)
    np.testing.assert_allclose(np.abs((pts - tri[0, 0]) @ n), 0.150, atol=1e-9)  # standoff
    lo, hi = _bbox(tri)
    assert np.all(pts[:, :2] >= lo[:2] - 1e-9) and np.all(pts[:, :2] <= hi[:2] + 1e-9)


def test_a_waypoint_job_has_no_workpiece():
    assert read_job(EXAMPLES / "booth.toml").options.workpiece == ()


def _solids_of(job_path: Path) -> list[tuple[str, np.ndarray]]:
    job = read_job(job_path)
    return outputs._solids(SimpleNamespace(options=job.options))


def test_path3d_draws_the_workpiece_and_a_scene_copy_of_it_once(tmp_path, captured):
    solids = _solids_of(ROOT / "planner" / "examples" / "shell_scene.toml")
    names = [n for n, _ in solids]
    assert names[0] == "workpiece (bundled shell) = obstacle shell"
    assert "shell" not in names  # the scene's copy of the part is not drawn a second time
    assert {"ceiling_plenum", "back_wall", "floor", "conveyor"} <= set(names)
    job = read_job(EXAMPLES / "hood_raster.toml")
    strokes = [s.points for s in job.path.strokes]
    plots.plot_path_3d(tmp_path / "p.png", strokes, solids=list(job.options.workpiece))
    ax = captured[-1].axes[0]
    assert "workpiece (hood.stl)" in [t.get_text() for t in ax.get_legend().get_texts()]
    assert len(ax.collections) >= 1


def test_a_large_mesh_is_simplified_without_holes():
    m = shell_mesh()
    tri = np.asarray(m.vertices)[m.faces]
    out = path3d._decimated(tri, 3000)
    assert 1000 <= out.shape[0] <= 3000 < tri.shape[0]

    def area(t: np.ndarray) -> float:
        return 0.5 * float(
            np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1).sum()
        )

    # every-k-th picking would keep about 20 % of the area; clustering keeps the surface
    assert 0.9 <= area(out) / area(tri) <= 1.05
    np.testing.assert_allclose(_bbox(out), _bbox(tri), atol=0.03)  # within a grid cell
    small = tri[:100]
    assert path3d._decimated(small, 3000) is small


# ------------------------------------------------------------------------ the joint convention
def test_joints_plot_shows_the_controllers_values_and_limits(tmp_path, captured):
    robot = robots.load("kr6r700")
    keys = tomllib.loads((ROOT / "robots" / "kr6r700.toml").read_text())
    s = np.append(np.array(keys["joint_signs"], float), 1.0)  # the rail: sign 1, offset 0
    o = np.append(np.array(keys["joint_offsets"], float), 0.0)
    assert np.any(s < 0) and np.any(o != 0)
    rng = np.random.default_rng(16)
    t = np.linspace(0.0, 2.0, 50)
    q = robot.lower + (robot.upper - robot.lower) * rng.random((50, robot.dof))
    plan = SimpleNamespace(
        robot=robot,
        t=t,
        q=q,
        strokes=[SimpleNamespace(t_start=0.5, t_end=1.5)],
        report={},  # a plan's report: no split stroke, so the gun sprays over the stroke's span
        options=SimpleNamespace(redundancy=SimpleNamespace(method="qp")),
    )
    out = SimpleNamespace(path=lambda name: tmp_path / name)
    outputs.JointsPlot().write(out, plan)
    fig = captured[-1]
    assert "controller values" in fig._suptitle.get_text()
    for j, ax in enumerate(fig.axes[: robot.dof]):
        scale = 180.0 / math.pi if robot.revolute[j] else 1000.0
        want = s[j] * (q[:, j] + o[j]) * scale
        curve = ax.get_lines()[0]
        np.testing.assert_allclose(curve.get_ydata(), want, rtol=1e-12, atol=1e-9)
        limits = sorted(float(ln.get_ydata()[0]) for ln in ax.get_lines()[1:3])
        ends = sorted(s[j] * (np.array([robot.lower[j], robot.upper[j]]) + o[j]) * scale)
        np.testing.assert_allclose(limits, ends, rtol=1e-12)
        assert ax.get_ylabel().startswith(robot.joint_names[j])
        assert np.all((want >= ends[0] - 1e-9) & (want <= ends[1] + 1e-9))


# ------------------------------------------------------------------------------- the strokes
def test_time_plots_number_the_strokes(tmp_path, captured):
    t = np.linspace(0.0, 4.0, 200)
    spans = [(0.5, 1.5), (2.0, 3.0), (3.2, 3.8)]
    rng = np.random.default_rng(5)
    e = 1e-4 * rng.standard_normal((200, 3))
    plots.plot_tracking_error(tmp_path / "e.png", t, e, spans=spans, tolerance=2e-4)
    ax = captured[-1].axes[0]
    assert [x.get_text() for x in ax.texts] == ["S1", "S2", "S3"]
    on = np.zeros(200, bool)
    for a, b in spans:
        on |= (t >= a) & (t <= b)
    labels = [x.get_text() for x in ax.get_legend().get_texts()]
    for i, axis in enumerate("xyz"):
        whole = max(abs(v) for v in e[:, i]) * 1000.0
        strokes = max(abs(v) for v, k in zip(e[:, i], on) if k) * 1000.0
        assert labels[i] == f"{axis} (max |e| = {whole:.3g} mm, on strokes {strokes:.3g} mm)"
    assert "tolerance +-0.2 mm (on strokes)" in labels
    plots.plot_joint_errors(
        tmp_path / "j.png",
        t,
        1e-3 * rng.standard_normal((200, 2)),
        ["a", "b"],
        np.array([1, 0]),
        spans=spans,
    )
    fig = captured[-1]
    assert [x.get_text() for x in fig.axes[0].texts][:3] == ["S1", "S2", "S3"]
    assert fig.axes[1].texts[-1].get_text().startswith("max |e| = ")


def test_stroke_spans_of_a_stroke_column():
    t = np.arange(10) * 0.1
    col = np.array([0, 1, 1, 1, 0, 0, 2, 2, 0, 0])
    assert stroke_spans(t, col) == [
        (0.1, 0.30000000000000004),
        (0.6000000000000001, 0.7000000000000001),
    ]
    assert stroke_spans(t, None) is None and stroke_spans(t, np.zeros(10, int)) is None


@pytest.fixture(scope="module")
def panel_simulated(tmp_path_factory):
    d = tmp_path_factory.mktemp("sim")
    plan_dir, sim_dir = d / "plan", d / "sim"
    csv = str(EXAMPLES / "panel.csv")
    assert cli.main(["plan", csv, "--robot", "suspended7", "--speed", "200", "--no-plots",
                     "-o", str(plan_dir)]) == 0  # fmt: skip
    code = cli.main(["simulate", str(plan_dir / "trajectory.csv"), "--robot", "suspended7",
                     "-o", str(sim_dir)])  # fmt: skip
    assert code == 0
    return plan_dir, sim_dir


def test_simulate_judges_the_strokes_of_the_files_stroke_column(panel_simulated):
    plan_dir, sim_dir = panel_simulated
    robot = robots.load("suspended7")
    metrics = json.loads((sim_dir / "tracking.json").read_text())
    t, *_, stroke = read_trajectory_strokes(plan_dir / "trajectory.csv", robot.dof)
    # tracking.csv: t, the reference and the simulated joints (controller values)
    rows = np.loadtxt(sim_dir / "tracking.csv", delimiter=",", comments="#", skiprows=2)
    assert rows.shape[0] == t.size and np.allclose(rows[:, 0], t, atol=1e-9)
    n = robot.dof
    conv = robot.joint_convention
    ref = robot.fk(conv.to_family(rows[:, 1 : 1 + n]))[:, :3, 3]
    sim = robot.fk(conv.to_family(rows[:, 1 + n :]))[:, :3, 3]
    err_mm = np.abs(sim - ref) * 1000.0
    on = stroke > 0
    assert on.any() and not on.all()
    for k, axis in enumerate("xyz"):
        assert metrics["max_abs_error_strokes_mm"][axis] == pytest.approx(
            err_mm[on, k].max(), abs=1e-4
        )
        assert metrics["max_abs_error_mm"][axis] == pytest.approx(err_mm[:, k].max(), abs=1e-4)
    # the moves are faster than the strokes: the strokes' error is the smaller, not the same
    assert max(metrics["max_abs_error_strokes_mm"].values()) < max(
        metrics["max_abs_error_mm"].values()
    )
    assert {"tracking_error.png", "joint_errors.png"} <= {p.name for p in sim_dir.iterdir()}


def test_read_reference_converts_to_the_family_and_finds_the_strokes(panel_simulated):
    plan_dir, _ = panel_simulated
    robot = robots.load("suspended7")
    t, q, qd, qdd, spans = read_reference(plan_dir / "trajectory.csv", robot)
    rep = json.loads((plan_dir / "report.json").read_text())
    assert len(spans) == len(rep["strokes"]) == 3
    period = 1.0 / rep["rate_hz"]
    for (a, b), st in zip(spans, rep["strokes"]):
        assert st["t_start_s"] - 1e-9 <= a <= st["t_start_s"] + period
        assert st["t_end_s"] - period <= b <= st["t_end_s"] + 1e-9


@pytest.mark.parametrize("bad", ["1.5", "-1"])
def test_a_stroke_index_that_is_not_a_whole_number_is_refused(tmp_path, bad):
    from planner.io.trajio import trajectory_text
    from robots.errors import InputError

    t = np.array([0.0, 0.004, 0.008])
    z = np.zeros((3, 1))
    text = trajectory_text(t, z, z, z, "x", events=(np.array([0, 1, 1]), np.array([0, 1, 1])))
    lines = text.splitlines()
    lines[-1] = ",".join(lines[-1].split(",")[:-2] + [bad, "1"])
    (tmp_path / "t.csv").write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match="stroke"):
        read_trajectory_strokes(tmp_path / "t.csv", 1)
    lines[-1] = ",".join(lines[-1].split(",")[:-2] + ["1", "1"])  # a whole number reads
    (tmp_path / "t.csv").write_text("\n".join(lines) + "\n")
    assert list(read_trajectory_strokes(tmp_path / "t.csv", 1)[-1]) == [0, 1, 1]

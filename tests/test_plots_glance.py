"""The plots read at a glance (issue 19): strokes marked, thresholds named once per value, the
3-D path with spray axes, obstacles and failure marks, the clearance's closest pair named with its
legend off the data; the plan's writers put trajectory and report first and draw the TCP speed
batched, equal to the Jacobian's.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

import robots
from planner.io import outputs
from planner.io.plots import plot_clearance, plot_indicators, plot_path_3d, plot_redundancy
from planner.pipeline import tcp_speed
from robots.errors import InputError

M = 90


def _vlines(ax: Any) -> list[float]:
    """x of the vertical lines (axvline: two equal x values, y from 0 to 1 in axes units)."""
    out = []
    for ln in ax.get_lines():
        x = np.asarray(ln.get_xdata(), float)
        if x.size == 2 and x[0] == x[1] and ln.get_linestyle() == ":":
            out.append(float(x[0]))
    return out


def test_path_length_plots_mark_each_stroke_start(tmp_path, captured) -> None:
    s = np.linspace(0.0, 1.5, M)
    J = np.clip(np.abs(np.sin(s[:, None] * np.array([1.0, 2.0, 3.0, 4.0]))), 0.0, 1.0)
    starts = np.array([0.0, 0.5, 1.0])  # m
    plot_indicators(tmp_path / "i.png", s, J, [0.8, 0.8, 0.8, 0.7], stroke_starts=starts)
    ax = captured[-1].axes[0]
    assert _vlines(ax) == pytest.approx([500.0, 1000.0])  # mm, the strokes after the first
    assert [t.get_text() for t in ax.texts] == ["S1", "S2", "S3"]
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any(t.startswith("stroke boundary") for t in legend)
    plot_redundancy(
        tmp_path / "r.png", s, np.sin(s), "arm_angle", labels=["qp"], stroke_starts=starts
    )
    ax = captured[-1].axes[0]
    assert _vlines(ax) == pytest.approx([500.0, 1000.0])
    assert "qp" in [t.get_text() for t in ax.get_legend().get_texts()]
    # a single stroke: its number, no boundary line and no legend entry for one
    plot_indicators(tmp_path / "i1.png", s, J, 0.8, stroke_starts=[0.0])
    ax = captured[-1].axes[0]
    assert _vlines(ax) == [] and [t.get_text() for t in ax.texts] == ["S1"]


def test_stroke_starts_must_not_decrease(tmp_path) -> None:
    s = np.linspace(0.0, 1.0, M)
    with pytest.raises(InputError, match="stroke_starts"):
        plot_redundancy(tmp_path / "r.png", s, s, "rail", stroke_starts=[0.5, 0.2])


def test_indicator_thresholds_one_line_per_value_in_the_legend_below(tmp_path, captured) -> None:
    s = np.linspace(0.0, 1.0, M)
    J = np.full((M, 4), 0.5)
    plot_indicators(tmp_path / "i.png", s, J, [0.7, 0.8, 0.7, 0.9])
    fig = captured[-1]
    ax = fig.axes[0]
    th = [ln for ln in ax.get_lines() if ln.get_label().startswith("threshold")]
    assert [ln.get_label() for ln in th] == [
        "threshold 0.7 (J1, J3)",
        "threshold 0.8 (J2)",
        "threshold 0.9 (J4)",
    ]
    # a shared threshold in dark grey, one indicator's own in that indicator's colour
    curves = {ln.get_label().split()[0]: ln.get_color() for ln in ax.get_lines()[:4]}
    assert [ln.get_color() for ln in th] == ["0.2", curves["J2"], curves["J4"]]
    fig.canvas.draw()
    leg = ax.get_legend().get_window_extent()
    assert leg.y1 < ax.get_window_extent().y0  # below the axes: hides no curve


def test_path_3d_draws_axes_solids_and_failures(tmp_path, captured) -> None:
    line = np.c_[np.linspace(0.4, 1.0, 30), np.full(30, 0.2), np.full(30, -0.5)]
    axis = np.tile([0.0, 0.0, -1.0], (30, 1))
    # a panel just below the path, and a wall 50 m away (cut away: it would shrink the path)
    panel = np.array([[[0.3, 0.0, -0.7], [1.1, 0.0, -0.7], [1.1, 0.4, -0.7]]])
    wall = np.array([[[50.0, -5.0, -5.0], [50.0, 5.0, -5.0], [50.0, 5.0, 5.0]]])
    fail = (line[12], "stroke 1 at 240 mm")
    plot_path_3d(
        tmp_path / "p.png",
        [line],
        axes=[axis],
        solids=[("panel", panel), ("far wall", wall)],
        failures=[fail],
        title="t",
        base=np.array([[0.0, 0.0, 0.0], [0.0, 0.5, 0.0]]),
    )
    ax = captured[-1].axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "panel" in labels and "far wall" not in labels
    assert "robot base (rail travel)" in labels
    assert "spray axis (gun -> part)" in labels and "plan fails here" in labels
    # the box is the path's and the mount's, with the panel (0.2 m below) inside and the wall
    # far outside
    assert ax.get_xlim()[0] <= 0.0 and ax.get_xlim()[1] < 2000.0 and ax.get_zlim()[0] <= -700.0
    # the failure's cross sits at its point, in mm
    (cross,) = [c for c in ax.collections if c.get_label() == "plan fails here"]
    np.testing.assert_allclose(np.ravel(cross._offsets3d), 1000.0 * line[12], rtol=1e-12)
    assert any("stroke 1 at 240 mm" in t.get_text() for t in ax.texts)


def test_path_3d_refuses_axes_of_the_wrong_shape(tmp_path) -> None:
    line = np.zeros((5, 3))
    with pytest.raises(InputError, match="axes"):
        plot_path_3d(tmp_path / "p.png", [line], axes=[np.zeros((4, 3))])
    with pytest.raises(InputError, match="solids"):
        plot_path_3d(tmp_path / "p.png", [line], solids=[("box", np.zeros((2, 3)))])


def test_clearance_names_the_pair_marks_the_minimum_and_shades_strokes(tmp_path, captured) -> None:
    t = np.linspace(0.0, 4.0, M)
    c = 0.05 + 0.03 * np.cos(2.0 * t)
    plot_clearance(
        tmp_path / "c.png", t, c, 0.02, spans=[(0.5, 1.5)], closest_pair=["upper_arm", "wall"]
    )
    fig = captured[-1]
    ax = fig.axes[0]
    k = int(np.argmin(c))
    (mark,) = [ln for ln in ax.get_lines() if ln.get_marker() == "v"]
    assert float(mark.get_xdata()[0]) == t[k] and float(mark.get_ydata()[0]) == 1e3 * c[k]
    labels = [x.get_text() for x in ax.get_legend().get_texts()]
    assert any("(upper_arm - wall)" in x for x in labels)
    assert "stroke S1, S2, ... (spraying)" in labels and "move (no spray)" in labels
    fig.canvas.draw()
    assert ax.get_legend().get_window_extent().y1 < ax.get_window_extent().y0


@pytest.mark.parametrize("name", ["suspended7", "puma-rail"])
def test_batched_tcp_speed_equals_the_jacobian(name: str) -> None:
    robot = robots.load(name)
    rng = np.random.default_rng(3)
    lo, hi = np.maximum(robot.lower, -3.0), np.minimum(robot.upper, 3.0)
    q = lo + (hi - lo) * rng.random((40, robot.dof))
    qd = rng.standard_normal((40, robot.dof))
    np.testing.assert_allclose(
        outputs._tcp_speed(robot, q, qd), tcp_speed(robot, q, qd), rtol=1e-6, atol=1e-9
    )


def test_trajectory_and_report_are_written_first() -> None:
    names = list(outputs.WRITERS)
    files = [n for n in names if not outputs.WRITERS[n].plot]  # trajectory, ros2, report
    assert names[: len(files)] == files  # every file before the first plot
    assert files[0] == "trajectory" and "report" in files


def test_failure_points_lie_on_their_stroke() -> None:
    s = np.linspace(0.0, 0.3, 31)
    pts = np.c_[s, np.zeros(31), np.zeros(31)]
    stroke = SimpleNamespace(index=0, sampled=SimpleNamespace(s=s, points=pts))
    plan = SimpleNamespace(
        strokes=[stroke],
        report={"failure": [{"stroke": 1, "s_mm": 125.0}, {"stage": "timing"}, {"stroke": 2}]},
    )
    ((p, label),) = outputs._failure_points(plan)  # stage and unknown stroke: not placed
    np.testing.assert_allclose(p, [0.125, 0.0, 0.0])
    assert label == "stroke 1 at 125 mm"


@pytest.mark.parametrize("name", ["suspended7", "puma-rail", "spray6", "kr6r700"])
def test_tcp_speed_equals_pinocchios_jacobian_per_sample(name: str) -> None:
    """The report's batched TCP speed against |J(q)[:3] qd| with pinocchio's Jacobian of every
    sample (the per-sample reference it replaced), to 1e-12 m/s."""
    robot = robots.load(name)
    rng = np.random.default_rng(9)
    q = rng.uniform(robot.lower, robot.upper, (60, robot.dof))
    qd = rng.standard_normal((60, robot.dof))
    ref = np.array([np.linalg.norm(robot.jacobian(a)[:3] @ b) for a, b in zip(q, qd)])
    np.testing.assert_allclose(tcp_speed(robot, q, qd), ref, rtol=0, atol=1e-12)
    assert tcp_speed(robot, q[:0], qd[:0]).shape == (0,)

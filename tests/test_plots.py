"""Tests of planner.io.plots: valid PNGs written atomically, units converted, bad input rejected."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import matplotlib.figure
import matplotlib.image
import numpy as np
import pytest

from planner.io import plots
from planner.io.plots import (
    plot_clearance,
    plot_indicators,
    plot_joint_errors,
    plot_joints,
    plot_path_3d,
    plot_redundancy,
    plot_speed,
    plot_tracking_error,
)
from robots.errors import InputError

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
M = 120  # samples per series: enough for a curve, small enough to keep the tests fast


def _t() -> np.ndarray:
    return np.linspace(0.0, 4.0, M)


def _gap(a: np.ndarray, lo: int = 40, hi: int = 50) -> np.ndarray:
    """Copy of ``a`` with NaN rows lo:hi (an IK failure gap)."""
    a = np.array(a, dtype=float)
    a[lo:hi] = np.nan
    return a


def _args() -> dict[str, tuple[Callable[..., Path], dict[str, Any]]]:
    """Valid arguments (all with a NaN gap) for every public plot."""
    rng = np.random.default_rng(7)
    t = _t()
    n = 7
    rev = np.array([True] * 6 + [False])  # six revolute joints + a rail
    lower = np.r_[np.full(6, -math.pi), 0.0]
    upper = np.r_[np.full(6, math.pi), 2.0]
    q = _gap(
        np.sin(t[:, None] * np.arange(1, n + 1)) * np.r_[np.full(6, 2.5), 0.8]
        + np.r_[np.zeros(6), 1.0]
    )
    names = [f"q{i + 1}" for i in range(n)]
    spans = [(0.5, 1.5), (2.0, 3.2)]
    s = np.linspace(0.0, 1.2, M)
    J = _gap(np.clip(np.abs(np.sin(s[:, None] * np.array([1.0, 2.0, 3.0, 4.0]))), 0, 1))
    line = np.c_[np.linspace(0.4, 1.0, 30), np.full(30, 0.2), np.full(30, -0.5)]
    stroke2 = _gap(line + [0.0, 0.1, 0.0], 10, 12)
    arm = np.array([[0, 0, 0], [0, 0, -0.3], [0.3, 0.1, -0.4], [0.6, 0.2, -0.5]], float)
    return {
        "joints": (
            plot_joints,
            dict(t=t, q=q, lower=lower, upper=upper, names=names, revolute=rev, spans=spans),
        ),
        "indicators": (plot_indicators, dict(x=s, J=J, thresholds=[0.8, 0.8, 0.8, 0.7])),
        "speed": (
            plot_speed,
            dict(t=t, speed=_gap(0.3 + 0.01 * rng.standard_normal(M)), commanded=0.3, spans=spans),
        ),
        "path_3d": (
            plot_path_3d,
            dict(strokes=[line, stroke2], arms=[arm, arm + 0.05], title="test cell"),
        ),
        "tracking": (
            plot_tracking_error,
            dict(t=t, err_xyz=_gap(1e-4 * rng.standard_normal((M, 3)))),
        ),
        "joint_errors": (
            plot_joint_errors,
            dict(t=t, err=_gap(1e-3 * rng.standard_normal((M, n))), names=names, revolute=rev),
        ),
        "redundancy": (
            plot_redundancy,
            dict(
                x=s,
                r=[_gap(np.sin(s)), np.cos(s)],
                kind="arm_angle",
                lower=-math.pi,
                upper=math.pi,
                labels=["relay", "QP"],
            ),
        ),
        "clearance": (
            plot_clearance,
            dict(t=t, clearance=_gap(0.05 + 0.04 * np.sin(3 * t)), margin=0.02),
        ),
    }


def _check_png(path: Path) -> np.ndarray:
    raw = path.read_bytes()
    assert raw[:8] == PNG_SIGNATURE
    img = matplotlib.image.imread(path)
    assert img.ndim == 3 and img.shape[2] in (3, 4)
    assert img.shape[0] > 100 and img.shape[1] > 100
    # Something was drawn: not a uniform image.
    assert float(img[..., :3].std()) > 0.01
    return img


# --------------------------------------------------------------------------------------------------
# every plot: valid PNG, atomic, no leaks
# --------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("key", list(_args()))
def test_writes_valid_png_without_leftovers(key: str, tmp_path: Path) -> None:
    fn, kw = _args()[key]
    before = set(plots.plt.get_fignums())
    out = tmp_path / f"{key}.png"
    got = fn(out, **kw)
    assert Path(got) == out
    _check_png(out)
    assert sorted(p.name for p in tmp_path.iterdir()) == [out.name]  # no temporary file left
    assert set(plots.plt.get_fignums()) == before  # figure closed


@pytest.mark.parametrize("key", ["joints", "path_3d"])
def test_replaces_existing_file_and_cleans_up_on_failure(
    key: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    fn, kw = _args()[key]
    out = tmp_path / "plot.png"
    out.write_bytes(b"old")
    fn(str(out), **kw)  # str path accepted too
    _check_png(out)
    good = out.read_bytes()

    def boom(*_a: Any, **_k: Any) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", boom)
    with pytest.raises(OSError, match="disk full"):
        fn(out, **kw)
    assert out.read_bytes() == good  # the old image survives a failed write
    assert [p.name for p in tmp_path.iterdir()] == ["plot.png"]
    assert plots.plt.get_fignums() == []


def test_all_nan_series_still_plots(tmp_path: Path) -> None:
    t = _t()
    out = plot_tracking_error(tmp_path / "e.png", t, np.full((M, 3), np.nan))
    _check_png(out)
    out = plot_clearance(tmp_path / "c.png", t, np.full(M, np.nan), 0.01)
    _check_png(out)


# --------------------------------------------------------------------------------------------------
# what is drawn: units, limits, legends
# --------------------------------------------------------------------------------------------------


def test_joints_units_and_limits(tmp_path: Path, captured: list) -> None:
    _, kw = _args()["joints"]
    plot_joints(tmp_path / "j.png", **kw)
    fig = captured[-1]
    axes = fig.axes
    assert len(axes) == 7
    q, lo, hi = kw["q"], kw["lower"], kw["upper"]
    for j, ax in enumerate(axes):
        rev = bool(kw["revolute"][j])
        to_disp = (lambda v: np.degrees(v)) if rev else (lambda v: 1000.0 * v)
        assert ax.get_ylabel() == f"q{j + 1} [{'deg' if rev else 'mm'}]"
        lines = ax.get_lines()
        np.testing.assert_allclose(
            lines[0].get_ydata(), to_disp(q[:, j]), rtol=1e-12, equal_nan=True
        )
        limit_y = sorted(float(ln.get_ydata()[0]) for ln in lines[1:] if ln.get_linestyle() == "--")
        np.testing.assert_allclose(limit_y, [to_disp(lo[j]), to_disp(hi[j])], rtol=1e-12)
        # the shaded spans are the stroke intervals
        spans = [p for p in ax.patches]
        assert len(spans) == 2
    assert axes[-1].get_xlabel() == "time [s]"
    assert fig.get_suptitle()


def test_joints_infinite_limit_not_drawn(tmp_path: Path, captured: list) -> None:
    t = _t()
    q = np.c_[np.sin(t), np.cos(t)]
    plot_joints(tmp_path / "j.png", t, q, [-np.inf, -1.0], [np.inf, 1.0], ["a", "b"], [True, True])
    a0, a1 = captured[-1].axes
    assert len(a0.get_lines()) == 1 and len(a1.get_lines()) == 3


def test_indicators_axis_and_scaling(tmp_path: Path, captured: list) -> None:
    _, kw = _args()["indicators"]
    plot_indicators(tmp_path / "i.png", **kw)
    ax = captured[-1].axes[0]
    assert ax.get_ylim() == (0.0, 1.05)
    assert ax.get_xlabel() == "path length [mm]"
    np.testing.assert_allclose(ax.get_lines()[0].get_xdata(), 1000.0 * kw["x"])
    # one threshold line per distinct value, named with the indicators it applies to
    th = {ln.get_label(): float(ln.get_ydata()[0]) for ln in ax.get_lines()}
    th = {k: v for k, v in th.items() if k.startswith("threshold")}
    assert th == {"threshold 0.8 (J1, J2, J3)": 0.8, "threshold 0.7 (J4)": 0.7}
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "J4 workspace edge" in texts and "threshold 0.7 (J4)" in texts
    # time on the abscissa: shown as given; one threshold for all indicators.
    plot_indicators(tmp_path / "i2.png", kw["x"], kw["J"], 0.75, xlabel="time [s]")
    ax = captured[-1].axes[0]
    np.testing.assert_allclose(ax.get_lines()[0].get_xdata(), kw["x"])
    th = [ln for ln in ax.get_lines() if ln.get_label().startswith("threshold")]
    assert [float(ln.get_ydata()[0]) for ln in th] == [0.75]
    assert th[0].get_label() == "threshold 0.75 (J1, J2, J3, J4)"


def test_speed_mm_per_s(tmp_path: Path, captured: list) -> None:
    t = _t()
    v = 0.25 + 0.05 * np.sin(t)
    cmd = np.where(t < 2.0, 0.3, np.nan)
    plot_speed(tmp_path / "s.png", t, v, cmd)
    ax = captured[-1].axes[0]
    speed_line, cmd_line = ax.get_lines()[:2]
    np.testing.assert_allclose(speed_line.get_ydata(), 1000.0 * v)
    np.testing.assert_allclose(cmd_line.get_ydata(), 1000.0 * cmd, equal_nan=True)
    assert cmd_line.get_linestyle() == "--"
    assert ax.get_ylabel() == "TCP speed [mm/s]"


def test_tracking_error_legend_max(tmp_path: Path, captured: list) -> None:
    rng = np.random.default_rng(3)
    t = _t()
    e = _gap(2e-4 * rng.standard_normal((M, 3)))
    plot_tracking_error(tmp_path / "e.png", t, e)
    ax = captured[-1].axes[0]
    texts = [x.get_text() for x in ax.get_legend().get_texts()]
    for i, axis in enumerate("xyz"):
        emax = max(abs(v) for v in e[:, i] if not math.isnan(v)) * 1000.0  # independent loop
        assert texts[i] == f"{axis} (max |e| = {emax:.3g} mm)"
        np.testing.assert_allclose(ax.get_lines()[i].get_ydata(), 1000.0 * e[:, i], equal_nan=True)
    assert ax.get_ylabel() == "tracking error [mm]"


def test_joint_errors_units(tmp_path: Path, captured: list) -> None:
    _, kw = _args()["joint_errors"]
    plot_joint_errors(tmp_path / "je.png", **kw)
    axes = captured[-1].axes
    assert axes[0].get_ylabel() == "q1 error [deg]" and axes[6].get_ylabel() == "q7 error [mm]"
    np.testing.assert_allclose(
        axes[0].get_lines()[0].get_ydata(), np.degrees(kw["err"][:, 0]), equal_nan=True
    )
    np.testing.assert_allclose(
        axes[6].get_lines()[0].get_ydata(), 1000.0 * kw["err"][:, 6], equal_nan=True
    )


def test_redundancy_kinds(tmp_path: Path, captured: list) -> None:
    _, kw = _args()["redundancy"]
    plot_redundancy(tmp_path / "r.png", **kw)
    ax = captured[-1].axes[0]
    assert ax.get_ylabel() == "arm angle [deg]"
    np.testing.assert_allclose(ax.get_lines()[1].get_ydata(), np.degrees(kw["r"][1]))
    texts = [x.get_text() for x in ax.get_legend().get_texts()]
    assert texts[:2] == ["relay", "QP"]
    x = kw["x"]
    plot_redundancy(tmp_path / "rail.png", x, 0.5 + 0.1 * x, "rail", lower=0.0, upper=2.0)
    ax = captured[-1].axes[0]
    assert ax.get_ylabel() == "rail position [mm]"
    np.testing.assert_allclose(ax.get_lines()[0].get_ydata(), 1000.0 * (0.5 + 0.1 * x))
    dashed = sorted(float(ln.get_ydata()[0]) for ln in ax.get_lines() if ln.get_linestyle() == "--")
    assert dashed == [0.0, 2000.0]
    _check_png(tmp_path / "rail.png")


def test_clearance_margin(tmp_path: Path, captured: list) -> None:
    t = _t()
    c = 0.03 + 0.02 * np.sin(3 * t)  # dips below the 2 cm margin
    plot_clearance(tmp_path / "c.png", t, c, 0.02)
    ax = captured[-1].axes[0]
    assert ax.get_ylabel() == "clearance [mm]"
    np.testing.assert_allclose(ax.get_lines()[0].get_ydata(), 1000.0 * c)
    assert float(ax.get_lines()[1].get_ydata()[0]) == pytest.approx(20.0)
    assert len(ax.collections) == 1  # the below-margin shading


def test_path_3d_equal_scale(tmp_path: Path, captured: list) -> None:
    rng = np.random.default_rng(11)
    for _ in range(3):
        # a flat raster (z range 0) and random extents: the scale must be equal on all axes
        ext = rng.uniform(0.05, 1.5, 3)
        pts = rng.uniform(0, 1, (40, 3)) * ext
        pts[:, 2] = 0.3
        plot_path_3d(tmp_path / "p.png", [pts, pts[:10] + 0.01])
        ax = captured[-1].axes[0]
        lim = np.array([ax.get_xlim(), ax.get_ylim(), ax.get_zlim()])
        rngs = lim[:, 1] - lim[:, 0]
        mm_per_box = rngs / np.asarray(ax.get_box_aspect())
        np.testing.assert_allclose(mm_per_box, mm_per_box[0], rtol=1e-9)
        # every point (in mm) lies inside the limits
        mm = 1000.0 * pts
        assert np.all(mm >= lim[:, 0]) and np.all(mm <= lim[:, 1])
        assert ax.get_xlabel() == "x [mm]" and ax.get_zlabel() == "z [mm]"
        assert ax.get_title() == "Spray path"


# --------------------------------------------------------------------------------------------------
# bad input
# --------------------------------------------------------------------------------------------------


def _bad_cases() -> list[tuple[str, str, dict[str, Any]]]:
    """(plot key, argument expected in the message, overrides) for invalid inputs."""
    t = _t()
    return [
        ("joints", "q", dict(q=np.zeros((M - 1, 7)))),
        ("joints", "q", dict(q=np.zeros(M))),
        ("joints", "t", dict(t=np.zeros((M, 1)))),
        ("joints", "t", dict(t=np.r_[np.nan, t[1:]])),
        ("joints", "lower", dict(lower=np.zeros(6))),
        ("joints", "lower", dict(lower=np.full(7, 5.0))),  # lower > upper
        ("joints", "names", dict(names=["a"] * 6)),
        ("joints", "names", dict(names="q1q2q3q4q5q6q7")),
        ("joints", "revolute", dict(revolute=[True] * 8)),
        ("joints", "spans", dict(spans=[(1.0, 0.5)])),
        ("joints", "spans", dict(spans=[(0.0, 1.0, 2.0)])),
        ("joints", "q", dict(q=np.full((M, 7), np.inf))),
        ("indicators", "J", dict(J=np.zeros((M, 3)))),
        ("indicators", "thresholds", dict(thresholds=[0.8, 0.8])),
        ("indicators", "J", dict(J=np.full((M, 4), 1.5))),
        ("indicators", "J", dict(names=("J1",))),
        ("indicators", "names", dict(names="J1")),
        ("speed", "speed", dict(speed=np.zeros(M + 1))),
        ("speed", "commanded", dict(commanded=np.zeros(3))),
        ("speed", "commanded", dict(commanded=float("inf"))),
        ("path_3d", "strokes", dict(strokes=[])),
        ("path_3d", "strokes[1]", dict(strokes=[np.zeros((4, 3)), np.zeros((4, 2))])),
        ("path_3d", "strokes[0]", dict(strokes=[np.zeros((0, 3))])),
        ("path_3d", "arms[0]", dict(arms=[np.zeros(3)])),
        ("tracking", "err_xyz", dict(err_xyz=np.zeros((M, 2)))),
        ("joint_errors", "err", dict(err=np.zeros((M, 7, 1)))),
        ("joint_errors", "revolute", dict(revolute=[1.0] * 7)),
        ("redundancy", "kind", dict(kind="elbow")),
        ("redundancy", "r[1]", dict(r=[np.zeros(M), np.zeros(M - 2)])),
        ("redundancy", "r", dict(r=np.zeros((2, M)))),
        ("redundancy", "labels", dict(labels=["only one"])),
        ("redundancy", "lower", dict(lower=1.0, upper=-1.0)),
        ("clearance", "margin", dict(margin=float("nan"))),
        ("clearance", "clearance", dict(clearance=np.zeros((M, 1)))),
    ]


@pytest.mark.parametrize("key,arg,override", _bad_cases())
def test_bad_input_raises(key: str, arg: str, override: dict[str, Any], tmp_path: Path) -> None:
    fn, kw = _args()[key]
    kw.update(override)
    with pytest.raises(InputError) as info:
        fn(tmp_path / "bad.png", **kw)
    assert str(info.value).startswith(f"{arg}: ")  # the message names the argument
    assert list(tmp_path.iterdir()) == []  # nothing written
    assert plots.plt.get_fignums() == []


def test_bad_output_path(tmp_path: Path) -> None:
    fn, kw = _args()["speed"]
    with pytest.raises(InputError, match="existing directory"):
        fn(tmp_path / "missing" / "s.png", **kw)
    with pytest.raises(InputError, match="directory"):
        fn(tmp_path, **kw)


# ---- issue 14: the arm angle wrapped to (-180, 180] deg, limits only where one exists --------


def test_redundancy_arm_angle_wrapped_without_period_lines(tmp_path: Path, captured: list) -> None:
    """An arm angle carried unwrapped (-416 .. 193 deg) is drawn in (-180, 180] deg, broken
    where it wraps, every drawn point the wrapped value of a sample; the period +-180 deg is no
    limit and draws no dashed line, a rail's limits still do."""
    x = np.linspace(0.0, 1.0, M)
    r = np.radians(np.linspace(-416.0, 193.0, M))
    plot_redundancy(tmp_path / "a.png", x, r, "arm_angle", lower=-math.pi, upper=math.pi)
    ax = captured[-1].axes[0]
    assert not [ln for ln in ax.get_lines() if ln.get_linestyle() == "--"]
    (line,) = ax.get_lines()
    xd, yd = np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)
    keep = ~np.isnan(yd)
    assert keep.sum() == M and (~keep).sum() >= 2  # two wraps, each a break in the line
    assert np.all((yd[keep] > -180.0) & (yd[keep] <= 180.0))
    np.testing.assert_allclose(xd[keep], 1000.0 * x)  # path length shown in mm
    wrapped = np.degrees(np.angle(np.exp(1j * r)))
    np.testing.assert_allclose(yd[keep], wrapped, atol=1e-9)


def test_redundancy_writer_draws_limits_only_for_the_rail(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The redundancy.png writer passes the rail's limits, none for the arm angle (its range
    is the period)."""
    from types import SimpleNamespace

    import planner.io.plots as P
    import robots
    from planner.io import outputs

    calls = []
    monkeypatch.setattr(
        P,
        "plot_redundancy",
        lambda *a, lower=None, upper=None, **kw: calls.append((a[3], lower, upper, kw["labels"])),
    )
    monkeypatch.setattr(
        outputs, "_path_series", lambda _p: (np.zeros(3), None, [np.zeros(3)], np.zeros(1))
    )
    out = SimpleNamespace(path=lambda n: tmp_path / n)
    opts = SimpleNamespace(redundancy=SimpleNamespace(method="relay"))
    for name in ("suspended7", "puma-rail"):
        outputs.RedundancyPlot().write(out, SimpleNamespace(robot=robots.load(name), options=opts))
    # the legend names the method, not "method 1"
    assert calls[0] == ("arm_angle", None, None, ["relay (planned)"])
    assert calls[1] == ("rail", *robots.load("puma-rail").redundancy_range, ["relay (planned)"])

"""The suite's plots (benchmarks/plots.py) read at a glance: each titled with the run, the targets
named lines, and the controllers' largest-per-axis and mean errors on separate axes."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib.figure
import matplotlib.pyplot as plt
import pytest

from benchmarks import plots
from benchmarks.controllers import SOURCE_OURS
from benchmarks.targets import TARGET_MS_PER_SAMPLE


@pytest.fixture
def captured(monkeypatch: pytest.MonkeyPatch) -> list[matplotlib.figure.Figure]:
    figs: list[matplotlib.figure.Figure] = []
    real_close = plt.close

    def close(fig: Any = None) -> None:
        if isinstance(fig, matplotlib.figure.Figure):
            figs.append(fig)
        real_close(fig)

    monkeypatch.setattr(plt, "close", close)
    return figs


def _row(case: str, method: str, tps: float) -> dict:
    return {
        "case": case,
        "method": method,
        "completion": 1.0,
        "max_indicator": 0.7,
        "time_per_sample_ms": tps,
        "peak_joint_accel_ratio": 0.5,
    }


def _ctr(traj: str, ctrl: str, source: str, per_axis: float | None, mean: float | None) -> dict:
    return {
        "trajectory": traj,
        "controller": ctrl,
        "source": source,
        "max_abs_error_mm": None if per_axis is None else {"x": per_axis, "y": per_axis / 2},
        "mean_tcp_error_mm": mean,
    }


RESULT = {
    "date": "2026-12-17",
    "commit": "abc1234",
    "rows": [_row("s000-rectangle", "qp", 0.2), _row("s000-rectangle", "relay", 0.1)],
    "scaling": {
        "robot": "suspended7",
        "method": "qp",
        "points": [
            {"samples": 1000, "planning_time_s": 0.2},
            {"samples": 10000, "planning_time_s": 2.0},
        ],
        "exponent": 1.0,
        "coefficient_s": 2e-4,
    },
    "controllers": [
        _ctr("s000-rectangle", "mdc", SOURCE_OURS, 0.11, 0.06),
        _ctr("s000-rectangle", "mdc", "seed 000 Table 8 (their simulation)", 0.2, None),
        _ctr("s001-line", "pid", SOURCE_OURS, 3.0, 1.7),
        _ctr("s001-line", "pid", "seed 001 Table 6 (hardware)", None, 15.6),
    ],
}


def test_every_bench_plot_is_titled_with_the_run(tmp_path: Path, captured) -> None:
    written = plots.plot(RESULT, tmp_path, "run")
    assert [p.name for p in written] == ["run-cases.png", "run-scaling.png", "run-controllers.png"]
    for p in written:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    cases, scaling, controllers = captured[-3:]
    assert "2026-12-17 abc1234" in cases.get_suptitle()
    assert "2026-12-17 abc1234" in scaling.axes[0].get_title()
    assert "2026-12-17 abc1234" in controllers.get_suptitle()
    # the time-per-sample target is a named line at its value
    (target,) = [ln for ax in cases.axes for ln in ax.get_lines() if "target" in ln.get_label()]
    assert float(target.get_ydata()[0]) == TARGET_MS_PER_SAMPLE
    assert all(ax.get_title() for ax in cases.axes)


def test_controller_errors_of_two_kinds_never_share_an_axis(tmp_path: Path, captured) -> None:
    plots.plot(RESULT, tmp_path, "run")
    fig = captured[-1]
    left, right = fig.axes
    assert left.get_ylabel().startswith("largest error") and "mean" in right.get_ylabel()
    # s000: the largest per-axis error (0.11 ours, 0.2 the seed's); s001: the mean (1.7, 15.6)
    heights = lambda ax: sorted(round(b.get_height(), 6) for b in ax.patches)  # noqa: E731
    assert heights(left) == [0.11, 0.2]
    assert heights(right) == [1.7, 15.6]

"""Fixtures shared by several test files."""

from __future__ import annotations

from typing import Any

import matplotlib.figure
import pytest

from planner.io import plots


@pytest.fixture
def captured(monkeypatch: pytest.MonkeyPatch) -> list[matplotlib.figure.Figure]:
    """Figures the plots close after saving, kept to inspect what was drawn."""
    figs: list[matplotlib.figure.Figure] = []
    real_close = plots.plt.close

    def close(fig: Any = None) -> None:
        if isinstance(fig, matplotlib.figure.Figure):
            figs.append(fig)
        real_close(fig)

    monkeypatch.setattr(plots.plt, "close", close)
    return figs

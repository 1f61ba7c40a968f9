"""The plot worker (planner/io/plot_worker.py): a forked child draws one group while the parent
draws the other; the files are the same as drawn one after the other, and a failure in either
process is raised in the caller with its type and message."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from planner.io import plot_worker
from robots.errors import InputError

needs_fork = pytest.mark.skipif(not plot_worker.can_fork(), reason="no fork or a single core")


def _touch(path: Path) -> None:
    path.write_text(str(os.getpid()))


@needs_fork
def test_both_groups_run_the_other_in_a_child(tmp_path: Path) -> None:
    here, there = tmp_path / "here", tmp_path / "there"
    plot_worker.run_split([lambda: _touch(here)], [lambda: _touch(there)])
    assert here.read_text() == str(os.getpid())
    assert there.read_text() != str(os.getpid())  # drawn by another process


@needs_fork
def test_a_failure_in_the_child_is_raised_here_with_its_type(tmp_path: Path) -> None:
    def bad() -> None:
        raise InputError("expected a plot, found none", where="child")

    done = tmp_path / "here"
    with pytest.raises(InputError, match="expected a plot, found none"):
        plot_worker.run_split([lambda: _touch(done)], [bad])
    assert done.exists()  # this process's group ran to its end


@needs_fork
def test_a_failure_here_is_raised_after_the_child_ended(tmp_path: Path) -> None:
    def bad() -> None:
        raise ValueError("here")

    there = tmp_path / "there"
    with pytest.raises(ValueError, match="here"):
        plot_worker.run_split([bad], [lambda: _touch(there)])
    assert there.exists()


def test_without_a_worker_both_groups_run_here(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setattr(plot_worker, "can_fork", lambda: False)
    order: list[str] = []
    plot_worker.run_split([lambda: order.append("here")], [lambda: order.append("there")])
    assert order == ["there", "here"]


@needs_fork
def test_plan_files_equal_with_and_without_the_worker(tmp_path: Path, monkeypatch) -> None:
    """The same plan written both ways: the same files, byte for byte (matplotlib draws
    deterministically; the worker changes who draws, not what)."""
    import robots
    from planner.io.outputs import write_plan
    from planner.io.trajio import OutputDir
    from planner.path.waypoints import read_waypoints_csv
    from planner.pipeline import PlanOptions, plan

    src = Path(__file__).resolve().parents[1] / "examples" / "line6.csv"
    result = plan(read_waypoints_csv(src), robots.load("spray6"), PlanOptions(speed=0.2))
    assert result.feasible
    written = {}
    for label, fork in (("worker", True), ("here", False)):
        monkeypatch.setattr(plot_worker, "can_fork", lambda f=fork: f)
        out = OutputDir(tmp_path / label)
        with out:
            write_plan(out, result)
            out.commit()
        written[label] = {p.name: p.read_bytes() for p in (tmp_path / label).iterdir()}
    assert set(written["worker"]) >= {"trajectory.csv", "report.json", "joints.png", "speed.png"}
    assert written["worker"] == written["here"]

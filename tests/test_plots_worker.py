"""The plot workers (planner/io/plot_worker.py): a forked child draws one group while the parent
draws the other, or two workers forked before planning draw a group each; the files are the same
as drawn one after the other, a failure in any process is raised in the caller with its type and
message, and a group whose worker was killed is drawn by the caller."""

from __future__ import annotations

import os
from functools import partial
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
    for label, fork, warm in (
        ("warm", True, True),
        ("worker", True, False),
        ("here", False, False),
    ):
        monkeypatch.setattr(plot_worker, "can_fork", lambda f=fork: f)
        out = OutputDir(tmp_path / label)
        with out:
            with plot_worker.plot_workers(enabled=warm) as workers:
                assert (workers is not None) == warm
                write_plan(out, result, workers=workers)
            out.commit()
        written[label] = {p.name: p.read_bytes() for p in (tmp_path / label).iterdir()}
    assert set(written["worker"]) >= {"trajectory.csv", "report.json", "joints.png", "speed.png"}
    assert written["warm"] == written["worker"] == written["here"]


# ----------------------------------------------------------------------------- warm workers
def _pid_into(path: Path) -> None:
    """A picklable task: this process's id into ``path``."""
    path.write_text(str(os.getpid()))


def _fail(message: str) -> None:
    raise InputError(message, where="worker")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


@needs_fork
def test_warm_workers_draw_one_group_each_in_two_other_processes(tmp_path: Path) -> None:
    a, b, c = (tmp_path / n for n in "abc")
    with plot_worker.plot_workers() as workers:
        assert workers is not None and workers.count == 2
        workers.submit([[partial(_pid_into, a), partial(_pid_into, b)], [partial(_pid_into, c)]])
    pids = {p.read_text() for p in (a, b, c)}
    assert a.read_text() == b.read_text() != c.read_text()  # group by group
    assert str(os.getpid()) not in pids


@needs_fork
def test_a_failure_in_a_warm_worker_is_raised_here_with_its_type(tmp_path: Path) -> None:
    done = tmp_path / "done"
    with pytest.raises(InputError, match="no such plot"):
        with plot_worker.plot_workers() as workers:
            assert workers is not None
            workers.submit([[partial(_pid_into, done)], [partial(_fail, "no such plot")]])
    assert done.exists()  # the other worker's group ran to its end


@needs_fork
def test_a_killed_worker_s_group_is_drawn_here(tmp_path: Path) -> None:
    """Both workers end without a word (the first killed, the second with it): nothing is lost,
    this process draws both groups."""
    import signal

    a, b = tmp_path / "a", tmp_path / "b"
    with plot_worker.plot_workers() as workers:
        assert workers is not None and workers._pid is not None
        os.kill(workers._pid, signal.SIGKILL)
        workers.submit([[partial(_pid_into, a)], [partial(_pid_into, b)]])
    assert a.read_text() == b.read_text() == str(os.getpid())


@needs_fork
def test_leaving_by_an_exception_kills_the_workers_and_without_plots_they_end() -> None:
    with pytest.raises(KeyboardInterrupt):
        with plot_worker.plot_workers() as workers:
            assert workers is not None
            pid = workers._pid
            raise KeyboardInterrupt
    assert pid is not None and not _alive(pid)  # killed and reaped
    with plot_worker.plot_workers() as workers:  # no submission: they end when the block does
        assert workers is not None
        pid = workers._pid
    assert pid is not None and not _alive(pid)


def test_no_workers_when_plots_are_off_or_without_fork(monkeypatch) -> None:
    with plot_worker.plot_workers(enabled=False) as workers:
        assert workers is None
    monkeypatch.setattr(plot_worker, "can_fork", lambda: False)
    with plot_worker.plot_workers() as workers:
        assert workers is None


_PNG_END = b"\x00\x00\x00\x00IEND\xaeB`\x82"  # the IEND chunk that ends every PNG file


@pytest.fixture(scope="module")
def rect_csv(tmp_path_factory) -> Path:
    """Seed 000 Table 7's rectangle (the start-up target's case), as a waypoint CSV."""
    from planner.path import patterns
    from planner.path.waypoints import write_waypoints_csv

    path = tmp_path_factory.mktemp("rect") / "rect.csv"
    write_waypoints_csv(path, patterns.rectangle())
    return path


def test_plan_exit_0_means_every_plot_is_complete(rect_csv: Path, tmp_path: Path, capsys) -> None:
    import cli

    out = tmp_path / "out"
    argv = ["plan", str(rect_csv), "--robot", "suspended7", "--speed", "300", "-o", str(out)]
    assert cli.main(argv) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == [
        "indicators.png",
        "joints.png",
        "path3d.png",
        "redundancy.png",
        "report.json",
        "speed.png",
        "trajectory.csv",
    ]
    for png in out.glob("*.png"):
        data = png.read_bytes()
        assert data.startswith(b"\x89PNG\r\n\x1a\n") and data.endswith(_PNG_END), png.name
    assert f"wrote {out}/" in capsys.readouterr().out


def test_a_plot_that_fails_in_a_worker_leaves_nothing(
    rect_csv: Path, tmp_path: Path, monkeypatch, capsys
) -> None:
    """The workers are forked from this process, so they draw with the patched plot; its
    failure comes back, the command fails and the output directory is never committed."""
    import cli
    from planner.io import plots

    def broken(*args, **kwargs) -> None:
        raise RuntimeError("the joints plot broke")

    monkeypatch.setattr(plots, "plot_joints", broken)
    out = tmp_path / "out"
    argv = ["plan", str(rect_csv), "--robot", "suspended7", "--speed", "300", "-o", str(out)]
    assert cli.main(argv) == 1
    assert "the joints plot broke" in capsys.readouterr().err
    assert not out.exists() or not any(out.iterdir())
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no staging left


def _processes_naming(text: str) -> list[int]:
    """Pids of the processes whose command line contains ``text`` (Linux /proc)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode()
            except OSError:
                continue
            if text in cmdline:
                found.append(int(entry.name))
    return found


@needs_fork
@pytest.mark.skipif(not Path("/proc/self/cmdline").exists(), reason="needs /proc")
@pytest.mark.parametrize("sig_name", ["SIGINT", "SIGTERM"])
def test_an_interrupted_plan_leaves_no_plot_worker(rect_csv: Path, tmp_path: Path, sig_name):
    """Interrupted while the warm workers wait (they are forks of the command, so they carry its
    command line): exit 128 + signal, nothing written, no worker left behind."""
    import signal
    import subprocess
    import sys
    import time

    sig = getattr(signal, sig_name)
    root = Path(__file__).resolve().parent.parent
    out = tmp_path / f"interrupted-{sig_name}"
    argv = [sys.executable, "cli.py", "plan", str(rect_csv), "--robot", "suspended7"]
    p = subprocess.Popen(
        [*argv, "--speed", "300", "-o", str(out)],
        cwd=root,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 60.0
    while len(_processes_naming(str(out))) < 2 and p.poll() is None:  # the workers are forked
        assert time.monotonic() < deadline
        time.sleep(0.05)
    p.send_signal(sig)
    code = p.wait(timeout=300)
    err = p.communicate()[1]
    if code == 0:  # the plan beat the signal: then its output is whole
        assert (out / "joints.png").read_bytes().endswith(_PNG_END)
    else:
        assert code == 128 + sig, (code, err)
        assert not out.exists()
    deadline = time.monotonic() + 5.0  # a worker that was killed is reaped at once
    while _processes_naming(str(out)) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert _processes_naming(str(out)) == []


@needs_fork
def test_no_workers_when_fork_fails_and_no_descriptor_is_left(monkeypatch) -> None:
    def no_fork() -> int:
        raise OSError("Resource temporarily unavailable")

    before = len(os.listdir("/proc/self/fd")) if os.path.isdir("/proc/self/fd") else None
    monkeypatch.setattr(os, "fork", no_fork)
    with plot_worker.plot_workers() as workers:
        assert workers is None
    if before is not None:
        assert len(os.listdir("/proc/self/fd")) == before


@needs_fork
def test_finish_twice_and_abort_after_finish_are_harmless(tmp_path: Path) -> None:
    a = tmp_path / "a"
    with plot_worker.plot_workers() as workers:
        assert workers is not None
        workers.submit([[partial(_pid_into, a)]])
        workers.finish()
        workers.finish()
        workers.abort()
    assert a.exists()

"""Issue 15, processes: two plans into one OUTDIR give one run's output (or a refusal); SIGINT at
several moments (the first second included: imports, a library swallowing the interrupt) and
SIGTERM leave nothing and exit 130 / 143; workers end with their parent.

Real processes (``cli.py`` on a two-point line); the runs of a test go in parallel, so the whole
file takes a few plans' time.  Oracles: the exit code, the directory listing, the report and the
trajectory of one run agreeing (duration, sample count), the worker pids gone.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
LINE = "x,y,z,nx,ny,nz\n-800,-50,-1300,-1,0,-1\n-800,50,-1300,-1,0,-1\n"
pytestmark = pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="POSIX signals")


def _start(tmp: Path, out: str, speed: str, *extra: str) -> subprocess.Popen:
    argv = [sys.executable, str(ROOT / "cli.py"), "plan", str(tmp / "line.csv")]
    argv += ["--robot", "suspended7", "--speed", speed, "--no-plots", "-o", str(tmp / out)]
    return subprocess.Popen(
        [*argv, *extra], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def _one_run(out: Path) -> dict:
    """The report of OUTDIR, checked against its trajectory (same run: same samples, same end)."""
    rep = json.loads((out / "report.json").read_text())
    rows = [r for r in (out / "trajectory.csv").read_text().splitlines() if r[:1].isdigit()]
    assert len(rows) == rep["samples"]
    assert float(rows[-1].split(",")[0]) == pytest.approx(rep["duration_s"], abs=1e-9)
    return rep


def test_two_plans_into_one_outdir_give_one_runs_output(tmp_path):
    """Both with --force (both pass the first check; without it the second is refused the same
    way, tests/test_robust_outdir.py::test_second_writer_is_refused_and_first_commits)."""
    (tmp_path / "line.csv").write_text(LINE)
    runs = [_start(tmp_path, "out", speed, "--force") for speed in ("200", "120")]
    results = [(p.wait(timeout=600), p.communicate()[1]) for p in runs]
    assert sorted(c for c, _ in results) in ([0, 0], [0, 2]), results
    for code, err in results:
        if code == 2:
            assert "another sprayplan run is writing" in err, err
    _one_run(tmp_path / "out")  # report and trajectory of the same run (different speeds)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["line.csv", "out"]  # no staging/lock


#: (signal, seconds after the start): in the imports, around the trimesh import (0.6-0.9 s on
#: the machine of the issue), while planning, and SIGTERM.
MOMENTS = [(signal.SIGINT, 0.4), (signal.SIGINT, 0.7), (signal.SIGINT, 1.5)]
MOMENTS += [(signal.SIGTERM, 0.7), (signal.SIGTERM, 1.5)]


def _before_our_code(err: str) -> bool:
    """The interrupt hit the interpreter's start-up: site's import (``init_import_site``), or
    its C start-up code (a bare ``KeyboardInterrupt``, no frame at all), before cli.py runs."""
    if "init_import_site" in err:
        return True
    ours = [str(ROOT / name) for name in ("cli.py", "planner", "robots", "solvers")]
    last = err.strip().splitlines()[-1:] == ["KeyboardInterrupt"]
    return last and not any(o in err for o in ours)


def test_interrupts_leave_nothing_and_say_so(tmp_path):
    (tmp_path / "line.csv").write_text(LINE)
    runs = []
    for k, (sig, delay) in enumerate(MOMENTS):
        runs.append((sig, delay, f"out{k}", _start(tmp_path, f"a/b/out{k}", "200")))
    t0 = time.monotonic()
    for sig, delay, _, p in sorted(runs, key=lambda r: r[1]):
        time.sleep(max(0.0, t0 + delay - time.monotonic()))
        p.send_signal(sig)
    interrupted = 0
    for sig, delay, name, p in runs:
        code = p.wait(timeout=600)
        err = p.communicate()[1]
        out = tmp_path / "a" / "b" / name
        if code == 0:  # the plan was faster than the signal: then its output is whole
            _one_run(out)
            continue
        interrupted += 1
        assert not out.exists(), (sig, delay)
        if code == 1 and _before_our_code(err):  # the interpreter's own start-up (a loaded
            continue  # machine): before any code of ours; nothing of ours can be left either
        # 128 + signal; a signal before Python's own handler exists kills the interpreter
        assert code in (128 + sig, -sig), (sig, delay, code, err)
        if code > 0:
            assert err.strip().splitlines()[-1].startswith("sprayplan: interrupted ("), err
        assert not out.exists(), (sig, delay)
    assert interrupted >= 3
    left = [p.name for p in (tmp_path / "a" / "b").iterdir()] if (tmp_path / "a").exists() else []
    assert all(not n.startswith(".") for n in left), left  # no staging directory, no lock


def test_a_swallowed_interrupt_is_raised_again_before_the_commit(tmp_path):
    from planner.io import signals
    from planner.io.outdir import OutputDir

    signals.install()
    out = OutputDir(tmp_path / "out")
    out.write_text("report.json", "{}")
    try:
        os.kill(os.getpid(), signal.SIGINT)
    except KeyboardInterrupt:  # what trimesh's import does: catch BaseException, carry on
        pass
    with pytest.raises(KeyboardInterrupt) as exc:
        out.commit()
    assert signals.exit_code(exc.value) == 130
    out.discard()
    signals._received = None  # this process goes on with other tests
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    assert list(tmp_path.iterdir()) == []


WORKERS_SCRIPT = """
import sys, time
sys.path.insert(0, {root!r})
from planner.io.signals import worker_pool
with worker_pool(2) as pool:
    futs = [pool.submit(time.sleep, 300) for _ in range(2)]
    time.sleep(0.5)
    while len(pool._processes) < 2:
        time.sleep(0.1)
    print(" ".join(str(p) for p in pool._processes), flush=True)
    time.sleep(300)
"""


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    stat = Path(f"/proc/{pid}/stat")
    return not (stat.exists() and stat.read_text().split(") ")[1].startswith("Z"))


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM])
def test_workers_end_with_their_parent(sig):
    parent = subprocess.Popen(
        [sys.executable, "-c", WORKERS_SCRIPT.format(root=str(ROOT))],
        stdout=subprocess.PIPE,
        text=True,
    )
    pids = [int(x) for x in parent.stdout.readline().split()]
    assert len(pids) == 2 and all(_alive(p) for p in pids)
    parent.send_signal(sig)
    parent.wait(timeout=60)
    deadline = time.monotonic() + 30
    while any(_alive(p) for p in pids) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(_alive(p) for p in pids)


TRIMESH_SCRIPT = """
import os, signal, sys, threading
sys.path.insert(0, {root!r})
from planner.io import signals
signals.install()
threading.Timer(0.01, lambda: os.kill(os.getpid(), signal.SIGINT)).start()


def run(argv):
    import trimesh  # catches BaseException inside: without the held signals, the Ctrl-C is lost

    return 0


# guarded, as cli.main: an interrupt that a C extension's initialisation turned into its own
# error (the signal may land in numpy's import) is still an interrupt
sys.exit(signals.guarded(run, []))
"""


def test_trimesh_import_cannot_swallow_ctrl_c():
    p = subprocess.run(
        [sys.executable, "-c", TRIMESH_SCRIPT.format(root=str(ROOT))], timeout=300, check=False
    )
    assert p.returncode == 130

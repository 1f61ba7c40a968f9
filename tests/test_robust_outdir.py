"""Issue 15, outputs: --force never deletes inputs or a user's files, one run per OUTDIR, the
commit is all or nothing, bad input creates no directory, stale staging directories go.

Oracles: the file system before and after (names and bytes), a forced failure in the middle of
the commit, a second writer holding the same OUTDIR, a dead process's staging directory.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import cli
from planner.io.outdir import PLANNER_NAMES, OutputDir
from robots.errors import InputError, SprayplanError

LINE = "x,y,z,nx,ny,nz\n-800,-50,-1300,-1,0,-1\n-800,50,-1300,-1,0,-1\n"


def _tree(root: Path) -> dict[str, bytes | None]:
    """Every path under ``root`` with its bytes (None for a directory or a link)."""
    out: dict[str, bytes | None] = {}
    for d, dirs, files in os.walk(root):
        for n in dirs + files:
            p = Path(d) / n
            rel = str(p.relative_to(root))
            out[rel] = p.read_bytes() if p.is_file() and not p.is_symlink() else None
    return out


def _plan(argv: list[str], capsys) -> tuple[int, str]:
    code = cli.main(argv)
    return code, capsys.readouterr().err


# ------------------------------------------------------------------------------ --force
def test_force_refuses_an_outdir_holding_the_input(tmp_path, capsys):
    d = tmp_path / "in"
    d.mkdir()
    (d / "strokes.csv").write_text(LINE)
    (d / "notes.txt").write_text("mine")
    (d / "data.json").write_text("{}")
    before = _tree(tmp_path)
    argv = ["plan", str(d / "strokes.csv"), "--robot", "suspended7", "-o", str(d), "--force"]
    code, err = _plan(argv, capsys)
    assert code == 2 and "contains an input of this run (strokes.csv)" in err
    assert _tree(tmp_path) == before


def test_force_refuses_a_job_directory_as_outdir(tmp_path, capsys):
    (tmp_path / "strokes.csv").write_text(LINE)
    job = tmp_path / "job.toml"
    job.write_text('robot = "suspended7"\nspeed = 200\npath = "strokes.csv"\n')
    before = _tree(tmp_path)
    code, err = _plan(["plan", str(job), "-o", str(tmp_path), "--force"], capsys)
    assert code == 2 and "contains an input of this run (job.toml)" in err
    assert _tree(tmp_path) == before


@pytest.mark.parametrize("name", ["report.json", "verify", "trajectory.csv"])
def test_force_refuses_a_user_entry_of_the_wrong_kind_in_the_way(tmp_path, name):
    out = tmp_path / "out"
    out.mkdir()
    target = out / name
    if name == "verify":
        target.write_text("a user's file named verify")
    else:
        target.mkdir()
        (target / "keep.txt").write_text("a user's directory")
    before = _tree(tmp_path)
    with pytest.raises(InputError, match="is in the way"):
        OutputDir(out, force=True)
    assert _tree(tmp_path) == before


def test_forced_commit_replaces_only_planner_files(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.csv").write_text("a user's csv")
    (out / "mine.json").write_text("{}")
    (out / "trajectory.csv").write_text("stale")
    (out / "verify").mkdir()
    (out / "verify" / "tracking.json").write_text("stale")
    o = OutputDir(out, force=True)
    o.write_text("report.json", "{}\n")
    o.commit()
    assert sorted(p.name for p in out.iterdir()) == ["mine.json", "notes.csv", "report.json"]
    assert (out / "notes.csv").read_text() == "a user's csv"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no staging, no lock left


def test_symlinked_verify_is_refused_before_anything_moves(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "report.json").write_text("old")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (out / "verify").symlink_to(elsewhere)
    before = _tree(tmp_path)
    argv = ["plan", str(tmp_path / "none.csv"), "--robot", "suspended7", "-o", str(out)]
    code, err = _plan([*argv, "--force", "--verify", "mdc"], capsys)
    assert code == 2 and "verify is a symbolic link" in err
    assert _tree(tmp_path) == before


def test_commit_failure_in_the_middle_rolls_back(tmp_path, monkeypatch):
    out = tmp_path / "out"
    out.mkdir()
    (out / "report.json").write_text("old report")
    (out / "trajectory.csv").write_text("old trajectory")
    (out / "notes.txt").write_text("mine")
    before = _tree(tmp_path)
    o = OutputDir(out, force=True)
    o.write_text("report.json", "new report")
    o.write_text("trajectory.csv", "new trajectory")
    real, calls = os.rename, []

    def flaky(src, dst):
        calls.append(dst)
        if len(calls) == 4:  # two old entries moved aside, one new moved in, then a failure
            raise OSError(5, "Input/output error")
        return real(src, dst)

    monkeypatch.setattr(os, "rename", flaky)
    with pytest.raises(SprayplanError, match="as it was"):
        o.commit()
    monkeypatch.setattr(os, "rename", real)
    assert _tree(tmp_path) == before


def test_forced_infeasible_replan_leaves_no_stale_verify(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    for name in ("trajectory.csv", "joints.png", "report.json"):
        (out / name).write_text("feasible run")
    (out / "verify").mkdir()
    (out / "verify" / "tracking.csv").write_text("feasible run")
    o = OutputDir(out, force=True)
    o.write_text("report.json", '{"feasible": false}\n')  # what an infeasible plan stages
    o.commit()
    assert [p.name for p in out.iterdir()] == ["report.json"]


# ------------------------------------------------------------------------------ no trace
def test_bad_input_creates_no_directory(tmp_path, capsys):
    src = tmp_path / "nan.csv"
    src.write_text("x,y,z,nx,ny,nz\n-800,0,nan,-1,0,-1\n-800,50,-1300,-1,0,-1\n")
    out = tmp_path / "P" / "a" / "b" / "c" / "out"
    code, err = _plan(["plan", str(src), "--robot", "suspended7", "-o", str(out)], capsys)
    assert code == 2 and "finite number" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["nan.csv"]


def test_second_writer_is_refused_and_first_commits(tmp_path):
    out = tmp_path / "out"
    a, b = OutputDir(out), OutputDir(out)
    a.write_text("report.json", "a")
    with pytest.raises(InputError, match="another sprayplan run is writing"):
        b.write_text("report.json", "b")
    a.commit()
    b.discard()
    c = OutputDir(tmp_path / "out2")
    d = OutputDir(tmp_path / "out2")  # both checked while out2 did not exist
    c.write_text("report.json", "c")
    c.commit()
    d.write_text("report.json", "d")
    with pytest.raises(InputError, match="appeared and is not empty"):
        d.commit()
    assert (out / "report.json").read_text() == "a"
    assert (tmp_path / "out2" / "report.json").read_text() == "c"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "out2"]


def test_stale_staging_of_a_dead_run_is_removed(tmp_path):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)  # fmt: skip
    pid = int(dead.stdout)
    stale = tmp_path / f".out.{pid}.abcd1234"
    stale.mkdir()
    (stale / "report.json").write_text("half")
    live = tmp_path / f".out.{os.getpid()}.keep0000"  # a live owner: kept
    live.mkdir()
    o = OutputDir(tmp_path / "out")
    o.write_text("report.json", "{}")
    o.commit()
    assert not stale.exists() and live.exists()


def test_planner_names_cover_every_file_a_command_writes():
    """Every literal file name staged in an OUTDIR by the product's code is a planner name (so a
    forced run replaces it, and an infeasible re-plan does not leave a stale one)."""
    import re

    root = Path(__file__).resolve().parent.parent
    pattern = re.compile(
        r"(?:\.path|write_text|write_json|out\s*/|simdir\s*/)\(?\s*"
        r"\"([\w.-]+\.(?:csv|json|png|ply|html))\""
    )
    names = set()
    for f in (root / "planner").rglob("*.py"):
        names |= set(pattern.findall(f.read_text(encoding="utf-8")))
    names -= {"batch.json"}  # the batch summary: written beside the job directories
    assert {"report.json", "trajectory.csv", "tracking.csv", "coat.json"} <= names
    assert names <= PLANNER_NAMES, names - PLANNER_NAMES
